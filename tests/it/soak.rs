//! The server under a long run of random edits (issue 17, "server under load"): a generated
//! model of a few thousand lines takes seeded random ranged changes (inserts, deletes and
//! replaces of random ranges, braces broken and re-balanced), sent in bursts as a fast typist's
//! editor sends them. The server must not die, the diagnostics it publishes last must be those
//! of a fresh analysis of the final text, and its resident memory must stop growing.
//!
//! `soak_1000_edits` runs in the normal suite; `soak_10000_edits` is `#[ignore]`d because a
//! debug server needs several minutes for it, and `.ci/run` runs it against the release server
//! (`ANYSCRIPT_LSP_BIN=target/release/anyscript-lsp cargo test -p anyscript-tests --test it
//! soak_10000_edits -- --ignored --nocapture`; the figures are in the README, "Tests").

use std::fs;
use std::time::{Duration, Instant};

use anyscript_tests::lsp::LspClient;
use serde_json::{Value, json};

/// A small, fast, seeded generator (SplitMix64): the same seed gives the same edits everywhere.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// A model of about `folders * 12` lines: folders of values that read each other, vectors,
/// matrices, strings, references and nested folders, all of it sound.
fn generated_model(folders: usize) -> String {
    let mut text = String::from("Main = {\n  AnyVar Base = 1.5;\n");
    for i in 0..folders {
        let previous = if i == 0 {
            "Main.Base".to_owned()
        } else {
            format!("Main.F{}.b", i - 1)
        };
        text.push_str(&format!(
            "  AnyFolder F{i} = {{\n\
             \x20   AnyVar a = {i}.25;\n\
             \x20   AnyVar b = .a * 2 + sin(.a) + {previous};\n\
             \x20   AnyVec3 v = {{.a, .b, 0}};\n\
             \x20   AnyMat33 R = RotMat(0.1 * .a, x);\n\
             \x20   AnyString s = \"folder {i}\";\n\
             \x20   AnyIntVar n = {i};\n\
             \x20   AnyFloat arr = {{1, 2, 3, .a}};\n\
             \x20   AnyFolder Inner = {{\n\
             \x20     AnyVar c = ..b / 3;\n\
             \x20   }};\n\
             \x20 }};\n"
        ));
    }
    text.push_str("};\n");
    text
}

/// What an edit inserts: code that fits, code that breaks, and single brackets.
const SNIPPETS: &[&str] = &[
    "{",
    "}",
    "};",
    ";",
    "(",
    ")",
    " + 1",
    "x",
    "0.5",
    "\n",
    "AnyVar z = 2;",
    "AnyFolder G = {",
    "AnyFolder H = { AnyVar w = .a; };",
    "Main.F0.a",
    "/* c */",
    "// line\n",
    "\"",
    "#define Q 1\n",
];

/// The 0-based (line, character) of byte `offset` of ASCII `text`.
fn position(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let line = before.matches('\n').count();
    let character = before.len() - before.rfind('\n').map_or(0, |newline| newline + 1);
    (line, character)
}

/// One random edit of `text` as (start, end, replacement) byte offsets. Sizes are balanced so
/// that the text keeps about its length over thousands of edits.
fn random_edit(
    rng: &mut Rng,
    text: &str,
    pending_close: &mut Option<usize>,
) -> (usize, usize, String) {
    let len = text.len();
    let at = rng.below(len + 1);
    // A brace opened by an earlier edit is closed again later on: broken, then re-balanced.
    if let Some(opened) = pending_close.take()
        && opened <= len
    {
        let close = opened + rng.below(len - opened + 1);
        return (close, close, "}".to_owned());
    }
    match rng.below(10) {
        0..=3 => {
            let snippet = SNIPPETS[rng.below(SNIPPETS.len())];
            if snippet == "{" {
                *pending_close = Some(at + 1);
            }
            (at, at, snippet.to_owned())
        }
        4..=6 => {
            let end = (at + 1 + rng.below(12)).min(len);
            (at, end, String::new())
        }
        _ => {
            let end = (at + rng.below(8)).min(len);
            let snippet = SNIPPETS[rng.below(SNIPPETS.len())];
            (at, end, snippet.to_owned())
        }
    }
}

/// The diagnostics as compared: everything but the order they came in.
fn comparable(mut diagnostics: Vec<Value>) -> Vec<String> {
    let mut keys: Vec<String> = diagnostics
        .iter_mut()
        .map(|diagnostic| {
            json!({
                "range": diagnostic["range"],
                "severity": diagnostic["severity"],
                "code": diagnostic["code"],
                "message": diagnostic["message"],
            })
            .to_string()
        })
        .collect();
    keys.sort();
    keys
}

/// How long the server must stay silent before the last publication counts as the last:
/// longer than the 300 ms after which load-time warnings follow an analysis.
const QUIET: Duration = Duration::from_millis(1_500);

