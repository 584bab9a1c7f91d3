//! The Windows builds (`x86_64-pc-windows-gnu`) under Wine: `lsp-check.exe` gives the JSON the
//! Linux `lsp-check` gives (paths mapped: Wine's drive `Z:` is the Linux root), and
//! `anyscript-lsp.exe` answers `initialize`, opens a model by a Windows path URI in VS Code's
//! spelling (`file:///z%3A/...`) and publishes its diagnostics for exactly that URI, and runs
//! studies in the background on its low-priority thread within their memory limit.
//!
//! Driven by `ANYSCRIPT_WINDOWS_BIN`, the folder with `lsp-check.exe` and `anyscript-lsp.exe`
//! (`.ci/windows` builds them and sets it); without it every test says it is skipped and passes.
//! `ANYSCRIPT_WINE` names the Wine loader (default: `wine64` on `PATH`, else Debian's
//! `/usr/lib/wine/wine64`, else `wine`); `WINEPREFIX` defaults to `target/wine-prefix`.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyscript_lsp::uri::file_uri_of_path;
use anyscript_tests::lsp::LspClient;
use anyscript_tests::{lsp_check, workspace_root};
use engine::source::PathStyle;
use serde_json::{Value, json};

/// A model error added inside `Main = {`: the seeded copies must report it.
const SEEDED_ERROR: &str = "AnyVar Seeded = NoSuchThing;\n";

/// The folder with the Windows binaries, or `None` (and a line saying so) when the test is
/// skipped.
fn windows_bin(test: &str) -> Option<PathBuf> {
    match std::env::var_os("ANYSCRIPT_WINDOWS_BIN") {
        Some(dir) => Some(PathBuf::from(dir)),
        None => {
            println!(
                "skipped {test}: ANYSCRIPT_WINDOWS_BIN is not set (`.ci/windows` builds the \
                 Windows binaries, sets it and runs these tests under Wine)"
            );
            None
        }
    }
}

/// The Wine loader to run console programs with.
fn wine() -> PathBuf {
    if let Some(wine) = std::env::var_os("ANYSCRIPT_WINE") {
        return PathBuf::from(wine);
    }
    let on_path = |name: &str| {
        std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|dir| dir.join(name))
                .find(|candidate| candidate.is_file())
        })
    };
    on_path("wine64")
        .or_else(|| Some(PathBuf::from("/usr/lib/wine/wine64")).filter(|p| p.is_file()))
        .or_else(|| on_path("wine"))
        .unwrap_or_else(|| PathBuf::from("wine"))
}

/// A command that runs the Windows program `exe` under Wine, quiet and headless.
fn wine_command(exe: &Path) -> Command {
    let mut command = Command::new(wine());
    command
        .arg(exe)
        .env("WINEDEBUG", "-all")
        // No Mono or Gecko installer prompts when the prefix is made: console programs need
        // neither.
        .env("WINEDLLOVERRIDES", "mscoree=;mshtml=")
        .env("NO_COLOR", "1");
    if std::env::var_os("WINEPREFIX").is_none() {
        command.env("WINEPREFIX", workspace_root().join("target/wine-prefix"));
    }
    command
}

/// The Windows spelling Wine gives a Linux path: `/a/b` is `Z:\a\b`.
fn windows_path(path: &Path) -> String {
    format!("Z:{}", path.display()).replace('/', "\\")
}

/// The URI VS Code gives the Windows spelling of a Linux path: `file:///z%3A/a/b`.
fn windows_uri(path: &Path) -> String {
    file_uri_of_path(&windows_path(path), PathStyle::Windows).expect("an absolute path")
}

/// `value` with every Windows path of Wine's `Z:` drive written as the Linux path it is.
fn linux_paths(value: &Value) -> Value {
    match value {
        Value::String(text) if text.contains("Z:") => {
            Value::String(text.replace('\\', "/").replace("Z:/", "/"))
        }
        Value::Array(items) => Value::Array(items.iter().map(linux_paths).collect()),
        Value::Object(map) => Value::Object(
            map.iter()
                .map(|(key, item)| (key.clone(), linux_paths(item)))
                .collect(),
        ),
        other => other.clone(),
    }
}

fn parse_json(stdout: &[u8], what: &str) -> Value {
    serde_json::from_slice(stdout).unwrap_or_else(|error| {
        panic!(
            "{what} printed no JSON ({error}):\n{}",
            String::from_utf8_lossy(stdout)
        )
    })
}

