//! Functions in measures and drivers. `AnyKinMeasureFunComb1`: a measure put through a function of itself (AMMR's shoulder rhythm
//! gears the humerus elevation through an `AnyFunInterpol` of the elevation angle). On a hinge
//! driven at a constant rate, the geared measure must be the function of the angle, its rate the
//! function's slope times the angle's rate, and a driver on the geared measure must hold the
//! angle where the function takes the driven value.

use anyscript_mech::{Operation, RunResult};

use crate::common;

const MODEL: &str = "Main = {
  AnyFolder Model = {
    AnyFixedRefFrame Ground = { AnyRefNode Pin = { sRel = {0, 0, 0}; }; };
    AnySeg Arm = { Mass = 1; Jii = {0.1, 0.1, 0.1}; AnyRefNode Pin = { sRel = {-0.5, 0, 0}; }; };
    AnyRevoluteJoint Hinge = { Axis = z; AnyRefNode &a = .Ground.Pin; AnyRefNode &b = .Arm.Pin; };
    AnyFunInterpol Gear = {
      Type = PiecewiseLinear;
      T = {-2, 0, 2};
      Data = {{4, 0, 1}};
    };
    AnyKinMeasureFunComb1 Geared = {
      AnyRevoluteJoint &Angle = .Hinge;
      Functions = {&.Gear};
    };
    DRIVER
  };
  AnyBodyStudy Study = { AnyFolder &Model = .Model; tEnd = 1; nStep = 5; Gravity = {0, 0, 0}; };
};";

/// The kinematics of the model with `driver` in it.
fn run(driver: &str) -> RunResult {
    common::run(
        "gear.any",
        &MODEL.replace("DRIVER", driver),
        Operation::Kinematics,
    )
}

fn first(result: &RunResult, name: &str, step: usize) -> f64 {
    common::first_components(result, name)[step]
}

#[test]
fn the_geared_measure_is_the_function_of_the_angle() {
    // The angle goes from 0.2 to 1.2 rad: on the gear's upper piece, slope 1/2.
    let result = run(
        "AnyKinEqSimpleDriver Turn = { AnyRevoluteJoint &j = .Hinge; DriverPos = {0.2}; DriverVel = {1}; };",
    );
    for step in 0..5 {
        let angle = first(&result, "Main.Model.Hinge.Pos", step);
        let geared = first(&result, "Main.Model.Geared.Pos", step);
        let rate = first(&result, "Main.Model.Geared.Vel", step);
        assert!((geared - angle / 2.0).abs() < 1e-12, "{geared} vs {angle}");
        assert!((rate - 0.5).abs() < 1e-12, "{rate}");
    }
}

#[test]
fn a_driver_on_the_geared_measure_sets_the_angle() {
    // Geared driven to 0.3 rising at 0.1/s: on the lower piece (slope -2) the angle would be
    // negative; the start guess (0) sits where both pieces meet, and Newton takes the side its
    // first step points to. The upper piece: angle = 2·geared.
    let result = run(
        "AnyKinEqSimpleDriver Hold = { AnyKinMeasureFunComb1 &g = .Geared; DriverPos = {0.3}; DriverVel = {0.1}; };",
    );
    for step in 0..5 {
        let angle = first(&result, "Main.Model.Hinge.Pos", step);
        let geared = first(&result, "Main.Model.Geared.Pos", step);
        let t = step as f64 / 4.0;
        assert!((geared - (0.3 + 0.1 * t)).abs() < 1e-10, "{geared}");
        let expected = if angle >= 0.0 {
            2.0 * geared
        } else {
            -geared / 2.0
        };
        assert!((angle - expected).abs() < 1e-10, "{angle} vs {expected}");
    }
}

/// An `AnyKinDriver` whose function is an `AnyFunConst` holds the measure at its `Value`
/// (AMMR's StandingModel holds the body's centre of mass over the feet so).
#[test]
fn a_constant_driver_function_holds_the_measure() {
    let result = run(
        "AnyKinDriver Still = { AnyRevoluteJoint &j = .Hinge; AnyFunConst Position = { Value = {0.7}; }; };",
    );
    for step in 0..5 {
        let angle = first(&result, "Main.Model.Hinge.Pos", step);
        let rate = first(&result, "Main.Model.Hinge.Vel", step);
        assert!(
            (angle - 0.7).abs() < 1e-12 && rate.abs() < 1e-12,
            "{angle} {rate}"
        );
    }
}
