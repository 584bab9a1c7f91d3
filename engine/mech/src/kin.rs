//! Kinematics: the constraint equations Φ(q, t) = 0 of joints, drivers and `AnyKinEq`, solved
//! for the positions by a damped Newton method, then the velocities from `G v = ḋ(t)` and
//! the accelerations from `G a = d̈(t) − γ`, where `G` is the constraint Jacobian, `d` the
//! drivers' prescribed values and `γ` the convective terms (semantics §2.5).
//!
//! Positions are the segments' origins and rotation matrices; a Newton step moves an origin
//! by `Δr` and turns the axes by the rotation vector `Δθ` (`R ← exp(Δθ×) R`), so orientation
//! needs no normalisation constraint and the model counts 6 coordinates per segment, as
//! AnyBody reports them. Every derivative is analytic ([`super::diff`]).
//!
//! Joint equations, with `a` the first frame (the joint's reference frame), `b` the second,
//! `d = p_b − p_a` and `x_a, y_a, z_a` the first frame's axes (**I**: the reference fixes
//! the counts, not the equations; these are the textbook ones):
//! * position: `d · x_a`, `d · y_a`, `d · z_a` (so reaction forces come out in the first
//!   frame, as AnyBody reports `Constraints.Reaction.Fout[0..2]`);
//! * revolute about `k` (with `i, j, k` cyclic): `i_a · k_b`, `j_a · k_b`; its coordinate is
//!   `atan2(j_a · i_b, i_a · i_b)`, the rotation of the second frame about `k`, positive
//!   counter-clockwise (semantics §1.3);
//! * prismatic along `k`: `d · i_a`, `d · j_a` and the three `y_a·z_b`, `z_a·x_b`, `x_a·y_b`;
//!   coordinate `d · k_a`;
//! * cylindrical along `k`: `d · i_a`, `d · j_a`, `i_a · k_b`, `j_a · k_b`; coordinates
//!   `d · k_a` then the angle (**I**: the order);
//! * universal: position and `axis1_a · axis2_b`; spherical: position; std: position and
//!   the three orientation equations of the prismatic joint.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::diff::{Scalar, Vec3};
pub use super::state::State;
use super::system::{
    Body, Constraint, JointGeometry, JointKind, LinearRef, Measure, MechSystem, RotationKind,
    Shape, WrapSurface,
};
use super::torus::{Torus, WrappedString, string_over_torus};

/// A component of a measure or constraint, with whether it is an angle (compared modulo 2π
/// with its prescribed value).
#[derive(Debug, Clone)]
pub(crate) struct Component {
    pub s: Scalar,
    pub angle: bool,
}

fn plain(s: Scalar) -> Component {
    Component { s, angle: false }
}

/// The origin of a frame.
pub(crate) fn frame_point(system: &MechSystem, state: &State, frame: usize) -> Vec3 {
    let n = system.dof();
    let f = &system.frames[frame];
    match f.body {
        Body::Ground => Vec3::constant(f.s, n),
        Body::Segment(b) => Vec3::body_point(
            b,
            n,
            (&state.r[b], &state.rot[b], &state.vel[b], &state.omega[b]),
            &f.s,
        ),
    }
}

/// Axis `axis` (0, 1, 2) of a frame, global.
pub(crate) fn frame_axis(system: &MechSystem, state: &State, frame: usize, axis: usize) -> Vec3 {
    let n = system.dof();
    let f = &system.frames[frame];
    let local = f.axes.column(axis).into_owned();
    match f.body {
        Body::Ground => Vec3::constant(local, n),
        Body::Segment(b) => Vec3::body_vector(b, n, &state.rot[b], &state.omega[b], &local),
    }
}

/// The global axes of a frame, as a matrix (columns).
pub fn frame_axes(system: &MechSystem, state: &State, frame: usize) -> Matrix3<f64> {
    let f = &system.frames[frame];
    match f.body {
        Body::Ground => f.axes,
        Body::Segment(b) => state.rot[b] * f.axes,
    }
}

struct JointFrames {
    d: Vec3,
    a: [Vec3; 3],
    b: [Vec3; 3],
}

fn joint_frames(system: &MechSystem, state: &State, geometry: &JointGeometry) -> JointFrames {
    let [fa, fb] = geometry.frames;
    let pa = frame_point(system, state, fa);
    let pb = frame_point(system, state, fb);
    let axes = |f| std::array::from_fn(|i| frame_axis(system, state, f, i));
    JointFrames {
        d: pb.sub(&pa),
        a: axes(fa),
        b: axes(fb),
    }
}

/// The other two axes of `k`, cyclic: `(i, j)` with `i × j = k`.
fn cyclic(k: usize) -> (usize, usize) {
    ((k + 1) % 3, (k + 2) % 3)
}

/// The constraint equations of a joint.
pub(crate) fn joint_constraints(
    system: &MechSystem,
    state: &State,
    geometry: &JointGeometry,
) -> Vec<Component> {
    let f = joint_frames(system, state, geometry);
    let position = |axes: &[usize]| -> Vec<Component> {
        axes.iter().map(|&i| plain(f.d.dot(&f.a[i]))).collect()
    };
    let fixed_orientation = || -> Vec<Component> {
        vec![
            plain(f.a[1].dot(&f.b[2])),
            plain(f.a[2].dot(&f.b[0])),
            plain(f.a[0].dot(&f.b[1])),
        ]
    };
    match geometry.kind {
        JointKind::Revolute { axis } => {
            let (i, j) = cyclic(axis);
            let mut out = position(&[0, 1, 2]);
            out.push(plain(f.a[i].dot(&f.b[axis])));
            out.push(plain(f.a[j].dot(&f.b[axis])));
            out
        }
        JointKind::Prismatic { axis } => {
            let (i, j) = cyclic(axis);
            let mut out = position(&[i, j]);
            out.extend(fixed_orientation());
            out
        }
        JointKind::Cylindrical { axis } => {
            let (i, j) = cyclic(axis);
            let mut out = position(&[i, j]);
            out.push(plain(f.a[i].dot(&f.b[axis])));
            out.push(plain(f.a[j].dot(&f.b[axis])));
            out
        }
        JointKind::Spherical => position(&[0, 1, 2]),
        JointKind::TransSpherical { axis, .. } => {
            let (i, j) = cyclic(axis);
            position(&[i, j])
        }
        JointKind::Universal { axis1, axis2 } => {
            let mut out = position(&[0, 1, 2]);
            out.push(plain(f.a[axis1].dot(&f.b[axis2])));
            out
        }
        JointKind::Std => {
            let mut out = position(&[0, 1, 2]);
            out.extend(fixed_orientation());
            out
        }
    }
}

/// The coordinates of a joint, as a measure.
pub(crate) fn joint_coordinates(
    system: &MechSystem,
    state: &State,
    geometry: &JointGeometry,
) -> Result<Vec<Component>, String> {
    let f = joint_frames(system, state, geometry);
    let planar = |k: usize| {
        let (i, j) = cyclic(k);
        Component {
            s: Scalar::atan2(&f.a[j].dot(&f.b[i]), &f.a[i].dot(&f.b[i])),
            angle: true,
        }
    };
    match geometry.kind {
        JointKind::Revolute { axis } => Ok(vec![planar(axis)]),
        JointKind::Prismatic { axis } => Ok(vec![plain(f.d.dot(&f.a[axis]))]),
        JointKind::Cylindrical { axis } => Ok(vec![plain(f.d.dot(&f.a[axis])), planar(axis)]),
        JointKind::Std => Ok(Vec::new()),
        // Choice (I): a spherical joint's coordinates are the Cardan angles z, y, x of the
        // second frame relative to the first (the RotAxesAngles default).
        JointKind::Spherical => {
            let r = relative_rotation(system, state, Some(geometry.frames[0]), geometry.frames[1]);
            Ok(rotation_angles(&r, [2, 1, 0])?
                .into_iter()
                .map(angle)
                .collect())
        }
        // Choice (I): the slide along the axis first (as for a cylindrical joint), then the
        // orientation angles of the second frame relative to the first.
        JointKind::TransSpherical { axis, orientation } => {
            let r = relative_rotation(system, state, Some(geometry.frames[0]), geometry.frames[1]);
            let mut out = vec![plain(f.d.dot(&f.a[axis]))];
            out.extend(rotation_angles(&r, orientation)?.into_iter().map(angle));
            Ok(out)
        }
        // Choice (I): a universal joint's two coordinates are the rotation about the first
        // frame's Axis1, then about the second frame's Axis2 (the middle rotation, about the
        // axis perpendicular to both, is the one the joint removes).
        JointKind::Universal { axis1, axis2 } => {
            if axis1 == axis2 {
                return Err("Axis1 and Axis2 of a universal joint must differ".to_owned());
            }
            let r = relative_rotation(system, state, Some(geometry.frames[0]), geometry.frames[1]);
            let [first, _, last] = rotation_angles(&r, [axis1, 3 - axis1 - axis2, axis2])?;
            Ok(vec![angle(first), angle(last)])
        }
    }
}

