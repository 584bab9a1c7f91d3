//! Hostile input end to end (`docs/contracts.md`, "Limits"): models nested 200,000 deep and
//! macros that double without end get a clear error from `lsp-check` (exit status 1, no crash)
//! and from the server, which goes on answering; a panic in a request or an analysis (the
//! server's test-only hook) answers that request with an error and the server keeps serving.

use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

use anyscript_tests::lsp::LspClient;
use anyscript_tests::run_lsp_check;
use serde_json::{Value, json};

const N: usize = 200_000;

/// The hostile models: file name, text, the code each must give.
fn hostile() -> Vec<(&'static str, String, &'static str)> {
    let mut doubling = String::from("#define X0 1\n");
    for i in 1..64 {
        doubling.push_str(&format!("#define X{i} X{} + X{}\n", i - 1, i - 1));
    }
    doubling.push_str("Main = { AnyVar x = X63; };\n");
    vec![
        (
            "Braces.main.any",
            format!(
                "Main = {{\n{}{}\n}};\n",
                "AnyFolder F = {".repeat(N),
                "};".repeat(N)
            ),
            "nesting-too-deep",
        ),
        (
            "Parens.main.any",
            format!(
                "Main = {{ AnyVar x = {}1{}; }};\n",
                "(".repeat(N),
                ")".repeat(N)
            ),
            "nesting-too-deep",
        ),
        (
            "Arrays.main.any",
            format!(
                "Main = {{ AnyVar x = {}1{}; }};\n",
                "{".repeat(N),
                "}".repeat(N)
            ),
            "nesting-too-deep",
        ),
        (
            "Indices.main.any",
            format!(
                "Main = {{ AnyVar a = 1; AnyVar x = a{}; }};\n",
                "[0]".repeat(N)
            ),
            "nesting-too-deep",
        ),
        (
            "Mixed.main.any",
            format!(
                "Main = {{ AnyVar x = {}1{}; }};\n",
                "({".repeat(N / 2),
                "})".repeat(N / 2)
            ),
            "nesting-too-deep",
        ),
        (
            "Minus.main.any",
            format!("Main = {{ AnyVar x = {}1; }};\n", "- ".repeat(N)),
            "nesting-too-deep",
        ),
        (
            "Sum.main.any",
            format!(
                "Main = {{ AnyVar a = 1; AnyVar x = a{}; }};\n",
                "+a".repeat(100_000)
            ),
            "nesting-too-deep",
        ),
        (
            "Dots.main.any",
            format!(
                "Main = {{ AnyVar a = 1; AnyVar x = {}a; }};\n",
                ".".repeat(100_000)
            ),
            "unresolved-object",
        ),
        ("Doubling.main.any", doubling, "expansion-limit"),
    ]
}

fn write_all(dir: &Path) {
    for (name, text, _) in hostile() {
        fs::write(dir.join(name), text).expect("fixture can be written");
    }
}

#[test]
fn lsp_check_answers_hostile_models_with_a_clear_error() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write_all(dir.path());
    for (name, _, code) in hostile() {
        let started = Instant::now();
        let run = run_lsp_check(dir.path(), [name]);
        let took = started.elapsed();
        assert_eq!(run.code, Some(1), "{name}: {run:?}");
        assert!(
            run.stdout.contains(&format!("error[{code}]")),
            "{name}: no {code} in\n{}",
            run.stdout.chars().take(2_000).collect::<String>()
        );
        assert!(took < Duration::from_secs(60), "{name} took {took:?}");
    }
}

