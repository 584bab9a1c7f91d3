//! Parameter and optimisation studies on a model written for these tests
//! (`tests/fixtures/mech/design.any`): an arm held still by one joint muscle, where every
//! design's activity is the static moment over the strength, so that the grid's measures and
//! the optimum are known in closed form. The mistakes a user makes in a design study are
//! reported at the objects at fault.

use std::sync::atomic::AtomicBool;

use anyscript_mech::{self as mech, Operation, RunResult, RunStatus};
use anyscript_model::analysis::Analysis;
use anyscript_syntax::diagnostics::Severity;

use crate::common;

const MODEL: &str = include_str!("../../../../tests/fixtures/mech/design.any");

const G: f64 = 9.81;

/// `text` as the file `design.any`, analysed; it must load without errors.
fn analysis_of(text: &str) -> Analysis {
    common::loaded("design.any", text)
}

/// Runs `operation` of `study` in `text`, which must load without errors, whatever comes of it.
fn run(text: &str, study: &str, operation: Operation) -> RunResult {
    common::try_study("design.any", text, study, operation)
}

/// The muscle's activity with the load `f1` (the weight's y component) at `reach`.
fn activity(reach: f64, f1: f64) -> f64 {
    (2.0 * G * 0.3 - f1 * reach) / 200.0
}

/// Within 1e-6 of `expected`, relative to its size.
fn close(actual: f64, expected: f64, what: &str) {
    common::close(actual, expected, 1e-6, what);
}

