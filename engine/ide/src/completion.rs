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
#[cfg(test)]
mod tests;

use std::collections::HashSet;
use std::ops::Range;

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::{
    Catalog, ClassInfo, MemberInfo, MemberKind, ReferenceSlot, ValueShape, catalog,
};
use anyscript_model::model::{Model, ObjectId, ObjectKind, ast};
use anyscript_model::preprocess::NO_EXPANSION;
use anyscript_syntax::source::{
    FileId, FileProvider, is_absolute, join_path, normalize_path, parent_dir,
};

pub use context::{
    CursorContext, Head, Lhs, OpenBody, PathDirective, PathPrefix, Spot, context_at,
};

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

// -------------------------------------------------------------------------------------- scope

/// One frame of the scope chain: the object (references followed) and its class, either of
/// which may be unknown.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
struct Scope {
    object: Option<ObjectId>,
    class: Option<String>,
}

fn scope_of(model: &Model, id: ObjectId) -> Scope {
    Scope {
        object: Some(id),
        class: object_class(model, id),
    }
}

/// The class of an object, references followed; `None` when not known.
fn object_class(model: &Model, id: ObjectId) -> Option<String> {
    let target = model.follow(id, catalog()).unwrap_or(id);
    let class = &model.object(target).class;
    (!class.is_empty()).then(|| class.to_string())
}

fn global_object(model: &Model) -> ObjectId {
    model.object(model.root()).parent.unwrap_or(model.root())
}

/// The frames from the file level to the innermost open body at the cursor.
fn scope_chain(input: &CompletionInput<'_>, context: &CursorContext) -> Vec<Scope> {
    let (Some(analysis), Some(file)) = (input.analysis, input.file) else {
        let mut chain = vec![Scope::default()];
        chain.extend(context.bodies.iter().map(|body| Scope {
            object: None,
            class: lexical_class(None, body),
        }));
        return chain;
    };
    let analysed: &str = &analysis.file(file).text;
    let common = common_prefix(analysed, input.text);
    for depth in (0..context.bodies.len()).rev() {
        let body = &context.bodies[depth];
        if body.open >= common {
            continue;
        }
        if let Some(chain) = unit_scope_after_brace(analysis, file, body.open) {
            return extend_by_names(analysis, chain, &context.bodies[depth + 1..]);
        }
    }
    let top = file_top_scope(analysis, file);
    extend_by_names(analysis, top, &context.bodies)
}

fn common_prefix(a: &str, b: &str) -> usize {
    a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count()
}

/// The class of a body from the buffer alone; a class template stands for its instance class.
fn lexical_class(analysis: Option<&Analysis>, body: &OpenBody) -> Option<String> {
    let class = body.class.clone()?;
    if catalog().class(&class).is_some() {
        return Some(class);
    }
    let template = analysis?
        .unit
        .templates
        .iter()
        .find(|template| template.name == class);
    Some(template.map_or(class, |template| template.class.clone()))
}

/// The scope chain just inside the body whose `{` is at `open` in `file`, from the unit.
fn unit_scope_after_brace(analysis: &Analysis, file: FileId, open: usize) -> Option<Vec<Scope>> {
    let unit = &analysis.unit;
    unit.unit_offsets(file, open)
        .into_iter()
        .filter(|&u| unit.text.as_bytes().get(u) == Some(&b'{'))
        .find_map(|u| {
            let (chain, innermost) = unit_scope(analysis, u + 1);
            (innermost == Some(u)).then_some(chain)
        })
}

/// The scope chain where the file's text starts in the unit: the include site's.
fn file_top_scope(analysis: &Analysis, file: FileId) -> Vec<Scope> {
    let model = &analysis.model;
    if file == analysis.unit.main {
        return vec![scope_of(model, global_object(model))];
    }
    let first = analysis
        .unit
        .map
        .entries()
        .iter()
        .find(|entry| entry.file == file && entry.expansion == NO_EXPANSION);
    match first {
        Some(entry) => unit_scope(analysis, entry.unit_start as usize).0,
        None => vec![Scope::default()],
    }
}

/// The scope chain at unit offset `u`, and the start of the innermost body that holds it.
fn unit_scope(analysis: &Analysis, u: usize) -> (Vec<Scope>, Option<usize>) {
    let model = &analysis.model;
    let text = analysis.unit.text.as_str();
    let mut chain = vec![scope_of(model, global_object(model))];
    let mut innermost = None;
    let mut node = analysis.tree.root_node();
    loop {
        let mut cursor = node.walk();
        let child = node
            .named_children(&mut cursor)
            .find(|child| child.start_byte() < u && u < child.end_byte());
        let Some(child) = child else {
            break;
        };
        match child.kind() {
            "declaration" | "assignment" => {
                let Some(value) = child
                    .child_by_field_name("value")
                    .filter(|value| value.kind() == "body")
                    .filter(|value| value.start_byte() < u && u < value.end_byte())
                else {
                    break;
                };
                if child.kind() == "declaration" {
                    let name = child
                        .child_by_field_name("name")
                        .map(|name| ast::name_text(name, text));
                    let parent = chain.last().and_then(|scope| scope.object);
                    let found = parent
                        .zip(name)
                        .and_then(|(parent, name)| model.child(parent, &name));
                    chain.push(found.map_or_else(Scope::default, |id| scope_of(model, id)));
                } else {
                    let left = child.child_by_field_name("left");
                    match left.map(|left| (left.kind(), left)) {
                        Some(("identifier" | "concatenated_identifier", left)) => {
                            let name = ast::name_text(left, text);
                            walk_reopen(model, &mut chain, 0, &[name]);
                        }
                        Some(("path" | "scoped_path", left)) => {
                            let (dots, segments) = ast::split_path(
                                text.get(left.byte_range()).unwrap_or(""),
                                left.start_byte() as u32,
                            );
                            let names: Vec<String> =
                                segments.into_iter().map(|segment| segment.name).collect();
                            walk_reopen(model, &mut chain, dots, &names);
                        }
                        _ => chain.push(Scope::default()),
                    }
                }
                innermost = Some(value.start_byte());
                node = value;
            }
            "class_template_definition" => {
                chain.push(Scope::default());
                innermost = child
                    .child_by_field_name("body")
                    .map(|body| body.start_byte());
                break;
            }
            _ => node = child,
        }
    }
    (chain, innermost)
}

