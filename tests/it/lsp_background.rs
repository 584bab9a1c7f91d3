//! Background runs over stdio: the studies of a model that loads run on their own after an
//! edit, their lenses change with no request from the client, a failure is a diagnostic on
//! the object responsible that goes when the model is fixed, edits during a run answer at
//! once and publish nothing stale, a run stops at its limits (time, memory), a fast model runs
//! at once after an edit while a slow one waits the debounce, and the inlay hints show what the
//! last run found, at their objects' current lines, marked stale after an edit.

use std::time::{Duration, Instant};

use crate::temp_models::{arm_model, arm_text};
use anyscript_tests::lsp::LspClient;
use anyscript_tests::workspace_root;
use serde_json::{Value, json};

/// A client that offers progress and lens refreshes, on `dir`, with the `run` settings `run`.
fn client_on(dir: &std::path::Path, run: Value) -> LspClient {
    let mut client = LspClient::start();
    client.initialize_with(
        dir,
        json!({
            "general": {"positionEncodings": ["utf-8"]},
            "window": {"workDoneProgress": true},
            "workspace": {
                "codeLens": {"refreshSupport": true},
                "inlayHint": {"refreshSupport": true},
            },
        }),
        json!({"run": run}),
    );
    client
}

/// The lens titles of `uri`.
fn titles(client: &mut LspClient, uri: &str) -> Vec<String> {
    let lenses = client.request(
        "textDocument/codeLens",
        json!({"textDocument": {"uri": uri}}),
    );
    lenses["result"]
        .as_array()
        .map(|lenses| {
            lenses
                .iter()
                .filter_map(|lens| lens["command"]["title"].as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default()
}

/// Waits for lens refreshes until a lens title of `uri` starts with `prefix`; that title.
fn lens_starting(client: &mut LspClient, uri: &str, prefix: &str) -> String {
    lens_starting_with_any(client, uri, &[prefix])
}

/// Waits for lens refreshes until a background run of `uri` has ended (a lens that says it
/// ran, failed or stopped); that lens's title.
fn lens_ending(client: &mut LspClient, uri: &str) -> String {
    lens_starting_with_any(client, uri, &["■ ", "✓ Kinematics", "✗ Kinematics"])
}

/// Waits for lens refreshes until a lens title of `uri` starts with one of `prefixes`; that
/// title.
fn lens_starting_with_any(client: &mut LspClient, uri: &str, prefixes: &[&str]) -> String {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(title) = titles(client, uri)
            .into_iter()
            .find(|title| prefixes.iter().any(|prefix| title.starts_with(prefix)))
        {
            return title;
        }
        assert!(
            Instant::now() < deadline,
            "no lens starting with {prefixes:?}"
        );
        client.wait_for("workspace/codeLens/refresh", |_| true);
    }
}

/// Replaces the whole text of `uri` (version `version`).
fn replace_text(client: &mut LspClient, uri: &str, version: i64, text: &str) {
    client.notify(
        "textDocument/didChange",
        json!({
            "textDocument": {"uri": uri, "version": version},
            "contentChanges": [{"text": text}],
        }),
    );
}

/// The drivers fixture (a hinge driven by a B-spline), with `t_end` the spline's last time:
/// below 1 s the data ends before the study does and the kinematics fails at the driver.
fn drivers_text(t_end: &str) -> String {
    std::fs::read_to_string(workspace_root().join("tests/fixtures/mech/drivers.any"))
        .expect("fixture")
        .replace(
            "      T = {0.00, 0.25, 0.50, 1.01};",
            &format!("      T = {{0.00, 0.25, 0.50, {t_end}}};"),
        )
}

/// The run errors among `diagnostics`.
fn run_errors(diagnostics: &[Value]) -> Vec<Value> {
    diagnostics
        .iter()
        .filter(|d| d["severity"] == json!(1) && d["code"] == json!("study-run"))
        .cloned()
        .collect()
}

/// Waits for diagnostics of `uri` for which `accept` holds.
fn diagnostics_where(
    client: &mut LspClient,
    uri: &str,
    accept: impl Fn(&[Value]) -> bool,
) -> Vec<Value> {
    let published = client.wait_for("textDocument/publishDiagnostics", |m| {
        m["params"]["uri"] == json!(uri)
            && m["params"]["diagnostics"]
                .as_array()
                .is_some_and(|d| accept(d))
    });
    published["params"]["diagnostics"]
        .as_array()
        .cloned()
        .unwrap_or_default()
}

#[test]
fn the_background_kinematics_changes_the_lens_with_no_request() {
    let (dir, main) = arm_model(|model| model);
    let mut client = client_on(dir.path(), json!({}));
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    // The server asks for the refresh itself: the client only answers it.
    let title = lens_starting(&mut client, &uri, "✓ Kinematics");
    assert!(title.starts_with("✓ Kinematics: 11 steps in "), "{title}");
    let all = titles(&mut client, &uri);
    assert!(all[1].starts_with("✓ InitialConditions: "), "{all:?}");
    // InverseDynamics only joins when its setting is on.
    assert_eq!(all[3], "▶ InverseDynamics");
    let running = client.wait_for("anyscript/status", |m| m["params"]["background"] == true);
    assert_eq!(running["params"]["state"], "running");
    // Its progress has a token of its own, which a client can show apart from a clicked run's.
    client.wait_for("window/workDoneProgress/create", |m| {
        m["params"]["token"]
            .as_str()
            .is_some_and(|token| token.starts_with("anyscript/background/"))
    });
    client.shutdown();
}

#[test]
fn a_broken_driver_fails_at_the_driver_and_clears_when_fixed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("drivers.any");
    std::fs::write(&path, drivers_text("1.01")).expect("written");
    let mut client = client_on(dir.path(), json!({"backgroundDelayMs": 100}));
    let uri = client.open(&path, 1);
    lens_starting(&mut client, &uri, "✓ Kinematics");

    replace_text(&mut client, &uri, 2, &drivers_text("0.80"));
    let started = Instant::now();
    let diagnostics = diagnostics_where(&mut client, &uri, |d| !run_errors(d).is_empty());
    let errors = run_errors(&diagnostics);
    // On the driver whose data ran out (line 37), pointing back at the study's line.
    assert_eq!(errors[0]["range"]["start"]["line"], 36, "{errors:#?}");
    let related = &errors[0]["relatedInformation"][0];
    assert_eq!(
        related["location"]["range"]["start"]["line"], 67,
        "{errors:#?}"
    );
    assert!(started.elapsed() < Duration::from_secs(20));
    let title = lens_starting(&mut client, &uri, "✗ Kinematics");
    assert!(title.starts_with("✗ Kinematics fails at t = "), "{title}");

    replace_text(&mut client, &uri, 3, &drivers_text("1.01"));
    let cleared = client.diagnostics(&uri, Some(3));
    assert!(run_errors(&cleared).is_empty(), "{cleared:#?}");
    lens_starting(&mut client, &uri, "✓ Kinematics");
    client.shutdown();
}

/// A slow study (many steps) for the tests that edit during a run.
fn slow_arm(steps: usize) -> String {
    arm_text().replace("nStep = 11;", &format!("nStep = {steps};"))
}

#[test]
fn edits_during_a_run_answer_at_once_and_publish_nothing_stale() {
    let (dir, main) = arm_model(|_| slow_arm(4000));
    let mut client = client_on(dir.path(), json!({"backgroundDelayMs": 300}));
    let uri = client.open(&main, 1);
    client.wait_for("anyscript/status", |m| m["params"]["background"] == true);
    let hover_at =
        json!({"textDocument": {"uri": uri}, "position": {"line": 123, "character": 18}});
    let mut slowest = Duration::ZERO;
    for edit in 0..100 {
        let text = slow_arm(4000 + edit);
        replace_text(&mut client, &uri, 2 + edit as i64, &text);
        let asked = Instant::now();
        client.request("textDocument/hover", hover_at.clone());
        slowest = slowest.max(asked.elapsed());
    }
    // No run finished between the edits: they came faster than the debounce, and each
    // cancelled the run before it.
    assert!(
        !client
            .backlog
            .iter()
            .any(|m| m["method"] == "workspace/codeLens/refresh"),
        "a stale run was published"
    );
    replace_text(&mut client, &uri, 200, &slow_arm(7));
    let title = lens_starting(&mut client, &uri, "✓ Kinematics");
    // The run of the last text, not of any before it.
    assert!(title.starts_with("✓ Kinematics: 7 steps"), "{title}");
    assert!(
        slowest < Duration::from_millis(100),
        "slowest answer during the run: {slowest:?}"
    );
    client.shutdown();
}

#[test]
fn a_run_at_its_time_limit_says_so_and_becomes_click_to_run() {
    let (dir, main) = arm_model(|_| slow_arm(20000));
    let mut client = client_on(
        dir.path(),
        json!({"backgroundDelayMs": 50, "backgroundTimeLimitSeconds": 0.2}),
    );
    let uri = client.open(&main, 1);
    let title = lens_starting(&mut client, &uri, "■ ");
    assert!(
        title.contains("stopped at the time limit after") && title.contains("click to run"),
        "{title}"
    );
    client.shutdown();
}

#[test]
fn untrusted_workspaces_and_the_setting_run_nothing_in_the_background() {
    for run in [json!({"background": false}), json!({})] {
        let (dir, main) = arm_model(|model| model);
        let mut client = LspClient::start();
        let options = if run == json!({}) {
            json!({"workspaceTrusted": false, "run": {"backgroundDelayMs": 10}})
        } else {
            json!({"run": run})
        };
        client.initialize_with(
            dir.path(),
            json!({"workspace": {"codeLens": {"refreshSupport": true}}}),
            options,
        );
        let uri = client.open(&main, 1);
        assert!(client.diagnostics(&uri, Some(1)).is_empty());
        std::thread::sleep(Duration::from_millis(1500));
        assert_eq!(titles(&mut client, &uri)[2], "▶ Kinematics");
        client.shutdown();
    }
}

#[test]
fn inlay_hints_show_the_peak_muscle_activities_of_the_last_run() {
    let (dir, main) = arm_model(|model| model);
    let mut client = client_on(dir.path(), json!({"inverseDynamicsOnChange": true}));
    let uri = client.open(&main, 1);
    lens_starting(&mut client, &uri, "✓ InverseDynamics");
    // The server asks for the hints again once a run has changed them.
    client.wait_for("workspace/inlayHint/refresh", |_| true);
    let hints = client.request(
        "textDocument/inlayHint",
        json!({"textDocument": {"uri": uri}, "range": {
            "start": {"line": 0, "character": 0}, "end": {"line": 10000, "character": 0}}}),
    );
    let hints = hints["result"].as_array().cloned().unwrap_or_default();
    let labels: Vec<&str> = hints.iter().filter_map(|h| h["label"].as_str()).collect();
    let output = client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.studyOutput", "arguments": [{"uri": uri,
            "operation": "Main.ArmStudy.InverseDynamics",
            "names": ["Main.ArmModel.Muscles.Brachialis.Activity"]}]}),
    );
    let peak = output["result"]["Main.ArmModel.Muscles.Brachialis.Activity"]
        .as_array()
        .expect("the series")
        .iter()
        .filter_map(Value::as_f64)
        .fold(f64::NEG_INFINITY, f64::max);
    let brachialis = hints
        .iter()
        .find(|h| h["position"]["line"] == 73)
        .and_then(|h| h["label"].as_str())
        .unwrap_or_else(|| panic!("no hint at the Brachialis: {labels:?}"));
    let shown: f64 = brachialis
        .strip_prefix("peak activity ")
        .and_then(|rest| rest.split(' ').next())
        .and_then(|number| number.parse().ok())
        .unwrap_or_else(|| panic!("{brachialis}"));
    assert!(
        (shown - peak).abs() <= 5e-4 * peak.abs().max(1.0),
        "{shown} vs {peak}"
    );
    assert!(
        labels.iter().any(|l| l.starts_with("Pos ∈ [")),
        "{labels:?}"
    );
    assert!(
        labels.iter().any(|l| l.starts_with("max muscle activity ")),
        "{labels:?}"
    );
    client.shutdown();
}

