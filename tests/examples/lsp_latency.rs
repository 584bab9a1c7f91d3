//! Latency of the language server on a big model, driven over stdio like an editor: open a main
//! file, then time keystroke -> fresh diagnostics, completion and definition, and read the
//! server's resident memory.
//!
//! `cargo run --release -p anyscript-tests --example lsp_latency -- MAIN.any [ROUNDS]`
//! (for AMMR's StandingModel: `$ANYSCRIPT_CORPUS/AnyBody+ammr/Application/Examples/StandingModel/StandingModel.main.any`).

use std::path::PathBuf;
use std::time::Instant;

use anyscript_tests::lsp::LspClient;
use serde_json::{Value, json};

fn percentile(samples: &mut [f64], p: f64) -> f64 {
    samples.sort_by(f64::total_cmp);
    let index = ((samples.len() as f64 - 1.0) * p).round() as usize;
    samples.get(index).copied().unwrap_or(f64::NAN)
}

fn rss_mb(pid: u32) -> f64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|status| {
            status
                .lines()
                .find(|line| line.starts_with("VmRSS:"))
                .and_then(|line| line.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(main) = args.next().map(PathBuf::from) else {
        eprintln!("usage: lsp_latency MAIN.any [ROUNDS]");
        std::process::exit(2);
    };
    let rounds: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(10);
    let main = main.canonicalize().expect("the main file exists");
    let root = main.parent().expect("a file has a folder").to_owned();
    let mut client = LspClient::start();
    client.initialize(&root, true, Value::Null);
    let start = Instant::now();
    let uri = client.open(&main, 1);
    let first = client.diagnostics(&uri, Some(1));
    println!(
        "open -> first diagnostics: {:.0} ms ({} diagnostics)",
        start.elapsed().as_secs_f64() * 1e3,
        first.len()
    );
    let text = std::fs::read_to_string(&main).expect("readable");
    let last_line = text.lines().count() as u32;
    let mut keystroke = Vec::new();
    for round in 0..rounds {
        let version = 2 + round as i64;
        let start = Instant::now();
        // Type one character at the end of the file, in a comment of its own line.
        client.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": uri, "version": version},
                   "contentChanges": [{"range": {"start": {"line": last_line, "character": 0}, "end": {"line": last_line, "character": 0}},
                                       "text": if round % 2 == 0 { "//x\n" } else { "" }}]}),
        );
        client.diagnostics(&uri, Some(version));
        keystroke.push(start.elapsed().as_secs_f64() * 1e3);
    }
    // Completion and definition at a reference of the main file: the first `..` path.
    let (line, character) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("= .").map(|c| (i as u32, c as u32 + 3)))
        .unwrap_or((0, 0));
    let mut completion = Vec::new();
    let mut definition = Vec::new();
    for _ in 0..rounds {
        let start = Instant::now();
        client.request(
            "textDocument/completion",
            json!({"textDocument": {"uri": uri}, "position": {"line": line, "character": character}}),
        );
        completion.push(start.elapsed().as_secs_f64() * 1e3);
        let start = Instant::now();
        client.request(
            "textDocument/definition",
            json!({"textDocument": {"uri": uri}, "position": {"line": line, "character": character + 1}}),
        );
        definition.push(start.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "keystroke -> diagnostics: p50 {:.0} ms, p95 {:.0} ms",
        percentile(&mut keystroke.clone(), 0.5),
        percentile(&mut keystroke, 0.95)
    );
    println!(
        "completion: p50 {:.1} ms, p95 {:.1} ms",
        percentile(&mut completion.clone(), 0.5),
        percentile(&mut completion, 0.95)
    );
    println!(
        "definition: p50 {:.1} ms, p95 {:.1} ms",
        percentile(&mut definition.clone(), 0.5),
        percentile(&mut definition, 0.95)
    );
    println!("server resident memory: {:.0} MB", rss_mb(client.pid()));
    client.shutdown();
}
