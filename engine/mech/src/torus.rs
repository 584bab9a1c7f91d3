//! The shortest string over an `AnySurfTorus`, in the torus's own frame.
//!
//! The torus is the tube of radius `minor` round the circle of radius `major` in the frame's
//! xy-plane, centred on its origin (**I**: docs/mechanics.md gives no axis; the z axis is the one
//! AMMR's own initial wrapping points fit, which lie on the tube in the xz-plane at
//! `x = −MajorRadius`, as `AnySurfCylinder`'s axis is z).
//!
//! A torus is not convex: a string may run over the tube's outside, through the hole, or leave
//! the surface in between, so the ellipsoid's parametrisation (every mesh point on the
//! surface) does not apply. Here the `StringMesh` points are free points kept outside the
//! tube, and the string minimises a weighted energy of its pieces whose minimum is the
//! shortest polygon with its points at chosen arc positions ([`relax`], an active-set Newton
//! method on the chain). The positions are chosen so that the mesh lies where the string
//! touches the tube and the straight ends are exact ([`solve`]); AnyBody's own placement of
//! the mesh is not documented (**I**).

use nalgebra::{Vector2, Vector3};

/// A string wrapped over a surface, in the surface's frame.
pub(crate) struct WrappedString {
    /// Its whole length, straight ends included.
    pub length: f64,
    /// Its mesh points.
    pub points: Vec<Vector3<f64>>,
    /// The unit direction where it leaves the first end.
    pub enter: Vector3<f64>,
    /// The unit direction where it reaches the second end.
    pub leave: Vector3<f64>,
}

impl WrappedString {
    /// The string `p → points → q` (at least one point): its length and its directions at the
    /// two ends (the chord's where an end coincides with its neighbouring point).
    pub fn through(p: &Vector3<f64>, q: &Vector3<f64>, points: Vec<Vector3<f64>>) -> Self {
        let first = points[0];
        let last = points[points.len() - 1];
        let inner: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let chord = || (q - p).normalize();
        WrappedString {
            length: (first - p).norm() + inner + (q - last).norm(),
            enter: (first - p).try_normalize(0.0).unwrap_or_else(chord),
            leave: (q - last).try_normalize(0.0).unwrap_or_else(chord),
            points,
        }
    }
}

/// A torus round the z axis.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Torus {
    /// Radius of the centre circle of the tube.
    pub major: f64,
    /// Radius of the tube.
    pub minor: f64,
}

impl Torus {
    /// The point of the tube's centre circle nearest to `x`, and `x`'s offset from it. On the z
    /// axis every point of the circle is nearest; the one on +x is taken.
    fn centre_of(&self, x: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let radial = Vector2::new(x.x, x.y);
        let rho = radial.norm();
        let towards = if rho > 0.0 {
            radial / rho
        } else {
            Vector2::x()
        };
        let centre = Vector3::new(towards.x * self.major, towards.y * self.major, 0.0);
        (centre, x - centre)
    }

    /// How far `x` lies outside the tube (negative inside).
    pub fn clearance(&self, x: &Vector3<f64>) -> f64 {
        let (_, offset) = self.centre_of(x);
        offset.norm() - self.minor
    }

    /// Whether `x` lies inside the tube.
    pub fn contains(&self, x: &Vector3<f64>) -> bool {
        self.clearance(x) < 0.0
    }

    /// `x` when it lies outside the tube, else the nearest point of the tube's surface, on the
    /// side of `side` (an offset from the centre circle) when `x` is on the centre circle.
    fn outside(&self, x: &Vector3<f64>, side: &Vector3<f64>) -> Vector3<f64> {
        if self.clearance(x) >= 0.0 {
            return *x;
        }
        self.onto(x, side)
    }

    /// The point of the tube's surface nearest to `x`, on the side of `side` (an offset from
    /// the centre circle) when `x` is on the centre circle.
    fn onto(&self, x: &Vector3<f64>, side: &Vector3<f64>) -> Vector3<f64> {
        let (centre, offset) = self.centre_of(x);
        let distance = offset.norm();
        let direction = if distance > 1e-12 * self.minor {
            offset / distance
        } else {
            side.normalize()
        };
        centre + direction * self.minor
    }

