//! The whole front end to diagnostics: the input's files (see `anyscript_fuzz::Files`)
//! preprocessed, parsed, built into a model, evaluated and checked, as `lsp-check` does; then
//! the editor's answers that read the analysis (outline, model tree, workspace symbols).
#![no_main]

use anyscript_fuzz::{Files, assert_diagnostics_in_bounds};
use engine::analysis::analyze;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let files = Files::from_bytes(data);
    anyscript_fuzz::on_big_stack(|| check(&files));
});

fn check(files: &Files) {
    let memory = files.memory();
    let analysis = analyze(&memory, &files.main_path(), &files.options());
    assert_diagnostics_in_bounds(&analysis);
    let objects = engine::enclosing::innermost_objects(
        &analysis.model,
        &analysis.unit,
        &analysis.diagnostics,
    );
    assert_eq!(objects.len(), analysis.diagnostics.len());
    let _ = engine::ide::symbols::document_symbols(&analysis, analysis.unit.main);
    let _ = engine::ide::symbols::model_tree(&analysis);
    let _ = engine::ide::symbols::workspace_symbols(&analysis, "a", 100);
}
