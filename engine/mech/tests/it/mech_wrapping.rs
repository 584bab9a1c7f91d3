//! `AnyMuscleShortestPath` over an `AnySurfCylinder` (docs/mechanics.md §4.1) on
//! `tests/fixtures/mech/wrapping.any`: the length against the closed form of a string around
//! a circle (tangent, arc, tangent) lifted by the axial offset, its rate against fourth-order
//! differences, the force that balances a moment through the wrapped moment arm, and the
//! penetration warning of a point inside the cylinder.

use anyscript_mech::{Operation, RunResult, RunStatus};

use crate::common;

const WRAP: &str = include_str!("../../../../tests/fixtures/mech/wrapping.any");

/// The fixture's cylinder on the hinge's axis, as the variants replace it.
const AXLE: &str = "      AnyRefNode Axle = {\n        sRel = {0, 0, -0.2};\n        AnySurfCylinder Drum = { Radius = 0.05; Length = 0.4; };\n      };\n";

/// Runs `operation` of the study of `text`, whatever comes of it.
fn attempt(text: &str, operation: Operation) -> (anyscript_model::analysis::Analysis, RunResult) {
    common::attempt("wrapping.any", text, operation)
}

fn run(text: &str, operation: Operation) -> RunResult {
    common::run("wrapping.any", text, operation)
}

/// The shortest path from (0, −0.3, 0) to the tip at angle θ (0.5 m out, 0.1 m up the axis)
/// outside a circle of radius 0.05 round the axis; and whether it touches the cylinder.
fn closed_form(theta: f64) -> (f64, bool) {
    let radius: f64 = 0.05;
    let (a, b) = ([0.0, -0.3], [0.5 * theta.cos(), 0.5 * theta.sin()]);
    let (ra, rb) = (0.3_f64, 0.5_f64);
    let between = ((a[0] * b[0] + a[1] * b[1]) / (ra * rb)).acos();
    let (ga, gb) = ((radius / ra).acos(), (radius / rb).acos());
    let planar_straight = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let (planar, wraps) = if between > ga + gb {
        (
            (ra * ra - radius * radius).sqrt()
                + (rb * rb - radius * radius).sqrt()
                + radius * (between - ga - gb),
            true,
        )
    } else {
        (planar_straight, false)
    };
    ((planar * planar + 0.01).sqrt(), wraps)
}

/// Tolerances of [`follows_closed_form`].
struct Tolerances {
    /// On the length.
    length: f64,
    /// The time step of the differences the rate is checked against.
    step: f64,
    /// On the rate.
    rate: f64,
}

/// Checks a run of the fixture (the bar turning from 1.65 rad at 0.95 rad/s) against the
/// closed form of its string's length at each bar angle: the length; its rate against
/// fourth-order differences of the closed form, where the stencil does not straddle the point
/// where the string leaves the surface (the length is only C¹ there); the massless bar's
/// balance, the muscle's moment −Fm·dL/dθ against the −10 N·m. The string must both wrap and
/// run straight more than three times.
fn follows_closed_form(
    result: &RunResult,
    closed_form: fn(f64) -> (f64, bool),
    tolerance: Tolerances,
) {
    let times = result.numbers("t").expect("t");
    let lmt = result.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    let lmt_dot = result.numbers("Main.Model.Wrapper.LmtDot").expect("LmtDot");
    let fm = result.numbers("Main.Model.Wrapper.Fm").expect("Fm");
    let (mut wrapped, mut straight) = (0, 0);
    for (k, &t) in times.iter().enumerate() {
        let theta = 1.65 + 0.95 * t;
        let (length, wraps) = closed_form(theta);
        assert!(
            (lmt[k] - length).abs() < tolerance.length,
            "t = {t}: {} vs {length}",
            lmt[k]
        );
        if wraps {
            wrapped += 1;
        } else {
            straight += 1;
        }
        let h = tolerance.step;
        let f = |dt: f64| closed_form(1.65 + 0.95 * (t + dt));
        let stencil: Vec<(f64, bool)> = [-2.0, -1.0, 1.0, 2.0].iter().map(|&m| f(m * h)).collect();
        if stencil.iter().all(|&(_, w)| w == wraps) {
            let rate = (-stencil[3].0 + 8.0 * stencil[2].0 - 8.0 * stencil[1].0 + stencil[0].0)
                / (12.0 * h);
            assert!(
                (lmt_dot[k] - rate).abs() < tolerance.rate,
                "LmtDot at t = {t}: {} vs {rate}",
                lmt_dot[k]
            );
        }
        let arm = lmt_dot[k] / 0.95;
        assert!(
            (fm[k] * arm + 10.0).abs() < 1e-8,
            "t = {t}: Fm {} arm {arm}",
            fm[k]
        );
    }
    assert!(
        wrapped > 3 && straight > 3,
        "{wrapped} wrapped, {straight} straight"
    );
}

