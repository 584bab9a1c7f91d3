//! Completion, its resolve and the "Copy absolute name" code action, driven over stdio as an
//! editor drives them, on the arm model in `tests/fixtures/arm2d`. Each test edits the open main
//! file and asks at once, without waiting for the edit's analysis: completion answers from the
//! analysis it has.

use std::path::PathBuf;

use anyscript_tests::lsp::{LspClient, position_of};
use anyscript_tests::workspace_root;
use serde_json::{Value, json};

fn fixture_dir() -> PathBuf {
    workspace_root().join("tests/fixtures/arm2d")
}

fn main_text() -> String {
    std::fs::read_to_string(fixture_dir().join("ArmModel.main.any")).expect("fixture exists")
}

/// A server with the arm model open and analysed; `snippets` says whether the client takes
/// snippets.
fn open_model(snippets: bool) -> (LspClient, String) {
    let dir = fixture_dir();
    let mut client = LspClient::start();
    let capabilities = json!({
        "general": {"positionEncodings": ["utf-16"]},
        "textDocument": {"completion": {"completionItem": {"snippetSupport": snippets}}},
    });
    let init = client.initialize_with(&dir, capabilities, Value::Null);
    let completion = &init["result"]["capabilities"]["completionProvider"];
    assert_eq!(completion["resolveProvider"], json!(true), "{init}");
    let uri = client.open(&dir.join("ArmModel.main.any"), 1);
    let diagnostics = client.diagnostics(&uri, Some(1));
    assert!(
        diagnostics.is_empty(),
        "the fixture is clean: {diagnostics:#?}"
    );
    (client, uri)
}

/// Replaces the first `old` of the main file with `new` (version 2), and asks for completion at
/// the first `$0` of `new`. Returns the items, sorted as an editor sorts them.
fn complete_after_edit(client: &mut LspClient, uri: &str, old: &str, new: &str) -> Vec<Value> {
    let text = main_text();
    assert!(text.contains(old), "{old:?} is in the fixture");
    let edited = text.replacen(old, new, 1);
    let cursor = edited.find("$0").expect("the new text has a cursor");
    let edited_text = edited.replacen("$0", "", 1);
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2},
               "contentChanges": [{"text": edited_text}]}),
    );
    let position = position_of(&edited, "$0", 0);
    assert_eq!(
        edited[..cursor].matches('\n').count() as u64,
        position["line"]
    );
    complete_at(client, uri, position)
}

fn complete_at(client: &mut LspClient, uri: &str, position: Value) -> Vec<Value> {
    let response = client.request(
        "textDocument/completion",
        json!({"textDocument": {"uri": uri}, "position": position}),
    );
    let result = &response["result"];
    let mut items = result["items"]
        .as_array()
        .or_else(|| result.as_array())
        .cloned()
        .unwrap_or_else(|| panic!("a completion list: {response}"));
    items.sort_by(|a, b| {
        let key = |item: &Value| {
            item["sortText"]
                .as_str()
                .or(item["label"].as_str())
                .unwrap_or("")
                .to_owned()
        };
        key(a).cmp(&key(b))
    });
    items
}

fn labels(items: &[Value]) -> Vec<String> {
    items
        .iter()
        .filter_map(|item| item["label"].as_str().map(str::to_owned))
        .collect()
}

fn item<'a>(items: &'a [Value], label: &str) -> &'a Value {
    items
        .iter()
        .find(|item| item["label"] == json!(label))
        .unwrap_or_else(|| panic!("{label} not offered in {:?}", labels(items)))
}

#[test]
fn after_dot_dot_segs_exactly_the_segments() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "AnyRefNode &Arm = ..Segs.UpperArm.ShoulderNode;",
        "AnyRefNode &Arm = ..Segs.$0;",
    );
    assert_eq!(labels(&items), ["ForeArm", "UpperArm"]);
    client.shutdown();
}

