//! The server under faults of the client and of the disk (issue 17, "server under load and
//! faults"): a storm of cancellations, requests before `initialize` and after `shutdown`,
//! requests about files never opened, included files deleted, renamed or made unreadable while
//! the model is open, includes of device files, an include cycle through path macros and a
//! workspace of 500 main files. Each gets an answer or a clear diagnostic, and a request after
//! it is answered as ever.

use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

use anyscript_tests::lsp::{LspClient, file_uri};
use anyscript_tests::run_lsp_check;
use serde_json::{Value, json};

/// A request every test ends with: the server answers it, so it kept serving.
fn assert_serving(client: &mut LspClient, uri: &str) {
    let answer = client.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": uri}}),
    );
    assert!(answer.get("result").is_some(), "{answer}");
    assert!(client.is_alive(), "the server ended");
}

fn codes(diagnostics: &[Value]) -> Vec<&str> {
    diagnostics
        .iter()
        .filter_map(|d| d["code"].as_str())
        .collect()
}

fn messages(diagnostics: &[Value]) -> Vec<&str> {
    diagnostics
        .iter()
        .filter_map(|d| d["message"].as_str())
        .collect()
}

fn write(dir: &Path, name: &str, text: &str) {
    fs::write(dir.join(name), text).expect("fixture can be written");
}

/// A change of files on disk, as a client's file watcher reports it (1 created, 2 changed,
/// 3 deleted).
fn watched(client: &mut LspClient, changes: &[(&Path, u8)]) {
    let changes: Vec<Value> = changes
        .iter()
        .map(|(path, kind)| json!({"uri": file_uri(path), "type": kind}))
        .collect();
    client.notify(
        "workspace/didChangeWatchedFiles",
        json!({ "changes": changes }),
    );
}

#[test]
fn a_storm_of_cancellations_leaves_the_server_serving() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write(
        dir.path(),
        "M.main.any",
        "Main = { AnyVar a = 1; AnyVar b = .a; };\n",
    );
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&dir.path().join("M.main.any"), 1);
    client.diagnostics(&uri, Some(1));
    let at = json!({"textDocument": {"uri": uri}, "position": {"line": 0, "character": 17}});
    let started = Instant::now();
    let mut pending = Vec::new();
    for i in 0..2_000i64 {
        // Requests in flight, each cancelled at once, and cancellations of ids that never
        // were, of the wrong type and with no id at all.
        let id = client.send_request("textDocument/hover", at.clone());
        pending.push(id);
        client.notify("$/cancelRequest", json!({"id": id}));
        client.notify("$/cancelRequest", json!({"id": 1_000_000 + i}));
        client.notify("$/cancelRequest", json!({"id": format!("x{i}")}));
        client.notify("$/cancelRequest", json!({}));
        client.notify("$/cancelRequest", json!(null));
        client.notify("window/workDoneProgress/cancel", json!({"token": i}));
    }
    // Every request still gets an answer: its result or the "request cancelled" error.
    for id in pending {
        let answer = client.response(id);
        assert!(
            answer.get("result").is_some() || answer["error"]["code"] == json!(-32800),
            "{answer}"
        );
    }
    eprintln!(
        "cancellation storm: 2,000 requests and 10,000 cancellations answered in {:?}",
        started.elapsed()
    );
    let hover = client.request("textDocument/hover", at);
    assert!(hover["result"].is_object(), "{hover}");
    assert_serving(&mut client, &uri);
    client.shutdown();
}

#[test]
fn requests_before_initialize_and_after_shutdown_are_errors_not_crashes() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write(dir.path(), "M.main.any", "Main = { AnyVar a = 1; };\n");
    let uri = file_uri(&dir.path().join("M.main.any"));
    let mut client = LspClient::start();
    let at = json!({"textDocument": {"uri": uri}, "position": {"line": 0, "character": 17}});
    // Before `initialize`: "server not initialized" (-32002), notifications dropped.
    for method in ["textDocument/hover", "workspace/executeCommand", "shutdown"] {
        let answer = client.request(method, at.clone());
        assert_eq!(answer["error"]["code"], json!(-32002), "{method}: {answer}");
    }
    client.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "anyscript", "version": 1, "text": "Main = {};"}}),
    );
    assert!(client.is_alive());
    let init = client.initialize(dir.path(), false, Value::Null);
    assert!(init["result"]["capabilities"].is_object(), "{init}");
    // A second `initialize` is refused; the first stands.
    let again = client.request("initialize", json!({"capabilities": {}}));
    assert!(again.get("error").is_some(), "{again}");
    let uri = client.open(&dir.path().join("M.main.any"), 1);
    client.diagnostics(&uri, Some(1));
    assert_serving(&mut client, &uri);
    // After `shutdown`: every request is an "invalid request" error until `exit`.
    let shutdown = client.request("shutdown", Value::Null);
    assert_eq!(shutdown["result"], Value::Null, "{shutdown}");
    for method in ["textDocument/hover", "textDocument/completion", "shutdown"] {
        let answer = client.request(method, at.clone());
        assert_eq!(answer["error"]["code"], json!(-32600), "{method}: {answer}");
    }
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": "x"}]}),
    );
    assert!(
        client.is_alive(),
        "notifications after shutdown ended the server"
    );
    client.notify("exit", Value::Null);
    let deadline = Instant::now() + Duration::from_secs(10);
    while client.is_alive() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!client.is_alive(), "exit did not end the server");
}