    /// Where the segment `p → q` comes nearest to the tube: the parameter along it and the
    /// clearance there. Sampled, then refined by golden-section search round the best sample
    /// (the clearance along a line has at most a few minima: a grazing pass between samples
    /// is found to within the refinement).
    fn nearest_on_chord(&self, p: &Vector3<f64>, q: &Vector3<f64>) -> (f64, f64) {
        const SAMPLES: usize = 128;
        let at = |s: f64| self.clearance(&(p + (q - p) * s));
        let (mut best, mut lowest) = (0.0, at(0.0));
        for k in 1..=SAMPLES {
            let s = k as f64 / SAMPLES as f64;
            let c = at(s);
            if c < lowest {
                (best, lowest) = (s, c);
            }
        }
        let step = 1.0 / SAMPLES as f64;
        let (mut lo, mut hi) = ((best - step).max(0.0), (best + step).min(1.0));
        let ratio = (5.0_f64.sqrt() - 1.0) / 2.0;
        for _ in 0..60 {
            let a = hi - ratio * (hi - lo);
            let b = lo + ratio * (hi - lo);
            if at(a) < at(b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        let s = (lo + hi) / 2.0;
        let c = at(s);
        if c < lowest { (s, c) } else { (best, lowest) }
    }
}

/// The shortest string from `p` to `q` (both outside the tube) over `torus`; `None` when the
/// straight line clears it. The search starts from `warm` (the last step's points, kept when
/// they number `mesh`) or from the chord pushed out of the tube on one side: the side of
/// `hint` (a point the string should pass near), else the side where the chord comes nearest
/// to the tube's surface.
pub(crate) fn string_over_torus(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    torus: &Torus,
    hint: Option<Vector3<f64>>,
    warm: Option<&Vec<Vector3<f64>>>,
    mesh: usize,
) -> Option<WrappedString> {
    let (nearest, clearance) = torus.nearest_on_chord(p, q);
    if clearance >= 0.0 {
        return None;
    }
    let mesh = mesh.max(1);
    let points = match warm.filter(|points| points.len() == mesh) {
        Some(points) => solve(p, q, points.clone(), torus),
        None => {
            let closest = p + (q - p) * nearest;
            let side = match hint {
                Some(hint) => torus.centre_of(&hint).1,
                None => torus.centre_of(&closest).1,
            };
            let side = if side.norm() > 0.0 {
                side
            } else {
                Vector3::z()
            };
            solve(p, q, chord_outside(p, q, mesh, torus, &side), torus)
        }
    };
    Some(WrappedString::through(p, q, points))
}

/// `count` points evenly along the chord, those inside the tube put on its surface, all on the
/// side of `side` (a string cannot pass both sides of the tube at once).
fn chord_outside(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    count: usize,
    torus: &Torus,
    side: &Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let side = side.normalize();
    (1..=count)
        .map(|i| {
            let x = p + (q - p) * (i as f64 / (count + 1) as f64);
            let (centre, mut offset) = torus.centre_of(&x);
            if offset.norm() >= torus.minor {
                return x;
            }
            if offset.dot(&side) < 0.0 {
                offset -= side * (2.0 * offset.dot(&side));
            }
            let direction = offset.try_normalize(1e-12).unwrap_or(side);
            centre + direction * torus.minor
        })
        .collect()
}

/// The string from `points`: relaxed with the spacing they have, then re-spaced so that the
/// mesh lies where the string touches the tube (see [`relax`] and [`contact_spacing`]: the
/// straight ends run to their tangent points, the mesh evenly between). Each round
/// re-measures the contact; the rounds stop when the spacing no longer moves.
fn solve(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    points: Vec<Vector3<f64>>,
    torus: &Torus,
) -> Vec<Vector3<f64>> {
    let mut pieces = piece_lengths(p, q, &points);
    let mut points = relax(p, q, points, torus, &pieces);
    for _ in 0..6 {
        let Some(next) = contact_spacing(p, q, &points, torus) else {
            break;
        };
        let settled = next
            .iter()
            .zip(&pieces)
            .all(|(a, b)| (a - b).abs() <= 1e-9 * b.max(1e-300));
        points = resample_at(p, q, &points, &next);
        pieces = next;
        points = relax(p, q, points, torus, &pieces);
        if settled {
            break;
        }
    }
    points
}

/// The polygon `p → points → q`.
fn polygon(p: &Vector3<f64>, q: &Vector3<f64>, points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut polygon = Vec::with_capacity(points.len() + 2);
    polygon.push(*p);
    polygon.extend_from_slice(points);
    polygon.push(*q);
    polygon
}

/// The lengths of the pieces of the polygon `p → points → q`.
fn piece_lengths(p: &Vector3<f64>, q: &Vector3<f64>, points: &[Vector3<f64>]) -> Vec<f64> {
    lengths_of(&polygon(p, q, points))
}

fn lengths_of(polygon: &[Vector3<f64>]) -> Vec<f64> {
    polygon.windows(2).map(|w| (w[1] - w[0]).norm()).collect()
}

/// The piece lengths that put the mesh on the contact: each straight end as far as where its
/// line comes nearest to the tube (the tangent point, a smooth function of the geometry, so
/// that the string's length is one too), the rest evenly. `None` when the string touches
/// nothing.
fn contact_spacing(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    points: &[Vector3<f64>],
    torus: &Torus,
) -> Option<Vec<f64>> {
    let m = points.len();
    let total: f64 = piece_lengths(p, q, points).iter().sum();
    let touching = |x: &Vector3<f64>| torus.clearance(x) <= 1e-9 * torus.minor;
    let first = points.iter().position(touching)?;
    let last = points.iter().rposition(touching)?;
    // The straight end leaves `end` towards `through` (its last free point, or the first
    // mesh point when that touches already); its tangent point lies short of `contact`.
    let tangent = |end: &Vector3<f64>, through: &Vector3<f64>, contact: &Vector3<f64>| {
        let reach = 1.5 * (contact - end).norm();
        let direction = (through - end).try_normalize(1e-300)?;
        let (s, _) = torus.nearest_on_chord(end, &(end + direction * reach));
        Some(s * reach)
    };
    let head = tangent(p, &points[first.saturating_sub(1)], &points[first])?;
    let tail = tangent(q, &points[(last + 1).min(m - 1)], &points[last])?;
    if m == 1 {
        return Some(vec![total / 2.0; 2]);
    }
    let middle = (total - head - tail).max(1e-9 * total);
    let mut pieces = vec![middle / (m - 1) as f64; m + 1];
    pieces[0] = head.max(1e-12 * total);
    pieces[m] = tail.max(1e-12 * total);
    Some(pieces)
}

/// The points at the arc positions that `pieces` (lengths, summing to any total) give along
/// the polygon `p → points → q`, scaled to its length.
fn resample_at(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    points: &[Vector3<f64>],
    pieces: &[f64],
) -> Vec<Vector3<f64>> {
    let polygon = polygon(p, q, points);
    let lengths = lengths_of(&polygon);
    let total: f64 = lengths.iter().sum();
    let scale = total / pieces.iter().sum::<f64>().max(1e-300);
    let mut out = Vec::with_capacity(pieces.len().saturating_sub(1));
    let (mut piece, mut before, mut target) = (0, 0.0, 0.0);
    for length in &pieces[..pieces.len().saturating_sub(1)] {
        target += length * scale;
        while piece + 1 < lengths.len() && before + lengths[piece] < target {
            before += lengths[piece];
            piece += 1;
        }
        let s = if lengths[piece] > 0.0 {
            ((target - before) / lengths[piece]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(polygon[piece] + (polygon[piece + 1] - polygon[piece]) * s);
    }
    out
}

/// Minimises `Σ wₖ ℓₖ²` over the points outside the tube, `ℓₖ` the pieces of `p → points →
/// q` and `wₖ = 1/pieces[k]`, from `points`. By Cauchy–Schwarz, `(Σ ℓₖ)² ≤ Σ(1/wₖ) · Σ wₖ ℓₖ²`
/// with equality when `ℓₖ ∝ 1/wₖ`: the minimum is the shortest string, its points at the arc
/// positions `pieces` sets.
///
/// An active-set Newton method: the points on the tube move in its tangent planes, the others
/// freely; each iteration solves the chain's block-tridiagonal equations for the step
/// (exactly, so the sliding of the points along the string costs no more than any other
/// motion), puts the touching points back on the tube, adds the points that went inside, and
/// lets go of those the string pulls away from it (the multiplier of the contact negative).
/// The tube's curvature is left out of the step, so the iterations converge linearly, at a
/// rate of the mesh spacing over the tube's radius squared.
fn relax(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    mut points: Vec<Vector3<f64>>,
    torus: &Torus,
    pieces: &[f64],
) -> Vec<Vector3<f64>> {
    let m = points.len();
    if m == 0 || pieces.len() != m + 1 {
        return points;
    }
    let weights: Vec<f64> = pieces.iter().map(|l| 1.0 / l.max(1e-300)).collect();
    let scale = (q - p).norm() + torus.major + torus.minor;
    let mut touching: Vec<bool> = points
        .iter()
        .map(|x| torus.clearance(x) <= 1e-12 * scale)
        .collect();
    for _ in 0..500 {
        // The energy's gradient at each point (halved).
        let gradient: Vec<Vector3<f64>> = (0..m)
            .map(|i| {
                let before = if i == 0 { *p } else { points[i - 1] };
                let after = if i + 1 == m { *q } else { points[i + 1] };
                (points[i] - before) * weights[i] - (after - points[i]) * weights[i + 1]
            })
            .collect();
        let mut normals: Vec<Option<Vector3<f64>>> = (0..m)
            .map(|i| {
                touching[i]
                    .then(|| torus.centre_of(&points[i]).1.try_normalize(1e-300))
                    .flatten()
            })
            .collect();
        // Let go of the contacts that pull the string inwards: there `g = μ n` needs μ ≥ 0.
        let mut released = false;
        for i in 0..m {
            if let Some(n) = normals[i]
                && gradient[i].dot(&n) < -1e-12 * gradient[i].norm().max(1e-300)
            {
                touching[i] = false;
                normals[i] = None;
                released = true;
            }
        }
        let step = chain_step(&weights, &gradient, &normals);
        let largest = step.iter().fold(0.0_f64, |most, d| most.max(d.norm()));
        for i in 0..m {
            let moved = points[i] + step[i];
            let side = torus.centre_of(&points[i]).1;
            points[i] = if touching[i] {
                torus.onto(&moved, &side)
            } else {
                let placed = torus.outside(&moved, &side);
                if placed != moved {
                    touching[i] = true;
                }
                placed
            };
        }
        if largest <= 1e-13 * scale && !released {
            break;
        }
    }
    points
}

/// The Newton step of [`relax`]: `δ` solving `A δ = −g` for the chain's matrix `A` (block
/// tridiagonal, `(wᵢ + wᵢ₊₁) I` on the diagonal and `−wᵢ I` beside it), with the points that
/// have a normal `n` held to their tangent plane (`P A P δ + n nᵀ δ = −P g`, `P = I − n nᵀ`).
/// Block Thomas elimination.
fn chain_step(
    weights: &[f64],
    gradient: &[Vector3<f64>],
    normals: &[Option<Vector3<f64>>],
) -> Vec<Vector3<f64>> {
    use nalgebra::Matrix3;
    let m = gradient.len();
    let projector = |i: usize| match normals[i] {
        Some(n) => Matrix3::identity() - n * n.transpose(),
        None => Matrix3::identity(),
    };
    let projectors: Vec<Matrix3<f64>> = (0..m).map(projector).collect();
    // Forward sweep: C'ᵢ = (Dᵢ − Lᵢ C'ᵢ₋₁)⁻¹ Uᵢ and d'ᵢ = (Dᵢ − Lᵢ C'ᵢ₋₁)⁻¹ (rᵢ − Lᵢ d'ᵢ₋₁).
    let mut upper: Vec<Matrix3<f64>> = Vec::with_capacity(m);
    let mut rhs: Vec<Vector3<f64>> = Vec::with_capacity(m);
    for i in 0..m {
        let pi = &projectors[i];
        let mut diagonal = pi * (weights[i] + weights[i + 1]) * pi;
        if let Some(n) = normals[i] {
            diagonal += n * n.transpose();
        }
        let mut r = -(pi * gradient[i]);
        if i > 0 {
            let lower = pi * (-weights[i]) * projectors[i - 1];
            diagonal -= lower * upper[i - 1];
            r -= lower * rhs[i - 1];
        }
        let inverse = diagonal.try_inverse().unwrap_or_else(Matrix3::zeros);
        let next = if i + 1 < m {
            pi * (-weights[i + 1]) * projectors[i + 1]
        } else {
            Matrix3::zeros()
        };
        upper.push(inverse * next);
        rhs.push(inverse * r);
    }
    let mut step = vec![Vector3::zeros(); m];
    for i in (0..m).rev() {
        step[i] = if i + 1 < m {
            rhs[i] - upper[i] * step[i + 1]
        } else {
            rhs[i]
        };
    }
    step
}

#[cfg(test)]
mod tests {
    use super::*;

    const TORUS: Torus = Torus {
        major: 2.0,
        minor: 1.0,
    };

    /// A string over the top of the tube, in the plane y = 0 across the tube at x = 2: the
    /// tube's cross-section is a circle of radius 1 there, so the string is two tangents and
    /// an arc, as over a cylinder.
    #[test]
    fn string_over_the_tube_is_two_tangents_and_an_arc() {
        let p = Vector3::new(0.5, 0.0, 3.0);
        let q = Vector3::new(3.5, 0.0, -1.0);
        // Move the ends so that the problem is a circle in the xz-plane centred at (2, 0, 0):
        // p and q at distance d from the centre, the angle between them θ.
        let (cp, cq) = (
            p - Vector3::new(2.0, 0.0, 0.0),
            q - Vector3::new(2.0, 0.0, 0.0),
        );
        let (dp, dq): (f64, f64) = (cp.norm(), cq.norm());
        let theta = cp.angle(&cq);
        let arc = theta - (1.0 / dp).acos() - (1.0 / dq).acos();
        let expected = (dp * dp - 1.0).sqrt() + (dq * dq - 1.0).sqrt() + arc;
        let string = string_over_torus(&p, &q, &TORUS, None, None, 200).expect("wraps");
        // The polygon through 200 points cuts the arc's chords: relative error ~ (arc/m)²/24.
        assert!(
            (string.length - expected).abs() < 1e-4 * expected,
            "{} vs {expected}",
            string.length
        );
        assert!(string.points.iter().all(|x| TORUS.clearance(x) > -1e-9));
    }

    #[test]
    fn a_chord_through_the_hole_is_straight() {
        let p = Vector3::new(0.0, 0.0, 3.0);
        let q = Vector3::new(0.3, 0.2, -3.0);
        assert!(string_over_torus(&p, &q, &TORUS, None, None, 30).is_none());
    }

    /// Warm-started from its own result, the string stays where it is: the solution is a
    /// fixed point, as the next time step needs.
    #[test]
    fn the_solution_is_a_fixed_point() {
        let p = Vector3::new(-4.0, 0.5, 0.3);
        let q = Vector3::new(4.0, -0.5, 0.2);
        let first = string_over_torus(&p, &q, &TORUS, None, None, 30).expect("wraps");
        let again =
            string_over_torus(&p, &q, &TORUS, None, Some(&first.points), 30).expect("wraps");
        assert!(
            (first.length - again.length).abs() < 1e-9,
            "{} then {}",
            first.length,
            again.length
        );
        // Over the top of both tube sections (the chord passes above their centres).
        assert!(first.length > (q - p).norm());
        assert!(first.points.iter().all(|x| x.z > 0.0));
    }

    /// The length's derivative with respect to an end is the string's direction there
    /// (envelope theorem), which the dynamics uses as the gradient.
    #[test]
    fn the_end_directions_are_the_length_gradient() {
        let p = Vector3::new(0.5, 0.1, 3.0);
        let q = Vector3::new(3.5, -0.1, -1.0);
        let string = string_over_torus(&p, &q, &TORUS, None, None, 100).expect("wraps");
        let h = 1e-6;
        for axis in 0..3 {
            let mut shifted = p;
            shifted[axis] += h;
            let moved = string_over_torus(&shifted, &q, &TORUS, None, Some(&string.points), 100)
                .expect("wraps");
            let derivative = (moved.length - string.length) / h;
            assert!(
                (derivative + string.enter[axis]).abs() < 1e-4,
                "axis {axis}: {derivative} vs {}",
                -string.enter[axis]
            );
        }
    }
}
