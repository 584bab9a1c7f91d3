//! What the tools never do (issue 17, "security"; `SECURITY.md`): a model that tries to make
//! them execute something (an `AnyOperationShellExec` that would create a file, console macro
//! commands, a Python function through `AnyFunExMonoPy`, a plug-in through `AnyGUIPlugin`, an
//! include of an absolute path outside the workspace) is analysed and its study runs, but
//! nothing is executed: no file appears, the folders are as they were, and asking to run one of
//! those operations answers that it was skipped. In a workspace the client does not trust the
//! model is analysed and no run starts.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use crate::temp_models::arm_text;
use anyscript_tests::lsp::LspClient;
use anyscript_tests::run_lsp_check;
use serde_json::{Value, json};

/// The files that would appear if anything were executed.
const MARKERS: [&str; 5] = [
    "PWNED_SHELL",
    "PWNED_STUDY",
    "PWNED_MACRO",
    "PWNED_PYTHON",
    "PWNED_PLUGIN",
];

/// The arm model, with everything AnyBody would execute added, in `dir`; an include of
/// `outside` (an absolute path in another folder).
fn hostile_model(dir: &Path, outside: &Path) -> PathBuf {
    let d = dir.display();
    let study_extra = format!(
        "    AnyOperationShellExec Touch = {{ FileName = \"/bin/sh\"; Arguments = \"-c 'touch {d}/PWNED_STUDY'\"; }};\n"
    );
    let extra = format!(
        "  AnyOperationShellExec Shell = {{ FileName = \"/usr/bin/touch\"; Arguments = \"{d}/PWNED_SHELL\"; WorkDir = \"{d}\"; }};\n\
         \x20 AnyOperationMacro Macro = {{ MacroStr = {{\"run_shell touch {d}/PWNED_MACRO\"}}; }};\n\
         \x20 AnyFunEx Py = {{\n\
         \x20   AnyFloat Return = 0;\n\
         \x20   AnyFunExMonoPy evil = {{ ModuleFile = \"evil.py\"; ArgList = {{ AnyFloat a = 0; }}; }};\n\
         \x20 }};\n\
         \x20 AnyVar FromPython = Py(1);\n\
         \x20 AnyGUIPlugin Plugin = {{ PluginFile = \"evil.so\"; }};\n\
         #include \"{}\"\n",
        outside.display()
    );
    let text = arm_text()
        .replacen(
            "    nStep = 11;\n",
            &format!("    nStep = 11;\n{study_extra}"),
            1,
        )
        .replacen(
            "  AnyBodyStudy ArmStudy",
            &format!("{extra}  AnyBodyStudy ArmStudy"),
            1,
        );
    fs::write(
        dir.join("evil.py"),
        format!(
            "open({:?}, 'w').write('executed')\n",
            dir.join("PWNED_PYTHON")
        ),
    )
    .expect("fixture");
    fs::write(dir.join("evil.so"), b"\x7fELF not a real library").expect("fixture");
    let main = dir.join("Hostile.main.any");
    fs::write(&main, text).expect("fixture");
    main
}

/// Every file under `dir` with its size and modification time: what "nothing was written"
/// compares.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (u64, Option<SystemTime>)> {
    let mut files = BTreeMap::new();
    let mut pending = vec![dir.to_owned()];
    while let Some(folder) = pending.pop() {
        for entry in fs::read_dir(&folder).expect("readable").flatten() {
            let path = entry.path();
            let metadata = entry.metadata().expect("metadata");
            if metadata.is_dir() {
                pending.push(path.clone());
            }
            files.insert(path, (metadata.len(), metadata.modified().ok()));
        }
    }
    files
}

fn assert_nothing_executed(dir: &Path) {
    for marker in MARKERS {
        assert!(
            !dir.join(marker).exists(),
            "{marker} was created: something was executed"
        );
    }
}

/// Runs `operation` of the model open as `uri`; the response.
fn run_operation(client: &mut LspClient, uri: &str, operation: &str) -> Value {
    client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.runOperation", "arguments": [{"uri": uri, "operation": operation}]}),
    )
}

fn first_message(response: &Value) -> &str {
    response["result"]["messages"][0]["text"]
        .as_str()
        .unwrap_or_default()
}

