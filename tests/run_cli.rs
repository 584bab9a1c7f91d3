//! `lsp-check --run`: a study run from the command line on the tutorial-arm fixture (our own
//! model with the lesson's numbers), checked against the reference values.

use anyscript_tests::{run_lsp_check, workspace_root};
use serde_json::Value;

fn fixture() -> std::path::PathBuf {
    workspace_root().join("tests/fixtures/mech/arm2d.any")
}

#[test]
fn inverse_dynamics_runs_and_writes_the_output_series() {
    let dir = tempfile::tempdir().expect("temp dir");
    let output = dir.path().join("out.json");
    let fixture = fixture();
    let run = run_lsp_check(
        dir.path(),
        [
            "--run",
            "Main.ArmStudy.InverseDynamics",
            "--format",
            "json",
            "--output",
            output.to_str().expect("utf-8 path"),
            fixture.to_str().expect("utf-8 path"),
        ],
    );
    assert_eq!(run.code, Some(0), "{}\n{}", run.stdout, run.stderr);
    let report: Value = serde_json::from_str(&run.stdout).expect("json on stdout");
    assert_eq!(report["run"]["status"], "ok");
    assert_eq!(
        report["run"]["model_information"]["constraints"]["total"],
        12
    );
    assert_eq!(report["run"]["model_information"]["dof"], 12);
    let series: Value =
        serde_json::from_str(&std::fs::read_to_string(&output).expect("output written"))
            .expect("json");
    let fm = series["Main.ArmModel.Muscles.BicepsLong.Fm"]
        .as_array()
        .expect("series");
    let first = fm.first().and_then(Value::as_f64).expect("number");
    let last = fm.last().and_then(Value::as_f64).expect("number");
    // Reference (tutorial, lesson 5): 338.2 N at t = 0 and 295.7 N at t = 1, within 0.5 %.
    assert!((first - 338.2).abs() / 338.2 < 0.005, "{first}");
    assert!((last - 295.7).abs() / 295.7 < 0.005, "{last}");
    assert_eq!(series["t"].as_array().map(Vec::len), Some(fm.len()));
}

#[test]
fn a_model_with_errors_is_not_run_and_a_bad_operation_is_a_usage_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let broken = dir.path().join("Broken.main.any");
    std::fs::write(
        &broken,
        "Main = { AnyBodyStudy S = { AnyFolder &M = .Nowhere; }; };\n",
    )
    .expect("fixture written");
    let run = run_lsp_check(
        dir.path(),
        ["--run", "Main.S.InverseDynamics", "Broken.main.any"],
    );
    assert_eq!(run.code, Some(1), "{}", run.stdout);
    assert!(run.stdout.contains("not run"), "{}", run.stdout);
    let bad = run_lsp_check(dir.path(), ["--run", "Main.S.Fly", "Broken.main.any"]);
    assert_eq!(bad.code, Some(2));
}
