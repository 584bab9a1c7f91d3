//! `AnyKinRotational` with `AngVelOnOff = On` (docs/mechanics.md §1.4) on
//! `tests/fixtures/mech/nodding_head.any`: a head nodding on a revolute joint whose node is
//! turned by `RotMat`, balanced by two one-way joint muscles on component 2 of a
//! `RotAxesAngles` measure, as AMMR's `C1C0Jnt` joint muscles are. With the switch on, the
//! component is the turn about the first frame's z axis (the joint's free axis), and the
//! muscles carry gravity's moment exactly; without it, component 2 is the x angle the joint
//! fixes, and nothing can balance the head.

use anyscript_mech::{Operation, RunStatus};

use crate::common::{self, rendered, series, vector, within};

const HEAD: &str = include_str!("../../../../tests/fixtures/mech/nodding_head.any");

/// Gravity's moment about the joint axis: 4 kg, 0.1 m from the axis, the angle 0.3 + 0.5 t.
fn gravity_moment(t: f64) -> f64 {
    0.1 * 4.0 * 9.81 * (0.3 + 0.5 * t).cos()
}

#[test]
fn joint_muscles_on_the_angular_velocity_balance_the_nodding_head() {
    let result = common::run("nodding_head.any", HEAD, Operation::InverseDynamics);
    let times = series(&result, "t");
    assert_eq!(times.len(), 5);
    let flexor = series(&result, "Main.Model.Flexor.Fm");
    let extensor = series(&result, "Main.Model.Extensor.Fm");
    let activity = series(&result, "Main.Study.MaxMuscleActivity");
    for (step, &t) in times.iter().enumerate() {
        // The weight turns the head about +x (the joint's z); only the NonPositive muscle
        // turns it back, with a moment arm of 1 (a generalized force on the turn).
        within(flexor[step], gravity_moment(t), 1e-9, "flexor force");
        within(extensor[step], 0.0, 1e-9, "extensor force");
        within(
            activity[step],
            gravity_moment(t) / 30.0,
            1e-9,
            "largest activity",
        );
    }
}

#[test]
fn the_measure_is_an_xyz_vector_whatever_its_axes() {
    // Axes z, x, y would put the free angle first as Cardan angles; the switch makes the
    // components x, y, z all the same.
    let text = HEAD.replace(
        "    AngVelOnOff = On;",
        "    AngVelOnOff = On;\n      Axis1 = y; Axis2 = x; Axis3 = z;",
    );
    let result = common::run("nodding_head.any", &text, Operation::Kinematics);
    let times = series(&result, "t");
    for (step, &t) in times.iter().enumerate() {
        let angle = 0.3 + 0.5 * t;
        let pos = vector(&result, "Main.Model.NodMeasure.Pos", step);
        let vel = vector(&result, "Main.Model.NodMeasure.Vel", step);
        let acc = vector(&result, "Main.Model.NodMeasure.Acc", step);
        for k in 0..2 {
            within(pos[k], 0.0, 1e-9, "rotation vector off the axis");
            within(vel[k], 0.0, 1e-9, "angular velocity off the axis");
            within(acc[k], 0.0, 1e-9, "angular acceleration off the axis");
        }
        within(pos[2], angle, 1e-9, "rotation vector about the axis");
        within(vel[2], 0.5, 1e-9, "angular velocity about the axis");
        within(acc[2], 0.0, 1e-9, "angular acceleration about the axis");
    }
}

#[test]
fn without_the_switch_component_2_is_the_fixed_x_angle() {
    let text = HEAD.replace("    AngVelOnOff = On;\n", "");
    let analysis = common::loaded("nodding_head.any", &text);
    let result = common::run_analysis(&analysis, "Main.Study", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Failed);
    assert!(
        rendered(&result).iter().any(|m| m.contains("OBJ.MCH.MUS4")),
        "{:#?}",
        rendered(&result)
    );
}
