//! The small tutorial models of docs/mechanics.md (§6), each as a model of our own in
//! `tests/fixtures/mech/` with the lesson's data: the numbers of the validation table to
//! 0.5 % and the messages line by line (file and line of the study included).
//!
//! * `hinged_bar.any` (M-1, M-2): a 1 kg bar lifted by one muscle;
//! * `recruitment.any` (R-1): one link carried by one or two muscles, default criterion
//!   (MR_Polynomial, p = 3) and MR_Linear;
//! * `kick.any` (P-1): a two-segment leg moved by drivers with reactions;
//! * `ligament.any` (M-7, M-8): a massless arm held by a ligament, and its calibration.

use anyscript_mech::{self as mech, Operation, RunResult, RunStatus};

use crate::common::{self, first_components, ok, rendered, series};

const BAR: &str = include_str!("../../../../tests/fixtures/mech/hinged_bar.any");
const RECRUITMENT: &str = include_str!("../../../../tests/fixtures/mech/recruitment.any");
const KICK: &str = include_str!("../../../../tests/fixtures/mech/kick.any");
const LIGAMENT: &str = include_str!("../../../../tests/fixtures/mech/ligament.any");

/// Within 0.5 % of the reference (of 1e-3 for references nearer 0).
fn near(actual: f64, reference: f64, what: &str) {
    common::near(actual, reference, 0.005 * 1e-3, what);
}

/// Blanks the block that starts with `start` (a whole line) up to and including its closing
/// `    };` line, keeping its line breaks so that the lines after it keep their numbers.
fn without(text: &str, start: &str) -> String {
    let from = text.find(start).expect("block");
    let to = from + text[from..].find("\n    };\n").expect("end of block") + "\n    };".len();
    let blank: String = text[from..to].chars().filter(|&c| c == '\n').collect();
    format!("{}{blank}{}", &text[..from], &text[to..])
}

/// M-1: the bar without its muscle. Nothing can hold it: the notice that there are no
/// muscles, then the error of too few unknown forces.
#[test]
fn the_bar_without_a_muscle_has_too_few_unknown_forces() {
    let text = without(BAR, "    AnyMuscleViaPoint Lifter = {");
    let result = common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    );
    assert_eq!(result.status, RunStatus::Failed);
    assert_eq!(
        rendered(&result),
        [
            "NOTICE(OBJ1): hinged_bar.any(37): Study.InverseDynamics: No muscles or other recruited actuators in the model.",
            "ERROR(OBJ1): hinged_bar.any(37): Study.InverseDynamics: No solution found: There are fewer unknown forces (muscles and reactions) than dynamic equations.",
        ]
    );
    let info = result.model_information.expect("information");
    assert_eq!(
        (info.dof, info.constraints.joints, info.constraints.drivers),
        (6, 5, 1)
    );
    assert_eq!(info.reactions.active, 5);
}

