//! The optimiser of `AnyOptStudy`: minimise `g₀(x)` subject to `gᵢ(x) ≤ 0` and bounds
//! `L ≤ x ≤ U`, where every function value costs one analysis of the model.
//!
//! AnyBody's own algorithm is "a special version of a feasible directions algorithm" with a
//! search direction and a line search (AnyBody/tutorials:Parameter_studies_and_optimization/
//! lesson2.md); its details are not published (**U**). This is the textbook method of the same
//! family (Nocedal & Wright, *Numerical Optimization*, ch. 18), **I**:
//! * the variables scaled to `[0, 1]` by their bounds, so one step size fits all;
//! * gradients by central differences (two analyses per variable);
//! * each direction from a quadratic programme (clarabel) with the constraints linearised, a
//!   trust region, and an elastic slack so that it always has a solution;
//! * a backtracking line search on the ℓ₁ merit function `g₀ + ρ Σ max(0, gᵢ)`;
//! * a damped BFGS approximation of the Lagrangian's Hessian (Powell's damping).
//!
//! It stops when the objective and the design both change little (the lesson: "the convergence
//! criterion requires both objective and design changes to be small"), when the direction is
//! zero, or after the iteration limit.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

/// Finite-difference step, in the scaled variables (a ten-thousandth of each range).
const GRADIENT_STEP: f64 = 1e-4;
/// Design change below which the design has converged (scaled).
const DESIGN_TOLERANCE: f64 = 1e-4;
/// Relative objective change below which the objective has converged.
const OBJECTIVE_TOLERANCE: f64 = 1e-6;
/// Constraint value accepted as satisfied.
pub(crate) const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// The functions of the problem at a design: `[g₀, g₁, ...]`, or why they cannot be had.
pub(crate) type Functions<'f, E> = dyn FnMut(&[f64]) -> Result<Vec<f64>, E> + 'f;

/// How an optimisation ended.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Outcome {
    /// The best design found (scaled to `[0, 1]`).
    pub u: Vec<f64>,
    /// `g₀, g₁, ...` at `u`.
    pub values: Vec<f64>,
    /// Iterations done.
    pub iterations: usize,
    /// Whether the convergence criterion was met (otherwise the iteration limit was reached).
    pub converged: bool,
}

/// Minimises `f(u)[0]` subject to `f(u)[i] ≤ 0` (`i ≥ 1`) over `u ∈ [0, 1]ⁿ`, from `u0`.
/// `accepted` is told every design the iterations move to (the start first). The first
/// failed evaluation of `f` ends it with that failure.
pub(crate) fn minimize<E>(
    u0: &[f64],
    max_iterations: usize,
    f: &mut Functions<'_, E>,
    accepted: &mut dyn FnMut(&[f64], &[f64]),
) -> Result<Outcome, E> {
    let n = u0.len();
    let mut u: Vec<f64> = u0.iter().map(|x| x.clamp(0.0, 1.0)).collect();
    let mut values = f(&u)?;
    accepted(&u, &values);
    let m = values.len() - 1;
    let mut jacobian = gradients(&u, &values, f)?;
    let mut hessian = DMatrix::<f64>::identity(n, n);
    let mut penalty: f64 = 1.0;
    let mut radius: f64 = 0.5;
    let mut iterations = 0;
    let mut converged = false;
    let mut small_before = false;
    while iterations < max_iterations {
        iterations += 1;
        let Some((step, multipliers)) = direction(&u, &values, &jacobian, &hessian, radius) else {
            break;
        };
        if step.amax() < DESIGN_TOLERANCE * 0.1 {
            converged = true;
            break;
        }
        penalty = multipliers
            .iter()
            .fold(penalty, |rho, &lambda| rho.max(2.0 * lambda));
        let merit = |v: &[f64]| v[0] + penalty * v[1..].iter().map(|g| g.max(0.0)).sum::<f64>();
        let gradient = jacobian.row(0).transpose();
        let linear_violation: f64 = (1..=m)
            .map(|i| (values[i] + jacobian.row(i).dot(&step.transpose())).max(0.0))
            .sum();
        let predicted = gradient.dot(&step)
            + penalty * (linear_violation - values[1..].iter().map(|g| g.max(0.0)).sum::<f64>());
        let current = merit(&values);
        let mut alpha = 1.0;
        let mut next = None;
        for _ in 0..8 {
            let trial: Vec<f64> = u
                .iter()
                .zip(step.iter())
                .map(|(x, d)| (x + alpha * d).clamp(0.0, 1.0))
                .collect();
            let trial_values = f(&trial)?;
            let wanted = current + 1e-4 * alpha * predicted.min(0.0);
            if merit(&trial_values) <= wanted.min(current - 1e-12 * current.abs()) {
                next = Some((trial, trial_values));
                break;
            }
            alpha *= 0.5;
        }
        let Some((next_u, next_values)) = next else {
            // No decrease along this direction: look closer.
            radius *= 0.25;
            if radius < DESIGN_TOLERANCE {
                converged = true;
                break;
            }
            continue;
        };
        let next_jacobian = gradients(&next_u, &next_values, f)?;
        let s = DVector::from_iterator(n, next_u.iter().zip(&u).map(|(a, b)| a - b));
        let lagrangian = |j: &DMatrix<f64>| {
            let mut g = j.row(0).transpose();
            for (i, lambda) in multipliers.iter().enumerate() {
                g += j.row(i + 1).transpose() * *lambda;
            }
            g
        };
        let y = lagrangian(&next_jacobian) - lagrangian(&jacobian);
        update_hessian(&mut hessian, &s, &y);
        let objective_change = (next_values[0] - values[0]).abs();
        // Small changes twice in a row: once may be a short step of the line search in a
        // curved valley.
        let small_now = objective_change <= OBJECTIVE_TOLERANCE * (1.0 + values[0].abs())
            && s.amax() <= DESIGN_TOLERANCE;
        let small = small_now && small_before;
        small_before = small_now;
        if alpha == 1.0 {
            radius = (2.0 * radius).min(1.0);
        }
        u = next_u;
        values = next_values;
        jacobian = next_jacobian;
        accepted(&u, &values);
        if small {
            converged = true;
            break;
        }
    }
    Ok(Outcome {
        u,
        values,
        iterations,
        converged,
    })
}