/// Follows a re-open's path as the model builder does: each dot climbs a frame, `Main` adds the
/// root, each name adds the frame of its (followed) object.
fn walk_reopen(model: &Model, chain: &mut Vec<Scope>, dots: u32, segments: &[String]) {
    let keep = chain.len().saturating_sub(dots as usize).max(1);
    chain.truncate(keep);
    for name in segments {
        if name == "Main" {
            chain.push(scope_of(model, model.root()));
            continue;
        }
        let parent = chain.last().cloned().unwrap_or_default();
        chain.push(step(model, &parent, name));
    }
}

/// The scope reached from `parent` by the name `name`: a child object, else a member the
/// catalog knows.
fn step(model: &Model, parent: &Scope, name: &str) -> Scope {
    if let Some(object) = parent.object
        && let Some(child) = model.child(object, name)
    {
        let target = model.follow(child, catalog()).unwrap_or(child);
        return scope_of(model, target);
    }
    Scope {
        object: None,
        class: parent
            .class
            .as_deref()
            .and_then(|class| member_class(class, name)),
    }
}

/// The class of the member `name` of `class`, if it is a class-typed member.
fn member_class(class: &str, name: &str) -> Option<String> {
    catalog()
        .member(class, name)
        .and_then(|found| found.member.class_name())
        .map(str::to_owned)
}

/// Extends a chain with the bodies the buffer opened after it, by name.
fn extend_by_names(analysis: &Analysis, mut chain: Vec<Scope>, bodies: &[OpenBody]) -> Vec<Scope> {
    let model = &analysis.model;
    for body in bodies {
        match &body.head {
            Head::Declaration { name, .. } => {
                let parent = chain.last().and_then(|scope| scope.object);
                let found = parent.and_then(|parent| model.child(parent, name));
                let lexical = lexical_class(Some(analysis), body);
                chain.push(match found {
                    Some(id) => {
                        let mut scope = scope_of(model, id);
                        scope.class = scope.class.or(lexical);
                        scope
                    }
                    None => Scope {
                        object: None,
                        class: lexical,
                    },
                });
            }
            Head::Reopen { segments } => walk_reopen(model, &mut chain, 0, segments),
            Head::Template { .. } | Head::Unknown => chain.push(Scope {
                object: None,
                class: lexical_class(Some(analysis), body),
            }),
        }
    }
    chain
}

/// Where a typed path leads from the chain: `None` if it climbs past the top or a name does
/// not resolve.
fn resolve_prefix(
    analysis: Option<&Analysis>,
    chain: &[Scope],
    dots: u32,
    segments: &[String],
) -> Option<Scope> {
    let mut rest = segments;
    let mut current = if dots == 0 && segments.first().is_some_and(|first| first == "Main") {
        rest = &segments[1..];
        let model = &analysis?.model;
        scope_of(model, model.root())
    } else {
        let index = chain.len().checked_sub(1 + dots as usize)?;
        chain[index].clone()
    };
    for name in rest {
        current = match analysis {
            Some(analysis) if name == "Main" => scope_of(&analysis.model, analysis.model.root()),
            Some(analysis) => step(&analysis.model, &current, name),
            None => Scope {
                object: None,
                class: current
                    .class
                    .as_deref()
                    .and_then(|class| member_class(class, name)),
            },
        };
        if current.object.is_none() && current.class.is_none() {
            return None;
        }
    }
    Some(current)
}

// ------------------------------------------------------------------------------ statement spot

