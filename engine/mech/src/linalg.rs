//! Linear algebra the solvers share: a rank-revealing QR that eliminates the reactions, and
//! the least-squares solution of the reactions alone. A leaf: it knows matrices, not systems.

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
}
