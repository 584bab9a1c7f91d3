//! Models written into temporary folders, shared by the server tests.

use anyscript_tests::workspace_root;

/// The text of the tutorial arm (our fixture `tests/fixtures/mech/arm2d.any`).
pub fn arm_text() -> String {
    std::fs::read_to_string(workspace_root().join("tests/fixtures/mech/arm2d.any"))
        .expect("fixture")
}

/// The tutorial arm as a main file in a temporary folder, with `edit` applied.
pub fn arm_model(edit: impl Fn(String) -> String) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("Arm.main.any");
    std::fs::write(&main, edit(arm_text())).expect("model");
    (dir, main)
}