/// The components of a measure.
pub(crate) fn measure(
    system: &MechSystem,
    state: &State,
    measure: &Measure,
) -> Result<Vec<Component>, String> {
    match measure {
        Measure::Joint(geometry) => joint_coordinates(system, state, geometry),
        Measure::Linear {
            from,
            to,
            reference,
        } => {
            let n = system.dof();
            let target = frame_point(system, state, *to);
            let d = match from {
                Some(from) => target.sub(&frame_point(system, state, *from)),
                None => target,
            };
            let frames: Vec<usize> = from.iter().copied().chain([*to]).collect();
            Ok((0..3)
                .map(|i| {
                    let axis = match reference {
                        LinearRef::Global => {
                            let mut e = Vector3::zeros();
                            e[i] = 1.0;
                            Vec3::constant(e, n)
                        }
                        LinearRef::Frame(k) => {
                            frame_axis(system, state, frames[(*k).min(frames.len() - 1)], i)
                        }
                    };
                    plain(d.dot(&axis))
                })
                .collect())
        }
        Measure::Rotational {
            from,
            to,
            kind,
            axes,
        } => rotational(system, state, *from, *to, *kind, *axes),
        Measure::PolyLine(points) => Ok(vec![plain(path_length(system, state, points)?)]),
        // A point inside a surface is the muscles' KIN7 warning, not a failure of the length.
        Measure::Wrapped { points, surfaces } => Ok(vec![plain(
            wrapped_length(system, state, points, surfaces)?.0,
        )]),
        Measure::FunComb { parts, functions } => {
            let mut inputs = Vec::new();
            for part in parts {
                inputs.extend(crate::kin::measure(system, state, part)?);
            }
            inputs
                .iter()
                .zip(functions)
                .map(|(input, function)| {
                    let (f, df, ddf) = function.at(input.s.v)?[0];
                    Ok(plain(input.s.chain(f, df, ddf)))
                })
                .collect()
        }
        Measure::PointSurface { points, surface } => points
            .iter()
            .map(|&point| point_surface_distance(system, state, point, surface).map(plain))
            .collect(),
        Measure::CoM(segments) => {
            let n = system.dof();
            let mass: f64 = segments.iter().map(|&b| system.segments[b].mass).sum();
            let mut centre = Vec3::constant(Vector3::zeros(), n);
            for &b in segments {
                let segment = &system.segments[b];
                let point = Vec3::body_point(
                    b,
                    n,
                    (&state.r[b], &state.rot[b], &state.vel[b], &state.omega[b]),
                    &segment.s_com,
                );
                centre = centre.add_scaled(segment.mass / mass, &point);
            }
            Ok((0..3).map(|i| plain(centre.scalar(i))).collect())
        }
        Measure::LinComb {
            parts,
            coef,
            constant,
        } => {
            let n = system.dof();
            let mut all = Vec::new();
            for part in parts {
                all.extend(self::measure(system, state, part)?);
            }
            Ok(coef
                .iter()
                .zip(constant)
                .map(|(row, &c)| {
                    let mut sum = Scalar::constant(c, n);
                    for (k, component) in row.iter().zip(&all) {
                        sum = sum.add(&component.s.scale(*k));
                    }
                    plain(sum)
                })
                .collect())
        }
        Measure::Org { parts, select } => {
            let mut all = Vec::new();
            for part in parts {
                all.extend(self::measure(system, state, part)?);
            }
            match select {
                Some(select) => select
                    .iter()
                    .map(|&i| {
                        all.get(i).cloned().ok_or_else(|| {
                            format!(
                                "MeasureOrganizer : index {i} exceeds the {} components",
                                all.len()
                            )
                        })
                    })
                    .collect(),
                None => Ok(all),
            }
        }
    }
}

/// The global axes of a frame, or the global axes themselves for `None`.
fn axes_of(system: &MechSystem, state: &State, frame: Option<usize>) -> [Vec3; 3] {
    let n = system.dof();
    std::array::from_fn(|i| match frame {
        Some(frame) => frame_axis(system, state, frame, i),
        None => {
            let mut e = Vector3::zeros();
            e[i] = 1.0;
            Vec3::constant(e, n)
        }
    })
}

/// The relative rotation `A₁ᵀ A₂` of two frames, entry by entry (`a_p · b_q`).
fn relative_rotation(
    system: &MechSystem,
    state: &State,
    from: Option<usize>,
    to: usize,
) -> [[Scalar; 3]; 3] {
    let a = axes_of(system, state, from);
    let b = axes_of(system, state, Some(to));
    std::array::from_fn(|p| std::array::from_fn(|q| a[p].dot(&b[q])))
}

fn angle(s: Scalar) -> Component {
    Component { s, angle: true }
}

/// `+1` when `(i, j)` is a cyclic pair of axes (x→y, y→z, z→x), else `−1`.
fn parity(i: usize, j: usize) -> f64 {
    if j == (i + 1) % 3 { 1.0 } else { -1.0 }
}

/// The angles of `R = R_i(θ₁) R_j(θ₂) R_k(θ₃)`, successive rotations about the turning frame's
/// axes: Cardan angles when the three axes differ, proper Euler angles when `k = i`.
fn rotation_angles(r: &[[Scalar; 3]; 3], [i, j, k]: [usize; 3]) -> Result<[Scalar; 3], String> {
    let singular = || {
        "the rotation is at a singular position of its angles (gimbal lock: the middle angle at ±90° for Cardan angles, 0 or 180° for Euler angles)".to_owned()
    };
    if i != k {
        let e = parity(i, j);
        let middle = r[i][k].scale(e).asin().ok_or_else(singular)?;
        if middle.v.abs() > std::f64::consts::FRAC_PI_2 - 1e-9 {
            return Err(singular());
        }
        let first = Scalar::atan2(&r[j][k].scale(-e), &r[k][k]);
        let last = Scalar::atan2(&r[i][j].scale(-e), &r[i][i]);
        Ok([first, middle, last])
    } else {
        let m = 3 - i - j;
        let e = parity(i, j);
        let middle = r[i][i].acos().ok_or_else(singular)?;
        if middle.v < 1e-9 || middle.v > std::f64::consts::PI - 1e-9 {
            return Err(singular());
        }
        let first = Scalar::atan2(&r[j][i], &r[m][i].scale(-e));
        let last = Scalar::atan2(&r[i][j], &r[i][m].scale(e));
        Ok([first, middle, last])
    }
}

/// The rotation vector θ·n of `r` far from the identity (θ past about 154°), from its unit
/// quaternion (w, v) by Shepperd's choice of the largest component, taken with w ≥ 0 so that
/// θ = 2·atan2(|v|, w) ≤ π: there `θ / (2 sin θ) · vee(R − Rᵀ)` loses every digit (both factors
/// go to 0 and ∞), while this form stays exact up to and at half a turn, where it takes one
/// of the two equal answers ±π·n.
fn rotation_vector_near_half_turn(r: &[[Scalar; 3]; 3], n: usize) -> Result<[Scalar; 3], String> {
    let undefined = || "the rotation vector is undefined for this orientation matrix".to_owned();
    let one = Scalar::constant(1.0, n);
    let largest = (0..3)
        .max_by(|&a, &b| r[a][a].v.total_cmp(&r[b][b].v))
        .unwrap_or(0);
    let (j, k) = ((largest + 1) % 3, (largest + 2) % 3);
    // 4·v_largest² = 1 + R_ll − R_jj − R_kk.
    let big = one
        .add(&r[largest][largest])
        .sub(&r[j][j])
        .sub(&r[k][k])
        .sqrt()
        .ok_or_else(undefined)?
        .scale(0.5);
    let quarter = |value: Scalar| value.div(&big.scale(4.0)).ok_or_else(undefined);
    let mut w = quarter(r[k][j].sub(&r[j][k]))?;
    let mut v: [Scalar; 3] = std::array::from_fn(|_| Scalar::constant(0.0, n));
    v[largest] = big.clone();
    v[j] = quarter(r[largest][j].add(&r[j][largest]))?;
    v[k] = quarter(r[largest][k].add(&r[k][largest]))?;
    if w.v < 0.0 {
        w = w.scale(-1.0);
        for component in &mut v {
            *component = component.scale(-1.0);
        }
    }
    let length = v[0]
        .mul(&v[0])
        .add(&v[1].mul(&v[1]))
        .add(&v[2].mul(&v[2]))
        .sqrt()
        .ok_or_else(undefined)?;
    let factor = Scalar::atan2(&length, &w)
        .scale(2.0)
        .div(&length)
        .ok_or_else(undefined)?;
    Ok(v.map(|component| component.mul(&factor)))
}