#[test]
fn a_background_run_cancelled_from_the_editor_says_so() {
    let (dir, main) = arm_model(|_| slow_arm(20000));
    let mut client = client_on(dir.path(), json!({"backgroundDelayMs": 50}));
    let uri = client.open(&main, 1);
    let report = client.wait_for("$/progress", |m| {
        m["params"]["token"]
            .as_str()
            .is_some_and(|token| token.starts_with("anyscript/background/"))
            && m["params"]["value"]["message"]
                .as_str()
                .is_some_and(|message| message.ends_with("of 20000"))
    });
    client.notify(
        "window/workDoneProgress/cancel",
        json!({"token": report["params"]["token"]}),
    );
    let title = lens_starting(&mut client, &uri, "■ Kinematics");
    assert!(
        title.starts_with("■ Kinematics: cancelled after "),
        "{title}"
    );
    client.shutdown();
}

/// The milliseconds a lens title `✓ Kinematics: N steps in M ms` gives.
fn title_ms(title: &str) -> f64 {
    title
        .rsplit_once(" in ")
        .and_then(|(_, ms)| ms.strip_suffix(" ms"))
        .and_then(|ms| ms.parse().ok())
        .unwrap_or_else(|| panic!("no time in {title}"))
}

#[test]
fn a_fast_model_runs_at_once_after_an_edit() {
    let (dir, main) = arm_model(|model| model);
    // A delay far longer than the run: a lens that comes sooner did not wait for it.
    let delay = Duration::from_millis(4000);
    // Fast by a margin no debug build on a loaded machine misses (the default, 50 ms of CPU
    // time, is for the release build; a debug build's arm takes about that).
    let mut client = client_on(
        dir.path(),
        json!({"backgroundDelayMs": 4000, "fastRunMs": 60000}),
    );
    let uri = client.open(&main, 1);
    let opened = Instant::now();
    // The first run waits the delay: nothing tells yet how long the model's runs take.
    lens_starting(&mut client, &uri, "✓ Kinematics: 11 steps");
    assert!(opened.elapsed() >= delay, "the first run did not wait");
    replace_text(
        &mut client,
        &uri,
        2,
        &arm_text().replace("nStep = 11;", "nStep = 12;"),
    );
    let edited = Instant::now();
    lens_starting(&mut client, &uri, "✓ Kinematics: 12 steps");
    assert!(
        edited.elapsed() < delay / 2,
        "the run of a fast model waited: {:?}",
        edited.elapsed()
    );
    client.shutdown();
}

