//! One-sided reactions (`AnyReacForce` with `Type = NonNegative` / `NonPositive`) in the
//! inverse dynamics, on `tests/fixtures/mech/one_sided.any`: a block held by a floor that can
//! only push and an actuator that can only pull, against its weight and a growing lift. Each
//! step has one answer: the floor carries what is left of the weight, the actuator what the
//! lift exceeds it by.

use crate::common;

use anyscript_mech::{Operation, RunResult, RunStatus};
use common::first_components;

const BLOCK: &str = include_str!("../../../../tests/fixtures/mech/one_sided.any");

fn run(text: &str) -> RunResult {
    common::run("one_sided.any", text, Operation::InverseDynamics)
}

#[test]
fn the_floor_pushes_and_the_actuator_pulls() {
    let result = run(BLOCK);
    let times = result.numbers("t").expect("t");
    let floor = first_components(&result, "Main.Model.Floor.Fout");
    let pull = result.numbers("Main.Model.Pull.Fm").expect("Fm");
    for (k, &t) in times.iter().enumerate() {
        let excess = 200.0 * t - 98.1;
        let (expected_floor, expected_pull) = (excess.min(0.0).abs(), excess.max(0.0));
        assert!(
            (floor[k] - expected_floor).abs() < 1e-6 * 98.1,
            "t = {t}: floor {} vs {expected_floor}",
            floor[k]
        );
        assert!(
            (pull[k] - expected_pull).abs() < 1e-6 * 98.1,
            "t = {t}: actuator {} vs {expected_pull}",
            pull[k]
        );
    }
    // The muscles are loaded: a one-sided reaction does not make the model statically
    // determinate, so there is no MUS1 warning.
    assert!(
        result
            .messages
            .iter()
            .all(|m| !m.rendered().contains("MUS1")),
        "{:#?}",
        result.messages
    );
}

/// Turned over (a ceiling that can only pull, `NonPositive`, and an actuator that pushes),
/// the same balance with the signs reversed.
#[test]
fn a_non_positive_reaction_only_pulls() {
    let text = BLOCK
        .replace("Type = NonNegative;", "Type = NonPositive;")
        .replace(
            "Type = NonPositive;\n    };\n    AnyForce3D",
            "Type = NonNegative;\n    };\n    AnyForce3D",
        );
    let result = run(&text);
    let times = result.numbers("t").expect("t");
    let floor = first_components(&result, "Main.Model.Floor.Fout");
    let push = result.numbers("Main.Model.Pull.Fm").expect("Fm");
    for (k, &t) in times.iter().enumerate() {
        // The ceiling cannot push up: the actuator carries the weight less the lift, the
        // ceiling holds the lift's excess down.
        let excess = 200.0 * t - 98.1;
        let (expected_floor, expected_push) = (-(excess.max(0.0)), (-excess).max(0.0));
        assert!(
            (floor[k] - expected_floor).abs() < 1e-6 * 98.1,
            "t = {t}: ceiling {} vs {expected_floor}",
            floor[k]
        );
        assert!(
            (push[k] - expected_push).abs() < 1e-6 * 98.1,
            "t = {t}: actuator {} vs {expected_push}",
            push[k]
        );
    }
}

/// Without the actuator, a lift beyond the weight has nothing to hold it: the floor cannot
/// pull, so the recruitment is infeasible at the first such step.
#[test]
fn a_floor_alone_cannot_hold_a_lifted_block() {
    let text = BLOCK.replace(
        "    AnyRecruitedActuator Pull = {\n      AnyPrismaticJoint &Joint = .Slider;\n      Strength = 500;\n      Type = NonPositive;\n    };\n",
        "",
    );
    assert!(!text.contains("AnyRecruitedActuator"));
    let (_, result) = common::attempt("one_sided.any", &text, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Failed, "{:#?}", result.messages);
    // Steps t = 0 and 0.25 (lift 0 and 50 N) are held; t = 0.5 (100 N) is not.
    let floor = first_components(&result, "Main.Model.Floor.Fout");
    assert_eq!(floor.len(), 2, "{floor:?}");
    let failure = result
        .messages
        .iter()
        .find(|m| m.step().is_some())
        .expect("the failing step");
    assert_eq!(failure.time(), Some(0.5));
    assert_eq!(
        failure.rendered(),
        "ERROR: one_sided.any(34): Study.InverseDynamics: No solution found: the reactions cannot balance the loads, as the one-sided ones (NonNegative, NonPositive) may only act one way. (time step 2, t = 0.5)"
    );
}

/// A `Type` chosen by `iffun` at load time (AMMR's support actuators:
/// `Type = iffun(eqfun(.DirectionOfForce, 1), NonNegative, NonPositive);`) takes the branch its
/// condition picks. Here it picks NonNegative (not the default NonPositive) for the actuator
/// under a ceiling, so the balance is the one of the turned-over block.
#[test]
fn a_type_chosen_by_iffun_takes_the_picked_branch() {
    let text = BLOCK.replace("Type = NonNegative;", "Type = NonPositive;").replace(
        "      Strength = 500;\n      Type = NonPositive;",
        "      Strength = 500;\n      AnyVar DirectionOfForce = 1;\n      Type = iffun(eqfun(DirectionOfForce, 1), NonNegative, NonPositive);",
    );
    assert!(text.contains("iffun"));
    let result = run(&text);
    let push = result.numbers("Main.Model.Pull.Fm").expect("Fm");
    let times = result.numbers("t").expect("t");
    for (k, &t) in times.iter().enumerate() {
        let expected = (98.1 - 200.0 * t).max(0.0);
        assert!(
            (push[k] - expected).abs() < 1e-6 * 98.1,
            "t = {t}: {}",
            push[k]
        );
    }
}

/// A strength that is neither a number at load time nor an expression of the state is
/// reported once, at the member, before the positive-strength check.
#[test]
fn an_unknown_strength_is_reported_once() {
    let text = BLOCK.replace(
        "      Strength = 500;",
        "      Strength = 100 + 500*transf3D({0, 0, 0}, &Main.Model.Ground)[0];",
    );
    let (_, result) = common::attempt("one_sided.any", &text, Operation::InverseDynamics);
    let about: Vec<&str> = result
        .messages
        .iter()
        .map(|m| m.rendered())
        .filter(|m| m.contains("Main.Model.Pull"))
        .collect();
    assert_eq!(
        about,
        [
            "ERROR: one_sided.any(28): Study.InverseDynamics: Main.Model.Pull.Strength : the value must be a number known at load time",
            "ERROR: one_sided.any(28): Study.InverseDynamics: Main.Model.Pull : the strength must be positive",
        ]
    );
}
