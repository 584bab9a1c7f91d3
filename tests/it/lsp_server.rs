//! The language server driven over stdio as an editor drives it: the real binary, real
//! messages, on the bundled arm model and on fixtures written into a temporary folder.

use anyscript_tests::lsp::{LspClient, file_uri, position_of};
use anyscript_tests::workspace_root;
use serde_json::{Value, json};

fn example_dir() -> std::path::PathBuf {
    workspace_root().join("examples/arm2d")
}

fn codes(diagnostics: &[Value]) -> Vec<String> {
    diagnostics
        .iter()
        .map(|d| {
            format!(
                "{}:{}",
                d["range"]["start"]["line"],
                d["code"].as_str().unwrap_or("")
            )
        })
        .collect()
}

#[test]
fn the_example_model_has_no_diagnostics_and_names_resolve() {
    let dir = example_dir();
    let main = dir.join("Arm2D.main.any");
    let mut client = LspClient::start();
    let init = client.initialize(&dir, true, Value::Null);
    assert_eq!(
        init["result"]["capabilities"]["positionEncoding"],
        json!("utf-8")
    );
    let uri = client.open(&main, 1);
    let diagnostics = client.diagnostics(&uri, Some(1));
    assert!(diagnostics.is_empty(), "{diagnostics:#?}");

    let text = std::fs::read_to_string(&main).expect("example exists");
    // `..Segs.UpperArm.ElbowNode` in the elbow joint.
    let position = position_of(&text, "&UpperArmNode = ..Segs.UpperArm.ElbowNode", 32);
    let name = client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.objectName", "arguments": [{"uri": uri, "position": position}]}),
    );
    assert_eq!(
        name["result"],
        json!("Main.ArmModel.Segs.UpperArm.ElbowNode")
    );

    let definition = client.request(
        "textDocument/definition",
        json!({"textDocument": {"uri": uri}, "position": position}),
    );
    let expected = position_of(&text, "AnyRefNode ElbowNode = {sRel = {0.2", 11);
    assert_eq!(definition["result"]["uri"], json!(uri));
    assert_eq!(definition["result"]["range"]["start"], expected);
    client.shutdown();
}

#[test]
fn edits_publish_versioned_diagnostics_and_clear_them_when_fixed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("Model.main.any");
    std::fs::write(
        &main,
        "Main = {\n  AnyFolder F = {\n    AnyVar a = 1;\n    AnyVar b = a*2;\n  };\n};\n",
    )
    .expect("fixture written");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());

    // Rename `a` in its use only: `b = q*2` is unresolved (`x` would be the axis constant).
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2},
               "contentChanges": [{"range": {"start": {"line": 3, "character": 15}, "end": {"line": 3, "character": 16}}, "text": "q"}]}),
    );
    let diagnostics = client.diagnostics(&uri, Some(2));
    assert_eq!(codes(&diagnostics), ["3:unresolved-object"]);
    assert_eq!(diagnostics[0]["source"], json!("anyscript"));

    // A missing `;`: the syntax error is on the line where it is missing.
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 3},
               "contentChanges": [{"range": {"start": {"line": 3, "character": 15}, "end": {"line": 3, "character": 19}}, "text": "a*2"}]}),
    );
    let diagnostics = client.diagnostics(&uri, Some(3));
    assert_eq!(codes(&diagnostics), ["3:syntax-error"], "{diagnostics:#?}");

    // Fixed again: the same publication, now empty.
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 4},
               "contentChanges": [{"range": {"start": {"line": 3, "character": 18}, "end": {"line": 3, "character": 18}}, "text": ";"}]}),
    );
    assert!(client.diagnostics(&uri, Some(4)).is_empty());
    client.shutdown();
}