#[test]
fn requests_about_files_never_opened_are_answered() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write(dir.path(), "M.main.any", "Main = { AnyVar a = 1; };\n");
    write(dir.path(), "OnDisk.any", "AnyVar x = 1;\n");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let open = client.open(&dir.path().join("M.main.any"), 1);
    client.diagnostics(&open, Some(1));
    let never = [
        file_uri(&dir.path().join("OnDisk.any")),
        file_uri(&dir.path().join("Absent.any")),
        "untitled:Untitled-1".to_owned(),
        "http://example.com/M.any".to_owned(),
        "file://otherhost/share/M.any".to_owned(),
        "file:///".to_owned(),
    ];
    for uri in &never {
        let at = json!({"textDocument": {"uri": uri}, "position": {"line": 0, "character": 3}});
        let document = json!({"textDocument": {"uri": uri}});
        let range =
            json!({"start": {"line": 0, "character": 0}, "end": {"line": 0, "character": 1}});
        for (method, params) in [
            ("textDocument/hover", at.clone()),
            ("textDocument/definition", at.clone()),
            ("textDocument/declaration", at.clone()),
            ("textDocument/completion", at.clone()),
            ("textDocument/prepareRename", at.clone()),
            (
                "textDocument/rename",
                json!({"textDocument": {"uri": uri}, "position": {"line": 0, "character": 3}, "newName": "y"}),
            ),
            (
                "textDocument/references",
                json!({"textDocument": {"uri": uri}, "position": {"line": 0, "character": 3}, "context": {"includeDeclaration": true}}),
            ),
            ("textDocument/documentSymbol", document.clone()),
            ("textDocument/documentLink", document.clone()),
            ("textDocument/documentColor", document.clone()),
            ("textDocument/foldingRange", document.clone()),
            ("textDocument/semanticTokens/full", document.clone()),
            (
                "textDocument/semanticTokens/range",
                json!({"textDocument": {"uri": uri}, "range": range}),
            ),
            ("textDocument/codeLens", document.clone()),
            (
                "textDocument/codeAction",
                json!({"textDocument": {"uri": uri}, "range": range, "context": {"diagnostics": []}}),
            ),
            (
                "textDocument/formatting",
                json!({"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": true}}),
            ),
            (
                "textDocument/selectionRange",
                json!({"textDocument": {"uri": uri}, "positions": [{"line": 0, "character": 3}]}),
            ),
        ] {
            let answer = client.request(method, params);
            assert!(
                answer.get("result").is_some() || answer.get("error").is_some(),
                "{method} {uri}: {answer}"
            );
            assert_ne!(
                answer["error"]["code"],
                json!(-32603),
                "{method} {uri}: {answer}"
            );
        }
        for command in [
            "anyscript.objectName",
            "anyscript.modelTree",
            "anyscript.modelInformation",
            "anyscript.operations",
            "anyscript.mainFiles",
            "anyscript.outputNames",
            "anyscript.studyOutput",
            "anyscript.runOperation",
        ] {
            let answer = client.request(
                "workspace/executeCommand",
                json!({"command": command, "arguments": [{"uri": uri, "position": {"line": 0, "character": 3}, "operation": "Main.Study.Kinematics", "study": "Main.Study"}]}),
            );
            assert!(
                answer.get("result").is_some() || answer["error"]["code"] == json!(-32602),
                "{command} {uri}: {answer}"
            );
        }
        // Changes and closes of what was never opened are logged, not fatal.
        client.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": "x"}]}),
        );
        client.notify(
            "textDocument/didClose",
            json!({"textDocument": {"uri": uri}}),
        );
        client.notify(
            "textDocument/didSave",
            json!({"textDocument": {"uri": uri}}),
        );
    }
    // Edits whose ranges lie past the end of an open document are clamped.
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": open, "version": 2}, "contentChanges": [
            {"range": {"start": {"line": 99, "character": 5}, "end": {"line": 3, "character": 0}}, "text": " "},
            {"range": {"start": {"line": 0, "character": 9999}, "end": {"line": 0, "character": 99999}}, "text": ""}
        ]}),
    );
    client.diagnostics(&open, Some(2));
    assert_serving(&mut client, &open);
    client.shutdown();
}

