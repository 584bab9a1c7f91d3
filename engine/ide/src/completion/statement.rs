//! At the start of a statement: members to assign, reference slots, objects to re-open, class
//! snippets, class templates.

use std::collections::HashSet;

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::{
    Catalog, ClassInfo, MemberInfo, MemberKind, ReferenceSlot, ValueShape,
};
use anyscript_model::model::ObjectKind;

use super::preprocessor::macros;
use super::scope::{Scope, object_class, resolve_prefix};
use super::snippets::{escape_choice, escape_placeholder, escape_text};
use super::value::{Listing, names_of, object_item};
use super::{CompletionInput, CompletionKind, CursorContext, Item, Out};

pub(super) fn statement(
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
pub(super) fn assigned_members(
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

pub(super) fn members_to_assign(
    out: &mut Out,
    class: &str,
    assigned: &HashSet<String>,
    catalog: &Catalog,
) {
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

/// The reference slots of a class, as the catalog resolves them through its bases.
pub(super) fn slots_of<'c>(
    class: &str,
    catalog: &'c Catalog,
) -> Vec<(&'c ClassInfo, &'c ReferenceSlot)> {
    catalog.reference_slots(class)
}

pub(super) fn reference_slots(out: &mut Out, class: &str, catalog: &Catalog) {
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

pub(super) fn classes(out: &mut Out, catalog: &Catalog) {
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

pub(super) fn first_sentence(text: &str) -> String {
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

pub(super) fn class_snippet_named(name: &str, info: &ClassInfo, catalog: &Catalog) -> String {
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
pub(super) fn member_placeholder(member: &MemberInfo, stop: usize, catalog: &Catalog) -> String {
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
pub(super) fn member_values<'c>(member: &MemberInfo, catalog: &'c Catalog) -> Option<&'c [String]> {
    if let Some(name) = member.enumeration() {
        return catalog.enumeration(name);
    }
    let shape = catalog.class(&member.ty)?.value_class.as_ref()?;
    shape_values(shape, catalog)
}

pub(super) fn shape_values<'c>(shape: &ValueShape, catalog: &'c Catalog) -> Option<&'c [String]> {
    match shape {
        ValueShape::Switch => catalog.enumeration("OnOff"),
        ValueShape::Enum(name) => catalog.enumeration(name),
        _ => None,
    }
}

/// A value of the shape, to fill a template.
pub(super) fn shape_sample(shape: &ValueShape, catalog: &Catalog) -> String {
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