fn statement(
    out: &mut Out,
    input: &CompletionInput<'_>,
    context: &CursorContext,
    chain: &[Scope],
    catalog: &Catalog,
) {
    let path = &context.path;
    if !path.is_plain() {
        if let Some(target) = resolve_prefix(input.analysis, chain, path.dots, &path.segments) {
            names_of(out, input.analysis, &target, Listing::Assignable, "10");
        }
        return;
    }
    let scope = chain.last().cloned().unwrap_or_default();
    if let Some(class) = scope.class.as_deref() {
        let assigned = assigned_members(input.analysis, &scope, context);
        members_to_assign(out, class, &assigned, catalog);
        reference_slots(out, class, catalog);
    }
    // Objects to re-open.
    if let (Some(analysis), Some(object)) = (input.analysis, scope.object) {
        let model = &analysis.model;
        for &child in &model.object(object).children {
            let entry = model.object(child);
            let folder = object_class(model, child)
                .and_then(|class| {
                    catalog
                        .canonical_class(&class)
                        .map(|(info, _)| info.folder_like)
                })
                .unwrap_or(entry.has_body);
            if entry.kind == ObjectKind::Member || !(folder || entry.kind == ObjectKind::Root) {
                continue;
            }
            out.push(object_item(analysis, child, "30"));
        }
    } else if context.bodies.is_empty() {
        out.push(
            Item::new("Main", CompletionKind::Object, "30")
                .detail("AnyFolder Main")
                .snippet("Main = {\n  $0\n};".to_owned()),
        );
    }
    classes(out, catalog);
    if let Some(analysis) = input.analysis {
        for template in &analysis.unit.templates {
            let params: Vec<&String> = template
                .params
                .iter()
                .filter(|param| param.as_str() != "__CLASS__")
                .collect();
            let arguments: Vec<String> = params
                .iter()
                .enumerate()
                .map(|(i, param)| format!("{param} = ${{{}:<{param}>}}", i + 2))
                .collect();
            let snippet = format!(
                "{} ${{1:<ObjectName>}}({}) = {{\n  $0\n}};",
                template.name,
                arguments.join(", ")
            );
            out.push(
                Item::new(template.name.clone(), CompletionKind::Class, "22")
                    .detail(format!("class template ({})", template.class))
                    .snippet(snippet),
            );
        }
    }
    macros(out, input, context, "40");
}

/// The members of the scope object that already have a value: in the model (assigned or
/// re-opened anywhere) and in the buffer's body.
fn assigned_members(
    analysis: Option<&Analysis>,
    scope: &Scope,
    context: &CursorContext,
) -> HashSet<String> {
    let mut assigned: HashSet<String> = context.assigned.iter().cloned().collect();
    if let (Some(analysis), Some(object)) = (analysis, scope.object) {
        let model = &analysis.model;
        for &child in &model.object(object).children {
            let entry = model.object(child);
            if !entry.values.is_empty() || !entry.reopened.is_empty() {
                assigned.insert(entry.name.to_string());
            }
        }
    }
    assigned
}

fn members_to_assign(out: &mut Out, class: &str, assigned: &HashSet<String>, catalog: &Catalog) {
    let Some((info, _)) = catalog.canonical_class(class) else {
        return;
    };
    for (declared_in, member) in catalog.members(&info.name) {
        if member.kind == MemberKind::Output || member.deprecated.is_some() {
            continue;
        }
        let done = assigned.contains(&member.name);
        let group = match (done, member.kind) {
            (true, _) => "19",
            (false, MemberKind::Obligatory) => "10",
            (false, MemberKind::Optional) => "11",
            (false, _) => "12",
        };
        let insert = if member.kind == MemberKind::Subobject {
            member.name.clone()
        } else {
            format!(
                "{} = {};$0",
                member.name,
                member_placeholder(member, 1, catalog)
            )
        };
        let mut detail = format!("{} {}", member.kind.as_str(), member.ty);
        if let Some(default) = &member.default {
            detail.push_str(&format!(" = {default}"));
        }
        if done {
            detail.push_str(" (assigned)");
        }
        out.push(
            Item::new(member.name.clone(), CompletionKind::Member, group)
                .detail(detail)
                .snippet(insert)
                .key(format!("member:{}:{}", declared_in.name, member.name)),
        );
    }
}

/// The reference slots of a class: its own and its bases', except that a class with slots of
/// its own takes no measures from a base (a joint connects frames, though its base
/// `AnyKinMeasureOrg` is made of measures).
fn slots_of<'c>(class: &str, catalog: &'c Catalog) -> Vec<(&'c ClassInfo, &'c ReferenceSlot)> {
    let mut slots: Vec<(&ClassInfo, &ReferenceSlot)> = Vec::new();
    for declared_in in catalog.ancestors(class) {
        let nearer_has_slots = !slots.is_empty();
        for slot in &declared_in.reference_slots {
            if nearer_has_slots && slot.class == "AnyKinMeasure" {
                continue;
            }
            if slots.iter().any(|(_, seen)| seen.name == slot.name) {
                continue;
            }
            slots.push((declared_in, slot));
        }
    }
    slots
}

fn reference_slots(out: &mut Out, class: &str, catalog: &Catalog) {
    for (declared_in, slot) in slots_of(class, catalog) {
        let label = format!("{} &… ({})", slot.class, slot.name);
        let max = slot.max.map_or("n".to_owned(), |max| max.to_string());
        let snippet = format!(
            "{} &${{1:<Insert name0>}} = ${{2:<Insert object reference (or full object definition)>}};",
            slot.class
        );
        let mut item = Item::new(label, CompletionKind::Snippet, "13")
            .detail(format!("reference slot, {}..{max}", slot.min))
            .snippet(snippet)
            .key(format!("slot:{}:{}", declared_in.name, slot.name));
        item.filter_text = Some(slot.class.clone());
        out.push(item);
    }
}

fn classes(out: &mut Out, catalog: &Catalog) {
    for class in catalog.classes() {
        if class.synthetic {
            continue;
        }
        let (info, old) = catalog
            .canonical_class(&class.name)
            .unwrap_or((class, None));
        let mut item = if info.r#abstract {
            Item::new(class.name.clone(), CompletionKind::Class, "21")
                .detail("abstract: a reference type")
                .snippet(format!(
                    "{} &${{1:<ObjectName>}} = ${{2:<Insert object reference>}};",
                    class.name
                ))
        } else {
            Item::new(class.name.clone(), CompletionKind::Class, "20")
                .detail(first_sentence(&info.description))
                .snippet(class_snippet_named(&class.name, info, catalog))
        };
        item = item.key(format!("class:{}", class.name));
        if old.is_some() {
            item.group = "29";
            item.deprecated = true;
            item.detail = Some(format!("deprecated: use {}", info.name));
        }
        out.push(item);
    }
}

