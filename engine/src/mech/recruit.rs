//! Muscle recruitment (semantics §5): the equilibrium `R λ + M a = r` with free reactions `λ`
//! and activities `a ≥ 0` (at most 1 with `UpperBoundOnOff`), where `M`'s columns are each
//! muscle's generalized force at full strength, so the muscle force is `a · strength`. The
//! criterion is minimised with clarabel's interior-point method:
//! * `MR_Polynomial` (power `p`, default 3) and `MR_Quadratic` (p = 2): minimise `Σ τᵢ` with
//!   `(τᵢ, 1, aᵢ)` in the power cone of exponent `1/p`, i.e. `τᵢ ≥ aᵢᵖ` — exact, no
//!   approximation of the criterion;
//! * `MR_Linear`: minimise `Σ aᵢ` (a linear program);
//! * `MR_MinMaxStrict`: minimise `β` with `aᵢ ≤ β` (**U** in the reference: how AnyBody
//!   settles the sub-maximal muscles; the interior point returns the central solution).
//!
//! The interior point stops at relative gaps of 1e-10, which leaves activities accurate only
//! to about 1e-6 (the objective is flat at the optimum). For the polynomial criteria the
//! solution is then polished: with the muscles at 0 or at their bound held there, the
//! optimality (KKT) conditions of the rest are solved by Newton's method, and the result is
//! kept only if it is feasible and every held muscle's multiplier has the right sign, i.e. it
//! is the exact optimum of the same problem; otherwise the interior-point solution stands.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

use super::system::Criterion;

/// Why recruitment failed.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RecruitError {
    /// No activities satisfy equilibrium and the bounds.
    Infeasible,
    /// The solver stopped without a solution.
    Failed(String),
}

/// The recruited solution.
#[derive(Debug, Clone)]
pub(crate) struct Recruited {
    /// Reactions.
    pub reactions: DVector<f64>,
    /// Activities.
    pub activities: DVector<f64>,
}

/// Builds the columns of `x` in `[from, from + block.ncols())` of a triplet list.
fn push_block(
    triplets: &mut (Vec<usize>, Vec<usize>, Vec<f64>),
    row0: usize,
    col0: usize,
    block: &DMatrix<f64>,
) {
    for j in 0..block.ncols() {
        for i in 0..block.nrows() {
            let v = block[(i, j)];
            if v != 0.0 {
                triplets.0.push(row0 + i);
                triplets.1.push(col0 + j);
                triplets.2.push(v);
            }
        }
    }
}

/// Solves the recruitment of one time step.
pub(crate) fn recruit(
    reactions: &DMatrix<f64>,
    muscles: &DMatrix<f64>,
    rhs: &DVector<f64>,
    criterion: Criterion,
    upper_bound: bool,
) -> Result<Recruited, RecruitError> {
    let neq = rhs.len();
    let nr = reactions.ncols();
    let nm = muscles.ncols();
    // Variables: reactions, activities, then τ (polynomial) or β (min/max).
    let extra = match criterion {
        Criterion::Polynomial { .. } => nm,
        Criterion::Linear => 0,
        Criterion::MinMax => 1,
    };
    let n = nr + nm + extra;
    let mut t = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut cones = Vec::new();
    // Equilibrium.
    push_block(&mut t, 0, 0, reactions);
    push_block(&mut t, 0, nr, muscles);
    b.extend(rhs.iter().copied());
    cones.push(SupportedConeT::ZeroConeT(neq));
    let mut row = neq;
    // a ≥ 0, a ≤ 1, a ≤ β.
    let mut nonnegative = 0;
    for i in 0..nm {
        t.0.push(row);
        t.1.push(nr + i);
        t.2.push(-1.0);
        b.push(0.0);
        row += 1;
        nonnegative += 1;
    }
    if upper_bound {
        for i in 0..nm {
            t.0.push(row);
            t.1.push(nr + i);
            t.2.push(1.0);
            b.push(1.0);
            row += 1;
            nonnegative += 1;
        }
    }
    if criterion == Criterion::MinMax {
        for i in 0..nm {
            t.0.extend([row, row]);
            t.1.extend([nr + i, nr + nm]);
            t.2.extend([1.0, -1.0]);
            b.push(0.0);
            row += 1;
            nonnegative += 1;
        }
    }
    cones.push(SupportedConeT::NonnegativeConeT(nonnegative));
    // τᵢ ≥ aᵢᵖ as (τᵢ, 1, aᵢ) in the power cone of exponent 1/p.
    if let Criterion::Polynomial { power } = criterion {
        for i in 0..nm {
            t.0.push(row);
            t.1.push(nr + nm + i);
            t.2.push(-1.0);
            b.push(0.0);
            b.push(1.0);
            t.0.push(row + 2);
            t.1.push(nr + i);
            t.2.push(-1.0);
            b.push(0.0);
            row += 3;
            cones.push(SupportedConeT::PowerConeT(1.0 / power));
        }
    }
    let mut q = vec![0.0; n];
    match criterion {
        Criterion::Polynomial { .. } => q[nr + nm..].iter_mut().for_each(|c| *c = 1.0),
        Criterion::Linear => q[nr..nr + nm].iter_mut().for_each(|c| *c = 1.0),
        Criterion::MinMax => q[nr + nm] = 1.0,
    }
    let a = CscMatrix::new_from_triplets(row, n, t.0, t.1, t.2);
    let p = CscMatrix::zeros((n, n));
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| RecruitError::Failed(e.to_string()))?;
    solver.solve();
    let solution = &solver.solution;
    match solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let mut recruited = Recruited {
                reactions: DVector::from_column_slice(&solution.x[..nr]),
                activities: DVector::from_iterator(
                    nm,
                    solution.x[nr..nr + nm].iter().map(|&a| a.max(0.0)),
                ),
            };
            if let Criterion::Polynomial { power } = criterion
                && power > 1.0
                && let Some(polished) =
                    polish(reactions, muscles, rhs, power, upper_bound, &recruited)
            {
                recruited = polished;
            }
            Ok(recruited)
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(RecruitError::Infeasible)
        }
        status => Err(RecruitError::Failed(format!("{status:?}"))),
    }
}