/// `lsp-check --format json` on `main` with both builds, run from a folder outside the model so
/// that every path is printed absolute: the Windows JSON and the Linux JSON with its paths.
fn both_checks(bin: &Path, main: &Path, extra: &[&str]) -> (Value, Value) {
    let cwd = tempfile::tempdir().expect("temporary directory");
    let linux = Command::new(lsp_check())
        .args(["--format", "json"])
        .args(extra)
        .arg(main)
        .current_dir(cwd.path())
        .env("NO_COLOR", "1")
        .output()
        .expect("lsp-check starts");
    let windows = wine_command(&bin.join("lsp-check.exe"))
        .args(["--format", "json"])
        .args(extra)
        .arg(windows_path(main))
        .current_dir(cwd.path())
        .output()
        .expect("wine starts");
    assert_eq!(
        windows.status.code(),
        linux.status.code(),
        "exit codes differ; Windows stderr:\n{}",
        String::from_utf8_lossy(&windows.stderr)
    );
    (
        parse_json(&windows.stdout, "lsp-check.exe"),
        parse_json(&linux.stdout, "lsp-check"),
    )
}

/// A copy of the bundled example in a fresh folder, with [`SEEDED_ERROR`] in its main file and
/// its `Muscles.any` included as `muscles.ANY` (Windows ignores case; so does the engine, on
/// either platform, when the exact spelling is missing).
fn seeded_example() -> (tempfile::TempDir, PathBuf) {
    let temp = tempfile::tempdir().expect("temporary directory");
    let dir = temp.path().join("Arm Model+1");
    std::fs::create_dir_all(&dir).expect("model folder");
    let example = workspace_root().join("examples/arm2d");
    for name in ["Arm2D.main.any", "Muscles.any", "Parameters.any"] {
        std::fs::copy(example.join(name), dir.join(name)).expect("copy the example");
    }
    let main = dir.join("Arm2D.main.any");
    let text = std::fs::read_to_string(&main).expect("copied");
    let seeded = text
        .replacen("Main = {\n", &format!("Main = {{\n{SEEDED_ERROR}"), 1)
        .replacen("#include \"Muscles.any\"", "#include \"muscles.ANY\"", 1);
    assert_ne!(
        seeded, text,
        "the example has `Main = {{` and its muscles include"
    );
    std::fs::write(&main, seeded).expect("seed the copy");
    (temp, main)
}

#[test]
fn lsp_check_exe_gives_the_linux_json_on_the_example() {
    let Some(bin) = windows_bin("lsp_check_exe_gives_the_linux_json_on_the_example") else {
        return;
    };
    let main = workspace_root().join("examples/arm2d/Arm2D.main.any");
    let (windows, linux) = both_checks(&bin, &main, &[]);
    assert_eq!(linux_paths(&windows), linux);
    assert_eq!(linux["summary"]["files"], json!(3), "{linux:#}");
}

/// `value` without its `elapsed_ms` fields: wall-clock times differ from run to run.
fn without_timings(value: &Value) -> Value {
    match value {
        Value::Array(items) => Value::Array(items.iter().map(without_timings).collect()),
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(key, _)| key.as_str() != "elapsed_ms")
                .map(|(key, item)| (key.clone(), without_timings(item)))
                .collect(),
        ),
        other => other.clone(),
    }
}

#[test]
fn lsp_check_exe_runs_the_example_study_as_linux_does() {
    let Some(bin) = windows_bin("lsp_check_exe_runs_the_example_study_as_linux_does") else {
        return;
    };
    // The mechanics too: the inverse dynamics of the example, every number of the answer.
    let main = workspace_root().join("examples/arm2d/Arm2D.main.any");
    let run = ["--run", "Main.ArmStudy.InverseDynamics"];
    let (windows, linux) = both_checks(&bin, &main, &run);
    assert_eq!(linux["run"]["status"], json!("ok"), "{linux:#}");
    assert_eq!(
        without_timings(&linux_paths(&windows)),
        without_timings(&linux)
    );
}

#[test]
fn lsp_check_exe_reports_a_seeded_error_at_the_windows_path() {
    let Some(bin) = windows_bin("lsp_check_exe_reports_a_seeded_error_at_the_windows_path") else {
        return;
    };
    let (_temp, main) = seeded_example();
    let (windows, linux) = both_checks(&bin, &main, &[]);
    assert_eq!(linux_paths(&windows), linux);
    let text = windows.to_string();
    assert!(text.contains("NoSuchThing"), "{windows:#}");
    assert!(
        text.contains(r"Z:\\") || text.contains("Z:/"),
        "the Windows build prints Windows paths: {windows:#}"
    );
    assert_eq!(windows["summary"]["files"], json!(3), "{windows:#}");
}

/// Opens `uri` with `text` and returns its first publication's diagnostics (version 1).
fn open_and_diagnose(client: &mut LspClient, uri: &str, text: &str) -> Vec<Value> {
    client.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "anyscript", "version": 1, "text": text}}),
    );
    client.diagnostics(uri, Some(1))
}

