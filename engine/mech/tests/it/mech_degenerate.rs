//! Degenerate input never panics: each case is a clear message at the line of the object that
//! must change (or a sound result where the mechanics allow one). The model is the hinged bar
//! of `tests/fixtures/mech/hinged_bar.any`, edited in memory line for line, so the line
//! numbers stay those of the fixture.

use anyscript_mech::{Operation, RunResult, RunStatus};

use crate::common;

const BAR: &str = include_str!("../../../../tests/fixtures/mech/hinged_bar.any");

/// Runs `operation` of the bar `text`, which must load without errors, whatever comes of it.
fn run(text: &str, operation: Operation) -> RunResult {
    common::try_study("hinged_bar.any", text, "Main.Study", operation)
}

fn edit(from: &str, to: &str) -> String {
    assert!(BAR.contains(from), "{from}");
    BAR.replace(from, to)
}

/// The one error of a failed run.
fn failure(result: &RunResult) -> String {
    assert_eq!(result.status, RunStatus::Failed, "{:#?}", result.messages);
    let errors: Vec<&str> = result
        .messages
        .iter()
        .filter(|m| m.rendered().starts_with("ERROR"))
        .map(|m| m.rendered())
        .collect();
    assert_eq!(errors.len(), 1, "{errors:#?}");
    errors[0].to_owned()
}