/// A main file that includes `Part.any`, open in the editor; `Part.any` only on disk.
fn model_with_a_part(dir: &Path) {
    write(
        dir,
        "M.main.any",
        "Main = {\n#include \"Part.any\"\n AnyVar b = a;\n};\n",
    );
    write(dir, "Part.any", "AnyVar a = 1;\n");
}

#[test]
fn an_included_file_deleted_or_renamed_while_open_is_reported() {
    let dir = tempfile::tempdir().expect("temporary directory");
    model_with_a_part(dir.path());
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let main_path = dir.path().join("M.main.any");
    let uri = client.open(&main_path, 1);
    assert_eq!(client.diagnostics(&uri, Some(1)), Vec::<Value>::new());

    let part = dir.path().join("Part.any");
    fs::remove_file(&part).expect("the part can be deleted");
    watched(&mut client, &[(&part, 3)]);
    let deleted = client.diagnostics(&uri, None);
    assert!(
        codes(&deleted).contains(&"include-not-found"),
        "{deleted:#?}"
    );

    // Back under another name: the include still names the old one.
    write(dir.path(), "Renamed.any", "AnyVar a = 1;\n");
    watched(&mut client, &[(&dir.path().join("Renamed.any"), 1)]);
    let renamed = client.diagnostics(&uri, None);
    assert!(
        codes(&renamed).contains(&"include-not-found"),
        "{renamed:#?}"
    );
    // And renamed back: the model is whole again.
    fs::rename(dir.path().join("Renamed.any"), &part).expect("rename");
    watched(
        &mut client,
        &[(&dir.path().join("Renamed.any"), 3), (&part, 1)],
    );
    let back = client.diagnostics(&uri, None);
    assert_eq!(back, Vec::<Value>::new());

    // The open main file itself deleted from disk: its buffer stands for it.
    fs::remove_file(&main_path).expect("the main file can be deleted");
    watched(&mut client, &[(&main_path, 3)]);
    client.change(&uri, 2, (2, 0), (2, 0), " ");
    assert_eq!(client.diagnostics(&uri, Some(2)), Vec::<Value>::new());
    // Closed, it is gone: its diagnostics are cleared, and the server goes on.
    client.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": uri}}),
    );
    let uri = client.open(&part, 1);
    client.diagnostics(&uri, Some(1));
    assert_serving(&mut client, &uri);
    client.shutdown();
}

#[test]
fn an_included_file_made_unreadable_is_reported_or_said_to_be_readable_as_root() {
    let dir = tempfile::tempdir().expect("temporary directory");
    model_with_a_part(dir.path());
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&dir.path().join("M.main.any"), 1);
    assert_eq!(client.diagnostics(&uri, Some(1)), Vec::<Value>::new());
    let part = dir.path().join("Part.any");
    set_mode(&part, 0o000);
    // Root reads a file whatever its mode says: then the model stays whole, and the test says
    // that it could not make the file unreadable.
    let readable = fs::read(&part).is_ok();
    watched(&mut client, &[(&part, 2)]);
    let after = client.diagnostics(&uri, None);
    if readable {
        eprintln!(
            "running as root: chmod 000 does not stop reads, so the unreadable case is not exercised"
        );
        assert_eq!(after, Vec::<Value>::new());
    } else {
        assert!(codes(&after).contains(&"include-not-found"), "{after:#?}");
        assert!(
            messages(&after)
                .iter()
                .any(|m| m.contains("permission denied")),
            "{after:#?}"
        );
    }
    set_mode(&part, 0o644);
    watched(&mut client, &[(&part, 2)]);
    assert_eq!(client.diagnostics(&uri, None), Vec::<Value>::new());
    assert_serving(&mut client, &uri);
    client.shutdown();
}

#[cfg(unix)]
fn set_mode(path: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    fs::set_permissions(path, fs::Permissions::from_mode(mode)).expect("chmod");
}

#[cfg(not(unix))]
fn set_mode(_: &Path, _: u32) {}

