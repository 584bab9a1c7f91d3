//! Symbols: the outline of one file as the model sees it (the objects it declares and the
//! folders it re-opens, nested as in the text), the same from the file parse alone for a file no
//! model holds, workspace symbols by name, and the whole model tree for the editor's tree view.

use std::cmp::Reverse;
use std::ops::Range;

use tree_sitter::{Node, Tree};

use super::declaration_location;
use super::navigation::written_location;
use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::catalog;
use anyscript_model::model::{ObjectId, ObjectKind};
use anyscript_model::preprocess::SourceLocation;
use anyscript_syntax::source::FileId;

/// What kind of thing a symbol is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SymbolKind {
    /// A folder (`AnyFolder`, or any class whose body holds declarations).
    Folder,
    /// An object of another class (a segment, a joint, a study).
    Object,
    /// A value (`AnyVar`, `AnyVec3`, `AnyString`, ...).
    Value,
    /// A reference (`AnyRefNode &R = ...;`).
    Reference,
    /// A re-open of an object declared elsewhere (`Segs = {...};`, `Main = {...};`).
    Reopen,
    /// A `#class_template`.
    Template,
    /// A built-in member the model assigns (only in the model tree).
    Member,
}

/// One symbol of a file's outline.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Symbol {
    /// The name as written (a re-open's whole left side: `Segs.UpperArm`).
    pub name: String,
    /// The class (`&Class` for a reference).
    pub detail: String,
    /// What it is.
    pub kind: SymbolKind,
    /// Byte range of the whole statement.
    pub range: Range<usize>,
    /// Byte range of the name.
    pub selection_range: Range<usize>,
    /// The symbols inside its body.
    pub children: Vec<Symbol>,
}

/// The kind of a declared object of `class`.
fn class_kind(class: &str, reference: bool) -> SymbolKind {
    if reference {
        return SymbolKind::Reference;
    }
    match catalog().canonical_class(class) {
        Some((info, _)) if info.value_class.is_some() => SymbolKind::Value,
        Some((info, _)) if info.name == "AnyFolder" => SymbolKind::Folder,
        Some(_) => SymbolKind::Object,
        // A class the catalog does not know: a class template's instance or a new class.
        None => SymbolKind::Object,
    }
}

fn detail(class: &str, reference: bool) -> String {
    if reference {
        format!("&{class}")
    } else {
        class.to_owned()
    }
}

/// Nests symbols by containment of their ranges.
fn nest(mut flat: Vec<Symbol>) -> Vec<Symbol> {
    flat.sort_by_key(|s| (s.range.start, Reverse(s.range.end)));
    let mut roots = Vec::new();
    let mut stack: Vec<Symbol> = Vec::new();
    fn close(stack: &mut Vec<Symbol>, roots: &mut Vec<Symbol>) {
        if let Some(done) = stack.pop() {
            match stack.last_mut() {
                Some(parent) => parent.children.push(done),
                None => roots.push(done),
            }
        }
    }
    for symbol in flat {
        while let Some(top) = stack.last() {
            if symbol.range.start >= top.range.start && symbol.range.end <= top.range.end {
                break;
            }
            close(&mut stack, &mut roots);
        }
        stack.push(symbol);
    }
    while !stack.is_empty() {
        close(&mut stack, &mut roots);
    }
    roots
}

/// The file range of a unit range, if it starts in `file`.
fn in_file(analysis: &Analysis, range: &Range<u32>, file: FileId) -> Option<Range<usize>> {
    analysis
        .unit
        .source_location(range.start as usize..range.end as usize)
        .filter(|location| location.file == file)
        .map(|location| location.range)
}

/// The unit range of the statement whose left side starts at `lhs_start` (a re-open).
fn reopen_statement(analysis: &Analysis, lhs: &Range<u32>) -> Option<Range<u32>> {
    let mut node = analysis
        .tree
        .root_node()
        .descendant_for_byte_range(lhs.start as usize, lhs.end as usize)?;
    loop {
        if node.kind() == "assignment" {
            return Some(node.start_byte() as u32..node.end_byte() as u32);
        }
        node = node.parent()?;
    }
}

