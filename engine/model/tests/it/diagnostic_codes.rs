//! The examples of the diagnostic code registry: each one the front end can check is loaded,
//! and must give its code, so that `docs/diagnostics.md` shows models that really trigger them.

use anyscript_model::analysis::{AnalysisOptions, analyze};
use anyscript_syntax::diagnostics::codes::{CODES, Origin};
use anyscript_syntax::source::MemoryFiles;

/// Codes whose examples the front end does not check: the expansion limit needs a unit of 40
/// million tokens and the nesting limit a model 4,000 levels deep (both are tested with such
/// models in `limits.rs`); the mechanics', the runs' and `lsp-check`'s codes come from later layers.
fn checked_here(name: &str, origin: Origin) -> bool {
    !matches!(name, "expansion-limit" | "nesting-too-deep")
        && !matches!(origin, Origin::Mechanics | Origin::Run | Origin::Checker)
}

#[test]
fn every_front_end_example_gives_its_code() {
    let mut failures = Vec::new();
    for code in CODES
        .iter()
        .filter(|code| checked_here(code.name, code.origin))
    {
        let files = if code.example.starts_with("//- ") {
            MemoryFiles::from_fixture(&code.example.replace("//- ", "//- /m/"))
        } else {
            let mut files = MemoryFiles::new();
            files.insert("/m/main.any", code.example);
            files
        };
        let analysis = analyze(&files, "/m/main.any", &AnalysisOptions::default());
        if !analysis.diagnostics.iter().any(|d| d.code == code.name) {
            let found: Vec<_> = analysis
                .diagnostics
                .iter()
                .map(|d| format!("{}: {}", d.code, d.message))
                .collect();
            failures.push(format!("{}: got {found:?}", code.name));
        }
    }
    assert!(
        failures.is_empty(),
        "examples without their code:\n{}",
        failures.join("\n")
    );
}
