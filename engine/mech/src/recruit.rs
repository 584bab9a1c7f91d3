//! Muscle recruitment (docs/mechanics.md §5): the equilibrium `R λ + M a = r` with free reactions `λ`
//! and activities `a ≥ 0` (at most 1 with `UpperBoundOnOff`), where `M`'s columns are each
//! muscle's generalized force at full strength, so the muscle force is `a · strength`.
//!
//! The reactions are eliminated first (`eliminate`: a sparse LU of `R`, the rank-revealing QR
//! where the reactions are dependent) into an orthonormal basis `N` of the
//! loads no reaction can carry (`Nᵀ R = 0`), and the activities solve the reduced problem
//! `min G(a)` with `Nᵀ M a = Nᵀ r` (as many rows as degrees of freedom the reactions leave to
//! the muscles, 2 for the tutorial arm). The reactions then follow from `R λ = r − M a`. The
//! reduced problem has the same feasible activities and the same optimum.
//!
//! The criteria:
//! * `MR_Polynomial` (power `p`, default 3) and `MR_Quadratic` (p = 2): the problem is
//!   separable, so its dual `D(μ) = Σᵢ min_{0≤aᵢ≤1} (aᵢᵖ + aᵢ·Aᵢᵀμ) − bᵀμ` has one unknown per
//!   reduced equation, and each activity is a closed form of `μ`. A damped Newton method on
//!   `D` (concave) finds `μ`; the activities it gives satisfy every optimality condition by
//!   construction, so a vanishing residual `A a − b` certifies the exact optimum. Started
//!   from the previous step's multipliers it takes a few iterations. The first step, and any
//!   step where Newton stalls, is solved by a primal-dual interior point (`ipm`), then
//!   polished by the same Newton method where the dual lets it; the conic solver clarabel
//!   with `(τᵢ, 1, aᵢ)` in the power cone of exponent `1/p` (`τᵢ ≥ aᵢᵖ`) is the last resort;
//! * loads that no activity within the bounds balances are measured by the least change that
//!   would balance them (a linear program): a change of round-off size is made and the step
//!   solved, a larger one makes the step infeasible, and the same change without the bounds
//!   is the diagnosis of MUS4 ([`unbalanced`]);
//! * `MR_Linear`: minimise `Σ aᵢ` (a linear program, clarabel);
//! * `MR_MinMaxStrict`: minimise `β` with `aᵢ ≤ β` (**U** in docs/mechanics.md: how AnyBody
//!   settles the sub-maximal muscles; the interior point returns the central solution).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

use super::system::Criterion;
use eliminate::Eliminated;

mod eliminate;
mod ipm;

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
    /// The multipliers of the equilibrium equations (one per equation, in the full space),
    /// for the next step's start; `None` when the solution is not the polynomial optimum.
    pub multipliers: Option<DVector<f64>>,
}

/// The reduced problem of one step (see the module comment), as the solvers see it.
struct Reduced {
    /// The reactions eliminated, with the basis of the loads no reaction carries.
    eliminated: Eliminated,
    /// The muscles that act on its equations, by column of the muscles.
    acting: Vec<usize>,
    /// `Nᵀ M` of the acting muscles, each row scaled by `row_scale`.
    a: DMatrix<f64>,
    /// `Nᵀ r`, scaled alike.
    b: DVector<f64>,
    row_scale: DVector<f64>,
}

impl Reduced {
    fn new(reactions: &DMatrix<f64>, muscles: &DMatrix<f64>, rhs: &DVector<f64>) -> Reduced {
        let eliminated = Eliminated::new(reactions);
        let basis = &eliminated.basis;
        // The transposed copy makes this a blocked matrix product (`tr_mul` takes one dot
        // product per entry: 0.1 s for StandingModel's 151 × 672 × 1,249).
        let full = basis.transpose() * muscles;
        let nm = muscles.ncols();
        // The solvers see a conditioned copy of the reduced problem: without the muscles that
        // act on none of its equations (their columns are round-off, as for a muscle whose
        // segments the reactions hold; they stay at zero activity), and each equation divided
        // by the length of its row (the same feasible activities; the multipliers scale
        // back). Measured against the muscles' own columns, so that a muscle whose every
        // moment arm vanishes is dropped even when it is the only one.
        let largest = (0..nm)
            .map(|j| muscles.column(j).norm())
            .fold(0.0_f64, f64::max);
        let acting: Vec<usize> = (0..nm)
            .filter(|&j| full.column(j).norm() > 1e-10 * largest)
            .collect();
        let mut a = full.select_columns(&acting);
        let mut b = basis.tr_mul(rhs);
        // A row of round-off (an equation no muscle reaches) keeps its scale: dividing by its
        // length would blow its load up.
        let row_norms: Vec<f64> = (0..a.nrows()).map(|i| a.row(i).norm()).collect();
        let longest = row_norms.iter().copied().fold(0.0_f64, f64::max);
        let row_scale: DVector<f64> = DVector::from_iterator(
            a.nrows(),
            row_norms.iter().map(|&norm| {
                if norm > 1e-12 * longest {
                    1.0 / norm
                } else {
                    1.0
                }
            }),
        );
        for i in 0..a.nrows() {
            a.row_mut(i).scale_mut(row_scale[i]);
            b[i] *= row_scale[i];
        }
        Reduced {
            eliminated,
            acting,
            a,
            b,
            row_scale,
        }
    }
}