fn first_sentence(text: &str) -> String {
    let end = text.find(". ").map_or(text.len(), |end| end + 1);
    text[..end].to_owned()
}

/// The class inserter's template of `class` as a snippet: `<ObjectName>` first, then the
/// obligatory members as tab stops, the optional ones as commented lines with their defaults,
/// and the reference slots.
pub fn class_snippet(class: &ClassInfo, catalog: &Catalog) -> String {
    let (info, _) = catalog
        .canonical_class(&class.name)
        .unwrap_or((class, None));
    class_snippet_named(&class.name, info, catalog)
}

fn class_snippet_named(name: &str, info: &ClassInfo, catalog: &Catalog) -> String {
    if let Some(shape) = &info.value_class {
        return format!(
            "{name} ${{1:<ObjectName>}} = ${{2:{}}};",
            escape_placeholder(&shape_sample(shape, catalog))
        );
    }
    let members = catalog.members(&info.name);
    let mut lines = Vec::new();
    let mut stop = 2;
    for (_, member) in &members {
        if member.kind == MemberKind::Obligatory && member.deprecated.is_none() {
            lines.push(format!(
                "  {} = {};",
                member.name,
                member_placeholder(member, stop, catalog)
            ));
            stop += 1;
        }
    }
    for (_, member) in &members {
        if member.kind == MemberKind::Optional && member.deprecated.is_none() {
            let value = member
                .default
                .clone()
                .unwrap_or_else(|| format!("<{}>", member.ty.trim_start_matches("enum:")));
            lines.push(format!("  //{} = {};", member.name, escape_text(&value)));
        }
    }
    for (_, slot) in slots_of(&info.name, catalog) {
        let count = slot.min.max(1);
        for index in 0..count {
            let line = format!(
                "{} &${{{stop}:<Insert name{index}>}} = ${{{}:<Insert object reference (or full object definition)>}};",
                slot.class,
                stop + 1
            );
            stop += 2;
            if slot.min == 0 {
                lines.push(format!("  //{line}"));
            } else {
                lines.push(format!("  {line}"));
            }
        }
        if slot.max.is_none_or(|max| max > count) {
            lines.push("  //You can make any number of these objects!".to_owned());
        }
    }
    if lines.is_empty() {
        lines.push("  $0".to_owned());
    }
    format!("{name} ${{1:<ObjectName>}} = {{\n{}\n}};", lines.join("\n"))
}

/// The value a member's snippet offers at tab stop `stop`: its default, a choice of its
/// enumeration's values, or a sample of its type.
fn member_placeholder(member: &MemberInfo, stop: usize, catalog: &Catalog) -> String {
    let values = member_values(member, catalog);
    if let Some(values) = values
        && !values.is_empty()
    {
        // The default first.
        let mut ordered: Vec<&str> = Vec::new();
        if let Some(default) = member.default.as_deref()
            && values.iter().any(|value| value == default)
        {
            ordered.push(default);
        }
        ordered.extend(
            values
                .iter()
                .map(String::as_str)
                .filter(|value| Some(*value) != member.default.as_deref()),
        );
        let choices: Vec<String> = ordered.iter().map(|value| escape_choice(value)).collect();
        return format!("${{{stop}|{}|}}", choices.join(","));
    }
    let text = member.default.clone().unwrap_or_else(|| {
        catalog
            .class(&member.ty)
            .and_then(|class| class.value_class.as_ref())
            .map(|shape| shape_sample(shape, catalog))
            .unwrap_or_else(|| format!("<{}>", member.ty))
    });
    format!("${{{stop}:{}}}", escape_placeholder(&text))
}

/// The enumeration values a member takes, if it takes one.
fn member_values<'c>(member: &MemberInfo, catalog: &'c Catalog) -> Option<&'c [String]> {
    if let Some(name) = member.enumeration() {
        return catalog.enumeration(name);
    }
    let shape = catalog.class(&member.ty)?.value_class.as_ref()?;
    shape_values(shape, catalog)
}

fn shape_values<'c>(shape: &ValueShape, catalog: &'c Catalog) -> Option<&'c [String]> {
    match shape {
        ValueShape::Switch => catalog.enumeration("OnOff"),
        ValueShape::Enum(name) => catalog.enumeration(name),
        _ => None,
    }
}

/// A value of the shape, to fill a template.
fn shape_sample(shape: &ValueShape, catalog: &Catalog) -> String {
    match shape {
        ValueShape::Scalar | ValueShape::Any => "0.0".to_owned(),
        ValueShape::Vec3 => "{0.0, 0.0, 0.0}".to_owned(),
        ValueShape::Vec4 => "{0.0, 0.0, 0.0, 0.0}".to_owned(),
        ValueShape::Mat33 => "{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}".to_owned(),
        ValueShape::Vector => "{0.0}".to_owned(),
        ValueShape::Matrix => "{{0.0}}".to_owned(),
        ValueShape::Int => "0".to_owned(),
        ValueShape::IntArray => "{0}".to_owned(),
        ValueShape::Switch => "Off".to_owned(),
        ValueShape::String => "\"\"".to_owned(),
        ValueShape::StringArray => "{\"\"}".to_owned(),
        ValueShape::Pointer => "&<Insert object reference>".to_owned(),
        ValueShape::PointerArray => "{&<Insert object reference>}".to_owned(),
        ValueShape::Enum(name) => catalog
            .enumeration(name)
            .and_then(|values| values.first().cloned())
            .unwrap_or_default(),
    }
}