#[test]
fn a_parameter_study_measures_every_design_of_its_grid() {
    let result = run(MODEL, "Main.Grid", Operation::ParameterStudy);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    assert_eq!(result.steps, 6);
    let reach = result.numbers("Main.Grid.Reach.Val").expect("Reach");
    let load = result.numbers("Main.Grid.Load.Val").expect("Load");
    assert_eq!(reach, [0.2, 0.2, 0.2, 0.6, 0.6, 0.6]);
    assert_eq!(load, [-100.0, -50.0, 0.0, -100.0, -50.0, 0.0]);
    let peak = result.numbers("Main.Grid.Peak.Val").expect("Peak");
    let effort = result.numbers("Main.Grid.Effort.Val").expect("Effort");
    let torque = result.numbers("Main.Grid.Torque.Val").expect("Torque");
    for k in 0..6 {
        let a = activity(reach[k], load[k]);
        close(peak[k], a, "Peak");
        // Constant over the two seconds of the study.
        close(effort[k], 2.0 * a, "Effort");
        close(torque[k], 200.0 * a, "Torque");
    }
    assert_eq!(
        result.numbers("t").expect("t"),
        [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    );
}

#[test]
fn the_model_as_written_is_untouched_by_a_design_study() {
    let result = run(MODEL, "Main.Study", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let act = result.numbers("Main.Study.Act").expect("Act");
    assert_eq!(act.len(), 5);
    for a in act {
        close(a, activity(0.4, -50.0), "Act");
    }
}

#[test]
fn an_optimisation_finds_the_constrained_optimum() {
    let result = run(MODEL, "Main.Farthest", Operation::Optimization);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let expected = (0.5 * 200.0 - 2.0 * G * 0.3) / 50.0;
    let reach = result.numbers("Main.Farthest.Reach.Val").expect("Reach");
    let strong = result.numbers("Main.Farthest.Strong.Val").expect("Strong");
    assert_eq!(reach[0], 0.4, "the path starts at the model's value");
    let last = *reach.last().expect("iterates");
    assert!((last - expected).abs() < 1e-4, "{last} vs {expected}");
    assert!(strong.last().expect("iterates").abs() < 1e-5);
    let far = result.numbers("Main.Farthest.Far.Val").expect("Far");
    assert!((far.last().expect("iterates") + last).abs() < 1e-12);
    let notice = result
        .messages
        .iter()
        .find(|m| m.severity == Severity::Info)
        .expect("a closing notice");
    assert!(
        notice.rendered().starts_with(
            "NOTICE: design.any(81): Farthest.Optimization: Optimization converged after"
        ),
        "{}",
        notice.rendered()
    );
}

/// `(text, study, operation)` with one mistake, and what the run must say.
fn mistake(replace: (&str, &str), study: &str, operation: Operation) -> RunResult {
    assert!(MODEL.contains(replace.0), "{}", replace.0);
    let text = MODEL.replacen(replace.0, replace.1, 1);
    let result = run(&text, study, operation);
    assert_eq!(result.status, RunStatus::Failed, "{:#?}", result.messages);
    result
}

fn first_error(result: &RunResult) -> &str {
    result
        .messages
        .iter()
        .find(|m| m.severity == Severity::Error)
        .expect("an error")
        .rendered()
}

#[test]
fn design_study_mistakes_are_reported_at_their_objects() {
    let cases = [
        (
            ("Val = Main.Weight.F[1];", "Val = 2*Main.Reach;"),
            "Main.Grid",
            Operation::ParameterStudy,
            "ERROR: design.any(69): Grid.ParameterStudy: Main.Grid.Load.Val : must name a value the model assigns",
        ),
        (
            ("Min = -100;", "Min = 10;"),
            "Main.Grid",
            Operation::ParameterStudy,
            "ERROR: design.any(69): Grid.ParameterStudy: Main.Grid.Load : Min (10) is larger than Max (0)",
        ),
        (
            ("nStep = {2, 3};", "nStep = {2};"),
            "Main.Grid",
            Operation::ParameterStudy,
            "ERROR: design.any(63): Grid.ParameterStudy: nStep must give one whole number of values",
        ),
        (
            ("Type = ObjectiveFun;", ""),
            "Main.Farthest",
            Operation::Optimization,
            "ERROR: design.any(81): Farthest.Optimization: no AnyDesMeasure with Type = ObjectiveFun",
        ),
        (
            ("Type = GreaterThanZero;", "Type = EqualToZero;"),
            "Main.Farthest",
            Operation::Optimization,
            "ERROR: design.any(95): Farthest.Optimization: Main.Farthest.Strong.Type : EqualToZero constraints are not handled",
        ),
        (
            ("nStep = {2, 3};", "nStep = {100000, 100000};"),
            "Main.Grid",
            Operation::ParameterStudy,
            "ERROR: design.any(63): Grid.ParameterStudy: nStep asks for more than 1000000 designs",
        ),
        (
            ("AnyParamStudy Grid", "AnyOptStudy Grid"),
            "Main.Grid",
            Operation::ParameterStudy,
            "ERROR: design.any(59): Grid.ParameterStudy: ParameterStudy is not an operation of AnyOptStudy",
        ),
    ];
    for (replace, study, operation, expected) in cases {
        let result = mistake(replace, study, operation);
        let error = first_error(&result);
        assert!(error.starts_with(expected), "{error}\nexpected: {expected}");
    }
    // A design variable past the end of its vector is already a load-time error, at the line
    // of `Val`, so the study is not run.
    let past_the_end = MODEL.replacen("Val = Main.Weight.F[1];", "Val = Main.Weight.F[3];", 1);
    let analysis = common::analyse("design.any", &past_the_end);
    let codes: Vec<&str> = analysis
        .diagnostics
        .iter()
        .map(|diagnostic| diagnostic.code)
        .collect();
    assert_eq!(codes, ["index-out-of-range"], "{:#?}", analysis.diagnostics);
}

/// A measure that reads an output the analysis does not give is a warning of its design
/// (null in its series); the study goes on with the next design.
#[test]
fn a_measure_without_a_value_is_null_and_said_once() {
    let text = MODEL.replacen(
        "AnyDesMeasure Torque = { Val = mean(..Study.Force()); };",
        "AnyDesMeasure Torque = { Val = mean(..Study.Nothing); };",
        1,
    );
    let result = run(&text, "Main.Grid", Operation::ParameterStudy);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    assert!(
        result.series["Main.Grid.Torque.Val"]
            .iter()
            .all(|v| v.is_null())
    );
    let warnings: Vec<&str> = result
        .messages
        .iter()
        .filter(|m| m.severity == Severity::Warning)
        .map(|m| m.message.as_str())
        .collect();
    assert_eq!(
        warnings,
        [
            "Main.Grid.Torque.Val has no value after the analysis: it reads something the analysis does not compute"
        ]
    );
    assert_eq!(
        result.numbers("Main.Grid.Peak.Val").map(|p| p.len()),
        Some(6)
    );
}

#[test]
fn a_cancelled_design_study_stops() {
    let analysis = analysis_of(MODEL);
    let cancel = AtomicBool::new(false);
    let mut calls = 0;
    let result = mech::run(
        &analysis,
        "Main.Grid",
        Operation::ParameterStudy,
        &cancel,
        &mut |done, total| {
            calls += 1;
            assert_eq!(total, 6);
            if done == 2 {
                cancel.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        },
    );
    assert_eq!(result.status, RunStatus::Cancelled);
    assert_eq!(result.steps, 2);
    assert_eq!(calls, 2);
}

/// A parameter study reports what the analyses of its designs say, each text once: here the
/// one design of the grid that overloads the weakened muscle.
#[test]
fn a_parameter_study_reports_its_designs_messages_once() {
    let weak = MODEL.replacen(
        "AnyMuscleModel Model = { F0 = 200; };",
        "AnyMuscleModel Model = { F0 = 60; };",
        1,
    );
    assert_ne!(weak, MODEL);
    let result = run(&weak, "Main.Grid", Operation::ParameterStudy);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let overloads = result
        .messages
        .iter()
        .filter(|m| m.anybody_code() == Some("OBJ.MCH.MUS3"))
        .count();
    assert_eq!(overloads, 1, "{:#?}", result.messages);
    // Only (Reach 0.6, Load -100) asks more than the strength: (5.886 + 60) / 60 > 1.
    let peak = result.numbers("Main.Grid.Peak.Val").expect("Peak");
    assert_eq!(
        peak.iter().filter(|&&a| a > 1.0 - 1e-9).count(),
        1,
        "{peak:?}"
    );
}