/// The loads of a step that no activity (within the bounds with `upper_bound`) and no
/// reaction balances: the least change of the generalized forces `rhs`, one per coordinate,
/// that makes the step solvable (zero where it is solvable), for the diagnosis of an
/// infeasible recruitment; `None` when the solver fails.
pub(crate) fn unbalanced(
    reactions: &DMatrix<f64>,
    muscles: &DMatrix<f64>,
    rhs: &DVector<f64>,
    upper_bound: bool,
) -> Option<DVector<f64>> {
    let reduced = Reduced::new(reactions, muscles, rhs);
    if reduced.a.nrows() == 0 {
        return Some(DVector::zeros(rhs.len()));
    }
    let residual = if reduced.acting.is_empty() {
        reduced.b.clone()
    } else {
        least_residual(&reduced.a, &reduced.b, upper_bound)?
    };
    Some(&reduced.eliminated.basis * residual.component_div(&reduced.row_scale))
}

/// Solves the recruitment of one time step; `warm` is the previous step's
/// [`Recruited::multipliers`].
pub(crate) fn recruit(
    reactions: &DMatrix<f64>,
    muscles: &DMatrix<f64>,
    rhs: &DVector<f64>,
    criterion: Criterion,
    upper_bound: bool,
    warm: Option<&DVector<f64>>,
) -> Result<Recruited, RecruitError> {
    let nm = muscles.ncols();
    let Reduced {
        eliminated,
        acting,
        a,
        b,
        row_scale,
    } = Reduced::new(reactions, muscles, rhs);
    let basis = &eliminated.basis;
    let spread = |reduced: DVector<f64>| -> DVector<f64> {
        let mut out = DVector::zeros(nm);
        for (k, &j) in acting.iter().enumerate() {
            out[j] = reduced[k];
        }
        out
    };
    // The criteria as the solvers see them: a polynomial (with an optional linear term), the
    // linear one, or min/max (with optional penalties).
    let (criterion, linear, quadratic) = match criterion {
        Criterion::Polynomial { power } if power <= 1.0 => (Criterion::Linear, 0.0, 0.0),
        Criterion::QuadraticAux { linear } => (Criterion::Polynomial { power: 2.0 }, linear, 0.0),
        Criterion::MinMaxAux { linear, quadratic } => (Criterion::MinMax, linear, quadratic),
        other => (other, 0.0, 0.0),
    };
    let penalties = Penalties { linear, quadratic };
    let start = warm.map(|mu| basis.tr_mul(mu).component_div(&row_scale));
    let solve = |b: &DVector<f64>, thorough: bool| {
        solve_reduced(
            &a,
            b,
            criterion,
            penalties,
            upper_bound,
            start.clone(),
            thorough,
        )
    };
    let mut multipliers = None;
    let activities = if a.nrows() == 0 {
        // The reactions carry every load: no muscle needs to act.
        DVector::zeros(nm)
    } else if acting.is_empty() {
        if b.amax() > 0.0 {
            return Err(RecruitError::Infeasible);
        }
        DVector::zeros(nm)
    } else {
        let solved = match solve(&b, false) {
            Ok(solved) => solved,
            Err(error) => {
                // The least change of the loads that activities within the bounds balance
                // decides (docs/mechanics.md §5, Choice (I)): none, and the solver failed;
                // a round-off's (a moment of 1e-4 N·m on a skull that only pulls one way),
                // and the loads so moved are solved; more, or no solution of the moved
                // loads (at the very edge of what the bounds allow), and the step is
                // infeasible (the caller's overload fallback, or MUS4).
                let tolerance = ROUND_OFF * rhs.amax().max(1.0);
                match least_residual(&a, &b, upper_bound) {
                    None => solve(&b, true).map_err(|_| error)?,
                    Some(residual) => {
                        let size = residual.component_div(&row_scale).amax();
                        if size <= 1e-6 * tolerance {
                            solve(&b, true)?
                        } else if size > tolerance {
                            return Err(RecruitError::Infeasible);
                        } else {
                            let moved = &b - residual;
                            solve(&moved, false)
                                .or_else(|_| solve(&moved, true))
                                .map_err(|_| RecruitError::Infeasible)?
                        }
                    }
                }
            }
        };
        let (reduced, mu) = solved;
        if let Some(mu) = mu {
            multipliers = Some(basis * mu.component_mul(&row_scale));
        }
        spread(reduced)
    };
    let y = rhs - muscles * &activities;
    Ok(Recruited {
        reactions: eliminated.reactions(reactions, &y),
        activities,
        multipliers,
    })
}

