//! A primal-dual interior point for the polynomial criterion on the reduced problem
//! (docs/mechanics.md §5): minimise `Σ aᵢᵖ + linear·Σ aᵢ` with `A a = b` and `0 ≤ aᵢ ≤ u`.
//!
//! The objective is separable, so each Newton step of the perturbed optimality conditions
//! reduces to one symmetric positive definite system `A D⁻¹ Aᵀ Δy = …` with as many rows as
//! reduced equations (a hundred for a full AMMR body) and a diagonal `D`. Unlike the dual
//! Newton method it needs no start near the optimum, and unlike the power cones it keeps
//! equilibrium to round-off at every full step, which the heavily loaded steps of the large
//! models (muscles at their bound, others switching on) need.

use nalgebra::{DMatrix, DVector};

/// The largest number of iterations; a solvable problem takes 10 to 25.
const MAX_ITERATIONS: usize = 200;
/// The share of the way to a bound a step may go.
const TO_BOUNDARY: f64 = 0.99;

/// The complementarity gap of the interior point's optimum.
const OPTIMUM_GAP: f64 = 1e-12;

/// The optimum's activities and the multipliers `y` of `A a = b` (the sign of the dual
/// Newton method's `μ`: `p aᵢᵖ⁻¹ + linear = −Aᵢᵀ y` for a free muscle), or `None` when the
/// iterations do not converge (an infeasible or badly conditioned problem).
pub(super) fn polynomial(
    a_mat: &DMatrix<f64>,
    b: &DVector<f64>,
    power: f64,
    linear: f64,
    upper: Option<f64>,
) -> Option<(DVector<f64>, DVector<f64>)> {
    InteriorPoint::new(a_mat, b, power, linear, upper).run()
}

/// The interior point's iterations on one problem.
///
/// Each iteration is Mehrotra's predictor–corrector: the affine step (no centring) says how
/// far the complementarity can fall, which sets the centring `σ = (gap_affine / gap)³`, and
/// the corrected step adds the affine step's second-order term; both solve with one
/// factorisation of `A D⁻¹ Aᵀ`, the iteration's cost (StandingModel: 151 rows, 1,247
/// activities). It takes two thirds of the iterations of a fixed centring (20 instead of 30
/// on StandingModel's step).
struct InteriorPoint<'p> {
    a_mat: &'p DMatrix<f64>,
    b: &'p DVector<f64>,
    power: f64,
    linear: f64,
    bounded: bool,
    point: Point,
    iterations: usize,
}