#[test]
#[cfg(target_os = "linux")]
fn including_a_device_file_is_refused_at_once() {
    let dir = tempfile::tempdir().expect("temporary directory");
    for device in ["zero", "urandom"] {
        write(
            dir.path(),
            &format!("{device}.main.any"),
            &format!("Main = {{\n#include \"/dev/{device}\"\n}};\n"),
        );
        // A data file that is a device too.
        write(
            dir.path(),
            &format!("{device}-data.main.any"),
            &format!(
                "Main = {{ AnyFunInterpol f = {{ Type = PiecewiseLinear; FileName = \"/dev/{device}\"; }}; }};\n"
            ),
        );
    }
    let started = Instant::now();
    let run = run_lsp_check(
        dir.path(),
        [
            "zero.main.any",
            "urandom.main.any",
            "zero-data.main.any",
            "urandom-data.main.any",
        ],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    assert_eq!(
        run.stdout.matches("not a regular file").count(),
        4,
        "{}",
        run.stdout
    );
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "{:?}",
        started.elapsed()
    );

    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    for name in ["zero.main.any", "urandom.main.any", "zero-data.main.any"] {
        let uri = client.open(&dir.path().join(name), 1);
        let diagnostics = client.diagnostics(&uri, Some(1));
        assert!(
            messages(&diagnostics)
                .iter()
                .any(|m| m.contains("not a regular file")),
            "{name}: {diagnostics:#?}"
        );
        assert_serving(&mut client, &uri);
    }
    let memory = client.resident_bytes().unwrap_or(0);
    assert!(memory < 512 * 1024 * 1024, "{} MiB", memory / (1024 * 1024));
    client.shutdown();
}

#[test]
fn an_include_cycle_through_path_macros_is_reported() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let sub = dir.path().join("Sub");
    fs::create_dir(&sub).expect("folder");
    // `#path` in the files and a macro from the settings, round and round.
    write(
        dir.path(),
        "Cycle.main.any",
        "#path HERE \"Sub\"\nMain = {\n#include \"<HERE>/A.any\"\n};\n",
    );
    write(&sub, "A.any", "AnyVar a = 1;\n#include \"<OTHER>/B.any\"\n");
    write(&sub, "B.any", "AnyVar b = 2;\n#include \"<HERE>/A.any\"\n");
    let sub_path = sub.to_string_lossy().into_owned();
    let run = run_lsp_check(
        dir.path(),
        ["-p", &format!("OTHER={sub_path}"), "Cycle.main.any"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(run.stdout.contains("include-cycle"), "{}", run.stdout);

    let mut client = LspClient::start();
    client.initialize(
        dir.path(),
        false,
        json!({"anyscript": {"pathMacros": {"OTHER": sub_path}}}),
    );
    let main = client.open(&dir.path().join("Cycle.main.any"), 1);
    client.diagnostics(&main, Some(1));
    let b = client.open(&sub.join("B.any"), 1);
    let diagnostics = client.diagnostics(&b, Some(1));
    assert!(
        codes(&diagnostics).contains(&"include-cycle"),
        "{diagnostics:#?}"
    );
    assert_serving(&mut client, &main);
    client.shutdown();
}

#[test]
fn a_workspace_of_500_main_files_is_served_in_bounded_memory() {
    let dir = tempfile::tempdir().expect("temporary directory");
    for i in 0..500 {
        let folder = dir.path().join(format!("Model{i:03}"));
        fs::create_dir(&folder).expect("folder");
        write(
            &folder,
            &format!("Model{i:03}.main.any"),
            &format!("Main = {{\n#include \"Part.any\"\n AnyVar b{i} = a * 2;\n}};\n"),
        );
        write(&folder, "Part.any", &format!("AnyVar a = {i};\n"));
    }
    let started = Instant::now();
    let run = run_lsp_check(dir.path(), ["."]);
    assert_eq!(run.code, Some(0), "{}", run.stdout);
    assert!(run.stdout.contains("in 500 models"), "{}", run.stdout);
    eprintln!("lsp-check on 500 main files: {:?}", started.elapsed());

    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let baseline = client.resident_bytes();
    // A part opened before its model was: the nearest main file holds it.
    for i in [0, 250, 499] {
        let part = client.open(&dir.path().join(format!("Model{i:03}/Part.any")), 1);
        assert_eq!(client.diagnostics(&part, Some(1)), Vec::<Value>::new());
        let hover = client.request(
            "textDocument/hover",
            json!({"textDocument": {"uri": part}, "position": {"line": 0, "character": 7}}),
        );
        assert!(hover["result"].is_object(), "Model{i:03}: {hover}");
    }
    let mains = client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.mainFiles", "arguments": [{"uri": file_uri(&dir.path().join("Model000/Part.any"))}]}),
    );
    assert_eq!(
        mains["result"]["candidates"].as_array().map(Vec::len),
        Some(500),
        "{mains}"
    );
    let symbols = client.request("workspace/symbol", json!({"query": "b2"}));
    assert!(symbols.get("result").is_some(), "{symbols}");
    if let (Some(before), Some(after)) = (baseline, client.resident_bytes()) {
        eprintln!(
            "500 main files: resident {} MiB after start, {} MiB after three models",
            before / (1024 * 1024),
            after / (1024 * 1024)
        );
        assert!(after < 256 * 1024 * 1024, "{} MiB", after / (1024 * 1024));
    }
    let uri = file_uri(&dir.path().join("Model499/Part.any"));
    assert_serving(&mut client, &uri);
    client.shutdown();
}