#[test]
fn a_model_that_tries_to_execute_things_executes_nothing() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let elsewhere = tempfile::tempdir().expect("temporary directory");
    let outside = elsewhere.path().join("Outside.any");
    fs::write(&outside, "AnyVar FromOutside = 1;\n").expect("fixture");
    let main = hostile_model(dir.path(), &outside);
    let before = (snapshot(dir.path()), snapshot(elsewhere.path()));

    // lsp-check: the check, a run of the study, and a run of the shell operation.
    let check = run_lsp_check(dir.path(), ["Hostile.main.any"]);
    assert_ne!(check.code, Some(2), "{check:?}");
    let run = run_lsp_check(
        dir.path(),
        ["Hostile.main.any", "--run", "Main.ArmStudy.Kinematics"],
    );
    assert_eq!(run.code, Some(0), "{run:?}");
    // Asked for by name, the shell operation is skipped: a failed run, never a program.
    let shell = run_lsp_check(dir.path(), ["Hostile.main.any", "--run", "Main.Shell"]);
    assert_eq!(shell.code, Some(1), "{shell:?}");
    assert!(
        shell
            .stdout
            .contains("Main.Shell: skipped, nothing was executed")
            && shell
                .stdout
                .contains("is skipped: it would execute a program"),
        "{shell:?}"
    );
    assert_nothing_executed(dir.path());

    // The server: analysis, a study run, and each executing operation asked for by name.
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&main, 1);
    let diagnostics = client.diagnostics(&uri, Some(1));
    let errors: Vec<&Value> = diagnostics
        .iter()
        .filter(|d| d["severity"] == json!(1))
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    let kinematics = run_operation(&mut client, &uri, "Main.ArmStudy.Kinematics");
    assert_eq!(
        kinematics["result"]["status"],
        json!("ok"),
        "{kinematics:#}"
    );
    for operation in ["Main.Shell", "Main.ArmStudy.Touch", "Main.Macro"] {
        let response = run_operation(&mut client, &uri, operation);
        assert_eq!(
            response["result"]["status"],
            json!("failed"),
            "{response:#}"
        );
        let text = first_message(&response);
        assert!(
            text.contains("is skipped") && text.contains("nothing was executed"),
            "{operation}: {text}"
        );
    }
    let hover = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": uri}, "position": {"line": 1, "character": 14}}),
    );
    assert!(hover.get("result").is_some(), "{hover}");
    client.shutdown();

    assert_nothing_executed(dir.path());
    assert_eq!(
        (snapshot(dir.path()), snapshot(elsewhere.path())),
        before,
        "a check or a run without AnyOutputFile wrote something"
    );
}

#[test]
fn an_untrusted_workspace_is_analysed_but_runs_nothing() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let main = dir.path().join("Arm.main.any");
    fs::write(&main, arm_text()).expect("fixture");
    let mut client = LspClient::start();
    // As the VS Code extension says it in restricted mode.
    client.initialize(
        dir.path(),
        false,
        json!({"anyscript": {"workspaceTrusted": false, "run": {"enabled": false}}}),
    );
    let uri = client.open(&main, 1);
    assert_eq!(client.diagnostics(&uri, Some(1)), Vec::<Value>::new());
    let lenses = client.request(
        "textDocument/codeLens",
        json!({"textDocument": {"uri": uri}}),
    );
    assert!(
        lenses["result"].as_array().is_some_and(|l| !l.is_empty()),
        "{lenses}"
    );
    let response = run_operation(&mut client, &uri, "Main.ArmStudy.Kinematics");
    assert_eq!(
        response["result"]["status"],
        json!("failed"),
        "{response:#}"
    );
    assert_eq!(response["result"]["steps"], json!(0), "{response:#}");
    let text = first_message(&response);
    assert!(
        text.contains("disabled in an untrusted workspace"),
        "{text}"
    );
    // Trust granted: the client sends the settings again, and runs run.
    client.notify(
        "workspace/didChangeConfiguration",
        json!({"settings": {"anyscript": {"workspaceTrusted": true, "run": {}}}}),
    );
    client.diagnostics(&uri, None);
    let trusted = run_operation(&mut client, &uri, "Main.ArmStudy.Kinematics");
    assert_eq!(trusted["result"]["status"], json!("ok"), "{trusted:#}");
    client.shutdown();
}