/// `AnyKinRotational`: the components of the orientation of `to` relative to `from`.
fn rotational(
    system: &MechSystem,
    state: &State,
    from: Option<usize>,
    to: usize,
    kind: RotationKind,
    axes: [usize; 3],
) -> Result<Vec<Component>, String> {
    let r = relative_rotation(system, state, from, to);
    let n = system.dof();
    // The vector of R − Rᵀ: 2 sin θ times the rotation axis, in the first frame.
    let skew_part = || {
        [
            r[2][1].sub(&r[1][2]),
            r[0][2].sub(&r[2][0]),
            r[1][0].sub(&r[0][1]),
        ]
    };
    let trace = r[0][0].add(&r[1][1]).add(&r[2][2]);
    match kind {
        RotationKind::AxesAngles => Ok(rotation_angles(&r, axes)?.into_iter().map(angle).collect()),
        RotationKind::Planar => Ok(axes
            .iter()
            .map(|&k| {
                let (i, j) = cyclic(k);
                angle(Scalar::atan2(&r[j][i], &r[i][i]))
            })
            .collect()),
        RotationKind::Vector => {
            // φ = θ / (2 sin θ) · vee(R − Rᵀ), with cos θ = (tr R − 1)/2; near θ = 0 the
            // factor is the series 1/2 + θ²/12 ≈ 2/3 − cos θ / 6 (error O(θ⁴)).
            let cos = trace.sub(&Scalar::constant(1.0, n)).scale(0.5);
            if cos.v < -0.9 {
                return rotation_vector_near_half_turn(&r, n).map(|phi| phi.map(plain).to_vec());
            }
            let factor = if 1.0 - cos.v < 1e-6 {
                cos.scale(-1.0 / 6.0).add(&Scalar::constant(2.0 / 3.0, n))
            } else {
                let theta = cos
                    .acos()
                    .ok_or_else(|| "the rotation vector is undefined at half a turn".to_owned())?;
                if theta.v > std::f64::consts::PI - 1e-6 {
                    return Err("the rotation vector is undefined at half a turn".to_owned());
                }
                let (sin, cos_theta) = theta.v.sin_cos();
                let sine = theta.chain(sin, cos_theta, -sin);
                theta
                    .div(&sine.scale(2.0))
                    .ok_or_else(|| "the rotation vector is undefined at half a turn".to_owned())?
            };
            Ok(skew_part().iter().map(|v| plain(v.mul(&factor))).collect())
        }
        RotationKind::EulerParam => {
            // e₀ = ½ √(1 + tr R) ≥ 0, (e₁, e₂, e₃) = vee(R − Rᵀ) / (4 e₀).
            let e0 = trace
                .add(&Scalar::constant(1.0, n))
                .sqrt()
                .ok_or_else(|| "the Euler parameters are undefined at half a turn".to_owned())?
                .scale(0.5);
            let mut out = vec![plain(e0.clone())];
            for v in skew_part() {
                let e = v.div(&e0.scale(4.0)).ok_or_else(|| {
                    "the Euler parameters are undefined at half a turn".to_owned()
                })?;
                out.push(plain(e));
            }
            Ok(out)
        }
    }
}

/// The length of a path through the origins of `points`.
pub(crate) fn path_length(
    system: &MechSystem,
    state: &State,
    points: &[usize],
) -> Result<Scalar, String> {
    let mut total = Scalar::constant(0.0, system.dof());
    for pair in points.windows(2) {
        let a = frame_point(system, state, pair[0]);
        let b = frame_point(system, state, pair[1]);
        let piece = b
            .sub(&a)
            .norm()
            .ok_or_else(|| "two consecutive points of the path coincide".to_owned())?;
        total = total.add(&piece);
    }
    Ok(total)
}

/// The length of a shortest path: straight between consecutive points, wrapped over the
/// cylinder between two of them where the straight line would cut it; with the first point
/// found inside a cylinder (there the straight line is used, and the caller warns).
///
/// Over a cylinder the path is one straight line once the mantle is unrolled: with the 2-D
/// shortest path around the circle (tangent, arc, tangent; the shorter way round) of planar
/// length `s` and the axial rise `h`, the length is `√(s² + h²)`. Its gradient needs no
/// derivative of the contact points (envelope theorem): moving an end point changes the length
/// by the path's direction there, and moving the cylinder rigidly is moving both ends the
/// other way. The convective term is not computed (0): a wrapped length is never driven.
pub(crate) fn wrapped_length(
    system: &MechSystem,
    state: &State,
    points: &[usize],
    surfaces: &[Vec<WrapSurface>],
) -> Result<(Scalar, Option<(usize, String)>), String> {
    let n = system.dof();
    let mut total = Scalar::constant(0.0, n);
    let mut inside = None;
    // Each segment's end points are checked against every surface the segment may wrap
    // over (AnyBody warns of an origin inside a surface the string only meets later; without
    // a StringSurfaceMap every surface is a candidate of every segment). A point inside a
    // surface that its segments do not use is no penetration.
    for (k, candidates) in surfaces.iter().enumerate() {
        for surface in candidates {
            let (axes, origin) = surface_frame(system, state, surface);
            for &point in points.iter().skip(k).take(2) {
                let local = axes.transpose() * (frame_point(system, state, point).v - origin);
                if inside.is_none() && surface.contains(&local) {
                    inside = Some((point, surface.short.clone()));
                }
            }
        }
    }
    for (k, pair) in points.windows(2).enumerate() {
        let a = frame_point(system, state, pair[0]);
        let b = frame_point(system, state, pair[1]);
        let straight = || {
            b.sub(&a)
                .norm()
                .ok_or_else(|| "two consecutive points of the path coincide".to_owned())
        };
        // The first candidate the string wraps over (**I**: one surface per segment).
        let mut piece = None;
        for surface in surfaces.get(k).map(Vec::as_slice).unwrap_or_default() {
            match over_surface(system, state, &a, &b, surface) {
                Wrap::Straight(_) => {}
                Wrap::Inside(which) => {
                    inside.get_or_insert((pair[which], surface.short.clone()));
                }
                Wrap::Over(length, _) | Wrap::OverString(length, _) => {
                    piece = Some(length);
                    break;
                }
            }
        }
        let piece = match piece {
            Some(piece) => piece,
            None => straight()?,
        };
        total = total.add(&piece);
    }
    Ok((total, inside))
}

/// Records, for every wrapping surface, the side its string is on at the current positions,
/// so that the next step keeps it there.
pub(crate) fn update_sides(system: &MechSystem, state: &mut State) {
    for (points, surfaces) in &system.wrapped_strings {
        for (k, pair) in points.windows(2).enumerate() {
            let Some(candidates) = surfaces.get(k) else {
                continue;
            };
            if candidates.is_empty() {
                continue;
            }
            let a = frame_point(system, state, pair[0]);
            let b = frame_point(system, state, pair[1]);
            for surface in candidates {
                let side = match over_surface(system, state, &a, &b, surface) {
                    Wrap::Straight(side) | Wrap::Over(_, side) => Some(side),
                    Wrap::OverString(_, points) => {
                        if let Some(slot) = state.strings.get_mut(surface.slot) {
                            *slot = Some(points);
                        }
                        None
                    }
                    Wrap::Inside(_) => None,
                };
                if let (Some(side), Some(slot)) = (side, state.sides.get_mut(surface.slot)) {
                    *slot = Some(side);
                }
            }
        }
    }
}

/// How a string meets a cylinder, with the side it is on (the sense it turns round the
/// axis, ±1) for the next step.
enum Wrap {
    /// The straight line clears the cylinder.
    Straight(f64),
    /// Point 0 or 1 lies inside it.
    Inside(usize),
    /// The wrapped length.
    Over(Scalar, f64),
    /// The wrapped length over a curved surface, with the string's points (surface frame).
    OverString(Scalar, Vec<Vector3<f64>>),
}

/// The axes and origin of a wrapping surface: its node's, moved by its own `sRel`/`ARel`.
fn surface_frame(
    system: &MechSystem,
    state: &State,
    surface: &WrapSurface,
) -> (Matrix3<f64>, Vector3<f64>) {
    let axes = frame_axes(system, state, surface.frame);
    let origin = frame_point(system, state, surface.frame).v + axes * surface.offset;
    (axes * surface.rotation, origin)
}