/// A massless bar with no load: nothing to carry, the muscle rests.
#[test]
fn zero_mass_needs_no_force() {
    let text = edit(
        "      Mass = 1;\n      Jii = {0.003, 0.03, 0.03};",
        "      Mass = 0;\n      Jii = {0, 0, 0};",
    );
    let result = run(&text, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let fm = result.numbers("Main.Model.Lifter.Fm").expect("Fm");
    assert!(fm.iter().all(|f| f.abs() < 1e-9), "{fm:?}");
}

/// A muscle whose insertion is its origin has no direction.
#[test]
fn a_zero_length_muscle_is_reported_at_the_muscle() {
    let text = edit(
        "      AnyRefFrame &To = .Bar.MuscleInsertion;",
        "      AnyRefFrame &To = .Ground.MuscleOrigin;",
    );
    let message = failure(&run(&text, Operation::Kinematics));
    assert_eq!(
        message,
        "ERROR: hinged_bar.any(30): Study.Kinematics: Main.Model.Lifter : two consecutive points of the path coincide (time step 0, t = 0)"
    );
}

/// Six equations for six coordinates, but the driver repeats what the hinge already fixes
/// (the z of the hinge point): the Jacobian is singular, and the message says which
/// constraints are dependent.
#[test]
fn a_singular_jacobian_names_the_dependent_constraints() {
    let text = edit(
        "      AnyRevoluteJoint &Joint = .Hinge;\n      DriverPos = {-10*pi/180};\n      DriverVel = {40*pi/180};",
        "      AnyKinLinear Point = { AnyRefFrame &A = ..Ground; AnyRefFrame &B = ..Bar.Hinge; };\n      MeasureOrganizer = {2}; DriverPos = {0};\n      DriverVel = {0};",
    );
    let message = failure(&run(&text, Operation::Kinematics));
    assert!(
        message.starts_with("ERROR: hinged_bar.any(23): Study.Kinematics: Model is kinematically indeterminate : Position analysis failed : 6 independent constraints and 7 unknowns (dependent constraints in Main.Model.Lift)"),
        "{message}"
    );
}

/// A muscle without strength, and too few time points: model errors at their objects.
#[test]
fn impossible_settings_are_reported_at_their_objects() {
    let text = edit(
        "    AnyMuscleModel Constant = { F0 = 100; };",
        "    AnyMuscleModel Constant = { F0 = 0; };",
    );
    let message = failure(&run(&text, Operation::InverseDynamics));
    assert_eq!(
        message,
        "ERROR: hinged_bar.any(30): Study.InverseDynamics: Main.Model.Lifter : the strength must be positive"
    );
    let text = edit("    nStep = 11;", "    nStep = 0;");
    let message = failure(&run(&text, Operation::Kinematics));
    assert_eq!(
        message,
        "ERROR: hinged_bar.any(37): Study.Kinematics: Main.Study.nStep : must be a whole number of at least 1"
    );
}

/// A bar driven to where its muscle passes through the hinge can only be held with an
/// infinite force: the recruitment fails with a message, not a panic.
#[test]
fn a_muscle_without_moment_arm_fails_cleanly() {
    let text = edit(
        "      AnyRefNode MuscleOrigin = { sRel = {0, 0.1, 0}; };",
        "      AnyRefNode MuscleOrigin = { sRel = {-0.2, 0, 0}; };",
    )
    .replace(
        "      AnyRefNode MuscleInsertion = { sRel = {0, 0.1, 0}; };",
        "      AnyRefNode MuscleInsertion = { sRel = {0, 0, 0}; };",
    );
    let result = run(
        &text
            .replace("DriverPos = {-10*pi/180};", "DriverPos = {0};")
            .replace("DriverVel = {40*pi/180};", "DriverVel = {0};"),
        Operation::InverseDynamics,
    );
    assert_eq!(result.status, RunStatus::Failed);
    assert!(
        result.messages.iter().any(|m| m
            .rendered()
            .starts_with("ERROR(OBJ.MCH.MUS4): hinged_bar.any(37): Study.InverseDynamics:")),
        "{:#?}",
        result.messages
    );
}

/// A study that reaches no segment has nothing to solve: its steps run, nothing panics.
#[test]
fn a_study_without_segments_runs_empty() {
    let text = "Main = {\n  AnyFolder Empty = {};\n  AnyBodyStudy Study = {\n    AnyFolder &Model = .Empty;\n    nStep = 3;\n  };\n};\n";
    let result = run(text, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    assert_eq!(result.steps, 3);
    assert_eq!(
        result
            .messages
            .iter()
            .map(|m| m.rendered())
            .collect::<Vec<_>>(),
        [
            "NOTICE(OBJ1): hinged_bar.any(3): Study.InverseDynamics: No muscles or other recruited actuators in the model."
        ]
    );
}

/// Force-dependent kinematics on a row nothing pulls along (the planar bar's z translation):
/// the row stays where it is and the run is sound; not asked for, the row is kinematic like
/// the others.
#[test]
fn a_force_dependent_row_with_nothing_to_balance_stays_put() {
    let text = edit(
        "      Axis = z;\n      AnyRefFrame &OnGround = .Ground;",
        "      Axis = z; Constraints.CType = {Hard, Hard, ForceDep, Hard, Hard};\n      AnyRefFrame &OnGround = .Ground;",
    );
    let result = run(&text, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let asked = text.replace(
        "    Gravity = {0, -9.81, 0};",
        "    Gravity = {0, -9.81, 0}; InverseDynamics.ForceDepKinOnOff = On;",
    );
    let result = run(&asked, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    for step in &result.series["Main.Model.Hinge.Linear.Pos"] {
        assert!(step[2].as_f64().expect("z").abs() < 1e-12, "{step}");
    }
}

/// A measure built from itself, directly or through another, is reported at the measure
/// instead of recursing until the stack is gone.
#[test]
fn a_measure_built_from_itself_is_reported_at_the_measure() {
    let direct = edit(
        "    AnyKinEqSimpleDriver Lift = {\n      AnyRevoluteJoint &Joint = .Hinge;",
        "    AnyKinMeasureOrg Loop = { AnyKinMeasure &Itself = .Loop; MeasureOrganizer = {0}; };\n    \
         AnyKinEqSimpleDriver Lift = {\n      AnyKinMeasure &Joint = .Loop;",
    );
    let message = failure(&run(&direct, Operation::Kinematics));
    assert!(
        message.contains("Main.Model.Loop : the measure is built from itself"),
        "{message}"
    );
    let through_another = edit(
        "    AnyKinEqSimpleDriver Lift = {\n      AnyRevoluteJoint &Joint = .Hinge;",
        "    AnyKinMeasureOrg A = { AnyKinMeasure &m = .B; MeasureOrganizer = {0}; };\n    \
         AnyKinMeasureOrg B = { AnyKinMeasure &m = .A; MeasureOrganizer = {0}; };\n    \
         AnyKinEqSimpleDriver Lift = {\n      AnyKinMeasure &Joint = .A;",
    );
    let message = failure(&run(&through_another, Operation::Kinematics));
    assert!(
        message.contains("the measure is built from itself"),
        "{message}"
    );
}