/// Equilibrium that round-off alone may miss: the share of the largest load by which the
/// least unbalanced load may be moved to balance it (docs/mechanics.md §5, Choice (I)).
const ROUND_OFF: f64 = 1e-5;

/// The reduced problem `A a = b` (rows scaled) by `criterion`: the activities and, for the
/// polynomial optimum, the multipliers of its equations (in the scaled rows). `start` is
/// the previous step's multipliers. The polynomial criterion tries the conic solver only
/// when `thorough` (slow on large models, and needed only where the interior point fails
/// on a solvable problem).
fn solve_reduced(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    criterion: Criterion,
    penalties: Penalties,
    upper_bound: bool,
    start: Option<DVector<f64>>,
    thorough: bool,
) -> Result<(DVector<f64>, Option<DVector<f64>>), RecruitError> {
    let bound = upper_bound.then_some(1.0);
    let linear = penalties.linear;
    match criterion {
        Criterion::Polynomial { power } => {
            // The previous step's multipliers, for as many iterations as the interior point
            // would take: a start that far from this step's optimum (BenchPress: a residual
            // of 3 where the scale is 1, 50 iterations that found nothing) costs more than
            // the cold solve.
            let newton = start.and_then(|mu| {
                let warm = Newton::Warm(WARM_ITERATIONS);
                dual_newton(a, b, power, linear, bound, mu, warm)
            });
            if let Some((activities, mu)) = newton {
                return Ok((activities, Some(mu)));
            }
            // Cold, or the warm start stalled: the interior point, polished by Newton to
            // the exact optimum where the dual is smooth enough (the large models' is
            // not; the interior point's optimum then stands).
            if let Some((activities, y)) = ipm::polynomial(a, b, power, linear, bound) {
                return Ok(
                    dual_newton(a, b, power, linear, bound, y.clone(), Newton::Polish)
                        .map_or((activities, Some(y)), |(polished, mu)| (polished, Some(mu))),
                );
            }
            if !thorough {
                return Err(RecruitError::Failed(
                    "the interior point did not converge".into(),
                ));
            }
            let first = match interior_point(a, b, criterion, upper_bound, penalties) {
                Ok(first) => first,
                // The power cones stalled (large, badly scaled models): the quadratic
                // criterion's solution (a QP, better conditioned) starts the Newton method,
                // whose vanishing residual certifies the optimum; without it the step fails.
                Err(RecruitError::Failed(status)) if power != 2.0 => {
                    let quadratic = Criterion::Polynomial { power: 2.0 };
                    let start = interior_point(a, b, quadratic, upper_bound, penalties)?;
                    let mu = estimate_multipliers(a, &start, power, linear, bound);
                    return dual_newton(a, b, power, linear, bound, mu, Newton::Start)
                        .map(|(activities, mu)| (activities, Some(mu)))
                        .ok_or(RecruitError::Failed(status));
                }
                Err(error) => return Err(error),
            };
            let mu = estimate_multipliers(a, &first, power, linear, bound);
            Ok(dual_newton(a, b, power, linear, bound, mu, Newton::Start)
                .map_or((first, None), |(activities, mu)| (activities, Some(mu))))
        }
        Criterion::MinMax if penalties.linear == 0.0 && penalties.quadratic == 0.0 => {
            Ok((refined_min_max(a, b, upper_bound)?, None))
        }
        _ => Ok((
            interior_point(a, b, criterion, upper_bound, penalties)?,
            None,
        )),
    }
}