#[test]
fn after_any_re_the_any_re_classes() {
    let catalog: Value = serde_json::from_str(
        &std::fs::read_to_string(workspace_root().join("engine/model/src/catalog/classes.json"))
            .expect("the catalog data"),
    )
    .expect("valid JSON");
    let expected: Vec<String> = catalog["classes"]
        .as_array()
        .expect("classes")
        .iter()
        .filter(|class| class["synthetic"] != json!(true))
        .filter_map(|class| class["name"].as_str())
        .filter(|name| name.starts_with("AnyRe"))
        .map(str::to_owned)
        .collect();
    assert!(expected.len() >= 4, "{expected:?}");
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "    AnyFolder Segs = {\n",
        "    AnyFolder Segs = {\n      AnyRe$0\n",
    );
    let offered = labels(&items);
    for name in ["AnyRefNode", "AnyRevoluteJoint"]
        .iter()
        .map(|name| name.to_string())
        .chain(expected)
    {
        assert!(offered.contains(&name), "{name} not in {offered:?}");
    }
    // A class comes as the class inserter's template, `<ObjectName>` the first tab stop.
    let node = item(&items, "AnyRefNode");
    assert_eq!(node["insertTextFormat"], json!(2));
    let text = node["textEdit"]["newText"].as_str().expect("an edit");
    assert!(
        text.starts_with("AnyRefNode ${1:<ObjectName>} = {"),
        "{text}"
    );
    assert!(text.contains("//sRel = "), "{text}");
    // The edit replaces what was typed.
    assert_eq!(
        node["textEdit"]["range"]["end"]["character"]
            .as_u64()
            .expect("a position")
            - node["textEdit"]["range"]["start"]["character"]
                .as_u64()
                .expect("a position"),
        "AnyRe".len() as u64
    );
    client.shutdown();
}

#[test]
fn inside_a_revolute_joint_axis_and_the_reference_slots() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "      AnyRevoluteJoint Shoulder = {\n        Axis = z;\n        AnyRefNode &Ground = ..GlobalRef.Shoulder;\n        AnyRefNode &Arm = ..Segs.UpperArm.ShoulderNode;\n      };",
        "      AnyRevoluteJoint Shoulder = { $0 };",
    );
    let offered = labels(&items);
    let axis = item(&items, "Axis");
    assert_eq!(
        axis["textEdit"]["newText"],
        json!("Axis = ${1|z,x,y|};$0"),
        "{axis}"
    );
    let slot = item(&items, "AnyRefFrame &… (frames)");
    assert_eq!(
        slot["textEdit"]["newText"],
        json!(
            "AnyRefFrame &${1:<Insert name0>} = ${2:<Insert object reference (or full object definition)>};"
        )
    );
    // The unassigned members come before the classes.
    let position = |label: &str| offered.iter().position(|l| l == label);
    assert!(position("Axis") < position("AnySeg"), "{offered:?}");
    client.shutdown();
}

#[test]
fn without_snippet_support_items_are_plain_text() {
    let (mut client, uri) = open_model(false);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "    AnyFolder Segs = {\n",
        "    AnyFolder Segs = {\n      AnyRe$0\n",
    );
    let node = item(&items, "AnyRefNode");
    assert_eq!(node["insertTextFormat"], json!(1));
    let text = node["textEdit"]["newText"].as_str().expect("an edit");
    assert!(text.starts_with("AnyRefNode <ObjectName> = {"), "{text}");
    assert!(!text.contains("${"), "{text}");
    client.shutdown();
}

#[test]
fn axis_offers_x_y_z_first() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "        Axis = z;\n        AnyRefNode &Upper",
        "        Axis = $0\n        AnyRefNode &Upper",
    );
    assert_eq!(&labels(&items)[..3], ["x", "y", "z"]);
    client.shutdown();
}

#[test]
fn after_main_dot_mains_children() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(&mut client, &uri, "tEnd = 1.0;", "tEnd = Main.$0;");
    assert_eq!(labels(&items), ["ArmModel", "ArmStudy"]);
    client.shutdown();
}

#[test]
fn a_reference_offers_absolute_names() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "AnyRefNode &Arm = ..Segs.UpperArm.ShoulderNode;",
        "AnyRefNode &Arm = Palm$0;",
    );
    assert!(
        labels(&items).contains(&"Main.ArmModel.Segs.ForeArm.PalmNode".to_owned()),
        "{:?}",
        labels(&items)
    );
    client.shutdown();
}