// ---------------------------------------------------------------------------------- value spot

#[allow(clippy::too_many_arguments)]
fn value(
    out: &mut Out,
    input: &CompletionInput<'_>,
    context: &CursorContext,
    chain: &[Scope],
    lhs: &Lhs,
    reference: bool,
    catalog: &Catalog,
) {
    let path = &context.path;
    if !path.is_plain() {
        if let Some(target) = resolve_prefix(input.analysis, chain, path.dots, &path.segments) {
            names_of(out, input.analysis, &target, Listing::Readable, "10");
        }
        return;
    }
    let scope = chain.last().cloned().unwrap_or_default();
    // The assigned member's enumeration first: `Axis = ` offers x, y, z.
    if let Some(values) = expected_values(lhs, &scope, catalog) {
        for (index, value) in values.iter().enumerate() {
            let mut item = Item::new(value.clone(), CompletionKind::Constant, "00")
                .key(format!("constant:{value}"));
            item.order = Some(format!("{index:04}"));
            if let Some(constant) = catalog.constant(value) {
                item = item.detail(first_sentence(&constant.description));
            }
            out.push(item);
        }
    }
    if chain.len() > 1 || scope.object.is_some() {
        names_of(out, input.analysis, &scope, Listing::Readable, "10");
    }
    out.push(
        Item::new("Main", CompletionKind::Object, "12")
            .detail("AnyFolder Main")
            .docs("The root of the model: `Main.` starts an absolute name.".to_owned()),
    );
    if reference && let Some(analysis) = input.analysis {
        let expected = match lhs {
            Lhs::Declaration {
                class,
                reference: true,
            } => Some(class.as_str()),
            _ => None,
        };
        absolute_names(out, analysis, expected, catalog);
    }
    macros(out, input, context, "20");
    for function in catalog.functions() {
        out.push(
            Item::new(function.name.clone(), CompletionKind::Function, "30")
                .detail(function.signature.clone())
                .snippet(call_snippet(
                    &function.name,
                    &function.signature,
                    function.min_args,
                ))
                .key(format!("function:{}", function.name)),
        );
    }
    for constant in catalog.constants() {
        let detail = match (&constant.value, &constant.enumeration) {
            (_, Some(enumeration)) => format!("{enumeration} value"),
            (Some(value), None) => format!("= {value}"),
            (None, None) => "constant".to_owned(),
        };
        out.push(
            Item::new(constant.name.clone(), CompletionKind::Constant, "31")
                .detail(detail)
                .key(format!("constant:{}", constant.name)),
        );
    }
    for (enumeration, values) in catalog.enumerations() {
        for value in values {
            if catalog.constant(value).is_none() {
                out.push(
                    Item::new(value.clone(), CompletionKind::Constant, "31")
                        .detail(format!("{enumeration} value")),
                );
            }
        }
    }
}

/// The enumeration values the left side takes (its member's enumeration, `On`/`Off` for a
/// switch).
fn expected_values<'c>(lhs: &Lhs, scope: &Scope, catalog: &'c Catalog) -> Option<&'c [String]> {
    match lhs {
        Lhs::Assign { segments } => {
            let class = scope.class.as_deref()?;
            let members = catalog.member_path(class, &segments.join(".")).ok()?;
            member_values(members.last()?.member, catalog)
        }
        Lhs::Declaration {
            class,
            reference: false,
        } => {
            let (info, _) = catalog.canonical_class(class)?;
            shape_values(info.value_class.as_ref()?, catalog)
        }
        _ => None,
    }
}

/// A call snippet from a signature: `RotMat(angle, axis)` gives `RotMat(${1:angle}, ${2:axis})`;
/// optional arguments (`[, p]`) and `...` are left out.
fn call_snippet(name: &str, signature: &str, min_args: u32) -> String {
    let first = signature.split(" or ").next().unwrap_or(signature);
    let inside = first
        .find('(')
        .and_then(|open| {
            first
                .rfind(')')
                .map(|close| &first[open + 1..close.max(open + 1)])
        })
        .unwrap_or("");
    let required = inside.split('[').next().unwrap_or("");
    let params: Vec<&str> = required
        .split(',')
        .map(str::trim)
        .filter(|param| !param.is_empty() && *param != "...")
        .take(min_args as usize)
        .collect();
    if params.is_empty() {
        return format!("{name}($1)");
    }
    let stops: Vec<String> = params
        .iter()
        .enumerate()
        .map(|(i, param)| format!("${{{}:{}}}", i + 1, escape_placeholder(param)))
        .collect();
    format!("{name}({})", stops.join(", "))
}

