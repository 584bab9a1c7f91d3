//! Semantic tokens: what each name of a file is. The file parse decides by syntax (a type is a
//! class, a declared name an object, the left side of an assignment a member, `#define` names
//! and their uses macros, `#path` names and `<NAME>` in strings path macros); when a model holds
//! the file, every name the model resolves is refined with what it stands for (a reference, a
//! built-in member, read-only or deprecated).

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use tree_sitter::{Node, Tree};

use super::Target;
use super::navigation::{Occurrence, written_location};
use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::{MemberKind, catalog};
use anyscript_model::model::ast::split_path;
use anyscript_model::model::{ObjectId, ObjectKind};
use anyscript_syntax::source::FileId;

/// What a token is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TokenType {
    /// A class or class template.
    Class,
    /// An object.
    Object,
    /// A member: the left side of an assignment, a built-in member.
    Member,
    /// A reference (`&`) object.
    Reference,
    /// A `#define` macro, a class template's parameter.
    Macro,
    /// A `#path` name.
    PathMacro,
}

impl TokenType {
    /// Every type, in the order of [`TokenType::index`].
    pub const ALL: [TokenType; 6] = [
        TokenType::Class,
        TokenType::Object,
        TokenType::Member,
        TokenType::Reference,
        TokenType::Macro,
        TokenType::PathMacro,
    ];

    /// The position of the type in [`TokenType::ALL`] (the LSP legend follows it).
    pub fn index(self) -> u32 {
        self as u32
    }
}

/// Modifier bits of a token.
pub mod modifiers {
    /// Where the name is declared or defined.
    pub const DECLARATION: u32 = 1;
    /// Computed by AnyBody: assigning it is an error.
    pub const READONLY: u32 = 1 << 1;
    /// A deprecated class or member name.
    pub const DEPRECATED: u32 = 1 << 2;
    /// Built in: a catalog class or member, `Main`.
    pub const DEFAULT_LIBRARY: u32 = 1 << 3;
    /// Every modifier, in bit order (the LSP legend follows it).
    pub const ALL: [&str; 4] = ["declaration", "readonly", "deprecated", "defaultLibrary"];
}

/// One token: a byte range of one line, its type and modifier bits.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SemanticToken {
    /// Byte range in the file.
    pub range: Range<usize>,
    /// What it is.
    pub ty: TokenType,
    /// [`modifiers`] bits.
    pub modifiers: u32,
}

/// What the model knows about the names of one file.
struct ModelNames {
    /// Written target of each name the model resolves, by file range.
    targets: HashMap<(usize, usize), Target>,
    macros: HashSet<String>,
    paths: HashSet<String>,
    templates: HashSet<String>,
}

/// The occurrences of names written in `file`, mapped to it.
fn file_names(analysis: &Analysis, file: FileId) -> ModelNames {
    let unit = &analysis.unit;
    let mut targets = HashMap::new();
    for occurrence in occurrences_in_file(analysis, file) {
        if let Some(location) = written_location(analysis, &occurrence.unit_range)
            && location.file == file
        {
            targets
                .entry((location.range.start, location.range.end))
                .or_insert(occurrence.written);
        }
    }
    ModelNames {
        targets,
        macros: unit.macros.iter().map(|m| m.name.clone()).collect(),
        paths: unit.paths.iter().map(|p| p.name.clone()).collect(),
        templates: unit.templates.iter().map(|t| t.name.clone()).collect(),
    }
}

/// The occurrences whose statements start in `file` (cheaper than every occurrence of a large
/// model).
fn occurrences_in_file(analysis: &Analysis, file: FileId) -> Vec<Occurrence> {
    let starts_in = |offset: u32| {
        analysis
            .unit
            .map
            .entry_at(offset as usize)
            .is_some_and(|entry| entry.file == file)
    };
    let mut wanted: HashSet<ObjectId> = HashSet::new();
    for (index, object) in analysis.model.objects().iter().enumerate() {
        let relevant = object
            .name_range
            .as_ref()
            .is_some_and(|r| starts_in(r.start))
            || object
                .values
                .iter()
                .any(|site| starts_in(site.target.start) || starts_in(site.expr_range().start))
            || object.reopened.iter().any(|lhs| starts_in(lhs.start));
        if relevant {
            wanted.insert(ObjectId(index as u32));
        }
    }
    super::navigation::occurrences_of(analysis, |id| wanted.contains(&id))
}

