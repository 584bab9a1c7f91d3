//! The elimination of the reactions (docs/mechanics.md §5): an orthonormal basis `N` of the
//! loads no reaction carries (`Nᵀ R = 0`), and the reactions that balance a load in the range
//! of `R`.
//!
//! A reaction's column sees the coordinates of the two segments its joint connects (at most 12
//! of StandingModel's 672), so `R` is sparse, and a column-pivoted Householder QR (pivoting on
//! the largest remaining norm) fills it in: its reflectors end up with 300 to 400 entries and
//! the QR took 0.25 s of a 0.6 s recruitment. An LU with partial pivoting by rows, taking the
//! columns in their order, keeps the sparsity: a column's elimination touches only the columns
//! that share its pivot row, and only in the rows where it has entries. With `R = Pᵀ L U`
//! (`L` unit lower trapezoidal, `U` regular), `Nᵀ R = 0` is `Lᵀ P N = 0`: one basis vector per
//! row that no column pivots on, by back substitution through `L`, then made orthonormal
//! (the same span, so the same reduced problem as the QR's basis gives).
//!
//! Where a pivot is small (dependent or nearly dependent reactions, a statically
//! indeterminate set) the rank-revealing QR ([`Elimination`]) decides, as before.

use nalgebra::{DMatrix, DVector};

use super::super::linalg::{Elimination, reactions_for};

/// A pivot below this share of the largest column's norm hands the elimination to the
/// rank-revealing QR: far above the QR's own rank threshold (`1e-10`), so that the LU is
/// used only where the reactions are clearly independent.
const PIVOT_TOLERANCE: f64 = 1e-6;

/// The eliminated reactions of one step.
pub(super) struct Eliminated {
    /// The loads no reaction carries (orthonormal columns).
    pub basis: DMatrix<f64>,
    factor: Factor,
}

enum Factor {
    Lu(SparseLu),
    Qr(Elimination),
}

impl Eliminated {
    /// Eliminates the reactions `r` (one column per reaction).
    pub(super) fn new(r: &DMatrix<f64>) -> Eliminated {
        match SparseLu::new(r) {
            Some(lu) => Eliminated {
                basis: orthonormal(lu.null_basis()),
                factor: Factor::Lu(lu),
            },
            None => {
                let qr = Elimination::new(r);
                Eliminated {
                    basis: qr.null_basis(),
                    factor: Factor::Qr(qr),
                }
            }
        }
    }

    /// The reactions `λ` with `R λ = y`, for the `y` the muscles leave (in the range of `R`
    /// up to round-off): the least-squares solution, as the QR gives it.
    pub(super) fn reactions(&self, r: &DMatrix<f64>, y: &DVector<f64>) -> DVector<f64> {
        match &self.factor {
            Factor::Qr(qr) => reactions_for(qr, r, y),
            Factor::Lu(lu) => {
                // The part of `y` in the range of `R` (what the least-squares solution
                // balances): the basis spans the rest.
                let in_range = y - &self.basis * self.basis.tr_mul(y);
                lu.solve(&in_range)
            }
        }
    }
}

/// `R = Pᵀ L U` by Gaussian elimination with partial pivoting by rows, the columns in their
/// order, in dense storage that is touched only where the entries are.
struct SparseLu {
    rows: usize,
    /// `L`'s multipliers below the pivots (in the rows not yet pivoted at each column) and
    /// `U` in the pivot rows.
    factor: DMatrix<f64>,
    /// The pivot row of each column.
    pivot_rows: Vec<usize>,
    /// For each column, the rows that hold its multipliers.
    multiplier_rows: Vec<Vec<usize>>,
    /// The rows no column pivots on, in order.
    free_rows: Vec<usize>,
}