#[test]
fn include_strings_offer_the_files_of_the_folder() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "#include \"Model/Parameters.any\"",
        "#include \"Model/$0\"",
    );
    assert_eq!(labels(&items), ["Muscles.any", "Parameters.any"]);
    assert_eq!(item(&items, "Muscles.any")["kind"], json!(17));
    // At the start of the string: the folder and the path names (`#path` ones from the
    // analysis that includes Parameters.any again, so wait for it).
    let position = position_of(&main_text(), "#include \"Model/Parameters.any\"", 10);
    let text = main_text();
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 3}, "contentChanges": [{"text": text}]}),
    );
    client.diagnostics(&uri, Some(3));
    let items = complete_at(&mut client, &uri, position);
    let offered = labels(&items);
    assert_eq!(
        offered.first().map(String::as_str),
        Some("Model"),
        "{offered:?}"
    );
    assert!(
        offered.contains(&"<ARM_DATA_DIR>".to_owned()),
        "{offered:?}"
    );
    assert_eq!(
        item(&items, "Model")["textEdit"]["newText"],
        json!("Model/")
    );
    client.shutdown();
}

#[test]
fn define_and_path_names_are_offered() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(&mut client, &uri, "nStep = 20;", "nStep = $0;");
    let offered = labels(&items);
    for name in ["UPPER_ARM_MASS", "FORE_ARM_MASS", "ARM_DATA_DIR"] {
        assert!(
            offered.contains(&name.to_owned()),
            "{name} not in {offered:?}"
        );
    }
    client.shutdown();
}

#[test]
fn an_unparsable_buffer_still_gets_answers() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "AnyFolder Segs = {",
        "AnyFolder Segs = { }}} = ;; AnySeg S = {\n Ma$0\n",
    );
    assert_eq!(labels(&items).first().map(String::as_str), Some("Mass"));
    assert!(client.is_alive());
    client.shutdown();
}

#[test]
fn resolve_gives_the_documentation() {
    let (mut client, uri) = open_model(true);
    let items = complete_after_edit(
        &mut client,
        &uri,
        "    AnyFolder Segs = {\n",
        "    AnyFolder Segs = {\n      AnyRe$0\n",
    );
    let joint = item(&items, "AnyRevoluteJoint").clone();
    assert!(joint.get("documentation").is_none());
    let resolved = client.request("completionItem/resolve", joint);
    let docs = resolved["result"]["documentation"]["value"]
        .as_str()
        .unwrap_or_else(|| panic!("documentation: {resolved}"));
    assert!(docs.contains("hinge"), "{docs}");
    assert!(docs.contains("AnyRevoluteJoint : AnyJoint"), "{docs}");
    client.shutdown();
}

#[test]
fn copy_absolute_name_is_a_code_action_that_runs_object_name() {
    let (mut client, uri) = open_model(true);
    let text = main_text();
    let position = position_of(&text, "..Segs.ForeArm.ElbowNode", 16);
    let response = client.request(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": uri}, "range": {"start": position, "end": position},
               "context": {"diagnostics": []}}),
    );
    let actions = response["result"].as_array().expect("code actions");
    let action = actions
        .iter()
        .find(|action| {
            action["title"]
                .as_str()
                .is_some_and(|title| title.starts_with("Copy absolute name"))
        })
        .unwrap_or_else(|| panic!("no Copy absolute name in {response}"));
    assert_eq!(
        action["title"],
        json!("Copy absolute name (Main.ArmModel.Segs.ForeArm.ElbowNode)")
    );
    let command = &action["command"];
    assert_eq!(command["command"], json!("anyscript.objectName"));
    let name = client.request(
        "workspace/executeCommand",
        json!({"command": command["command"], "arguments": command["arguments"]}),
    );
    assert_eq!(
        name["result"],
        json!("Main.ArmModel.Segs.ForeArm.ElbowNode")
    );
    client.shutdown();
}