/// The least change `s` of the loads (in ℓ₁) that activities within the bounds balance:
/// `A a + s = b`, a linear program; `None` when the solver fails.
fn least_residual(a: &DMatrix<f64>, b: &DVector<f64>, upper_bound: bool) -> Option<DVector<f64>> {
    let (k, n) = a.shape();
    let mut t = (Vec::new(), Vec::new(), Vec::new());
    push_block(&mut t, 0, 0, a);
    for i in 0..k {
        t.0.extend([i, i]);
        t.1.extend([n + i, n + k + i]);
        t.2.extend([1.0, -1.0]);
    }
    let mut rhs: Vec<f64> = b.iter().copied().collect();
    let mut row = k;
    push_bounds(&mut t, &mut rhs, &mut row, 0..n + 2 * k, -1.0, 0.0);
    if upper_bound {
        push_bounds(&mut t, &mut rhs, &mut row, 0..n, 1.0, 1.0);
    }
    let matrix = CscMatrix::new_from_triplets(row, n + 2 * k, t.0, t.1, t.2);
    let cones = [
        SupportedConeT::ZeroConeT(k),
        SupportedConeT::NonnegativeConeT(row - k),
    ];
    let mut q = vec![0.0; n + 2 * k];
    q[n..].iter_mut().for_each(|c| *c = 1.0);
    let p = CscMatrix::zeros((n + 2 * k, n + 2 * k));
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 200,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &matrix, &rhs, &cones, settings).ok()?;
    solver.solve();
    let x = &solver.solution.x;
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some(DVector::from_fn(k, |i, _| x[n + i] - x[n + k + i]))
        }
        _ => None,
    }
}

/// Penalty terms added to a criterion: `linear·Σ aᵢ + quadratic·Σ aᵢ²`.
#[derive(Debug, Clone, Copy, Default)]
struct Penalties {
    linear: f64,
    quadratic: f64,
}

/// Activity of one muscle minimising `aᵖ + c·a` on `[0, bound]`, and `|da/dc|`.
fn activity(c: f64, power: f64, bound: Option<f64>) -> (f64, f64) {
    let s = -c;
    if s <= 0.0 {
        return (0.0, 0.0);
    }
    let a = (s / power).powf(1.0 / (power - 1.0));
    match bound {
        Some(bound) if a >= bound => (bound, 0.0),
        _ => (a, a / ((power - 1.0) * s)),
    }
}

/// The dual function and the activities at `mu`, for `Σ aᵢᵖ + linear·Σ aᵢ`.
fn dual(
    a_mat: &DMatrix<f64>,
    b: &DVector<f64>,
    power: f64,
    linear: f64,
    bound: Option<f64>,
    mu: &DVector<f64>,
) -> (f64, DVector<f64>, DVector<f64>) {
    let c = a_mat.tr_mul(mu).add_scalar(linear);
    let mut activities = DVector::zeros(c.len());
    let mut weights = DVector::zeros(c.len());
    let mut value = -b.dot(mu);
    for (i, &ci) in c.iter().enumerate() {
        let (x, w) = activity(ci, power, bound);
        activities[i] = x;
        weights[i] = w;
        value += x.powf(power) + ci * x;
    }
    (value, activities, weights)
}

/// How many Newton iterations on the dual may pass without lowering the best residual, once
/// that residual certifies the optimum, before the best one is taken (the quadratic
/// convergence lowers it at every iteration until round-off stops it).
const STALLED_ITERATIONS: usize = 20;

/// How many consecutive flat steps (a rise of the dual within [`DUAL_ROUND_OFF`] of its value,
/// the residual not lowered) end the Newton method with its best iterate.
const FLAT_ITERATIONS: usize = 3;

/// The share of the dual's value below which its rise is round-off (the value sums a thousand
/// terms of the size of the activities' powers).
const DUAL_ROUND_OFF: f64 = 1e-12;

/// The iterations a warm start of the dual Newton method may take before the interior point
/// solves the step cold (about what the interior point takes, at the same cost each).
const WARM_ITERATIONS: usize = 20;

/// The iterations of the dual Newton method from any other start.
const NEWTON_ITERATIONS: usize = 500;