impl SparseLu {
    /// Factors `r`; `None` when a pivot is small (see [`PIVOT_TOLERANCE`]) or there are more
    /// reactions than rows.
    fn new(r: &DMatrix<f64>) -> Option<SparseLu> {
        let (m, n) = r.shape();
        if n > m {
            return None;
        }
        let largest = (0..n).map(|j| r.column(j).norm()).fold(0.0, f64::max);
        let tolerance = PIVOT_TOLERANCE * largest.max(f64::MIN_POSITIVE);
        let mut factor = r.clone();
        let mut pivoted = vec![false; m];
        let mut pivot_rows = Vec::with_capacity(n);
        let mut multiplier_rows = Vec::with_capacity(n);
        let data = factor.as_mut_slice();
        for k in 0..n {
            let column = &data[k * m..(k + 1) * m];
            let (pivot_row, pivot) = (0..m)
                .filter(|&i| !pivoted[i])
                .map(|i| (i, column[i]))
                .fold((usize::MAX, 0.0_f64), |best, (i, x)| {
                    if x.abs() > best.1.abs() { (i, x) } else { best }
                });
            if pivot_row == usize::MAX || pivot.abs() <= tolerance || !pivot.is_finite() {
                return None;
            }
            pivoted[pivot_row] = true;
            let below: Vec<usize> = (0..m)
                .filter(|&i| !pivoted[i] && column[i] != 0.0)
                .collect();
            for &i in &below {
                data[k * m + i] /= pivot;
            }
            for c in k + 1..n {
                let u = data[c * m + pivot_row];
                if u == 0.0 {
                    continue;
                }
                for &i in &below {
                    data[c * m + i] -= data[k * m + i] * u;
                }
            }
            pivot_rows.push(pivot_row);
            multiplier_rows.push(below);
        }
        let free_rows = (0..m).filter(|&i| !pivoted[i]).collect();
        Some(SparseLu {
            rows: m,
            factor,
            pivot_rows,
            multiplier_rows,
            free_rows,
        })
    }

    /// A basis of the `w` with `Rᵀ w = 0` (not orthonormal): for each free row, `w` is 1 there
    /// and 0 in the other free rows, and `Lᵀ P w = 0` fixes it in the pivot rows, the last
    /// column's first.
    fn null_basis(&self) -> DMatrix<f64> {
        let m = self.rows;
        let data = self.factor.as_slice();
        let mut basis = DMatrix::zeros(m, self.free_rows.len());
        for (j, &free) in self.free_rows.iter().enumerate() {
            let w = &mut basis.as_mut_slice()[j * m..(j + 1) * m];
            w[free] = 1.0;
            for k in (0..self.pivot_rows.len()).rev() {
                let multipliers = &data[k * m..(k + 1) * m];
                let sum: f64 = self.multiplier_rows[k]
                    .iter()
                    .map(|&i| multipliers[i] * w[i])
                    .sum();
                w[self.pivot_rows[k]] = -sum;
            }
        }
        basis
    }

    /// `λ` with `R λ = y` for `y` in the range of `R`.
    fn solve(&self, y: &DVector<f64>) -> DVector<f64> {
        let m = self.rows;
        let n = self.pivot_rows.len();
        let data = self.factor.as_slice();
        let mut w = y.clone();
        let mut z = vec![0.0; n];
        for k in 0..n {
            z[k] = w[self.pivot_rows[k]];
            for &i in &self.multiplier_rows[k] {
                w[i] -= data[k * m + i] * z[k];
            }
        }
        let mut x = DVector::zeros(n);
        for k in (0..n).rev() {
            let row = self.pivot_rows[k];
            let mut s = z[k];
            for c in k + 1..n {
                s -= data[c * m + row] * x[c];
            }
            x[k] = s / data[k * m + row];
        }
        x
    }
}

/// The orthonormal basis of the span of `basis`'s columns (Householder QR, thin).
fn orthonormal(basis: DMatrix<f64>) -> DMatrix<f64> {
    if basis.ncols() == 0 {
        return basis;
    }
    basis.qr().q()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sparse set of reactions with a row no reaction reaches: the basis is orthonormal and
    /// orthogonal to every reaction, and the reactions of a load in their range are exact.
    #[test]
    fn the_lu_basis_and_reactions() {
        let r = DMatrix::from_row_slice(4, 2, &[2.0, 0.0, 1.0, 0.0, 0.0, 3.0, 0.0, 1.0]);
        let eliminated = Eliminated::new(&r);
        assert!(matches!(eliminated.factor, Factor::Lu(_)));
        let n = &eliminated.basis;
        assert_eq!(n.shape(), (4, 2));
        assert!((n.tr_mul(n) - DMatrix::identity(2, 2)).amax() < 1e-14);
        assert!(n.tr_mul(&r).amax() < 1e-14);
        let lambda = DVector::from_vec(vec![0.7, -1.3]);
        let y = &r * &lambda;
        assert!((eliminated.reactions(&r, &y) - lambda).amax() < 1e-14);
    }

    /// Dependent reactions go to the rank-revealing QR.
    #[test]
    fn dependent_reactions_fall_back_to_the_qr() {
        let r = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 1.0, 2.0, 0.0, 0.0]);
        let eliminated = Eliminated::new(&r);
        assert!(matches!(eliminated.factor, Factor::Qr(_)));
        assert_eq!(eliminated.basis.ncols(), 2);
    }
}