impl<'p> InteriorPoint<'p> {
    /// Starts the iterations of `min Σ aᵢᵖ + linear·Σ aᵢ` with `A a = b`, `0 ≤ aᵢ ≤ upper`.
    fn new(
        a_mat: &'p DMatrix<f64>,
        b: &'p DVector<f64>,
        power: f64,
        linear: f64,
        upper: Option<f64>,
    ) -> InteriorPoint<'p> {
        let (k, n) = a_mat.shape();
        let start = upper.map_or(1.0, |u| 0.5 * u);
        let point = Point {
            a: DVector::from_element(n, start),
            // The distances to the upper bound, a variable of their own: computed as
            // `u − a` they would round to zero for a saturated muscle.
            slack: DVector::from_element(n, upper.map_or(1.0, |u| u - start)),
            y: DVector::zeros(k),
            z_low: DVector::from_element(n, 1.0),
            z_up: DVector::from_element(n, if upper.is_some() { 1.0 } else { 0.0 }),
        };
        InteriorPoint {
            a_mat,
            b,
            power,
            linear,
            bounded: upper.is_some(),
            point,
            iterations: 0,
        }
    }

    /// Iterates until the mean complementarity is below [`OPTIMUM_GAP`] and the residuals at
    /// round-off: the activities and multipliers there, or `None` when the iterations fail or
    /// run out.
    fn run(&mut self) -> Option<(DVector<f64>, DVector<f64>)> {
        let (a_mat, b, power, linear) = (self.a_mat, self.b, self.power, self.linear);
        let bounded = self.bounded;
        let (k, n) = a_mat.shape();
        // The dual Newton method's certificate (1e-10 of the problem's scale): on the large
        // models round-off keeps the residuals about there however small the gap.
        let primal_tolerance = 1e-10 * b.amax().max(a_mat.amax());
        let pairs = if bounded { 2 * n } else { n } as f64;
        while self.iterations < MAX_ITERATIONS {
            let point = &self.point;
            let Point {
                a,
                slack,
                y,
                z_low,
                z_up,
            } = point;
            let gradient = a.map(|x| power * x.powf(power - 1.0) + linear);
            let dual_residual = &gradient + a_mat.tr_mul(y) - z_low + z_up;
            let primal_residual = a_mat * a - b;
            let gap = point.complementarity(bounded) / pairs;
            let dual_tolerance = 1e-8 * gradient.amax().max(1.0);
            if gap < OPTIMUM_GAP
                && primal_residual.amax() <= primal_tolerance
                && dual_residual.amax() <= dual_tolerance
            {
                // Multipliers so large that the round-off of `Aᵀ y` passes the dual tolerance
                // certify nothing: nearly dependent equations (BenchPress's step 65,
                // multipliers of 4e12) held to round-off at the cost of the optimum (a largest
                // activity 3e-4 above it). The conic solver, which holds them to its own
                // tolerance, decides.
                let round_off = f64::EPSILON * (k as f64) * a_mat.amax() * point.y.amax();
                return (round_off <= dual_tolerance).then(|| (point.a.clone(), point.y.clone()));
            }
            let diagonal = DVector::from_fn(n, |i, _| {
                let curvature = power * (power - 1.0) * a[i].powf(power - 2.0);
                let d = curvature + z_low[i] / a[i];
                if bounded { d + z_up[i] / slack[i] } else { d }
            });
            if diagonal.iter().any(|d| !d.is_finite() || *d <= 0.0) {
                return None;
            }
            let inverse = diagonal.map(|d| 1.0 / d);
            let factor = SchurFactor::new(weighted_gram(a_mat, &inverse))?;
            let system = Newton {
                a_mat,
                inverse: &inverse,
                dual_residual: &dual_residual,
                primal_residual: &primal_residual,
                factor: &factor,
                bounded,
            };
            // The predictor: no centring, no correction.
            let zero = DVector::zeros(n);
            let affine = system.direction(point, 0.0, (&zero, &zero))?;
            let affine_step = point.step_to_boundary(&affine, bounded);
            let affine_gap = point
                .moved(&affine, affine_step, bounded)
                .complementarity(bounded)
                / pairs;
            let sigma = (affine_gap / gap).clamp(0.0, 1.0).powi(3);
            // The corrector: centring, and the affine step's second-order terms.
            let correction_low = affine.a.component_mul(&affine.z_low);
            let correction_up = -affine.a.component_mul(&affine.z_up);
            let direction =
                system.direction(point, sigma * gap, (&correction_low, &correction_up))?;
            let step = point.step_to_boundary(&direction, bounded);
            if !(step.is_finite() && step > 0.0) || direction.a.iter().any(|x| !x.is_finite()) {
                return None;
            }
            self.point = point.moved(&direction, step, bounded);
            self.iterations += 1;
        }
        None
    }
}

/// An iterate of the interior point: the activities, their distances to the upper bound, the
/// multipliers of the equations and of the two bounds.
#[derive(Clone)]
struct Point {
    a: DVector<f64>,
    slack: DVector<f64>,
    y: DVector<f64>,
    z_low: DVector<f64>,
    z_up: DVector<f64>,
}

