//! The registry's examples of the mechanics' load-time codes give their code (the front end's
//! examples are checked in `anyscript-model`'s tests).

use engine::analysis::{AnalysisOptions, analyze};
use engine::diagnostics::codes::{CODES, Origin};
use engine::source::MemoryFiles;

#[test]
fn every_mechanics_example_gives_its_code() {
    let mut failures = Vec::new();
    for code in CODES.iter().filter(|code| code.origin == Origin::Mechanics) {
        let mut files = MemoryFiles::new();
        files.insert("/m/main.any", code.example);
        let analysis = analyze(&files, "/m/main.any", &AnalysisOptions::default());
        let found: Vec<_> = analysis
            .diagnostics
            .iter()
            .cloned()
            .chain(engine::mech::load_diagnostics(&analysis))
            .map(|d| (d.code, d.message))
            .collect();
        if !found.iter().any(|(found, _)| *found == code.name) {
            failures.push(format!("{}: got {found:?}", code.name));
        }
    }
    assert!(
        failures.is_empty(),
        "examples without their code:\n{}",
        failures.join("\n")
    );
}