#[test]
fn the_wrapped_length_is_the_unrolled_string() {
    let result = run(WRAP, Operation::InverseDynamics);
    let tolerance = Tolerances {
        length: 1e-12,
        step: 1e-3,
        rate: 1e-8,
    };
    follows_closed_form(&result, closed_form, tolerance);
}

#[test]
fn a_point_inside_the_cylinder_is_warned_about() {
    let text = WRAP.replace(
        "      AnyRefNode Origin = { sRel = {0, -0.3, 0}; };",
        "      AnyRefNode Origin = { sRel = {0, -0.03, 0}; };",
    );
    let result = run(&text, Operation::Kinematics);
    let warnings: Vec<&str> = result.messages.iter().map(|m| m.rendered()).collect();
    assert_eq!(
        warnings,
        [
            "WARNING(OBJ.MCH.KIN7): wrapping.any(31): Wrapper.SPLine: Penetration of surface: Drum: Via-point 'Origin' on 'SPLine' is located below the wrapping surface'Drum"
        ]
    );
}

/// The same cylinder carried by the bar (it turns about its own axis, which changes nothing):
/// the same lengths, rates and forces, so the moving surface's share of the gradient is right.
#[test]
fn a_cylinder_on_the_moving_segment_gives_the_same_path() {
    let fixed = run(WRAP, Operation::InverseDynamics);
    assert!(WRAP.contains(AXLE));
    let text = WRAP
        .replace(AXLE, "")
        .replace(
            "      AnyRefNode Tip = { sRel = {0.5, 0, 0.1}; };",
            &format!("      AnyRefNode Tip = {{ sRel = {{0.5, 0, 0.1}}; }};\n{AXLE}"),
        )
        .replace(".Ground.Axle.Drum", ".Bar.Axle.Drum");
    let carried = run(&text, Operation::InverseDynamics);
    for name in ["Lmt", "LmtDot", "Fm"] {
        let a = fixed
            .numbers(&format!("Main.Model.Wrapper.{name}"))
            .expect("series");
        let b = carried
            .numbers(&format!("Main.Model.Wrapper.{name}"))
            .expect("series");
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9 * (1.0 + x.abs()), "{name}: {x} vs {y}");
        }
    }
}

/// A cylinder off the hinge's axis on the moving bar: the rate of the wrapped length is the
/// derivative of the length (fourth-order differences over five close time points), so the
/// moving surface's share of the gradient is right.
#[test]
fn an_off_axis_cylinder_on_the_bar_moves_the_path_consistently() {
    let moved = AXLE.replace("sRel = {0, 0, -0.2};", "sRel = {0.2, -0.03, -0.2};");
    let wrapped = rate_matches_differences(&moved, "Drum", 20, &[0.05, 0.3, 0.6], 1e-8, 1e-9);
    assert!(wrapped > 0, "the cylinder is in the way at least once");
}