#[test]
fn an_error_in_an_included_file_shows_in_that_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("Model.main.any");
    std::fs::create_dir_all(dir.path().join("Model")).expect("dir");
    std::fs::write(&main, "Main = {\n  #include \"Model/Parts.any\"\n};\n").expect("main");
    let part = dir.path().join("Model/Parts.any");
    std::fs::write(&part, "AnyFolder P = {\n  AnyVar v = .Nowhere;\n};\n").expect("part");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    let part_diagnostics = client.diagnostics(&file_uri(&part), None);
    assert_eq!(codes(&part_diagnostics), ["1:unresolved-object"]);
    client.shutdown();
}

#[test]
fn a_missing_include_resolves_when_the_file_is_created() {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("Model.main.any");
    std::fs::write(
        &main,
        "Main = {\n  #include \"Parts.any\"\n  AnyVar w = P.v;\n};\n",
    )
    .expect("main");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&main, 1);
    let before = client.diagnostics(&uri, Some(1));
    assert!(
        codes(&before).contains(&"1:include-not-found".to_owned()),
        "{before:#?}"
    );
    // The file appears on disk: the model is analysed afresh (the previous analysis never
    // read that file, so it cannot tell by comparing texts).
    let part = dir.path().join("Parts.any");
    std::fs::write(&part, "AnyFolder P = {\n  AnyVar v = 1;\n};\n").expect("part");
    client.notify(
        "workspace/didChangeWatchedFiles",
        json!({"changes": [{"uri": file_uri(&part), "type": 1}]}),
    );
    let after = client.diagnostics(&uri, None);
    assert!(after.is_empty(), "{after:#?}");
    client.shutdown();
}

#[test]
fn a_missing_data_file_is_an_error_until_the_file_appears() {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("Table.main.any");
    std::fs::write(
        &main,
        "Main = {\n  AnyFunInterpol Curve = {\n    Type = PiecewiseLinear;\n    FileName = \"Data\\curve.txt\";\n  };\n};\n",
    )
    .expect("main");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&main, 1);
    let before = client.diagnostics(&uri, Some(1));
    // Line 4 of the file (LSP lines count from 0).
    assert_eq!(codes(&before), ["3:data-file-not-found"], "{before:#?}");
    std::fs::create_dir_all(dir.path().join("Data")).expect("dir");
    let table = dir.path().join("Data/curve.txt");
    std::fs::write(&table, "0 0\n1 2\n").expect("table");
    client.notify(
        "workspace/didChangeWatchedFiles",
        json!({"changes": [{"uri": file_uri(&table), "type": 1}]}),
    );
    let after = client.diagnostics(&uri, None);
    assert!(after.is_empty(), "{after:#?}");
    client.shutdown();
}

#[test]
fn bad_input_gets_an_error_or_is_ignored_and_the_server_keeps_serving() {
    let dir = example_dir();
    let mut client = LspClient::start();
    client.initialize(&dir, false, Value::Null);
    // Malformed JSON, an unknown method, a request for a document that is not open, an edit of a
    // document that is not open, an edit far out of range.
    client.send_raw(b"Content-Length: 9\r\n\r\n{not json");
    let unknown = client.request("anyscript/noSuchMethod", json!({}));
    assert!(unknown.get("error").is_some(), "{unknown}");
    let ghost = file_uri(&dir.join("Ghost.any"));
    let hover = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": ghost}, "position": {"line": 0, "character": 0}}),
    );
    assert!(hover.get("result").is_some(), "{hover}");
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": ghost, "version": 2}, "contentChanges": [{"text": "x"}]}),
    );
    let uri = client.open(&dir.join("Arm2D.main.any"), 1);
    client.diagnostics(&uri, Some(1));
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2},
               "contentChanges": [{"range": {"start": {"line": 9999, "character": 5}, "end": {"line": 10000, "character": 0}}, "text": "// appended\n"}]}),
    );
    client.diagnostics(&uri, Some(2));
    let command = client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.noSuchCommand", "arguments": []}),
    );
    assert!(command.get("error").is_some());
    assert!(client.is_alive());
    client.shutdown();
}