#[test]
fn a_slow_model_waits_the_delay_after_an_edit() {
    let (dir, main) = arm_model(|_| slow_arm(3000));
    let delay = Duration::from_millis(1500);
    let mut client = client_on(dir.path(), json!({"backgroundDelayMs": 1500}));
    let uri = client.open(&main, 1);
    let title = lens_starting(&mut client, &uri, "✓ Kinematics: 3000 steps");
    assert!(title_ms(&title) >= 50.0, "not a slow model: {title}");
    client.clear_backlog();
    replace_text(&mut client, &uri, 2, &slow_arm(3001));
    let edited = Instant::now();
    client.wait_for("anyscript/status", |m| m["params"]["background"] == true);
    assert!(
        edited.elapsed() >= delay,
        "the run of a slow model started after {:?}",
        edited.elapsed()
    );
    lens_starting(&mut client, &uri, "✓ Kinematics: 3001 steps");
    client.shutdown();
}

/// The inlay hints of `uri`, as (line, label).
fn hints(client: &mut LspClient, uri: &str) -> Vec<(u64, String)> {
    let hints = client.request(
        "textDocument/inlayHint",
        json!({"textDocument": {"uri": uri}, "range": {
            "start": {"line": 0, "character": 0}, "end": {"line": 10000, "character": 0}}}),
    );
    hints["result"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|hint| {
            let line = hint["position"]["line"].as_u64()?;
            Some((line, hint["label"].as_str()?.to_owned()))
        })
        .collect()
}