/// The surface's origin and axes, global, with their derivatives: [`surface_frame`] built
/// from the holding frame's moving origin and axes.
fn surface_frame_moving(
    system: &MechSystem,
    state: &State,
    surface: &WrapSurface,
) -> (Vec3, [Vec3; 3]) {
    let frame: [Vec3; 3] = std::array::from_fn(|i| frame_axis(system, state, surface.frame, i));
    let mut origin = frame_point(system, state, surface.frame);
    for (i, axis) in frame.iter().enumerate() {
        origin = origin.add_scaled(surface.offset[i], axis);
    }
    let axes = std::array::from_fn(|j| {
        let mut axis = Vec3::constant(Vector3::zeros(), system.dof());
        for (i, frame_axis) in frame.iter().enumerate() {
            axis = axis.add_scaled(surface.rotation[(i, j)], frame_axis);
        }
        axis
    });
    (origin, axes)
}

/// `AnyKinPointSurface`: how far the frame's origin lies outside the surface, negative
/// inside. **(I)** The reference gives no formula; the measure here is the surface's implicit
/// function divided by its gradient's length: the exact distance for a sphere and a
/// cylinder (radial, the cylinder unbounded along its axis), the distance to first order for
/// an ellipsoid. Its gradient on the surface is the outward unit normal, so a reaction on it
/// is a force in newtons along the normal.
fn point_surface_distance(
    system: &MechSystem,
    state: &State,
    point: usize,
    surface: &WrapSurface,
) -> Result<Scalar, String> {
    let (origin, axes) = surface_frame_moving(system, state, surface);
    let d = frame_point(system, state, point).sub(&origin);
    let local: [Scalar; 3] = std::array::from_fn(|i| d.dot(&axes[i]));
    let at_centre = || {
        format!(
            "the point is at the centre of {}, where no direction is outward",
            surface.short
        )
    };
    match &surface.shape {
        Shape::Cylinder { radius } => {
            let radial = local[0].mul(&local[0]).add(&local[1].mul(&local[1]));
            let radial = radial.sqrt().ok_or_else(at_centre)?;
            Ok(radial.sub(&Scalar::constant(*radius, system.dof())))
        }
        Shape::Ellipsoid { radii } => {
            let n = system.dof();
            // q = Σ (pᵢ/rᵢ)², g² = Σ pᵢ²/rᵢ⁴: the implicit function √q − 1 over its
            // gradient's length g/√q.
            let mut q = Scalar::constant(0.0, n);
            let mut g2 = Scalar::constant(0.0, n);
            for (p, r) in local.iter().zip(radii.iter()) {
                let square = p.mul(p);
                q = q.add(&square.scale(1.0 / (r * r)));
                g2 = g2.add(&square.scale(1.0 / (r * r * r * r)));
            }
            let root = q.sqrt().ok_or_else(at_centre)?;
            let gradient = g2.sqrt().ok_or_else(at_centre)?;
            let implicit = root.sub(&Scalar::constant(1.0, n));
            implicit.mul(&root).div(&gradient).ok_or_else(at_centre)
        }
        Shape::Torus { major, minor } => {
            // The exact distance: from the tube's centre circle, less the tube's radius.
            let n = system.dof();
            let rho = local[0].mul(&local[0]).add(&local[1].mul(&local[1]));
            let rho = rho.sqrt().ok_or_else(|| {
                format!(
                    "the point is on the axis of {}, where no direction is outward",
                    surface.short
                )
            })?;
            let across = rho.sub(&Scalar::constant(*major, n));
            let tube = across.mul(&across).add(&local[2].mul(&local[2]));
            let tube = tube.sqrt().ok_or_else(at_centre)?;
            Ok(tube.sub(&Scalar::constant(*minor, n)))
        }
    }
}

fn over_surface(
    system: &MechSystem,
    state: &State,
    a: &Vec3,
    b: &Vec3,
    surface: &WrapSurface,
) -> Wrap {
    match &surface.shape {
        Shape::Cylinder { radius } => over_cylinder(system, state, a, b, surface, *radius),
        Shape::Ellipsoid { radii } => over_ellipsoid(system, state, a, b, surface, radii),
        Shape::Torus { major, minor } => over_torus(system, state, a, b, surface, *major, *minor),
    }
}

/// The string over a torus ([`super::torus`]), warm-started from the last step's string.
fn over_torus(
    system: &MechSystem,
    state: &State,
    a: &Vec3,
    b: &Vec3,
    surface: &WrapSurface,
    major: f64,
    minor: f64,
) -> Wrap {
    let torus = Torus { major, minor };
    over_curved(system, state, a, b, surface, |p, q, warm| {
        string_over_torus(p, q, &torus, surface.hint, warm, surface.mesh)
    })
}

/// The string over an ellipsoid (a sphere too): a straight line when it clears the surface;
/// otherwise, as AnyBody's `SPLine.StringMesh`, `surface.mesh` points on the surface between
/// two straight ends, placed by minimising the string's length (a convex surface is touched
/// along one arc, so the points lie on it). The search starts from the last step's string,
/// which keeps the side it wraps on (at the first step: the hint's side, or the side the
/// straight line passes the centre on).
fn over_ellipsoid(
    system: &MechSystem,
    state: &State,
    a: &Vec3,
    b: &Vec3,
    surface: &WrapSurface,
    radii: &Vector3<f64>,
) -> Wrap {
    over_curved(system, state, a, b, surface, |p, q, warm| {
        let warm = warm.filter(|points| points.len() == surface.mesh);
        string_over_ellipsoid(p, q, radii, surface.hint, warm, surface.mesh)
    })
}

/// The string from `a` to `b` over a curved surface: inside when an end is, else the string
/// `place` puts in the surface's frame from the two ends and the last step's points
/// (straight when it returns none), as a length with its gradient and rate.
fn over_curved(
    system: &MechSystem,
    state: &State,
    a: &Vec3,
    b: &Vec3,
    surface: &WrapSurface,
    place: impl FnOnce(
        &Vector3<f64>,
        &Vector3<f64>,
        Option<&Vec<Vector3<f64>>>,
    ) -> Option<WrappedString>,
) -> Wrap {
    let (axes, origin) = surface_frame(system, state, surface);
    let p = axes.transpose() * (a.v - origin);
    let q = axes.transpose() * (b.v - origin);
    if surface.contains(&p) {
        return Wrap::Inside(0);
    }
    if surface.contains(&q) {
        return Wrap::Inside(1);
    }
    let warm = state.strings.get(surface.slot).and_then(Option::as_ref);
    let Some(string) = place(&p, &q, warm) else {
        return Wrap::Straight(1.0);
    };
    Wrap::OverString(
        wrapped_scalar(
            system,
            state,
            a,
            b,
            surface.frame,
            axes * string.enter,
            axes * string.leave,
            string.length,
        ),
        string.points,
    )
}

