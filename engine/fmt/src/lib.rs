//! The AnyScript formatter: re-indents a file by its structure and normalises the spacing
//! between tokens, and never changes what the file means.
//!
//! [`format()`] formats a whole document, [`format_edits`] gives the same result as minimal
//! [`TextEdit`]s (unchanged lines are left alone), [`format_range`] gives the edits of the lines
//! a range touches. No IO; offsets are bytes.
//!
//! # Safety
//!
//! Only whitespace changes, and only whitespace no token depends on. Every result is checked
//! before it is returned: the characters other than whitespace, the preprocessor's token
//! stream (with which tokens belong to a line-bounded directive) and the text of every comment
//! (each comment line trimmed) must be the same before and after. If they are not, which would
//! be a bug of the formatter, the text is returned unchanged ([`try_format`] reports it
//! instead). Formatting is idempotent: formatting the result again changes nothing.
//!
//! The formatter never joins lines, so nothing can be pulled onto a `#define`, `#path` or `#if`
//! line (they end at the line end), and nothing can be pulled into a `//` comment.
//!
//! # Rules
//!
//! Indentation (every line that does not start inside a block comment or inside a `#define`
//! continued with `\`):
//! - A line is indented by the brackets open at its start, `indent_width` spaces (or one tab,
//!   with `use_tabs`) per level. Brackets opened on the same line count as one level:
//!   `x = f({` indents the next line once, and `});` goes back to the level of `x`.
//! - A line that starts with a closing bracket gets the level of the line where its bracket
//!   was opened. A line that starts with `{` gets the level of the statement it belongs to
//!   (the brace on its own line, as AMMR writes it).
//! - A line that continues a statement or an expression (the last code before it is not `;`,
//!   `,`, an opening bracket or the end of a statement) gets one level more. In a file that
//!   parses, a macro statement without `;` (`SOME_MACRO(x)`) ends a statement too.
//! - Directive lines (`#include`, `#if`, `#define`, ...) are indented like a statement at their
//!   position, without the continuation level; `#else` and `#endif` lines get the level of
//!   their `#if`. Code inside a conditional is not indented further (AMMR mostly does not).
//!   Each branch starts from the state before the `#if`, so branches that each open the same
//!   body (`#if A AnyFolder F = { #else AnyFolder G = { #endif`) or each continue the same
//!   expression count once; after `#endif` the last branch's state goes on.
//! - Comment lines are indented like code at their position.
//! - A file whose top-level statements are all indented (a fragment written to sit inside a
//!   body) keeps that base: the base is the smallest indentation, in whole levels (rounded
//!   down; a tab counts as one level), of the lines that start a statement at the top level of
//!   the file. A closing bracket whose opener
//!   is in another file stays at the base and ends the statement it closes.
//! - A block comment that starts its line moves as a unit: its inner lines move by as many
//!   columns as its first line (inner lines indented with tabs, and all inner lines with
//!   `use_tabs`, stay as they are). The lines of a `#define` continued with `\` stay as they
//!   are; only the first is indented.
//! - Trailing blanks are removed, except inside a `\`-continued directive and an unterminated
//!   string. Blank lines stay (without blanks).
//!
//! Spacing, between two tokens on the same line (only in files that parse without errors):
//! - One space on each side of the `=` and `??=` of a statement (declaration, assignment,
//!   template definition); an `=` inside parentheses (template arguments) is left as it is.
//! - The `&` of a reference declaration sticks to the name: `AnyFolder &Name`.
//! - No space before `;` and `,` (after code).
//! - Any other run of spaces becomes one space; where there was no space, none is added
//!   (`..Sign*-0.013` stays dense, `{0,0,1}` stays `{0,0,1}`).
//! - Whitespace that holds a tab, the whitespace next to a comment (aligned trailing comments)
//!   and next to a `§` marker stay as they are. Strings, comments, directives' arguments and
//!   the text of expressions between these tokens are never touched.
//!
//! Lines (only in files that parse without errors):
//! - A statement that follows a `;` on the same line moves to its own line, when that `;` ends
//!   a statement of a body opened on an earlier line (or of the file). One-line bodies such as
//!   `drw = {RGB = {1,0,0}; ScaleXYZ = {1,1,1}*0.01;};` stay on one line. A comment, a
//!   directive, a `;` or a closing bracket after the `;` stays where it is, and so does a
//!   `#word` (first on its line, an unknown one would become a directive).
//!
//! Files with syntax errors (ERROR or MISSING nodes in the file parse) are only re-indented:
//! indentation comes from the brackets, which needs no correct parse, and trailing blanks and
//! line ends are normalised; spacing and lines are left alone everywhere in such a file, so
//! broken code never has its lines joined or split.
//!
//! Line ends: the file's majority line end (CRLF or LF) is used for every line, and whether the
//! file ends with a line end is kept. A byte-order mark stays first.