/// Activities closer than this to 0 or to the bound are held there by [`polish`].
const ACTIVE: f64 = 1e-6;

/// The exact optimum of the polynomial criterion near `start` (see the module comment), or
/// `None` when the conditions do not hold.
fn polish(
    reactions: &DMatrix<f64>,
    muscles: &DMatrix<f64>,
    rhs: &DVector<f64>,
    power: f64,
    upper_bound: bool,
    start: &Recruited,
) -> Option<Recruited> {
    let (neq, nr, nm) = (rhs.len(), reactions.ncols(), muscles.ncols());
    let at_bound = |a: f64| upper_bound && a > 1.0 - ACTIVE;
    let free: Vec<usize> = (0..nm)
        .filter(|&i| start.activities[i] > ACTIVE && !at_bound(start.activities[i]))
        .collect();
    // What the free muscles and the reactions must balance.
    let mut target = rhs.clone();
    for i in 0..nm {
        if at_bound(start.activities[i]) {
            target -= muscles.column(i);
        }
    }
    let nf = free.len();
    let size = nf + nr + neq;
    let mut a: DVector<f64> = DVector::from_iterator(nf, free.iter().map(|&i| start.activities[i]));
    let mut lambda = start.reactions.clone();
    // Multipliers from the stationarity conditions at the start, in the least-squares sense.
    let mut stationarity = DMatrix::zeros(nf + nr, neq);
    for (k, &i) in free.iter().enumerate() {
        stationarity
            .row_mut(k)
            .copy_from(&muscles.column(i).transpose());
    }
    for j in 0..nr {
        stationarity
            .row_mut(nf + j)
            .copy_from(&reactions.column(j).transpose());
    }
    let mut gradient = DVector::zeros(nf + nr);
    for k in 0..nf {
        gradient[k] = -power * a[k].powf(power - 1.0);
    }
    let svd = stationarity.clone().svd(true, true);
    let mut mu = svd
        .solve(&gradient, 1e-12 * svd.singular_values.max())
        .ok()?;
    for _ in 0..20 {
        let mut kkt = DMatrix::zeros(size, size);
        let mut residual = DVector::zeros(size);
        for (k, &i) in free.iter().enumerate() {
            kkt[(k, k)] = power * (power - 1.0) * a[k].powf(power - 2.0);
            residual[k] = power * a[k].powf(power - 1.0) + muscles.column(i).dot(&mu);
        }
        for j in 0..nr {
            residual[nf + j] = reactions.column(j).dot(&mu);
        }
        let mut balance = reactions * &lambda - &target;
        for (k, &i) in free.iter().enumerate() {
            balance += muscles.column(i) * a[k];
        }
        residual.rows_mut(nf + nr, neq).copy_from(&balance);
        kkt.view_mut((0, nf + nr), (nf + nr, neq))
            .copy_from(&stationarity);
        kkt.view_mut((nf + nr, 0), (neq, nf + nr))
            .copy_from(&stationarity.transpose());
        if residual.amax() < 1e-15 * (1.0 + rhs.amax()) {
            break;
        }
        let step = kkt.lu().solve(&(-residual))?;
        a += step.rows(0, nf);
        lambda += step.rows(nf, nr);
        mu += step.rows(nf + nr, neq);
    }
    // Feasible, and the held muscles' multipliers have the right signs.
    let bound = if upper_bound { 1.0 } else { f64::INFINITY };
    if a.iter().any(|&x| !(x > 0.0 && x <= bound)) {
        return None;
    }
    let mut balance = reactions * &lambda - &target;
    for (k, &i) in free.iter().enumerate() {
        balance += muscles.column(i) * a[k];
    }
    if balance.amax() > 1e-9 * (1.0 + rhs.amax()) {
        return None;
    }
    let scale = power;
    let mut activities = DVector::zeros(nm);
    for i in 0..nm {
        let push = muscles.column(i).dot(&mu);
        if let Some(k) = free.iter().position(|&f| f == i) {
            activities[i] = a[k];
        } else if at_bound(start.activities[i]) {
            if power + push > 1e-9 * scale {
                return None;
            }
            activities[i] = 1.0;
        } else if push < -1e-9 * scale {
            return None;
        }
    }
    Some(Recruited {
        reactions: lambda,
        activities,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two muscles on one equation, strengths 2 and 1 (columns at full strength): the
    /// polynomial criterion with p = 3 gives a₁/a₂ = √(2/1) from the optimality condition
    /// 3a² = μ·Nᵢ, and Σ Nᵢ aᵢ = 1.
    #[test]
    fn polynomial_optimum_matches_the_optimality_condition() {
        let reactions = DMatrix::zeros(1, 0);
        let muscles = DMatrix::from_row_slice(1, 2, &[2.0, 1.0]);
        let rhs = DVector::from_vec(vec![1.0]);
        let out = recruit(
            &reactions,
            &muscles,
            &rhs,
            Criterion::Polynomial { power: 3.0 },
            true,
        )
        .expect("solved");
        let ratio = 2.0_f64.sqrt();
        let a2 = 1.0 / (2.0 * ratio + 1.0);
        assert!((out.activities[0] - ratio * a2).abs() < 1e-13);
        assert!((out.activities[1] - a2).abs() < 1e-13);
    }

    /// A reaction takes the first equation; the third muscle pulls the wrong way in the second
    /// and stays at 0; the other two share as above, exactly.
    #[test]
    fn polishing_keeps_inactive_muscles_at_zero_and_is_exact() {
        let reactions = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        let muscles = DMatrix::from_row_slice(2, 3, &[1.0, 1.0, 0.0, 2.0, 1.0, -1.0]);
        let rhs = DVector::from_vec(vec![3.0, 1.0]);
        let out = recruit(
            &reactions,
            &muscles,
            &rhs,
            Criterion::Polynomial { power: 3.0 },
            true,
        )
        .expect("solved");
        let ratio = 2.0_f64.sqrt();
        let a2 = 1.0 / (2.0 * ratio + 1.0);
        assert!((out.activities[0] - ratio * a2).abs() < 1e-13);
        assert!((out.activities[1] - a2).abs() < 1e-13);
        assert_eq!(out.activities[2], 0.0);
        assert!((out.reactions[0] - (3.0 - ratio * a2 - a2)).abs() < 1e-13);
    }

    #[test]
    fn bounds_make_it_infeasible() {
        let reactions = DMatrix::zeros(1, 0);
        let muscles = DMatrix::from_row_slice(1, 1, &[1.0]);
        let rhs = DVector::from_vec(vec![2.0]);
        let bounded = recruit(&reactions, &muscles, &rhs, Criterion::Linear, true);
        assert_eq!(bounded.err(), Some(RecruitError::Infeasible));
        let free = recruit(&reactions, &muscles, &rhs, Criterion::MinMax, false).expect("solved");
        assert!((free.activities[0] - 2.0).abs() < 1e-8);
    }
}
