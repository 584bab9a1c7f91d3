//! Helpers shared by the mechanics test binaries: a model text analysed from memory and one
//! operation of its study run.

use std::sync::atomic::AtomicBool;

use anyscript_mech::{self as mech, Operation, RunResult, RunStatus};
use anyscript_model::analysis::{Analysis, AnalysisOptions, analyze};
use anyscript_syntax::source::MemoryFiles;

/// Analyses `text` as the file `/m/<file>` and runs `operation` of `Main.Study`, whatever
/// comes of it.
pub fn attempt(file: &str, text: &str, operation: Operation) -> (Analysis, RunResult) {
    let path = format!("/m/{file}");
    let mut files = MemoryFiles::new();
    files.insert(&path, text);
    let analysis = analyze(&files, &path, &AnalysisOptions::default());
    let cancel = AtomicBool::new(false);
    let result = mech::run(&analysis, "Main.Study", operation, &cancel, &mut |_, _| {});
    (analysis, result)
}

/// [`attempt`], which must load without errors and run to its end.
pub fn run(file: &str, text: &str, operation: Operation) -> RunResult {
    let (analysis, result) = attempt(file, text, operation);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    result
}

/// The first component of series `name` at every step.
pub fn first_components(result: &RunResult, name: &str) -> Vec<f64> {
    result.series[name]
        .iter()
        .map(|v| {
            v.as_array()
                .and_then(|a| a.first())
                .and_then(|x| x.as_f64())
                .expect("a number")
        })
        .collect()
}