/// Runs `edits` random edits from `seed` on the model of `folders` folders; returns the
/// resident memory measured every `every` edits (after the server caught up).
fn soak(folders: usize, edits: usize, every: usize, seed: u64) -> Vec<u64> {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("Soak.main.any");
    let mut text = generated_model(folders);
    fs::write(&path, &text).expect("fixture can be written");
    let mut client = LspClient::start();
    client.initialize(dir.path(), false, Value::Null);
    let uri = client.open(&path, 0);
    client.diagnostics(&uri, Some(0));
    let mut rng = Rng(seed);
    let mut pending_close = None;
    let mut memory = Vec::new();
    let started = Instant::now();
    let mut version = 0;
    let mut last_published = Vec::new();
    while version < edits as i64 {
        // A burst of 1 to 16 edits sent at once, then the client waits for the last one's
        // diagnostics: superseded analyses run beside newer ones, as they do while typing.
        let burst = 1 + rng.below(16);
        for _ in 0..burst {
            if version == edits as i64 {
                break;
            }
            let (start, end, insert) = random_edit(&mut rng, &text, &mut pending_close);
            version += 1;
            client.change(
                &uri,
                version,
                position(&text, start),
                position(&text, end),
                &insert,
            );
            text.replace_range(start..end, &insert);
            // A burst ends at every measurement, so that the server has caught up with it.
            if (version as usize).is_multiple_of(every) {
                break;
            }
        }
        last_published = client.diagnostics(&uri, Some(version));
        client.clear_backlog();
        if (version as usize).is_multiple_of(every) {
            assert!(client.is_alive(), "the server died after edit {version}");
            if let Some(bytes) = client.resident_bytes() {
                memory.push(bytes);
            }
            // As it goes, so that a run stopped by a time limit still shows its figures.
            eprintln!(
                "soak: {version} edits, {:.0?}, resident {} MiB",
                started.elapsed(),
                memory.last().map_or(0, |bytes| bytes / (1024 * 1024))
            );
        }
    }
    let took = started.elapsed();
    // Load-time warnings may follow the last analysis; nothing else may.
    let last = client
        .settled_diagnostics(&uri, QUIET)
        .unwrap_or(last_published);
    eprintln!(
        "soak: {edits} edits in {took:.1?} ({:.0} edits/s), text {} -> {} bytes, {} diagnostics at the end; resident MiB every {every} edits: {:?}",
        edits as f64 / took.as_secs_f64(),
        generated_model(folders).len(),
        text.len(),
        last.len(),
        memory
            .iter()
            .map(|bytes| bytes / (1024 * 1024))
            .collect::<Vec<_>>()
    );
    // Still serving.
    let hover = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": uri}, "position": {"line": 1, "character": 10}}),
    );
    assert!(hover.get("result").is_some(), "{hover}");
    client.shutdown();

    // A fresh server on the final text, from the same path, publishes the same.
    fs::write(&path, &text).expect("final text can be written");
    let mut fresh = LspClient::start();
    fresh.initialize(dir.path(), false, Value::Null);
    let fresh_uri = fresh.open(&path, 0);
    let first = fresh.diagnostics(&fresh_uri, Some(0));
    let expected = fresh
        .settled_diagnostics(&fresh_uri, QUIET)
        .unwrap_or(first);
    fresh.shutdown();
    let (last, expected) = (comparable(last), comparable(expected));
    if last != expected {
        let path = std::env::temp_dir().join(format!("soak-{seed}-final.any"));
        let _ = fs::write(&path, &text);
        let only_published: Vec<&String> = last.iter().filter(|d| !expected.contains(d)).collect();
        let only_fresh: Vec<&String> = expected.iter().filter(|d| !last.contains(d)).collect();
        panic!(
            "stale diagnostics after {edits} edits (final text in {}): {} published, {} fresh\nonly published: {only_published:#?}\nonly fresh: {only_fresh:#?}",
            path.display(),
            last.len(),
            expected.len()
        );
    }
    memory
}

/// Resident memory must have stopped growing: the last figure is at most the largest of the
/// first half's plus 25% and 64 MiB.
///
/// Why this bound: a leak of what one edit makes (a rope, a parse, an analysis of this model,
/// each a megabyte or more) would add gigabytes over thousands of edits; what may move without a
/// leak is the allocator's high-water mark (bursts of analyses running at once each hold a
/// model) and the text's size, which the balanced edits keep within a few tens of percent.
fn assert_memory_stops_growing(memory: &[u64]) {
    if memory.len() < 4 {
        eprintln!("soak: no /proc here, memory not measured");
        return;
    }
    let half = memory.len() / 2;
    let first_half_peak = memory[..half].iter().copied().max().unwrap_or(0);
    let last = memory[memory.len() - 1];
    let bound = first_half_peak + first_half_peak / 4 + 64 * 1024 * 1024;
    assert!(
        last <= bound,
        "resident memory kept growing: {} MiB at the end, {} MiB peak in the first half",
        last / (1024 * 1024),
        first_half_peak / (1024 * 1024)
    );
}

/// At most this much resident memory after the short soak.
///
/// Why only a cap here: over 1,000 edits the allocator's high-water mark still moves with the
/// bursts of analyses running at once (a CI run saw 197 MiB in the first half and 342 MiB at
/// the end, with no leak: the 10,000-edit run levels off), so "stopped growing" needs the long
/// run. A leak of what one edit makes (a megabyte or more) would pass a gigabyte here.
const SHORT_SOAK_MEMORY_CAP: u64 = 1024 * 1024 * 1024;

#[test]
fn soak_1000_edits() {
    // 1,400 lines: a debug build takes about a minute.
    let memory = soak(120, 1_000, 100, 17);
    let peak = memory.iter().copied().max().unwrap_or(0);
    assert!(
        peak <= SHORT_SOAK_MEMORY_CAP,
        "resident memory reached {} MiB in 1,000 edits",
        peak / (1024 * 1024)
    );
}

#[test]
#[ignore = "minutes in a debug build: .ci/run runs it in release"]
fn soak_10000_edits() {
    // 3,600 lines.
    let memory = soak(300, 10_000, 1_000, 4242);
    assert_memory_stops_growing(&memory);
}
