//! The tutorial arm (docs/mechanics.md §6 G-5): eight via-point muscles of 400 N, a 100 N dumbbell in
//! the palm, drivers −100° + 30°/s and 90° + 45°/s with reactions Off, default recruitment
//! (MR_Polynomial, power 3). The model is `tests/fixtures/mech/arm2d.any`, written for these
//! tests with the lesson's data; the reference numbers are those of docs/mechanics.md,
//! to 0.5 %.

use std::sync::atomic::{AtomicBool, Ordering};

use anyscript_mech::{self as mech, Operation, RunResult, RunStatus};
use anyscript_model::analysis::Analysis;
use anyscript_syntax::diagnostics::Severity;

use crate::common::{self, ARM_MUSCLES, series};

const ARM: &str = include_str!("../../../../tests/fixtures/mech/arm2d.any");

fn analyse(text: &str) -> Analysis {
    common::loaded("arm2d.any", text)
}

fn run(text: &str, operation: Operation) -> RunResult {
    common::run_study("arm2d.any", text, "Main.ArmStudy", operation)
}

/// Within 0.5 % of the reference, or 5e-4 of it for values printed with few digits near 0.
fn near(actual: f64, reference: f64, what: &str) {
    common::near(actual, reference, 5e-4, what);
}

/// Steps of t = 0, 0.5 and 1 with `nStep = 11`.
const STEPS: [usize; 3] = [0, 5, 10];

fn point(result: &RunResult, name: &str, step: usize) -> (f64, f64) {
    let value = &result.series[name][step];
    (value[0].as_f64().expect("x"), value[1].as_f64().expect("y"))
}

#[test]
fn kinematics_put_the_arm_where_the_reference_has_it() {
    let result = run(ARM, Operation::Kinematics);
    assert_eq!(result.steps, 11);
    let checks = [
        ("Main.ArmModel.Segs.UpperArm.r", 0, (-0.0347, -0.1970)),
        (
            "Main.ArmModel.Segs.UpperArm.ElbowNode.r",
            0,
            (-0.0695, -0.3939),
        ),
        ("Main.ArmModel.Segs.ForeArm.r", 0, (0.1275, -0.4287)),
        (
            "Main.ArmModel.Segs.ForeArm.PalmNode.r",
            0,
            (0.3934, -0.4755),
        ),
        (
            "Main.ArmModel.Segs.UpperArm.ElbowNode.r",
            10,
            (0.1368, -0.3759),
        ),
        (
            "Main.ArmModel.Segs.ForeArm.PalmNode.r",
            10,
            (0.3354, 0.0501),
        ),
    ];
    for (name, step, (x, y)) in checks {
        let (px, py) = point(&result, name, step);
        near(px, x, name);
        near(py, y, name);
    }
}

#[test]
fn inverse_dynamics_reproduce_the_reference_muscle_forces() {
    let result = run(ARM, Operation::InverseDynamics);
    assert!(result.messages.is_empty(), "{:#?}", result.messages);
    // Brachialis, DeltodeusA, DeltodeusB, Brachioradialis, BicepsShort, TricepsShort,
    // BicepsLong, TricepsLong at t = 0, 0.5, 1 (docs/mechanics.md §6 G-5).
    let reference = [
        [124.6, 209.7, 0.0, 162.5, 104.0, 0.0, 338.2, 0.0],
        [95.9, 252.5, 0.0, 124.4, 73.4, 0.0, 380.7, 0.0],
        [42.4, 206.3, 0.0, 54.1, 27.8, 0.0, 295.7, 0.0],
    ];
    for (row, &step) in reference.iter().zip(&STEPS) {
        for (muscle, &force) in ARM_MUSCLES.iter().zip(row) {
            let name = format!("Main.ArmModel.Muscles.{muscle}.Fm");
            // Zero in the reference means below its 0.05 N print resolution.
            let actual = series(&result, &name)[step];
            if force == 0.0 {
                assert!(actual.abs() < 0.05, "{name} at step {step}: {actual}");
            } else {
                near(actual, force, &name);
            }
        }
    }
    let max = series(&result, "Main.ArmStudy.MaxMuscleActivity");
    for (&step, reference) in STEPS.iter().zip([0.845, 0.952, 0.739]) {
        near(max[step], reference, "MaxMuscleActivity");
    }
    let biceps = series(&result, "Main.ArmModel.Muscles.BicepsLong.Activity");
    near(biceps[0], 338.2 / 400.0, "BicepsLong.Activity");
    assert_eq!(
        series(&result, "Main.ArmModel.Muscles.BicepsLong.Strength")[0],
        400.0
    );
}

