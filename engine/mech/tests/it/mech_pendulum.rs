//! A pendulum on a revolute joint, driven with constant angular acceleration: kinematics and
//! inverse dynamics against the closed form. The models are written for these tests.
//!
//! Closed form, with θ(t) = θ₀ + ω₀ t + ½ α t², the centre of mass at distance l from the
//! hinge along the segment's x axis and gravity −g along global y: the driver's reaction (the
//! motor torque) is `m g l cos θ + (J_zz + m l²) α`, and the hinge pulls the segment with
//! `m (a_c − g)`, where `a_c = l α (−sin θ, cos θ) − l θ̇² (cos θ, sin θ)`.

use anyscript_mech::{self as mech, Operation, RunResult, RunStatus};
use anyscript_model::analysis::Analysis;
use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::common::{self, close, vector};

fn analyse(text: &str) -> Analysis {
    common::analyse("Main.any", text)
}

/// Runs `operation` of `study` in `analysis`, which must run to its end.
fn run(analysis: &Analysis, study: &str, operation: Operation) -> RunResult {
    common::ok(common::run_analysis(analysis, study, operation))
}

const M: f64 = 2.0;
const L: f64 = 0.5;
const G: f64 = 9.81;
const JZZ: f64 = 0.04;
const THETA0: f64 = -1.2;
const OMEGA0: f64 = 0.8;
const ALPHA: f64 = 0.6;

const PENDULUM: &str = "
Main = {
  AnyFolder Model = {
    AnyFixedRefFrame Ground = {
      AnyRefNode Hinge = { sRel = {0, 0, 0}; };
    };
    AnySeg Arm = {
      r0 = {0.3, -0.4, 0};
      Mass = 2;
      Jii = {0.01, 0.05, 0.04};
      AnyRefNode Top = { sRel = {-0.5, 0, 0}; };
      AnyRefNode Tip = { sRel = {0.5, 0, 0}; };
    };
    AnyRevoluteJoint Hinge = {
      Axis = z;
      AnyRefNode &G = .Ground.Hinge;
      AnyRefNode &A = .Arm.Top;
    };
    AnyKinEqSimpleDriver Motion = {
      AnyRevoluteJoint &J = .Hinge;
      DriverPos = {-1.2};
      DriverVel = {0.8};
      DriverAcc = {0.6};
    };
  };
  AnyBodyStudy Study = {
    AnyFolder &Model = .Model;
    Gravity = {0, -9.81, 0};
    tEnd = 2;
    nStep = 21;
  };
};
";

/// The fixture's driver of the hinge, as the variants replace it.
const MOTION: &str = "    AnyKinEqSimpleDriver Motion = {
      AnyRevoluteJoint &J = .Hinge;
      DriverPos = {-1.2};
      DriverVel = {0.8};
      DriverAcc = {0.6};
    };";

#[test]
fn pendulum_kinematics_follow_the_closed_form() {
    let analysis = analyse(PENDULUM);
    let result = run(&analysis, "Main.Study", Operation::Kinematics);
    assert_eq!(result.steps, 21);
    let times = result.numbers("t").expect("t");
    assert_eq!(times.len(), 21);
    close(times[0], 0.0, 1e-15, "first time");
    close(times[20], 2.0, 1e-15, "last time");
    for (i, &t) in times.iter().enumerate() {
        let theta = THETA0 + OMEGA0 * t + 0.5 * ALPHA * t * t;
        let rate = OMEGA0 + ALPHA * t;
        let (s, c) = theta.sin_cos();
        let r = vector(&result, "Main.Model.Arm.r", i);
        close(r[0], L * c, 1e-12, "x");
        close(r[1], L * s, 1e-12, "y");
        close(r[2], 0.0, 1e-12, "z");
        let tip = vector(&result, "Main.Model.Arm.Tip.r", i);
        close(tip[0], 2.0 * L * c, 1e-12, "tip x");
        close(tip[1], 2.0 * L * s, 1e-12, "tip y");
        let v = vector(&result, "Main.Model.Arm.rDot", i);
        close(v[0], -L * s * rate, 1e-12, "vx");
        close(v[1], L * c * rate, 1e-12, "vy");
        let a = vector(&result, "Main.Model.Arm.rDDot", i);
        close(a[0], -L * s * ALPHA - L * c * rate * rate, 1e-12, "ax");
        close(a[1], L * c * ALPHA - L * s * rate * rate, 1e-12, "ay");
        let w = vector(&result, "Main.Model.Arm.omega", i);
        close(w[2], rate, 1e-12, "omega");
        let wd = vector(&result, "Main.Model.Arm.omegaDot", i);
        close(wd[2], ALPHA, 1e-12, "omegaDot");
        let pos = vector(&result, "Main.Model.Hinge.Pos", i);
        close(pos[0], theta, 1e-12, "joint angle");
        close(
            vector(&result, "Main.Model.Hinge.Vel", i)[0],
            rate,
            1e-12,
            "joint rate",
        );
    }
}

