//! Resident memory of the language server on a big model while it is edited, and what a second
//! main file of the same body adds, driven over stdio like an editor.
//!
//! `cargo run --release -p anyscript-tests --example lsp_memory -- MAIN.any COMMENT_FILE
//! VALUE_FILE VALUE_TEXT [SECOND_MAIN.any [EDITS]]`
//!
//! It opens MAIN and the two files, then makes EDITS (200 unless given) comment edits (a
//! character typed at the end of COMMENT_FILE's first comment line, then deleted) and EDITS value
//! edits (the last digit of the first `VALUE_TEXT` in VALUE_FILE replaced by another and put
//! back), each waiting for the file's fresh diagnostics, and prints the keystroke latencies and the
//! server's resident memory (`VmRSS`) and its high-water mark (`VmHWM`) at each step. Then it
//! opens SECOND_MAIN and prints what the server holds once both are analysed. For AMMR's
//! StandingModel, from `Application/Examples`: `StandingModel/StandingModel.Main.any
//! StandingModel/Model/Environment.any StandingModel/Model/Mannequin.any
//! "GlenohumeralAbduction = 4" FreePosture/FreePostureFullBodyStatic.Main.any`.
//!
//! `ANYSCRIPT_LSP_BIN` runs another build of the server (to compare two versions in one run);
//! `LSP_MEMORY_SETTINGS` gives the server's settings as JSON (`initializationOptions`, for
//! example `{"anyscript": {"run": {"background": false}}}` to leave out the live studies).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyscript_tests::lsp::LspClient;
use serde_json::Value;

/// How long the server is left alone before its memory is read "at rest": past the load warnings'
/// 300 ms and the live studies' 500 ms, so what they hold is in the figure.
const SETTLE: Duration = Duration::from_secs(3);

fn percentile(samples: &mut [f64], p: f64) -> f64 {
    samples.sort_by(f64::total_cmp);
    let index = ((samples.len() as f64 - 1.0) * p).round() as usize;
    samples.get(index).copied().unwrap_or(f64::NAN)
}