/// With the drivers' reactions On the arm is statically determinate: the muscles are not
/// loaded (warning MUS1) and the drivers carry the joint torques.
#[test]
fn drivers_with_reactions_carry_the_reference_joint_torques() {
    let text = ARM.replace("Reaction.Type = {Off};", "Reaction.Type = {On};");
    let result = run(&text, Operation::InverseDynamics);
    let rendered: Vec<&str> = result.messages.iter().map(|m| m.rendered()).collect();
    assert_eq!(
        rendered,
        [
            "WARNING(OBJ.MCH.MUS1): arm2d.any(124): ArmStudy: The muscles in the model are not loaded due to kinetically over-constrained mechanical system."
        ]
    );
    let torque = |driver: &str, step: usize| -> f64 {
        let name = format!("Main.ArmModel.Drivers.{driver}.Reaction.Fout");
        result.series[&name][step][0].as_f64().expect("number")
    };
    for (&step, (shoulder, elbow)) in
        STEPS
            .iter()
            .zip([(40.93, 50.19), (49.47, 45.21), (39.07, 21.55)])
    {
        near(torque("ShoulderMotion", step), shoulder, "shoulder torque");
        near(torque("ElbowMotion", step), elbow, "elbow torque");
    }
    let biceps = series(&result, "Main.ArmModel.Muscles.BicepsLong.Fm");
    assert!(biceps.iter().all(|&f| f == 0.0));
}

#[test]
fn without_the_load_the_muscles_carry_the_arm_alone() {
    let text = ARM.replace("F = {0, -100, 0};", "F = {0, 0, 0};");
    let result = run(&text, Operation::InverseDynamics);
    let brachialis = series(&result, "Main.ArmModel.Muscles.Brachialis.Fm");
    let biceps = series(&result, "Main.ArmModel.Muscles.BicepsLong.Fm");
    // Printed to 0.1 N in the reference.
    assert!((brachialis[0] - 12.0).abs() < 0.06, "{}", brachialis[0]);
    assert!((brachialis[10] - 1.6).abs() < 0.06, "{}", brachialis[10]);
    assert!((biceps[0] - 13.9).abs() < 0.06, "{}", biceps[0]);
    assert!((biceps[10] - 41.8).abs() < 0.06, "{}", biceps[10]);
}

/// `AnyKinMotion` is `AnyKinDriver` with reactions Off: the same results (lesson 5).
#[test]
fn the_any_kin_motion_variant_gives_the_same_results() {
    let text = ARM
        .replace("AnyKinEqSimpleDriver", "AnyKinMotion")
        .replace("DriverPos =", "DriverPos0 =")
        .replace("DriverVel =", "DriverVel0 =")
        .replace("        Reaction.Type = {Off};\n", "");
    let motion = run(&text, Operation::InverseDynamics);
    let simple = run(ARM, Operation::InverseDynamics);
    for muscle in ARM_MUSCLES {
        let name = format!("Main.ArmModel.Muscles.{muscle}.Fm");
        for (a, b) in series(&motion, &name).iter().zip(series(&simple, &name)) {
            assert!(
                (a - b).abs() < 1e-6 * b.abs().max(1.0),
                "{name}: {a} vs {b}"
            );
        }
    }
}

/// A load that grows with time, `F = {0, -100*t, 0}`: none at t = 0, the full 100 N at t = 1.
#[test]
fn a_load_may_depend_on_time() {
    let text = ARM.replace("F = {0, -100, 0};", "F = {0, -100*t, 0};");
    let result = run(&text, Operation::InverseDynamics);
    let biceps = series(&result, "Main.ArmModel.Muscles.BicepsLong.Fm");
    assert!((biceps[0] - 13.9).abs() < 0.06, "{}", biceps[0]);
    near(biceps[10], 295.7, "BicepsLong.Fm at t = 1");
}