mod layout;
mod lex;
mod verify;

use std::ops::Range;

use tree_sitter::Tree;

use anyscript_syntax::parse;
use layout::SyntaxFacts;

/// How to format.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct FormatOptions {
    /// Spaces per indentation level (AMMR's convention is 2).
    pub indent_width: usize,
    /// Indent with one tab per level instead of spaces.
    pub use_tabs: bool,
}

impl Default for FormatOptions {
    fn default() -> Self {
        FormatOptions {
            indent_width: 2,
            use_tabs: false,
        }
    }
}

/// One replacement: the text at `range` of the original becomes `new_text`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct TextEdit {
    /// Byte range in the original text.
    pub range: Range<usize>,
    /// What replaces it.
    pub new_text: String,
}

/// The formatter rejected its own result: the result would not mean what the input means.
/// That is a bug of the formatter; the message says where the texts first differ.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormatError {
    /// Where and how the result differs from the input.
    pub message: String,
}

impl std::fmt::Display for FormatError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "formatting would change the file: {}", self.message)
    }
}

impl std::error::Error for FormatError {}

/// Formats a whole document. Returns `text` unchanged if the safety check rejects the result.
pub fn format(text: &str, options: &FormatOptions) -> String {
    try_format(text, options).unwrap_or_else(|_| text.to_owned())
}

/// Formats a whole document, or says why the result was rejected by the safety check.
pub fn try_format(text: &str, options: &FormatOptions) -> Result<String, FormatError> {
    formatted(text, options).map(|laid| laid.text)
}

/// The edits that format the whole document: one per changed line at most, each covering only
/// the part of the line that changes. Empty if nothing changes or the safety check rejects the
/// result.
pub fn format_edits(text: &str, options: &FormatOptions) -> Vec<TextEdit> {
    edits_in_lines(text, options, 0..usize::MAX)
}

/// The edits that format the lines `range` touches (byte range of `text`; an empty range
/// touches the line it stands in, a range that ends at the start of a line does not touch that
/// line). The lines are formatted as part of the whole document, so their indentation is the
/// one [`format()`] gives them. Edits lie only within those lines.
pub fn format_range(text: &str, range: Range<usize>, options: &FormatOptions) -> Vec<TextEdit> {
    let start = range.start.min(text.len());
    let end = range.end.clamp(start, text.len());
    let bytes = text.as_bytes();
    let first = bytes[..start].iter().filter(|&&byte| byte == b'\n').count();
    let mut last = bytes[..end].iter().filter(|&&byte| byte == b'\n').count();
    if end > start && bytes[end - 1] == b'\n' {
        last -= 1;
    }
    edits_in_lines(text, options, first..last.max(first) + 1)
}

/// The edits of the lines `lines` (0-based, end exclusive).
fn edits_in_lines(text: &str, options: &FormatOptions, lines: Range<usize>) -> Vec<TextEdit> {
    let Ok(laid) = formatted(text, options) else {
        return Vec::new();
    };
    let mut old_starts = vec![0];
    old_starts.extend(
        text.bytes()
            .enumerate()
            .filter(|&(_, byte)| byte == b'\n')
            .map(|(offset, _)| offset + 1),
    );
    debug_assert_eq!(old_starts.len(), laid.line_starts.len());
    let count = old_starts.len().min(laid.line_starts.len());
    let mut edits = Vec::new();
    for line in lines.start..lines.end.min(count) {
        let old_range = old_starts[line]..old_starts.get(line + 1).copied().unwrap_or(text.len());
        let new_end = laid
            .line_starts
            .get(line + 1)
            .copied()
            .unwrap_or(laid.text.len());
        let old = &text[old_range.clone()];
        let new = &laid.text[laid.line_starts[line]..new_end];
        if old == new {
            continue;
        }
        let (prefix, suffix) = common_ends(old, new);
        edits.push(TextEdit {
            range: old_range.start + prefix..old_range.end - suffix,
            new_text: new[prefix..new.len() - suffix].to_owned(),
        });
    }
    edits
}