/// The shortest string from `p` to `q` (outside the ellipsoid of semi-axes `radii` at the
/// origin) over the ellipsoid; `None` when the straight line clears it. The search starts from
/// `warm` (the last step's points) or bulges the chord out on the side of `hint`.
fn string_over_ellipsoid(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    radii: &Vector3<f64>,
    hint: Option<Vector3<f64>>,
    warm: Option<&Vec<Vector3<f64>>>,
    mesh: usize,
) -> Option<WrappedString> {
    let metric = Vector3::new(
        1.0 / (radii.x * radii.x),
        1.0 / (radii.y * radii.y),
        1.0 / (radii.z * radii.z),
    );
    let level = |x: &Vector3<f64>| x.component_mul(&metric).dot(x);
    let d = q - p;
    let dd = d.component_mul(&metric).dot(&d);
    let along = if dd > 0.0 {
        (-p.component_mul(&metric).dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let closest = p + d * along;
    if level(&closest) >= 1.0 {
        return None;
    }
    let points = match warm {
        Some(points) => points.clone(),
        None => {
            // Bulge the chord out of the surface on the hint's side, or on the side of the
            // centre the chord passes (any side across when it runs through the centre).
            let mut away = hint
                .map(|h| h - closest)
                .unwrap_or(closest)
                .component_mul(&metric);
            if away.norm() < 1e-12 {
                away = d.cross(&Vector3::x());
                if away.norm() < 1e-12 {
                    away = d.cross(&Vector3::y());
                }
            }
            let away = away.normalize() * radii.max();
            (1..=mesh)
                .map(|i| {
                    let t = i as f64 / (mesh + 1) as f64;
                    onto_ellipsoid(&(p + d * t + away * (4.0 * t * (1.0 - t))), &metric)
                })
                .collect()
        }
    };
    let points = shortest_string(p, q, points, radii, &metric);
    Some(WrappedString::through(p, q, points))
}

/// The point of the ellipsoid `xᵀ diag(metric) x = 1` on the ray from its centre through `y`.
fn onto_ellipsoid(y: &Vector3<f64>, metric: &Vector3<f64>) -> Vector3<f64> {
    let scale = y.component_mul(metric).dot(y).sqrt();
    if scale > 0.0 { y / scale } else { *y }
}

/// The circle of points of the ellipsoid where a line from the outside point `p` touches it
/// (its horizon seen from `p`), as the ellipsoid's image of a circle of the unit sphere:
/// `x(φ) = D (c + ρ (cos φ e₁ + sin φ e₂))`, `D = diag(radii)`.
struct Horizon {
    radii: Vector3<f64>,
    centre: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
}

impl Horizon {
    fn seen_from(p: &Vector3<f64>, radii: &Vector3<f64>) -> Horizon {
        // In the unit sphere's coordinates u = D⁻¹x the horizon is the circle m·u = 1.
        let m = p.component_div(radii);
        let m2 = m.norm_squared();
        let axis = m / m2.sqrt();
        let helper = if axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = axis.cross(&helper).normalize();
        let e2 = axis.cross(&e1);
        let radius = (1.0 - 1.0 / m2).max(0.0).sqrt();
        Horizon {
            radii: *radii,
            centre: m / m2,
            e1: e1 * radius,
            e2: e2 * radius,
        }
    }

    fn at(&self, phi: f64) -> Vector3<f64> {
        (self.centre + self.e1 * phi.cos() + self.e2 * phi.sin()).component_mul(&self.radii)
    }

    fn rate(&self, phi: f64) -> Vector3<f64> {
        (self.e2 * phi.cos() - self.e1 * phi.sin()).component_mul(&self.radii)
    }

    /// The angle of the horizon point nearest (in the sphere's coordinates) to `x`.
    fn angle_near(&self, x: &Vector3<f64>) -> f64 {
        let u = x.component_div(&self.radii) - self.centre;
        u.dot(&self.e2).atan2(u.dot(&self.e1))
    }
}

/// The points on the ellipsoid of semi-axes `radii` (`metric` their inverse squares) that make
/// the shortest string `p → points → q`.
///
/// The first and last points lie on the horizons of `p` and `q` (where a straight end is
/// tangent, as it is on the shortest string: a point beyond it would let the end cut through
/// the body), each one angle; the others are radial projections of free vectors. The search
/// minimises `|p − x₁| + √((m − 1) Σ|xᵢ₊₁ − xᵢ|²) + |x_m − q|`, which is at least the string's
/// length and equals it when the points are evenly spaced (Cauchy–Schwarz), so its minimum is
/// the shortest string with its points spread evenly (points sliding along the string are
/// no flat direction). Limited-memory BFGS with a backtracking line search.
fn shortest_string(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    start: Vec<Vector3<f64>>,
    radii: &Vector3<f64>,
    metric: &Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let m = start.len().max(3);
    let (from, to) = (Horizon::seen_from(p, radii), Horizon::seen_from(q, radii));
    // The unknowns: φ₁, the free vectors of the inner points, φ_m.
    let decode = |z: &[f64]| -> Vec<Vector3<f64>> {
        let mut x = Vec::with_capacity(m);
        x.push(from.at(z[0]));
        for i in 1..m - 1 {
            let y = Vector3::new(z[3 * i - 2], z[3 * i - 1], z[3 * i]);
            x.push(onto_ellipsoid(&y, metric));
        }
        x.push(to.at(z[3 * (m - 2) + 1]));
        x
    };
    let encode = |x: &[Vector3<f64>]| -> Vec<f64> {
        let mut z = Vec::with_capacity(3 * (m - 2) + 2);
        z.push(from.angle_near(&x[0]));
        for point in &x[1..m - 1] {
            z.extend(point.iter());
        }
        z.push(to.angle_near(&x[m - 1]));
        z
    };
    let objective = |z: &[f64]| -> (f64, Vec<f64>) {
        let x = decode(z);
        let head = x[0] - p;
        let tail = x[m - 1] - q;
        let energy: f64 = x.windows(2).map(|w| (w[1] - w[0]).norm_squared()).sum();
        let middle = ((m - 1) as f64 * energy).sqrt();
        let mut g = vec![Vector3::zeros(); m];
        g[0] += head / head.norm().max(1e-300);
        g[m - 1] += tail / tail.norm().max(1e-300);
        if middle > 0.0 {
            let factor = (m - 1) as f64 / middle;
            for i in 0..m - 1 {
                let step = (x[i + 1] - x[i]) * factor;
                g[i] -= step;
                g[i + 1] += step;
            }
        }
        // Back to the unknowns: the horizon's rate at the ends; ∂x/∂y = I − x (M x)ᵀ at the
        // inner points (their free vectors are kept on the surface, |y| scaled so that y = x).
        let mut gz = Vec::with_capacity(z.len());
        gz.push(g[0].dot(&from.rate(z[0])));
        for i in 1..m - 1 {
            let gi = g[i] - x[i].component_mul(metric) * x[i].dot(&g[i]);
            gz.extend(gi.iter());
        }
        gz.push(g[m - 1].dot(&to.rate(z[3 * (m - 2) + 1])));
        (head.norm() + middle + tail.norm(), gz)
    };
    let dot = |u: &[f64], v: &[f64]| -> f64 { u.iter().zip(v).map(|(a, b)| a * b).sum() };
    let mut start = start;
    start.resize(m, start.last().copied().unwrap_or_else(|| from.at(0.0)));
    let mut z = encode(&start);
    let (mut f, mut g) = objective(&z);
    let scale = (q - p).norm().max(1e-12);
    let mut history: std::collections::VecDeque<(Vec<f64>, Vec<f64>, f64)> =
        std::collections::VecDeque::new();
    for _ in 0..10_000 {
        if g.iter().fold(0.0_f64, |acc, v| acc.max(v.abs())) < 1e-12 {
            break;
        }
        // Two-loop recursion: direction = −H g.
        let mut r = g.clone();
        let mut alphas = Vec::with_capacity(history.len());
        for (s, y, rho) in history.iter().rev() {
            let alpha = rho * dot(s, &r);
            for (ri, yi) in r.iter_mut().zip(y) {
                *ri -= yi * alpha;
            }
            alphas.push(alpha);
        }
        // The initial inverse Hessian: the string's stiffness is a path Laplacian over the
        // points (its condition grows with the mesh squared), so its inverse, scaled by the
        // last step's curvature, makes the iterations independent of the mesh.
        let gamma = history.back().map_or(1e-2 * scale * m as f64, |(s, y, _)| {
            dot(s, y) / dot(y, &laplacian_solve(y, m))
        });
        r = laplacian_solve(&r, m);
        for ri in r.iter_mut() {
            *ri *= gamma;
        }
        for ((s, y, rho), alpha) in history.iter().zip(alphas.into_iter().rev()) {
            let beta = rho * dot(y, &r);
            for (ri, si) in r.iter_mut().zip(s) {
                *ri += si * (alpha - beta);
            }
        }
        let mut direction: Vec<f64> = r.iter().map(|v| -v).collect();
        let mut slope = dot(&direction, &g);
        if slope >= 0.0 {
            history.clear();
            direction = g.iter().map(|v| -v * 1e-2 * scale).collect();
            slope = dot(&direction, &g);
        }
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..50 {
            let mut trial: Vec<f64> = z
                .iter()
                .zip(&direction)
                .map(|(z, d)| z + d * step)
                .collect();
            // Keep the free vectors on the surface (the objective does not see their length).
            let points = decode(&trial);
            for i in 1..m - 1 {
                trial[3 * i - 2..=3 * i].copy_from_slice(points[i].as_slice());
            }
            let (trial_f, trial_g) = objective(&trial);
            if trial_f <= f + 1e-4 * step * slope {
                accepted = Some((trial, trial_f, trial_g));
                break;
            }
            step *= 0.5;
        }
        let Some((next, next_f, next_g)) = accepted else {
            break;
        };
        let s: Vec<f64> = next.iter().zip(&z).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = next_g.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-300 {
            history.push_back((s, y, 1.0 / sy));
            if history.len() > 8 {
                history.pop_front();
            }
        }
        let converged = (f - next_f).abs() <= 1e-16 * f.abs();
        z = next;
        f = next_f;
        g = next_g;
        if converged {
            break;
        }
    }
    decode(&z)
}

/// `L⁻¹ v` for the unknowns of [`shortest_string`] (φ₁, three coordinates per inner point,
/// φ_m), with `L` the path Laplacian `tridiag(−1, 2, −1)` of the `m` points: the inner points'
/// coordinates, each coordinate apart, by Thomas's algorithm; the two end angles are the
/// chain's ends and keep their own scale.
fn laplacian_solve(v: &[f64], m: usize) -> Vec<f64> {
    let mut out = v.to_vec();
    let inner = m.saturating_sub(2);
    if inner == 0 {
        return out;
    }
    for k in 0..3 {
        let at = |i: usize| 3 * i + 1 + k;
        // Forward sweep of tridiag(−1, 2, −1).
        let mut c = vec![0.0; inner];
        let mut d = vec![0.0; inner];
        for i in 0..inner {
            let (lower, diagonal, upper) = (-1.0, 2.0, -1.0);
            let denominator = if i == 0 {
                diagonal
            } else {
                diagonal - lower * c[i - 1]
            };
            c[i] = upper / denominator;
            d[i] = if i == 0 {
                v[at(i)] / denominator
            } else {
                (v[at(i)] - lower * d[i - 1]) / denominator
            };
        }
        for i in (0..inner).rev() {
            out[at(i)] = if i + 1 == inner {
                d[i]
            } else {
                d[i] - c[i] * out[at(i + 1)]
            };
        }
    }
    out
}

/// The length of a string from `a` to `b` wrapped over a surface on the body of `frame`, as a
/// scalar with its gradient and rate: by the envelope theorem moving an end point changes the
/// length by the string's direction there, and moving the surface rigidly is moving both ends
/// the other way. `enter` is the direction at `a`, `leave` at `b` (global). The convective term
/// is not computed (0): a wrapped length is never driven.
#[allow(clippy::too_many_arguments)]
fn wrapped_scalar(
    system: &MechSystem,
    state: &State,
    a: &Vec3,
    b: &Vec3,
    frame: usize,
    enter: Vector3<f64>,
    leave: Vector3<f64>,
    length: f64,
) -> Scalar {
    let n = system.dof();
    // dL = −enter·(δa − δs(a)) + leave·(δb − δs(b)), δs(x) the motion of the surface's body
    // at x.
    let mut g = a.j.tr_mul(&(-enter)) + b.j.tr_mul(&leave);
    let mut d_length = -enter.dot(&a.d) + leave.dot(&b.d);
    if let Body::Segment(s) = system.frames[frame].body {
        for (point, weight) in [(a.v, -enter), (b.v, leave)] {
            let local = state.rot[s].transpose() * (point - state.r[s]);
            let carried = Vec3::body_point(
                s,
                n,
                (&state.r[s], &state.rot[s], &state.vel[s], &state.omega[s]),
                &local,
            );
            g -= carried.j.tr_mul(&weight);
            d_length -= weight.dot(&carried.d);
        }
    }
    Scalar {
        v: length,
        g,
        d: d_length,
        c: 0.0,
    }
}

fn over_cylinder(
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

/// One constraint equation: its component and the prescribed position, velocity and
/// acceleration.
pub(crate) type Equation = (Component, (f64, f64, f64));

/// The equations of one constraint object: its components and, per component, the
/// prescribed position, velocity and acceleration at `t`.
pub(crate) fn constraint_equations(
    system: &MechSystem,
    state: &State,
    constraint: &Constraint,
    t: f64,
) -> Result<Vec<Equation>, String> {
    let components = match (&constraint.joint, &constraint.measure) {
        (Some(joint), _) => joint_constraints(system, state, joint),
        (None, Some(m)) => measure(system, state, m)?,
        (None, None) => Vec::new(),
    };
    let mut equations: Vec<Equation> = components
        .into_iter()
        .enumerate()
        .map(|(i, c)| {
            let target = if constraint.joint.is_some() {
                (0.0, 0.0, 0.0)
            } else {
                constraint.motion.at(i, t)?
            };
            Ok((c, target))
        })
        .collect::<Result<_, String>>()?;
    if constraint.measure.as_ref().is_some_and(is_whole_cardan) {
        closer_cardan_branch(&mut equations);
    }
    Ok(equations)
}

/// Whether a driver's measure is the three Cardan angles of one `AnyKinRotational`, in
/// order (directly or through an organiser that keeps them all).
fn is_whole_cardan(measure: &Measure) -> bool {
    match measure {
        Measure::Rotational {
            kind: RotationKind::AxesAngles,
            axes,
            ..
        } => axes[0] != axes[2],
        Measure::Org { parts, select } => {
            matches!(parts.as_slice(), [part] if is_whole_cardan(part))
                && select.as_ref().is_none_or(|s| s.as_slice() == [0, 1, 2])
        }
        _ => false,
    }
}

/// Cardan angles name each orientation twice: (a, b, c) and (a + π, π − b, c + π). The
/// measure gives the first, with the middle angle in [−π/2, π/2]; a driver may ask for the
/// other (AMMR's push-up turns the hand by `{0, pi, 0}`). The equations take the one closer
/// to the driver's values (I: the reference does not say how AnyBody picks).
fn closer_cardan_branch(equations: &mut [Equation]) {
    let [first, middle, last] = equations else {
        return;
    };
    let pi = std::f64::consts::PI;
    let miss = |values: [f64; 3], targets: [f64; 3]| -> f64 {
        (0..3).map(|k| wrap(values[k] - targets[k]).powi(2)).sum()
    };
    let targets = [first.1.0, middle.1.0, last.1.0];
    let values = [first.0.s.v, middle.0.s.v, last.0.s.v];
    let other = [values[0] + pi, pi - values[1], values[2] + pi];
    if miss(other, targets) + 1e-12 < miss(values, targets) {
        first.0.s.v += pi;
        middle.0.s = middle.0.s.scale(-1.0);
        middle.0.s.v += pi;
        last.0.s.v += pi;
    }
}

/// The stacked constraint equations.
#[derive(Clone)]
pub(crate) struct Rows {
    /// Φ.
    pub phi: DVector<f64>,
    /// G = ∂Φ/∂q (rows × 6·segments).
    pub jac: DMatrix<f64>,
    /// Right-hand side of the velocity equations.
    pub vel_rhs: DVector<f64>,
    /// Right-hand side of the acceleration equations.
    pub acc_rhs: DVector<f64>,
    /// Per row, whether it is solved exactly (`Hard`) or in the least-squares sense (`Soft`,
    /// with the over-determinate solver only).
    pub hard: Vec<bool>,
}

/// Wraps an angle difference to (−π, π].
fn wrap(angle: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let wrapped = angle - two_pi * (angle / two_pi).round();
    if wrapped <= -std::f64::consts::PI {
        wrapped + two_pi
    } else {
        wrapped
    }
}

pub(crate) fn rows(system: &MechSystem, state: &State, t: f64) -> Result<Rows, KinError> {
    let m = system.constraint_count();
    let n = system.dof();
    let mut out = Rows {
        phi: DVector::zeros(m),
        jac: DMatrix::zeros(m, n),
        vel_rhs: DVector::zeros(m),
        acc_rhs: DVector::zeros(m),
        hard: Vec::with_capacity(m),
    };
    let mut row = 0;
    for (index, constraint) in system.constraints.iter().enumerate() {
        let equations =
            constraint_equations(system, state, constraint, t).map_err(|e| KinError::Measure {
                constraint: index,
                text: format!("{} : {e}", constraint.name),
            })?;
        for (k, (component, (p, v, a))) in equations.into_iter().enumerate() {
            let error = component.s.v - p;
            // A weighted row counts `w·error²` in the least squares: scaled by √w.
            let scale = constraint.weights.get(k).map_or(1.0, |w| w.sqrt());
            out.phi[row] = scale * if component.angle { wrap(error) } else { error };
            out.jac
                .row_mut(row)
                .copy_from(&(scale * component.s.g.transpose()));
            out.vel_rhs[row] = scale * v;
            out.acc_rhs[row] = scale * (a - component.s.c);
            out.hard.push(
                constraint
                    .types
                    .get(k)
                    .is_none_or(|&kind| kind != super::system::ConstraintType::Soft),
            );
            row += 1;
        }
    }
    // Force-dependent rows hold their measure at the value the FDK iteration chose; it is
    // quasi-static (**I**): the value's rates are taken as zero within the step.
    for &(row, value) in &state.force_dependent {
        if row < m {
            out.phi[row] -= value;
        }
    }
    Ok(out)
}

/// Why the kinematics failed. Each case names the constraint objects concerned (indices into
/// [`MechSystem::constraints`]) for the detail of the message.
#[derive(Debug, Clone, PartialEq)]
pub enum KinError {
    /// The Newton step had to be damped below the smallest relaxation; the constraint with
    /// the largest error and that error.
    Relaxation {
        /// The worst constraint and its error.
        worst: Option<(usize, f64)>,
    },
    /// The iterations ran out with this error left, largest at `worst`.
    Iterations {
        /// The largest error.
        error: f64,
        /// The worst constraint.
        worst: Option<usize>,
    },
    /// The Jacobian is singular: only `rank` of the equations are independent.
    Singular {
        /// The rank of the Jacobian.
        rank: usize,
        /// The constraints holding the dependent equations.
        dependent: Vec<usize>,
    },
    /// A measure of constraint `constraint` could not be evaluated.
    Measure {
        /// The constraint.
        constraint: usize,
        /// What went wrong, with its name.
        text: String,
    },
}

/// The constraint that owns equation `row`.
fn owner(system: &MechSystem, row: usize) -> Option<usize> {
    let mut first = 0;
    for (index, constraint) in system.constraints.iter().enumerate() {
        first += constraint.count();
        if row < first {
            return Some(index);
        }
    }
    None
}

/// The constraint with the largest error, and the error.
fn worst(system: &MechSystem, phi: &DVector<f64>) -> Option<(usize, f64)> {
    let (row, error) = phi
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    Some((owner(system, row)?, error.abs()))
}

/// The constraints whose equations depend on the others': the equations left over when a
/// rank-revealing QR of `Gᵀ` has taken the independent ones.
fn singular(system: &MechSystem, jac: &DMatrix<f64>) -> KinError {
    let elimination = super::linalg::Elimination::new(&jac.transpose());
    let rank = elimination.rank;
    let mut dependent: Vec<usize> = elimination
        .dependent_columns()
        .iter()
        .filter_map(|&row| owner(system, row))
        .collect();
    dependent.sort_unstable();
    dependent.dedup();
    KinError::Singular { rank, dependent }
}

/// Converged when no equation is off by more than this (m or rad).
const CONVERGED: f64 = 1e-12;
/// The smallest Newton relaxation tried before giving up.
const MIN_RELAXATION: f64 = 1.0 / 1024.0;

/// Solves the positions at time `t` from the current state (a square system is assumed:
/// as many equations as coordinates); returns the number of iterations.
pub fn solve_positions(
    system: &MechSystem,
    state: &mut State,
    t: f64,
    tolerance: f64,
    max_iteration: usize,
) -> Result<usize, KinError> {
    if system.dof() == 0 {
        // No segment: nothing moves (an empty study runs its time steps).
        return Ok(0);
    }
    if system.settings.over_determinate {
        return least_squares_positions(system, state, t, tolerance, max_iteration);
    }
    state.rest();
    let mut current = match rows(system, state, t) {
        Ok(current) => current,
        // The start guess sits where a measure has no derivative (Cardan angles in gimbal
        // lock at the load-time axes, as AMMR's push-up hands are): every body turned by a
        // microradian starts off that point, and where Newton starts does not change the
        // solution it finds.
        Err(KinError::Measure { .. }) => {
            nudge(state);
            rows(system, state, t)?
        }
        Err(error) => return Err(error),
    };
    for iteration in 0..max_iteration {
        let error = current.phi.amax();
        if error < CONVERGED {
            return Ok(iteration);
        }
        let Some(delta) = current.jac.clone().lu().solve(&(-&current.phi)) else {
            return Err(singular(system, &current.jac));
        };
        let merit = current.phi.norm();
        let mut factor = 1.0;
        loop {
            let mut trial = state.clone();
            trial.step(&delta, factor);
            let next = rows(system, &trial, t)?;
            let next_merit = next.phi.norm();
            if next_merit <= (1.0 - 1e-4 * factor) * merit || next.phi.amax() < CONVERGED {
                *state = trial;
                current = next;
                break;
            }
            factor /= 2.0;
            if factor < MIN_RELAXATION {
                // Round-off floor: the error cannot shrink any further but is acceptable.
                if error <= tolerance && delta.amax() < 1e-10 {
                    return Ok(iteration);
                }
                // Far from the solution the Newton direction may not lower the error at all
                // (a body's start guess half a turn off). Levenberg–Marquardt steps always
                // can; once they have, Newton goes on from there.
                match levenberg_marquardt(system, state, t, &current)? {
                    Some(better) => {
                        current = better;
                        break;
                    }
                    None => {
                        return Err(KinError::Relaxation {
                            worst: worst(system, &current.phi),
                        });
                    }
                }
            }
        }
    }
    let error = current.phi.amax();
    if error <= tolerance {
        Ok(max_iteration)
    } else {
        Err(KinError::Iterations {
            error,
            worst: worst(system, &current.phi).map(|w| w.0),
        })
    }
}

/// Turns every body by 1e-6 rad about a fixed skew axis (one no model lines its frames up
/// with).
fn nudge(state: &mut State) {
    let turn = nalgebra::Rotation3::new(Vector3::new(1.0, 2.0, 3.0).normalize() * 1e-6);
    for rot in &mut state.rot {
        *rot = turn.matrix() * *rot;
    }
}

/// Up to [`LM_STEPS`] Levenberg–Marquardt steps, `(JᵀJ + μ·diag(JᵀJ) + μ·I) δ = −JᵀΦ`, from
/// `current` (the rows at `state`), each kept only if it lowers ‖Φ‖, with μ lowered after a
/// success and raised after a failure. Returns the rows at the improved state when the error
/// fell to half its start, `None` when it could not.
fn levenberg_marquardt(
    system: &MechSystem,
    state: &mut State,
    t: f64,
    current: &Rows,
) -> Result<Option<Rows>, KinError> {
    const LM_STEPS: usize = 60;
    let start = current.phi.norm();
    let mut rows_now = current.clone();
    let mut merit = start;
    let mut damping = 1e-3;
    for _ in 0..LM_STEPS {
        let normal = rows_now.jac.tr_mul(&rows_now.jac);
        let gradient = rows_now.jac.tr_mul(&rows_now.phi);
        let mut damped = normal.clone();
        for i in 0..damped.nrows() {
            damped[(i, i)] += damping * (normal[(i, i)] + 1.0);
        }
        let Some(delta) = damped.cholesky().map(|c| c.solve(&(-&gradient))) else {
            damping *= 10.0;
            continue;
        };
        let mut trial = state.clone();
        trial.step(&delta, 1.0);
        let next = rows(system, &trial, t)?;
        let next_merit = next.phi.norm();
        if next_merit < merit {
            *state = trial;
            rows_now = next;
            merit = next_merit;
            damping = (damping / 3.0).max(1e-12);
            if merit <= 0.5 * start {
                return Ok(Some(rows_now));
            }
        } else {
            damping *= 4.0;
            if damping > 1e12 {
                break;
            }
        }
    }
    Ok(None)
}

/// Solves velocities and accelerations at the current positions.
pub fn solve_motion(system: &MechSystem, state: &mut State, t: f64) -> Result<(), KinError> {
    if system.dof() == 0 {
        return Ok(());
    }
    if system.settings.over_determinate {
        return least_squares_motion(system, state, t);
    }
    state.rest();
    let at_rest = rows(system, state, t)?;
    let lu = at_rest.jac.clone().lu();
    let Some(v) = lu.solve(&at_rest.vel_rhs) else {
        return Err(singular(system, &at_rest.jac));
    };
    state.set_velocities(&v);
    let moving = rows(system, state, t)?;
    let Some(a) = lu.solve(&moving.acc_rhs) else {
        return Err(singular(system, &at_rest.jac));
    };
    state.set_accelerations(&a);
    Ok(())
}

/// `min ½‖G_s x − b_s‖²` subject to `G_h x = b_h` (rows split by [`Rows::hard`]), from its
/// optimality conditions; a tiny ridge on the soft block settles the directions no soft row
/// sees (then the least-norm move).
fn constrained_least_squares(
    system: &MechSystem,
    jac: &DMatrix<f64>,
    rhs: &DVector<f64>,
    hard: &[bool],
) -> Result<DVector<f64>, KinError> {
    let n = jac.ncols();
    let hard_rows: Vec<usize> = (0..jac.nrows()).filter(|&r| hard[r]).collect();
    let soft_rows: Vec<usize> = (0..jac.nrows()).filter(|&r| !hard[r]).collect();
    let h = hard_rows.len();
    let mut kkt = DMatrix::zeros(n + h, n + h);
    let mut right = DVector::zeros(n + h);
    for &r in &soft_rows {
        let row = jac.row(r);
        kkt.view_mut((0, 0), (n, n))
            .ger(1.0, &row.transpose(), &row.transpose(), 1.0);
        right.rows_mut(0, n).axpy(rhs[r], &row.transpose(), 1.0);
    }
    let scale = (kkt.trace() / n.max(1) as f64).max(1.0);
    for i in 0..n {
        kkt[(i, i)] += 1e-12 * scale;
    }
    for (k, &r) in hard_rows.iter().enumerate() {
        let row = jac.row(r);
        kkt.view_mut((n + k, 0), (1, n)).copy_from(&row);
        kkt.view_mut((0, n + k), (n, 1)).copy_from(&row.transpose());
        right[n + k] = rhs[r];
    }
    let solution = kkt
        .lu()
        .solve(&right)
        .ok_or_else(|| singular(system, jac))?;
    Ok(solution.rows(0, n).into_owned())
}

/// `KinSolOverDeterminate` (semantics §2.5): Hard constraints exact, Soft ones in the
/// least-squares sense, by Gauss–Newton steps on the constrained problem.
fn least_squares_positions(
    system: &MechSystem,
    state: &mut State,
    t: f64,
    tolerance: f64,
    max_iteration: usize,
) -> Result<usize, KinError> {
    state.rest();
    let mut current = rows(system, state, t)?;
    for iteration in 0..max_iteration {
        let delta =
            constrained_least_squares(system, &current.jac, &(-&current.phi), &current.hard)?;
        let hard_error = (0..current.phi.len())
            .filter(|&r| current.hard[r])
            .map(|r| current.phi[r].abs())
            .fold(0.0, f64::max);
        if delta.amax() < 1e-12 && hard_error < tolerance {
            return Ok(iteration);
        }
        state.step(&delta, 1.0);
        current = rows(system, state, t)?;
    }
    let hard_error = (0..current.phi.len())
        .filter(|&r| current.hard[r])
        .map(|r| current.phi[r].abs())
        .fold(0.0, f64::max);
    if hard_error <= tolerance {
        Ok(max_iteration)
    } else {
        Err(KinError::Iterations {
            error: hard_error,
            worst: worst(system, &current.phi).map(|w| w.0),
        })
    }
}

/// Velocities and accelerations of the over-determinate solver: the same constrained least
/// squares on the velocity and acceleration equations (**I**: AnyBody differentiates the
/// positions numerically, `ApproxVelAccPerturb`; these are the exact derivatives of the
/// least-squares positions only when the soft constraints agree).
fn least_squares_motion(system: &MechSystem, state: &mut State, t: f64) -> Result<(), KinError> {
    state.rest();
    let at_rest = rows(system, state, t)?;
    let v = constrained_least_squares(system, &at_rest.jac, &at_rest.vel_rhs, &at_rest.hard)?;
    state.set_velocities(&v);
    let moving = rows(system, state, t)?;
    let a = constrained_least_squares(system, &moving.jac, &moving.acc_rhs, &moving.hard)?;
    state.set_accelerations(&a);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shortest path from `p` to `q` outside a sphere of radius `r` at the origin: in the
    /// plane through the three, tangent, arc, tangent.
    fn around_sphere(p: &Vector3<f64>, q: &Vector3<f64>, r: f64) -> f64 {
        let (a, b) = (p.norm(), q.norm());
        let between = p.angle(q);
        let (ga, gb) = ((r / a).acos(), (r / b).acos());
        (a * a - r * r).sqrt() + (b * b - r * r).sqrt() + r * (between - ga - gb)
    }

    #[test]
    fn a_string_over_a_sphere_is_the_great_circle_path() {
        let r = 0.1;
        let p = Vector3::new(0.02, -0.3, 0.05);
        let q = Vector3::new(-0.05, 0.45, 0.1);
        for mesh in [20, 80] {
            let string = string_over_ellipsoid(&p, &q, &Vector3::repeat(r), None, None, mesh)
                .expect("the chord cuts the sphere");
            let exact = around_sphere(&p, &q, r);
            // Chords of an arc are shorter than it: the gap shrinks with the mesh squared.
            let gap = exact - string.length;
            println!("mesh {mesh}: {} against {exact}", string.length);
            assert!(gap >= -1e-12, "{mesh}: {} vs {exact}", string.length);
            assert!(
                gap < 2e-7 * (20.0 / mesh as f64).powi(2),
                "{mesh}: gap {gap}"
            );
            assert!(string.points.iter().all(|x| (x.norm() - r).abs() < 1e-12));
            // The ends are tangent: the straight pieces are perpendicular to the radius.
            assert!(string.enter.dot(&string.points[0]).abs() < 1e-3);
        }
        let clear = Vector3::new(0.3, 0.45, 0.1);
        assert!(string_over_ellipsoid(&p, &clear, &Vector3::repeat(r), None, None, 20).is_none());
    }

    /// The shortest path outside the ellipse `(x/a)² + (y/b)² = 1` between two points of its
    /// plane: the least of tangent, arc either way, tangent over the pairs of tangent points
    /// (every such path stays outside, and the shortest is one of them).
    fn around_ellipse(p: [f64; 2], q: [f64; 2], a: f64, b: f64) -> f64 {
        let point = |phi: f64| [a * phi.cos(), b * phi.sin()];
        let tangents = |x: [f64; 2]| -> Vec<f64> {
            // cross(e'(φ), x − e(φ)) changes sign at each tangent point.
            let f = |phi: f64| {
                let e = point(phi);
                let de = [-a * phi.sin(), b * phi.cos()];
                de[0] * (x[1] - e[1]) - de[1] * (x[0] - e[0])
            };
            let n = 20000;
            let mut roots = Vec::new();
            for k in 0..n {
                let (mut lo, mut hi) = (
                    std::f64::consts::TAU * k as f64 / n as f64,
                    std::f64::consts::TAU * (k + 1) as f64 / n as f64,
                );
                if f(lo) * f(hi) > 0.0 {
                    continue;
                }
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if f(lo) * f(mid) <= 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                roots.push(0.5 * (lo + hi));
            }
            roots
        };
        let arc = |from: f64, to: f64| {
            // Simpson's rule on |e'(φ)| from `from` forwards to `to`.
            let span = (to - from).rem_euclid(std::f64::consts::TAU);
            let n = 20000;
            let h = span / n as f64;
            let speed = |phi: f64| (a * a * phi.sin().powi(2) + b * b * phi.cos().powi(2)).sqrt();
            (0..=n)
                .map(|k| {
                    let w = if k == 0 || k == n {
                        1.0
                    } else if k % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * speed(from + h * k as f64)
                })
                .sum::<f64>()
                * h
                / 3.0
        };
        let distance =
            |x: [f64; 2], y: [f64; 2]| ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt();
        let mut best = f64::INFINITY;
        for &s in &tangents(p) {
            for &t in &tangents(q) {
                let ends = distance(p, point(s)) + distance(q, point(t));
                best = best.min(ends + arc(s, t)).min(ends + arc(t, s));
            }
        }
        best
    }

    /// Over an ellipsoid long along z, a string between two points of its equatorial plane
    /// stays in that plane (symmetry, and the waist is where strings settle): the path round
    /// the section ellipse.
    #[test]
    fn a_string_over_an_ellipsoid_follows_its_principal_section() {
        let radii = Vector3::new(0.1, 0.15, 0.4);
        let p = Vector3::new(0.03, -0.35, 0.0);
        let q = Vector3::new(-0.02, 0.4, 0.0);
        let string = string_over_ellipsoid(&p, &q, &radii, None, None, 80)
            .expect("the chord cuts the ellipsoid");
        // The chord runs through the centre side x > 0 or x < 0 depending on round-off: the
        // two ways round differ, so compare with the way the string took.
        let exact = around_ellipse([p.x, p.y], [q.x, q.y], radii.x, radii.y);
        let side = string.points.iter().map(|x| x.x).sum::<f64>().signum();
        let mirrored = around_ellipse([-p.x, p.y], [-q.x, q.y], radii.x, radii.y);
        let expected = if side * (p.x + q.x) >= 0.0 {
            exact
        } else {
            mirrored
        };
        println!("{} against {expected}", string.length);
        assert!(
            (string.length - expected).abs() < 1e-6,
            "{} vs {expected} (or {exact} / {mirrored})",
            string.length
        );
        assert!(
            string.points.iter().all(|x| x.z.abs() < 1e-6),
            "out of the plane"
        );
    }

    /// The warm start (the last step's string) gives the same string, in few iterations.
    #[test]
    fn a_warm_string_stays_put() {
        let radii = Vector3::new(0.1, 0.12, 0.2);
        let p = Vector3::new(0.05, -0.3, 0.1);
        let q = Vector3::new(-0.04, 0.3, -0.05);
        let cold = string_over_ellipsoid(&p, &q, &radii, None, None, 30).expect("wraps");
        let warm =
            string_over_ellipsoid(&p, &q, &radii, None, Some(&cold.points), 30).expect("wraps");
        assert!((warm.length - cold.length).abs() < 1e-12);
    }
}