/// The outline of `file` as the model holds it: every object declared in it and every re-open
/// written in it, nested as in the text, plus the class templates it defines. Objects that
/// macros or class templates produce are not in the outline (they have no place in the file).
pub fn document_symbols(analysis: &Analysis, file: FileId) -> Vec<Symbol> {
    let mut flat = Vec::new();
    let model = &analysis.model;
    for object in model.objects() {
        if let Some(name_range) = &object.name_range
            && matches!(object.kind, ObjectKind::Declared | ObjectKind::Reference)
            && let Some(name) = written_location(analysis, name_range).filter(|l| l.file == file)
        {
            let reference = object.kind == ObjectKind::Reference;
            let statement = object
                .statement
                .as_ref()
                .and_then(|s| in_file(analysis, s, file))
                .map_or(name.range.clone(), |s| {
                    s.start.min(name.range.start)..s.end.max(name.range.end)
                });
            flat.push(Symbol {
                name: object.name.to_string(),
                detail: detail(&object.class, reference),
                kind: class_kind(&object.class, reference),
                range: statement,
                selection_range: name.range,
                children: Vec::new(),
            });
        }
        for lhs in &object.reopened {
            let Some(name) = written_location(analysis, lhs).filter(|l| l.file == file) else {
                continue;
            };
            let statement = reopen_statement(analysis, lhs)
                .and_then(|s| in_file(analysis, &s, file))
                .map_or(name.range.clone(), |s| {
                    s.start.min(name.range.start)..s.end.max(name.range.end)
                });
            let text = &analysis.file(file).text;
            flat.push(Symbol {
                name: text
                    .get(name.range.clone())
                    .unwrap_or(&object.name)
                    .to_owned(),
                detail: object.class.to_string(),
                kind: SymbolKind::Reopen,
                range: statement,
                selection_range: name.range,
                children: Vec::new(),
            });
        }
    }
    flat.sort_by_key(|s| (s.selection_range.start, s.selection_range.end));
    flat.dedup_by(|a, b| a.selection_range == b.selection_range);
    let text = &analysis.file(file).text;
    let tree = &anyscript_syntax::parse::parse(text);
    let mut templates = Vec::new();
    // The walk recurses per level of the tree: not into a file nested too deep.
    let depth_limit = anyscript_syntax::parse::MAX_TREE_DEPTH;
    if anyscript_syntax::parse::too_deep(tree, depth_limit).is_none() {
        collect_templates(tree.root_node(), text, &mut templates);
    }
    flat.extend(templates);
    nest(flat)
}

fn collect_templates(node: Node<'_>, text: &str, out: &mut Vec<Symbol>) {
    let mut cursor = node.walk();
    for child in node.named_children(&mut cursor) {
        if child.kind() == "class_template_definition" {
            out.extend(syntax_symbol(child, text));
        } else if child.named_child_count() > 0 && child.kind() != "declaration" {
            collect_templates(child, text, out);
        } else if child.kind() == "declaration"
            && let Some(body) = child.child_by_field_name("value")
        {
            collect_templates(body, text, out);
        }
    }
}

/// The outline of a file from its parse alone: declarations, re-opens and class templates, with
/// the class as written.
pub fn syntax_symbols(tree: &Tree, text: &str) -> Vec<Symbol> {
    // The walk recurses per level of the tree: a file nested too deep has no outline.
    if anyscript_syntax::parse::too_deep(tree, anyscript_syntax::parse::MAX_TREE_DEPTH).is_some() {
        return Vec::new();
    }
    let mut out = Vec::new();
    syntax_children(tree.root_node(), text, &mut out);
    out
}

fn syntax_children(node: Node<'_>, text: &str, out: &mut Vec<Symbol>) {
    let mut cursor = node.walk();
    for child in node.named_children(&mut cursor) {
        out.extend(syntax_symbol(child, text));
    }
}

fn syntax_symbol(node: Node<'_>, text: &str) -> Option<Symbol> {
    let source = |n: Node<'_>| text.get(n.byte_range()).unwrap_or("").to_owned();
    let (name_node, detail_text, kind, body) = match node.kind() {
        "declaration" => {
            let name = node.child_by_field_name("name")?;
            let class = node
                .child_by_field_name("type")
                .map(source)
                .unwrap_or_default();
            let reference = node.child_by_field_name("reference").is_some();
            (
                name,
                detail(&class, reference),
                class_kind(&class, reference),
                node.child_by_field_name("value")
                    .filter(|v| v.kind() == "body"),
            )
        }
        "assignment" => {
            let value = node
                .child_by_field_name("value")
                .filter(|v| v.kind() == "body")?;
            (
                node.child_by_field_name("left")?,
                String::new(),
                SymbolKind::Reopen,
                Some(value),
            )
        }
        "class_template_definition" => (
            node.child_by_field_name("name")?,
            "#class_template".to_owned(),
            SymbolKind::Template,
            node.child_by_field_name("body"),
        ),
        _ => return None,
    };
    let mut children = Vec::new();
    if let Some(body) = body {
        syntax_children(body, text, &mut children);
    }
    Some(Symbol {
        name: source(name_node),
        detail: detail_text,
        kind,
        range: node.byte_range(),
        selection_range: name_node.byte_range(),
        children,
    })
}