/// Absolute names of the model's objects, for a spot that expects a reference (of class
/// `expected`, if known).
fn absolute_names(out: &mut Out, analysis: &Analysis, expected: Option<&str>, catalog: &Catalog) {
    let model = &analysis.model;
    let expected = expected.filter(|class| catalog.class(class).is_some());
    let mut count = 0;
    for (index, object) in model.objects().iter().enumerate() {
        if !matches!(object.kind, ObjectKind::Declared | ObjectKind::Root) {
            continue;
        }
        let id = ObjectId(index as u32);
        if let Some(expected) = expected {
            let compatible = object_class(model, id).is_none_or(|class| {
                catalog.class(&class).is_none() || catalog.is_subclass_of(&class, expected)
            });
            if !compatible {
                continue;
            }
        }
        let name = model.absolute_name(id);
        if !out.accepts(&name) {
            continue;
        }
        if count >= MAX_ABSOLUTE_NAMES {
            out.incomplete = true;
            break;
        }
        count += 1;
        let mut item = Item::new(name.clone(), CompletionKind::Object, "15")
            .detail(object.class.to_string())
            .docs(object_docs(analysis, id));
        item.filter_text = Some(name);
        out.push(item);
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Listing {
    /// Left sides: no read-only outputs.
    Assignable,
    /// Values: everything.
    Readable,
}

/// The names of what `target` holds: its objects, then the members of its class that the model
/// does not hold as objects.
fn names_of(
    out: &mut Out,
    analysis: Option<&Analysis>,
    target: &Scope,
    listing: Listing,
    group: &'static str,
) {
    let catalog = catalog();
    let mut listed: HashSet<String> = HashSet::new();
    if let (Some(analysis), Some(object)) = (analysis, target.object) {
        let model = &analysis.model;
        let object = model.follow(object, catalog).unwrap_or(object);
        for &child in &model.object(object).children {
            let entry = model.object(child);
            if entry.name.is_empty() {
                continue;
            }
            listed.insert(entry.name.to_string());
            if entry.kind == ObjectKind::Member {
                continue;
            }
            out.push(object_item(analysis, child, group));
        }
    }
    let Some(class) = target.class.as_deref() else {
        return;
    };
    let Some((info, _)) = catalog.canonical_class(class) else {
        return;
    };
    for (declared_in, member) in catalog.members(&info.name) {
        if member.deprecated.is_some()
            || (listing == Listing::Assignable && member.kind == MemberKind::Output)
            || (listed.contains(&member.name) && !member_is_listed_member(analysis, target, member))
        {
            continue;
        }
        out.push(
            Item::new(member.name.clone(), CompletionKind::Member, "11")
                .detail(format!("{} {}", member.kind.as_str(), member.ty))
                .key(format!("member:{}:{}", declared_in.name, member.name)),
        );
    }
}

/// Whether the model holds `member` of `target` only as a member object (then the catalog item
/// stands for it).
fn member_is_listed_member(
    analysis: Option<&Analysis>,
    target: &Scope,
    member: &MemberInfo,
) -> bool {
    let (Some(analysis), Some(object)) = (analysis, target.object) else {
        return false;
    };
    let model = &analysis.model;
    let object = model.follow(object, catalog()).unwrap_or(object);
    model
        .child(object, &member.name)
        .is_some_and(|child| model.object(child).kind == ObjectKind::Member)
}

fn object_item(analysis: &Analysis, id: ObjectId, group: &'static str) -> Item {
    let model = &analysis.model;
    let entry = model.object(id);
    let class = object_class(model, id).unwrap_or_default();
    let detail = if entry.kind == ObjectKind::Reference {
        format!("&{} {}", entry.class, entry.name)
    } else {
        format!("{class} {}", entry.name)
    };
    Item::new(entry.name.to_string(), CompletionKind::Object, group)
        .detail(detail)
        .docs(object_docs(analysis, id))
}

fn object_docs(analysis: &Analysis, id: ObjectId) -> String {
    let model = &analysis.model;
    let entry = model.object(id);
    let target = model.follow(id, catalog()).unwrap_or(id);
    let mut text = format!(
        "```anyscript\n{} {}{}\n```",
        entry.class,
        if entry.kind == ObjectKind::Reference {
            "&"
        } else {
            ""
        },
        model.absolute_name(id)
    );
    if target != id {
        text.push_str(&format!("\n\nrefers to `{}`", model.absolute_name(target)));
    }
    if let Some(class) = object_class(model, id)
        .and_then(|class| catalog().canonical_class(&class).map(|(info, _)| info))
    {
        text.push_str("\n\n");
        text.push_str(&class.description);
    }
    text
}

// --------------------------------------------------------------------------------- preprocessor

/// `#define` and `#path` names: the model's (active ones) and the buffer's.
fn macros(
    out: &mut Out,
    input: &CompletionInput<'_>,
    context: &CursorContext,
    group: &'static str,
) {
    if let Some(analysis) = input.analysis {
        for info in &analysis.unit.macros {
            let insert = call_macro(&info.name, info.params.as_deref());
            out.push(
                Item::new(info.name.clone(), CompletionKind::Macro, group)
                    .detail(macro_detail(&info.name, info.params.as_deref(), &info.body))
                    .snippet(insert),
            );
        }
        for info in &analysis.unit.paths {
            out.push(
                Item::new(info.name.clone(), CompletionKind::Macro, group)
                    .detail(format!("#path {} \"{}\"", info.name, info.value)),
            );
        }
    }
    for define in &context.defines {
        let detail = if define.is_path {
            format!("#path {} {}", define.name, define.value)
        } else {
            macro_detail(&define.name, define.params.as_deref(), &define.value)
        };
        out.push(
            Item::new(define.name.clone(), CompletionKind::Macro, group)
                .detail(detail)
                .snippet(call_macro(&define.name, define.params.as_deref())),
        );
    }
}

fn macro_detail(name: &str, params: Option<&[String]>, body: &str) -> String {
    match params {
        Some(params) => format!("#define {name}({}) {body}", params.join(", ")),
        None => format!("#define {name} {body}"),
    }
    .trim_end()
    .to_owned()
}

fn call_macro(name: &str, params: Option<&[String]>) -> String {
    match params {
        Some(params) if !params.is_empty() => {
            let stops: Vec<String> = params
                .iter()
                .enumerate()
                .map(|(i, param)| format!("${{{}:{}}}", i + 1, escape_placeholder(param)))
                .collect();
            format!("{name}({})", stops.join(", "))
        }
        Some(_) => format!("{name}()"),
        None => name.to_owned(),
    }
}

/// The path names `<NAME>` may use: the model's, the buffer's, and AnyBody's built-ins.
fn path_names(input: &CompletionInput<'_>, context: &CursorContext) -> Vec<(String, String)> {
    let mut names: Vec<(String, String)> = Vec::new();
    if let Some(analysis) = input.analysis {
        for info in &analysis.unit.paths {
            names.push((info.name.clone(), info.value.clone()));
        }
    }
    let dir = parent_dir(input.path).to_owned();
    for define in context.defines.iter().filter(|define| define.is_path) {
        let value = define.value.trim().trim_matches('"');
        let expanded = expand_path_names(value, &names);
        let resolved = if is_absolute(&normalize_path(&expanded)) {
            normalize_path(&expanded)
        } else {
            join_path(&dir, &expanded)
        };
        names.push((define.name.clone(), resolved));
    }
    if input.analysis.is_none() {
        names.push(("ANYBODY_PATH_MAINFILEDIR".to_owned(), dir.clone()));
        names.push(("ANYBODY_PATH_MAINFILE".to_owned(), input.path.to_owned()));
    }
    let mut seen = HashSet::new();
    names.retain(|(name, _)| seen.insert(name.clone()));
    names
}

fn expand_path_names(text: &str, names: &[(String, String)]) -> String {
    let mut out = text.to_owned();
    for (name, value) in names {
        out = out.replace(&format!("<{name}>"), value);
    }
    out
}

fn path_string(
    out: &mut Out,
    input: &CompletionInput<'_>,
    context: &CursorContext,
    directive: PathDirective,
    written: &str,
    start: usize,
    offset: usize,
) {
    let names = path_names(input, context);
    // `<ANY|`: a path name being typed.
    if let Some(open) = written.rfind('<')
        && !written[open..].contains('>')
    {
        out.replace = start + open..offset;
        out.partial = written[open..].to_owned();
        for (name, value) in &names {
            out.push(
                Item::new(format!("<{name}>"), CompletionKind::Macro, "20").detail(value.clone()),
            );
        }
        return;
    }
    let separator = written.rfind(['/', '\\']);
    let (dir_written, partial_start) = match separator {
        Some(index) => (&written[..index], index + 1),
        None => ("", 0),
    };
    out.replace = start + partial_start..offset;
    out.partial = written[partial_start..].to_owned();
    if separator.is_none() {
        for (name, value) in &names {
            out.push(
                Item::new(format!("<{name}>"), CompletionKind::Macro, "20").detail(value.clone()),
            );
        }
    }
    let Some(files) = input.files else {
        return;
    };
    let expanded = expand_path_names(dir_written, &names);
    let dir = if is_absolute(&normalize_path(&expanded)) {
        normalize_path(&expanded)
    } else {
        join_path(parent_dir(input.path), &expanded)
    };
    let Some(mut entries) = files.list_dir(&dir) else {
        return;
    };
    entries.sort();
    for entry in entries {
        if entry.starts_with('.') {
            continue;
        }
        let full = join_path(&dir, &entry);
        if full == input.path {
            continue;
        }
        let is_dir = files.list_dir(&full).is_some();
        if is_dir {
            let mut item = Item::new(entry.clone(), CompletionKind::Folder, "10").detail(full);
            // The separator too: the next name follows at once.
            item.insert_text = format!("{entry}/");
            out.push(item);
        } else if directive == PathDirective::Path || entry.to_ascii_lowercase().ends_with(".any") {
            out.push(Item::new(entry.clone(), CompletionKind::File, "11").detail(full));
        }
    }
}

fn directive_keywords(out: &mut Out) {
    const DIRECTIVES: &[(&str, &str)] = &[
        ("include", "#include \"$1\""),
        ("import", "#import \"$1\""),
        ("define", "#define ${1:NAME} $0"),
        ("undef", "#undef ${1:NAME}"),
        ("path", "#path ${1:NAME} \"$2\""),
        ("if", "#if ${1:condition}\n$0\n#endif"),
        ("ifdef", "#ifdef ${1:NAME}\n$0\n#endif"),
        ("ifndef", "#ifndef ${1:NAME}\n$0\n#endif"),
        ("ifpathexists", "#ifpathexists \"$1\"\n$0\n#endif"),
        ("ifnpathexists", "#ifnpathexists \"$1\"\n$0\n#endif"),
        ("else", "#else"),
        ("endif", "#endif"),
        (
            "class_template",
            "#class_template ${1:Name}($2) {\n  $0\n};",
        ),
        ("var", "#var "),
    ];
    for (word, snippet) in DIRECTIVES {
        let mut item = Item::new(format!("#{word}"), CompletionKind::Snippet, "10")
            .detail("directive")
            .snippet((*snippet).to_owned());
        item.filter_text = Some((*word).to_owned());
        out.push(item);
    }
}

// --------------------------------------------------------------------------- documentation

/// The documentation (markdown) of a completion item's [`CompletionCandidate::doc_key`]:
/// `class:AnySeg`, `member:AnySeg:Mass`, `slot:AnyJoint:frames`, `function:RotMat`,
/// `constant:pi`.
pub fn documentation(key: &str) -> Option<String> {
    let catalog = catalog();
    let (kind, rest) = key.split_once(':')?;
    match kind {
        "class" => {
            let (info, old) = catalog.canonical_class(rest)?;
            let mut text = format!("```anyscript\n{}\n```\n\n{}", info.name, info.description);
            if let Some(old) = old {
                text.push_str(&format!(
                    "\n\n`{old}` is a deprecated name of `{}`.",
                    info.name
                ));
            }
            if let Some(described) = catalog.describe_class(rest) {
                text.push_str("\n\n```text\n");
                text.push_str(&described);
                text.push_str("```");
            }
            Some(text)
        }
        "member" => {
            let (class, member) = rest.split_once(':')?;
            let found = catalog.member(class, member)?;
            let info = found.member;
            let mut text = format!(
                "```anyscript\n{} {}.{}\n```\n\n{} member of `{}`",
                info.ty,
                found.declared_in.name,
                info.name,
                info.kind.as_str(),
                found.declared_in.name
            );
            if let Some(default) = &info.default {
                text.push_str(&format!(", default `{default}`"));
            }
            text.push_str(".\n\n");
            text.push_str(&info.description);
            if let Some(values) = member_values(info, catalog) {
                text.push_str(&format!("\n\nValues: {}", values.join(", ")));
            }
            Some(text)
        }
        "slot" => {
            let (class, slot) = rest.split_once(':')?;
            let slot = catalog
                .class(class)?
                .reference_slots
                .iter()
                .find(|candidate| candidate.name == slot)?;
            let max = slot
                .max
                .map_or("any number".to_owned(), |max| format!("at most {max}"));
            Some(format!(
                "```anyscript\n{} &<name> = <reference>;\n```\n\n{} (at least {}, {max}).",
                slot.class, slot.description, slot.min
            ))
        }
        "function" => {
            let function = catalog.function(rest)?;
            Some(format!(
                "```anyscript\n{}\n```\n\n{}",
                function.signature, function.description
            ))
        }
        "constant" => {
            let constant = catalog.constant(rest)?;
            let mut text = format!(
                "```anyscript\n{}\n```\n\n{}",
                constant.name, constant.description
            );
            if let Some(value) = &constant.value {
                text.push_str(&format!("\n\nValue: `{value}`"));
            }
            if let Some(enumeration) = &constant.enumeration {
                text.push_str(&format!(" (enumeration `{enumeration}`)"));
            }
            Some(text)
        }
        _ => None,
    }
}

// ------------------------------------------------------------------------------------- snippets

/// Escapes text for a snippet placeholder (`${1:...}`).
fn escape_placeholder(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if matches!(c, '\\' | '$' | '}') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Escapes text for a snippet choice (`${1|a,b|}`).
fn escape_choice(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if matches!(c, '\\' | '$' | '}' | ',' | '|') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Escapes plain snippet text.
fn escape_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if matches!(c, '\\' | '$') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// The text a snippet inserts when the editor cannot do snippets: each placeholder's text
/// (the first choice of a choice), tab stops removed, escapes undone.
pub fn snippet_to_plain(snippet: &str) -> String {
    let chars: Vec<char> = snippet.chars().collect();
    let mut out = String::with_capacity(snippet.len());
    plain_into(&chars, &mut 0, &mut out, false);
    out
}

/// Copies snippet text from `chars[*at..]` into `out` until the end, or with `nested` until
/// the `}` that closes the placeholder being read (consumed).
fn plain_into(chars: &[char], at: &mut usize, out: &mut String, nested: bool) {
    while *at < chars.len() {
        let c = chars[*at];
        match c {
            '\\' if *at + 1 < chars.len() => {
                out.push(chars[*at + 1]);
                *at += 2;
            }
            '}' if nested => {
                *at += 1;
                return;
            }
            '$' => {
                *at += 1;
                if chars.get(*at) == Some(&'{') {
                    *at += 1;
                    while chars.get(*at).is_some_and(char::is_ascii_digit) {
                        *at += 1;
                    }
                    match chars.get(*at) {
                        Some(':') => {
                            *at += 1;
                            plain_into(chars, at, out, true);
                        }
                        Some('|') => {
                            *at += 1;
                            let mut first = String::new();
                            let mut in_first = true;
                            while *at < chars.len() {
                                let c = chars[*at];
                                if c == '\\' && *at + 1 < chars.len() {
                                    if in_first {
                                        first.push(chars[*at + 1]);
                                    }
                                    *at += 2;
                                    continue;
                                }
                                *at += 1;
                                match c {
                                    ',' => in_first = false,
                                    '|' => break,
                                    _ if in_first => first.push(c),
                                    _ => {}
                                }
                            }
                            if chars.get(*at) == Some(&'}') {
                                *at += 1;
                            }
                            out.push_str(&first);
                        }
                        _ => {
                            if chars.get(*at) == Some(&'}') {
                                *at += 1;
                            }
                        }
                    }
                } else {
                    while chars.get(*at).is_some_and(char::is_ascii_digit) {
                        *at += 1;
                    }
                }
            }
            _ => {
                out.push(c);
                *at += 1;
            }
        }
    }
}