#[test]
fn pendulum_torque_is_gravity_plus_inertia() {
    // The driver's reaction is On: 6 reactions for 6 DOF, so AnyBody's MUS1 warning and the
    // notice that there are no muscles, as for Kick1 (docs/mechanics.md §3.4).
    let analysis = analyse(PENDULUM);
    let result = run(&analysis, "Main.Study", Operation::InverseDynamics);
    let notices: Vec<_> = result.messages.iter().map(|m| m.rendered()).collect();
    assert_eq!(
        notices,
        [
            "WARNING(OBJ.MCH.MUS1): Main.any(26): Study: The muscles in the model are not loaded due to kinetically over-constrained mechanical system.",
            "NOTICE(OBJ1): Main.any(26): Study.InverseDynamics: No muscles or other recruited actuators in the model."
        ]
    );
    let times = result.numbers("t").expect("t");
    for (i, &t) in times.iter().enumerate() {
        let theta = THETA0 + OMEGA0 * t + 0.5 * ALPHA * t * t;
        let rate = OMEGA0 + ALPHA * t;
        let (s, c) = theta.sin_cos();
        let torque = M * G * L * c + (JZZ + M * L * L) * ALPHA;
        let driver = vector(&result, "Main.Model.Motion.Reaction.Fout", i);
        close(driver[0], torque, 1e-9, "motor torque");
        let joint = vector(&result, "Main.Model.Hinge.Constraints.Reaction.Fout", i);
        let ax = -L * s * ALPHA - L * c * rate * rate;
        let ay = L * c * ALPHA - L * s * rate * rate;
        close(joint[0], M * ax, 1e-9, "hinge force x");
        close(joint[1], M * (ay + G), 1e-9, "hinge force y");
        close(joint[2], 0.0, 1e-9, "hinge force z");
        close(joint[3], 0.0, 1e-9, "hinge moment");
        close(joint[4], 0.0, 1e-9, "hinge moment");
    }
}

