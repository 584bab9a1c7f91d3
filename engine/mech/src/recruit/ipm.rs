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

/// The largest number of iterations; a solvable problem takes 20 to 40.
const MAX_ITERATIONS: usize = 200;
/// The share of the way to a bound a step may go.
const TO_BOUNDARY: f64 = 0.99;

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
    let (k, n) = a_mat.shape();
    let start = upper.map_or(1.0, |u| 0.5 * u);
    let mut a = DVector::from_element(n, start);
    // The distances to the upper bound, a variable of their own: computed as `u − a` they
    // would round to zero for a saturated muscle.
    let mut slack = DVector::from_element(n, upper.map_or(1.0, |u| u - start));
    let mut y = DVector::zeros(k);
    let mut z_low = DVector::from_element(n, 1.0);
    let mut z_up = DVector::from_element(n, if upper.is_some() { 1.0 } else { 0.0 });
    // The dual Newton method's certificate (1e-10 of the problem's scale): on the large
    // models round-off keeps the residuals about there however small the gap.
    let primal_tolerance = 1e-10 * b.amax().max(a_mat.amax());
    let pairs = if upper.is_some() { 2 * n } else { n } as f64;
    for iteration in 0..MAX_ITERATIONS {
        let low = a.clone();
        let up = slack.clone();
        let gradient = a.map(|x| power * x.powf(power - 1.0) + linear);
        let dual_residual = &gradient + a_mat.tr_mul(&y) - &z_low + &z_up;
        let primal_residual = a_mat * &a - b;
        let mut gap = low.dot(&z_low);
        if upper.is_some() {
            gap += up.dot(&z_up);
        }
        gap /= pairs;
        if gap < 1e-12
            && primal_residual.amax() <= primal_tolerance
            && dual_residual.amax() <= 1e-8 * gradient.amax().max(1.0)
        {
            return Some((a, y));
        }
        let target = if iteration == 0 { 0.5 } else { 0.1 } * gap;
        let mut diagonal = DVector::zeros(n);
        let mut right = DVector::zeros(n);
        for i in 0..n {
            let curvature = power * (power - 1.0) * low[i].powf(power - 2.0);
            let mut d = curvature + z_low[i] / low[i];
            let mut r = -dual_residual[i] + target / low[i] - z_low[i];
            if upper.is_some() {
                d += z_up[i] / up[i];
                r -= target / up[i] - z_up[i];
            }
            diagonal[i] = d;
            right[i] = r;
        }
        if diagonal.iter().any(|d| !d.is_finite() || *d <= 0.0) {
            return None;
        }
        let inverse = diagonal.map(|d| 1.0 / d);
        let mut scaled = a_mat.clone();
        for (j, &w) in inverse.iter().enumerate() {
            scaled.column_mut(j).scale_mut(w);
        }
        let schur = &scaled * a_mat.transpose();
        let rhs = &scaled * &right + &primal_residual;
        let dy = match schur.clone().cholesky() {
            Some(cholesky) => cholesky.solve(&rhs),
            None => schur.lu().solve(&rhs)?,
        };
        let da = (&right - a_mat.tr_mul(&dy)).component_mul(&inverse);
        let dz_low = DVector::from_fn(n, |i, _| {
            (target - low[i] * z_low[i] - z_low[i] * da[i]) / low[i]
        });
        let dz_up = match upper {
            Some(_) => DVector::from_fn(n, |i, _| {
                (target - up[i] * z_up[i] + z_up[i] * da[i]) / up[i]
            }),
            None => DVector::zeros(n),
        };
        let mut step: f64 = 1.0;
        let mut limit = |value: &DVector<f64>, change: &DVector<f64>, sign: f64| {
            for (x, dx) in value.iter().zip(change.iter()) {
                let dx = sign * dx;
                if dx < 0.0 {
                    step = step.min(TO_BOUNDARY * -x / dx);
                }
            }
        };
        limit(&low, &da, 1.0);
        limit(&z_low, &dz_low, 1.0);
        if upper.is_some() {
            limit(&up, &da, -1.0);
            limit(&z_up, &dz_up, 1.0);
        }
        if !(step.is_finite() && step > 0.0) || da.iter().any(|x| !x.is_finite()) {
            return None;
        }
        a += &da * step;
        if upper.is_some() {
            slack -= &da * step;
        }
        y += &dy * step;
        z_low += &dz_low * step;
        if upper.is_some() {
            z_up += &dz_up * step;
        }
    }
    None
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
