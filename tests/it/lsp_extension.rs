//! What the server gives the VS Code extension, over stdio: the `anyscript/status`
//! notification, the commands `anyscript.operations`, `anyscript.mainFiles`,
//! `anyscript.outputNames` and the `text` of `anyscript.modelInformation`, the `anyscript.format.*`
//! and `anyscript.run.*` settings, the colour picker, and the path-macro hint of include errors
//! (`docs/contracts.md` §5).

use anyscript_tests::lsp::{LspClient, file_uri};
use serde_json::{Value, json};

use crate::temp_models::{arm_model, arm_text};

/// A model of one file in a temporary folder.
fn one_file(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("Model.main.any");
    std::fs::write(&main, text).expect("model");
    (dir, main)
}

fn client_on(dir: &std::path::Path, options: Value) -> LspClient {
    let mut client = LspClient::start();
    client.initialize_with(
        dir,
        json!({
            "general": {"positionEncodings": ["utf-8"]},
            "window": {"workDoneProgress": true},
        }),
        options,
    );
    client
}

fn command(client: &mut LspClient, name: &str, argument: Value) -> Value {
    let response = client.request(
        "workspace/executeCommand",
        json!({"command": name, "arguments": [argument]}),
    );
    assert!(response.get("error").is_none(), "{response:#}");
    response["result"].clone()
}

/// The next `anyscript/status` in `state`.
fn status(client: &mut LspClient, state: &str) -> Value {
    client.wait_for("anyscript/status", |m| m["params"]["state"] == json!(state))["params"].clone()
}

#[test]
fn the_status_follows_analyses_and_runs() {
    let (dir, main) = arm_model(|model| model);
    let mut client = client_on(dir.path(), Value::Null);
    let uri = client.open(&main, 1);
    let analysing = status(&mut client, "analysing");
    assert_eq!(analysing["uri"], json!(file_uri(&main)));
    assert!(
        analysing["mainFile"]
            .as_str()
            .is_some_and(|p| p.ends_with("Arm.main.any"))
    );
    let ready = status(&mut client, "ready");
    assert_eq!(
        (
            ready["errors"].clone(),
            ready["warnings"].clone(),
            ready["operation"].clone()
        ),
        (json!(0), json!(0), Value::Null),
        "{ready:#}"
    );
    let run = client.send_request(
        "workspace/executeCommand",
        json!({"command": "anyscript.runOperation", "arguments": [{"uri": uri, "operation": "Main.ArmStudy.Kinematics"}]}),
    );
    let running = status(&mut client, "running");
    assert_eq!(running["operation"], json!("Main.ArmStudy.Kinematics"));
    assert_eq!(running["uri"], json!(file_uri(&main)));
    let response = client.response(run);
    assert_eq!(response["result"]["status"], json!("ok"), "{response:#}");
    let after = status(&mut client, "ready");
    assert_eq!(after["operation"], Value::Null);
    client.shutdown();
}

#[test]
fn the_status_counts_errors_and_warnings_of_the_model() {
    let (dir, main) = one_file(
        "Main = {\n  AnyFolder F = { AnyVar a = Missing; AnyVar b = AlsoMissing; };\n};\n",
    );
    let mut client = client_on(dir.path(), Value::Null);
    client.open(&main, 1);
    let ready = status(&mut client, "ready");
    assert_eq!(ready["errors"], json!(2), "{ready:#}");
    client.shutdown();
}