fn text_of<'a>(node: Node<'_>, text: &'a str) -> &'a str {
    text.get(node.byte_range()).unwrap_or("")
}

struct Classifier<'a> {
    text: &'a str,
    analysis: Option<&'a Analysis>,
    names: Option<ModelNames>,
    /// Macro and path names the file itself defines.
    local_macros: HashSet<String>,
    local_paths: HashSet<String>,
    /// Parameters of the class templates around the current node.
    template_params: Vec<String>,
    tokens: Vec<SemanticToken>,
}

impl Classifier<'_> {
    fn push(&mut self, range: Range<usize>, ty: TokenType, modifiers: u32) {
        if range.is_empty() {
            return;
        }
        self.tokens.push(SemanticToken {
            range,
            ty,
            modifiers,
        });
    }

    fn is_macro(&self, name: &str) -> bool {
        self.template_params.iter().any(|p| p == name)
            || self.local_macros.contains(name)
            || self.names.as_ref().is_some_and(|n| n.macros.contains(name))
    }

    fn is_path(&self, name: &str) -> bool {
        self.local_paths.contains(name)
            || self.names.as_ref().is_some_and(|n| n.paths.contains(name))
    }

    fn is_template(&self, name: &str) -> bool {
        self.names
            .as_ref()
            .is_some_and(|n| n.templates.contains(name))
    }

    /// A name of an object or member: refined by the model where it resolves it.
    fn name(&mut self, range: Range<usize>, fallback: TokenType, extra: u32) {
        let name = self.text.get(range.clone()).unwrap_or("");
        if self.is_macro(name) {
            self.push(range, TokenType::Macro, 0);
            return;
        }
        if self.is_path(name) {
            self.push(range, TokenType::PathMacro, 0);
            return;
        }
        if name == "Main" {
            self.push(range, TokenType::Object, extra | modifiers::DEFAULT_LIBRARY);
            return;
        }
        let target = self
            .names
            .as_ref()
            .and_then(|names| names.targets.get(&(range.start, range.end)).cloned());
        match target {
            Some(target) => {
                let (ty, bits) = self.target_type(&target);
                self.push(range, ty, bits | extra);
            }
            None if fallback == TokenType::Object
                && anyscript_model::model::is_global_name(name, catalog()) =>
            {
                // A built-in constant or function: not an object.
            }
            None => self.push(range, fallback, extra),
        }
    }

    /// The type and modifiers of what the model says a name stands for.
    fn target_type(&self, target: &Target) -> (TokenType, u32) {
        let Some(analysis) = self.analysis else {
            return (TokenType::Object, 0);
        };
        let model = &analysis.model;
        match target {
            Target::Member(owner, name) => {
                (TokenType::Member, member_modifiers(analysis, *owner, name))
            }
            Target::Object(id) => {
                let object = model.object(*id);
                match object.kind {
                    ObjectKind::Reference => (TokenType::Reference, 0),
                    ObjectKind::Member => (
                        TokenType::Member,
                        object
                            .parent
                            .map_or(0, |owner| member_modifiers(analysis, owner, &object.name)),
                    ),
                    ObjectKind::Root | ObjectKind::Global => {
                        (TokenType::Object, modifiers::DEFAULT_LIBRARY)
                    }
                    ObjectKind::Declared | ObjectKind::Generated => (TokenType::Object, 0),
                }
            }
        }
    }
}

/// Modifiers of a built-in member: always default library; read-only for outputs; deprecated
/// under an old name.
fn member_modifiers(analysis: &Analysis, owner: ObjectId, name: &str) -> u32 {
    let Some(class) = analysis.model.class_of(owner, catalog()) else {
        return 0;
    };
    let Some(found) = catalog().member(&class.name, name) else {
        return 0;
    };
    let mut bits = modifiers::DEFAULT_LIBRARY;
    if found.member.kind == MemberKind::Output {
        bits |= modifiers::READONLY;
    }
    if found.is_deprecated() {
        bits |= modifiers::DEPRECATED;
    }
    bits
}