/// The same hinge with the segment's principal axes tilted 0.3 rad about x against the joint
/// axis, the centre of mass on the axis: the joint must supply `J α + ω × J ω` about the
/// centre of mass, the driver its z component and the out-of-plane equations the rest.
#[test]
fn tilted_inertia_needs_the_gyroscopic_moment() {
    let text = PENDULUM
        .replace(
            "AnyRefNode Top = { sRel = {-0.5, 0, 0}; };",
            "AnyRefNode Top = { sRel = {0, 0, 0}; ARel = RotMat(0.3, x); };",
        )
        .replace("r0 = {0.3, -0.4, 0};", "r0 = {0, 0, 0};");
    let analysis = analyse(&text);
    let result = run(&analysis, "Main.Study", Operation::InverseDynamics);
    let times = result.numbers("t").expect("t");
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.01, 0.05, 0.04));
    let tilt = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3).into_inner();
    for (i, &t) in times.iter().enumerate() {
        let theta = THETA0 + OMEGA0 * t + 0.5 * ALPHA * t * t;
        let rate = OMEGA0 + ALPHA * t;
        let rot =
            Rotation3::from_axis_angle(&Vector3::z_axis(), theta).into_inner() * tilt.transpose();
        let axes = Matrix3::from_row_slice(&axes_rows(&result, i));
        assert!(axes.iter().all(|x| x.is_finite()));
        for (got, want) in axes.iter().zip(rot.iter()) {
            close(*got, *want, 1e-12, "axes");
        }
        let j = rot * inertia * rot.transpose();
        let omega = Vector3::new(0.0, 0.0, rate);
        let alpha = Vector3::new(0.0, 0.0, ALPHA);
        let moment = j * alpha + omega.cross(&(j * omega));
        let joint = vector(&result, "Main.Model.Hinge.Constraints.Reaction.Fout", i);
        let driver = vector(&result, "Main.Model.Motion.Reaction.Fout", i);
        // Moments of the orientation equations x_a·z_b and y_a·z_b: λ₄ (z × x) + λ₅ (z × y).
        close(-joint[4], moment.x, 1e-9, "moment x");
        close(joint[3], moment.y, 1e-9, "moment y");
        close(driver[0], moment.z, 1e-9, "moment z");
        close(joint[1], M * G, 1e-9, "weight");
    }
}

fn axes_rows(result: &RunResult, step: usize) -> Vec<f64> {
    result.series["Main.Model.Arm.Axes"][step]
        .as_array()
        .expect("rows")
        .iter()
        .flat_map(common::numbers)
        .collect()
}

/// The pendulum driven by the height of its tip: an `AnyKinLinear` from the hinge to the tip,
/// its y component picked by `MeasureOrganizer`, moving as y(t) = −0.6 + 0.5 t. Then
/// θ = asin(y / 2l), and the driver's reaction is the vertical force at the tip that balances
/// gravity and inertia about the hinge: `F = (m g l cos θ + (J + m l²) θ̈) / (2 l cos θ)`,
/// with `θ̈ = (ÿ + 2 l sin θ θ̇²) / (2 l cos θ)`.
#[test]
fn a_linear_measure_drives_the_tip_height() {
    assert!(PENDULUM.contains(MOTION));
    let text = PENDULUM.replace(
        MOTION,
        "    AnyKinLinear TipPos = {
      AnyRefNode &From = .Ground.Hinge;
      AnyRefNode &To = .Arm.Tip;
    };
    AnyKinEqSimpleDriver Motion = {
      AnyKinLinear &Tip = .TipPos;
      MeasureOrganizer = {1};
      DriverPos = {-0.6};
      DriverVel = {0.5};
    };",
    );
    let text = text.replace("tEnd = 2;", "tEnd = 1;");
    let analysis = analyse(&text);
    let info = mech::model_information(&analysis, "Main.Study").expect("a study");
    assert_eq!((info.constraints.joints, info.constraints.drivers), (5, 1));
    let result = run(&analysis, "Main.Study", Operation::InverseDynamics);
    let times = result.numbers("t").expect("t");
    for (i, &t) in times.iter().enumerate() {
        let (y, rate_y) = (-0.6 + 0.5 * t, 0.5);
        let theta = (y / (2.0 * L)).asin();
        let (s, c) = theta.sin_cos();
        let rate = rate_y / (2.0 * L * c);
        let accel = (2.0 * L * s * rate * rate) / (2.0 * L * c);
        let r = vector(&result, "Main.Model.Arm.r", i);
        close(r[0], L * c, 1e-12, "x");
        close(r[1], L * s, 1e-12, "y");
        close(
            vector(&result, "Main.Model.Motion.Pos", i)[0],
            y,
            1e-12,
            "driven height",
        );
        let w = vector(&result, "Main.Model.Arm.omegaDot", i);
        close(w[2], accel, 1e-10, "angular acceleration");
        let force = (M * G * L * c + (JZZ + M * L * L) * accel) / (2.0 * L * c);
        close(
            vector(&result, "Main.Model.Motion.Reaction.Fout", i)[0],
            force,
            1e-9,
            "tip force",
        );
    }
}