#[test]
fn operations_main_files_output_names_and_the_information_text() {
    let (dir, main) = arm_model(|model| model);
    let mut client = client_on(dir.path(), Value::Null);
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());

    let operations = command(&mut client, "anyscript.operations", json!({"uri": uri}));
    let names: Vec<&str> = operations
        .as_array()
        .expect("a list")
        .iter()
        .filter_map(|op| op["operation"].as_str())
        .collect();
    assert_eq!(
        names,
        [
            "Main.ArmStudy.InitialConditions",
            "Main.ArmStudy.Kinematics",
            "Main.ArmStudy.InverseDynamics"
        ]
    );
    let first = &operations[0];
    assert_eq!(first["study"], json!("Main.ArmStudy"));
    assert_eq!(first["class"], json!("AnyBodyStudy"));
    assert_eq!(first["uri"], json!(uri));
    let text = std::fs::read_to_string(&main).expect("model");
    let study_line = text
        .lines()
        .position(|line| line.contains("AnyBodyStudy ArmStudy"))
        .expect("the study");
    assert_eq!(first["range"]["start"]["line"], json!(study_line));

    let mains = command(&mut client, "anyscript.mainFiles", json!({"uri": uri}));
    assert_eq!(mains["mainFiles"][0]["uri"], json!(uri), "{mains:#}");
    assert!(
        mains["candidates"]
            .as_array()
            .is_some_and(|all| all.iter().any(|m| m["uri"] == json!(uri))),
        "{mains:#}"
    );

    let operation = json!({"uri": uri, "operation": "Main.ArmStudy.InverseDynamics"});
    assert_eq!(
        command(&mut client, "anyscript.outputNames", operation.clone()),
        Value::Null
    );
    let run = command(&mut client, "anyscript.runOperation", operation.clone());
    assert_eq!(run["status"], json!("ok"), "{run:#}");
    let names = command(&mut client, "anyscript.outputNames", operation);
    let names: Vec<&str> = names
        .as_array()
        .expect("a list")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert_eq!(names.first(), Some(&"t"), "{names:?}");
    assert!(
        names.contains(&"Main.ArmModel.Muscles.BicepsLong.Fm"),
        "{names:?}"
    );

    let info = command(
        &mut client,
        "anyscript.modelInformation",
        json!({"uri": uri, "study": "Main.ArmStudy"}),
    );
    assert_eq!(info["dof"], json!(12));
    let text = info["text"].as_str().expect("the text");
    assert!(text.starts_with("0) Contents:"), "{text}");
    assert!(text.contains("1) List of segments:"), "{text}");
    client.shutdown();
}

#[test]
fn runs_can_be_disabled() {
    let (dir, main) = arm_model(|model| model);
    let mut client = client_on(
        dir.path(),
        json!({"anyscript": {"run": {"enabled": false}}}),
    );
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    let run = command(
        &mut client,
        "anyscript.runOperation",
        json!({"uri": uri, "operation": "Main.ArmStudy.Kinematics"}),
    );
    assert_eq!(run["status"], json!("failed"), "{run:#}");
    assert!(
        run["messages"][0]["text"]
            .as_str()
            .is_some_and(|t| t.contains("anyscript.run.enabled")),
        "{run:#}"
    );
    client.shutdown();
}

#[test]
fn a_run_over_the_time_limit_stops_and_says_so() {
    let (dir, main) = arm_model(|model| model.replace("nStep = 11;", "nStep = 2000000;"));
    let mut client = client_on(
        dir.path(),
        json!({"anyscript": {"run": {"timeLimitSeconds": 0.5}}}),
    );
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    let started = std::time::Instant::now();
    let run = command(
        &mut client,
        "anyscript.runOperation",
        json!({"uri": uri, "operation": "Main.ArmStudy.Kinematics"}),
    );
    assert_eq!(run["status"], json!("cancelled"), "{run:#}");
    assert!(started.elapsed() < std::time::Duration::from_secs(30));
    let said = run["messages"]
        .as_array()
        .expect("messages")
        .iter()
        .any(|m| {
            m["text"]
                .as_str()
                .is_some_and(|t| t.contains("anyscript.run.timeLimitSeconds"))
        });
    assert!(said, "{run:#}");
    client.shutdown();
}

#[test]
fn output_files_are_written_only_when_the_setting_allows() {
    let with_file = |model: String| {
        model.replace(
            "    nStep = 11;\n",
            "    nStep = 11;\n    AnyOutputFile Activity = {\n      FileName = \"activity.csv\";\n      \
             AnyVar MaxAct = .MaxMuscleActivity;\n    };\n",
        )
    };
    let (dir, main) = arm_model(with_file);
    let mut client = client_on(
        dir.path(),
        json!({"anyscript": {"run": {"writeOutputFiles": false}}}),
    );
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    let operation = json!({"uri": uri, "operation": "Main.ArmStudy.InverseDynamics"});
    let run = command(&mut client, "anyscript.runOperation", operation.clone());
    assert_eq!(run["status"], json!("ok"), "{run:#}");
    assert!(!dir.path().join("activity.csv").exists());
    client.notify(
        "workspace/didChangeConfiguration",
        json!({"settings": {"anyscript": {"run": {"writeOutputFiles": true}}}}),
    );
    let run = command(&mut client, "anyscript.runOperation", operation);
    assert_eq!(run["status"], json!("ok"), "{run:#}");
    assert!(dir.path().join("activity.csv").exists());
    client.shutdown();
}