/// Where the dual Newton method starts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Newton {
    /// From the previous step's multipliers, for at most this many iterations.
    Warm(usize),
    /// From the interior point's optimum: at least one step is taken, so that a start
    /// already within the tolerance still gains Newton's last digits.
    Polish,
    /// From the multipliers of another solver's solution.
    Start,
}

/// Damped Newton on the dual of the polynomial criterion (see the module comment), from
/// `mu`; the activities and multipliers when the residual vanishes.
fn dual_newton(
    a_mat: &DMatrix<f64>,
    b: &DVector<f64>,
    power: f64,
    linear: f64,
    bound: Option<f64>,
    mut mu: DVector<f64>,
    start: Newton,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let polish = start == Newton::Polish;
    let iterations = match start {
        Newton::Warm(limit) => limit,
        _ => NEWTON_ITERATIONS,
    };
    let k = a_mat.nrows();
    let scale = b.amax().max(a_mat.amax()).max(f64::MIN_POSITIVE);
    let tolerance = 1e-12 * scale;
    // Where round-off stops the iterations short of `tolerance` (large models, activities at
    // their bounds), the best iterate is kept: a residual below 1e-10 of the scale still
    // certifies the optimum.
    let mut best: Option<(f64, DVector<f64>, DVector<f64>)> = None;
    let settled = |best: Option<(f64, DVector<f64>, DVector<f64>)>| {
        best.filter(|(residual, _, _)| *residual <= 1e-10 * scale)
            .map(|(_, activities, mu)| (activities, mu))
    };
    let (mut value, mut activities, mut weights) = dual(a_mat, b, power, linear, bound, &mu);
    // Iterations since the best residual last fell: at the round-off floor (StandingModel's
    // thousand muscles stall at 4e-11 of the scale) the rest of the 500 would not lower it, and
    // took 10 s of a 13 s step.
    let mut stalled = 0;
    // Consecutive iterations whose step raised the dual by no more than its round-off and
    // did not lower the residual: the multipliers then move by round-off only, and
    // StandingModel's polish from the interior point sat there for its 500 iterations (4 s),
    // never certifying.
    let mut flat = 0;
    for iteration in 0..iterations {
        let gradient = a_mat * &activities - b;
        let residual = gradient.amax();
        if residual <= tolerance && !(polish && iteration == 0) {
            return Some((activities, mu));
        }
        if best
            .as_ref()
            .is_none_or(|(lowest, _, _)| residual < *lowest)
        {
            best = Some((residual, activities.clone(), mu.clone()));
            stalled = 0;
            flat = 0;
        } else {
            stalled += 1;
            let certified = best
                .as_ref()
                .is_some_and(|(lowest, _, _)| *lowest <= 1e-10 * scale);
            if (stalled > STALLED_ITERATIONS && certified) || flat >= FLAT_ITERATIONS {
                return settled(best);
            }
        }
        // Hessian of −D: A W Aᵀ, regularised where no free muscle spans a direction.
        let mut hessian = ipm::weighted_gram(a_mat, &weights);
        let ridge = 1e-12 * (hessian.trace() / k as f64).max(1e-300) + 1e-300;
        for i in 0..k {
            hessian[(i, i)] += ridge;
        }
        let step = match hessian.clone().cholesky() {
            Some(cholesky) => cholesky.solve(&gradient),
            None => hessian.lu().solve(&gradient)?,
        };
        let slope = gradient.dot(&step);
        let mut t = 1.0;
        loop {
            let trial = &mu + &step * t;
            let (next, next_activities, next_weights) =
                dual(a_mat, b, power, linear, bound, &trial);
            if next >= value + 1e-4 * t * slope || (next - value).abs() <= 1e-15 * value.abs() {
                if next - value <= DUAL_ROUND_OFF * value.abs() {
                    flat += 1;
                } else {
                    flat = 0;
                }
                mu = trial;
                value = next;
                activities = next_activities;
                weights = next_weights;
                break;
            }
            t *= 0.5;
            if t < 1e-12 {
                return settled(best);
            }
        }
    }
    settled(best)
}