/// The gradients of every function at `u` by central differences (one-sided at a bound),
/// one row per function: forward differences are too coarse in a curved valley, where the
/// directions they give stall the line search.
fn gradients<E>(u: &[f64], values: &[f64], f: &mut Functions<'_, E>) -> Result<DMatrix<f64>, E> {
    let n = u.len();
    let h = GRADIENT_STEP;
    let mut jacobian = DMatrix::zeros(values.len(), n);
    let mut at = |k: usize, offset: f64| -> Result<Vec<f64>, E> {
        let mut shifted = u.to_vec();
        shifted[k] += offset;
        f(&shifted)
    };
    for k in 0..n {
        let (up, down) = (u[k] + h <= 1.0, u[k] - h >= 0.0);
        let (high, low, width) = match (up, down) {
            (true, true) => (at(k, h)?, at(k, -h)?, 2.0 * h),
            (true, false) => (at(k, h)?, values.to_vec(), h),
            _ => (values.to_vec(), at(k, -h)?, h),
        };
        for i in 0..values.len() {
            jacobian[(i, k)] = (high[i] - low[i]) / width;
        }
    }
    Ok(jacobian)
}

/// The step of the quadratic subproblem and the constraints' multipliers:
/// `min ∇g₀·d + ½ dᵀBd + M s` with `gᵢ + ∇gᵢ·d ≤ s`, `s ≥ 0`, `0 ≤ u + d ≤ 1`, `|d| ≤ radius`.
fn direction(
    u: &[f64],
    values: &[f64],
    jacobian: &DMatrix<f64>,
    hessian: &DMatrix<f64>,
    radius: f64,
) -> Option<(DVector<f64>, Vec<f64>)> {
    let n = u.len();
    let m = values.len() - 1;
    // The slack's price: large against the objective's slope, so that the linearised
    // constraints hold whenever they can.
    let elastic = 1e3 * (1.0 + jacobian.row(0).amax() + values[0].abs());
    let mut p = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            let v = 0.5 * (hessian[(i, j)] + hessian[(j, i)]);
            if v != 0.0 {
                p.0.push(i);
                p.1.push(j);
                p.2.push(v);
            }
        }
    }
    let mut q: Vec<f64> = jacobian.row(0).iter().copied().collect();
    q.push(elastic);
    let mut a = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut row = 0;
    for i in 1..=m {
        for k in 0..n {
            a.0.push(row);
            a.1.push(k);
            a.2.push(jacobian[(i, k)]);
        }
        a.0.push(row);
        a.1.push(n);
        a.2.push(-1.0);
        b.push(-values[i]);
        row += 1;
    }
    a.0.push(row);
    a.1.push(n);
    a.2.push(-1.0);
    b.push(0.0);
    row += 1;
    for (k, x) in u.iter().enumerate() {
        a.0.push(row);
        a.1.push(k);
        a.2.push(1.0);
        b.push((1.0 - x).min(radius));
        row += 1;
        a.0.push(row);
        a.1.push(k);
        a.2.push(-1.0);
        b.push(x.min(radius));
        row += 1;
    }
    let p = CscMatrix::new_from_triplets(n + 1, n + 1, p.0, p.1, p.2);
    let a = CscMatrix::new_from_triplets(row, n + 1, a.0, a.1, a.2);
    let cones = [SupportedConeT::NonnegativeConeT(row)];
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    let solution = &solver.solution;
    if !matches!(
        solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return None;
    }
    let step = DVector::from_iterator(n, solution.x[..n].iter().copied());
    let multipliers = solution.z[..m].iter().map(|z| z.max(0.0)).collect();
    Some((step, multipliers))
}