/// The indentation the formatter's edits write into a badly indented model.
fn indentation_written(options: Value, settings: Value) -> Vec<String> {
    let (dir, main) = one_file("Main = {\nAnyFolder F = {\nAnyVar a = 1;\n};\n};\n");
    let mut client = client_on(dir.path(), settings);
    let uri = client.open(&main, 1);
    client.diagnostics(&uri, Some(1));
    let response = client.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri}, "options": options}),
    );
    let edits = response["result"].as_array().cloned().unwrap_or_default();
    client.shutdown();
    edits
        .iter()
        .filter_map(|edit| edit["newText"].as_str().map(str::to_owned))
        .collect()
}

#[test]
fn format_settings_override_the_editors_options() {
    let editor = json!({"tabSize": 2, "insertSpaces": true});
    let written = indentation_written(editor.clone(), Value::Null);
    assert!(
        written
            .iter()
            .any(|t| t.ends_with("    ") && !t.ends_with("     ")),
        "{written:?}"
    );
    let written = indentation_written(
        editor.clone(),
        json!({"anyscript": {"format": {"indentSize": 3}}}),
    );
    assert!(
        written
            .iter()
            .any(|t| t.ends_with("      ") && !t.ends_with("       ")),
        "{written:?}"
    );
    let written = indentation_written(
        editor,
        json!({"anyscript": {"format": {"insertSpaces": false, "indentSize": null}}}),
    );
    assert!(written.iter().any(|t| t.ends_with("\t\t")), "{written:?}");
}

#[test]
fn rgb_values_have_colours_and_only_literals_are_replaced() {
    let text = "Main = {\n  AnyVec3 Bone = {0.9, 0.9, 0.8};\n  AnyFolder A = { AnyVec3 RGB = {1, .5, 0}; };\n  \
                AnyFolder B = { AnyVec3 RGB = .Bone; };\n  // AnyVec3 RGB = {0, 0, 1};\n};\n";
    let (dir, main) = one_file(text);
    let mut client = client_on(dir.path(), Value::Null);
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    let colors = client.request(
        "textDocument/documentColor",
        json!({"textDocument": {"uri": uri}}),
    );
    let colors = colors["result"].as_array().cloned().expect("colours");
    assert_eq!(colors.len(), 2, "{colors:#?}");
    assert_eq!(
        colors[0]["color"],
        json!({"red": 1.0, "green": 0.5, "blue": 0.0, "alpha": 1.0})
    );
    assert_eq!(
        colors[0]["range"]["start"],
        json!({"line": 2, "character": 32})
    );
    let presentations = |client: &mut LspClient, color: &Value| {
        client.request(
            "textDocument/colorPresentation",
            json!({
                "textDocument": {"uri": uri},
                "color": {"red": 0.25, "green": 0.125, "blue": 1.0, "alpha": 1.0},
                "range": color["range"],
            }),
        )["result"]
            .clone()
    };
    let literal = presentations(&mut client, &colors[0]);
    assert_eq!(literal[0]["label"], json!("{0.25, 0.125, 1}"));
    assert_eq!(literal[0]["textEdit"]["newText"], json!("{0.25, 0.125, 1}"));
    let reference = presentations(&mut client, &colors[1]);
    assert_eq!(
        reference[0]["textEdit"]["newText"],
        json!(".Bone"),
        "{reference:#}"
    );
    client.shutdown();
}

#[test]
fn a_missing_path_macro_says_how_to_set_it_in_the_editor() {
    let (dir, main) = one_file(
        "#include \"<ANYBODY_PATH_AMMR>/libdef.any\"\n#include \"<ANYBODY_PATH_INSTALLDIR>/AMMR/x.any\"\nMain = {};\n",
    );
    let mut client = client_on(dir.path(), Value::Null);
    let uri = client.open(&main, 1);
    let diagnostics = client.diagnostics(&uri, Some(1));
    let message = |code: &str| {
        diagnostics
            .iter()
            .find(|d| d["code"] == json!(code))
            .and_then(|d| d["message"].as_str())
            .unwrap_or_else(|| panic!("no {code} in {diagnostics:#?}"))
            .to_owned()
    };
    let unknown = message("unknown-path-macro");
    assert!(
        unknown.contains("set \"anyscript.pathMacros\": {\"ANYBODY_PATH_AMMR\": \"<dir>\"}"),
        "{unknown}"
    );
    assert!(unknown.contains("the AMMR folder"), "{unknown}");
    let missing = message("include-not-found");
    assert!(
        missing.contains("\"ANYBODY_PATH_INSTALLDIR\": \"<dir>\""),
        "{missing}"
    );
    client.shutdown();
}

