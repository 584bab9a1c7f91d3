//! Interpolated functions of time (`AnyKinEqInterPolDriver`, `AnyFunInterpol`): data `Data`
//! (one row per component) at the times `T`, as `PiecewiseLinear` or `Bspline` of order
//! `BsplineOrder`, with first and second time derivatives.
//!
//! The B-spline follows docs/mechanics.md §1.5 (established against a recorded AnyBody run): the points
//! `(T_i, Data_i)` are the control points of a parametric curve of degree `p = order − 1` with
//! the clamped uniform knot vector `[0]·(p+1), 1/(n−p), …, (n−p−1)/(n−p), [1]·(p+1)` in an
//! internal parameter `u ∈ [0, 1]`; at time `t` the curve's `x(u) = t` is solved for `u`, the
//! value is `y(u)`, the velocity `y′/x′` and the acceleration `(y″x′ − y′x″)/x′³`. It passes
//! through the first and last points only. Choice (**U** in docs/mechanics.md): with fewer points
//! than the order, the degree drops to the number of points less one.
//!
//! Outside `[T_0, T_last]` there is no value: AnyBody's "Time, 't', has an invalid value for
//! this interpolation".
//!
//! Pure numbers: no model, no IO.

/// The interpolation scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Straight lines between the points.
    PiecewiseLinear,
    /// A B-spline of this order (degree + 1).
    Bspline(usize),
}

/// Data interpolated in time.
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolation {
    scheme: Scheme,
    times: Vec<f64>,
    rows: Vec<Vec<f64>>,
    /// The B-spline's degree and knots (empty for piecewise linear).
    degree: usize,
    knots: Vec<f64>,
}

/// AnyBody's text for a time outside the data.
pub const INVALID_TIME: &str = "Time, 't', has an invalid value for this interpolation";