#[test]
fn anyscript_lsp_exe_publishes_for_the_windows_uri_the_client_opened() {
    let Some(bin) =
        windows_bin("anyscript_lsp_exe_publishes_for_the_windows_uri_the_client_opened")
    else {
        return;
    };
    let example = workspace_root().join("examples/arm2d");
    let root_uri = windows_uri(&example);
    let mut client = LspClient::spawn(wine_command(&bin.join("anyscript-lsp.exe")));
    let init = client.request(
        "initialize",
        json!({
            "processId": null,
            "rootUri": root_uri,
            "workspaceFolders": [{"uri": root_uri, "name": "arm2d"}],
            "capabilities": {"general": {"positionEncodings": ["utf-16"]}},
        }),
    );
    assert_eq!(
        init["result"]["serverInfo"]["name"],
        json!("anyscript-lsp"),
        "{init:#}"
    );
    client.notify("initialized", json!({}));

    let main = example.join("Arm2D.main.any");
    let main_uri = windows_uri(&main);
    assert!(main_uri.starts_with("file:///z%3A/"), "{main_uri}");
    let text = std::fs::read_to_string(&main).expect("the example exists");
    let diagnostics = open_and_diagnose(&mut client, &main_uri, &text);
    assert!(diagnostics.is_empty(), "{diagnostics:#?}");

    // A copy with a seeded error, opened with the other common spelling of a drive.
    let (_temp, copy) = seeded_example();
    let copy_uri = windows_uri(&copy).replace("file:///z%3A/", "file:///Z:/");
    let seeded = std::fs::read_to_string(&copy).expect("seeded");
    let diagnostics = open_and_diagnose(&mut client, &copy_uri, &seeded);
    let messages: Vec<&str> = diagnostics
        .iter()
        .filter_map(|d| d["message"].as_str())
        .collect();
    assert!(
        messages.iter().any(|m| m.contains("NoSuchThing")),
        "{diagnostics:#?}"
    );
    let symbols = client.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": copy_uri}}),
    );
    assert!(
        symbols["result"].as_array().is_some_and(|s| !s.is_empty()),
        "{symbols:#}"
    );
    client.shutdown();
}

/// The server under Wine on the tutorial arm with `steps` time steps, initialised with the
/// `run` settings: a client that takes lens refreshes, and the URI of the opened main file.
fn background_client(
    bin: &Path,
    steps: usize,
    run: Value,
) -> (tempfile::TempDir, LspClient, String) {
    let (dir, main) = crate::temp_models::arm_model(|model| {
        model.replace("nStep = 11;", &format!("nStep = {steps};"))
    });
    let root_uri = windows_uri(dir.path());
    let mut client = LspClient::spawn(wine_command(&bin.join("anyscript-lsp.exe")));
    client.request(
        "initialize",
        json!({
            "processId": null,
            "rootUri": root_uri,
            "workspaceFolders": [{"uri": root_uri, "name": "arm"}],
            "capabilities": {"workspace": {"codeLens": {"refreshSupport": true}}},
            "initializationOptions": {"run": run},
        }),
    );
    client.notify("initialized", json!({}));
    let uri = windows_uri(&main);
    let text = std::fs::read_to_string(&main).expect("the model");
    let diagnostics = open_and_diagnose(&mut client, &uri, &text);
    assert!(diagnostics.is_empty(), "{diagnostics:#?}");
    (dir, client, uri)
}

/// Waits for lens refreshes until a lens title of `uri` holds `part`; that title.
fn lens_with(client: &mut LspClient, uri: &str, part: &str) -> String {
    loop {
        let lenses = client.request(
            "textDocument/codeLens",
            json!({"textDocument": {"uri": uri}}),
        );
        let found = lenses["result"]
            .as_array()
            .into_iter()
            .flatten()
            .find_map(|lens| {
                let title = lens["command"]["title"].as_str()?;
                title.contains(part).then(|| title.to_owned())
            });
        if let Some(title) = found {
            return title;
        }
        let titles: Vec<&str> = lenses["result"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|lens| lens["command"]["title"].as_str())
            .collect();
        assert!(
            !titles.iter().any(|title| title.starts_with("✓ Kinematics")),
            "no lens with {part}: {titles:?}"
        );
        client.wait_for("workspace/codeLens/refresh", |_| true);
    }
}

#[test]
fn anyscript_lsp_exe_runs_studies_in_the_background_within_its_memory_limit() {
    let Some(bin) =
        windows_bin("anyscript_lsp_exe_runs_studies_in_the_background_within_its_memory_limit")
    else {
        return;
    };
    // The run's thread lowers its priority (SetThreadPriority) and runs to its end.
    let (_dir, mut client, uri) = background_client(&bin, 11, json!({"backgroundDelayMs": 50}));
    let title = lens_with(&mut client, &uri, "✓ Kinematics: 11 steps");
    assert!(title.starts_with("✓ Kinematics"), "{title}");
    client.shutdown();
    // A long run's series outgrow a memory limit of 1 MB: the server's commit charge
    // (GetProcessMemoryInfo) is watched, and the run stops at the limit.
    let (_dir, mut client, uri) = background_client(
        &bin,
        20000,
        json!({"backgroundDelayMs": 50, "backgroundMemoryLimitMb": 1,
            "backgroundTimeLimitSeconds": 120}),
    );
    let title = lens_with(&mut client, &uri, "stopped at the memory limit");
    assert!(title.contains("click to run"), "{title}");
    client.shutdown();
}