/// Strength 600 N: no bound is active, so the forces are those of 400 N (docs/mechanics.md §6 G-5).
#[test]
fn stronger_muscles_share_the_load_the_same_way() {
    let text = ARM.replace("F0 = 400;", "F0 = 600;");
    let result = run(&text, Operation::InverseDynamics);
    let biceps = series(&result, "Main.ArmModel.Muscles.BicepsLong.Fm");
    near(biceps[0], 338.2, "BicepsLong.Fm");
    near(
        series(&result, "Main.ArmStudy.MaxMuscleActivity")[0],
        338.2 / 600.0,
        "MaxMuscleActivity",
    );
}

/// Too weak muscles (100 N): the bounded problem is infeasible, so each step warns MUS3 and
/// recruits by min/max without bounds, with activities above 1.
#[test]
fn overloaded_muscles_warn_and_exceed_full_activity() {
    let text = ARM.replace("F0 = 400;", "F0 = 100;");
    let result = run(&text, Operation::InverseDynamics);
    let warnings: Vec<_> = result
        .messages
        .iter()
        .filter(|m| m.anybody_code() == Some("OBJ.MCH.MUS3"))
        .collect();
    assert_eq!(warnings.len(), 11);
    assert_eq!(warnings[0].severity, Severity::Warning);
    assert_eq!(warnings[0].message, "Overloaded muscle configuration.");
    assert!(series(&result, "Main.ArmStudy.MaxMuscleActivity")[0] > 1.0);
}

/// Only extensors: nothing can hold the arm up, bounds or not (error MUS4).
#[test]
fn muscles_that_pull_the_wrong_way_cannot_hold_the_load() {
    let mut text = ARM.to_owned();
    for flexor in [
        "Brachialis",
        "DeltodeusA",
        "Brachioradialis",
        "BicepsShort",
        "BicepsLong",
    ] {
        text = text.replace(
            &format!("AnyMuscleViaPoint {flexor} = {{"),
            &format!("AnyFolder {flexor} = {{"),
        );
    }
    let analysis = analyse(&text);
    let result = common::run_analysis(&analysis, "Main.ArmStudy", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Failed);
    assert_eq!(result.steps, 0);
    assert_eq!(
        result.messages.last().map(|m| m.rendered()),
        Some(
            "ERROR(OBJ.MCH.MUS4): arm2d.any(124): ArmStudy.InverseDynamics: Muscle recruitment solver: infeasible problem with upper bounds"
        )
    );
    // A notice before it says where: the forearm, which only the flexors could hold up
    // (the shoulder's muscles still hold the upper arm, so it is not named).
    let notice = &result.messages[result.messages.len() - 2];
    assert_eq!(notice.severity, Severity::Info);
    assert!(
        notice.message.starts_with(
            "No muscle, actuator or reaction can balance the loads on Main.ArmModel.Segs.ForeArm (force "
        ),
        "{}",
        notice.message
    );
    assert!(!notice.message.contains("UpperArm"), "{}", notice.message);
}

#[test]
fn progress_is_reported_and_cancel_stops_the_run() {
    let analysis = analyse(ARM);
    let cancel = AtomicBool::new(false);
    let mut calls = Vec::new();
    let result = mech::run(
        &analysis,
        "Main.ArmStudy",
        Operation::Kinematics,
        &cancel,
        &mut |done, total| calls.push((done, total)),
    );
    assert_eq!(result.status, RunStatus::Ok);
    assert_eq!(calls, (1..=11).map(|i| (i, 11)).collect::<Vec<_>>());
    assert_eq!(result.series["t"].len(), 11);

    cancel.store(true, Ordering::Relaxed);
    let result = mech::run(
        &analysis,
        "Main.ArmStudy",
        Operation::InverseDynamics,
        &cancel,
        &mut |_, _| {},
    );
    assert_eq!(result.status, RunStatus::Cancelled);
    assert_eq!(result.steps, 0);

    let json = serde_json::to_value(&result).expect("serialises");
    assert_eq!(json["status"], "cancelled");
    assert_eq!(json["operation"], "Main.ArmStudy.InverseDynamics");
    assert_eq!(json["model_information"]["dof"], 12);
    assert!(json.get("series").is_none());
}