/// M-2: one muscle holds the bar; its force is m g 0.5 cos θ Lmt / (0.1 pₓ), its length
/// shrinks from 0.5174 to 0.4502 m.
#[test]
fn one_muscle_holds_the_bar_with_the_lesson_force() {
    let result = ok(common::try_study(
        "hinged_bar.any",
        BAR,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    assert!(result.messages.is_empty(), "{:#?}", result.messages);
    let fm = series(&result, "Main.Model.Lifter.Fm");
    let lmt = series(&result, "Main.Model.Lifter.Lmt");
    let activity = series(&result, "Main.Model.Lifter.Activity");
    for (step, reference) in [(0, 49.025), (5, 49.077), (10, 49.930)] {
        near(fm[step], reference, "Lifter.Fm");
        near(activity[step], reference / 100.0, "Lifter.Activity");
    }
    near(lmt[0], 0.5174, "Lifter.Lmt t=0");
    near(lmt[10], 0.4502, "Lifter.Lmt t=1");
    // Lesson 2: twice the speed, and the force goes up drastically (49.0 -> 89.6 N).
    let fast = BAR.replace("DriverVel = {40*pi/180};", "DriverVel = {80*pi/180};");
    let fast = ok(common::try_study(
        "hinged_bar.any",
        &fast,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let fm = series(&fast, "Main.Model.Lifter.Fm");
    near(fm[0], 49.0, "Lifter.Fm at 80 deg/s, t=0");
    near(fm[10], 89.6, "Lifter.Fm at 80 deg/s, t=1");
}

/// R-1, one muscle: 44.96 -> 37.90 -> 31.13 N at t = 0 / 0.5 / 1.
#[test]
fn one_muscle_carries_the_link() {
    let text = without(RECRUITMENT, "    AnyMuscleViaPoint M2 = {");
    let result = ok(common::try_study(
        "recruitment.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let m1 = series(&result, "Main.Model.M1.Fm");
    for (step, reference) in [(0, 44.96), (5, 37.90), (10, 31.13)] {
        near(m1[step], reference, "M1.Fm");
    }
}

/// R-1, two muscles with the default criterion (MR_Polynomial, p = 3): the weaker one takes
/// its share, M1 38.14 / 32.60 / 27.26 N and M2 10.74 / 8.90 / 7.11 N.
#[test]
fn two_muscles_share_the_load_by_the_cubic_criterion() {
    let result = ok(common::try_study(
        "recruitment.any",
        RECRUITMENT,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let m1 = series(&result, "Main.Model.M1.Fm");
    let m2 = series(&result, "Main.Model.M2.Fm");
    for (step, first, second) in [(0, 38.14, 10.74), (5, 32.60, 8.90), (10, 27.26, 7.11)] {
        near(m1[step], first, "M1.Fm");
        near(m2[step], second, "M2.Fm");
    }
}

/// R-1 with MR_Linear (lesson 2): the stronger muscle does everything, as if alone.
#[test]
fn the_linear_criterion_leaves_the_weaker_muscle_idle() {
    let text = RECRUITMENT.replace(
        "    Gravity = {0, -9.81, 0};",
        "    Gravity = {0, -9.81, 0};\n    InverseDynamics.Criterion = { Type = MR_Linear; };",
    );
    let result = ok(common::try_study(
        "recruitment.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let m1 = series(&result, "Main.Model.M1.Fm");
    let m2 = series(&result, "Main.Model.M2.Fm");
    for (step, reference) in [(0, 44.96), (5, 37.90), (10, 31.13)] {
        near(m1[step], reference, "M1.Fm");
        assert!(m2[step].abs() < 1e-6, "M2.Fm {}", m2[step]);
    }
}

/// P-1: 12 DOF, 10 joint and 2 driver constraints, 12 reactions: the reactions carry the
/// leg, AnyBody warns that the muscles are not loaded and notes that there are none.
#[test]
fn the_kick_is_carried_by_the_drivers() {
    let result = ok(common::try_study(
        "kick.any",
        KICK,
        "Main.Kick",
        Operation::InverseDynamics,
    ));
    let info = result.model_information.as_ref().expect("information");
    assert_eq!(
        (info.dof, info.constraints.joints, info.constraints.drivers),
        (12, 10, 2)
    );
    assert_eq!(info.reactions.active, 12);
    assert_eq!(
        rendered(&result),
        [
            "WARNING(OBJ.MCH.MUS1): kick.any(44): Kick: The muscles in the model are not loaded due to kinetically over-constrained mechanical system.",
            "NOTICE(OBJ1): kick.any(44): Kick.InverseDynamics: No muscles or other recruited actuators in the model.",
        ]
    );
    assert_eq!(result.steps, 50);
    // The last step: both joints at 0, the leg straight down from the hip again.
    let hip = &result.series["Main.Leg.Hip.Pos"];
    assert!(hip[49][0].as_f64().expect("angle").abs() < 1e-9);
}

/// M-7: the arm is held by the driver's reaction (6 reactions for 6 DOF: MUS1), the
/// ligament is slack at first (1.2071 m < 1.3 m) and pulls 2019.8 N at the end (1.8251 m).
#[test]
fn the_ligament_is_slack_then_pulls_by_its_linear_law() {
    let result = ok(common::try_study(
        "ligament.any",
        LIGAMENT,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let info = result.model_information.as_ref().expect("information");
    assert_eq!(
        (info.dof, info.constraints.joints, info.constraints.drivers),
        (6, 5, 1)
    );
    assert_eq!(info.reactions.active, 6);
    assert_eq!(
        rendered(&result),
        [
            "WARNING(OBJ.MCH.MUS1): ligament.any(36): Study: The muscles in the model are not loaded due to kinetically over-constrained mechanical system.",
            "NOTICE(OBJ1): ligament.any(36): Study.InverseDynamics: No muscles or other recruited actuators in the model.",
        ]
    );
    let pos = series(&result, "Main.Model.Band.Pos");
    let fin = series(&result, "Main.Model.Band.Fin");
    near(pos[0], 1.2071, "Band.Pos t=0");
    assert_eq!(fin[0], 0.0);
    near(pos[10], 1.8251, "Band.Pos t=1");
    near(fin[10], -2019.8, "Band.Fin t=1");
    // The driver's reaction balances the ligament's moment about the hinge.
    let torque = &result.series["Main.Study.Turn.Reaction.Fout"];
    assert!(torque[10][0].as_f64().expect("number").abs() > 100.0);
}

/// M-8: the calibration sets L0 to the length at −π/4, √0.75 + √0.5 = 1.573132 m; the
/// smooth-start law (a0 = 0.5, no linear region) then gives about −588 N at 1.775 m.
#[test]
fn the_calibration_sets_the_slack_length_in_the_calibration_posture() {
    let text = LIGAMENT.replace(
        "      F1 = 1000;",
        "      F1 = 1000; a0 = 0.5; a1 = 1.0; LinRegionOnOff = Off;",
    );
    let before = ok(common::try_study(
        "ligament.any",
        &text,
        "Main.Study",
        Operation::Kinematics,
    ));
    assert!(before.calibration.is_empty());
    let calibrated = ok(common::try_study(
        "ligament.any",
        &text,
        "Main.Calibration",
        Operation::LigamentLengthAdjustment,
    ));
    let l0 = calibrated.calibration["Main.Model.Law.L0"];
    assert!((l0 - (0.75f64.sqrt() + 0.5f64.sqrt())).abs() < 1e-9, "{l0}");
    assert_eq!(
        rendered(&calibrated),
        [
            "NOTICE: ligament.any(48): Calibration.LigamentLengthAdjustment: Main.Model.Law.L0 : 1.300000 -> 1.573132 (the length of Main.Model.Band in the calibration posture)"
        ]
    );
    // The study after the calibration, finely stepped: Fin at 1.775 m by interpolation.
    let fine = text.replace("    nStep = 11;", "    nStep = 101;");
    let analysis = common::loaded("ligament.any", &fine);
    let after = ok(common::run_calibrated(
        &analysis,
        "Main.Study",
        Operation::InverseDynamics,
        &calibrated.calibration,
    ));
    let pos = series(&after, "Main.Model.Band.Pos");
    let fin = series(&after, "Main.Model.Band.Fin");
    let at = common::interpolated(&pos, &fin, 1.775);
    assert!((at + 588.0).abs() < 0.005 * 588.0, "Fin at 1.775 m: {at}");
}

/// A ligament model without L0 does not load: every public model gives one, and a
/// calibration changes it from the value given (docs/catalog.md §7). A calibration operation
/// on a plain study is an error.
#[test]
fn a_missing_slack_length_is_a_load_error() {
    let text = LIGAMENT.replace("      L0 = 1.30;\n", "\n");
    let analysis = common::analyse("ligament.any", &text);
    let codes: Vec<&str> = (analysis.diagnostics.iter())
        .map(|diagnostic| diagnostic.code)
        .collect();
    assert_eq!(
        codes,
        ["obligatory-member-missing"],
        "{:#?}",
        analysis.diagnostics
    );
    let wrong = common::try_study(
        "ligament.any",
        LIGAMENT,
        "Main.Study",
        Operation::LigamentLengthAdjustment,
    );
    assert_eq!(wrong.status, RunStatus::Failed);
    assert_eq!(
        rendered(&wrong),
        [
            "ERROR: ligament.any(36): Study.LigamentLengthAdjustment: LigamentLengthAdjustment is an operation of AnyBodyCalibrationStudy only"
        ]
    );
}

/// The bar's muscle with a two-element model (docs/mechanics.md §4.2, M-5's parameters F0 200, Lf0 0.2,
/// Lt0 0.3, Epsilon0 0.05, V0 −0.3): the force is still what the bar needs; the strength is
/// F0·(2·Lm/Lf0 − 1)·(1 − LmDot/V0) with the unstretched tendon; the tendon stretches by
/// Epsilon0·Ft/F0. A calibration study at the start posture then sets Lt0 = Lmt − Lf0.
#[test]
fn a_two_element_muscle_and_its_tendon_calibration() {
    let model = "    AnyMuscleModel2ELin Constant = { F0 = 200; Lf0 = 0.2; Lt0 = 0.3; Epsilon0 = 0.05; V0 = -0.3; };";
    let text = BAR.replace("    AnyMuscleModel Constant = { F0 = 100; };", model);
    let result = ok(common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let fm = series(&result, "Main.Model.Lifter.Fm");
    let strength = series(&result, "Main.Model.Lifter.Strength");
    let lmt = series(&result, "Main.Model.Lifter.Lmt");
    let lmt_dot = series(&result, "Main.Model.Lifter.LmtDot");
    let lt = series(&result, "Main.Model.Lifter.Lt");
    let lm = series(&result, "Main.Model.Lifter.Lm");
    let activity = series(&result, "Main.Model.Lifter.Activity");
    for (step, reference) in [(0, 49.025), (5, 49.077), (10, 49.930)] {
        near(fm[step], reference, "Lifter.Fm");
        let expected = 200.0 * (2.0 * (lmt[step] - 0.3) / 0.2 - 1.0) * (1.0 - lmt_dot[step] / -0.3);
        assert!(
            (strength[step] - expected).abs() < 1e-9,
            "Strength {} vs {expected}",
            strength[step]
        );
        assert!((activity[step] * strength[step] - fm[step]).abs() < 1e-9);
        assert!((lt[step] - 0.3 * (1.0 + 0.05 * fm[step] / 200.0)).abs() < 1e-12);
        assert!((lm[step] + lt[step] - lmt[step]).abs() < 1e-12);
    }
    // Calibration at the start posture (−10°).
    let calibration_study = "  AnyBodyCalibrationStudy Calibration = {
    AnyFolder &Model = .Model;
    nStep = 1;
    AnyKinEqSimpleDriver Hold = { AnyRevoluteJoint &Joint = Main.Model.Hinge; DriverPos = {-10*pi/180}; DriverVel = {0}; };
  };
};
";
    let end = text.rfind("};").expect("end of Main");
    let text = format!("{}{calibration_study}", &text[..end]);
    // The study's own driver would over-constrain the calibration: it moves into the study.
    let driver_start = text
        .find("    AnyKinEqSimpleDriver Lift = {")
        .expect("driver");
    let driver_end =
        driver_start + text[driver_start..].find("    };\n").expect("end") + "    };\n".len();
    let driver = text[driver_start..driver_end].replace(".Hinge;", "Main.Model.Hinge;");
    let text = format!("{}{}", &text[..driver_start], &text[driver_end..]).replacen(
        "    AnyFolder &Model = .Model;\n    InverseDynamics",
        &format!("    AnyFolder &Model = .Model;\n{driver}    InverseDynamics"),
        1,
    );
    let calibrated = ok(common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Calibration",
        Operation::TendonLengthAdjustment,
    ));
    let lt0 = calibrated.calibration["Main.Model.Constant.Lt0"];
    near(lt0, 0.5174 - 0.2, "Lt0");
    let texts: Vec<&str> = calibrated
        .messages
        .iter()
        .map(|m| m.message.as_str())
        .collect();
    assert_eq!(
        texts[1..],
        [
            "The tendon/fiber length was calibrated successfully.",
            "Design variables of the calibration model have been updated."
        ]
    );
    let analysis = common::loaded("hinged_bar.any", &text);
    let after = ok(common::run_calibrated(
        &analysis,
        "Main.Study",
        Operation::InverseDynamics,
        &calibrated.calibration,
    ));
    let lmt = series(&after, "Main.Model.Lifter.Lmt");
    let strength = series(&after, "Main.Model.Lifter.Strength");
    let lmt_dot = series(&after, "Main.Model.Lifter.LmtDot");
    // At the calibration posture the unstretched fibre has its optimal length.
    assert!((lmt[0] - lt0 - 0.2).abs() < 1e-12);
    let expected = 200.0 * (1.0 - lmt_dot[0] / -0.3);
    assert!(
        (strength[0] - expected).abs() < 1e-9,
        "{} vs {expected}",
        strength[0]
    );
}

fn with_criterion(criterion: &str) -> String {
    RECRUITMENT.replace(
        "    Gravity = {0, -9.81, 0};",
        &format!("    Gravity = {{0, -9.81, 0}};\n{criterion}"),
    )
}

/// MR_QuadraticAux (docs/mechanics.md §5): weight 0 is MR_Quadratic; with weight w the optimum of
/// Σ aᵢ² + w Σ aᵢ on one degree of freedom has (2aᵢ + w)/kᵢ equal for the active muscles,
/// kᵢ = Nᵢ·rᵢ their moments at full strength (rᵢ = −LmtDot/θ̇).
#[test]
fn the_auxiliary_criteria_and_the_v3_settings() {
    let activity =
        |result: &RunResult, m: &str| series(result, &format!("Main.Model.{m}.Activity"));
    let quadratic = ok(common::try_study(
        "recruitment.any",
        &with_criterion("    InverseDynamics.Criterion.Type = MR_Quadratic;"),
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let aux0 = ok(common::try_study(
        "recruitment.any",
        &with_criterion(
            "    InverseDynamics.Criterion = { Type = MR_QuadraticAux; AuxLinearTerm.Weight = 0; };",
        ),
        "Main.Study",
        Operation::InverseDynamics,
    ));
    for m in ["M1", "M2"] {
        let (a, b) = (activity(&quadratic, m), activity(&aux0, m));
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12), "{m}");
    }
    let w = 0.1;
    let aux = ok(common::try_study(
        "recruitment.any",
        &with_criterion(&format!(
            "    InverseDynamics.Criterion = {{ Type = MR_QuadraticAux; AuxLinearTerm.Weight = {w}; }};"
        )),
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let speed = 90f64.to_radians();
    for step in [0, 5, 10] {
        let ratio = |m: &str, strength: f64| {
            let a = activity(&aux, m)[step];
            let arm = -series(&aux, &format!("Main.Model.{m}.LmtDot"))[step] / speed;
            assert!(a > 0.0, "{m} active");
            (2.0 * a + w) / (strength * arm)
        };
        let (r1, r2) = (ratio("M1", 100.0), ratio("M2", 50.0));
        assert!(
            (r1 - r2).abs() < 1e-9 * r1.abs(),
            "step {step}: {r1} vs {r2}"
        );
    }
    // Min/max: both muscles at the same activity; MR_MinMaxAux with weights 0 and the v3
    // RecruitmentSolver give the same.
    let strict = ok(common::try_study(
        "recruitment.any",
        &with_criterion("    InverseDynamics.Criterion.Type = MR_MinMaxStrict;"),
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let (a1, a2) = (activity(&strict, "M1"), activity(&strict, "M2"));
    assert!(
        a1.iter().zip(&a2).all(|(x, y)| (x - y).abs() < 1e-7),
        "{a1:?} {a2:?}"
    );
    for setting in [
        "    InverseDynamics.Criterion = { Type = MR_MinMaxAux; AuxQuadraticTerm.Weight = 0; };",
        "    RecruitmentSolver = MinMaxSimplex;",
        "    RecruitmentSolver = MinMaxOOSolQP; RecruitmentQpPenalty = 1e-6;",
    ] {
        let other = ok(common::try_study(
            "recruitment.any",
            &with_criterion(setting),
            "Main.Study",
            Operation::InverseDynamics,
        ));
        let b1 = activity(&other, "M1");
        assert!(
            a1.iter().zip(&b1).all(|(x, y)| (x - y).abs() < 1e-5),
            "{setting}: {a1:?} {b1:?}"
        );
    }
}

/// `AnyKinCoM` over a folder of segments and `AnyKinMeasureLinComb` over two joints, on the
/// kicking leg: the centre of mass is the mass-weighted mean of the segments' (their origins
/// are their centres of mass), with its velocity and acceleration; the combination is
/// hip − knee + 0.5 with its rates.
#[test]
fn centre_of_mass_and_linear_combination_measures() {
    let probes = "    AnyKinCoM Centre = { AnyFolder &All = Main.Leg; };
    AnyKinMeasureLinComb Difference = {
      AnyRevoluteJoint &A = .Hip;
      AnyRevoluteJoint &B = .Knee;
      Coef = {{1, -1}};
      Const = {0.5};
    };
  };

  AnyBodyStudy Kick = {";
    let text = KICK.replacen("  };\n\n  AnyBodyStudy Kick = {", probes, 1);
    let result = ok(common::try_study(
        "kick.any",
        &text,
        "Main.Kick",
        Operation::Kinematics,
    ));
    let vector = |name: &str, step: usize| common::vector(&result, name, step);
    let (m1, m2) = (7.5, 3.5);
    for step in [0, 13, 49] {
        for (output, member) in [("Pos", "r"), ("Vel", "rDot"), ("Acc", "rDDot")] {
            let centre = vector(&format!("Main.Leg.Centre.{output}"), step);
            let thigh = vector(&format!("Main.Leg.Thigh.{member}"), step);
            let shank = vector(&format!("Main.Leg.Shank.{member}"), step);
            for k in 0..3 {
                let expected = (m1 * thigh[k] + m2 * shank[k]) / (m1 + m2);
                assert!(
                    (centre[k] - expected).abs() < 1e-12,
                    "{output}[{k}] at step {step}"
                );
            }
        }
        for output in ["Pos", "Vel", "Acc"] {
            let difference = vector(&format!("Main.Leg.Difference.{output}"), step)[0];
            let hip = vector(&format!("Main.Leg.Hip.{output}"), step)[0];
            let knee = vector(&format!("Main.Leg.Knee.{output}"), step)[0];
            let constant = if output == "Pos" { 0.5 } else { 0.0 };
            assert!(
                (difference - (hip - knee + constant)).abs() < 1e-12,
                "{output} at step {step}"
            );
        }
    }
}

/// `KinSolOverDeterminate` (docs/mechanics.md §2.5): the bar driven twice, −10° + 40°/s and
/// −20° + 60°/s, both Soft (the drivers' default): the hinge takes the least-squares
/// compromise, the mean, and its rate the mean rate; made Hard, the second driver wins
/// exactly. The determinate solver refuses the seven constraints with AnyBody's KIN2.
#[test]
fn the_over_determinate_solver_balances_soft_drivers() {
    let second = "    AnyKinEqSimpleDriver Second = {
      AnyRevoluteJoint &Joint = .Hinge;
      DriverPos = {-20*pi/180};
      DriverVel = {60*pi/180};
      Reaction.Type = {Off};
    };
    AnyMuscleModel Constant";
    let text = BAR.replacen("    AnyMuscleModel Constant", second, 1);
    let refused = common::try_study("hinged_bar.any", &text, "Main.Study", Operation::Kinematics);
    assert_eq!(refused.status, RunStatus::Failed);
    assert_eq!(
        rendered(&refused),
        [
            "ERROR(OBJ.MCH.KIN2): hinged_bar.any(43): Study.InitialConditions: Model is kinematically over-constrained"
        ]
    );
    let solver = "    Gravity = {0, -9.81, 0};\n    Kinematics.SolverType = KinSolOverDeterminate;";
    let text = text.replace("    Gravity = {0, -9.81, 0};", solver);
    let result = ok(common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Study",
        Operation::Kinematics,
    ));
    let times = result.numbers("t").expect("t");
    let angle = |name: &str| first_components(&result, name);
    let (pos, vel) = (angle("Main.Model.Hinge.Pos"), angle("Main.Model.Hinge.Vel"));
    for (k, &t) in times.iter().enumerate() {
        let mean = ((-10.0 + 40.0 * t) + (-20.0 + 60.0 * t)) / 2.0;
        assert!(
            (pos[k] - mean.to_radians()).abs() < 1e-9,
            "t = {t}: {} vs {mean}°",
            pos[k].to_degrees()
        );
        assert!((vel[k] - 50f64.to_radians()).abs() < 1e-9);
    }
    // Weighed by `WeightFun` (AMMR's weak mannequin drivers): the weighted mean.
    let weighed = text.replace(
        "      DriverVel = {60*pi/180};",
        "      DriverVel = {60*pi/180};\n      AnyFunConst Weak = { Value = {0.25}; };\n      WeightFun = {&Weak};",
    );
    assert_ne!(weighed, text);
    let result = ok(common::try_study(
        "hinged_bar.any",
        &weighed,
        "Main.Study",
        Operation::Kinematics,
    ));
    let pos = first_components(&result, "Main.Model.Hinge.Pos");
    for (k, &t) in result.numbers("t").expect("t").iter().enumerate() {
        let mean = ((-10.0 + 40.0 * t) + 0.25 * (-20.0 + 60.0 * t)) / 1.25;
        assert!(
            (pos[k] - mean.to_radians()).abs() < 1e-9,
            "t = {t}: {} vs {mean}°",
            pos[k].to_degrees()
        );
    }
    let hard = text.replace(
        "      DriverVel = {60*pi/180};",
        "      DriverVel = {60*pi/180};\n      CType = {Hard};",
    );
    let result = ok(common::try_study(
        "hinged_bar.any",
        &hard,
        "Main.Study",
        Operation::Kinematics,
    ));
    let pos = first_components(&result, "Main.Model.Hinge.Pos");
    let times = result.numbers("t").expect("t");
    for (k, &t) in times.iter().enumerate() {
        assert!(
            (pos[k] - (-20.0 + 60.0 * t).to_radians()).abs() < 1e-9,
            "t = {t}"
        );
    }
}

/// The muscle's power: the only force doing work on the bar (the driver's reaction is off),
/// so Pmt = −Fm·LmtDot is the rate of the bar's energy; Pmet is Pmt / 0.25 while the muscle
/// shortens, and the study's Pmet their sum.
#[test]
fn the_muscle_power_lifts_the_bar() {
    let result = ok(common::try_study(
        "hinged_bar.any",
        BAR,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let pmt = series(&result, "Main.Model.Lifter.Pmt");
    let pmet = series(&result, "Main.Model.Lifter.Pmet");
    let study = series(&result, "Main.Study.Pmet");
    let vector = |name: &str, step: usize| common::vector3(&result, name, step);
    for step in [0, 5, 10] {
        let v = vector("Main.Model.Bar.rDot", step);
        let a = vector("Main.Model.Bar.rDDot", step);
        let w = vector("Main.Model.Bar.omega", step);
        let alpha = vector("Main.Model.Bar.omegaDot", step);
        // Planar motion about z: ω·Jα = Jzz ω_z α_z.
        let rate = v.dot(&a) + 0.03 * w.z * alpha.z + 9.81 * v.y;
        assert!(
            (pmt[step] - rate).abs() < 1e-9,
            "step {step}: {} vs {rate}",
            pmt[step]
        );
        assert!(pmt[step] > 0.0);
        assert!((pmet[step] - pmt[step] / 0.25).abs() < 1e-12);
        assert!((study[step] - pmet[step]).abs() < 1e-12);
    }
}

/// A spring-damper written as an expression of the state (docs/mechanics.md §1.6:
/// `F = -10*.HingeJoint.Pos;`): on the massless bar without gravity, the driver's reaction is
/// exactly the spring and damper torque it works against, 10 θ + 2 θ̇; the same through an
/// `AnyKinLinear` spring on the tip.
#[test]
fn loads_may_read_the_measures_of_the_state() {
    let spring = "    AnyForce Spring = {
      AnyRevoluteJoint &Joint = .Hinge;
      F = {-10*.Hinge.Pos[0] - 2*.Hinge.Vel[0]};
    };
    AnyForce Pull = {
      AnyKinLinear Tip = { AnyRefFrame &A = ..Ground; AnyRefFrame &B = ..Bar.MuscleInsertion; Ref = -1; };
      F = {-5*Tip.Pos[0], 0, 0};
    };
    AnyMuscleModel Constant";
    let text = BAR
        .replacen("    AnyMuscleModel Constant", spring, 1)
        .replace(
            "      Mass = 1;\n      Jii = {0.003, 0.03, 0.03};",
            "      Mass = 0;\n      Jii = {0, 0, 0};",
        )
        .replace(
            "      Reaction.Type = {Off};\n    };\n    AnyForce Spring",
            "    };\n    AnyForce Spring",
        )
        .replace("    Gravity = {0, -9.81, 0};", "    Gravity = {0, 0, 0};");
    let text = without(&text, "    AnyMuscleViaPoint Lifter = {");
    let result = ok(common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let first = |name: &str| first_components(&result, name);
    let (angle, rate, torque) = (
        first("Main.Model.Hinge.Pos"),
        first("Main.Model.Hinge.Vel"),
        first("Main.Model.Lift.Reaction.Fout"),
    );
    let tip = &result.series["Main.Model.Bar.MuscleInsertion.r"];
    for k in 0..angle.len() {
        let (x, y) = (
            tip[k][0].as_f64().expect("x"),
            tip[k][1].as_f64().expect("y"),
        );
        // The pull −5x along global x at the tip (x, y) has the moment 5 x y about z.
        let spring = result.series["Main.Model.Spring.Fout"][k][0]
            .as_f64()
            .expect("number");
        assert!(
            (spring + 10.0 * angle[k] + 2.0 * rate[k]).abs() < 1e-12,
            "Spring.Fout"
        );
        let expected = 10.0 * angle[k] + 2.0 * rate[k] - 5.0 * x * y;
        assert!(
            (torque[k] - expected).abs() < 1e-9,
            "step {k}: {} vs {expected}",
            torque[k]
        );
    }
}

/// Settings copied from another study (the two-arm model of recruitment lesson 6:
/// `InverseDynamics.Criterion.Type = MasterCriterion.Type;`): the copy follows the master's
/// values, and a member the master leaves at its default keeps the default.
#[test]
fn settings_may_name_another_studys_settings() {
    let copy = "  AnyBodyStudy Copy = {
    AnyFolder &Model = .Model;
    Gravity = .Study.Gravity;
    nStep = 11;
    AnyFolder &MasterCriterion = .Study.InverseDynamics.Criterion;
    InverseDynamics.Criterion.Type = MasterCriterion.Type;
    InverseDynamics.Criterion.Power = MasterCriterion.Power;
    InverseDynamics.Criterion.UpperBoundOnOff = MasterCriterion.UpperBoundOnOff;
  };
};
";
    let text = with_criterion("    InverseDynamics.Criterion.Type = MR_Linear;");
    let end = text.rfind("};").expect("end of Main");
    let text = format!("{}{copy}", &text[..end]);
    let master = ok(common::try_study(
        "recruitment.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let copied = ok(common::try_study(
        "recruitment.any",
        &text,
        "Main.Copy",
        Operation::InverseDynamics,
    ));
    for m in ["M1", "M2"] {
        let a = series(&master, &format!("Main.Model.{m}.Fm"));
        let b = series(&copied, &format!("Main.Model.{m}.Fm"));
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9), "{m}");
    }
    // MR_Linear: the weaker muscle idle in the copy too.
    assert!(
        series(&copied, "Main.Model.M2.Fm")
            .iter()
            .all(|f| f.abs() < 1e-6)
    );
}

/// The v3 (2007) class and member names (docs/mechanics.md §0): `AnyViaPointMuscle`,
/// `AnyGeneralMuscle` with `ForceDirection`, the operation `InverseDynamicAnalysis`; they run
/// as the current ones.
#[test]
fn the_v3_names_run_as_the_current_ones() {
    let current = ok(common::try_study(
        "hinged_bar.any",
        BAR,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let v3 = BAR.replace("AnyMuscleViaPoint Lifter", "AnyViaPointMuscle Lifter");
    let (study, operation) =
        mech::split_operation("Main.Study.InverseDynamicAnalysis").expect("v3 name");
    let analysis = common::loaded("hinged_bar.any", &v3);
    let old = ok(common::run_analysis(&analysis, study, operation));
    assert_eq!(
        series(&current, "Main.Model.Lifter.Fm"),
        series(&old, "Main.Model.Lifter.Fm")
    );
    // A generic muscle on the hinge lifting the bar: ForceDirection = 1 acts in the positive
    // direction of the angle (NonNegative).
    let generic = "    AnyGeneralMuscle Lifter = {
      ForceDirection = 1;
      AnyMuscleModel &Strength = .Constant;
      AnyRevoluteJoint &Angle = .Hinge;
    };";
    let start = BAR
        .find("    AnyMuscleViaPoint Lifter = {")
        .expect("muscle");
    let end = start + BAR[start..].find("\n    };").expect("end") + "\n    };".len();
    let text = format!("{}{generic}{}", &BAR[..start], &BAR[end..]);
    let result = ok(common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let fm = series(&result, "Main.Model.Lifter.Fm");
    let angle = first_components(&result, "Main.Model.Hinge.Pos");
    for (k, &theta) in angle.iter().enumerate() {
        // The joint torque that holds the bar (centre of mass 0.5 m out) plus its inertia.
        assert!(fm[k] > 0.0);
        assert!(
            (fm[k] - 9.81 * 0.5 * theta.cos()).abs() < 0.05,
            "step {k}: {} N·m",
            fm[k]
        );
    }
}

/// A `Bilateral` recruited actuator on the bar's hinge acts either way: against gravity and
/// a moment 20·cos 2πt that outgrows it, the actuator's signed activity times its strength is
/// the torque the hinge needs.
#[test]
fn a_bilateral_actuator_acts_both_ways() {
    let actuator = "    AnyRecruitedActuator Motor = {
      Type = Bilateral;
      Strength = 100;
      AnyRevoluteJoint &Joint = .Hinge;
    };
    AnyMoment3D Twist = { AnySeg &On = .Bar; M = {0, 0, 20*cos(2*pi*t)}; };";
    let start = BAR
        .find("    AnyMuscleViaPoint Lifter = {")
        .expect("muscle");
    let end = start + BAR[start..].find("\n    };").expect("end") + "\n    };".len();
    let text = format!("{}{actuator}{}", &BAR[..start], &BAR[end..]);
    let result = ok(common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let activity = series(&result, "Main.Model.Motor.Activity");
    let times = result.numbers("t").expect("t");
    let angle = first_components(&result, "Main.Model.Hinge.Pos");
    let (mut positive, mut negative) = (false, false);
    for (k, &t) in times.iter().enumerate() {
        // Gravity's moment about the hinge, the bar's inertia (constant speed: none), the
        // applied moment: the actuator makes up the rest.
        let needed = 9.81 * 0.5 * angle[k].cos() - 20.0 * (std::f64::consts::TAU * t).cos();
        assert!(
            (activity[k] * 100.0 - needed).abs() < 1e-6,
            "t = {t}: {} vs {needed}",
            activity[k] * 100.0
        );
        positive |= activity[k] > 0.01;
        negative |= activity[k] < -0.01;
    }
    assert!(positive && negative);
    let max = series(&result, "Main.Study.MaxRecruitedActuatorActivity");
    assert!((max[0] - activity[0].abs()).abs() < 1e-12);
}

/// `AnyOutputFun` (docs/mechanics.md §2.3, the kick lesson's `BallVel`): its `Val` is evaluated at every
/// step from the run's outputs, a segment's velocity, a node's position, the study's
/// `MaxMuscleActivity`; the series is the function's name.
#[test]
fn output_functions_are_evaluated_at_every_step() {
    let functions = "    AnyOutputFun BallVel = {
      Val = 1.5*Main.Leg.Shank.Mass*Main.Leg.Shank.rDot[0]/(0.2 + Main.Leg.Shank.Mass);
    };
    AnyOutputFun FootHeight = { Val = Main.Leg.Shank.Distal.r[1]; };
    AnyOutputFun MaxAct = { Val = .MaxMuscleActivity; };
    nStep = 50;";
    let text = KICK.replacen("    nStep = 50;", functions, 1);
    let result = ok(common::try_study(
        "kick.any",
        &text,
        "Main.Kick",
        Operation::InverseDynamics,
    ));
    let ball = series(&result, "Main.Kick.BallVel");
    let height = series(&result, "Main.Kick.FootHeight");
    let max = series(&result, "Main.Kick.MaxAct");
    assert_eq!(ball.len(), 50);
    for k in 0..50 {
        let speed = result.series["Main.Leg.Shank.rDot"][k][0]
            .as_f64()
            .expect("number");
        assert!(
            (ball[k] - 1.5 * 3.5 * speed / 3.7).abs() < 1e-12,
            "BallVel at step {k}"
        );
        let foot = result.series["Main.Leg.Shank.Distal.r"][k][1]
            .as_f64()
            .expect("number");
        assert!((height[k] - foot).abs() < 1e-15);
        assert_eq!(max[k], 0.0);
    }
}

/// Variables of the study that follow the motion (the tutorials' hand-written checks in
/// `InverseDynamics = {...}`) are reported at every step; constant ones and settings are not.
#[test]
fn the_studys_own_variables_are_outputs_at_every_step() {
    let text = BAR.replacen(
        "    nStep = 11;\n",
        "    nStep = 11;\n    AnyVar Scale = 2;\n    InverseDynamics = {\n      AnyVar Degrees = Main.Model.Hinge.Pos[0]*180/pi;\n      AnyVec3 Tip = Main.Model.Bar.MuscleInsertion.r*.Scale;\n      AnyVar Clock = 10*t;\n    };\n",
        1,
    );
    assert_ne!(text, BAR);
    let result = ok(common::try_study(
        "bar.any",
        &text,
        "Main.Study",
        Operation::InverseDynamics,
    ));
    let times = series(&result, "t");
    let degrees = series(&result, "Main.Study.InverseDynamics.Degrees");
    let clock = series(&result, "Main.Study.InverseDynamics.Clock");
    let insertion = &result.series["Main.Model.Bar.MuscleInsertion.r"];
    let tip = &result.series["Main.Study.InverseDynamics.Tip"];
    for (i, &t) in times.iter().enumerate() {
        near(degrees[i], -10.0 + 40.0 * t, "Degrees");
        near(clock[i], 10.0 * t, "Clock");
        for k in 0..3 {
            let expected = 2.0 * insertion[i][k].as_f64().expect("number");
            let actual = tip[i][k].as_f64().expect("number");
            assert!((actual - expected).abs() < 1e-12, "Tip[{k}] at {t}");
        }
    }
    assert!(!result.series.contains_key("Main.Study.Scale"));
    assert!(!result.series.contains_key("Main.Study.nStep"));
}

/// `KinSolOverDeterminate` from a start far from the fit (docs/mechanics.md §2.5): the bar's
/// tip pulled, Softly, towards two points at 130° and 170° on the circle it sweeps, from the
/// load-time pose at 0°: the damped steps and the stop once the fit no longer improves
/// still reach the least-squares compromise, 150°, to 1e-9 rad, with the hinge exact.
#[test]
fn the_over_determinate_solver_reaches_a_far_fit_with_the_hinge_kept() {
    let targets = "    AnyKinLinear Tip = {
      AnyRefFrame &OnGround = .Ground;
      AnyRefFrame &OnBar = .Bar.Tip;
    };
    AnyKinEqSimpleDriver Towards130 = {
      AnyKinLinear &Tip = .Tip;
      DriverPos = {cos(130*pi/180), sin(130*pi/180), 0};
      DriverVel = {0, 0, 0};
      Reaction.Type = {Off, Off, Off};
    };
    AnyKinEqSimpleDriver Towards170 = {
      AnyKinLinear &Tip = .Tip;
      DriverPos = {cos(170*pi/180), sin(170*pi/180), 0};
      DriverVel = {0, 0, 0};
      Reaction.Type = {Off, Off, Off};
    };
    AnyMuscleModel Constant";
    let lift = "    AnyKinEqSimpleDriver Lift = {
      AnyRevoluteJoint &Joint = .Hinge;
      DriverPos = {-10*pi/180};
      DriverVel = {40*pi/180};
      Reaction.Type = {Off};
    };
";
    assert!(BAR.contains(lift));
    let text = BAR
        .replacen(lift, "", 1)
        .replacen("    AnyMuscleModel Constant", targets, 1)
        .replacen(
            "      AnyRefNode Hinge = { sRel = {-0.5, 0, 0}; };",
            "      AnyRefNode Hinge = { sRel = {-0.5, 0, 0}; };\n      AnyRefNode Tip = { sRel = {0.5, 0, 0}; };",
            1,
        )
        .replacen(
            "    Gravity = {0, -9.81, 0};",
            "    Gravity = {0, -9.81, 0};\n    Kinematics.SolverType = KinSolOverDeterminate;\n    InitialConditions.SolverType = KinSolOverDeterminate;",
            1,
        );
    let result = ok(common::try_study(
        "hinged_bar.any",
        &text,
        "Main.Study",
        Operation::Kinematics,
    ));
    let pos = first_components(&result, "Main.Model.Hinge.Pos");
    for angle in pos {
        assert!(
            (angle - 150f64.to_radians()).abs() < 1e-9,
            "{}° instead of 150°",
            angle.to_degrees()
        );
    }
    // The hinge holds: the bar's hinge node stays at the ground's origin.
    let hinge_at = common::vector3(&result, "Main.Model.Bar.Hinge.r", 0);
    assert!(hinge_at.norm() < 1e-9, "{hinge_at}");
}