#[test]
fn colours_asked_right_after_opening_or_editing_are_those_of_the_text() {
    let text = "Main = {\n  AnyFolder A = { AnyVec3 RGB = {1, 0, 0}; };\n};\n";
    let (dir, main) = one_file(text);
    let mut client = client_on(dir.path(), Value::Null);
    let uri = client.open(&main, 1);
    let colors = client.request(
        "textDocument/documentColor",
        json!({"textDocument": {"uri": uri}}),
    );
    assert_eq!(
        colors["result"][0]["color"],
        json!({"red": 1.0, "green": 0.0, "blue": 0.0, "alpha": 1.0}),
        "{colors:#}"
    );
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    let edited = text.replace("{1, 0, 0}", "{0, 0, 1}");
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": edited}]}),
    );
    let colors = client.request(
        "textDocument/documentColor",
        json!({"textDocument": {"uri": uri}}),
    );
    assert_eq!(
        colors["result"][0]["color"],
        json!({"red": 0.0, "green": 0.0, "blue": 1.0, "alpha": 1.0}),
        "{colors:#}"
    );
    client.shutdown();
}

#[test]
fn an_edit_during_a_run_keeps_the_status_running() {
    let (dir, main) = arm_model(|model| model.replace("nStep = 11;", "nStep = 2000000;"));
    let mut client = client_on(dir.path(), Value::Null);
    let uri = client.open(&main, 1);
    status(&mut client, "ready");
    let run = client.send_request(
        "workspace/executeCommand",
        json!({"command": "anyscript.runOperation", "arguments": [{"uri": uri, "operation": "Main.ArmStudy.Kinematics"}]}),
    );
    status(&mut client, "running");
    let text = std::fs::read_to_string(&main).expect("model") + "// edited\n";
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": text}]}),
    );
    status(&mut client, "analysing");
    let after = client.wait_for("anyscript/status", |m| {
        m["params"]["state"] != json!("analysing")
    });
    assert_eq!(after["params"]["state"], json!("running"), "{after:#}");
    assert_eq!(
        after["params"]["operation"],
        json!("Main.ArmStudy.Kinematics")
    );
    client.notify("$/cancelRequest", json!({"id": run}));
    client.response(run);
    let ended = status(&mut client, "ready");
    assert_eq!(ended["operation"], Value::Null);
    client.shutdown();
}

#[test]
fn a_file_of_no_model_gets_no_colours_without_a_long_wait() {
    let (dir, _main) = one_file("Main = {};\n");
    let other = dir.path().join("Other.any");
    std::fs::write(&other, "AnyFolder F = { AnyVec3 RGB = {1, 0, 0}; };\n").expect("file");
    let mut client = client_on(dir.path(), Value::Null);
    let uri = client.open(&other, 1);
    let started = std::time::Instant::now();
    let colors = client.request(
        "textDocument/documentColor",
        json!({"textDocument": {"uri": uri}}),
    );
    assert_eq!(colors["result"], json!([]), "{colors:#}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(5),
        "{:?}",
        started.elapsed()
    );
    client.shutdown();
}

#[test]
fn status_operations_and_main_files_answer_with_the_clients_uri() {
    let temp = tempfile::tempdir().expect("temp dir");
    let dir = temp.path().join("AnyBody+ammr");
    std::fs::create_dir(&dir).expect("folder");
    let model = arm_text();
    std::fs::write(dir.join("Arm.main.any"), model.as_str()).expect("model");
    // The canonical spelling escapes `+`; this client leaves it as it is.
    let uri = format!("{}/AnyBody+ammr/Arm.main.any", file_uri(temp.path()));
    assert_ne!(uri, file_uri(&dir.join("Arm.main.any")));
    let mut client = client_on(temp.path(), Value::Null);
    client.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "anyscript", "version": 1, "text": model}}),
    );
    assert_eq!(status(&mut client, "ready")["uri"], json!(uri));
    let operations = command(&mut client, "anyscript.operations", json!({"uri": uri}));
    assert_eq!(operations[0]["uri"], json!(uri), "{operations:#}");
    let mains = command(&mut client, "anyscript.mainFiles", json!({"uri": uri}));
    assert_eq!(mains["mainFiles"][0]["uri"], json!(uri), "{mains:#}");
    client.shutdown();
}