#[test]
fn operations_are_named_as_in_anybody() {
    assert_eq!(
        mech::split_operation("Main.ArmStudy.InverseDynamics"),
        Some(("Main.ArmStudy", Operation::InverseDynamics))
    );
    assert_eq!(
        mech::split_operation("Main.ArmStudy.KinematicAnalysis"),
        Some(("Main.ArmStudy", Operation::Kinematics))
    );
    assert_eq!(mech::split_operation("Main.ArmStudy.Calibrate"), None);
    let result = run(ARM, Operation::InitialConditions);
    assert_eq!(result.steps, 1);
    let analysis = analyse(ARM);
    let missing = common::run_analysis(&analysis, "Main.NoStudy", Operation::Kinematics);
    assert_eq!(missing.status, RunStatus::Failed);
    assert_eq!(
        missing.messages[0].rendered(),
        "Error : Main.NoStudy : Unresolved object."
    );
}

/// Joint-torque muscles (docs/mechanics.md §6 M-6): the arm with `Jii = {0.002, 0.005, 0.005}`,
/// drivers −1.7 + 0.4 t and 1.5 + 0.7 t rad, the via-point muscles replaced by one
/// `AnyMuscleGeneric` of 100 N on each joint (`Type = NonNegative`), `MR_Quadratic`. With
/// F0 = 100 a generic muscle's `Fm` is the joint torque the reference lists.
#[test]
fn generic_muscles_on_the_joints_carry_the_lesson_six_torques() {
    let start = ARM.find("    AnyFolder Muscles = {").expect("muscles");
    let end = ARM.find("    AnyFolder Loads = {").expect("loads");
    let generic = "    AnyMuscleModel TorqueModel = { F0 = 100; };
    AnyMuscleGeneric ShoulderTorque = {
      Type = NonNegative;
      AnyMuscleModel &Model = .TorqueModel;
      AnyKinMeasure &Angle = .Jnts.Shoulder;
    };
    AnyMuscleGeneric ElbowTorque = {
      Type = NonNegative;
      AnyMuscleModel &Model = .TorqueModel;
      AnyKinMeasure &Angle = .Jnts.Elbow;
    };

";
    let text = format!("{}{generic}{}", &ARM[..start], &ARM[end..])
        .replace("Jii = {0.001, 0.01, 0.01};", "Jii = {0.002, 0.005, 0.005};")
        .replace("DriverPos = {-100*pi/180};", "DriverPos = {-1.7};")
        .replace("DriverVel = {30*pi/180};", "DriverVel = {0.4};")
        .replace("DriverPos = {90*pi/180};", "DriverPos = {1.5};")
        .replace("DriverVel = {45*pi/180};", "DriverVel = {0.7};")
        .replace(
            "    Gravity = {0, -9.81, 0};",
            "    Gravity = {0, -9.81, 0};\n    InverseDynamics.Criterion.Type = MR_Quadratic;",
        );
    let result = run(&text, Operation::InverseDynamics);
    let shoulder = series(&result, "Main.ArmModel.ShoulderTorque.Fm");
    let elbow = series(&result, "Main.ArmModel.ElbowTorque.Fm");
    let reference = [
        (0, 43.07, 49.93),
        (2, 48.20, 50.94),
        (4, 50.89, 49.49),
        (5, 51.34, 47.86),
        (6, 51.20, 45.65),
        (8, 49.27, 39.62),
        (10, 45.37, 31.68),
    ];
    for (step, s, e) in reference {
        near(shoulder[step], s, "ShoulderTorque.Fm");
        near(elbow[step], e, "ElbowTorque.Fm");
    }
    near(
        series(&result, "Main.ArmStudy.MaxMuscleActivity")[0],
        0.4993,
        "MaxMuscleActivity",
    );
}

