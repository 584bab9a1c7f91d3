//! The spatial slider-crank (docs/mechanics.md §6 S-2, E-1) on `tests/fixtures/mech/slider_crank.any`:
//! revolute, universal, spherical and prismatic joints, the rail in a skewed fixed frame.
//! Targets: the counts (18 DOF, 17 joint + 1 driver constraints, 18 reactions), the slider's
//! acceleration range of the lesson's chart, and, for the inverse dynamics of this
//! AnyMechStudy, the motor's power equal to the rate of the mechanism's energy (the joints do
//! no work).

use anyscript_mech::{Operation, RunResult};
use nalgebra::{Matrix3, Vector3};

use crate::common::{self, matrix, vector3};

const CRANK: &str = include_str!("../../../../tests/fixtures/mech/slider_crank.any");
/// The motor's speed as the model writes it: 6.28, not 2π.
#[allow(clippy::approx_constant)]
const MOTOR_SPEED: f64 = 6.28;

fn run(operation: Operation) -> RunResult {
    common::run("slider_crank.any", CRANK, operation)
}

#[test]
fn the_slider_crank_is_determinate_with_the_lesson_accelerations() {
    let result = run(Operation::Kinematics);
    let info = result.model_information.as_ref().expect("information");
    assert_eq!(info.dof, 18);
    assert_eq!(
        (
            info.constraints.joints,
            info.constraints.drivers,
            info.constraints.total
        ),
        (17, 1, 18)
    );
    assert_eq!(info.reactions.active, 18);
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for step in 0..result.steps {
        let a = vector3(&result, "Main.Mechanism.Slider.rDDot", step);
        lo = lo.inf(&a);
        hi = hi.sup(&a);
    }
    // Chart of lesson 3: x in [-24.1, 16.0], y in [-96.6, 64.2], z zero.
    for (actual, reference) in [(lo.x, -24.1), (hi.x, 16.0), (lo.y, -96.6), (hi.y, 64.2)] {
        assert!((actual - reference).abs() < 0.06, "{actual} vs {reference}");
    }
    assert!(lo.z.abs() < 1e-9 && hi.z.abs() < 1e-9);
    // The slider moves along the rail's y axis, the direction (0.2, 0.8, 0) normalised.
    let a = vector3(&result, "Main.Mechanism.Slider.rDDot", 100);
    assert!((a.x * 0.8 - a.y * 0.2).abs() < 1e-9 * a.norm());
}

#[test]
fn the_motor_power_is_the_rate_of_the_mechanism_energy() {
    let result = run(Operation::InverseDynamics);
    // An AnyMechStudy recruits nothing: no recruitment messages.
    assert!(result.messages.is_empty(), "{:#?}", result.messages);
    let gravity = Vector3::new(0.0, -9.81, 0.0);
    let bodies = [
        (
            "Crank",
            7.0,
            Vector3::new(1.0, 0.1, 1.0),
            Vector3::new(0.0, 0.75, 0.0),
        ),
        (
            "Coupler",
            5.0,
            Vector3::new(1.0, 0.08, 1.0),
            Vector3::zeros(),
        ),
        (
            "Slider",
            10.0,
            Vector3::new(0.6, 0.1, 0.6),
            Vector3::zeros(),
        ),
    ];
    for step in [0, 37, 123, 250, 499] {
        let mut rate = 0.0;
        for (name, mass, jii, s_com) in bodies {
            let base = format!("Main.Mechanism.{name}");
            let axes = matrix(&result, &format!("{base}.Axes"), step);
            let v = vector3(&result, &format!("{base}.rDot"), step);
            let a = vector3(&result, &format!("{base}.rDDot"), step);
            let w = vector3(&result, &format!("{base}.omega"), step);
            let alpha = vector3(&result, &format!("{base}.omegaDot"), step);
            let arm = axes * s_com;
            let vc = v + w.cross(&arm);
            let ac = a + alpha.cross(&arm) + w.cross(&w.cross(&arm));
            let inertia = axes * Matrix3::from_diagonal(&jii) * axes.transpose();
            rate += mass * vc.dot(&ac) + w.dot(&(inertia * alpha)) - mass * gravity.dot(&vc);
        }
        let torque = result.series["Main.Mechanism.Motor.Reaction.Fout"][step][0]
            .as_f64()
            .expect("number");
        let power = torque * MOTOR_SPEED;
        assert!(
            (power - rate).abs() <= 1e-9 * (1.0 + rate.abs()),
            "step {step}: motor {power} vs energy rate {rate}"
        );
    }
}

/// The reported energies: the study's Emech changes at the rate of the motor's power
/// (central differences over the 500 steps), and it is the sum of the segments' Ekin + Epot.
#[test]
fn the_reported_energies_follow_the_motor() {
    let result = run(Operation::InverseDynamics);
    let times = result.numbers("t").expect("t");
    let emech = result.numbers("Main.Study.Emech").expect("Emech");
    let torque: Vec<f64> = result.series["Main.Mechanism.Motor.Reaction.Fout"]
        .iter()
        .map(|v| v[0].as_f64().expect("number"))
        .collect();
    let largest = torque
        .iter()
        .fold(0.0_f64, |m, t| m.max((t * MOTOR_SPEED).abs()));
    for k in (1..times.len() - 1).step_by(37) {
        let rate = (emech[k + 1] - emech[k - 1]) / (times[k + 1] - times[k - 1]);
        let power = torque[k] * MOTOR_SPEED;
        assert!(
            (rate - power).abs() < 2e-3 * largest,
            "t = {}: dE/dt {rate} vs {power}",
            times[k]
        );
    }
    for k in [0, 250] {
        let sum: f64 = ["Crank", "Coupler", "Slider"]
            .iter()
            .map(|s| {
                result
                    .numbers(&format!("Main.Mechanism.{s}.Ekin"))
                    .expect("Ekin")[k]
                    + result
                        .numbers(&format!("Main.Mechanism.{s}.Epot"))
                        .expect("Epot")[k]
            })
            .sum();
        assert!((sum - emech[k]).abs() < 1e-12 * (1.0 + sum.abs()));
    }
}