#[test]
fn formatting_fixes_indentation_and_keeps_every_token() {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("Model.main.any");
    let text = "Main = {\nAnyFolder F = {\n        AnyVar a   =   1;\n  AnyVar b = a;};\n};\n";
    std::fs::write(&main, text).expect("fixture written");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&main, 1);
    client.diagnostics(&uri, Some(1));
    let response = client.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": true}}),
    );
    let edits = response["result"].as_array().cloned().unwrap_or_default();
    assert!(!edits.is_empty(), "{response}");
    // Apply the edits (from the end, so earlier positions stay valid) and compare.
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut sorted = edits.clone();
    sorted.sort_by_key(|e| {
        (
            std::cmp::Reverse(e["range"]["start"]["line"].as_u64()),
            std::cmp::Reverse(e["range"]["start"]["character"].as_u64()),
        )
    });
    let mut joined = lines.join("\n") + "\n";
    for edit in sorted {
        let offset = |position: &Value| {
            let line = position["line"].as_u64().unwrap_or(0) as usize;
            let character = position["character"].as_u64().unwrap_or(0) as usize;
            joined
                .split_inclusive('\n')
                .take(line)
                .map(str::len)
                .sum::<usize>()
                + character
        };
        let start = offset(&edit["range"]["start"]);
        let end = offset(&edit["range"]["end"]);
        joined.replace_range(start..end, edit["newText"].as_str().unwrap_or(""));
    }
    lines.clear();
    let squash = |s: &str| s.split_whitespace().collect::<String>();
    assert_eq!(squash(&joined), squash(text), "tokens kept");
    assert!(joined.contains("\n    AnyVar a = 1;\n"), "{joined}");
    client.shutdown();
}

/// (line, column, severity, code, message) of each diagnostic `lsp-check --format json` reports
/// for `file` (a path relative to `dir`), lines and columns 0-based as the server's.
fn lsp_check_diagnostics(dir: &std::path::Path, main: &str, file: &str) -> Vec<String> {
    let run = anyscript_tests::run_lsp_check(dir, ["--format", "json", main]);
    let report: Value = serde_json::from_str(&run.stdout)
        .unwrap_or_else(|error| panic!("not JSON ({error}): {run:?}"));
    let mut found: Vec<String> = report["diagnostics"]
        .as_array()
        .cloned()
        .unwrap_or_default()
        .iter()
        .filter(|d| d["file"].as_str().is_some_and(|f| f.ends_with(file)))
        .map(|d| {
            format!(
                "{}:{} {} {} {}",
                d["line"].as_i64().unwrap_or(0) - 1,
                d["column"].as_i64().unwrap_or(0) - 1,
                d["severity"].as_str().unwrap_or(""),
                d["code"].as_str().unwrap_or(""),
                d["message"].as_str().unwrap_or("")
            )
        })
        .collect();
    found.sort();
    found
}

/// The same shape for the server's published diagnostics.
fn published(diagnostics: &[Value]) -> Vec<String> {
    let severity = |d: &Value| match d["severity"].as_i64() {
        Some(1) => "error",
        Some(2) => "warning",
        Some(3) => "info",
        _ => "hint",
    };
    let mut found: Vec<String> = diagnostics
        .iter()
        .map(|d| {
            format!(
                "{}:{} {} {} {}",
                d["range"]["start"]["line"],
                d["range"]["start"]["character"],
                severity(d),
                d["code"].as_str().unwrap_or(""),
                d["message"].as_str().unwrap_or("")
            )
        })
        .collect();
    found.sort();
    found
}

/// The main file of the typing tests: a fixed frame with a node, a joint and `Model/Refs.any`.
const TYPING_MAIN: &str = "Main = {\n  AnyFolder Model = {\n    AnyFixedRefFrame GlobalRef = {\n      AnyRefNode DeltodeusA = { sRel = {0, 0, 0}; };\n    };\n    AnyFolder Segs = {\n      AnySeg Arm = { Mass = 1; Jii = {1, 1, 1}; AnyRefNode Node = { sRel = {0, 0, 0}; }; };\n    };\n    #include \"Model/Refs.any\"\n  };\n};\n";