/// Multipliers that make the free muscles of `activities` stationary, in the least-squares
/// sense (`Aᵢᵀ μ = −p aᵢᵖ⁻¹ − linear`).
fn estimate_multipliers(
    a_mat: &DMatrix<f64>,
    activities: &DVector<f64>,
    power: f64,
    linear: f64,
    bound: Option<f64>,
) -> DVector<f64> {
    let k = a_mat.nrows();
    let free: Vec<usize> = (0..activities.len())
        .filter(|&i| activities[i] > 1e-6 && bound.is_none_or(|b| activities[i] < b - 1e-6))
        .collect();
    if free.is_empty() {
        return DVector::zeros(k);
    }
    let mut system = DMatrix::zeros(free.len(), k);
    let mut target = DVector::zeros(free.len());
    for (row, &i) in free.iter().enumerate() {
        system.row_mut(row).copy_from(&a_mat.column(i).transpose());
        target[row] = -power * activities[i].powf(power - 1.0) - linear;
    }
    let svd = system.svd(true, true);
    let largest = svd.singular_values.max();
    svd.solve(&target, 1e-12 * largest)
        .unwrap_or_else(|_| DVector::zeros(k))
}

/// `MR_MinMaxStrict` with the sub-maximal muscles settled (docs/mechanics.md §5, **I**: the scheme of
/// Damsgaard, Rasmussen and Christensen 2001 as docs/mechanics.md §5 reads it): the muscles at the
/// envelope of the min/max solution keep their activity, and the min/max is repeated on the
/// others, until every muscle is placed. Each level is the smallest largest activity the
/// remaining muscles allow, so the result is unique where one LP's central solution is not.
fn refined_min_max(
    a_mat: &DMatrix<f64>,
    b: &DVector<f64>,
    upper_bound: bool,
) -> Result<DVector<f64>, RecruitError> {
    let nm = a_mat.ncols();
    let none = Penalties::default();
    let mut activities = interior_point(a_mat, b, Criterion::MinMax, upper_bound, none)?;
    let mut free: Vec<usize> = (0..nm).collect();
    let mut current: Vec<f64> = activities.iter().copied().collect();
    let mut rhs = b.clone();
    for _ in 0..nm {
        let level = current.iter().copied().fold(0.0, f64::max);
        // A level no higher than the solver's accuracy is zero: settling it would ask a few
        // muscles to balance the round-off of the others, at any activity.
        if level <= 1e-9 {
            break;
        }
        let tolerance = 1e-6 * level;
        let (top, rest): (Vec<usize>, Vec<usize>) =
            (0..free.len()).partition(|&k| current[k] >= level - tolerance);
        for &k in &top {
            activities[free[k]] = current[k];
            rhs -= a_mat.column(free[k]) * current[k];
        }
        if rest.is_empty() {
            break;
        }
        let columns: Vec<usize> = rest.iter().map(|&k| free[k]).collect();
        let sub = a_mat.select_columns(&columns);
        match interior_point(&sub, &rhs, Criterion::MinMax, upper_bound, none) {
            // Each level is the smallest largest activity of fewer muscles, so it cannot
            // rise: a higher one is round-off of the fixed muscles, and the last level stays.
            Ok(next) if next.max() > level * (1.0 + 1e-6) + 1e-9 => break,
            Ok(next) => {
                free = columns;
                current = next.iter().copied().collect();
                for (k, &i) in free.iter().enumerate() {
                    activities[i] = current[k];
                }
            }
            // Round-off made the rest infeasible: keep the last level's values.
            Err(_) => break,
        }
    }
    Ok(activities)
}

/// One row `coefficient·xⱼ ≤ bound` (in clarabel's `s = b − A x ≥ 0` form) per column `j` of
/// `columns`, from row `*row` on.
fn push_bounds(
    triplets: &mut (Vec<usize>, Vec<usize>, Vec<f64>),
    rhs: &mut Vec<f64>,
    row: &mut usize,
    columns: std::ops::Range<usize>,
    coefficient: f64,
    bound: f64,
) {
    for j in columns {
        triplets.0.push(*row);
        triplets.1.push(j);
        triplets.2.push(coefficient);
        rhs.push(bound);
        *row += 1;
    }
}

/// Builds the columns of `block` into a triplet list at `(row0, col0)`.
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