/// A field of `/proc/PID/status` in MB (`VmRSS`, `VmHWM`).
fn status_mb(pid: u32, field: &str) -> f64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|status| {
            status
                .lines()
                .find(|line| line.starts_with(field))
                .and_then(|line| line.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn print_memory(client: &LspClient, when: &str) -> f64 {
    let resident = status_mb(client.pid(), "VmRSS:");
    println!(
        "{when}: resident {resident:.0} MB, peak {:.0} MB",
        status_mb(client.pid(), "VmHWM:")
    );
    resident
}

/// The 0-based line and column of byte `offset` of `text` (ASCII columns, as the corpus' lines).
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let line = text[..offset].matches('\n').count();
    let column = offset - text[..offset].rfind('\n').map_or(0, |at| at + 1);
    (line, column)
}

fn canonical(path: &str) -> PathBuf {
    Path::new(path)
        .canonicalize()
        .unwrap_or_else(|error| panic!("{path}: {error}"))
}

/// Times `edits` keystrokes in `uri`, each to its fresh diagnostics: `keystroke(round)` gives the
/// change of round `round` as (start, end, text).
fn time_edits(
    client: &mut LspClient,
    uri: &str,
    first_version: i64,
    edits: usize,
    keystroke: impl Fn(usize) -> ((usize, usize), (usize, usize), &'static str),
) -> Vec<f64> {
    let mut latencies = Vec::with_capacity(edits);
    for round in 0..edits {
        let version = first_version + round as i64;
        let (start, end, text) = keystroke(round);
        let started = Instant::now();
        client.change(uri, version, start, end, text);
        client.diagnostics(uri, Some(version));
        latencies.push(started.elapsed().as_secs_f64() * 1e3);
        client.clear_backlog();
    }
    latencies
}

fn print_latencies(kind: &str, latencies: &mut [f64]) {
    println!(
        "{kind} edit -> diagnostics ({} edits): p50 {:.0} ms, p95 {:.0} ms, max {:.0} ms",
        latencies.len(),
        percentile(latencies, 0.5),
        percentile(latencies, 0.95),
        percentile(latencies, 1.0)
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        eprintln!(
            "usage: lsp_memory MAIN.any COMMENT_FILE VALUE_FILE VALUE_TEXT [SECOND_MAIN.any [EDITS]]"
        );
        std::process::exit(2);
    }
    let main = canonical(&args[0]);
    let comment_file = canonical(&args[1]);
    let value_file = canonical(&args[2]);
    let value_text = &args[3];
    let second_main = args.get(4).map(|path| canonical(path));
    let edits: usize = args.get(5).and_then(|n| n.parse().ok()).unwrap_or(200);

    let comment_text = std::fs::read_to_string(&comment_file).expect("readable");
    let comment_end = comment_text
        .find("//")
        .and_then(|at| Some(at + comment_text[at..].find('\n')?))
        .expect("the comment file has a line comment");
    let value_body = std::fs::read_to_string(&value_file).expect("readable");
    let digit = value_body
        .find(value_text.as_str())
        .map(|at| at + value_text.len() - 1)
        .filter(|&at| value_body.as_bytes()[at].is_ascii_digit())
        .expect("VALUE_TEXT is in VALUE_FILE and ends with a digit");
    let original_digit = &value_body[digit..digit + 1];
    let other_digit = if original_digit == "5" { "4" } else { "5" };
    let other_digit: &'static str = if original_digit == other_digit {
        "6"
    } else {
        other_digit
    };
    let original_digit: &'static str = Box::leak(original_digit.to_owned().into_boxed_str());

    let root = main.parent().expect("a file has a folder").to_owned();
    let mut client = LspClient::start();
    let settings = std::env::var("LSP_MEMORY_SETTINGS")
        .ok()
        .map(|json| serde_json::from_str(&json).expect("LSP_MEMORY_SETTINGS is JSON"))
        .unwrap_or(Value::Null);
    client.initialize(&root, true, settings);
    let started = Instant::now();
    let main_uri = client.open(&main, 1);
    let first = client.diagnostics(&main_uri, Some(1));
    println!(
        "open -> first diagnostics: {:.0} ms ({} diagnostics)",
        started.elapsed().as_secs_f64() * 1e3,
        first.len()
    );
    print_memory(&client, "after the first analysis");
    let comment_uri = client.open(&comment_file, 1);
    client.diagnostics(&comment_uri, Some(1));
    let value_uri = client.open(&value_file, 1);
    client.diagnostics(&value_uri, Some(1));
    client.settled_diagnostics(&main_uri, SETTLE);
    print_memory(&client, "the two files opened, at rest");

    let (comment_line, comment_column) = line_column(&comment_text, comment_end);
    let mut comment_latencies = time_edits(&mut client, &comment_uri, 2, edits, |round| {
        if round % 2 == 0 {
            (
                (comment_line, comment_column),
                (comment_line, comment_column),
                "x",
            )
        } else {
            (
                (comment_line, comment_column),
                (comment_line, comment_column + 1),
                "",
            )
        }
    });
    print_memory(&client, "after the comment edits");
    let (value_line, value_column) = line_column(&value_body, digit);
    let mut value_latencies = time_edits(&mut client, &value_uri, 2, edits, |round| {
        let digit = if round % 2 == 0 {
            other_digit
        } else {
            original_digit
        };
        (
            (value_line, value_column),
            (value_line, value_column + 1),
            digit,
        )
    });
    print_memory(&client, "after the value edits");
    print_latencies("comment", &mut comment_latencies);
    print_latencies("value", &mut value_latencies);
    client.settled_diagnostics(&main_uri, SETTLE);
    let alone = print_memory(&client, "one main, at rest");

    if let Some(second_main) = second_main {
        let started = Instant::now();
        let second_uri = client.open(&second_main, 1);
        client.diagnostics(&second_uri, Some(1));
        println!(
            "second main -> first diagnostics: {:.0} ms",
            started.elapsed().as_secs_f64() * 1e3
        );
        print_memory(&client, "both analysed");
        client.settled_diagnostics(&second_uri, SETTLE);
        let both = print_memory(&client, "both mains, at rest");
        println!("the second main adds {:.0} MB at rest", both - alone);
    }
    client.shutdown();
}