/// The semantic tokens of a file, sorted, one line each, not overlapping. With a model that
/// holds the file (`model`), names are refined with what they resolve to.
pub fn semantic_tokens(
    tree: &Tree,
    text: &str,
    model: Option<(&Analysis, FileId)>,
) -> Vec<SemanticToken> {
    // The walk below recurses per level of the tree: a file nested too deep gets no tokens
    // (its analysis says why).
    if anyscript_syntax::parse::too_deep(tree, anyscript_syntax::parse::MAX_TREE_DEPTH).is_some() {
        return Vec::new();
    }
    let mut classifier = Classifier {
        text,
        analysis: model.map(|(analysis, _)| analysis),
        names: model.map(|(analysis, file)| file_names(analysis, file)),
        local_macros: HashSet::new(),
        local_paths: HashSet::new(),
        template_params: Vec::new(),
        tokens: Vec::new(),
    };
    collect_local_definitions(tree.root_node(), text, &mut classifier);
    classify(tree.root_node(), &mut classifier);
    let mut tokens = classifier.tokens;
    tokens.sort_by_key(|t| (t.range.start, t.range.end));
    tokens.dedup_by(|later, earlier| later.range.start < earlier.range.end);
    tokens
}

fn collect_local_definitions(node: Node<'_>, text: &str, classifier: &mut Classifier<'_>) {
    let mut stack = vec![node];
    while let Some(node) = stack.pop() {
        match node.kind() {
            "preproc_def" | "preproc_function_def" => {
                if let Some(name) = node.child_by_field_name("name") {
                    classifier
                        .local_macros
                        .insert(text_of(name, text).to_owned());
                }
            }
            "preproc_path" => {
                if let Some(name) = node.child_by_field_name("name") {
                    classifier
                        .local_paths
                        .insert(text_of(name, text).to_owned());
                }
            }
            _ => {}
        }
        let mut cursor = node.walk();
        stack.extend(node.children(&mut cursor));
    }
}

/// Classifies the names of a path token (`a.b.c`, `..a.b`): the last is `last_type`, the others
/// objects.
fn classify_path(
    classifier: &mut Classifier<'_>,
    node: Node<'_>,
    last_type: TokenType,
    extra_last: u32,
) {
    let text = classifier.text;
    let (_, segments) = split_path(text_of(node, text), node.start_byte() as u32);
    let count = segments.len();
    for (index, segment) in segments.into_iter().enumerate() {
        let range = segment.range.start as usize..segment.range.end as usize;
        if index + 1 == count {
            classifier.name(range, last_type, extra_last);
        } else {
            classifier.name(range, TokenType::Object, 0);
        }
    }
}

