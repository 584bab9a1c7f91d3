//! A generated model for the mechanics benchmark and tests: a planar chain of segments on
//! driven revolute joints with via-point muscles across every joint.

use std::fmt::Write;

/// A planar chain of `n` segments hanging from the ground, each joint driven, with
/// `per_joint` via-point muscles per joint; `steps` time points.
pub fn chain(n: usize, per_joint: usize, steps: usize) -> String {
    let length = 0.1;
    let mut model = String::from("Main = {\n  AnyFolder Chain = {\n");
    model.push_str(
        "    AnyFixedRefFrame Ground = {\n      AnyRefNode Hinge = { sRel = {0, 0, 0}; };\n",
    );
    // Muscle origins on the ground, above the hinge on both sides of the hanging chain (its
    // first segment's local y is the global x at rest).
    for k in 0..per_joint {
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let _ = writeln!(
            model,
            "      AnyRefNode O{k} = {{ sRel = {{{:.4}, {:.3}, 0}}; }};",
            side * (0.015 + 0.001 * k as f64),
            0.01 + 0.003 * k as f64
        );
    }
    model.push_str("    };\n");
    for s in 0..n {
        let _ = writeln!(
            model,
            "    AnySeg S{s} = {{\n      r0 = {{0, {:.3}, 0}};\n      Axes0 = RotMat(-pi/2, z);\n      Mass = 0.5;\n      Jii = {{0.0001, 0.0005, 0.0005}};",
            -length * (s as f64 + 0.5)
        );
        let _ = writeln!(
            model,
            "      AnyRefNode Top = {{ sRel = {{{:.3}, 0, 0}}; }};\n      AnyRefNode Bottom = {{ sRel = {{{:.3}, 0, 0}}; }};",
            -length / 2.0,
            length / 2.0
        );
        // Attachment points of the muscles inserting on this segment (I), crossing it (V)
        // and starting on it (O) towards the next joint.
        for k in 0..per_joint {
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            let offset = side * (0.015 + 0.001 * k as f64);
            let _ = writeln!(
                model,
                "      AnyRefNode I{k} = {{ sRel = {{{:.3}, {offset:.4}, 0}}; }};\n      AnyRefNode V{k} = {{ sRel = {{0, {offset:.4}, 0}}; }};\n      AnyRefNode O{k} = {{ sRel = {{{:.3}, {offset:.4}, 0}}; }};",
                -0.01 - 0.003 * k as f64,
                0.01 + 0.003 * k as f64,
            );
        }
        model.push_str("    };\n");
    }
    for s in 0..n {
        let parent = if s == 0 {
            ".Ground.Hinge".to_owned()
        } else {
            format!(".S{}.Bottom", s - 1)
        };
        let (pos, vel) = if s == 0 {
            (-90.0, 20.0)
        } else {
            (if s % 2 == 0 { 5.0 } else { -5.0 }, 10.0)
        };
        let _ = writeln!(
            model,
            "    AnyRevoluteJoint J{s} = {{ AnyRefFrame &A = {parent}; AnyRefFrame &B = .S{s}.Top; }};\n    AnyKinEqSimpleDriver D{s} = {{ AnyRevoluteJoint &J = .J{s}; DriverPos = {{{pos}*pi/180}}; DriverVel = {{{vel}*pi/180}}; Reaction.Type = {{Off}}; }};"
        );
    }
    model.push_str("    AnyMuscleModel Strength = { F0 = 3000; };\n");
    for s in 0..n {
        let origin = |k: usize| {
            if s == 0 {
                format!(".Ground.O{k}")
            } else {
                format!(".S{}.O{k}", s - 1)
            }
        };
        for k in 0..per_joint {
            // Every third muscle crosses two joints (through a via point on this segment) when
            // there is a next one; the others cross this joint only.
            let points = if k % 3 == 2 && s + 1 < n {
                format!(
                    "AnyRefFrame &P0 = {}; AnyRefFrame &P1 = .S{s}.V{k}; AnyRefFrame &P2 = .S{}.I{k};",
                    origin(k),
                    s + 1
                )
            } else {
                format!(
                    "AnyRefFrame &P0 = {}; AnyRefFrame &P1 = .S{s}.I{k};",
                    origin(k)
                )
            };
            let _ = writeln!(
                model,
                "    AnyMuscleViaPoint M{s}_{k} = {{ AnyMuscleModel &Model = .Strength; {points} }};"
            );
        }
    }
    model.push_str("    AnyForce3D Load = { AnyRefFrame &Tip = ");
    let _ = write!(model, ".S{}.Bottom; F = {{5, 0, 0}}; }};\n  }};\n", n - 1);
    let _ = writeln!(
        model,
        "  AnyBodyStudy Study = {{\n    AnyFolder &Model = .Chain;\n    Gravity = {{0, -9.81, 0}};\n    nStep = {steps};\n  }};\n}};"
    );
    model
}
