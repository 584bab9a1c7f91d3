//! Helpers shared by the mechanics tests: a model text analysed from memory, one operation of
//! one of its studies run, the series of a run read as numbers, and the tolerances the
//! comparisons allow.

use std::sync::atomic::AtomicBool;

use anyscript_mech::{self as mech, Calibration, Operation, RunResult, RunStatus};
use anyscript_model::analysis::{Analysis, AnalysisOptions, analyze};
use anyscript_syntax::source::MemoryFiles;
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde_json::Value;

/// The eight muscles of the tutorial arm, named alike in our fixture `arm2d.any` and in the
/// lesson's files.
pub const ARM_MUSCLES: [&str; 8] = [
    "Brachialis",
    "DeltodeusA",
    "DeltodeusB",
    "Brachioradialis",
    "BicepsShort",
    "TricepsShort",
    "BicepsLong",
    "TricepsLong",
];

/// `text` analysed as the file `/m/<file>`, whatever its diagnostics.
pub fn analyse(file: &str, text: &str) -> Analysis {
    let path = format!("/m/{file}");
    let mut files = MemoryFiles::new();
    files.insert(&path, text);
    analyze(&files, &path, &AnalysisOptions::default())
}

/// [`analyse`], which must load without errors.
pub fn loaded(file: &str, text: &str) -> Analysis {
    let analysis = analyse(file, text);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    analysis
}

/// Runs `operation` of `study` in `analysis`, never cancelled, whatever comes of it.
pub fn run_analysis(analysis: &Analysis, study: &str, operation: Operation) -> RunResult {
    let cancel = AtomicBool::new(false);
    mech::run(analysis, study, operation, &cancel, &mut |_, _| {})
}

/// Runs `operation` of `study` in `analysis` with the results of `calibration`, never
/// cancelled, whatever comes of it.
pub fn run_calibrated(
    analysis: &Analysis,
    study: &str,
    operation: Operation,
    calibration: &Calibration,
) -> RunResult {
    let cancel = AtomicBool::new(false);
    mech::run_calibrated(
        analysis,
        study,
        operation,
        calibration,
        &cancel,
        &mut |_, _| {},
    )
}

/// `result`, which must have run to its end.
pub fn ok(result: RunResult) -> RunResult {
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    result
}

/// Analyses `text` as the file `/m/<file>` and runs `operation` of `Main.Study`, whatever
/// comes of it.
pub fn attempt(file: &str, text: &str, operation: Operation) -> (Analysis, RunResult) {
    let analysis = analyse(file, text);
    let result = run_analysis(&analysis, "Main.Study", operation);
    (analysis, result)
}

/// Runs `operation` of `study` in `text` (the file `/m/<file>`), which must load without
/// errors; the run may fail, its caller looks at how.
pub fn try_study(file: &str, text: &str, study: &str, operation: Operation) -> RunResult {
    run_analysis(&loaded(file, text), study, operation)
}

/// [`try_study`], which must run to its end.
pub fn run_study(file: &str, text: &str, study: &str, operation: Operation) -> RunResult {
    ok(try_study(file, text, study, operation))
}

/// [`run_study`] of `Main.Study`.
pub fn run(file: &str, text: &str, operation: Operation) -> RunResult {
    run_study(file, text, "Main.Study", operation)
}

/// The messages of a run as AnyBody prints them.
pub fn rendered(result: &RunResult) -> Vec<String> {
    result
        .messages
        .iter()
        .map(|m| m.rendered().to_owned())
        .collect()
}

/// The numbers of series `name` at every step.
pub fn series(result: &RunResult, name: &str) -> Vec<f64> {
    result
        .numbers(name)
        .unwrap_or_else(|| panic!("no numeric series {name}"))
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

/// `ys` linearly interpolated where the rising `xs` first reach `x`.
pub fn interpolated(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let k = xs
        .iter()
        .position(|&p| p >= x)
        .unwrap_or_else(|| panic!("reaches {x}"));
    let w = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
    ys[k - 1] + w * (ys[k] - ys[k - 1])
}

/// The numbers of a vector value.
pub fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .expect("an array")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect()
}

/// The vector series `name` at `step`.
pub fn vector(result: &RunResult, name: &str, step: usize) -> Vec<f64> {
    let series = result
        .series
        .get(name)
        .unwrap_or_else(|| panic!("no series {name}"));
    numbers(&series[step])
}

/// The three-vector series `name` at `step`.
pub fn vector3(result: &RunResult, name: &str, step: usize) -> Vector3<f64> {
    Vector3::from_iterator(vector(result, name, step))
}

/// The 3×3 matrix series `name` (a list of rows) at `step`.
pub fn matrix(result: &RunResult, name: &str, step: usize) -> Matrix3<f64> {
    let rows: Vec<f64> = result.series[name][step]
        .as_array()
        .expect("rows")
        .iter()
        .flat_map(numbers)
        .collect();
    Matrix3::from_row_slice(&rows)
}

/// The rotation by `angle` about the coordinate axis `axis` (0, 1, 2 for x, y, z).
pub fn rot(axis: usize, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::ith_axis(axis), angle).into_inner()
}

/// Within `relative` of `expected`, scaled by its size but never by less than 1 (so an
/// absolute tolerance near 0).
pub fn close(actual: f64, expected: f64, relative: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= relative * expected.abs().max(1.0),
        "{what}: {actual} vs {expected}"
    );
}

/// Within `tolerance` of `expected`.
pub fn within(actual: f64, expected: f64, tolerance: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tolerance,
        "{what}: {actual} vs {expected}"
    );
}

/// Within 0.5 % of the reference, or within `floor` of it where that is more (values printed
/// with few digits near 0).
pub fn near(actual: f64, reference: f64, floor: f64, what: &str) {
    let tolerance = (0.005 * reference.abs()).max(floor);
    assert!(
        (actual - reference).abs() <= tolerance,
        "{what}: {actual} vs reference {reference}"
    );
}