fn classify(node: Node<'_>, classifier: &mut Classifier<'_>) {
    let text = classifier.text;
    let field_is = |parent: Node<'_>, field: &str, child: Node<'_>| {
        parent
            .child_by_field_name(field)
            .is_some_and(|f| f.id() == child.id())
    };
    match node.kind() {
        "type_identifier" => {
            let name = text_of(node, text);
            let mut bits = 0;
            if classifier.is_template(name) {
                // A class template's instance.
            } else if let Some((_, old)) = catalog().canonical_class(name) {
                bits |= modifiers::DEFAULT_LIBRARY;
                if old.is_some() {
                    bits |= modifiers::DEPRECATED;
                }
            }
            classifier.push(node.byte_range(), TokenType::Class, bits);
            return;
        }
        "path_macro" => {
            let range = node.byte_range();
            classifier.push(
                range.start + 1..range.end.saturating_sub(1),
                TokenType::PathMacro,
                0,
            );
            return;
        }
        "comment" | "doc_comment" | "string_content" | "number" | "preproc_arg" => return,
        "identifier" | "path" | "scoped_path" => {
            classify_name(node, classifier);
            return;
        }
        _ => {}
    }
    let pushed_params = if node.kind() == "class_template_definition" {
        let mut names = Vec::new();
        if let Some(params) = node.child_by_field_name("parameters") {
            let mut cursor = params.walk();
            for param in params.named_children(&mut cursor) {
                if let Some(name) = param.child_by_field_name("name") {
                    names.push(text_of(name, text).to_owned());
                }
            }
        }
        let count = names.len();
        classifier.template_params.extend(names);
        count
    } else {
        0
    };
    let mut cursor = node.walk();
    let children: Vec<Node<'_>> = node.children(&mut cursor).collect();
    for child in children {
        if child.kind() == "identifier" || child.kind() == "path" || child.kind() == "scoped_path" {
            let role = match node.kind() {
                "declaration" if field_is(node, "name", child) => {
                    let ty = if node.child_by_field_name("reference").is_some() {
                        TokenType::Reference
                    } else {
                        TokenType::Object
                    };
                    Some((ty, modifiers::DECLARATION))
                }
                "assignment" | "var_member" if field_is(node, "left", child) => {
                    Some((TokenType::Member, 0))
                }
                "member_expression" if field_is(node, "member", child) => {
                    Some((TokenType::Member, 0))
                }
                "class_template_definition" if field_is(node, "name", child) => {
                    Some((TokenType::Class, modifiers::DECLARATION))
                }
                "template_parameter" if field_is(node, "name", child) => {
                    Some((TokenType::Macro, modifiers::DECLARATION))
                }
                "template_parameter" if field_is(node, "default", child) => None,
                "template_argument" if field_is(node, "name", child) => Some((TokenType::Macro, 0)),
                "preproc_def" | "preproc_function_def" if field_is(node, "name", child) => {
                    Some((TokenType::Macro, modifiers::DECLARATION))
                }
                "preproc_params" => Some((TokenType::Macro, modifiers::DECLARATION)),
                "preproc_undef" | "preproc_ifdef" | "preproc_if" => Some((TokenType::Macro, 0)),
                "preproc_path" if field_is(node, "name", child) => {
                    Some((TokenType::PathMacro, modifiers::DECLARATION))
                }
                "preproc_ifpathexists" => Some((TokenType::PathMacro, 0)),
                "macro_call" if field_is(node, "macro", child) => Some((TokenType::Macro, 0)),
                "macro_statement" => Some((TokenType::Macro, 0)),
                "call_expression" if field_is(node, "function", child) => {
                    // A built-in function: not an object; a method call's object path is.
                    if child.kind() == "identifier" {
                        continue;
                    }
                    None
                }
                _ => None,
            };
            match role {
                Some((TokenType::Macro | TokenType::PathMacro | TokenType::Class, _))
                    if child.kind() == "identifier" =>
                {
                    let (ty, bits) = role.unwrap_or((TokenType::Macro, 0));
                    classifier.push(child.byte_range(), ty, bits);
                }
                Some((ty, bits)) if child.kind() == "identifier" => {
                    classifier.name(child.byte_range(), ty, bits);
                }
                Some((ty, bits)) => classify_path(classifier, child, ty, bits),
                None => classify_name(child, classifier),
            }
            continue;
        }
        // Inside a preprocessor condition every name is a macro.
        if matches!(node.kind(), "preproc_if") || in_preprocessor_condition(child) {
            classify_condition(child, classifier);
            continue;
        }
        classify(child, classifier);
    }
    let keep = classifier.template_params.len() - pushed_params;
    classifier.template_params.truncate(keep);
}

fn in_preprocessor_condition(node: Node<'_>) -> bool {
    let mut current = node.parent();
    while let Some(parent) = current {
        if parent.kind() == "preproc_if" {
            return true;
        }
        current = parent.parent();
    }
    false
}

fn classify_condition(node: Node<'_>, classifier: &mut Classifier<'_>) {
    if node.kind() == "identifier" {
        classifier.push(node.byte_range(), TokenType::Macro, 0);
        return;
    }
    let mut cursor = node.walk();
    let children: Vec<Node<'_>> = node.named_children(&mut cursor).collect();
    for child in children {
        classify_condition(child, classifier);
    }
}

/// A name in an expression: an object (or path of objects), a template parameter, a macro.
fn classify_name(node: Node<'_>, classifier: &mut Classifier<'_>) {
    if node.kind() == "identifier" {
        classifier.name(node.byte_range(), TokenType::Object, 0);
        return;
    }
    classify_path(classifier, node, TokenType::Object, 0);
}

#[cfg(test)]
mod tests;