/// An `AnyKinEq` (an "other" constraint) holding the tip's x at the hinge's: the pendulum
/// hangs straight down, and the constraint's reaction is zero there.
#[test]
fn an_any_kin_eq_is_an_other_constraint() {
    let text = PENDULUM.replace(
        MOTION,
        "    AnyKinEq Hanging = {
      AnyKinLinear Tip = {
        AnyRefNode &From = ..Ground.Hinge;
        AnyRefNode &To = ..Arm.Tip;
        Ref = -1;
      };
      MeasureOrganizer = {0};
    };",
    );
    // Start turned down: lying along x, the tip's x does not change with the angle, and the
    // constraint would be dependent on the hinge's (a singular Jacobian).
    let text = text.replace(
        "r0 = {0.3, -0.4, 0};",
        "r0 = {0.3, -0.4, 0}; Axes0 = RotMat(-1.2, z);",
    );
    let analysis = analyse(&text);
    let info = mech::model_information(&analysis, "Main.Study").expect("a study");
    assert_eq!(
        (
            info.constraints.joints,
            info.constraints.drivers,
            info.constraints.other,
            info.constraints.total
        ),
        (5, 0, 1, 6)
    );
    assert_eq!(info.statics, mech::Statics::Determinate);
    assert!(
        info.text()
            .contains("Other:\n0: Main.Model.Hanging (1constr.)  Segments(1): Arm\n"),
        "{}",
        info.text()
    );
    let result = run(&analysis, "Main.Study", Operation::InverseDynamics);
    let r = vector(&result, "Main.Model.Arm.r", 3);
    close(r[0], 0.0, 1e-12, "x");
    close(r[1], -L, 1e-12, "y");
    let reaction = vector(&result, "Main.Model.Hanging.Reaction.Fout", 3);
    close(reaction[0], 0.0, 1e-9, "reaction");
    let hinge = vector(&result, "Main.Model.Hinge.Constraints.Reaction.Fout", 3);
    close(hinge[1], M * G, 1e-9, "hinge carries the weight");
}

/// Driving the tip below the pendulum's reach (y < −2l from t = 0.2 on): the Newton
/// iterations cannot reduce the error, and the run stops at the first step out of reach with
/// AnyBody's message.
#[test]
fn an_unreachable_position_fails_with_the_relaxation_message() {
    let text = PENDULUM.replace(
        MOTION,
        "    AnyKinLinear TipPos = {
      AnyRefNode &From = .Ground.Hinge;
      AnyRefNode &To = .Arm.Tip;
    };
    AnyKinEqSimpleDriver Motion = {
      AnyKinLinear &Tip = .TipPos;
      MeasureOrganizer = {1};
      DriverPos = {-0.9};
      DriverVel = {-0.5};
    };",
    );
    let analysis = analyse(&text);
    let result = common::run_analysis(&analysis, "Main.Study", Operation::Kinematics);
    assert_eq!(result.status, RunStatus::Failed);
    let message = result.messages.last().expect("a message");
    // AnyBody's text, then which constraint is furthest off; the message is at that
    // driver's line.
    assert!(
        message
            .message
            .starts_with("Failed to resolve kinematic constraints. Newton relaxation too small. The largest error, "),
        "{}",
        message.message
    );
    assert!(
        message.message.ends_with(", is in Main.Model.Motion."),
        "{}",
        message.message
    );
    assert_eq!(message.object(), Some("Main.Model.Motion"));
    // t = 0.1 · step; out of reach after t = 0.2.
    assert_eq!(message.step(), Some(3));
    assert_eq!(result.steps, 3);
    assert!(
        message.rendered().starts_with("ERROR: Main.any("),
        "{}",
        message.rendered()
    );
    assert!(
        message.rendered().ends_with("(time step 3, t = 0.3)"),
        "{}",
        message.rendered()
    );
}