/// The string keeps its side: the bar turns back past the point where both ways round are
/// equally long (tip straight above the axis), and the string, caught on the left of the
/// cylinder, wraps further instead of jumping to the shorter way; its rate has no jump.
#[test]
fn the_string_keeps_its_side_of_the_cylinder() {
    let text = WRAP.replace("      DriverVel = {0.95};", "      DriverVel = {-0.6};");
    let result = run(
        &text.replace("      M = {0, 0, -10};", "      M = {0, 0, 10};"),
        Operation::Kinematics,
    );
    let times = result.numbers("t").expect("t");
    let lmt = result.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    let rate = result.numbers("Main.Model.Wrapper.LmtDot").expect("LmtDot");
    let mut longer = 0;
    for (k, &t) in times.iter().enumerate() {
        let theta = 1.65 - 0.6 * t;
        let (shortest, _) = closed_form(theta);
        if theta < std::f64::consts::FRAC_PI_2 - 0.05 {
            assert!(
                lmt[k] > shortest + 1e-6,
                "t = {t}: {} vs the shorter way {shortest}",
                lmt[k]
            );
            longer += 1;
        } else if theta > std::f64::consts::FRAC_PI_2 {
            assert!((lmt[k] - shortest).abs() < 1e-12, "t = {t}");
        }
        if k > 0 {
            assert!(
                (rate[k] - rate[k - 1]).abs() < 0.01,
                "a jump in LmtDot at t = {t}"
            );
        }
    }
    assert!(longer > 5);
}

/// Every surface of a muscle is an obstacle for every segment of its string: here the
/// cylinder is listed between the via point and the tip, but the first segment (two ground
/// points level with the axis, 0.01 m above it) would cut it, and wraps over its top.
#[test]
fn a_listed_surface_is_an_obstacle_for_every_segment() {
    let text = WRAP
        .replace(
            "      AnyRefNode Origin = { sRel = {0, -0.3, 0}; };",
            "      AnyRefNode Origin = { sRel = {-0.3, 0.01, 0}; };\n      AnyRefNode Pulley = { sRel = {0.3, 0.01, 0}; };",
        )
        .replace(
            "      AnyRefNode &From = .Ground.Origin;\n      AnySurface &Over = .Ground.Axle.Drum;",
            "      AnyRefNode &From = .Ground.Origin;\n      AnyRefNode &Via = .Ground.Pulley;\n      AnySurface &Over = .Ground.Axle.Drum;",
        );
    assert!(text.contains("&Via = .Ground.Pulley"));
    let result = run(&text, Operation::Kinematics);
    let lmt = result.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    let radius: f64 = 0.05;
    let rho = (0.3f64 * 0.3 + 0.01 * 0.01).sqrt();
    let between = std::f64::consts::PI - 2.0 * 0.01f64.atan2(0.3);
    let first = 2.0 * (rho * rho - radius * radius).sqrt()
        + radius * (between - 2.0 * (radius / rho).acos());
    for (k, tip) in result.series["Main.Model.Bar.Tip.r"].iter().enumerate() {
        let tip = common::numbers(tip);
        let second = ((tip[0] - 0.3).powi(2) + (tip[1] - 0.01).powi(2) + tip[2].powi(2)).sqrt();
        assert!(
            (lmt[k] - first - second).abs() < 1e-12,
            "step {k}: {} vs {}",
            lmt[k],
            first + second
        );
    }
}

/// The fixture's string over a sphere of radius 0.1 at the hinge instead of the cylinder:
/// in the plane through the two ends and the centre, tangent, great-circle arc, tangent.
fn over_sphere(theta: f64) -> (f64, bool) {
    let r = 0.1;
    let a = nalgebra::Vector3::new(0.0, -0.3, 0.0);
    let b = nalgebra::Vector3::new(0.5 * theta.cos(), 0.5 * theta.sin(), 0.1);
    let arc = a.angle(&b) - (r / a.norm()).acos() - (r / b.norm()).acos();
    if arc > 0.0 {
        let ends = (a.norm_squared() - r * r).sqrt() + (b.norm_squared() - r * r).sqrt();
        (ends + r * arc, true)
    } else {
        ((b - a).norm(), false)
    }
}