/// The lengths of the longest common prefix and suffix of `a` and `b` (not overlapping, on
/// character boundaries).
fn common_ends(a: &str, b: &str) -> (usize, usize) {
    let (a_bytes, b_bytes) = (a.as_bytes(), b.as_bytes());
    let mut prefix = a_bytes
        .iter()
        .zip(b_bytes)
        .take_while(|(x, y)| x == y)
        .count();
    while !(a.is_char_boundary(prefix) && b.is_char_boundary(prefix)) {
        prefix -= 1;
    }
    let limit = a.len().min(b.len()) - prefix;
    let mut suffix = a_bytes
        .iter()
        .rev()
        .zip(b_bytes.iter().rev())
        .take(limit)
        .take_while(|(x, y)| x == y)
        .count();
    while !(a.is_char_boundary(a.len() - suffix) && b.is_char_boundary(b.len() - suffix)) {
        suffix -= 1;
    }
    (prefix, suffix)
}

/// The line end most lines of `text` use: CRLF if more lines end with it than with a bare LF.
fn majority_newline(text: &str) -> &'static str {
    let lf = text.bytes().filter(|&byte| byte == b'\n').count();
    let crlf = text.matches("\r\n").count();
    if crlf * 2 > lf { "\r\n" } else { "\n" }
}

const BOM: &str = "\u{feff}";

/// Formats and checks `text`.
fn formatted(text: &str, options: &FormatOptions) -> Result<layout::Laid, FormatError> {
    let body = text.strip_prefix(BOM).unwrap_or(text);
    let bom = &text[..text.len() - body.len()];
    let tokens = lex::tokenize(body);
    let facts = syntax_facts(&parse::parse(body));
    let mut laid = layout::layout(body, &tokens, options, majority_newline(body), &facts);
    if !bom.is_empty() {
        laid.text.insert_str(0, bom);
        for start in laid.line_starts.iter_mut().skip(1) {
            *start += bom.len();
        }
    }
    verify::same_meaning(text, &laid.text).map_err(|message| FormatError { message })?;
    Ok(laid)
}

/// The statement ends and reference `&`s of a parse without errors.
fn syntax_facts(tree: &Tree) -> SyntaxFacts {
    let mut facts = SyntaxFacts::default();
    if tree.root_node().has_error() {
        return facts;
    }
    facts.clean = true;
    let mut cursor = tree.walk();
    loop {
        let node = cursor.node();
        match node.kind() {
            "declaration" | "template_parameter" => {
                if let Some(reference) = node.child_by_field_name("reference") {
                    facts.references.insert(reference.start_byte());
                }
                if node.kind() == "declaration" {
                    facts.statement_ends.insert(node.end_byte());
                }
            }
            "assignment"
            | "var_member"
            | "class_template_definition"
            | "macro_statement"
            | "empty_statement" => {
                facts.statement_ends.insert(node.end_byte());
            }
            _ => {}
        }
        if cursor.goto_first_child() {
            continue;
        }
        loop {
            if cursor.goto_next_sibling() {
                break;
            }
            if !cursor.goto_parent() {
                return facts;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(text: &str) -> String {
        let options = FormatOptions::default();
        let once = try_format(text, &options).expect("the safety check passes");
        assert_eq!(format(&once, &options), once, "idempotent on {text:?}");
        once
    }

    #[test]
    fn indents_and_spaces_a_small_model() {
        assert_eq!(
            fmt("Main={\nAnyVar a=1 ;AnyVar b=2;\nAnyFolder& F=.X;\n};\n"),
            "Main = {\n  AnyVar a = 1;\n  AnyVar b = 2;\n  AnyFolder &F = .X;\n};\n"
        );
    }

    #[test]
    fn edits_cover_only_changed_lines() {
        let text = "A = {\nx=1;\n  y = 2;\n};";
        let edits = format_edits(text, &FormatOptions::default());
        assert_eq!(
            edits,
            [TextEdit {
                range: 6..8,
                new_text: "  x = ".into()
            }]
        );
        assert_eq!(format_range(text, 12..14, &FormatOptions::default()), []);
        assert_eq!(format_range(text, 6..6, &FormatOptions::default()).len(), 1);
    }
}