impl Point {
    /// `Σ aᵢ z_lowᵢ (+ Σ slackᵢ z_upᵢ)`.
    fn complementarity(&self, bounded: bool) -> f64 {
        let low = self.a.dot(&self.z_low);
        if bounded {
            low + self.slack.dot(&self.z_up)
        } else {
            low
        }
    }

    /// The longest step along `d`, at most 1, that keeps [`TO_BOUNDARY`] of the way to every
    /// bound of the primal and dual variables.
    fn step_to_boundary(&self, d: &Point, bounded: bool) -> f64 {
        let mut step: f64 = 1.0;
        let mut limit = |value: &DVector<f64>, change: &DVector<f64>| {
            for (x, dx) in value.iter().zip(change.iter()) {
                if *dx < 0.0 {
                    step = step.min(TO_BOUNDARY * -x / dx);
                }
            }
        };
        limit(&self.a, &d.a);
        limit(&self.z_low, &d.z_low);
        if bounded {
            limit(&self.slack, &d.slack);
            limit(&self.z_up, &d.z_up);
        }
        step
    }

    /// `self + step · d`.
    fn moved(&self, d: &Point, step: f64, bounded: bool) -> Point {
        let mut next = self.clone();
        next.a += &d.a * step;
        next.y += &d.y * step;
        next.z_low += &d.z_low * step;
        if bounded {
            next.slack += &d.slack * step;
            next.z_up += &d.z_up * step;
        }
        next
    }
}

/// The Cholesky factor of the Schur complement, or its LU where round-off leaves it
/// indefinite.
enum SchurFactor {
    Cholesky(nalgebra::Cholesky<f64, nalgebra::Dyn>),
    Lu(nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>),
}

impl SchurFactor {
    fn new(schur: DMatrix<f64>) -> Option<SchurFactor> {
        match schur.clone().cholesky() {
            Some(cholesky) => Some(SchurFactor::Cholesky(cholesky)),
            None => {
                let lu = schur.lu();
                lu.is_invertible().then_some(SchurFactor::Lu(lu))
            }
        }
    }

    fn solve(&self, rhs: &DVector<f64>) -> Option<DVector<f64>> {
        match self {
            SchurFactor::Cholesky(cholesky) => Some(cholesky.solve(rhs)),
            SchurFactor::Lu(lu) => lu.solve(rhs),
        }
    }
}

/// The linearised optimality conditions at one iterate, factored.
struct Newton<'s> {
    a_mat: &'s DMatrix<f64>,
    inverse: &'s DVector<f64>,
    dual_residual: &'s DVector<f64>,
    primal_residual: &'s DVector<f64>,
    factor: &'s SchurFactor,
    bounded: bool,
}

impl Newton<'_> {
    /// The step that aims the complementarity products at `target`, less the second-order
    /// `corrections` (of the lower and the upper bound's pairs).
    fn direction(
        &self,
        p: &Point,
        target: f64,
        corrections: (&DVector<f64>, &DVector<f64>),
    ) -> Option<Point> {
        let n = p.a.len();
        let c_low = DVector::from_fn(n, |i, _| target - p.a[i] * p.z_low[i] - corrections.0[i]);
        let c_up = DVector::from_fn(n, |i, _| {
            if self.bounded {
                target - p.slack[i] * p.z_up[i] - corrections.1[i]
            } else {
                0.0
            }
        });
        let right = DVector::from_fn(n, |i, _| {
            let r = -self.dual_residual[i] + c_low[i] / p.a[i];
            if self.bounded {
                r - c_up[i] / p.slack[i]
            } else {
                r
            }
        });
        let scaled_right = right.component_mul(self.inverse);
        let rhs = self.a_mat * &scaled_right + self.primal_residual;
        let dy = self.factor.solve(&rhs)?;
        let da = (&right - self.a_mat.tr_mul(&dy)).component_mul(self.inverse);
        let dz_low = DVector::from_fn(n, |i, _| (c_low[i] - p.z_low[i] * da[i]) / p.a[i]);
        let dz_up = if self.bounded {
            DVector::from_fn(n, |i, _| (c_up[i] + p.z_up[i] * da[i]) / p.slack[i])
        } else {
            DVector::zeros(n)
        };
        Some(Point {
            slack: -&da,
            a: da,
            y: dy,
            z_low: dz_low,
            z_up: dz_up,
        })
    }
}

