//! The documentation of a completion item, looked up when the editor resolves it.

use anyscript_model::catalog::catalog;

use super::statement::member_values;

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
