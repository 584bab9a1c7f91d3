//! A string over a cylinder: one straight line on the unrolled mantle.

use nalgebra::Vector3;

use super::{Wrap, surface_frame, wrapped_scalar};
use crate::diff::Vec3;
use crate::state::State;
use crate::system::{MechSystem, WrapSurface};

pub(super) fn over_cylinder(
    system: &MechSystem,
    state: &State,
    a: &Vec3,
    b: &Vec3,
    cylinder: &WrapSurface,
    radius: f64,
) -> Wrap {
    use std::f64::consts::TAU;
    let (axes, origin) = surface_frame(system, state, cylinder);
    let p = axes.transpose() * (a.v - origin);
    let q = axes.transpose() * (b.v - origin);
    let (rho_p, rho_q) = (p.xy().norm(), q.xy().norm());
    if rho_p < radius {
        return Wrap::Inside(0);
    }
    if rho_q < radius {
        return Wrap::Inside(1);
    }
    let d = q.xy() - p.xy();
    let cross = |u: nalgebra::Vector2<f64>, v: nalgebra::Vector2<f64>| u.x * v.y - u.y * v.x;
    // The side the string must pass on, as the sense it turns round the axis: the side it
    // was on at the previous step (a string cannot cross the cylinder, so it stays there and
    // wraps whenever the straight line would pass on the other side or cut through); at the
    // first step the hint's side (InitWrapPosVectors), or without one the straight line
    // when it clears the cylinder, else the shorter way.
    let hinted = state
        .sides
        .get(cylinder.slot)
        .copied()
        .flatten()
        .or_else(|| {
            cylinder.hint.map(|h| {
                // Turning counter-clockwise keeps the axis on the left, the string (and the
                // hint) on the right of it.
                if cross(d, h.xy()) < 0.0 { 1.0 } else { -1.0 }
            })
        });
    let along = if d.norm_squared() > 0.0 {
        (-p.xy().dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let clears = (p.xy() + d * along).norm() >= radius;
    // The axis is on the left of the straight line for a counter-clockwise sense.
    let axis_left = cross(d, -p.xy()) > 0.0;
    let straight_side = if axis_left { 1.0 } else { -1.0 };
    match hinted {
        Some(sense) if clears && (sense > 0.0) == axis_left => return Wrap::Straight(sense),
        None if clears => return Wrap::Straight(straight_side),
        _ => {}
    }
    let (alpha, beta) = (p.y.atan2(p.x), q.y.atan2(q.x));
    let (gp, gq) = ((radius / rho_p).acos(), (radius / rho_q).acos());
    let (lp, lq) = (
        (rho_p * rho_p - radius * radius).max(0.0).sqrt(),
        (rho_q * rho_q - radius * radius).max(0.0).sqrt(),
    );
    let arc = |sense: f64| {
        let (t1, t2) = (alpha + sense * gp, beta - sense * gq);
        ((sense * (t2 - t1)).rem_euclid(TAU), t1, t2)
    };
    let (ccw, cw) = (arc(1.0), arc(-1.0));
    let take_ccw = match hinted {
        Some(sense) => sense > 0.0,
        None => ccw.0 <= cw.0,
    };
    let (sense, (angle, t1, t2)) = if take_ccw { (1.0, ccw) } else { (-1.0, cw) };
    let planar = lp + radius * angle + lq;
    let rise = q.z - p.z;
    let length = (planar * planar + rise * rise).sqrt();
    // The path's direction where it touches and where it leaves the mantle.
    let direction = |theta: f64| {
        let tangent = Vector3::new(-theta.sin(), theta.cos(), 0.0) * sense;
        axes * (tangent * (planar / length) + Vector3::z() * (rise / length))
    };
    let (enter, leave) = (direction(t1), direction(t2));
    Wrap::Over(
        wrapped_scalar(system, state, a, b, cylinder.frame, enter, leave, length),
        sense,
    )
}