const SPHERE: &str = "      AnyRefNode Axle = {\n        sRel = {0, 0, 0};\n        AnySurfSphere Ball = { Radius = 0.1; };\n      };\n";

#[test]
fn a_string_over_a_sphere_follows_the_great_circle() {
    let text = WRAP
        .replace(AXLE, SPHERE)
        .replace(".Ground.Axle.Drum", ".Ground.Axle.Ball")
        .replace("SPLine.StringMesh = 20;", "SPLine.StringMesh = 40;");
    let result = run(&text, Operation::InverseDynamics);
    // The string's chords over the arc are a little shorter than the arc.
    let tolerance = Tolerances {
        length: 1e-7,
        step: 1e-4,
        rate: 1e-5,
    };
    follows_closed_form(&result, over_sphere, tolerance);
}

/// The fixture with its cylinder replaced by `node` (a node holding `surface`) on the moving
/// bar and `mesh` points on the string, run at five close time points round each of
/// `centres`: the rate of the wrapped length at the middle point must be the derivative of the
/// length (fourth-order differences of our own lengths) within `tolerance`. Returns how many
/// centres wrap (the length beyond the straight line by more than `gap`).
fn rate_matches_differences(
    node: &str,
    surface: &str,
    mesh: usize,
    centres: &[f64],
    tolerance: f64,
    gap: f64,
) -> usize {
    let h = 1e-3;
    let mut wrapped = 0;
    for &centre in centres {
        let times: Vec<String> = (-2..=2)
            .map(|k| format!("{}", centre + f64::from(k) * h))
            .collect();
        let text = WRAP
            .replace(AXLE, "")
            .replace(
                "      AnyRefNode Tip = { sRel = {0.5, 0, 0.1}; };",
                &format!("      AnyRefNode Tip = {{ sRel = {{0.5, 0, 0.1}}; }};\n{node}"),
            )
            .replace(".Ground.Axle.Drum", &format!(".Bar.Axle.{surface}"))
            .replace(
                "SPLine.StringMesh = 20;",
                &format!("SPLine.StringMesh = {mesh};"),
            )
            .replace(
                "    nStep = 21;",
                &format!(
                    "    tArrayOnOff = On;\n    tArray = {{{}}};",
                    times.join(", ")
                ),
            );
        let result = run(&text, Operation::Kinematics);
        let lmt = result.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
        let rate = result.numbers("Main.Model.Wrapper.LmtDot").expect("LmtDot")[2];
        let expected = (-lmt[4] + 8.0 * lmt[3] - 8.0 * lmt[1] + lmt[0]) / (12.0 * h);
        assert!(
            (rate - expected).abs() < tolerance,
            "t = {centre}: {rate} vs {expected}"
        );
        let tip = common::vector(&result, "Main.Model.Bar.Tip.r", 2);
        let straight = (tip[0].powi(2) + (tip[1] + 0.3).powi(2) + tip[2].powi(2)).sqrt();
        println!(
            "t = {centre}: rate {rate} vs {expected}, Lmt {} straight {straight}",
            lmt[2]
        );
        if lmt[2] > straight + gap {
            wrapped += 1;
        }
    }
    wrapped
}

/// An ellipsoid off the axis on the moving bar: the rate of the wrapped length is the
/// derivative of the length (fourth-order differences of our own lengths at five close time
/// points), so the end directions and the moving surface's share of the gradient are right.
#[test]
fn an_ellipsoid_on_the_moving_bar_moves_the_path_consistently() {
    let egg = "      AnyRefNode Axle = {\n        sRel = {0.2, -0.06, 0.02};\n        ARel = RotMat(0.4, z);\n        AnySurfEllipsoid Egg = { Radius = {0.06, 0.09, 0.15}; };\n      };\n";
    let wrapped = rate_matches_differences(egg, "Egg", 20, &[0.05, 0.3, 0.6], 1e-6, 1e-9);
    assert!(wrapped > 0, "the ellipsoid is in the way at least once");
}

