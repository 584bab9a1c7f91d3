//! The real-world gate of the grammar: every file of the AnyBody model repository and tutorials
//! parses without an ERROR or MISSING node, except the files marked `//expect_errors` (invalid on
//! purpose) and those listed in `tree-sitter-anyscript/KNOWN-UNPARSABLE.md`.
//!
//! The corpus is licensed and not part of this repository: set `ANYSCRIPT_CORPUS` to the folder
//! that holds `AnyBody+ammr` and `AnyBody+tutorials`. Without it the test says so and passes.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyscript_tests::{run_lsp_check, workspace_root};
use serde_json::Value;

const TREES: [&str; 2] = ["AnyBody+ammr", "AnyBody+tutorials"];

#[test]
fn corpus_parses_without_unexpected_errors() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS").map(PathBuf::from) else {
        println!("ANYSCRIPT_CORPUS is not set: corpus syntax test skipped");
        return;
    };
    let trees: Vec<PathBuf> = TREES.iter().map(|tree| corpus.join(tree)).collect();
    for tree in &trees {
        assert!(
            tree.is_dir(),
            "ANYSCRIPT_CORPUS={} has no {} folder",
            corpus.display(),
            tree.display()
        );
    }

    let root = workspace_root();
    let known = root
        .join("tree-sitter-anyscript")
        .join("KNOWN-UNPARSABLE.md");
    let mut args: Vec<std::ffi::OsString> =
        vec!["--syntax-only".into(), "--format".into(), "json".into()];
    if known.is_file() {
        args.push("--known-unparsable".into());
        args.push(known.clone().into());
    } else {
        println!(
            "{} does not exist: no file is known to be unparsable",
            known.display()
        );
    }
    args.extend(trees.iter().map(|tree| tree.clone().into_os_string()));

    let run = run_lsp_check(&root, &args);
    assert!(
        matches!(run.code, Some(0 | 1)),
        "lsp-check failed to run: {run:?}"
    );
    let output: Value = serde_json::from_str(&run.stdout)
        .unwrap_or_else(|error| panic!("lsp-check printed no JSON ({error}): {run:?}"));

    // The first error of each failing file, in path order.
    let mut failing: BTreeMap<String, (u64, u64, String, usize)> = BTreeMap::new();
    for diagnostic in output["diagnostics"].as_array().into_iter().flatten() {
        let file = diagnostic["file"].as_str().unwrap_or("?").to_owned();
        let entry = failing.entry(file).or_insert_with(|| {
            (
                diagnostic["line"].as_u64().unwrap_or(0),
                diagnostic["column"].as_u64().unwrap_or(0),
                diagnostic["message"].as_str().unwrap_or("").to_owned(),
                0,
            )
        });
        entry.3 += 1;
    }
    let files = output["summary"]["files"].as_u64().unwrap_or(0);
    println!(
        "corpus: {files} files parsed, {} with unexpected syntax errors",
        failing.len()
    );
    assert!(files > 0, "no corpus file was parsed: {run:?}");

    let prefix = corpus.to_string_lossy().into_owned();
    let list: Vec<String> = failing
        .iter()
        .map(|(file, (line, column, message, count))| {
            let shown = file
                .strip_prefix(&prefix)
                .unwrap_or(file)
                .trim_start_matches(['/', '\\']);
            format!("- `{shown}` {line}:{column} {message} ({count} errors)")
        })
        .collect();
    assert!(
        failing.is_empty(),
        "{} corpus files have unexpected syntax errors:\n{}",
        failing.len(),
        list.join("\n")
    );
}
