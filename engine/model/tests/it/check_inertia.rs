//! A segment that takes its inertia from inertia objects needs no Mass and Jii of its own.

use anyscript_model::analysis::{AnalysisOptions, analyze};
use anyscript_syntax::source::MemoryFiles;

fn codes(text: &str) -> Vec<&'static str> {
    let files = MemoryFiles::from_fixture(&format!("//- /m/main.any\n{text}"));
    let analysis = analyze(&files, "/m/main.any", &AnalysisOptions::default());
    analysis.diagnostics.iter().map(|d| d.code).collect()
}

#[test]
fn inertia_objects_replace_mass_and_jii() {
    assert!(codes("Main = { AnySeg S = { UseInertiaObjects = On; }; };").is_empty());
    assert_eq!(
        codes("Main = { AnySeg S = { UseInertiaObjects = Off; }; };"),
        ["obligatory-member-missing", "obligatory-member-missing"]
    );
}
