//! Hostile input end to end (`docs/contracts.md`, "Limits"): models nested 200,000 deep, macros
//! that double without end, class templates that instantiate each other and includes nested
//! 1,000 deep get a clear error from `lsp-check` (exit status 1, no crash) and from the server,
//! which goes on answering; an array of 2 million elements, a 50 MB data file, a data file past
//! the size limit and a study whose kinematics never converges are answered in bounded time; a panic in a request or an analysis (the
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
        (
            "Templates.main.any",
            "#class_template A() { B b = {}; };\n#class_template B() { A a = {}; };\nMain = { A a = {}; };\n"
                .to_owned(),
            "template-syntax",
        ),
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

/// The deep include chain: `main.any` includes `f1.any`, which includes `f2.any`, ... 1,000
/// deep (no cycle).
fn write_include_chain(dir: &Path) {
    fs::write(
        dir.join("Deep.main.any"),
        "Main = {\n#include \"f1.any\"\n};\n",
    )
    .expect("fixture can be written");
    for i in 1..1_000 {
        fs::write(
            dir.join(format!("f{i}.any")),
            format!("#include \"f{}.any\"\n", i + 1),
        )
        .expect("fixture can be written");
    }
    fs::write(dir.join("f1000.any"), "AnyVar x = 1;\n").expect("fixture can be written");
}

#[test]
fn includes_nested_too_deep_are_an_error_in_both_tools() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write_include_chain(dir.path());
    let run = run_lsp_check(dir.path(), ["Deep.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(
        run.stdout.contains("Includes nest too deeply"),
        "{}",
        run.stdout
    );
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&dir.path().join("Deep.main.any"), 1);
    client.diagnostics(&uri, Some(1));
    // The error is at the `#include` 399 files down (the main file is the first frame).
    let deep = client.open(&dir.path().join("f399.any"), 1);
    let diagnostics = client.diagnostics(&deep, Some(1));
    assert!(
        diagnostics.iter().any(|d| d["message"]
            .as_str()
            .is_some_and(|m| m.contains("nest too deeply"))),
        "{diagnostics:#?}"
    );
    ask_everything(&mut client, &deep);
    assert!(client.is_alive());
    client.shutdown();
}

#[test]
fn an_array_of_two_million_elements_is_answered() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let elements = vec!["1"; 2_000_000].join(",");
    fs::write(
        dir.path().join("Array.main.any"),
        format!("Main = {{ AnyFloat big = {{{elements}}}; AnyVar n = SizesOf(big)[0]; }};\n"),
    )
    .expect("fixture can be written");
    let started = Instant::now();
    let run = run_lsp_check(dir.path(), ["Array.main.any"]);
    let took = started.elapsed();
    assert_eq!(run.code, Some(0), "{run:?}");
    eprintln!("2 million array elements: lsp-check {took:?}");
    // About 17 s in a debug build on a quiet machine, 2 minutes with four other builds beside
    // it: the bound catches a hang, not a slowdown.
    let bound = Duration::from_secs(300);
    assert!(took < bound, "took {took:?}");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&dir.path().join("Array.main.any"), 1);
    assert_eq!(
        client.diagnostics_within(&uri, Some(1), bound),
        Vec::<Value>::new()
    );
    let hover = client.request(
        "textDocument/hover",
        // On the name `big`: a hover on a class name or on `Main` parses the whole file
        // again, which takes too long for this test on a 4 MB file in a debug build.
        json!({"textDocument": {"uri": uri}, "position": {"line": 0, "character": 19}}),
    );
    assert!(hover["result"].is_object(), "{hover}");
    if let Some(bytes) = client.resident_bytes() {
        eprintln!(
            "2 million array elements: server resident {} MiB",
            bytes / (1024 * 1024)
        );
    }
    client.shutdown();
}