// ------------------------------------------------------------------------- workspace symbols

/// A symbol found by name across a model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WorkspaceSymbol {
    /// The object's name.
    pub name: String,
    /// The absolute name of the object it belongs to (`Main.ArmModel.Segs`).
    pub container: String,
    /// What it is.
    pub kind: SymbolKind,
    /// Where its name is declared.
    pub location: SourceLocation,
}

/// Whether the letters of `query` appear in `name` in order, ignoring case.
fn fuzzy_match(name: &str, query: &str) -> bool {
    let mut letters = name.chars().map(|c| c.to_ascii_lowercase());
    query
        .chars()
        .map(|c| c.to_ascii_lowercase())
        .all(|wanted| letters.any(|c| c == wanted))
}

/// The declared objects and class templates of a model whose names match `query` (its letters
/// in order, ignoring case), best first: names that start with the query, then shorter names;
/// at most `limit`.
pub fn workspace_symbols(analysis: &Analysis, query: &str, limit: usize) -> Vec<WorkspaceSymbol> {
    let model = &analysis.model;
    let mut found = Vec::new();
    for object in model.objects() {
        if !matches!(object.kind, ObjectKind::Declared | ObjectKind::Reference)
            || !fuzzy_match(&object.name, query)
        {
            continue;
        }
        let Some(location) = object
            .name_range
            .as_ref()
            .and_then(|range| written_location(analysis, range))
        else {
            continue;
        };
        found.push(WorkspaceSymbol {
            name: object.name.to_string(),
            container: object
                .parent
                .map(|parent| model.absolute_name(parent))
                .unwrap_or_default(),
            kind: class_kind(&object.class, object.kind == ObjectKind::Reference),
            location,
        });
    }
    for template in &analysis.unit.templates {
        if fuzzy_match(&template.name, query) {
            found.push(WorkspaceSymbol {
                name: template.name.clone(),
                container: String::new(),
                kind: SymbolKind::Template,
                location: SourceLocation {
                    file: template.file,
                    range: template.range.clone(),
                },
            });
        }
    }
    let lower = query.to_ascii_lowercase();
    found.sort_by_key(|s| {
        (
            !s.name.to_ascii_lowercase().starts_with(&lower),
            s.name.len(),
            s.name.clone(),
            s.location.file,
            s.location.range.start,
        )
    });
    found.dedup_by(|a, b| a.location == b.location);
    found.truncate(limit);
    found
}

// -------------------------------------------------------------------------------- model tree

/// One object of the model tree, with its children.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelNode {
    /// The object.
    pub id: ObjectId,
    /// Its name.
    pub name: String,
    /// Its class (for a member, the member's type).
    pub class: String,
    /// Its absolute name.
    pub absolute_name: String,
    /// What it is.
    pub kind: SymbolKind,
    /// For a reference, the absolute name of the object it stands for.
    pub target: Option<String>,
    /// Where it is declared (for a member, first assigned; for `Main`, first re-opened).
    pub location: Option<SourceLocation>,
    /// Its children, in the order the model added them (references have none of their own).
    pub children: Vec<ModelNode>,
}

/// The model tree from `Main` down.
pub fn model_tree(analysis: &Analysis) -> ModelNode {
    model_node(analysis, analysis.model.root(), 0)
}

/// The model is never this deep; the limit keeps a malformed one from overflowing the stack.
const MAX_TREE_DEPTH: usize = 200;

fn model_node(analysis: &Analysis, id: ObjectId, depth: usize) -> ModelNode {
    let model = &analysis.model;
    let object = model.object(id);
    let kind = match object.kind {
        ObjectKind::Member => SymbolKind::Member,
        ObjectKind::Root | ObjectKind::Global => SymbolKind::Folder,
        ObjectKind::Reference => SymbolKind::Reference,
        ObjectKind::Declared | ObjectKind::Generated => class_kind(&object.class, false),
    };
    let target = (object.kind == ObjectKind::Reference)
        .then(|| model.follow(id, catalog()))
        .flatten()
        .map(|target| model.absolute_name(target));
    let children = if depth < MAX_TREE_DEPTH {
        object
            .children
            .iter()
            .map(|&child| model_node(analysis, child, depth + 1))
            .collect()
    } else {
        Vec::new()
    };
    ModelNode {
        id,
        name: object.name.to_string(),
        class: object.class.to_string(),
        absolute_name: model.absolute_name(id),
        kind,
        target,
        location: declaration_location(analysis, id)
            .map(|(file, range)| SourceLocation { file, range }),
        children,
    }
}

#[cfg(test)]
mod tests;
