//! Completion: what may be written at the cursor, from the buffer's text and the latest
//! analysis of its model.
//!
//! The spot is read from the *buffer* ([`context::context_at`]: open bodies, the statement up to
//! the cursor, the path being typed), because the analysis may be one edit old. The model gives
//! the scope: the innermost open body whose `{` lies in the part of the buffer that the analysed
//! text shares is found in the unit through the source map, and the bodies opened after it are
//! followed by name. Without an analysis (or for a file no model holds) the catalog and the
//! buffer alone still give classes, members, functions, constants and macros.
//!
//! What is offered, by spot:
//! - statement start: members of the enclosing object's class (unassigned ones first), its
//!   reference slots, objects to re-open, class snippets in the style of AnyBody's class inserter,
//!   class templates, macros;
//! - a value: enumeration values of the assigned member first, names of the current scope, `Main`,
//!   absolute names where a reference is expected, macros, functions with signatures, constants;
//! - after `.`, `..`, `Main.`: the objects and members of what the path reaches, scoped as
//!   AnyScript scopes (plain names only in the current object, each dot one frame up);
//! - `#include "..."`: files and folders, and `<PATH_MACRO>`s.

mod context;
mod documentation;
mod preprocessor;
mod scope;
mod snippets;
mod statement;
#[cfg(test)]
mod tests;
mod value;

use std::collections::HashSet;
use std::ops::Range;

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::catalog;
use anyscript_syntax::source::{FileId, FileProvider};

pub use context::{
    CursorContext, Head, Lhs, OpenBody, PathDirective, PathPrefix, Spot, context_at,
};
pub use documentation::documentation;
use preprocessor::{directive_keywords, macros, path_string};
use scope::scope_chain;
pub use snippets::snippet_to_plain;
pub use statement::class_snippet;
use statement::statement;
use value::value;

/// What a completion item is, for the editor's icon.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CompletionKind {
    /// A built-in class or a class template.
    Class,
    /// A member of a built-in class.
    Member,
    /// An object of the model.
    Object,
    /// A built-in function.
    Function,
    /// A built-in constant or enumeration value.
    Constant,
    /// A `#define` or `#path` name.
    Macro,
    /// A file in an `#include` string.
    File,
    /// A folder in an `#include` string.
    Folder,
    /// A piece of text with tab stops (a reference slot, a directive).
    Snippet,
}

/// One completion item, in editor-neutral form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CompletionCandidate {
    /// What the list shows.
    pub label: String,
    /// What it is.
    pub kind: CompletionKind,
    /// A short line beside the label (a type, a signature).
    pub detail: Option<String>,
    /// The text to insert; a snippet with `${1:...}` tab stops when `is_snippet`.
    pub insert_text: String,
    /// Whether `insert_text` is in snippet syntax ([`snippet_to_plain`] gives the plain text).
    pub is_snippet: bool,
    /// Markdown documentation, when it is cheap enough to give at once.
    pub documentation: Option<String>,
    /// A key for [`documentation`], to fill the documentation on resolve.
    pub doc_key: Option<String>,
    /// Sorts the list (the editor compares these strings).
    pub sort_text: String,
    /// What the editor filters on, when it is not the label.
    pub filter_text: Option<String>,
    /// The byte range of the buffer the insertion replaces (on the cursor's line, ending at the
    /// cursor).
    pub replace: Range<usize>,
    /// Deprecated (an old class name).
    pub deprecated: bool,
}

/// The answer of [`completions`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Completions {
    /// The items.
    pub items: Vec<CompletionCandidate>,
    /// Whether the list was cut short (typing more should ask again).
    pub incomplete: bool,
}

/// What [`completions`] needs.
#[derive(Clone, Copy)]
pub struct CompletionInput<'a> {
    /// The latest analysis of a model that holds the file, if any (it may be older than the
    /// buffer).
    pub analysis: Option<&'a Analysis>,
    /// The file's id in that analysis.
    pub file: Option<FileId>,
    /// The buffer's current text.
    pub text: &'a str,
    /// The buffer's normalised path (for relative `#include` paths).
    pub path: &'a str,
    /// The cursor, a byte offset into `text`.
    pub offset: usize,
    /// Lists folders for `#include` strings.
    pub files: Option<&'a dyn FileProvider>,
}

/// At most this many absolute names are offered at once.
const MAX_ABSOLUTE_NAMES: usize = 200;