/// The constraints of the interior-point problem (equilibrium, bounds, and the cones of the
/// criterion) as `A x + s = b`, `s` in the cones, and the number of variables `x`.
fn conic_constraints(
    muscles: &DMatrix<f64>,
    rhs: &DVector<f64>,
    criterion: Criterion,
    upper_bound: bool,
) -> (CscMatrix<f64>, Vec<f64>, Vec<SupportedConeT<f64>>, usize) {
    let neq = rhs.len();
    let nm = muscles.ncols();
    // Variables: activities, then τ (polynomial) or β (min/max).
    let extra = match criterion {
        Criterion::Polynomial { .. } => nm,
        Criterion::MinMax => 1,
        _ => 0,
    };
    let n = nm + extra;
    let mut t = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut cones = Vec::new();
    // Equilibrium.
    push_block(&mut t, 0, 0, muscles);
    b.extend(rhs.iter().copied());
    cones.push(SupportedConeT::ZeroConeT(neq));
    let mut row = neq;
    // a ≥ 0, a ≤ 1, a ≤ β.
    push_bounds(&mut t, &mut b, &mut row, 0..nm, -1.0, 0.0);
    if upper_bound {
        push_bounds(&mut t, &mut b, &mut row, 0..nm, 1.0, 1.0);
    }
    let mut nonnegative = row - neq;
    if criterion == Criterion::MinMax {
        for i in 0..nm {
            t.0.extend([row, row]);
            t.1.extend([i, nm]);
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
            t.1.push(nm + i);
            t.2.push(-1.0);
            b.push(0.0);
            b.push(1.0);
            t.0.push(row + 2);
            t.1.push(i);
            t.2.push(-1.0);
            b.push(0.0);
            row += 3;
            cones.push(SupportedConeT::PowerConeT(1.0 / power));
        }
    }
    let a = CscMatrix::new_from_triplets(row, n, t.0, t.1, t.2);
    (a, b, cones, n)
}

