//! Live study feedback, timed over stdio like an editor: on the bundled arm2d model with its
//! elbow driven by an interpolation driver, a keystroke breaks the driver (its data ends at
//! t = 0.8, before the study does) and the next keystroke fixes it (t = 1.8). Timed from the
//! fixing keystroke: to the cleared diagnostic, and to the lens that says the background
//! Kinematics ran (`✓ Kinematics`).
//!
//! `cargo run -p anyscript-tests --example live_feedback -- [ROUNDS [DELAY_MS]]`
//! (DELAY_MS is `anyscript.run.backgroundDelayMs`, default 500).
//!
//! `... --example live_feedback -- --big MAIN.any [ROUNDS]` instead opens a big model (AMMR's
//! StandingModel), times hover and completion requests while it is idle and again while its
//! background run goes on, and prints the lens the run leaves.
//!
//! `... --example live_feedback -- --cancel MAIN.any [ROUNDS]` opens a big model, and each round
//! waits for its background run to start, lets it work for 1.5 s (inside the first step's
//! Newton iterations on a full body), types a newline at the end of the main file, and times
//! how long the run's thread (`anyscript-background-run`) lives on after the keystroke (Linux:
//! the server's threads in `/proc`).

use std::time::Instant;

use anyscript_tests::lsp::LspClient;
use anyscript_tests::workspace_root;
use serde_json::{Value, json};

/// The elbow driver of the example, as an interpolation driver whose last time is `t_end`.
const ELBOW: &str = "      AnyKinEqSimpleDriver ElbowMotion = {
        AnyRevoluteJoint &Jnt = ..Jnts.Elbow;
        DriverPos = {90*pi/180};
        DriverVel = {45*pi/180};";

fn elbow_by_data(t_end: &str) -> String {
    format!(
        "      AnyKinEqInterPolDriver ElbowMotion = {{
        AnyRevoluteJoint &Jnt = ..Jnts.Elbow;
        Type = Bspline;
        T = {{0.0, 0.4, 0.7, {t_end}}};
        Data = {{{{1.571, 1.9, 2.1, 2.356}}}};"
    )
}

fn percentile(samples: &mut [f64], p: f64) -> f64 {
    samples.sort_by(f64::total_cmp);
    let index = ((samples.len() as f64 - 1.0) * p).round() as usize;
    samples.get(index).copied().unwrap_or(f64::NAN)
}

fn run_errors(message: &Value) -> usize {
    message["params"]["diagnostics"]
        .as_array()
        .map_or(0, |diagnostics| {
            diagnostics
                .iter()
                .filter(|d| d["code"] == json!("study-run") && d["severity"] == json!(1))
                .count()
        })
}

fn kinematics_title(client: &mut LspClient, uri: &str) -> String {
    let lenses = client.request(
        "textDocument/codeLens",
        json!({"textDocument": {"uri": uri}}),
    );
    lenses["result"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|lens| lens["command"]["title"].as_str())
        .find(|title| title.contains("Kinematics"))
        .unwrap_or_default()
        .to_owned()
}

