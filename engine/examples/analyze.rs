//! Analyses main files from disk and prints a summary of the diagnostics by code, then the errors.
//! A developer's tool: `cargo run --release -p engine --example analyze -- MAIN.any...`
//! (`ANYBODY_INSTALLDIR` sets the path macro of the same name; `VERBOSE` prints warnings too.)

mod common;

use std::collections::BTreeMap;
use std::time::Instant;

use common::Disk;
use engine::analysis::{AnalysisOptions, analyze};
use engine::diagnostics::Severity;
use engine::source::normalize_path;

fn main() {
    let verbose = std::env::var("VERBOSE").is_ok();
    let limit: usize = std::env::var("LIMIT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15);
    let mut totals: BTreeMap<&'static str, usize> = BTreeMap::new();
    for arg in std::env::args().skip(1) {
        let path = std::fs::canonicalize(&arg)
            .map(|p| p.display().to_string())
            .unwrap_or(arg.clone());
        let path = normalize_path(&path);
        let mut options = AnalysisOptions::default();
        if let Ok(dir) = std::env::var("ANYBODY_INSTALLDIR") {
            options
                .preprocess
                .paths
                .push(("ANYBODY_PATH_INSTALLDIR".into(), dir));
        }
        let start = Instant::now();
        let analysis = analyze(&Disk, &path, &options);
        let elapsed = start.elapsed();
        println!(
            "{}: {} objects, {} errors, {} warnings, {:.0} ms",
            arg,
            analysis.model.objects().len(),
            analysis.error_count(),
            analysis.warning_count(),
            elapsed.as_secs_f64() * 1e3
        );
        let mut shown = 0;
        for d in &analysis.diagnostics {
            *totals.entry(d.code).or_default() += 1;
            if d.severity != Severity::Error && !verbose {
                continue;
            }
            if shown >= limit {
                continue;
            }
            shown += 1;
            let file = analysis.file(d.file);
            let lc = file.lines.line_col(d.range.start);
            let line_text = file
                .lines
                .line_range(&file.text, lc.line)
                .map(|r| file.text[r].trim().to_owned())
                .unwrap_or_default();
            println!(
                "  {}:{}:{}: {} {}: {}   | {}",
                file.path,
                lc.line,
                lc.column,
                d.severity.as_str(),
                d.code,
                d.message,
                line_text.chars().take(100).collect::<String>()
            );
        }
    }
    println!("totals: {totals:?}");
}
