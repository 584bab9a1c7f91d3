//! Headless Neovim as a second real client of `anyscript-lsp` (the first is the stdio harness):
//! diagnostics, definition, completion, hover and code lenses as Neovim's own LSP client sees
//! them.
//!
//! Needs `nvim` (Debian's `neovim`, which `.ci/run` installs). Without it the test says so and
//! does nothing else; CI has it, so there the test always runs.

use std::collections::HashMap;
use std::process::Command;

use anyscript_tests::lsp::server_binary;
use anyscript_tests::workspace_root;

const MODEL: &str = "// An arm with one mistake, for the Neovim end-to-end test.
Main = {
  AnyFolder ArmModel = {
    AnyFixedRefFrame GlobalRef = {
      AnyRefNode Shoulder = { sRel = {0, 0, 0}; };
    };
    AnyFolder Segs = {
      AnySeg UpperArm = {
        Mass = 2; Jii = {0.001, 0.01, 0.01};
        AnyRefNode ShoulderNode = { sRel = {-0.2, 0, 0}; };
        AnyRefNode ElbowNode = { sRel = {0.2, 0, 0}; };
      };
      AnySeg ForeArm = {
        Mass = 1; Jii = {0.001, 0.01, 0.01};
        AnyRefNode ElbowNode = { sRel = {-0.2, 0, 0}; };
      };
    };
    AnyFolder Jnts = {
      AnyRevoluteJoint Elbow = {
        Axis = z;
        AnyRefNode &UpperArmNode = ..Segs.UpperArm.ElbowNode;
        AnyRefNode &ForeArmNode = ..Segs.ForeArm.ElbowNod;
      };
    };
  };
  AnyBodyStudy Study = {
    AnyFolder &Model = .ArmModel;
  };
};
";

#[test]
fn neovim_sees_diagnostics_definition_completion_hover_and_lenses() {
    if Command::new("nvim").arg("--version").output().is_err() {
        eprintln!("nvim is not installed: the Neovim end-to-end test is skipped (CI installs it)");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let model = dir.path().join("Arm.main.any");
    std::fs::write(&model, MODEL).expect("model written");
    let results = dir.path().join("results.txt");
    let script = workspace_root().join("tests/nvim/e2e.lua");
    let output = Command::new("nvim")
        .args(["--headless", "-u", "NONE", "-i", "NONE", "-n"])
        .arg("-c")
        .arg(format!("luafile {}", script.display()))
        .env("ANYSCRIPT_LSP", server_binary())
        .env("ROOT", dir.path())
        .env("MODEL_FILE", &model)
        .env("RESULT_FILE", &results)
        .env("XDG_STATE_HOME", dir.path().join("state"))
        .env("XDG_DATA_HOME", dir.path().join("data"))
        .env("XDG_CACHE_HOME", dir.path().join("cache"))
        .output()
        .expect("nvim runs");
    let text = std::fs::read_to_string(&results).unwrap_or_default();
    let values: HashMap<&str, &str> = text
        .lines()
        .filter_map(|line| line.split_once('='))
        .collect();
    let context = format!(
        "results:\n{text}\nnvim stderr:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(values.get("done"), Some(&"true"), "{context}");
    assert_eq!(values.get("diagnostics_count"), Some(&"1"), "{context}");
    assert_eq!(values.get("diagnostic_line"), Some(&"21"), "{context}");
    assert_eq!(values.get("definition_line"), Some(&"10"), "{context}");
    let completion = values.get("completion").copied().unwrap_or_default();
    assert!(
        completion.contains("ForeArm") && completion.contains("UpperArm"),
        "{context}"
    );
    assert_eq!(values.get("hover"), Some(&"true"), "{context}");
    let lenses = values.get("code_lenses").copied().unwrap_or_default();
    assert!(
        lenses.starts_with("12 DOF") && lenses.contains("▶ InverseDynamics"),
        "{context}"
    );
}
