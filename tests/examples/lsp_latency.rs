//! Latency of the language server on a big model, driven over stdio like an editor: open a main
//! file, then time keystroke -> fresh diagnostics, completion and definition, and read the
//! server's resident memory.
//!
//! `cargo run --release -p anyscript-tests --example lsp_latency -- MAIN.any [ROUNDS [FILE]]`
//! (for AMMR's StandingModel: `$ANYSCRIPT_CORPUS/AnyBody+ammr/Application/Examples/StandingModel/StandingModel.Main.any`).
//!
//! Two kinds of keystroke are timed: a digit of a value typed in FILE (an included file of the
//! model, opened too; its first `sRel = {...}`), and a comment typed at the end of the main file.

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
    let typed_in = args.next().map(PathBuf::from);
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
    let start = Instant::now();
    let lenses = client.request(
        "textDocument/codeLens",
        json!({"textDocument": {"uri": uri}}),
    );
    println!(
        "code lenses: {:.0} ms ({})",
        start.elapsed().as_secs_f64() * 1e3,
        lenses["result"]
            .as_array()
            .map(|lenses| lenses
                .iter()
                .filter_map(|lens| lens["command"]["title"].as_str())
                .collect::<Vec<_>>()
                .join(" | "))
            .unwrap_or_default()
    );
    let text = std::fs::read_to_string(&main).expect("readable");
    let last_line = text.lines().count() as u32;
    let mut value_keystroke = Vec::new();
    if let Some(typed_in) = typed_in {
        let typed_in = typed_in.canonicalize().expect("the typed-in file exists");
        let body = std::fs::read_to_string(&typed_in).expect("readable");
        let digit = body.find("sRel = {").and_then(|at| {
            let digit = body[at..].find(|c: char| c.is_ascii_digit())?;
            Some(at + digit)
        });
        let body_uri = client.open(&typed_in, 1);
        client.diagnostics(&body_uri, Some(1));
        if let Some(digit) = digit {
            let line = body[..digit].matches('\n').count() as u32;
            let column = (digit - body[..digit].rfind('\n').map_or(0, |at| at + 1)) as u32;
            let original = &body[digit..digit + 1];
            for round in 0..rounds {
                let version = 2 + round as i64;
                let typed = if round % 2 == 0 {
                    if original == "9" { "8" } else { "9" }
                } else {
                    original
                };
                let start = Instant::now();
                client.notify(
                    "textDocument/didChange",
                    json!({"textDocument": {"uri": body_uri, "version": version},
                           "contentChanges": [{"range": {"start": {"line": line, "character": column}, "end": {"line": line, "character": column + 1}},
                                               "text": typed}]}),
                );
                client.diagnostics(&body_uri, Some(version));
                value_keystroke.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
    let mut keystroke = Vec::new();
    for round in 0..rounds {
        let version = 2 + round as i64;
        let start = Instant::now();
        // Type a comment line at the end of the file, then take it away again.
        let (end_line, text) = if round % 2 == 0 {
            (last_line, "//x\n")
        } else {
            (last_line + 1, "")
        };
        client.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": uri, "version": version},
                   "contentChanges": [{"range": {"start": {"line": last_line, "character": 0}, "end": {"line": end_line, "character": 0}},
                                       "text": text}]}),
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
    if !value_keystroke.is_empty() {
        println!(
            "keystroke in a value -> diagnostics: p50 {:.0} ms, p95 {:.0} ms",
            percentile(&mut value_keystroke.clone(), 0.5),
            percentile(&mut value_keystroke, 0.95)
        );
    }
    println!(
        "keystroke in a comment -> diagnostics: p50 {:.0} ms, p95 {:.0} ms",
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
