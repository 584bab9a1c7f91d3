//! The scope chain at the cursor: the objects whose names a plain name, a `.` path or a
//! re-opened body reaches, found in the unit through the source map and followed by name.

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::catalog;
use anyscript_model::model::{Model, ObjectId, ast};
use anyscript_model::preprocess::NO_EXPANSION;
use anyscript_syntax::source::FileId;

use super::{CompletionInput, CursorContext, Head, OpenBody};

/// One frame of the scope chain: the object (references followed) and its class, either of
/// which may be unknown.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(super) struct Scope {
    pub(super) object: Option<ObjectId>,
    pub(super) class: Option<String>,
}

pub(super) fn scope_of(model: &Model, id: ObjectId) -> Scope {
    Scope {
        object: Some(id),
        class: object_class(model, id),
    }
}

/// The class of an object, references followed; `None` when not known.
pub(super) fn object_class(model: &Model, id: ObjectId) -> Option<String> {
    let target = model.follow(id, catalog()).unwrap_or(id);
    let class = &model.object(target).class;
    (!class.is_empty()).then(|| class.to_string())
}

pub(super) fn global_object(model: &Model) -> ObjectId {
    model.object(model.root()).parent.unwrap_or(model.root())
}

/// The frames from the file level to the innermost open body at the cursor.
pub(super) fn scope_chain(input: &CompletionInput<'_>, context: &CursorContext) -> Vec<Scope> {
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

pub(super) fn common_prefix(a: &str, b: &str) -> usize {
    a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count()
}

/// The class of a body from the buffer alone; a class template stands for its instance class.
pub(super) fn lexical_class(analysis: Option<&Analysis>, body: &OpenBody) -> Option<String> {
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
pub(super) fn unit_scope_after_brace(
    analysis: &Analysis,
    file: FileId,
    open: usize,
) -> Option<Vec<Scope>> {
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
pub(super) fn file_top_scope(analysis: &Analysis, file: FileId) -> Vec<Scope> {
    let model = &analysis.model;
    if file == analysis.unit.main {
        return vec![scope_of(model, global_object(model))];
    }
    let first = analysis
        .unit
        .map
        .iter()
        .find(|entry| entry.file == file && entry.expansion == NO_EXPANSION);
    match first {
        Some(entry) => unit_scope(analysis, entry.unit_start as usize).0,
        None => vec![Scope::default()],
    }
}

/// The scope chain at unit offset `u`, and the start of the innermost body that holds it.
pub(super) fn unit_scope(analysis: &Analysis, u: usize) -> (Vec<Scope>, Option<usize>) {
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
pub(super) fn walk_reopen(model: &Model, chain: &mut Vec<Scope>, dots: u32, segments: &[String]) {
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
pub(super) fn step(model: &Model, parent: &Scope, name: &str) -> Scope {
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
pub(super) fn member_class(class: &str, name: &str) -> Option<String> {
    catalog()
        .member(class, name)
        .and_then(|found| found.member.class_name())
        .map(str::to_owned)
}

/// Extends a chain with the bodies the buffer opened after it, by name.
pub(super) fn extend_by_names(
    analysis: &Analysis,
    mut chain: Vec<Scope>,
    bodies: &[OpenBody],
) -> Vec<Scope> {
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
pub(super) fn resolve_prefix(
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