#[test]
fn a_50_mb_data_file_is_read_and_one_past_the_size_limit_is_refused() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut table = String::with_capacity(51_000_000);
    let mut i = 0u64;
    while table.len() < 50_000_000 {
        table.push_str(&format!("{:.6} {:.6}\n", i as f64 * 0.001, (i % 97) as f64));
        i += 1;
    }
    fs::write(dir.path().join("big.txt"), &table).expect("fixture can be written");
    // Sparse: 300 MiB by its size, no disk used.
    let huge = fs::File::create(dir.path().join("huge.txt")).expect("fixture can be written");
    huge.set_len(300 * 1024 * 1024).expect("a sparse file");
    for (name, file) in [("Big.main.any", "big.txt"), ("Huge.main.any", "huge.txt")] {
        fs::write(
            dir.path().join(name),
            format!("Main = {{ AnyFunInterpol f = {{ Type = PiecewiseLinear; FileName = \"{file}\"; }}; }};\n"),
        )
        .expect("fixture can be written");
    }
    let started = Instant::now();
    let big = run_lsp_check(dir.path(), ["Big.main.any"]);
    assert_eq!(big.code, Some(0), "{big:?}");
    let huge = run_lsp_check(dir.path(), ["Huge.main.any"]);
    assert_eq!(huge.code, Some(1), "{huge:?}");
    assert!(
        huge.stdout.contains("larger than 256 MiB"),
        "{}",
        huge.stdout
    );
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "{:?}",
        started.elapsed()
    );
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&dir.path().join("Huge.main.any"), 1);
    let diagnostics = client.diagnostics(&uri, Some(1));
    assert!(
        diagnostics.iter().any(|d| d["message"]
            .as_str()
            .is_some_and(|m| m.contains("larger than 256 MiB"))),
        "{diagnostics:#?}"
    );
    let uri = client.open(&dir.path().join("Big.main.any"), 1);
    assert_eq!(client.diagnostics(&uri, Some(1)), Vec::<Value>::new());
    assert!(client.is_alive());
    client.shutdown();
}

/// The tutorial arm with its elbow driver replaced by one that holds the hand 5 m from the
/// shoulder (the arm is 0.8 m long), and a study that allows a billion Newton iterations.
fn unreachable_arm() -> String {
    let arm = crate::temp_models::arm_text();
    let start = arm
        .find("      AnyKinEqSimpleDriver ElbowMotion = {")
        .expect("the fixture drives the elbow");
    let end =
        start + arm[start..].find("      };\n").expect("the driver ends") + "      };\n".len();
    let reach = "      AnyKinEqSimpleDriver Reach = {\n\
        AnyKinLinear Tip = {\n\
          AnyRefNode &From = Main.ArmModel.GlobalRef.Shoulder;\n\
          AnyRefNode &To = Main.ArmModel.Segs.ForeArm.PalmNode;\n\
        };\n\
        MeasureOrganizer = {0};\n\
        DriverPos = {5};\n\
        DriverVel = {0};\n\
        Reaction.Type = {Off};\n\
      };\n";
    format!("{}{reach}{}", &arm[..start], &arm[end..]).replacen(
        "    nStep = 11;\n",
        "    nStep = 11;\n    Kinematics.MaxIteration = 1e9;\n",
        1,
    )
}

#[test]
fn kinematics_that_never_converge_end_with_a_clear_message() {
    let dir = tempfile::tempdir().expect("temporary directory");
    fs::write(dir.path().join("Reach.main.any"), unreachable_arm())
        .expect("fixture can be written");
    let started = Instant::now();
    let run = run_lsp_check(
        dir.path(),
        ["Reach.main.any", "--run", "Main.ArmStudy.Kinematics"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(
        run.stdout
            .contains("Failed to resolve kinematic constraints"),
        "{}",
        run.stdout
    );
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "{:?}",
        started.elapsed()
    );
    let mut client = LspClient::start();
    client.initialize(
        dir.path(),
        false,
        json!({"anyscript": {"run": {"timeLimitSeconds": 30}}}),
    );
    let uri = client.open(&dir.path().join("Reach.main.any"), 1);
    assert_eq!(client.diagnostics(&uri, Some(1)), Vec::<Value>::new());
    let started = Instant::now();
    let response = client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.runOperation", "arguments": [{"uri": uri, "operation": "Main.ArmStudy.Kinematics"}]}),
    );
    assert_eq!(
        response["result"]["status"],
        json!("failed"),
        "{response:#}"
    );
    let messages = response["result"]["messages"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    assert!(
        messages.iter().any(|m| m["text"]
            .as_str()
            .is_some_and(|text| text.contains("Failed to resolve kinematic constraints"))),
        "{response:#}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "{:?}",
        started.elapsed()
    );
    ask_everything(&mut client, &uri);
    client.shutdown();
}