/// Powell's damped BFGS update of `b` with the step `s` and gradient change `y`: `b` stays
/// positive definite even where the curvature along `s` is negative (a non-convex objective).
fn update_hessian(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    if sbs <= 1e-16 {
        return;
    }
    let sy = s.dot(y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if sr <= 1e-16 {
        return;
    }
    *b += &r * r.transpose() / sr - &bs * bs.transpose() / sbs;
}

/// How a least-squares fit ([`least_squares`]) ended.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fit {
    /// The best design found.
    pub x: Vec<f64>,
    /// `Σ rᵢ²` there.
    pub cost: f64,
    /// Iterations done.
    pub iterations: usize,
    /// Whether it converged (otherwise the iteration limit was reached).
    pub converged: bool,
    /// When the residuals do not determine the variables (the Jacobian at the end has a
    /// direction that changes them by less than a millionth of the strongest): the variables
    /// that direction moves, by index.
    pub undetermined: Option<Vec<usize>>,
}

/// The residuals at a design, or why they cannot be had.
pub(crate) type Residuals<'f, E> = dyn FnMut(&[f64]) -> Result<Vec<f64>, E> + 'f;

/// Relative decrease of `Σ r²` below which a least-squares fit has converged.
const FIT_TOLERANCE: f64 = 1e-12;

/// Minimises `Σ rᵢ(x)²` over `lower ≤ x ≤ upper` (bounds may be infinite) from `x0`, the
/// Levenberg–Marquardt way (Nocedal & Wright, ch. 10; **I**, AnyBody's algorithm for
/// `AnyOptKinStudy` is that of Andersen et al. 2009, whose details the tutorials do not give):
/// a Jacobian by central differences, steps from `(JᵀJ + λ·diag JᵀJ) δ = −Jᵀr` clamped to the
/// bounds, λ lowered after a step that lowers the sum and raised otherwise. A trial design whose
/// residuals cannot be had counts as a step that failed. `accepted` is told every design the
/// iterations move to (the start first). The first failed evaluation at the start or for a
/// Jacobian ends it with that failure.
pub(crate) fn least_squares<E>(
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    max_iterations: usize,
    r: &mut Residuals<'_, E>,
    accepted: &mut dyn FnMut(&[f64], f64),
) -> Result<Fit, E> {
    let n = x0.len();
    let clamp = |x: &mut [f64]| {
        for ((x, lo), hi) in x.iter_mut().zip(lower).zip(upper) {
            *x = x.clamp(*lo, *hi);
        }
    };
    let mut x = x0.to_vec();
    clamp(&mut x);
    let mut residuals = DVector::from_vec(r(&x)?);
    let mut cost = residuals.norm_squared();
    accepted(&x, cost);
    let mut lambda = 1e-3;
    let mut last_normal = DMatrix::zeros(0, 0);
    for iteration in 0..max_iterations {
        // Central differences, each step a hundred-thousandth of the variable's size (at
        // least a micrometre for a coordinate near zero).
        let mut jacobian = DMatrix::zeros(residuals.len(), n);
        for j in 0..n {
            let h = 1e-5 * x[j].abs().max(0.1);
            let (mut ahead, mut behind) = (x.clone(), x.clone());
            ahead[j] += h;
            behind[j] -= h;
            let (fa, fb) = (r(&ahead)?, r(&behind)?);
            for (i, (a, b)) in fa.iter().zip(&fb).enumerate().take(residuals.len()) {
                jacobian[(i, j)] = (a - b) / (2.0 * h);
            }
        }
        let normal = jacobian.transpose() * &jacobian;
        let gradient = jacobian.transpose() * &residuals;
        let mut improved = None;
        for _ in 0..20 {
            let mut damped = normal.clone();
            for j in 0..n {
                damped[(j, j)] += lambda * normal[(j, j)].max(1e-12);
            }
            let Some(step) = damped.lu().solve(&(-&gradient)) else {
                lambda *= 4.0;
                continue;
            };
            let mut trial: Vec<f64> = x.iter().zip(step.iter()).map(|(x, d)| x + d).collect();
            clamp(&mut trial);
            match r(&trial) {
                Ok(values) if values.len() == residuals.len() => {
                    let trial_residuals = DVector::from_vec(values);
                    let trial_cost = trial_residuals.norm_squared();
                    if trial_cost < cost {
                        lambda = (lambda / 3.0).max(1e-12);
                        improved = Some((trial, trial_residuals, trial_cost));
                        break;
                    }
                }
                // A design the analysis cannot assemble is a step too far.
                _ => {}
            }
            lambda *= 4.0;
        }
        let Some((trial, trial_residuals, trial_cost)) = improved else {
            // No step along the damped directions lowers the sum: a (local) minimum.
            return Ok(Fit {
                undetermined: undetermined(&normal),
                x,
                cost,
                iterations: iteration + 1,
                converged: true,
            });
        };
        let decrease = cost - trial_cost;
        let moved = trial
            .iter()
            .zip(&x)
            .map(|(a, b)| (a - b).abs() / b.abs().max(0.1))
            .fold(0.0, f64::max);
        x = trial;
        residuals = trial_residuals;
        cost = trial_cost;
        accepted(&x, cost);
        if decrease <= FIT_TOLERANCE * cost.max(f64::MIN_POSITIVE) || moved < 1e-10 {
            return Ok(Fit {
                undetermined: undetermined(&normal),
                x,
                cost,
                iterations: iteration + 1,
                converged: true,
            });
        }
        last_normal = normal;
    }
    Ok(Fit {
        undetermined: undetermined(&last_normal),
        x,
        cost,
        iterations: max_iterations,
        converged: false,
    })
}