/// Every request that walks a file's parse or the model, at the start of the file.
fn ask_everything(client: &mut LspClient, uri: &str) {
    let at = json!({"textDocument": {"uri": uri}, "position": {"line": 0, "character": 0}});
    let document = json!({"textDocument": {"uri": uri}});
    for (method, params) in [
        ("textDocument/hover", at.clone()),
        ("textDocument/definition", at.clone()),
        ("textDocument/completion", at.clone()),
        ("textDocument/documentSymbol", document.clone()),
        ("textDocument/foldingRange", document.clone()),
        ("textDocument/semanticTokens/full", document.clone()),
        (
            "textDocument/formatting",
            json!({"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": true}}),
        ),
        (
            "textDocument/selectionRange",
            json!({"textDocument": {"uri": uri}, "positions": [{"line": 1, "character": 30}]}),
        ),
        ("textDocument/codeLens", document.clone()),
    ] {
        let answer = client.request(method, params);
        assert!(
            answer.get("result").is_some() || answer.get("error").is_some(),
            "{method}: {answer}"
        );
        // An internal error would be a panic the isolation caught: a bug all the same.
        assert_ne!(answer["error"]["code"], json!(-32603), "{method}: {answer}");
    }
}

#[test]
fn the_server_answers_hostile_models_and_keeps_serving() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write_all(dir.path());
    fs::write(
        dir.path().join("Fine.main.any"),
        "Main = { AnyVar ok = 1; };\n",
    )
    .expect("fixture can be written");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    for (name, _, code) in hostile() {
        let uri = client.open(&dir.path().join(name), 1);
        let diagnostics = client.diagnostics(&uri, Some(1));
        assert!(
            diagnostics.iter().any(|d| d["code"] == json!(code)),
            "{name}: {:?}",
            diagnostics.iter().map(|d| &d["code"]).collect::<Vec<_>>()
        );
        ask_everything(&mut client, &uri);
        assert!(client.is_alive(), "{name} ended the server");
    }
    // A later request about a sound model is answered as ever.
    let fine = client.open(&dir.path().join("Fine.main.any"), 1);
    assert_eq!(client.diagnostics(&fine, Some(1)), Vec::<Value>::new());
    let hover = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": fine}, "position": {"line": 0, "character": 17}}),
    );
    assert!(hover["result"].is_object(), "{hover}");
    client.shutdown();
}

#[test]
fn a_panic_in_a_request_or_an_analysis_leaves_the_server_serving() {
    let dir = tempfile::tempdir().expect("temporary directory");
    fs::write(
        dir.path().join("Fine.main.any"),
        "Main = { AnyVar ok = 1; };\n",
    )
    .expect("fixture can be written");
    fs::write(
        dir.path().join("panic-on-purpose.main.any"),
        "Main = { AnyVar ok = 1; };\n",
    )
    .expect("fixture can be written");
    let mut client = LspClient::start_with_env(&[("ANYSCRIPT_LSP_TEST_PANICS", "1")]);
    client.initialize(dir.path(), false, Value::Null);
    let answer = client.request("anyscript/testPanic", Value::Null);
    assert_eq!(answer["error"]["code"], json!(-32603), "{answer}");
    assert!(
        answer["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("on purpose")),
        "{answer}"
    );
    // The analysis of this model panics: nothing is published for it, and the server goes on.
    let doomed = client.open(&dir.path().join("panic-on-purpose.main.any"), 1);
    let fine = client.open(&dir.path().join("Fine.main.any"), 1);
    assert_eq!(client.diagnostics(&fine, Some(1)), Vec::<Value>::new());
    let hover = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": fine}, "position": {"line": 0, "character": 17}}),
    );
    assert!(hover["result"].is_object(), "{hover}");
    let symbols = client.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": doomed}}),
    );
    assert!(symbols.get("result").is_some(), "{symbols}");
    // Twice: the first panic left nothing behind that breaks the next.
    let again = client.request("anyscript/testPanic", Value::Null);
    assert_eq!(again["error"]["code"], json!(-32603), "{again}");
    assert!(client.is_alive());
    client.shutdown();
}

#[test]
fn the_panic_hook_is_off_unless_armed() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let answer = client.request("anyscript/testPanic", Value::Null);
    assert_eq!(answer["error"]["code"], json!(-32601), "{answer}");
    client.shutdown();
}
