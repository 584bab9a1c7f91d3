//! URIs as the client spells them (docs/contracts.md §5, "Paths and URIs"): for every document
//! the client opened, the server answers and publishes with the client's own URI string, byte
//! for byte; every other file gets the canonical spelling (VS Code's). Each case copies the
//! `fixtures/arm_nav` model into a folder whose name needs escaping and opens it with a spelling
//! other than the canonical one where the URI syntax allows one.

use std::path::Path;

use anyscript_tests::lsp::{LspClient, file_uri, position_of};
use anyscript_tests::workspace_root;
use serde_json::{Value, json};

/// A model error added to the main file's buffer: every case must see it published.
const SEEDED_ERROR: &str = "AnyVar Seeded = NoSuchThing;\n";

/// Copies the arm model into `dir`.
fn copy_arm_model(dir: &Path) {
    std::fs::create_dir_all(dir).expect("create the model folder");
    let fixture = workspace_root().join("tests/fixtures/arm_nav");
    for name in ["ArmNav.main.any", "Parameters.any", "Segments.any"] {
        std::fs::copy(fixture.join(name), dir.join(name)).expect("copy the fixture");
    }
}

fn open_text(client: &mut LspClient, uri: &str, text: &str) {
    client.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "anyscript", "version": 1, "text": text}}),
    );
}

fn at(uri: &str, position: Value) -> Value {
    json!({"textDocument": {"uri": uri}, "position": position})
}

/// Every URI in a `"uri"` or `"target"` anywhere in `value`, and the keys of `changes` maps.
fn uris_in(value: &Value, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (key, item) in map {
                match (key.as_str(), item) {
                    // A model tree's `target` is an absolute name, a link's a URI.
                    ("uri" | "target", Value::String(uri)) if uri.starts_with("file:") => {
                        out.push(uri.clone())
                    }
                    ("changes", Value::Object(changes)) => {
                        out.extend(changes.keys().cloned());
                        changes.values().for_each(|edits| uris_in(edits, out));
                    }
                    _ => uris_in(item, out),
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|item| uris_in(item, out)),
        _ => {}
    }
}

/// The URIs of the files of the arm model, as the server must answer them.
struct Spellings {
    main: String,
    segments: String,
    parameters: String,
}

/// Opens the model's main file and segments with the client's spellings (the segments file
/// untouched, the main file with [`SEEDED_ERROR`]) and checks every answer that names a file.
fn check_model(dir: &Path, spelled_dir: &str) {
    let root = dir.parent().expect("the model folder has a parent");
    let canonical_dir = file_uri(dir);
    let client_dir = format!(
        "{}/{spelled_dir}",
        file_uri(dir.parent().expect("the model folder has a parent"))
    );
    let uris = Spellings {
        main: format!("{client_dir}/ArmNav.main.any"),
        segments: format!("{client_dir}/Segments.any"),
        parameters: format!("{canonical_dir}/Parameters.any"),
    };
    let main_text = std::fs::read_to_string(dir.join("ArmNav.main.any")).expect("copied");
    let seeded = main_text.replacen("Main = {\n", &format!("Main = {{\n{SEEDED_ERROR}"), 1);
    let segments_text = std::fs::read_to_string(dir.join("Segments.any")).expect("copied");
    let mut client = LspClient::start();
    client.initialize(root, false, Value::Null);
    open_text(&mut client, &uris.segments, &segments_text);
    open_text(&mut client, &uris.main, &seeded);
    let diagnostics = client.diagnostics(&uris.main, Some(1));
    assert!(
        !diagnostics.is_empty(),
        "the seeded error is published for {}",
        uris.main
    );
    assert!(
        client.diagnostics(&uris.segments, Some(1)).is_empty(),
        "the segments file is published for the client's URI {}",
        uris.segments
    );

    let allowed = [&uris.main, &uris.segments, &uris.parameters];
    let mut answers = Vec::new();
    let use_site = position_of(&seeded, "..Segs.UpperArm.ElbowNode", 18);
    answers.push(client.request("textDocument/definition", at(&uris.main, use_site.clone())));
    answers.push(client.request(
        "textDocument/references",
        json!({"textDocument": {"uri": uris.main}, "position": use_site.clone(),
               "context": {"includeDeclaration": true}}),
    ));
    answers.push(client.request(
        "textDocument/rename",
        json!({"textDocument": {"uri": uris.main}, "position": use_site, "newName": "Elbow2"}),
    ));
    let links = client.request(
        "textDocument/documentLink",
        json!({"textDocument": {"uri": uris.main}}),
    );
    answers.push(links.clone());
    answers.push(client.request("workspace/symbol", json!({"query": "ElbowNode"})));
    answers.push(client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.modelTree", "arguments": [{"uri": uris.main}]}),
    ));
    answers.push(client.request(
        "textDocument/codeLens",
        json!({"textDocument": {"uri": uris.main}}),
    ));
    let mut named = Vec::new();
    for answer in &answers {
        assert!(answer.get("error").is_none(), "{answer:#}");
        uris_in(&answer["result"], &mut named);
    }
    assert!(
        named.contains(&uris.segments),
        "answers name the segments file: {named:#?}"
    );
    for uri in &named {
        assert!(
            allowed.contains(&uri),
            "{uri} is neither a URI the client opened nor the canonical one: {allowed:#?}"
        );
    }
    let targets: Vec<&str> = links["result"]
        .as_array()
        .map(|links| links.iter().filter_map(|l| l["target"].as_str()).collect())
        .unwrap_or_default();
    assert!(
        targets.contains(&uris.parameters.as_str()) && targets.contains(&uris.segments.as_str()),
        "{targets:#?}"
    );
    client.shutdown();
}