/// Joint-torque inverse dynamics with one `Bilateral` recruited actuator on both joint angles
/// (an `AnyKinMeasureOrg` of two components, one force per component): the actuator's
/// activities times its strength are the reference joint torques, as the drivers' reactions
/// give them.
#[test]
fn a_two_component_actuator_carries_the_reference_joint_torques() {
    let start = ARM.find("    AnyFolder Muscles = {").expect("muscles");
    let end = ARM.find("    AnyFolder Loads = {").expect("loads");
    let actuator = "    AnyRecruitedActuator Torques = {
      Type = Bilateral;
      Strength = 1000;
      AnyKinMeasureOrg Angles = {
        AnyRevoluteJoint &Shoulder = ..Jnts.Shoulder;
        AnyRevoluteJoint &Elbow = ..Jnts.Elbow;
      };
    };

";
    let text = format!("{}{actuator}{}", &ARM[..start], &ARM[end..]);
    let result = run(&text, Operation::InverseDynamics);
    for (&step, (shoulder, elbow)) in
        STEPS
            .iter()
            .zip([(40.93, 50.19), (49.47, 45.21), (39.07, 21.55)])
    {
        let fm = &result.series["Main.ArmModel.Torques.Fm"][step];
        near(fm[0].as_f64().expect("number"), shoulder, "shoulder torque");
        near(fm[1].as_f64().expect("number"), elbow, "elbow torque");
    }
}

/// The arm in an `AnyMechStudy` (A study of studies, lesson 4): its muscles are known forces,
/// not unknowns, so the reactions alone cannot hold the load and the analysis fails.
#[test]
fn the_arm_fails_as_a_mech_study() {
    let text = ARM.replace("  AnyBodyStudy ArmStudy = {", "  AnyMechStudy ArmStudy = {");
    let analysis = analyse(&text);
    let result = common::run_analysis(&analysis, "Main.ArmStudy", Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Failed);
    let rendered: Vec<&str> = result.messages.iter().map(|m| m.rendered()).collect();
    assert_eq!(
        rendered,
        [
            "ERROR(OBJ1): arm2d.any(124): ArmStudy.InverseDynamics: No solution found: There are fewer unknown forces (muscles and reactions) than dynamic equations."
        ]
    );
}

/// The wrist's position as an `AnyKinLinear` from the shoulder (docs/mechanics.md §6 E-5, `Ref = 0`):
/// with the arm's drivers (0.3245, −0.4634) at t = 0; with the drivers of the lesson's chart,
/// −1.7 + 0.4 t and 1.5 + 0.7 t, x 0.3405 → 0.3556 and y −0.476 → −0.072, z 0.
#[test]
fn the_wrist_measure_follows_the_lessons_chart() {
    let text = ARM.replace(
        "    AnyFolder Loads = {",
        "    AnyKinLinear WristPos = {
      Ref = 0;
      AnyRefNode &Shoulder = .GlobalRef.Shoulder;
      AnyRefNode &Wrist = .Segs.ForeArm.HandNode;
    };

    AnyFolder Loads = {",
    );
    let pos = |result: &RunResult, step: usize| {
        common::vector(result, "Main.ArmModel.WristPos.Pos", step)
    };
    let result = run(&text, Operation::Kinematics);
    let start = pos(&result, 0);
    near(start[0], 0.3245, "WristPos x");
    near(start[1], -0.4634, "WristPos y");
    let chart = text
        .replace("DriverPos = {-100*pi/180};", "DriverPos = {-1.7};")
        .replace("DriverVel = {30*pi/180};", "DriverVel = {0.4};")
        .replace("DriverPos = {90*pi/180};", "DriverPos = {1.5};")
        .replace("DriverVel = {45*pi/180};", "DriverVel = {0.7};");
    let result = run(&chart, Operation::Kinematics);
    let (first, last) = (pos(&result, 0), pos(&result, 10));
    near(first[0], 0.3405, "WristPos x t=0");
    near(last[0], 0.3556, "WristPos x t=1");
    near(first[1], -0.476, "WristPos y t=0");
    near(last[1], -0.072, "WristPos y t=1");
    assert!(first[2].abs() < 1e-12 && last[2].abs() < 1e-12);
}