/// A torus whose centre circle has shrunk to a point is a sphere: the string over it follows
/// the sphere's closed form (to the size of the circle left and the chords of the mesh).
#[test]
fn a_torus_round_a_point_is_a_sphere() {
    let ring = "      AnyRefNode Axle = {\n        sRel = {0, 0, 0};\n        AnySurfTorus Ring = { MajorRadius = 1e-7; MinorRadius = 0.1; };\n      };\n";
    let text = WRAP
        .replace(AXLE, ring)
        .replace(".Ground.Axle.Drum", ".Ground.Axle.Ring")
        .replace("SPLine.StringMesh = 20;", "SPLine.StringMesh = 40;");
    let result = run(&text, Operation::InverseDynamics);
    let tolerance = Tolerances {
        length: 2e-6,
        step: 1e-4,
        rate: 1e-4,
    };
    follows_closed_form(&result, over_sphere, tolerance);
}

/// A torus off the axis on the moving bar, the string over its tube: the rate of the wrapped
/// length is the derivative of the length (fourth-order differences of our own lengths), so
/// the end directions and the moving surface's share of the gradient are right.
#[test]
fn a_torus_on_the_moving_bar_moves_the_path_consistently() {
    let ring = "      AnyRefNode Axle = {\n        sRel = {0.25, 0.0, 0.0};\n        ARel = RotMat(0.5*pi, x);\n        AnySurfTorus Ring = { MajorRadius = 0.12; MinorRadius = 0.04; };\n      };\n";
    let wrapped = rate_matches_differences(ring, "Ring", 30, &[0.05, 0.3, 0.6, 0.9], 1e-5, 1e-6);
    assert!(wrapped > 1, "the torus is in the way more than once");
}

#[test]
fn an_ellipsoid_needs_three_positive_semi_axes() {
    let flat = "      AnyRefNode Axle = {\n        AnySurfEllipsoid Egg = { Radius = {0.06, 0, 0.15}; };\n      };\n";
    let text = WRAP
        .replace(AXLE, flat)
        .replace(".Ground.Axle.Drum", ".Ground.Axle.Egg");
    // The inverse dynamics needs the muscle, so it stops at the surface.
    let (_, result) = attempt(&text, Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Failed);
    assert_eq!(
        result.messages[0].rendered(),
        "ERROR: wrapping.any(11): Study.InverseDynamics: Main.Model.Ground.Axle.Egg.Radius : the three semi-axes must be positive"
    );
    // The kinematics does not: it runs, and says what it left out.
    let (_, result) = attempt(&text, Operation::Kinematics);
    assert_eq!(result.status, RunStatus::Ok);
    assert!(
        result.messages.iter().any(|m| m.rendered()
            == "NOTICE: wrapping.any(11): Study.Kinematics: Main.Model.Ground.Axle.Egg.Radius : the three semi-axes must be positive (the kinematics does not need it; InverseDynamics stops at it)"),
        "{:#?}",
        result.messages
    );
}