#[test]
fn a_plus_sign_left_unescaped_is_echoed() {
    let temp = tempfile::tempdir().expect("temporary directory");
    let dir = temp.path().join("AnyBody+ammr");
    copy_arm_model(&dir);
    check_model(&dir, "AnyBody+ammr");
}

#[test]
fn spaces_hashes_and_percent_signs_are_echoed() {
    let temp = tempfile::tempdir().expect("temporary directory");
    let dir = temp.path().join("my model #2 (100%)");
    copy_arm_model(&dir);
    // Lower-case escapes and unescaped parentheses: both are other spellings of the same path.
    check_model(&dir, "my%20model%20%232%20(100%25)");
}

#[test]
fn non_ascii_letters_with_lower_case_escapes_are_echoed() {
    let temp = tempfile::tempdir().expect("temporary directory");
    let dir = temp.path().join("Bizeps-é-ü");
    copy_arm_model(&dir);
    check_model(&dir, "Bizeps-%c3%a9-%c3%bc");
}

#[test]
fn drive_letter_uris_are_echoed_on_any_platform() {
    // On Linux no drive exists: `file:///c%3A/...` is the path `/c:/...`, which is not on disk,
    // so the open buffer is the whole model. The server must answer with the client's URI in
    // each spelling and must not fail on it.
    let model = format!("Main = {{\n  AnyVar A = 1;\n  {SEEDED_ERROR}}};\n");
    let temp = tempfile::tempdir().expect("temporary directory");
    let mut client = LspClient::start();
    client.initialize(temp.path(), false, Value::Null);
    for uri in [
        "file:///c%3A/Users/Me/AnyBody%2Bammr/Main.any",
        "file:///D:/Users/Me/AnyBody+ammr/Main.any",
    ] {
        open_text(&mut client, uri, &model);
        let diagnostics = client.diagnostics(uri, Some(1));
        assert!(
            !diagnostics.is_empty(),
            "the seeded error is published for {uri}"
        );
        let symbols = client.request(
            "textDocument/documentSymbol",
            json!({"textDocument": {"uri": uri}}),
        );
        assert!(symbols.get("error").is_none(), "{symbols:#}");
    }
    // A host names no local file on Linux: the document is ignored, the server keeps serving.
    open_text(&mut client, "file://server/share/Main.any", &model);
    let symbols = client.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": "file://server/share/Main.any"}}),
    );
    assert!(symbols.get("error").is_none(), "{symbols:#}");
    assert!(client.is_alive());
    client.shutdown();
}