/// The reduced problem `A a = b` by clarabel's interior point.
fn interior_point(
    muscles: &DMatrix<f64>,
    rhs: &DVector<f64>,
    criterion: Criterion,
    upper_bound: bool,
    penalties: Penalties,
) -> Result<DVector<f64>, RecruitError> {
    if criterion == (Criterion::Polynomial { power: 2.0 }) {
        // Σ aᵢ² is a quadratic objective: clarabel's QP, without the power cones (exact,
        // and better conditioned than the cone of exponent ½ on large models).
        let quadratic = Penalties {
            linear: penalties.linear - 1.0,
            quadratic: penalties.quadratic + 1.0,
        };
        return interior_point(muscles, rhs, Criterion::Linear, upper_bound, quadratic);
    }
    let nm = muscles.ncols();
    let (a, b, cones, n) = conic_constraints(muscles, rhs, criterion, upper_bound);
    let mut q = vec![0.0; n];
    match criterion {
        Criterion::Polynomial { .. } => q[nm..].iter_mut().for_each(|c| *c = 1.0),
        Criterion::MinMax => q[nm] = 1.0,
        _ => q[..nm].iter_mut().for_each(|c| *c = 1.0),
    }
    q[..nm].iter_mut().for_each(|c| *c += penalties.linear);
    // ½ xᵀ P x with P = 2·quadratic on the activities.
    let p = if penalties.quadratic > 0.0 {
        let diagonal: Vec<usize> = (0..nm).collect();
        CscMatrix::new_from_triplets(
            n,
            n,
            diagonal.clone(),
            diagonal,
            vec![2.0 * penalties.quadratic; nm],
        )
    } else {
        CscMatrix::zeros((n, n))
    };
    // Strict tolerances first; a solver that stalls short of them (large, badly scaled
    // models) is run again to clarabel's own, and its point taken when it balances the loads
    // within the bounds (the polynomial criterion's Newton polish then certifies the optimum).
    let mut stalled = String::new();
    for tolerance in [1e-10, 1e-8] {
        let settings = DefaultSettings {
            verbose: false,
            max_iter: 200,
            tol_gap_abs: tolerance,
            tol_gap_rel: tolerance,
            tol_feas: tolerance,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
            .map_err(|e| RecruitError::Failed(e.to_string()))?;
        solver.solve();
        let solution = &solver.solution;
        match solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                return Ok(DVector::from_iterator(
                    nm,
                    solution.x[..nm].iter().map(|&a| a.max(0.0)),
                ));
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(RecruitError::Infeasible);
            }
            status @ (SolverStatus::InsufficientProgress
            | SolverStatus::MaxIterations
            | SolverStatus::NumericalError) => {
                let activities = DVector::from_iterator(
                    nm,
                    solution.x[..nm].iter().map(|&a| {
                        if upper_bound {
                            a.clamp(0.0, 1.0)
                        } else {
                            a.max(0.0)
                        }
                    }),
                );
                let residual = (muscles * &activities - rhs).amax();
                if solution.x.iter().all(|x| x.is_finite())
                    && residual <= 1e-6 * rhs.amax().max(1.0)
                {
                    return Ok(activities);
                }
                stalled = format!("{status:?}");
            }
            status => return Err(RecruitError::Failed(format!("{status:?}"))),
        }
    }
    Err(RecruitError::Failed(stalled))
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
            None,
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
            None,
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
        let bounded = recruit(&reactions, &muscles, &rhs, Criterion::Linear, true, None);
        assert_eq!(bounded.err(), Some(RecruitError::Infeasible));
        let free =
            recruit(&reactions, &muscles, &rhs, Criterion::MinMax, false, None).expect("solved");
        assert!((free.activities[0] - 2.0).abs() < 1e-8);
    }

    /// Started from the multipliers of a neighbouring problem, the dual Newton method lands
    /// on the same optimum as a cold solve.
    #[test]
    fn a_warm_start_gives_the_cold_optimum() {
        let reactions = DMatrix::from_row_slice(3, 1, &[1.0, 0.0, 0.5]);
        let muscles = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 1.0, 0.0, 0.3, 2.0, 1.0, -1.0, 0.5, 0.0, 1.0, 1.0, -0.2],
        );
        let rhs = DVector::from_vec(vec![0.5, 1.0, 0.4]);
        let criterion = Criterion::Polynomial { power: 3.0 };
        let cold = recruit(&reactions, &muscles, &rhs, criterion, true, None).expect("solved");
        let nearby = DVector::from_vec(vec![0.55, 1.05, 0.38]);
        let other = recruit(&reactions, &muscles, &nearby, criterion, true, None).expect("solved");
        let warm = recruit(
            &reactions,
            &muscles,
            &rhs,
            criterion,
            true,
            other.multipliers.as_ref(),
        )
        .expect("solved");
        assert!(cold.multipliers.is_some());
        for i in 0..4 {
            assert!((cold.activities[i] - warm.activities[i]).abs() < 1e-12);
        }
        let balance = &reactions * &warm.reactions + &muscles * &warm.activities - &rhs;
        assert!(balance.amax() < 1e-12, "{balance}");
    }

    /// One muscle alone must carry the first equation at 0.8; the other two share the light
    /// second one. One min/max leaves them anywhere below 0.8; the refinement gives them the
    /// smallest common activity, 0.2 / (1 + 3).
    #[test]
    fn min_max_settles_the_sub_maximal_muscles() {
        let reactions = DMatrix::zeros(2, 0);
        let muscles = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 3.0]);
        let rhs = DVector::from_vec(vec![0.8, 0.2]);
        let out =
            recruit(&reactions, &muscles, &rhs, Criterion::MinMax, true, None).expect("solved");
        assert!((out.activities[0] - 0.8).abs() < 1e-7);
        assert!(
            (out.activities[1] - 0.05).abs() < 1e-7,
            "{}",
            out.activities[1]
        );
        assert!(
            (out.activities[2] - 0.05).abs() < 1e-7,
            "{}",
            out.activities[2]
        );
    }

    /// Two joints, each with an antagonist pair (a kick at the instant the knee moment
    /// changes sign): once the loaded muscles are settled the others are at zero, and
    /// settling those must not ask one of them to balance the round-off of the rest
    /// (it once came out at 1.06).
    #[test]
    fn min_max_leaves_the_unloaded_muscles_at_zero() {
        let reactions = DMatrix::zeros(2, 0);
        let muscles = DMatrix::from_row_slice(
            2,
            4,
            &[
                209.57640854512513,
                -226.7399937277,
                -497.6267804891286,
                211.98541551522447,
                -7.779251637569567,
                8.416345521680867,
                565.3099387806296,
                -240.81795226034043,
            ],
        );
        let rhs = DVector::from_vec(vec![17.37176472643727, -22.66104885756689]);
        let out =
            recruit(&reactions, &muscles, &rhs, Criterion::MinMax, true, None).expect("solved");
        let level = out.activities.max();
        assert!(
            (level - out.activities[3]).abs() < 1e-9,
            "{}",
            out.activities
        );
        assert!(level < 0.1, "{}", out.activities);
        assert!(out.activities[2] < 1e-6, "{}", out.activities);
        let residual = &muscles * &out.activities - &rhs;
        assert!(residual.amax() < 1e-6, "{residual}");
    }
}