/// An `AnyKinSPLine` through the muscle's points and surface is the muscle's length as a
/// measure: its `Pos` and `Vel` are the muscle's `Lmt` and `LmtDot` at every step; and a
/// driver on it holds the bar where the string has the driven length.
#[test]
fn a_wrapping_string_measures_the_muscles_length() {
    let text = WRAP.replace(
        "    AnyMoment3D Twist = {",
        "    AnyKinSPLine String = {\n      AnyRefNode &From = .Ground.Origin;\n      \
         AnySurface &Over = .Ground.Axle.Drum;\n      AnyRefNode &To = .Bar.Tip;\n      \
         StringMesh = 20;\n    };\n    AnyMoment3D Twist = {",
    );
    let result = run(&text, Operation::Kinematics);
    let lmt = result.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    let rate = result.numbers("Main.Model.Wrapper.LmtDot").expect("LmtDot");
    let pos: Vec<f64> = result.series["Main.Model.String.Pos"]
        .iter()
        .map(|p| p[0].as_f64().expect("a number"))
        .collect();
    let vel: Vec<f64> = result.series["Main.Model.String.Vel"]
        .iter()
        .map(|p| p[0].as_f64().expect("a number"))
        .collect();
    assert_eq!(pos.len(), 21);
    for step in 0..21 {
        assert!((pos[step] - lmt[step]).abs() < 1e-12, "step {step}");
        assert!((vel[step] - rate[step]).abs() < 1e-10, "step {step}");
    }
    // Driven by its length, the string turns the bar to where the string is 0.6 m long.
    let driven = text
        .replace(
            "      AnyRevoluteJoint &Joint = .Hinge;\n      DriverPos = {1.65};\n      DriverVel = {0.95};",
            "      AnyKinSPLine &Length = .String;\n      DriverPos = {0.6};\n      DriverVel = {0};",
        );
    let result = run(&driven, Operation::Kinematics);
    let lmt = result.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    assert!(lmt.iter().all(|l| (l - 0.6).abs() < 1e-9), "{lmt:?}");
}

/// `SPLine.StringSurfaceMap` says which surfaces each segment of the string wraps over, so
/// the surfaces may be listed after the points (AMMR's psoas and biceps): listed last with the
/// map on, the string is the one listed between its points; with the map off it runs
/// straight through the drum; a map of the wrong size is an error at the muscle.
#[test]
fn a_string_surface_map_places_the_surfaces() {
    let between = run(WRAP, Operation::InverseDynamics);
    let listed_last = |map: &str| {
        WRAP.replace(
            "      AnySurface &Over = .Ground.Axle.Drum;\n      AnyRefNode &To = .Bar.Tip;\n",
            &format!(
                "      AnyRefNode &To = .Bar.Tip;\n      AnySurface &Over = .Ground.Axle.Drum;\n      SPLine.StringSurfaceMap = {map};\n"
            ),
        )
    };
    assert_ne!(listed_last("{{On}}"), WRAP);
    let mapped = run(&listed_last("{{On}}"), Operation::InverseDynamics);
    let expected = between.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    let got = mapped.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    assert_eq!(expected.len(), got.len());
    for (a, b) in expected.iter().zip(&got) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // Off: the straight distance from (0, -0.3, 0) to the tip, (0.5 cos θ, 0.5 sin θ, 0.1).
    let straight = run(&listed_last("{{Off}}"), Operation::InverseDynamics);
    let times = straight.numbers("t").expect("t");
    let lengths = straight.numbers("Main.Model.Wrapper.Lmt").expect("Lmt");
    let mut shorter = 0;
    for (k, &t) in times.iter().enumerate() {
        let theta: f64 = 1.65 + 0.95 * t;
        let d = ((0.5 * theta.cos()).powi(2) + (0.5 * theta.sin() + 0.3).powi(2) + 0.01).sqrt();
        assert!(
            (lengths[k] - d).abs() < 1e-9,
            "t = {t}: {} vs {d}",
            lengths[k]
        );
        if d < expected[k] - 1e-6 {
            shorter += 1;
        }
    }
    assert!(shorter > 3, "the drum is in the way at first");
    // Two rows for a string of one segment.
    let (_, result) = attempt(&listed_last("{{On}, {Off}}"), Operation::InverseDynamics);
    assert_eq!(result.status, RunStatus::Failed);
    assert!(
        result.messages[0]
            .message
            .contains("Main.Model.Wrapper.SPLine.StringSurfaceMap : expected 1 rows"),
        "{:#?}",
        result.messages
    );
}