/// Waits for refreshes until the Kinematics lens starts with `prefix`.
fn wait_for_lens(client: &mut LspClient, uri: &str, prefix: &str) {
    while !kinematics_title(client, uri).starts_with(prefix) {
        client.wait_for("workspace/codeLens/refresh", |_| true);
    }
}

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    if args.peek().is_some_and(|arg| arg == "--big") {
        let main = args
            .nth(1)
            .map(std::path::PathBuf::from)
            .expect("--big MAIN.any");
        let rounds = args.next().and_then(|r| r.parse().ok()).unwrap_or(30);
        big_model(&main, rounds);
        return;
    }
    if args.peek().is_some_and(|arg| arg == "--cancel") {
        let main = args
            .nth(1)
            .map(std::path::PathBuf::from)
            .expect("--cancel MAIN.any");
        let rounds = args.next().and_then(|r| r.parse().ok()).unwrap_or(10);
        cancel_latency(&main, rounds);
        return;
    }
    let rounds: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(20);
    let delay: u64 = args.next().and_then(|d| d.parse().ok()).unwrap_or(500);
    let dir = tempfile::tempdir().expect("temp dir");
    let example = workspace_root().join("examples/arm2d");
    for name in ["Arm2D.main.any", "Muscles.any", "Parameters.any"] {
        std::fs::copy(example.join(name), dir.path().join(name)).expect("copied");
    }
    let main = dir.path().join("Arm2D.main.any");
    let original = std::fs::read_to_string(&main).expect("readable");
    assert!(original.contains(ELBOW), "the example's elbow driver moved");
    let text_with = |t_end: &str| original.replace(ELBOW, &elbow_by_data(t_end));
    std::fs::write(&main, text_with("1.8")).expect("written");

    let mut client = LspClient::start();
    client.initialize_with(
        dir.path(),
        json!({
            "general": {"positionEncodings": ["utf-8"]},
            "workspace": {"codeLens": {"refreshSupport": true}},
        }),
        json!({"run": {"backgroundDelayMs": delay}}),
    );
    let uri = client.open(&main, 1);
    wait_for_lens(&mut client, &uri, "✓ Kinematics");
    // The keystroke: the digit before the last time's point, `1` (fixed) or `0` (broken).
    let fixed = text_with("1.8");
    let at = fixed.find("0.7, 1.8}").expect("the driver's times") + "0.7, ".len();
    let line = fixed[..at].matches('\n').count();
    let column = at - fixed[..at].rfind('\n').map_or(0, |newline| newline + 1);
    let keystroke = |client: &mut LspClient, version: i64, digit: &str| {
        client.change(&uri, version, (line, column), (line, column + 1), digit);
    };
    let mut cleared = Vec::new();
    let mut lens = Vec::new();
    let mut version = 1;
    for _ in 0..rounds {
        version += 1;
        keystroke(&mut client, version, "0");
        client.wait_for("textDocument/publishDiagnostics", |m| {
            m["params"]["uri"] == json!(uri) && run_errors(m) > 0
        });
        wait_for_lens(&mut client, &uri, "✗ Kinematics");
        client.clear_backlog();

        version += 1;
        let start = Instant::now();
        keystroke(&mut client, version, "1");
        client.wait_for("textDocument/publishDiagnostics", |m| {
            m["params"]["uri"] == json!(uri)
                && m["params"]["version"] == json!(version)
                && run_errors(m) == 0
        });
        cleared.push(start.elapsed().as_secs_f64() * 1e3);
        wait_for_lens(&mut client, &uri, "✓ Kinematics");
        lens.push(start.elapsed().as_secs_f64() * 1e3);
        client.clear_backlog();
    }
    println!("background delay {delay} ms, {rounds} rounds");
    println!(
        "fixing keystroke -> cleared diagnostic: median {:.0} ms, p95 {:.0} ms",
        percentile(&mut cleared, 0.5),
        percentile(&mut cleared, 0.95)
    );
    println!(
        "fixing keystroke -> updated lens (✓ Kinematics): median {:.0} ms, p95 {:.0} ms",
        percentile(&mut lens, 0.5),
        percentile(&mut lens, 0.95)
    );
    client.shutdown();
}