/// The variables along the weakest direction of `JᵀJ`, when it is weaker than a millionth of
/// the strongest in `J`'s own scale (a singular value ratio of 1e-6).
fn undetermined(normal: &DMatrix<f64>) -> Option<Vec<usize>> {
    if normal.nrows() == 0 {
        return None;
    }
    let eigen = normal.clone().symmetric_eigen();
    let strongest = eigen.eigenvalues.amax();
    let (weakest, value) = eigen
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    if strongest <= 0.0 || *value > 1e-12 * strongest {
        return None;
    }
    let direction = eigen.eigenvectors.column(weakest);
    let largest = direction.amax();
    Some(
        (0..direction.len())
            .filter(|&j| direction[j].abs() > 0.1 * largest)
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(u0: &[f64], f: &mut dyn FnMut(&[f64]) -> Vec<f64>) -> (Outcome, Vec<Vec<f64>>, usize) {
        let mut path = Vec::new();
        let mut calls = 0;
        let outcome = minimize::<()>(
            u0,
            100,
            &mut |u| {
                calls += 1;
                Ok(f(u))
            },
            &mut |u, _| path.push(u.to_vec()),
        )
        .expect("no failure");
        (outcome, path, calls)
    }

    /// A bowl with its bottom inside the box: the optimum is found, and the objective only
    /// goes down along the accepted path.
    #[test]
    fn finds_an_interior_minimum() {
        let bowl = |u: &[f64]| (u[0] - 0.3).powi(2) + 4.0 * (u[1] - 0.6).powi(2);
        let (outcome, path, _) = run(&[0.9, 0.1], &mut |u| vec![bowl(u)]);
        assert!(outcome.converged);
        assert!((outcome.u[0] - 0.3).abs() < 1e-3, "{:?}", outcome.u);
        assert!((outcome.u[1] - 0.6).abs() < 1e-3, "{:?}", outcome.u);
        let objectives: Vec<f64> = path.iter().map(|u| bowl(u)).collect();
        assert!(
            objectives.windows(2).all(|w| w[1] <= w[0]),
            "{objectives:?}"
        );
    }

    /// Rosenbrock's valley, the classic test of curvature updates, in the box `[0, 1]²` scaled
    /// from `[-1.5, 1.5]`: the minimum is at (1, 1), i.e. u = (5/6, 5/6).
    #[test]
    fn follows_a_curved_valley() {
        let (outcome, _, calls) = run(&[0.2, 0.7], &mut |u| {
            let (x, y) = (3.0 * u[0] - 1.5, 3.0 * u[1] - 1.5);
            vec![(1.0 - x).powi(2) + 100.0 * (y - x * x).powi(2)]
        });
        assert!((outcome.u[0] - 5.0 / 6.0).abs() < 2e-3, "{:?}", outcome);
        assert!((outcome.u[1] - 5.0 / 6.0).abs() < 4e-3, "{:?}", outcome);
        assert!(calls < 400, "{calls} evaluations");
    }

    /// Maximise x + y inside the disc of radius 0.5 about (0.5, 0.5): the optimum is on the
    /// constraint at 0.5 + 0.5/√2 in each variable, with the constraint active and met.
    #[test]
    fn stops_on_an_active_constraint() {
        let (outcome, _, _) = run(&[0.5, 0.5], &mut |u| {
            let g = (u[0] - 0.5).powi(2) + (u[1] - 0.5).powi(2) - 0.25;
            vec![-(u[0] + u[1]), g]
        });
        let expected = 0.5 + 0.5 / 2f64.sqrt();
        assert!((outcome.u[0] - expected).abs() < 1e-3, "{:?}", outcome);
        assert!((outcome.u[1] - expected).abs() < 1e-3, "{:?}", outcome);
        assert!(outcome.values[1] <= 1e-5, "{:?}", outcome.values);
    }

    /// A start that violates the constraint is brought back to it, and a bound holds.
    #[test]
    fn restores_feasibility_and_keeps_bounds() {
        let (outcome, path, _) = run(&[0.9, 0.9], &mut |u| vec![-u[0], u[0] + u[1] - 0.5]);
        assert!(path.iter().flatten().all(|x| (0.0..=1.0).contains(x)));
        assert!((outcome.u[0] - 0.5).abs() < 1e-4, "{:?}", outcome);
        assert!(outcome.u[1].abs() < 1e-4, "{:?}", outcome);
    }

    /// A failed evaluation stops the optimisation with the failure.
    #[test]
    fn a_failed_evaluation_stops_it() {
        let mut calls = 0;
        let result = minimize(
            &[0.5],
            10,
            &mut |u: &[f64]| {
                calls += 1;
                if calls > 3 { Err("no") } else { Ok(vec![u[0]]) }
            },
            &mut |_, _| {},
        );
        assert!(matches!(result, Err("no")));
    }

    #[test]
    fn least_squares_fits_an_exponential() {
        // y = 2 e^(−1.5 t) sampled exactly: the fit finds (2, 1.5) from (1, 1).
        let times: Vec<f64> = (0..20).map(|k| k as f64 * 0.1).collect();
        let mut residuals = |x: &[f64]| -> Result<Vec<f64>, ()> {
            Ok(times
                .iter()
                .map(|t| x[0] * (-x[1] * t).exp() - 2.0 * (-1.5 * t).exp())
                .collect())
        };
        let inf = f64::INFINITY;
        let mut path = Vec::new();
        let fit = least_squares(
            &[1.0, 1.0],
            &[-inf; 2],
            &[inf; 2],
            100,
            &mut residuals,
            &mut |x, c| path.push((x.to_vec(), c)),
        )
        .expect("no failure");
        assert!(fit.converged);
        assert!(
            (fit.x[0] - 2.0).abs() < 1e-7 && (fit.x[1] - 1.5).abs() < 1e-7,
            "{fit:?}"
        );
        assert!(fit.cost < 1e-14);
        // Every accepted design lowers the sum.
        assert!(path.windows(2).all(|w| w[1].1 < w[0].1));
    }

    #[test]
    fn least_squares_keeps_to_its_bounds_and_steps_around_failures() {
        // Minimum at x = 3, bound at 2; designs above 2.5 cannot be analysed.
        let mut residuals = |x: &[f64]| -> Result<Vec<f64>, &str> {
            if x[0] > 2.5 {
                return Err("cannot be assembled");
            }
            Ok(vec![x[0] - 3.0, 0.5 * (x[0] - 3.0)])
        };
        let fit = least_squares(&[0.0], &[-1.0], &[2.0], 50, &mut residuals, &mut |_, _| {})
            .expect("the start can be analysed");
        assert!((fit.x[0] - 2.0).abs() < 1e-12, "{fit:?}");
        let fails_at_start =
            least_squares(&[2.7], &[-5.0], &[5.0], 50, &mut residuals, &mut |_, _| {});
        assert_eq!(fails_at_start, Err("cannot be assembled"));
    }
}