/// Rows per block of [`weighted_gram`]'s products.
const GRAM_BLOCK: usize = 48;

/// `A diag(w) Aᵀ` for `w ≥ 0`, over the columns of positive weight only (the dual Newton
/// method's weights vanish for the muscles at a bound: half of StandingModel's), by blocks
/// of rows: the blocks on and below the diagonal only (the product is symmetric), each a
/// matrix product.
pub(super) fn weighted_gram(a_mat: &DMatrix<f64>, w: &DVector<f64>) -> DMatrix<f64> {
    let k = a_mat.nrows();
    let columns: Vec<usize> = (0..w.len()).filter(|&j| w[j] > 0.0).collect();
    let selected = a_mat.select_columns(&columns);
    let scaled = DMatrix::from_fn(columns.len(), k, |j, i| selected[(i, j)] * w[columns[j]]);
    let mut gram = DMatrix::zeros(k, k);
    for i0 in (0..k).step_by(GRAM_BLOCK) {
        let hi = GRAM_BLOCK.min(k - i0);
        let rows = selected.rows(i0, hi);
        for j0 in (0..=i0).step_by(GRAM_BLOCK) {
            let hj = GRAM_BLOCK.min(k - j0);
            let block = rows * scaled.columns(j0, hj);
            gram.view_mut((i0, j0), (hi, hj)).copy_from(&block);
            if j0 != i0 {
                gram.view_mut((j0, i0), (hj, hi))
                    .copy_from(&block.transpose());
            }
        }
    }
    gram
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two muscles on one equation, strengths 2 and 1: `a₁/a₂ = √2` from `3aᵢ² = μ·Nᵢ`.
    #[test]
    fn meets_the_optimality_condition() {
        let a_mat = DMatrix::from_row_slice(1, 2, &[2.0, 1.0]);
        let b = DVector::from_vec(vec![1.0]);
        let (a, y) = polynomial(&a_mat, &b, 3.0, 0.0, Some(1.0)).expect("solved");
        let a2 = 1.0 / (2.0 * 2.0_f64.sqrt() + 1.0);
        assert!((a[0] - 2.0_f64.sqrt() * a2).abs() < 1e-9, "{a}");
        assert!((a[1] - a2).abs() < 1e-9, "{a}");
        // The multiplier makes the free muscles stationary: 3aᵢ² = −Aᵢ y.
        assert!((3.0 * a[1] * a[1] + y[0]).abs() < 1e-8, "{y}");
    }

    /// A load the two strong muscles carry only at their bound, the weak one taking the rest.
    #[test]
    fn saturates_at_the_bound() {
        let a_mat = DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 0.1]);
        let b = DVector::from_vec(vec![2.05]);
        let (a, _) = polynomial(&a_mat, &b, 3.0, 0.0, Some(1.0)).expect("solved");
        assert!((a_mat.clone() * &a - &b).amax() < 1e-10);
        assert!(a[0] > 0.999 && a[1] > 0.999, "{a}");
        assert!((a[2] - 0.5).abs() < 1e-4, "{a}");
    }

    /// Beyond the bounds there is no solution.
    #[test]
    fn an_overload_does_not_converge() {
        let a_mat = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let b = DVector::from_vec(vec![3.0]);
        assert!(polynomial(&a_mat, &b, 3.0, 0.0, Some(1.0)).is_none());
        let (a, _) = polynomial(&a_mat, &b, 3.0, 0.0, None).expect("unbounded");
        assert!(
            (a[0] - 1.5).abs() < 1e-8 && (a[1] - 1.5).abs() < 1e-8,
            "{a}"
        );
    }
}