/// The times of `rounds` hover and completion requests at `position` of `uri`, in ms.
fn request_times(client: &mut LspClient, uri: &str, position: &Value, rounds: usize) -> Vec<f64> {
    let at = json!({"textDocument": {"uri": uri}, "position": position});
    let mut times = Vec::new();
    for _ in 0..rounds {
        for method in ["textDocument/hover", "textDocument/completion"] {
            let start = Instant::now();
            client.request(method, at.clone());
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    times
}

/// The big-model mode: request latency idle and during the background run, and its outcome.
fn big_model(main: &std::path::Path, rounds: usize) {
    let main = main.canonicalize().expect("the main file exists");
    let root = main.parent().expect("a file has a folder").to_owned();
    let text = std::fs::read_to_string(&main).expect("readable");
    // A position inside the study's declaration, where hover and completion have work to do.
    let at = text.find("AnyBodyStudy").unwrap_or(0);
    let line = text[..at].matches('\n').count();
    let position = json!({"line": line, "character": 4});
    let mut client = LspClient::start();
    // A long delay leaves time to measure the idle server first.
    client.initialize_with(
        &root,
        json!({"workspace": {"codeLens": {"refreshSupport": true}}}),
        json!({"run": {"backgroundDelayMs": 8000}}),
    );
    let opened = Instant::now();
    let uri = client.open(&main, 1);
    let diagnostics = client.diagnostics(&uri, Some(1));
    println!(
        "open -> diagnostics: {:.0} ms ({} diagnostics)",
        opened.elapsed().as_secs_f64() * 1e3,
        diagnostics.len()
    );
    let mut idle = request_times(&mut client, &uri, &position, rounds);
    client.wait_for("anyscript/status", |m| m["params"]["background"] == true);
    let run_started = Instant::now();
    let mut during = request_times(&mut client, &uri, &position, rounds);
    let during_run = run_started.elapsed().as_secs_f64() * 1e3;
    println!(
        "hover + completion idle: p50 {:.1} ms, p95 {:.1} ms",
        percentile(&mut idle, 0.5),
        percentile(&mut idle, 0.95)
    );
    println!(
        "hover + completion during the background run (first {during_run:.0} ms of it): p50 {:.1} ms, p95 {:.1} ms",
        percentile(&mut during, 0.5),
        percentile(&mut during, 0.95)
    );
    loop {
        client.wait_for("workspace/codeLens/refresh", |_| true);
        let title = kinematics_title(&mut client, &uri);
        if !title.starts_with("▶") || title.contains("click to run") {
            println!(
                "{:.1} s after the run started the lens says: {title}",
                run_started.elapsed().as_secs_f64()
            );
            break;
        }
    }
    client.shutdown();
}

/// Whether the server `pid` has a background-run thread (its name, cut to 15 bytes by Linux).
fn background_thread_alive(pid: u32) -> bool {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return false;
    };
    tasks.flatten().any(|task| {
        std::fs::read_to_string(task.path().join("comm"))
            .is_ok_and(|name| "anyscript-background-run".starts_with(name.trim()))
    })
}

/// The cancel mode: how long a background run goes on after the keystroke that cancels it.
fn cancel_latency(main: &std::path::Path, rounds: usize) {
    let main = main.canonicalize().expect("the main file exists");
    let root = main.parent().expect("a file has a folder").to_owned();
    let text = std::fs::read_to_string(&main).expect("readable");
    let mut client = LspClient::start();
    client.initialize_with(
        &root,
        json!({"workspace": {"codeLens": {"refreshSupport": true}}}),
        // A delay longer than any cancel: the next run starts well after the last one ended.
        json!({"run": {"backgroundDelayMs": 2000, "backgroundTimeLimitSeconds": 600}}),
    );
    let uri = client.open(&main, 1);
    client.diagnostics(&uri, Some(1));
    let lines = text.matches('\n').count();
    let mut after = Vec::new();
    for round in 0..rounds {
        client.wait_for("anyscript/status", |m| m["params"]["background"] == true);
        std::thread::sleep(std::time::Duration::from_millis(1500));
        if !background_thread_alive(client.pid()) {
            let title = kinematics_title(&mut client, &uri);
            panic!("the run ended within 1.5 s, nothing to cancel (the lens says {title})");
        }
        let version = 2 + round as i64;
        let end = (lines + round, 0);
        let start = Instant::now();
        client.change(&uri, version, end, end, "\n");
        while background_thread_alive(client.pid()) {
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        after.push(start.elapsed().as_secs_f64() * 1e3);
        client.clear_backlog();
    }
    println!(
        "keystroke during the background run -> its thread gone: median {:.0} ms, p95 {:.0} ms, max {:.0} ms ({rounds} rounds)",
        percentile(&mut after.clone(), 0.5),
        percentile(&mut after.clone(), 0.95),
        after.iter().copied().fold(0.0, f64::max)
    );
    client.shutdown();
}