/// The included file, clean.
const TYPING_REFS: &str = "AnyFolder Refs = {\n  AnyRefNode &Org = .GlobalRef.DeltodeusA;\n  AnyVar Scale = 1.0;\n  AnyRevoluteJoint Hinge = {\n    Axis = z;\n    AnyRefFrame &Ground = ..GlobalRef;\n    AnyRefNode &Arm = ..Segs.Arm.Node;\n  };\n};\n";

/// Opens the typing model, replaces `old` (on `line` of `Model/Refs.any`, the first
/// occurrence) by nothing and types `typed` a character at a time, one `didChange` each, as a
/// user does; then returns the diagnostics the server settled on for that file and those
/// `lsp-check` gives for the same text on disk.
fn typed_and_checked(line: usize, old: &str, typed: &str) -> (Vec<String>, Vec<String>) {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir_all(dir.path().join("Model")).expect("dir");
    let main = dir.path().join("Arm.main.any");
    std::fs::write(&main, TYPING_MAIN).expect("main");
    let part = dir.path().join("Model/Refs.any");
    std::fs::write(&part, TYPING_REFS).expect("part");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let main_uri = client.open(&main, 1);
    assert!(client.diagnostics(&main_uri, Some(1)).is_empty());
    let uri = client.open(&part, 1);
    assert!(client.diagnostics(&uri, None).is_empty());

    let text_line = TYPING_REFS.lines().nth(line).expect("the line exists");
    let start = text_line.find(old).expect("the text is on the line");
    let mut version = 2;
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": version},
               "contentChanges": [{"range": {"start": {"line": line, "character": start},
                                             "end": {"line": line, "character": start + old.len()}},
                                   "text": ""}]}),
    );
    for (offset, character) in typed.chars().enumerate() {
        version += 1;
        client.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": uri, "version": version},
                   "contentChanges": [{"range": {"start": {"line": line, "character": start + offset},
                                                 "end": {"line": line, "character": start + offset}},
                                       "text": character.to_string()}]}),
        );
    }
    let editor = client
        .settled_diagnostics(&uri, std::time::Duration::from_millis(1500))
        .expect("the server published diagnostics for the edited file");
    client.shutdown();

    let mut lines: Vec<String> = TYPING_REFS.lines().map(str::to_owned).collect();
    lines[line] = format!(
        "{}{typed}{}",
        &text_line[..start],
        &text_line[start + old.len()..]
    );
    std::fs::write(&part, lines.join("\n") + "\n").expect("part as typed");
    let command_line = lsp_check_diagnostics(dir.path(), "Arm.main.any", "Refs.any");
    (published(&editor), command_line)
}

#[test]
fn typing_a_typo_in_a_reference_gives_what_lsp_check_gives() {
    let (editor, command_line) = typed_and_checked(1, "DeltodeusA", "DeltodeusAx");
    assert!(
        command_line.iter().any(|d| d.contains("DeltodeusAx")),
        "lsp-check reports the typo: {command_line:?}"
    );
    assert_eq!(editor, command_line);
}

#[test]
fn typing_a_misspelt_member_gives_lsp_checks_error() {
    let (editor, command_line) = typed_and_checked(4, "Axis", "Axisq");
    assert!(
        command_line
            .iter()
            .any(|d| d.contains("error unknown-member") && d.contains("Did you mean 'Axis'?")),
        "{command_line:?}"
    );
    assert_eq!(editor, command_line);
}

#[test]
fn typing_a_typo_into_a_value_gives_what_lsp_check_gives() {
    // A value edit: the server patches the model instead of building it again.
    let (editor, command_line) = typed_and_checked(2, "1.0", ".Segs.Armm.Mass");
    assert!(
        command_line
            .iter()
            .any(|d| d.contains("error unresolved-object") && d.contains("Armm")),
        "{command_line:?}"
    );
    assert_eq!(editor, command_line);
}