/// What the model gets wrong is reported by the run, never a panic: an organizer index past
/// the measure's components, a Fourier driver without its frequency.
#[test]
fn model_problems_fail_the_run_with_a_message() {
    let driver = "    AnyKinEqSimpleDriver Motion = {
      AnyRevoluteJoint &J = .Hinge;
      DriverPos = {-1.2};";
    let text = PENDULUM.replace(
        driver,
        "    AnyKinLinear TipPos = { AnyRefNode &To = .Arm.Tip; };
    AnyKinEqSimpleDriver Motion = {
      AnyKinLinear &Tip = .TipPos;
      MeasureOrganizer = {5};
      DriverPos = {-1.2};",
    );
    let analysis = analyse(&text);
    let result = common::run_analysis(&analysis, "Main.Study", Operation::Kinematics);
    assert_eq!(result.status, RunStatus::Failed);
    assert_eq!(
        result.messages[0].message,
        "Main.Model.Motion.MeasureOrganizer : an index exceeds the 3 components"
    );
    let text = PENDULUM.replace(
        "AnyKinEqSimpleDriver Motion",
        "AnyKinEqFourierDriver Motion",
    );
    let analysis = analyse(&text);
    let result = common::run_analysis(&analysis, "Main.Study", Operation::Kinematics);
    assert_eq!(result.status, RunStatus::Failed);
    assert_eq!(
        result.messages[0].message,
        "Main.Model.Motion.Freq : missing"
    );
    // Counting still works: the driver's one constraint is there.
    let info = result.model_information.expect("information");
    assert_eq!(info.constraints.drivers, 1);
}

/// `AnyKinMotion` with a driver function (`AnyFunPolynomial`, as `pendulum.any` of the
/// motion-capture tutorial): θ = 5 t − 0.4 t², which turns the pendulum past ±π several
/// times in 2 s (the driven angle is compared modulo 2π, and reported continuous), whatever
/// `DriverPos0` says.
#[test]
fn a_polynomial_driver_function_drives_past_half_a_turn() {
    let text = PENDULUM.replace(
        MOTION,
        "    AnyKinMotion Motion = {
      AnyRevoluteJoint &J = .Hinge;
      DriverPos0 = {1};
      AnyFunPolynomial DriverFun = { PolyCoef = {{0, 5, -0.4}}; };
    };",
    );
    let analysis = analyse(&text);
    let info = mech::model_information(&analysis, "Main.Study").expect("a study");
    assert_eq!((info.constraints.drivers, info.reactions.active), (1, 5));
    let result = run(&analysis, "Main.Study", Operation::Kinematics);
    let times = result.numbers("t").expect("t");
    for (i, &t) in times.iter().enumerate() {
        let theta = 5.0 * t - 0.4 * t * t;
        let r = vector(&result, "Main.Model.Arm.r", i);
        close(r[0], L * theta.cos(), 1e-12, "x");
        close(r[1], L * theta.sin(), 1e-12, "y");
        // Continuous past ±π: the angle reaches 8.4 rad at t = 2.
        close(
            vector(&result, "Main.Model.Hinge.Pos", i)[0],
            theta,
            1e-12,
            "angle",
        );
        close(
            vector(&result, "Main.Model.Motion.Pos", i)[0],
            theta,
            1e-12,
            "driven angle",
        );
        close(
            vector(&result, "Main.Model.Hinge.Vel", i)[0],
            5.0 - 0.8 * t,
            1e-12,
            "rate",
        );
        close(
            vector(&result, "Main.Model.Arm.omegaDot", i)[2],
            -0.8,
            1e-12,
            "acceleration",
        );
    }
}
