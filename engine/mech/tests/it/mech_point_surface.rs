//! `AnyKinPointSurface` on `tests/fixtures/mech/point_surface.any`: a bead whose x and y are
//! driven and whose distance from a surface is driven to a constant (AMMR holds the scapula on
//! the thorax this way). The bead must end up at that distance from an ellipsoid, a sphere and
//! a cylinder in closed form, and the driver's reaction must be the normal force that carries
//! the bead's weight.

use anyscript_mech::{Operation, RunResult};
use nalgebra::{Matrix3, Vector3};

use crate::common::{self, vector3};

const FIXTURE: &str = include_str!("../../../../tests/fixtures/mech/point_surface.any");
const ELLIPSOID: &str = "AnySurfEllipsoid Shell = { Radius = {0.3, 0.2, 0.1}; };";

fn run(text: &str, operation: Operation) -> RunResult {
    common::run("point_surface.any", text, operation)
}

/// The bead's position in the surface's frame (origin {0.1, -0.05, 0.02}, then `rotation`).
fn local(result: &RunResult, step: usize, rotation: &Matrix3<f64>) -> Vector3<f64> {
    let global = vector3(result, "Main.Model.Bead.r", step);
    rotation.transpose() * (global - Vector3::new(0.1, -0.05, 0.02))
}

fn rot_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[test]
fn the_bead_lies_on_the_ellipsoid() {
    let result = run(&FIXTURE.replace("GAP", "0"), Operation::Kinematics);
    let steps = result.numbers("t").expect("t").len();
    assert_eq!(steps, 11);
    let gap = &result.series["Main.Model.OnShell.Gap.Pos"];
    for step in 0..steps {
        let p = local(&result, step, &rot_z(0.3));
        let implicit = (p.x / 0.3).powi(2) + (p.y / 0.2).powi(2) + (p.z / 0.1).powi(2);
        assert!((implicit - 1.0).abs() < 1e-9, "step {step}: {implicit}");
        // It started above the shell, so it stays on the upper side.
        assert!(p.z > 0.0);
        let gap = gap[step][0].as_f64().expect("number");
        assert!(gap.abs() < 1e-9, "step {step}: {gap}");
    }
}

#[test]
fn the_measure_is_the_distance_from_a_sphere_and_a_cylinder() {
    let sphere = FIXTURE
        .replace(ELLIPSOID, "AnySurfSphere Shell = { Radius = 0.2; };")
        .replace("GAP", "0.05");
    let result = run(&sphere, Operation::Kinematics);
    for step in 0..11 {
        let p = local(&result, step, &rot_z(0.3));
        assert!((p.norm() - 0.25).abs() < 1e-9, "step {step}: {}", p.norm());
    }
    // A cylinder along the global y axis: its radial distance involves x and z.
    let cylinder = FIXTURE
        .replace("ARel = RotMat(0.3, z);", "ARel = RotMat(pi/2, x);")
        .replace(
            ELLIPSOID,
            "AnySurfCylinder Shell = { Radius = 0.12; Length = 1; };",
        )
        .replace("GAP", "0.03");
    let rotation = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let result = run(&cylinder, Operation::Kinematics);
    for step in 0..11 {
        let p = local(&result, step, &rotation);
        let radial = (p.x * p.x + p.y * p.y).sqrt();
        assert!((radial - 0.15).abs() < 1e-9, "step {step}: {radial}");
    }
}

/// Standing still on the shell, the bead's weight is carried by the surface driver's reaction
/// along the normal (the measure's gradient is the unit normal) and by the in-plane drivers:
/// the reaction is m·g / n_z.
#[test]
fn the_reaction_is_the_normal_force() {
    let still = FIXTURE
        .replace("DriverVel = {0.05, 0.04};", "DriverVel = {0, 0};")
        .replace("GAP", "0");
    let result = run(&still, Operation::InverseDynamics);
    let p = local(&result, 0, &rot_z(0.3));
    let normal_local = Vector3::new(p.x / 0.09, p.y / 0.04, p.z / 0.01).normalize();
    let normal = rot_z(0.3) * normal_local;
    let reaction = result.series["Main.Model.OnShell.Reaction.Fout"][0][0]
        .as_f64()
        .expect("number");
    let expected = 0.1 * 9.81 / normal.z;
    assert!(
        (reaction.abs() - expected).abs() < 1e-9 * expected,
        "{reaction} vs {expected}"
    );
}

/// A measure listing several frames has one component per frame, in order (AMMR's facet
/// joints list 12 points against one surface): each equals the one-frame measure of that
/// frame.
#[test]
fn several_frames_measure_one_component_each() {
    let extra = "      AnyRefNode Tip = { sRel = {0, 0, 0}; };\n      AnyRefNode Side = { sRel = {0.05, 0.02, 0.03}; };";
    let measures = "  AnyBodyStudy Study = {";
    let text = FIXTURE
        .replace("GAP", "0")
        .replace("      AnyRefNode Tip = { sRel = {0, 0, 0}; };", extra)
        .replace(
            measures,
            "  AnyKinPointSurface Both = {\n    AnyRefFrame &First = .Model.Bead.Tip;\n    AnyRefFrame &Second = .Model.Bead.Side;\n    AnySurface &Surface = .Model.Ground.Centre.Shell;\n  };\n  AnyKinPointSurface SideAlone = {\n    AnyRefFrame &Point = .Model.Bead.Side;\n    AnySurface &Surface = .Model.Ground.Centre.Shell;\n  };\n  AnyBodyStudy Study = {\n    AnyKinPointSurface &Both = .Both;\n    AnyKinPointSurface &SideAlone = .SideAlone;",
        );
    let result = run(&text, Operation::Kinematics);
    let both = &result.series["Main.Both.Pos"];
    let side = &result.series["Main.SideAlone.Pos"];
    let tip = &result.series["Main.Model.OnShell.Gap.Pos"];
    for step in 0..both.len() {
        let both = common::numbers(&both[step]);
        assert_eq!(both.len(), 2);
        assert!((both[0] - tip[step][0].as_f64().expect("number")).abs() < 1e-12);
        assert!((both[1] - side[step][0].as_f64().expect("number")).abs() < 1e-12);
        assert!(both[1].abs() > 1e-3, "the side node is off the shell");
    }
}
