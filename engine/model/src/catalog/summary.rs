//! The catalog flattened per class, for tools that write declarations rather than check them
//! (an editor's snippets, `lsp-check --class-catalog`).
//!
//! A snippet for `AnySeg` must know every member a model may set on it, inherited ones included,
//! and which of them the model must set; the catalog keeps members on the class that declares
//! them, so this module walks the hierarchy once per class and keeps only what a declaration can
//! contain.

use super::{Catalog, ClassInfo, MemberKind};

/// One class as a declaration of it needs it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClassSummary {
    /// The class name, for example `AnyRefNode`.
    pub name: String,
    /// The parent class, or `None` at the root.
    pub base: Option<String>,
    /// One line on what the class is, or `None` when the catalog has no description.
    pub doc: Option<String>,
    /// Whether the class is only a reference type (`AnyRefFrame &r = ...;`): never declared.
    pub r#abstract: bool,
    /// Whether a model may declare an object of the class at all: false for the catalog's own
    /// labels of built-in sub-objects, which AnyBody does not let models declare.
    pub declarable: bool,
    /// For an old class name, the current name to write instead.
    pub deprecated_alias_of: Option<String>,
    /// For a value class (`AnyVar`, `AnyVec3`), the shape of the value that follows `=` (as the
    /// data file spells it: `scalar`, `vec3`, ...); `None` for a class declared with a body.
    pub value: Option<String>,
    /// Whether declarations may be nested in the class's body.
    pub folder_like: bool,
    /// The members a model may set, inherited ones included: the required ones first, then the
    /// optional ones, each group in the catalog's order (own members first, then the nearest
    /// base's). Outputs (read-only), built-in sub-objects and deprecated members are left out:
    /// a declaration never assigns them.
    pub members: Vec<MemberSummary>,
    /// The reference inputs the class takes (`AnyRefFrame &Name = ...;` slots), inherited ones
    /// included as [`Catalog::reference_slots`] resolves them.
    pub references: Vec<ReferenceSummary>,
}

/// One member a declaration may set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemberSummary {
    /// The member's name, for example `sRel`.
    pub name: String,
    /// Its type: a class name, or `enum:NAME` for a value of an enumeration.
    pub class: String,
    /// Whether the model must set it (AnyBody reports the missing obligatory initialization).
    pub required: bool,
    /// The default as AnyScript text, where known.
    pub default: Option<String>,
    /// One line on what the member means, or `None` when the catalog has none.
    pub doc: Option<String>,
    /// The class that declares the member (the class itself or a base).
    pub declared_in: String,
}

/// A reference input of a class.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReferenceSummary {
    /// The slot's label (`frames`, `points`, ...), not a member name: references may be named
    /// freely.
    pub name: String,
    /// The class the referenced objects must have.
    pub class: String,
    /// The least number of references.
    pub min: u32,
    /// The largest number of references; `None` for no limit.
    pub max: Option<u32>,
    /// What the references mean.
    pub doc: Option<String>,
}

impl Catalog {
    /// Every class of the catalog, in file order, each with the members and references a
    /// declaration of it can contain.
    pub fn class_summaries(&self) -> Vec<ClassSummary> {
        self.classes().map(|class| self.summarize(class)).collect()
    }

    fn summarize(&self, class: &ClassInfo) -> ClassSummary {
        let settable: Vec<MemberSummary> = self
            .members(&class.name)
            .into_iter()
            .filter(|(_, member)| {
                matches!(member.kind, MemberKind::Obligatory | MemberKind::Optional)
                    && member.deprecated.is_none()
            })
            .map(|(declared_in, member)| MemberSummary {
                name: member.name.clone(),
                class: member.ty.clone(),
                required: member.kind == MemberKind::Obligatory,
                default: member.default.clone(),
                doc: one_line(&member.description),
                declared_in: declared_in.name.clone(),
            })
            .collect();
        let (mut members, optional): (Vec<_>, Vec<_>) =
            settable.into_iter().partition(|member| member.required);
        members.extend(optional);
        let references = self
            .reference_slots(&class.name)
            .into_iter()
            .map(|(_, slot)| ReferenceSummary {
                name: slot.name.clone(),
                class: slot.class.clone(),
                min: slot.min,
                max: slot.max,
                doc: one_line(&slot.description),
            })
            .collect();
        ClassSummary {
            name: class.name.clone(),
            base: class.base.clone(),
            doc: one_line(&class.description),
            r#abstract: class.r#abstract,
            declarable: !class.synthetic && !class.r#abstract,
            deprecated_alias_of: class.deprecated_alias_of.clone(),
            value: class.value_class.as_ref().map(ToString::to_string),
            folder_like: class.folder_like,
            members,
            references,
        }
    }
}

/// The first line of a description, `None` when it is blank.
fn one_line(text: &str) -> Option<String> {
    let line = text.lines().next().unwrap_or("").trim();
    (!line.is_empty()).then(|| line.to_owned())
}

#[cfg(test)]
mod tests {
    use super::super::catalog;

    #[test]
    fn every_class_is_summarized_once_in_file_order() {
        let summaries = catalog().class_summaries();
        let names: Vec<&str> = catalog().classes().map(|c| c.name.as_str()).collect();
        let summarized: Vec<&str> = summaries.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, summarized);
    }

    #[test]
    fn members_are_inherited_required_first_and_settable_only() {
        let summaries = catalog().class_summaries();
        let seg = summaries
            .iter()
            .find(|c| c.name == "AnySeg")
            .expect("AnySeg is in the catalog");
        let first_optional = seg
            .members
            .iter()
            .position(|m| !m.required)
            .unwrap_or(seg.members.len());
        assert!(seg.members[..first_optional].iter().all(|m| m.required));
        assert!(seg.members[first_optional..].iter().all(|m| !m.required));
        assert!(seg.members.iter().any(|m| m.name == "Mass" && m.required));
        for member in &seg.members {
            let found = catalog()
                .member("AnySeg", &member.name)
                .expect("a summarized member resolves");
            assert!(matches!(
                found.member.kind,
                super::MemberKind::Obligatory | super::MemberKind::Optional
            ));
        }
        let node = summaries
            .iter()
            .find(|c| c.name == "AnyRefNode")
            .expect("AnyRefNode is in the catalog");
        let srel = node
            .members
            .iter()
            .find(|m| m.name == "sRel")
            .expect("sRel");
        assert_eq!(srel.default.as_deref(), Some("{0,0,0}"));
        assert_eq!(srel.class, "AnyVec3");
    }
}
