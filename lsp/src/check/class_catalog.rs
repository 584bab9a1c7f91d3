//! `lsp-check --class-catalog`: the built-in classes as JSON, for tools that generate
//! declarations (the VS Code extension builds its snippets from it). The shape is in
//! `docs/contracts.md` §1.

use std::io::Write;

use engine::catalog::{ClassSummary, MemberSummary, ReferenceSummary, catalog};
use serde::Serialize;

use super::Status;

/// The printed document: `{"classes": [...]}`.
#[derive(Serialize)]
struct Document<'a> {
    classes: Vec<Class<'a>>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Class<'a> {
    name: &'a str,
    base: Option<&'a str>,
    doc: Option<&'a str>,
    r#abstract: bool,
    declarable: bool,
    deprecated_alias_of: Option<&'a str>,
    value: Option<&'a str>,
    folder_like: bool,
    members: Vec<Member<'a>>,
    references: Vec<Reference<'a>>,
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct Member<'a> {
    name: &'a str,
    class: &'a str,
    required: bool,
    default: Option<&'a str>,
    doc: Option<&'a str>,
    declared_in: &'a str,
}

#[derive(Serialize)]
struct Reference<'a> {
    name: &'a str,
    class: &'a str,
    min: u32,
    max: Option<u32>,
    doc: Option<&'a str>,
}

impl<'a> From<&'a ClassSummary> for Class<'a> {
    fn from(class: &'a ClassSummary) -> Self {
        Class {
            name: &class.name,
            base: class.base.as_deref(),
            doc: class.doc.as_deref(),
            r#abstract: class.r#abstract,
            declarable: class.declarable,
            deprecated_alias_of: class.deprecated_alias_of.as_deref(),
            value: class.value.as_deref(),
            folder_like: class.folder_like,
            members: class.members.iter().map(Member::from).collect(),
            references: class.references.iter().map(Reference::from).collect(),
        }
    }
}

impl<'a> From<&'a MemberSummary> for Member<'a> {
    fn from(member: &'a MemberSummary) -> Self {
        Member {
            name: &member.name,
            class: &member.class,
            required: member.required,
            default: member.default.as_deref(),
            doc: member.doc.as_deref(),
            declared_in: &member.declared_in,
        }
    }
}

impl<'a> From<&'a ReferenceSummary> for Reference<'a> {
    fn from(reference: &'a ReferenceSummary) -> Self {
        Reference {
            name: &reference.name,
            class: &reference.class,
            min: reference.min,
            max: reference.max,
            doc: reference.doc.as_deref(),
        }
    }
}

/// The catalog as a JSON document (pretty-printed, so that a diff of it reads).
pub fn to_json() -> String {
    let summaries = catalog().class_summaries();
    let document = Document {
        classes: summaries.iter().map(Class::from).collect(),
    };
    // Plain strings, numbers and options: serialization cannot fail.
    serde_json::to_string_pretty(&document).unwrap_or_else(|_| String::from("{\"classes\": []}"))
}

/// Prints [`to_json`] to `out`.
pub fn print(out: &mut dyn Write) -> Status {
    match writeln!(out, "{}", to_json()) {
        Ok(()) => Status::Clean,
        Err(_) => Status::Failure,
    }
}
