//! The mechanics set-up from a parsed model: the input's files (see `anyscript_fuzz::Files`)
//! analysed, then for every study its kinematic system collected and counted (the Mechanical
//! System Information and the load-time warnings), as the server does after each analysis.
//! Nothing is run.
#![no_main]

use anyscript_fuzz::Files;
use engine::analysis::analyze;
use engine::mech;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let files = Files::from_bytes(data);
    anyscript_fuzz::on_big_stack(|| check(&files));
});

fn check(files: &Files) {
    let memory = files.memory();
    let analysis = analyze(&memory, &files.main_path(), &files.options());
    for (study, name) in mech::studies(&analysis) {
        if let Some(information) = mech::study_information(&analysis, study) {
            for diagnostic in mech::study_load_diagnostics(&analysis, study, &information) {
                let file = analysis.file(diagnostic.file);
                assert!(diagnostic.range.end <= file.text.len(), "{diagnostic:?}");
            }
        }
        let _ = mech::model_information(&analysis, &name);
    }
}
