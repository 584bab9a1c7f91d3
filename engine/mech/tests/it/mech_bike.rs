//! The 2-D bike of the recruitment tutorial (docs/mechanics.md §6 R-4) in a model of our own
//! (`tests/fixtures/mech/bike2d.any`): the same segments, joints, drivers and constraints, our
//! own geometry and muscles. The lesson's counts must come out exactly; the lesson's activity
//! figures belong to its geometry and are checked on the tutorial file in `mech_corpus.rs`.
//! Here the pedalling is checked against the energy balance: the muscles' power is what the
//! crank's resisting moment takes plus the rate of the mechanism's energy.

use std::f64::consts::PI;

use anyscript_mech::{self as mech, Operation, RunResult};

use crate::common;

const BIKE: &str = include_str!("../../../../tests/fixtures/mech/bike2d.any");
/// The crank's resisting moment (N·m) times its speed (rad/s).
const CRANK_POWER: f64 = 20.0 * 2.0 * PI;

fn run(text: &str, operation: Operation) -> RunResult {
    common::run("bike2d.any", text, operation)
}

/// The muscles' total power `Σ Pmt` at each step.
fn muscle_power(result: &RunResult) -> Vec<f64> {
    let powers: Vec<Vec<f64>> = result
        .series
        .keys()
        .filter(|name| name.ends_with(".Pmt"))
        .map(|name| result.numbers(name).expect("numbers"))
        .collect();
    assert_eq!(powers.len(), 12, "six muscles a leg");
    (0..result.steps)
        .map(|i| powers.iter().map(|p| p[i]).sum())
        .collect()
}

#[test]
fn the_bike_has_the_lessons_counts() {
    let analysis = common::loaded("bike2d.any", BIKE);
    let info = mech::model_information(&analysis, "Main.Study").expect("a study");
    assert_eq!(info.segments, 10);
    assert_eq!(info.dof, 60);
    assert_eq!(
        (
            info.constraints.joints,
            info.constraints.drivers,
            info.constraints.other,
            info.constraints.total
        ),
        (45, 8, 7, 60)
    );
    assert_eq!(info.reactions.active, 57);
    // Determinate, and no load warning.
    assert!(mech::load_diagnostics(&analysis).is_empty());
}

#[test]
fn massless_legs_turn_the_crank_with_exactly_its_power() {
    let text = BIKE
        .replacen("AnyVar MassScale = 1;", "AnyVar MassScale = 0;", 1)
        .replacen("AnyVar GravityScale = 1;", "AnyVar GravityScale = 0;", 1);
    let result = run(&text, Operation::InverseDynamics);
    assert_eq!(result.steps, 41);
    for (i, power) in muscle_power(&result).into_iter().enumerate() {
        assert!(
            (power - CRANK_POWER).abs() <= 1e-9 * CRANK_POWER,
            "step {i}: {power} W"
        );
    }
    let activity = result.numbers("Main.Study.MaxMuscleActivity").expect("max");
    assert!(activity.iter().all(|&a| a > 0.0 && a < 1.0), "{activity:?}");
}

#[test]
fn with_mass_and_gravity_the_muscles_also_pay_the_change_of_energy() {
    // Fine steps, so that the energy's rate by finite differences is exact to the test's
    // tolerance.
    let text = BIKE.replacen("nStep = 41;", "nStep = 161;", 1);
    let result = run(&text, Operation::InverseDynamics);
    let times = result.numbers("t").expect("t");
    let kinetic = result.numbers("Main.Study.Ekin").expect("Ekin");
    let potential = result.numbers("Main.Study.Epot").expect("Epot");
    let energy: Vec<f64> = kinetic.iter().zip(&potential).map(|(k, p)| k + p).collect();
    let power = muscle_power(&result);
    let h = times[1] - times[0];
    let mut largest: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for i in 2..energy.len() - 2 {
        let rate = (-energy[i + 2] + 8.0 * energy[i + 1] - 8.0 * energy[i - 1] + energy[i - 2])
            / (12.0 * h);
        let surplus = power[i] - CRANK_POWER;
        largest = largest.max(surplus.abs());
        worst = worst.max((surplus - rate).abs());
    }
    // The legs' swing makes the power vary by several watts; the balance holds to 1e-4 of it.
    assert!(largest > 1.0, "{largest}");
    println!("energy balance: {worst:.2e} W off, of {largest:.2} W");
    assert!(worst < 1e-4 * largest, "{worst} of {largest}");
}

#[test]
fn the_knees_stay_in_front_over_the_revolution() {
    // The initial positions choose the branch of the leg's closure; the solver must keep it.
    let result = run(BIKE, Operation::Kinematics);
    for leg in ["Right", "Left"] {
        let hip = result
            .series
            .get(&format!("Main.Rider.{leg}.Thigh.Hip.r"))
            .expect("hip");
        let knee = result
            .series
            .get(&format!("Main.Rider.{leg}.Thigh.Knee.r"))
            .expect("knee");
        let ankle = result
            .series
            .get(&format!("Main.Rider.{leg}.Shank.Ankle.r"))
            .expect("ankle");
        for i in 0..result.steps {
            let point = |value: &serde_json::Value| {
                (value[0].as_f64().expect("x"), value[1].as_f64().expect("y"))
            };
            let (h, k, a) = (point(&hip[i]), point(&knee[i]), point(&ankle[i]));
            // The knee lies to the front (+x) of the line from the hip to the ankle.
            let side = (a.0 - h.0) * (k.1 - h.1) - (a.1 - h.1) * (k.0 - h.0);
            assert!(side > 0.0, "{leg} knee behind at step {i}");
        }
    }
}
