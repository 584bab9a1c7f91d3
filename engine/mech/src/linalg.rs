//! Linear algebra the solvers share: a rank-revealing QR that eliminates the reactions, the
//! least-squares solution of the reactions alone, and the factored optimality system of a
//! least-squares problem with equality constraints (the over-determinate kinematics). A leaf:
//! it knows matrices, not systems.

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};
use nalgebra::{DMatrix, DVector};

/// `R = Q [T; 0] Pᵀ` by Householder reflections with column pivoting on the remaining norms
/// (Businger–Golub), stopped at the numerical rank.
pub(crate) struct Elimination {
    rows: usize,
    /// Householder vectors (`v_k` in rows `k..`) and the triangle `T` above the diagonal.
    factor: DMatrix<f64>,
    betas: Vec<f64>,
    /// The diagonal of `T`.
    diag: Vec<f64>,
    /// Column `k` of the factor is column `perm[k]` of `R`.
    perm: Vec<usize>,
    /// The numerical rank.
    pub rank: usize,
}

impl Elimination {
    /// Factors `r`. Columns whose remaining norm is below `1e-10` of the largest original
    /// column are dependent (a statically indeterminate set of reactions).
    pub(crate) fn new(r: &DMatrix<f64>) -> Elimination {
        let (m, n) = r.shape();
        let mut a = r.clone();
        let mut perm: Vec<usize> = (0..n).collect();
        let largest = (0..n).map(|j| a.column(j).norm()).fold(0.0, f64::max);
        let tolerance = 1e-10 * largest.max(f64::MIN_POSITIVE);
        let mut betas = Vec::new();
        let mut diag = Vec::new();
        let mut rank = 0;
        let data = a.as_mut_slice();
        let mut v = vec![0.0; m];
        for k in 0..m.min(n) {
            // Pivot: the column with the largest remaining norm (recomputed: cheap enough
            // for these sizes, and free of the downdating round-off).
            let remaining = |data: &[f64], j: usize| -> f64 {
                data[j * m + k..(j + 1) * m]
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
                    .sqrt()
            };
            let (j, best) = (k..n)
                .map(|j| (j, remaining(data, j)))
                .fold((k, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
            if best <= tolerance {
                break;
            }
            if j != k {
                for i in 0..m {
                    data.swap(k * m + i, j * m + i);
                }
                perm.swap(k, j);
            }
            // Householder vector of column k below the diagonal.
            let alpha = if data[k * m + k] >= 0.0 { -best } else { best };
            let v = &mut v[..m - k];
            v.copy_from_slice(&data[k * m + k..(k + 1) * m]);
            v[0] -= alpha;
            let vnorm2: f64 = v.iter().map(|x| x * x).sum();
            let beta = if vnorm2 > 0.0 { 2.0 / vnorm2 } else { 0.0 };
            for c in k + 1..n {
                let col = &mut data[c * m + k..(c + 1) * m];
                let s = beta * col.iter().zip(v.iter()).map(|(p, q)| p * q).sum::<f64>();
                for (p, q) in col.iter_mut().zip(v.iter()) {
                    *p -= s * q;
                }
            }
            data[k * m + k..(k + 1) * m].copy_from_slice(v);
            betas.push(beta);
            diag.push(alpha);
            rank = k + 1;
        }
        Elimination {
            rows: m,
            factor: a,
            betas,
            diag,
            perm,
            rank,
        }
    }

    /// The columns left out of the independent set (beyond the rank, in pivot order).
    pub(crate) fn dependent_columns(&self) -> &[usize] {
        &self.perm[self.rank..]
    }

    /// `x ← Qᵀ x`.
    fn apply_qt(&self, x: &mut DVector<f64>) {
        for k in 0..self.betas.len() {
            self.reflect(k, x);
        }
    }

    /// `x ← (I − β v vᵀ) x` with the `k`-th reflection.
    fn reflect(&self, k: usize, x: &mut DVector<f64>) {
        let m = self.rows;
        let v = &self.factor.as_slice()[k * m + k..(k + 1) * m];
        let part = &mut x.as_mut_slice()[k..];
        let s: f64 = self.betas[k] * v.iter().zip(part.iter()).map(|(p, q)| p * q).sum::<f64>();
        for (p, q) in part.iter_mut().zip(v) {
            *p -= s * q;
        }
    }

    /// `x ← Q x`.
    fn apply_q(&self, x: &mut DVector<f64>) {
        for k in (0..self.betas.len()).rev() {
            self.reflect(k, x);
        }
    }

    /// An orthonormal basis (columns) of the loads the reactions cannot carry.
    pub(crate) fn null_basis(&self) -> DMatrix<f64> {
        let m = self.rows;
        let k = m - self.rank;
        let mut basis = DMatrix::zeros(m, k);
        let mut e = DVector::zeros(m);
        for j in 0..k {
            e.fill(0.0);
            e[self.rank + j] = 1.0;
            self.apply_q(&mut e);
            basis.set_column(j, &e);
        }
        basis
    }

    /// Reactions `λ` with `R λ = y` (y in the range of `R`): the basic solution, dependent
    /// reactions at zero. Choice (**I**, docs/mechanics.md is silent on statically indeterminate
    /// reactions): only used when the reactions are independent; see [`reactions_for`].
    fn basic_solution(&self, y: &DVector<f64>) -> DVector<f64> {
        let n = self.perm.len();
        let mut z = y.clone();
        self.apply_qt(&mut z);
        let mut x = vec![0.0; self.rank];
        for k in (0..self.rank).rev() {
            let mut s = z[k];
            for (c, &xc) in x.iter().enumerate().skip(k + 1) {
                s -= self.factor[(k, c)] * xc;
            }
            x[k] = s / self.diag[k];
        }
        let mut out = DVector::zeros(n);
        for (k, &value) in x.iter().enumerate() {
            out[self.perm[k]] = value;
        }
        out
    }
}

/// The reactions balancing `y`: the exact solution when the reactions are independent, the
/// least-squares solution of least norm otherwise (**I**: AnyBody's choice for statically
/// indeterminate reactions is not documented).
pub(crate) fn reactions_for(
    elimination: &Elimination,
    reactions: &DMatrix<f64>,
    y: &DVector<f64>,
) -> DVector<f64> {
    if elimination.rank == reactions.ncols() {
        return elimination.basic_solution(y);
    }
    solve_reactions(reactions, y).0
}

/// Solves `R λ = rhs` for the reactions alone: exactly when square and regular, else the
/// least-squares solution of least norm (**I** for statically indeterminate systems, where
/// AnyBody's choice is not documented). Returns the reactions and the residual norm.
pub(crate) fn solve_reactions(reactions: &DMatrix<f64>, rhs: &DVector<f64>) -> (DVector<f64>, f64) {
    if reactions.ncols() == 0 {
        return (DVector::zeros(0), rhs.norm());
    }
    if reactions.is_square()
        && let Some(x) = reactions.clone().lu().solve(rhs)
    {
        let residual = (reactions * &x - rhs).norm();
        return (x, residual);
    }
    let svd = reactions.clone().svd(true, true);
    let largest = svd.singular_values.max();
    let x = svd
        .solve(rhs, largest * 1e-12)
        .unwrap_or_else(|_| DVector::zeros(reactions.ncols()));
    let residual = (reactions * &x - rhs).norm();
    (x, residual)
}

/// The optimality system of `min ½‖G_s x − b_s‖² + ½ε‖x‖²` subject to `G_h x = b_h` (the rows
/// of `G` split by `hard`), `[[G_sᵀG_s + εI, G_hᵀ], [G_h, 0]]`, factored once for any number of
/// right-hand sides: the Gauss–Newton step of the over-determinate kinematics, then its
/// velocities and accelerations at the same positions. `ε` is `10⁻¹²` of the mean diagonal of
/// `G_sᵀG_s` (at least `10⁻¹²`): it settles the directions no soft row sees.
///
/// The system is solved in the form of the augmented Lagrangian, `K = [[A, G_hᵀ], [G_h, 0]]`
/// with `A = G_sᵀG_s + εI + ρ G_hᵀG_h` (`ρ` the mean diagonal: the same solution, and a first
/// block definite when the rows together fix the coordinates), every solution refined to
/// round-off against `K` itself. A full body's Jacobian is sparse (a joint's rows see two
/// segments; only a centre of mass sees many), and the factors tried are, in order:
///
/// 1. the sparse Cholesky (clarabel's QDLDL, minimum-degree order) of the first block alone
///    with the hard rows penalised, `A + σ G_hᵀG_h` (`σ` = [`PENALTY`] `ρ`): the factor of
///    `[[A, G_hᵀ], [G_h, −I/σ]]` with the multipliers eliminated first, so that it has no
///    multipliers' block (which, eliminated after the coordinates, is dense: the inverse of a
///    connected body's block is). The refinement against `K` removes the `1/σ` at a rate of
///    about `1/σ` over the smallest eigenvalue of `G_h A⁻¹ G_hᵀ`;
/// 2. the sparse LDLᵀ of `K` itself, the coordinates first in minimum-degree order, then the
///    multipliers: every pivot of the first block positive, every one of the second negative
///    when the hard rows are independent;
/// 3. the dense LU with partial pivoting of the plain system,
///
/// each where the one before has a pivot of the wrong sign (dependent hard rows, coordinates
/// the rows do not fix) or its solutions do not refine to the system's round-off.
pub(crate) struct ConstrainedLeastSquares {
    n: usize,
    hard_rows: Vec<usize>,
    soft_rows: Vec<usize>,
    /// The rows of `G`, sparse: `(column, value)`.
    sparse_rows: Vec<Vec<(usize, f64)>>,
    /// `G_sᵀG_s + εI`, upper triangle (dense: 3.6 MB for 672 coordinates), for the dense
    /// fallback.
    normal: DMatrix<f64>,
    /// `G_hᵀG_h`, upper triangle.
    hard_gram: DMatrix<f64>,
    /// `ρ`.
    rho: f64,
    /// `K`'s upper triangle, sparse, for the refinement's residuals.
    upper: CscMatrix<f64>,
    factor: KktFactor,
}

/// The penalty of the hard rows in the first factor tried, relative to `ρ`. The refinement's
/// error contracts by `1/σ` over the smallest eigenvalue of `G_h A⁻¹ G_hᵀ` a step (at most
/// `1/ρ`: about `10⁻⁶` a step where the eigenvalues are near it), and the penalised block's
/// round-off is `σ/ρ` times the first block's, so that the soft rows' directions stay about ten
/// digits above it.
const PENALTY: f64 = 1e6;

enum KktFactor {
    /// The LDLᵀ of `A + σ G_hᵀG_h` (a preconditioner of `K`).
    Penalised {
        ldl: Box<QDLDLFactorisation<f64>>,
        /// Whether `ldl` factors an earlier system (of the previous Newton iterate).
        stale: bool,
    },
    /// The LDLᵀ of `K`.
    Sparse {
        ldl: Box<QDLDLFactorisation<f64>>,
        /// Whether `ldl` factors an earlier system (of the previous Newton iterate), used as
        /// the refinement's preconditioner until it stops refining.
        stale: bool,
    },
    /// The LU of the plain system `[[G_sᵀG_s + εI, G_hᵀ], [G_h, 0]]`.
    Dense(nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>),
    /// No factor left to try: the system is singular.
    None,
}

impl ConstrainedLeastSquares {
    /// The system of `jac`, solved with the sparse factors of `previous` (the system of an
    /// earlier iterate, with the same rows) while they refine its solutions to round-off, and
    /// factored afresh when they no longer do: late Newton iterates move the Jacobian too
    /// little to need new factors. The solutions are those of the new system either way.
    /// `previous` itself when its Jacobian is `jac`.
    pub(crate) fn reusing(
        jac: &DMatrix<f64>,
        hard: &[bool],
        previous: Option<ConstrainedLeastSquares>,
    ) -> Option<ConstrainedLeastSquares> {
        let (m, n) = jac.shape();
        let hard_rows: Vec<usize> = (0..m).filter(|&r| hard[r]).collect();
        let soft_rows: Vec<usize> = (0..m).filter(|&r| !hard[r]).collect();
        let sparse_rows: Vec<Vec<(usize, f64)>> = (0..m)
            .map(|r| {
                (0..n)
                    .filter_map(|c| {
                        let v = jac[(r, c)];
                        (v != 0.0).then_some((c, v))
                    })
                    .collect()
            })
            .collect();
        if let Some(old) = &previous
            && old.hard_rows == hard_rows
            && old.sparse_rows == sparse_rows
            && !matches!(old.factor, KktFactor::None)
        {
            // The same Jacobian (the velocities' and accelerations' solves at the positions
            // Newton found): the same system, factors and all.
            return previous;
        }
        // G_sᵀG_s and G_hᵀG_h, upper triangles, accumulated densely from the sparse rows.
        let gram = |rows: &[usize]| {
            let mut gram = DMatrix::<f64>::zeros(n, n);
            for &r in rows {
                let row = &sparse_rows[r];
                for &(i, vi) in row {
                    for &(j, vj) in row {
                        if i <= j {
                            gram[(i, j)] += vi * vj;
                        }
                    }
                }
            }
            gram
        };
        let mut normal = gram(&soft_rows);
        let hard_gram = gram(&hard_rows);
        let scale = (normal.trace() / n.max(1) as f64).max(1.0);
        for i in 0..n {
            normal[(i, i)] += 1e-12 * scale;
        }
        let mut solver = ConstrainedLeastSquares {
            n,
            hard_rows,
            soft_rows,
            sparse_rows,
            normal,
            hard_gram,
            rho: scale,
            upper: CscMatrix::zeros((0, 0)),
            factor: KktFactor::None,
        };
        // The augmented Lagrangian: `ρ G_hᵀG_h` added to the first block (and `ρ G_hᵀb_h` to
        // its right-hand side) changes no solution, as `G_h x = b_h` holds there, and makes
        // the block definite wherever the rows together fix the coordinates: its pivots are
        // then of the size of the rows, not of the ridge.
        solver.upper = solver.upper_blocks(scale).0;
        let same_rows =
            |old: &ConstrainedLeastSquares| old.n == solver.n && old.hard_rows == solver.hard_rows;
        if let Some(old) = previous.filter(same_rows) {
            match old.factor {
                KktFactor::Penalised { ldl, .. } => {
                    solver.factor = KktFactor::Penalised { ldl, stale: true };
                    return Some(solver);
                }
                KktFactor::Sparse { ldl, .. } => {
                    solver.factor = KktFactor::Sparse { ldl, stale: true };
                    return Some(solver);
                }
                KktFactor::Dense(_) | KktFactor::None => {}
            }
        }
        solver.factor = solver.penalised_factor();
        if matches!(solver.factor, KktFactor::None) {
            return None;
        }
        Some(solver)
    }

    /// The upper triangle of `K` with `G_sᵀG_s + εI + weight · G_hᵀG_h` as its first block, and
    /// of that first block alone, sparse.
    fn upper_blocks(&self, weight: f64) -> (CscMatrix<f64>, CscMatrix<f64>) {
        let n = self.n;
        let h = self.hard_rows.len();
        let mut colptr = Vec::with_capacity(n + h + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..n {
            for i in 0..=j {
                let v = self.normal[(i, j)] + weight * self.hard_gram[(i, j)];
                if v != 0.0 || i == j {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        let first_block = CscMatrix::new(n, n, colptr.clone(), rowval.clone(), nzval.clone());
        for (k, &r) in self.hard_rows.iter().enumerate() {
            for &(i, v) in &self.sparse_rows[r] {
                rowval.push(i);
                nzval.push(v);
            }
            rowval.push(n + k);
            nzval.push(0.0);
            colptr.push(rowval.len());
        }
        let upper = CscMatrix::new(n + h, n + h, colptr, rowval, nzval);
        (upper, first_block)
    }

    /// The first factor to try on this system (the penalised block's), or the next one.
    fn penalised_factor(&self) -> KktFactor {
        let ldl = crate::timing::timed(crate::timing::Phase::Factorisation, || {
            let (_, penalised) = self.upper_blocks(self.rho * (1.0 + PENALTY));
            QDLDLFactorisation::new(&penalised, None).ok()
        });
        match ldl {
            Some(ldl) if ldl.positive_inertia() == self.n => KktFactor::Penalised {
                ldl: Box::new(ldl),
                stale: false,
            },
            _ => self.sparse_factor(),
        }
    }

    /// The sparse LDLᵀ of `K`, or the dense LU when it fails.
    fn sparse_factor(&self) -> KktFactor {
        let ldl = crate::timing::timed(crate::timing::Phase::Factorisation, || {
            self.sparse_factor_untimed()
        });
        match ldl {
            Some(ldl) => KktFactor::Sparse { ldl, stale: false },
            None => self.dense_factor(),
        }
    }

    fn sparse_factor_untimed(&self) -> Option<Box<QDLDLFactorisation<f64>>> {
        let (n, h) = (self.n, self.hard_rows.len());
        let (upper, first_block) = self.upper_blocks(self.rho);
        // The coordinates' minimum-degree order, from a symbolic factorisation of their block.
        let symbolic = QDLDLSettings {
            logical: true,
            ..QDLDLSettings::default()
        };
        let order = QDLDLFactorisation::new(&first_block, Some(symbolic))
            .ok()?
            .perm;
        let settings = QDLDLSettings {
            perm: Some(order.into_iter().chain(n..n + h).collect()),
            Dsigns: Some(
                std::iter::repeat_n(1, n)
                    .chain(std::iter::repeat_n(-1, h))
                    .collect(),
            ),
            regularize_enable: false,
            ..QDLDLSettings::default()
        };
        let ldl = Box::new(QDLDLFactorisation::new(&upper, Some(settings)).ok()?);
        (ldl.positive_inertia() == n).then_some(ldl)
    }

    /// The dense LU of the whole plain system.
    fn dense_factor(&self) -> KktFactor {
        crate::timing::timed(crate::timing::Phase::Factorisation, || {
            self.dense_factor_untimed()
        })
    }

    fn dense_factor_untimed(&self) -> KktFactor {
        let (n, normal) = (self.n, &self.normal);
        let h = self.hard_rows.len();
        let mut kkt = DMatrix::zeros(n + h, n + h);
        for j in 0..n {
            for i in 0..=j {
                kkt[(i, j)] = normal[(i, j)];
                kkt[(j, i)] = normal[(i, j)];
            }
        }
        for (k, &r) in self.hard_rows.iter().enumerate() {
            for &(i, v) in &self.sparse_rows[r] {
                kkt[(n + k, i)] = v;
                kkt[(i, n + k)] = v;
            }
        }
        let lu = kkt.lu();
        if lu.is_invertible() {
            KktFactor::Dense(lu)
        } else {
            KktFactor::None
        }
    }

    /// The factor to try after the current one failed to solve: this system's own where the
    /// current one is an earlier system's, else the next kind.
    fn next_factor(&self) -> KktFactor {
        match self.factor {
            KktFactor::Penalised { stale: true, .. } => self.penalised_factor(),
            KktFactor::Penalised { stale: false, .. } | KktFactor::Sparse { stale: true, .. } => {
                self.sparse_factor()
            }
            KktFactor::Sparse { stale: false, .. } => self.dense_factor(),
            KktFactor::Dense(_) | KktFactor::None => KktFactor::None,
        }
    }

    /// The solution `x` for the right-hand sides `rhs` of the rows (`b_s` and `b_h` in the
    /// rows' order); `None` when the system is singular.
    pub(crate) fn solve(&mut self, rhs: &DVector<f64>) -> Option<DVector<f64>> {
        let n = self.n;
        let h = self.hard_rows.len();
        let mut right = DVector::zeros(n + h);
        for &r in &self.soft_rows {
            for &(i, v) in &self.sparse_rows[r] {
                right[i] += rhs[r] * v;
            }
        }
        for (k, &r) in self.hard_rows.iter().enumerate() {
            right[n + k] = rhs[r];
        }
        let mut augmented = right.clone();
        for (k, &r) in self.hard_rows.iter().enumerate() {
            for &(i, v) in &self.sparse_rows[r] {
                augmented[i] += self.rho * v * right[n + k];
            }
        }
        loop {
            if let Some(solution) = self.solve_with_factor(&right, &augmented) {
                return Some(solution.rows(0, n).into_owned());
            }
            self.factor = self.next_factor();
            if matches!(self.factor, KktFactor::None) {
                return None;
            }
        }
    }

    /// The solution by the current factor: the plain system's right-hand side `right` for the
    /// dense LU, the augmented one for the others; `None` when it does not refine.
    fn solve_with_factor(
        &mut self,
        right: &DVector<f64>,
        augmented: &DVector<f64>,
    ) -> Option<DVector<f64>> {
        let n = self.n;
        let sigma = self.rho * PENALTY;
        let (hard_rows, sparse_rows) = (&self.hard_rows, &self.sparse_rows);
        match &mut self.factor {
            KktFactor::Penalised { ldl, stale } => {
                // `[[A, G_hᵀ], [G_h, −I/σ]]⁻¹ [r₁; r₂]`: `(A + σ G_hᵀG_h) x₁ = r₁ + σ G_hᵀ r₂`,
                // then `x₂ = σ (G_h x₁ − r₂)`.
                let mut precondition = |r: &mut [f64]| {
                    let (first, second) = r.split_at_mut(n);
                    for (k, &row) in hard_rows.iter().enumerate() {
                        for &(i, v) in &sparse_rows[row] {
                            first[i] += sigma * v * second[k];
                        }
                    }
                    ldl.solve(first);
                    for (k, &row) in hard_rows.iter().enumerate() {
                        let product: f64 =
                            sparse_rows[row].iter().map(|&(i, v)| v * first[i]).sum();
                        second[k] = sigma * (product - second[k]);
                    }
                };
                refined(&mut precondition, &self.upper, augmented, *stale)
            }
            KktFactor::Sparse { ldl, stale } => refined(
                &mut |r: &mut [f64]| ldl.solve(r),
                &self.upper,
                augmented,
                *stale,
            ),
            KktFactor::Dense(lu) => lu.solve(right),
            KktFactor::None => None,
        }
    }
}

/// The solution of `K x = right` (`K`'s upper triangle `upper`) by `precondition`, which
/// solves a nearby system in place (of an earlier iterate when `stale`), with up to three (ten)
/// steps of iterative refinement; `None` when it does not refine to `10⁻¹¹` of the right-hand
/// side's scale (it stops at `10⁻¹⁴`, or where a step gains less than half).
fn refined(
    precondition: &mut dyn FnMut(&mut [f64]),
    upper: &CscMatrix<f64>,
    right: &DVector<f64>,
    stale: bool,
) -> Option<DVector<f64>> {
    let mut x = right.clone();
    precondition(x.as_mut_slice());
    let target = 1e-14 * right.amax().max(f64::MIN_POSITIVE);
    let mut last = f64::INFINITY;
    // Factors of an earlier system refine more slowly: up to ten steps, each gaining half.
    let steps = if stale { 10 } else { 3 };
    for _ in 0..steps {
        let mut residual = right - symmetric_product(upper, &x);
        let size = residual.amax();
        if !size.is_finite() {
            return None;
        }
        if size <= target || size >= 0.5 * last {
            return (size <= 1e3 * target).then_some(x);
        }
        last = size;
        precondition(residual.as_mut_slice());
        x += residual;
    }
    let size = (right - symmetric_product(upper, &x)).amax();
    (size <= 1e3 * target).then_some(x)
}

/// `K x` for the symmetric `K` whose upper triangle is `upper`.
fn symmetric_product(upper: &CscMatrix<f64>, x: &DVector<f64>) -> DVector<f64> {
    let mut y = DVector::zeros(x.len());
    for j in 0..upper.n {
        for p in upper.colptr[j]..upper.colptr[j + 1] {
            let (i, v) = (upper.rowval[p], upper.nzval[p]);
            y[i] += v * x[j];
            if i != j {
                y[j] += v * x[i];
            }
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dependent reactions (two equal columns) are found, and the loads they leave to the
    /// muscles are the complement of their common column.
    #[test]
    fn the_elimination_reveals_the_rank() {
        let reactions =
            DMatrix::from_row_slice(3, 3, &[1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let elimination = Elimination::new(&reactions);
        assert_eq!(elimination.rank, 2);
        let basis = elimination.null_basis();
        assert_eq!(basis.ncols(), 1);
        assert!((basis[(2, 0)].abs() - 1.0).abs() < 1e-15);
        assert!((basis.transpose() * &reactions).amax() < 1e-15);
    }

    /// `min ½‖G_s x − b_s‖²` subject to `G_h x = b_h` by the plain optimality system, densely.
    fn dense_solution(jac: &DMatrix<f64>, hard: &[bool], rhs: &DVector<f64>) -> DVector<f64> {
        let n = jac.ncols();
        let hard_rows: Vec<usize> = (0..jac.nrows()).filter(|&r| hard[r]).collect();
        let h = hard_rows.len();
        let mut kkt = DMatrix::zeros(n + h, n + h);
        let mut right = DVector::zeros(n + h);
        for r in (0..jac.nrows()).filter(|&r| !hard[r]) {
            let row = jac.row(r);
            for i in 0..n {
                right[i] += row[i] * rhs[r];
                for j in 0..n {
                    kkt[(i, j)] += row[i] * row[j];
                }
            }
        }
        for (k, &r) in hard_rows.iter().enumerate() {
            for i in 0..n {
                kkt[(n + k, i)] = jac[(r, i)];
                kkt[(i, n + k)] = jac[(r, i)];
            }
            right[n + k] = rhs[r];
        }
        let solution = kkt.lu().solve(&right).expect("a regular test system");
        solution.rows(0, n).into_owned()
    }

    /// Two hard rows, five soft ones that disagree with them: the penalised block's factor
    /// is the one used, and its refined solution is the optimality system's to round-off;
    /// a second right-hand side (the velocities after the positions) uses the same factor.
    #[test]
    fn the_penalised_factor_gives_the_constrained_least_squares_solution() {
        let jac = DMatrix::from_row_slice(
            7,
            4,
            &[
                1.0, 1.0, 0.0, 0.0, // hard
                0.0, 0.0, 1.0, -1.0, // hard
                1.0, 0.0, 0.0, 0.0, //
                0.0, 1.0, 0.0, 0.0, //
                0.0, 0.0, 1.0, 0.0, //
                0.0, 0.0, 0.0, 2.0, //
                1.0, 0.0, 1.0, 0.0, //
            ],
        );
        let hard = [true, true, false, false, false, false, false];
        let mut solver = ConstrainedLeastSquares::reusing(&jac, &hard, None).expect("regular");
        assert!(matches!(
            solver.factor,
            KktFactor::Penalised { stale: false, .. }
        ));
        for rhs in [
            DVector::from_vec(vec![1.0, 0.5, 0.3, 0.2, 1.0, 0.0, 2.0]),
            DVector::from_vec(vec![-2.0, 0.0, 1.0, -1.0, 0.5, 3.0, 0.0]),
        ] {
            let x = solver.solve(&rhs).expect("solvable");
            let expected = dense_solution(&jac, &hard, &rhs);
            assert!((&x - &expected).amax() < 1e-12, "{x} against {expected}");
            assert!((x[0] + x[1] - rhs[0]).abs() < 1e-13);
            assert!((x[2] - x[3] - rhs[1]).abs() < 1e-13);
        }
        assert!(matches!(solver.factor, KktFactor::Penalised { .. }));
        // The same Jacobian again (the velocities' solve at the positions found): the same
        // solver, factors and all.
        let again = ConstrainedLeastSquares::reusing(&jac, &hard, Some(solver)).expect("regular");
        assert!(matches!(
            again.factor,
            KktFactor::Penalised { stale: false, .. }
        ));
    }

    /// A nearby Jacobian reuses the earlier factors as the refinement's preconditioner, and
    /// still gives its own system's solution.
    #[test]
    fn earlier_factors_precondition_a_nearby_system() {
        let at = |shift: f64| {
            DMatrix::from_row_slice(
                4,
                3,
                &[
                    1.0,
                    shift,
                    0.0, // hard
                    1.0,
                    0.0,
                    0.0, //
                    0.0,
                    1.0,
                    0.0, //
                    0.0,
                    1.0,
                    1.0 + shift, //
                ],
            )
        };
        let hard = [true, false, false, false];
        let rhs = DVector::from_vec(vec![0.5, 1.0, 2.0, -1.0]);
        let first = ConstrainedLeastSquares::reusing(&at(0.0), &hard, None).expect("regular");
        let mut nearby =
            ConstrainedLeastSquares::reusing(&at(1e-3), &hard, Some(first)).expect("regular");
        assert!(matches!(
            nearby.factor,
            KktFactor::Penalised { stale: true, .. }
        ));
        let x = nearby.solve(&rhs).expect("solvable");
        let expected = dense_solution(&at(1e-3), &hard, &rhs);
        // The refinement's acceptance: residuals of 1e-11 of the right-hand side.
        assert!((&x - &expected).amax() < 1e-10, "{x} against {expected}");
    }

    /// Conflicting hard rows have no solution: every factor fails, and the solve says so.
    #[test]
    fn conflicting_hard_rows_have_no_solution() {
        let jac = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
        let hard = [true, true, false];
        let rhs = DVector::from_vec(vec![1.0, 2.0, 0.0]);
        let solved = ConstrainedLeastSquares::reusing(&jac, &hard, None)
            .and_then(|mut solver| solver.solve(&rhs));
        assert!(solved.is_none());
    }
}