impl Interpolation {
    /// Checks and prepares the data: `times` strictly increasing, every row as long as
    /// `times`.
    pub fn new(scheme: Scheme, times: Vec<f64>, rows: Vec<Vec<f64>>) -> Result<Self, String> {
        if times.is_empty() {
            return Err("T is empty".to_owned());
        }
        if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(format!(
                "T must increase strictly: T[{}] = {} follows T[{k}] = {}",
                k + 1,
                times[k + 1],
                times[k]
            ));
        }
        if times.iter().any(|t| !t.is_finite()) {
            return Err("T holds a value that is not finite".to_owned());
        }
        if rows.is_empty() {
            return Err("Data is empty".to_owned());
        }
        if let Some(r) = rows.iter().position(|row| row.len() != times.len()) {
            return Err(format!(
                "Data row {r} has {} values for {} times in T",
                rows[r].len(),
                times.len()
            ));
        }
        let n = times.len();
        let (degree, knots) = match scheme {
            Scheme::PiecewiseLinear => (0, Vec::new()),
            Scheme::Bspline(order) => {
                if order < 2 {
                    return Err(format!("BsplineOrder must be at least 2, not {order}"));
                }
                let p = (order - 1).min(n - 1);
                let mut knots = vec![0.0; p + 1];
                for j in 1..n - p {
                    knots.push(j as f64 / (n - p) as f64);
                }
                knots.extend(std::iter::repeat_n(1.0, p + 1));
                (p, knots)
            }
        };
        Ok(Interpolation {
            scheme,
            times,
            rows,
            degree,
            knots,
        })
    }

    /// The number of components (rows of `Data`).
    pub fn dimension(&self) -> usize {
        self.rows.len()
    }

    /// Value, velocity and acceleration of every component at `t`.
    pub fn at(&self, t: f64) -> Result<Vec<(f64, f64, f64)>, String> {
        let (first, last) = (self.times[0], self.times[self.times.len() - 1]);
        // Round-off of the study's time points is not a reason to fail.
        let slack = 1e-12 * (last - first).abs().max(1.0);
        if !(t >= first - slack && t <= last + slack) {
            return Err(format!(
                "{INVALID_TIME} (t = {t}, T from {first} to {last})"
            ));
        }
        let t = t.clamp(first, last);
        if self.times.len() == 1 {
            return Ok(self.rows.iter().map(|row| (row[0], 0.0, 0.0)).collect());
        }
        match self.scheme {
            Scheme::PiecewiseLinear => Ok(self.linear(t)),
            Scheme::Bspline(_) => Ok(self.spline(t)),
        }
    }

    fn linear(&self, t: f64) -> Vec<(f64, f64, f64)> {
        // The segment [T_k, T_k+1] holding t; at an inner point, the one that starts there.
        let k = match self.times.iter().rposition(|&x| x <= t) {
            Some(k) => k.min(self.times.len() - 2),
            None => 0,
        };
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let w = (t - t0) / (t1 - t0);
        self.rows
            .iter()
            .map(|row| {
                let slope = (row[k + 1] - row[k]) / (t1 - t0);
                (row[k] + w * (row[k + 1] - row[k]), slope, 0.0)
            })
            .collect()
    }

    /// The basis functions of the control points `span − p ..= span` at `u` and their first
    /// two derivatives (The NURBS Book, algorithm A2.3).
    fn basis(&self, u: f64) -> (usize, [Vec<f64>; 3]) {
        let p = self.degree;
        let n = self.times.len();
        let knots = &self.knots;
        let span = if u >= knots[n] {
            n - 1
        } else {
            let (mut low, mut high) = (p, n);
            let mut mid = (low + high) / 2;
            while u < knots[mid] || u >= knots[mid + 1] {
                if u < knots[mid] {
                    high = mid;
                } else {
                    low = mid;
                }
                mid = (low + high) / 2;
            }
            mid
        };
        let mut ndu = vec![vec![0.0; p + 1]; p + 1];
        let mut left = vec![0.0; p + 1];
        let mut right = vec![0.0; p + 1];
        ndu[0][0] = 1.0;
        for j in 1..=p {
            left[j] = u - knots[span + 1 - j];
            right[j] = knots[span + j] - u;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        let mut ders = [vec![0.0; p + 1], vec![0.0; p + 1], vec![0.0; p + 1]];
        for j in 0..=p {
            ders[0][j] = ndu[j][p];
        }
        let orders = 2.min(p);
        let mut a = [vec![0.0; p + 1], vec![0.0; p + 1]];
        for r in 0..=p {
            let (mut s1, mut s2) = (0, 1);
            a[0][0] = 1.0;
            for k in 1..=orders {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if rk >= 0 {
                    let rk = rk as usize;
                    a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                    d = a[s2][0] * ndu[rk][pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if r as isize - 1 <= pk as isize {
                    k - 1
                } else {
                    p - r
                };
                for j in j1..=j2 {
                    let index = (rk + j as isize) as usize;
                    a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][index];
                    d += a[s2][j] * ndu[index][pk];
                }
                if r <= pk {
                    a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                    d += a[s2][k] * ndu[r][pk];
                }
                ders[k][r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let mut factor = p as f64;
        for (k, row) in ders.iter_mut().enumerate().take(orders + 1).skip(1) {
            for value in row.iter_mut() {
                *value *= factor;
            }
            factor *= (p - k) as f64;
        }
        (span, ders)
    }

    /// `Σ N_i^(k)(u) · points_i` for k = 0, 1, 2.
    fn curve(&self, span: usize, ders: &[Vec<f64>; 3], points: &[f64]) -> [f64; 3] {
        let p = self.degree;
        let mut out = [0.0; 3];
        for (k, slot) in out.iter_mut().enumerate() {
            *slot = (0..=p).map(|j| ders[k][j] * points[span - p + j]).sum();
        }
        out
    }

    fn spline(&self, t: f64) -> Vec<(f64, f64, f64)> {
        // x(u) increases (its control points do): Newton's method inside a shrinking bracket.
        let (first, last) = (self.times[0], self.times[self.times.len() - 1]);
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut u = ((t - first) / (last - first)).clamp(0.0, 1.0);
        let tolerance = 1e-15 * (last - first).abs().max(first.abs()).max(1.0);
        for _ in 0..100 {
            let (span, ders) = self.basis(u);
            let [x, dx, _] = self.curve(span, &ders, &self.times);
            let error = x - t;
            if error.abs() <= tolerance {
                break;
            }
            if error > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let newton = u - error / dx;
            u = if dx > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo < 1e-16 {
                break;
            }
        }
        let (span, ders) = self.basis(u);
        let [_, dx, ddx] = self.curve(span, &ders, &self.times);
        self.rows
            .iter()
            .map(|row| {
                let [y, dy, ddy] = self.curve(span, &ders, row);
                (y, dy / dx, (ddy * dx - dy * ddx) / (dx * dx * dx))
            })
            .collect()
    }
}

/// The Fourier series of `AnyKinEqFourierDriver` (docs/mechanics.md §1.5), harmonics `i = 0, 1, …`
/// with `ω = 2π·Freq`, one row of `A` and `B` per component.
#[derive(Debug, Clone, PartialEq)]
pub struct Fourier {
    /// `CosSin`, `Cos` or `Sin`.
    pub kind: FourierKind,
    /// `2π·Freq`.
    pub omega: f64,
    /// `A`, one row per component.
    pub a: Vec<Vec<f64>>,
    /// `B`, one row per component.
    pub b: Vec<Vec<f64>>,
}

/// The form of a Fourier series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FourierKind {
    /// `Σ Aᵢ cos(iωt) + Bᵢ sin(iωt)`.
    CosSin,
    /// `Σ Aᵢ cos(iωt + Bᵢ)`.
    Cos,
    /// `Σ Aᵢ sin(iωt + Bᵢ)`.
    Sin,
}

impl Fourier {
    /// Value, velocity and acceleration of component `row` at `t`.
    pub fn at(&self, row: usize, t: f64) -> (f64, f64, f64) {
        let (Some(a), Some(b)) = (self.a.get(row), self.b.get(row)) else {
            return (0.0, 0.0, 0.0);
        };
        let (mut p, mut v, mut acc) = (0.0, 0.0, 0.0);
        for (i, (&ai, &bi)) in a.iter().zip(b).enumerate() {
            let w = i as f64 * self.omega;
            match self.kind {
                FourierKind::CosSin => {
                    let (s, c) = (w * t).sin_cos();
                    p += ai * c + bi * s;
                    v += w * (-ai * s + bi * c);
                    acc += -w * w * (ai * c + bi * s);
                }
                FourierKind::Cos | FourierKind::Sin => {
                    let (s, c) = (w * t + bi).sin_cos();
                    let (f, df) = if self.kind == FourierKind::Cos {
                        (c, -s)
                    } else {
                        (s, c)
                    };
                    p += ai * f;
                    v += ai * w * df;
                    acc += -ai * w * w * f;
                }
            }
        }
        (p, v, acc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four points and order 4: one cubic Bézier segment in both x and y, so the closed form
    /// is the Bernstein polynomials.
    #[test]
    fn four_points_of_order_four_make_a_bezier_curve() {
        let times = vec![0.0, 0.25, 0.5, 1.01];
        let data = vec![0.0, 0.0, 3.0, 6.5];
        let spline =
            Interpolation::new(Scheme::Bspline(4), times.clone(), vec![data.clone()]).expect("ok");
        let bezier = |c: &[f64], u: f64| {
            let w = 1.0 - u;
            (
                w * w * w * c[0]
                    + 3.0 * u * w * w * c[1]
                    + 3.0 * u * u * w * c[2]
                    + u * u * u * c[3],
                3.0 * (w * w * (c[1] - c[0]) + 2.0 * u * w * (c[2] - c[1]) + u * u * (c[3] - c[2])),
                6.0 * (w * (c[2] - 2.0 * c[1] + c[0]) + u * (c[3] - 2.0 * c[2] + c[1])),
            )
        };
        for u in [0.0, 0.1, 0.37, 0.8, 1.0] {
            let (x, dx, ddx) = bezier(&times, u);
            let (y, dy, ddy) = bezier(&data, u);
            let [(value, velocity, acceleration)] = spline.at(x).expect("in range")[..] else {
                panic!("one component");
            };
            assert!((value - y).abs() < 1e-12, "value at u = {u}");
            assert!((velocity - dy / dx).abs() < 1e-10, "velocity at u = {u}");
            let expected = (ddy * dx - dy * ddx) / (dx * dx * dx);
            assert!(
                (acceleration - expected).abs() < 1e-8,
                "acceleration at u = {u}"
            );
        }
    }

    /// Repeating the first value gives a zero start velocity; the curve misses inner points.
    #[test]
    fn the_spline_starts_along_the_first_leg_and_misses_inner_points() {
        let times: Vec<f64> = (0..7).map(|i| f64::from(i) / 6.0).collect();
        let data = vec![90.1, 90.0, 30.0, 0.0, 30.0, 90.0, 90.1];
        let spline = Interpolation::new(Scheme::Bspline(5), times, vec![data]).expect("ok");
        let start = spline.at(0.0).expect("in range")[0];
        assert!((start.0 - 90.1).abs() < 1e-12);
        assert!((start.1 - (90.0 - 90.1) * 6.0).abs() < 1e-9);
        // docs/mechanics.md §1.5: 16.875° at the middle, where the data say 0°.
        let middle = spline.at(0.5).expect("in range")[0];
        assert!((middle.0 - 16.875).abs() < 1e-9, "{}", middle.0);
    }

    #[test]
    fn piecewise_linear_and_the_range() {
        let spline = Interpolation::new(
            Scheme::PiecewiseLinear,
            vec![0.0, 0.2, 0.4],
            vec![vec![0.0, 100.0, 50.0]],
        )
        .expect("ok");
        assert_eq!(spline.at(0.1).expect("in")[0], (50.0, 500.0, 0.0));
        assert_eq!(spline.at(0.3).expect("in")[0], (75.0, -250.0, 0.0));
        let error = spline.at(0.5).expect_err("outside");
        assert!(error.starts_with(INVALID_TIME), "{error}");
        assert!(
            Interpolation::new(
                Scheme::PiecewiseLinear,
                vec![0.0, 0.0],
                vec![vec![1.0, 2.0]]
            )
            .is_err()
        );
    }

    #[test]
    fn fourier_forms_and_their_derivatives() {
        let series = |kind| Fourier {
            kind,
            omega: std::f64::consts::TAU,
            a: vec![vec![0.5, 1.0, 0.2]],
            b: vec![vec![0.0, -0.3, 0.7]],
        };
        for kind in [FourierKind::CosSin, FourierKind::Cos, FourierKind::Sin] {
            let f = series(kind);
            let h = 1e-4;
            let t = 0.37;
            let (p, v, a) = f.at(0, t);
            let (pp, _, _) = f.at(0, t + h);
            let (pm, _, _) = f.at(0, t - h);
            assert!((v - (pp - pm) / (2.0 * h)).abs() < 1e-6, "{kind:?}");
            assert!((a - (pp - 2.0 * p + pm) / (h * h)).abs() < 1e-3, "{kind:?}");
        }
        // CosSin at t = 0 is Σ Aᵢ.
        assert!((series(FourierKind::CosSin).at(0, 0.0).0 - 1.7).abs() < 1e-15);
    }
}