#[test]
fn hints_follow_their_objects_and_are_marked_stale_after_an_edit() {
    let (dir, main) = arm_model(|model| model);
    let mut client = client_on(dir.path(), json!({"background": false}));
    let uri = client.open(&main, 1);
    assert!(client.diagnostics(&uri, Some(1)).is_empty());
    let ran = client.request(
        "workspace/executeCommand",
        json!({"command": "anyscript.runOperation", "arguments": [{"uri": uri,
            "operation": "Main.ArmStudy.InverseDynamics"}]}),
    );
    assert_eq!(ran["result"]["status"], "ok", "{ran}");
    let brachialis = |hints: &[(u64, String)], line: u64| {
        hints
            .iter()
            .find(|(at, label)| *at == line && label.starts_with("peak activity "))
            .map(|(_, label)| label.clone())
    };
    let fresh = hints(&mut client, &uri);
    let label = brachialis(&fresh, 73).unwrap_or_else(|| panic!("{fresh:?}"));
    assert!(!label.ends_with(" (stale)"), "{label}");

    // A line above the muscle: its hint moves down with it, marked stale (the run was made on
    // the text before), and asked at once, before the analysis of the edit is done.
    replace_text(&mut client, &uri, 2, &format!("\n{}", arm_text()));
    let moved = hints(&mut client, &uri);
    assert_eq!(brachialis(&moved, 73), None, "{moved:?}");
    assert_eq!(
        brachialis(&moved, 74),
        Some(format!("{label} (stale)")),
        "{moved:?}"
    );
    assert!(
        moved.iter().all(|(_, label)| label.ends_with(" (stale)")),
        "{moved:?}"
    );

    // The muscle renamed: no run found anything of the new name, and the old one is gone.
    let renamed = arm_text().replace(
        "AnyMuscleViaPoint Brachialis = {",
        "AnyMuscleViaPoint Brachialis2 = {",
    );
    replace_text(&mut client, &uri, 3, &renamed);
    let gone = hints(&mut client, &uri);
    assert_eq!(brachialis(&gone, 73), None, "{gone:?}");
    assert!(!gone.is_empty(), "the other hints stay: {gone:?}");
    client.shutdown();
}

#[test]
fn a_run_at_its_memory_limit_says_so() {
    // The series of 20,000 steps outgrow a limit of 1 MB on the server's resident memory.
    let (dir, main) = arm_model(|_| slow_arm(20000));
    let mut client = client_on(
        dir.path(),
        json!({"backgroundDelayMs": 50, "backgroundMemoryLimitMb": 1,
            "backgroundTimeLimitSeconds": 120}),
    );
    let uri = client.open(&main, 1);
    let title = lens_ending(&mut client, &uri);
    assert!(
        title.contains("stopped at the memory limit") && title.contains("click to run"),
        "{title}"
    );
    client.shutdown();
}
