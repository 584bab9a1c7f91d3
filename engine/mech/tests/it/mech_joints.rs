//! `AnyTransSphericalJoint` on `tests/fixtures/mech/trans_spherical.any` (docs/mechanics.md §1.3: 2
//! constraints, 4 coordinates). The slide and the orientation must follow the drivers in
//! closed form, and the driver's reactions must deliver exactly the power the body takes up:
//! the joint's own reactions, perpendicular to the rail, do no work.

use anyscript_mech::{self as mech, Operation, RunResult, RunStatus};
use anyscript_model::analysis::Analysis;
use nalgebra::{Matrix3, Vector3};

use crate::common::{self, matrix, numbers, rot, vector3, within};

const MODEL: &str = include_str!("../../../../tests/fixtures/mech/trans_spherical.any");
const POS: [f64; 4] = [0.1, 0.2, -0.3, 0.4];
const VEL: [f64; 4] = [0.5, 0.9, 0.5, -0.7];

fn analyse(text: &str) -> Analysis {
    common::analyse("trans_spherical.any", text)
}

/// Runs `operation` of `text`, which must load without errors, whatever comes of it.
fn run(text: &str, operation: Operation) -> RunResult {
    common::try_study("trans_spherical.any", text, "Main.Study", operation)
}

#[test]
fn the_joint_counts_two_constraints_and_four_coordinates() {
    let analysis = analyse(MODEL);
    let info = mech::model_information(&analysis, "Main.Study").expect("a study");
    assert_eq!(info.dof, 6);
    assert_eq!(
        (
            info.constraints.joints,
            info.constraints.drivers,
            info.constraints.total
        ),
        (2, 4, 6)
    );
    assert_eq!(info.joint_coordinates, 4);
    assert!(info.load_warnings().is_empty());
}

#[test]
fn the_body_slides_on_the_rail_and_turns_as_driven() {
    let result = run(MODEL, Operation::Kinematics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let rail = rot(2, 0.4);
    let rail_origin = Vector3::new(0.1, 0.5, -0.2);
    let slider = Vector3::new(0.05, 0.25, -0.1);
    for (step, &t) in result.numbers("t").expect("t").iter().enumerate() {
        let q: Vec<f64> = (0..4).map(|k| POS[k] + VEL[k] * t).collect();
        let axes = matrix(&result, "Main.Model.Body.Axes", step);
        let expected_axes = rail * rot(0, q[1]) * rot(1, q[2]) * rot(2, q[3]);
        assert!((axes - expected_axes).amax() < 1e-9, "Axes at t = {t}");
        let r = vector3(&result, "Main.Model.Body.r", step);
        let point = r + axes * slider;
        let expected_point = rail_origin + rail * Vector3::new(q[0], 0.0, 0.0);
        assert!((point - expected_point).amax() < 1e-9, "slider at t = {t}");
        let coordinates = numbers(&result.series["Main.Model.Slide.Pos"][step]);
        for k in 0..4 {
            within(coordinates[k], q[k], 1e-9, "joint coordinate");
        }
    }
}

#[test]
fn the_drivers_deliver_the_power_the_body_takes_up() {
    let result = run(MODEL, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let bodies = [(
        "Body",
        2.0,
        inertia([0.03, 0.02, 0.04], [0.002, -0.001, 0.003]),
    )];
    for step in [0, 4, 10] {
        // d/dt (½ m v² + ½ ωᵀ J ω − m g·r)
        let taken_up = power_taken_up(&result, &bodies, step);
        let forces = numbers(&result.series["Main.Model.Drive.Reaction.Fout"][step]);
        let rates = numbers(&result.series["Main.Model.Slide.Vel"][step]);
        let delivered: f64 = forces.iter().zip(&rates).map(|(f, r)| f * r).sum();
        within(delivered, taken_up, 1e-9 * taken_up.abs().max(1.0), "power");
    }
}

/// The rate at which the bodies' kinetic and potential energy grows, from the run's outputs.
fn power_taken_up(result: &RunResult, bodies: &[(&str, f64, Matrix3<f64>)], step: usize) -> f64 {
    let gravity = Vector3::new(0.0, -9.81, 0.0);
    bodies
        .iter()
        .map(|(name, mass, local)| {
            let output = |member: &str| format!("Main.Model.{name}.{member}");
            let axes = matrix(result, &output("Axes"), step);
            let v = vector3(result, &output("rDot"), step);
            let a = vector3(result, &output("rDDot"), step);
            let omega = vector3(result, &output("omega"), step);
            let alpha = vector3(result, &output("omegaDot"), step);
            let inertia = axes * local * axes.transpose();
            // The inertia's own rate drops out: ωᵀ J̇ ω = 0.
            mass * v.dot(&a) + omega.dot(&(inertia * alpha)) - mass * gravity.dot(&v)
        })
        .sum()
}

fn inertia(jii: [f64; 3], jij: [f64; 3]) -> Matrix3<f64> {
    // Jij is {J12, J13, J23}.
    Matrix3::new(
        jii[0], jij[0], jij[1], jij[0], jii[1], jij[2], jij[1], jij[2], jii[2],
    )
}

#[test]
fn a_chain_of_cylindrical_universal_and_prismatic_joints_conserves_power() {
    let text = include_str!("../../../../tests/fixtures/mech/joint_chain.any");
    let analysis = analyse(text);
    let info = mech::model_information(&analysis, "Main.Study").expect("a study");
    assert_eq!(
        (info.dof, info.constraints.joints, info.constraints.drivers),
        (18, 13, 5)
    );
    let result = run(text, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Ok, "{:#?}", result.messages);
    let bodies = [
        (
            "Sleeve",
            1.5,
            inertia([0.02, 0.03, 0.025], [0.001, 0.002, -0.001]),
        ),
        (
            "Cross",
            0.8,
            inertia([0.01, 0.012, 0.008], [0.0, 0.0005, 0.0]),
        ),
        (
            "Rod",
            0.5,
            inertia([0.004, 0.02, 0.02], [0.0002, 0.0, 0.0001]),
        ),
    ];
    let rates = [0.3, 1.1, 0.8, -0.6, 0.4];
    for step in [0, 5, 10] {
        let taken_up = power_taken_up(&result, &bodies, step);
        let forces = numbers(&result.series["Main.Model.Drive.Reaction.Fout"][step]);
        let delivered: f64 = forces.iter().zip(&rates).map(|(f, r)| f * r).sum();
        within(delivered, taken_up, 1e-9 * taken_up.abs().max(1.0), "power");
    }
}
