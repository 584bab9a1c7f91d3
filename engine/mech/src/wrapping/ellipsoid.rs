//! A string over an ellipsoid (a sphere too): the shortest string of points on the surface.

use nalgebra::Vector3;

use super::{Wrap, over_curved};
use crate::diff::Vec3;
use crate::state::State;
use crate::system::{MechSystem, WrapSurface};
use crate::torus::WrappedString;

/// The string over an ellipsoid (a sphere too): a straight line when it clears the surface;
/// otherwise, as AnyBody's `SPLine.StringMesh`, `surface.mesh` points on the surface between
/// two straight ends, placed by minimising the string's length (a convex surface is touched
/// along one arc, so the points lie on it). The search starts from the last step's string,
/// which keeps the side it wraps on (at the first step: the hint's side, or the side the
/// straight line passes the centre on).
pub(super) fn over_ellipsoid(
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
