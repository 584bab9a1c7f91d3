//! In a value: expected enumeration values, names of the scope, absolute names, functions
//! with call snippets, constants.

use std::collections::HashSet;

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::{Catalog, MemberInfo, MemberKind, catalog};
use anyscript_model::model::{ObjectId, ObjectKind};

use super::preprocessor::macros;
use super::scope::{Scope, object_class, resolve_prefix};
use super::snippets::escape_placeholder;
use super::statement::{first_sentence, member_values, shape_values};
use super::{CompletionInput, CompletionKind, CursorContext, Item, Lhs, MAX_ABSOLUTE_NAMES, Out};

#[allow(clippy::too_many_arguments)]
pub(super) fn value(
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
pub(super) fn expected_values<'c>(
    lhs: &Lhs,
    scope: &Scope,
    catalog: &'c Catalog,
) -> Option<&'c [String]> {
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
pub(super) fn call_snippet(name: &str, signature: &str, min_args: u32) -> String {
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
pub(super) fn absolute_names(
    out: &mut Out,
    analysis: &Analysis,
    expected: Option<&str>,
    catalog: &Catalog,
) {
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
pub(super) enum Listing {
    /// Left sides: no read-only outputs.
    Assignable,
    /// Values: everything.
    Readable,
}

/// The names of what `target` holds: its objects, then the members of its class that the model
/// does not hold as objects.
pub(super) fn names_of(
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
pub(super) fn member_is_listed_member(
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

pub(super) fn object_item(analysis: &Analysis, id: ObjectId, group: &'static str) -> Item {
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

pub(super) fn object_docs(analysis: &Analysis, id: ObjectId) -> String {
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
