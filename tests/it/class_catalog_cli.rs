//! `lsp-check --class-catalog` end to end: the JSON the extension's snippets are generated from
//! (`docs/contracts.md` §1) holds every class of the engine's catalog, with members as a
//! declaration sets them (required first, inherited ones included).

use anyscript_tests::run_lsp_check;
use serde_json::Value;

fn catalog_json() -> Value {
    let dir = tempfile::tempdir().expect("temporary directory");
    let run = run_lsp_check(dir.path(), ["--class-catalog"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert!(run.stderr.is_empty(), "{run:?}");
    serde_json::from_str(&run.stdout).unwrap_or_else(|error| panic!("not JSON ({error}): {run:?}"))
}

fn class<'a>(document: &'a Value, name: &str) -> &'a Value {
    document["classes"]
        .as_array()
        .expect("classes is a list")
        .iter()
        .find(|class| class["name"] == name)
        .unwrap_or_else(|| panic!("{name} is in the catalog output"))
}

#[test]
fn every_catalog_class_is_printed_once() {
    let document = catalog_json();
    let printed: Vec<&str> = document["classes"]
        .as_array()
        .expect("classes is a list")
        .iter()
        .map(|class| class["name"].as_str().expect("a class has a name"))
        .collect();
    let known: Vec<&str> = engine::catalog::catalog()
        .classes()
        .map(|class| class.name.as_str())
        .collect();
    assert_eq!(printed, known);
}

#[test]
fn members_have_the_agreed_shape_and_required_ones_come_first() {
    let document = catalog_json();
    for class in document["classes"].as_array().expect("classes is a list") {
        assert!(
            class["base"].is_string() || class["base"].is_null(),
            "{class}"
        );
        assert!(
            class["doc"].is_string() || class["doc"].is_null(),
            "{class}"
        );
        assert!(class["abstract"].is_boolean(), "{class}");
        let members = class["members"].as_array().expect("members is a list");
        let required: Vec<bool> = members
            .iter()
            .map(|member| member["required"].as_bool().expect("required is a boolean"))
            .collect();
        assert!(
            required.windows(2).all(|pair| pair[0] || !pair[1]),
            "required members first in {}",
            class["name"]
        );
        for member in members {
            assert!(
                member["name"].is_string() && member["class"].is_string(),
                "{member}"
            );
            assert!(member["default"].is_string() || member["default"].is_null());
        }
    }
}

#[test]
fn a_few_classes_as_snippets_read_them() {
    let document = catalog_json();
    for name in [
        "AnyRefNode",
        "AnySeg",
        "AnyRevoluteJoint",
        "AnyVar",
        "AnyBodyStudy",
    ] {
        let pretty = serde_json::to_string_pretty(class(&document, name)).expect("JSON");
        insta::assert_snapshot!(name, pretty);
    }
}