/// The completions at `input.offset`.
pub fn completions(input: &CompletionInput<'_>) -> Completions {
    let catalog = catalog();
    let offset = input.offset.min(input.text.len());
    let context = context_at(input.text, offset, catalog);
    let mut out = Out {
        items: Vec::new(),
        seen: HashSet::new(),
        incomplete: false,
        replace: context::replace_range(&context, offset),
        partial: context.path.partial.clone(),
    };
    match &context.spot {
        Spot::Nothing => {}
        Spot::PathString {
            directive,
            written,
            start,
        } => path_string(
            &mut out, input, &context, *directive, written, *start, offset,
        ),
        Spot::DirectiveOperand => macros(&mut out, input, &context, "10"),
        Spot::DirectiveKeyword { start } => {
            out.replace = *start..offset;
            out.partial = input.text[*start..offset]
                .trim_start_matches('#')
                .to_owned();
            directive_keywords(&mut out);
        }
        Spot::Statement => {
            let chain = scope_chain(input, &context);
            statement(&mut out, input, &context, &chain, catalog);
        }
        Spot::Value { lhs, reference } => {
            let chain = scope_chain(input, &context);
            value(&mut out, input, &context, &chain, lhs, *reference, catalog);
        }
    }
    out.items.sort_by(|a, b| a.sort_text.cmp(&b.sort_text));
    Completions {
        items: out.items,
        incomplete: out.incomplete,
    }
}

// ------------------------------------------------------------------------------------- output

struct Out {
    items: Vec<CompletionCandidate>,
    seen: HashSet<(String, CompletionKind)>,
    incomplete: bool,
    replace: Range<usize>,
    partial: String,
}

impl Out {
    fn accepts(&self, text: &str) -> bool {
        fuzzy_match(&self.partial, text)
    }

    /// Adds an item unless the partial name rules it out or the same label and kind are there.
    fn push(&mut self, item: Item) {
        let filter = item.filter_text.as_deref().unwrap_or(&item.label);
        if !self.accepts(filter) {
            return;
        }
        if !self.seen.insert((item.label.clone(), item.kind)) {
            return;
        }
        let order = item.order.unwrap_or_else(|| item.label.to_lowercase());
        self.items.push(CompletionCandidate {
            sort_text: format!("{}_{order}", item.group),
            label: item.label,
            kind: item.kind,
            detail: item.detail,
            insert_text: item.insert_text,
            is_snippet: item.is_snippet,
            documentation: item.documentation,
            doc_key: item.doc_key,
            filter_text: item.filter_text,
            replace: item.replace.unwrap_or_else(|| self.replace.clone()),
            deprecated: item.deprecated,
        });
    }
}

/// An item before filtering.
struct Item {
    label: String,
    kind: CompletionKind,
    group: &'static str,
    detail: Option<String>,
    insert_text: String,
    is_snippet: bool,
    documentation: Option<String>,
    doc_key: Option<String>,
    filter_text: Option<String>,
    replace: Option<Range<usize>>,
    deprecated: bool,
    /// Sorts within the group (the lower-cased label if `None`).
    order: Option<String>,
}

impl Item {
    fn new(label: impl Into<String>, kind: CompletionKind, group: &'static str) -> Item {
        let label = label.into();
        Item {
            insert_text: label.clone(),
            label,
            kind,
            group,
            detail: None,
            is_snippet: false,
            documentation: None,
            doc_key: None,
            filter_text: None,
            replace: None,
            deprecated: false,
            order: None,
        }
    }

    fn detail(mut self, detail: impl Into<String>) -> Item {
        self.detail = Some(detail.into());
        self
    }

    fn snippet(mut self, text: String) -> Item {
        self.insert_text = text;
        self.is_snippet = true;
        self
    }

    fn key(mut self, key: String) -> Item {
        self.doc_key = Some(key);
        self
    }

    fn docs(mut self, docs: String) -> Item {
        self.documentation = Some(docs);
        self
    }
}

/// Whether `pattern` (typed) matches `candidate` the way editors filter: the letters in order,
/// ignoring case, the first one at the start of the candidate or of one of its words.
pub fn fuzzy_match(pattern: &str, candidate: &str) -> bool {
    let mut wanted = pattern.chars().map(|c| c.to_ascii_lowercase());
    let Some(first) = wanted.next() else {
        return true;
    };
    let chars: Vec<char> = candidate.chars().collect();
    let starts = (0..chars.len()).filter(|&i| {
        chars[i].to_ascii_lowercase() == first
            && (i == 0 || matches!(chars[i - 1], '.' | '_' | '<' | '/') || chars[i].is_uppercase())
    });
    let rest: Vec<char> = wanted.collect();
    for start in starts {
        let mut needed = rest.iter().peekable();
        for &c in &chars[start + 1..] {
            if needed.peek().is_some_and(|&&n| n == c.to_ascii_lowercase()) {
                needed.next();
            }
        }
        if needed.peek().is_none() {
            return true;
        }
    }
    false
}
