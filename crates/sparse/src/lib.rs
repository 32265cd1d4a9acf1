//! The sparse matrix type of motile: compressed sparse columns (faer's layout, 32-bit
//! [`Index`]es) whose **pattern is shared** between matrices through an [`Arc`].
//!
//! Every matrix assembled on a space — mass, stiffness, the systems `3M + 2τK` a time stepper
//! forms — has the same sparsity pattern. faer's owned `SparseColMat` keeps its own copy of the
//! pattern (`col_ptr` and `row_idx`), so on the r = 9 disk (11.8 million nonzeros) every new
//! matrix would copy ~50 MB (~100 MB with `usize` indices). A [`SparseMatrix`] holds its values
//! and a reference-counted pattern instead: creating a matrix on an existing pattern allocates
//! only its values, cloning a matrix copies only its values, and checking that two matrices are
//! on the same pattern is a pointer comparison ([`SparseMatrix::shares_pattern`]) before
//! falling back to comparing the index arrays ([`SparseMatrix::same_pattern`]).
//!
//! All of faer's sparse algorithms take views; [`SparseMatrix::as_ref`] and
//! [`SparseMatrix::symbolic`] give them without copying.
//!
//! ```
//! use motile_sparse::{SparseMatrix, Triplet};
//! let a = SparseMatrix::try_new_from_triplets(
//!     2,
//!     2,
//!     &[Triplet::new(0, 0, 2.0), Triplet::new(1, 0, -1.0), Triplet::new(1, 1, 2.0)],
//! )?;
//! let mut b = a.zeros_like();
//! assert!(b.shares_pattern(&a));
//! b.val_mut().copy_from_slice(a.val());
//! assert_eq!(b.as_ref().to_dense(), a.as_ref().to_dense());
//! # Ok::<(), motile_sparse::SparseError>(())
//! ```

use std::sync::Arc;

/// The faer crate this matrix type is built on (re-exported so that a user calls faer's
/// algorithms — `as_ref().sp_lu()`, the views, [`Triplet`] — with the version motile uses,
/// without depending on faer itself).
pub use faer;
pub use faer::sparse::{
    SparseColMat, SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef, Triplet,
};

/// The index type of column pointers and row indices: 32 bits, half the memory of `usize`
/// (on the r = 9 disk the row indices of a pattern take 47 MB rather than 94 MB), which
/// limits a matrix to `u32::MAX` stored entries and dimensions.
pub type Index = u32;

/// The pattern of a [`SparseMatrix`]: faer's symbolic compressed-column structure.
pub type Pattern = SymbolicSparseColMat<Index>;

/// Errors of constructing a [`SparseMatrix`] or multiplying by one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SparseError {
    /// The value array does not have one entry per stored index of the pattern.
    #[error("{found} values for a pattern with {expected} stored entries")]
    ValueCount {
        /// Stored entries of the pattern.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// Triplets out of bounds, or too many entries.
    #[error("invalid triplets: {reason}")]
    Triplets {
        /// faer's description.
        reason: String,
    },
    /// A vector does not have the length a product with the matrix needs.
    #[error("{what} has length {found}, expected {expected}")]
    Dimension {
        /// `"x"` (the columns) or `"y"` (the rows) of `y = A x`.
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// Its length.
        found: usize,
    },
}

/// A sparse matrix in compressed sparse columns with a shared pattern; see the crate docs.
#[derive(Clone)]
pub struct SparseMatrix {
    pattern: Arc<Pattern>,
    val: Vec<f64>,
}

impl std::fmt::Debug for SparseMatrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseMatrix")
            .field("nrows", &self.nrows())
            .field("ncols", &self.ncols())
            .field("nnz", &self.val.len())
            .finish_non_exhaustive()
    }
}

impl SparseMatrix {
    /// A matrix with the given pattern and values (one per stored entry, in the pattern's order).
    ///
    /// # Errors
    /// [`SparseError::ValueCount`] if `val` has the wrong length.
    pub fn new(pattern: Arc<Pattern>, val: Vec<f64>) -> Result<Self, SparseError> {
        let expected = pattern.row_idx().len();
        if val.len() != expected {
            return Err(SparseError::ValueCount {
                expected,
                found: val.len(),
            });
        }
        Ok(Self { pattern, val })
    }

    /// The zero matrix on `pattern` (every stored entry 0).
    pub fn zeros(pattern: Arc<Pattern>) -> Self {
        let val = vec![0.0; pattern.row_idx().len()];
        Self { pattern, val }
    }

    /// The zero matrix on this matrix's pattern (shared, not copied).
    pub fn zeros_like(&self) -> Self {
        Self::zeros(Arc::clone(&self.pattern))
    }

    /// A matrix from `(row, col, value)` triplets; duplicates are summed.
    ///
    /// # Errors
    /// [`SparseError::Triplets`] for an index out of bounds or too many entries.
    pub fn try_new_from_triplets(
        nrows: usize,
        ncols: usize,
        triplets: &[Triplet<usize, usize, f64>],
    ) -> Result<Self, SparseError> {
        let narrow = |i: usize| {
            Index::try_from(i).map_err(|_| SparseError::Triplets {
                reason: format!("index {i} exceeds the 32-bit index range"),
            })
        };
        let triplets = triplets
            .iter()
            .map(|t| Ok(Triplet::new(narrow(t.row)?, narrow(t.col)?, t.val)))
            .collect::<Result<Vec<_>, SparseError>>()?;
        SparseColMat::try_new_from_triplets(nrows, ncols, &triplets)
            .map(Self::from)
            .map_err(|e| SparseError::Triplets {
                reason: format!("{e:?}"),
            })
    }

    /// Number of rows.
    #[inline]
    pub fn nrows(&self) -> usize {
        self.pattern.nrows()
    }
    /// Number of columns.
    #[inline]
    pub fn ncols(&self) -> usize {
        self.pattern.ncols()
    }
    /// Number of stored entries.
    #[inline]
    pub fn nnz(&self) -> usize {
        self.val.len()
    }
    /// The values, in the order of the pattern's row indices.
    #[inline]
    pub fn val(&self) -> &[f64] {
        &self.val
    }
    /// The values, mutable (the pattern cannot change).
    #[inline]
    pub fn val_mut(&mut self) -> &mut [f64] {
        &mut self.val
    }
    /// The shared pattern.
    #[inline]
    pub fn pattern(&self) -> &Arc<Pattern> {
        &self.pattern
    }
    /// A view of the pattern (column pointers and row indices).
    #[inline]
    pub fn symbolic(&self) -> SymbolicSparseColMatRef<'_, Index> {
        Pattern::as_ref(&self.pattern)
    }
    /// A faer view of the matrix, for faer's algorithms.
    #[inline]
    pub fn as_ref(&self) -> SparseColMatRef<'_, Index, f64> {
        SparseColMatRef::new(Pattern::as_ref(&self.pattern), &self.val)
    }

    /// Whether both matrices hold the same pattern object (a pointer comparison).
    #[inline]
    pub fn shares_pattern(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.pattern, &other.pattern)
    }

    /// Whether both matrices have the same dimensions and stored pattern: a pointer comparison
    /// when they share it, else a comparison of the index arrays ([`same_pattern`]).
    pub fn same_pattern(&self, other: &Self) -> bool {
        same_pattern(&self.pattern, &other.pattern)
    }

    /// Whether the matrix is square and exactly symmetric: every stored `a_ij` has a stored
    /// `a_ji` with the same value (compared with `==`, so a NaN makes it unsymmetric). One pass
    /// over the entries with `n` indices of scratch; columns whose rows are not sorted make it
    /// answer `false` (conservatively).
    ///
    /// A symmetric matrix in compressed columns is also its own compressed-row form, so
    /// `y = A x` can be formed row by row as independent dot products (gathers) instead of
    /// scattering each column.
    pub fn is_symmetric(&self) -> bool {
        let n = self.nrows();
        if self.ncols() != n {
            return false;
        }
        let sym = self.symbolic();
        let (rows, val) = (sym.row_idx(), &self.val);
        // next[i]: the first entry of column i not yet matched with its mirror image. Columns
        // are visited in order, so the entries of column i above the diagonal (rows j < i)
        // are matched in increasing j, from the front of the column.
        let mut next: Vec<usize> = (0..n).map(|i| sym.col_range(i).start).collect();
        for j in 0..n {
            let end = sym.col_range(j).end;
            for k in next[j]..end {
                let i = rows[k] as usize;
                if i == j {
                    continue;
                }
                // Unmatched rows above the diagonal (or unsorted rows): no mirror entry.
                if i < j {
                    return false;
                }
                let p = next[i];
                if p >= sym.col_range(i).end || rows[p] as usize != j || val[p] != val[k] {
                    return false;
                }
                next[i] = p + 1;
            }
        }
        true
    }

    /// The first pair `(i, j)` (by column `j`, then row `i`) where `a_ij` and `a_ji` differ by
    /// more than `rel_tol · √(|a_ii| |a_jj|)`, a missing entry counting as zero and any NaN as a
    /// difference; `None` if the matrix is symmetric to that tolerance. A non-square matrix
    /// gives `Some((nrows, ncols))`.
    ///
    /// The scale is that of a symmetric positive definite matrix, whose entries satisfy
    /// `|a_ij| ≤ √(a_ii a_jj)`: a matrix assembled from symmetric element matrices whose mirror
    /// entries were rounded differently passes with `rel_tol` around `1e-12`, while a
    /// non-symmetric operator (advection, a transposed block) does not. One pass over the
    /// entries, each mirror found by binary search in its column.
    ///
    /// ```
    /// use motile_sparse::{SparseMatrix, Triplet};
    /// let t = |v| [Triplet::new(0, 0, 4.0), Triplet::new(1, 0, 1.0),
    ///              Triplet::new(0, 1, v), Triplet::new(1, 1, 4.0)];
    /// let sym = SparseMatrix::try_new_from_triplets(2, 2, &t(1.0 + 1e-15))?;
    /// assert_eq!(sym.first_asymmetry(1e-12), None);
    /// let adv = SparseMatrix::try_new_from_triplets(2, 2, &t(3.0))?;
    /// assert_eq!(adv.first_asymmetry(1e-12), Some((1, 0)));
    /// # Ok::<(), motile_sparse::SparseError>(())
    /// ```
    pub fn first_asymmetry(&self, rel_tol: f64) -> Option<(usize, usize)> {
        let n = self.nrows();
        if self.ncols() != n {
            return Some((n, self.ncols()));
        }
        let sym = self.symbolic();
        let (rows, val) = (sym.row_idx(), &self.val);
        let entry = |i: usize, j: usize| -> f64 {
            let range = sym.col_range(j);
            let col = &rows[range.clone()];
            let found = col
                .binary_search(&(i as Index))
                .ok()
                .filter(|&p| col[p] as usize == i)
                .or_else(|| col.iter().position(|&r| r as usize == i));
            found.map_or(0.0, |p| val[range.start + p])
        };
        let diag: Vec<f64> = (0..n).map(|i| entry(i, i).abs()).collect();
        for j in 0..n {
            let range = sym.col_range(j);
            for (&i, &a_ij) in rows[range.clone()].iter().zip(&val[range]) {
                let i = i as usize;
                if i == j {
                    continue;
                }
                let a_ji = entry(j, i);
                let ok = (a_ij - a_ji).abs() <= rel_tol * (diag[i] * diag[j]).sqrt();
                if !ok {
                    return Some((i, j));
                }
            }
        }
        None
    }

    /// The row sums `A𝟙` (for a mass matrix, `∫ φ_i`: the lumped mass). Each is summed over its
    /// row in increasing column order, so for a symmetric matrix it equals the column sum
    /// bit for bit.
    pub fn row_sums(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.nrows()];
        let sym = self.symbolic();
        for j in 0..self.ncols() {
            let range = sym.col_range(j);
            for (&i, &v) in sym.row_idx()[range.clone()].iter().zip(&self.val[range]) {
                out[i as usize] += v;
            }
        }
        out
    }

    /// `y = A x` (overwritten): residuals `b − A u`, energies `uᵀ K u`, explicit operators.
    /// Serial, column by column, so the result is the same in every run.
    ///
    /// # Errors
    /// [`SparseError::Dimension`] unless `x` has one entry per column and `y` one per row.
    ///
    /// # Examples
    /// ```
    /// use motile_sparse::{SparseMatrix, Triplet};
    /// let a = SparseMatrix::try_new_from_triplets(
    ///     2, 2, &[Triplet::new(0, 0, 2.0), Triplet::new(1, 0, -1.0), Triplet::new(1, 1, 2.0)])?;
    /// let mut y = [0.0; 2];
    /// a.mul_vec_into(&[1.0, 1.0], &mut y)?;
    /// assert_eq!(y, [2.0, 1.0]);
    /// # Ok::<(), motile_sparse::SparseError>(())
    /// ```
    pub fn mul_vec_into(&self, x: &[f64], y: &mut [f64]) -> Result<(), SparseError> {
        for (what, expected, found) in [("x", self.ncols(), x.len()), ("y", self.nrows(), y.len())]
        {
            if found != expected {
                return Err(SparseError::Dimension {
                    what,
                    expected,
                    found,
                });
            }
        }
        y.fill(0.0);
        let sym = self.symbolic();
        for (j, &xj) in x.iter().enumerate() {
            let range = sym.col_range(j);
            for (&i, &v) in sym.row_idx()[range.clone()].iter().zip(&self.val[range]) {
                y[i as usize] += v * xj;
            }
        }
        Ok(())
    }

    /// `A x` as a new vector; see [`SparseMatrix::mul_vec_into`].
    ///
    /// # Errors
    /// As [`SparseMatrix::mul_vec_into`].
    pub fn mul_vec(&self, x: &[f64]) -> Result<Vec<f64>, SparseError> {
        let mut y = vec![0.0; self.nrows()];
        self.mul_vec_into(x, &mut y)?;
        Ok(y)
    }

    /// An owned faer matrix (copies the pattern).
    pub fn to_faer(&self) -> SparseColMat<Index, f64> {
        SparseColMat::new((*self.pattern).clone(), self.val.clone())
    }
}

/// Whether two patterns are equal: the same object (a pointer comparison), or equal dimensions
/// and index arrays.
pub fn same_pattern(a: &Arc<Pattern>, b: &Arc<Pattern>) -> bool {
    Arc::ptr_eq(a, b)
        || a.nrows() == b.nrows()
            && a.ncols() == b.ncols()
            && a.col_ptr() == b.col_ptr()
            && a.row_idx() == b.row_idx()
            && a.col_nnz() == b.col_nnz()
}

impl From<SparseColMat<Index, f64>> for SparseMatrix {
    fn from(m: SparseColMat<Index, f64>) -> Self {
        let (pattern, val) = m.into_parts();
        Self {
            pattern: Arc::new(pattern),
            val,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tridiag(n: usize) -> SparseMatrix {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0));
            if i + 1 < n {
                t.push(Triplet::new(i + 1, i, -1.0));
                t.push(Triplet::new(i, i + 1, -1.0));
            }
        }
        SparseMatrix::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn shared_and_equal_patterns() {
        let a = tridiag(5);
        let b = a.zeros_like();
        assert!(b.shares_pattern(&a) && b.same_pattern(&a));
        assert!(b.val().iter().all(|&v| v == 0.0));
        let c = tridiag(5);
        assert!(!c.shares_pattern(&a) && c.same_pattern(&a));
        assert!(!tridiag(4).same_pattern(&a));
        let clone = a.clone();
        assert!(clone.shares_pattern(&a));
        assert_eq!(a.to_faer().to_dense(), a.as_ref().to_dense());
        assert_eq!(a.nnz(), 13);
        // Values in column order: column 0 holds rows 0 and 1, column 1 rows 0, 1 and 2.
        assert_eq!(a.val()[..5], [2.0, -1.0, -1.0, 2.0, -1.0]);
        assert_eq!(
            format!("{a:?}"),
            "SparseMatrix { nrows: 5, ncols: 5, nnz: 13, .. }"
        );
        // Same dimensions, other column pointers; same column pointers, other row indices.
        let diag = |n: usize| {
            let t: Vec<_> = (0..n).map(|i| Triplet::new(i, i, 1.0)).collect();
            SparseMatrix::try_new_from_triplets(n, n, &t).unwrap()
        };
        assert!(!diag(5).same_pattern(&a) && !a.same_pattern(&diag(5)));
        let swap = [Triplet::new(1, 0, 1.0), Triplet::new(0, 1, 1.0)];
        let swap = SparseMatrix::try_new_from_triplets(2, 2, &swap).unwrap();
        assert_eq!(swap.symbolic().col_ptr(), diag(2).symbolic().col_ptr());
        assert!(!swap.same_pattern(&diag(2)));
        assert!(diag(2).same_pattern(&diag(2)));
    }

    #[test]
    fn row_sums() {
        // Rows of the tridiagonal matrix sum to 1, 0, …, 0, 1; an unsymmetric 2×3 matrix
        // [[1, 0, 2], [3, 4, 0]] gives [3, 7].
        assert_eq!(tridiag(4).row_sums(), vec![1.0, 0.0, 0.0, 1.0]);
        let t = [
            Triplet::new(0, 0, 1.0),
            Triplet::new(1, 0, 3.0),
            Triplet::new(1, 1, 4.0),
            Triplet::new(0, 2, 2.0),
        ];
        let a = SparseMatrix::try_new_from_triplets(2, 3, &t).unwrap();
        assert_eq!(a.row_sums(), vec![3.0, 7.0]);
    }

    #[test]
    fn asymmetry_within_a_tolerance() {
        let mut a = tridiag(6);
        assert_eq!(a.first_asymmetry(0.0), None);
        // Entry (1, 0) (value index 1) off by 1e-14 of the diagonal scale 2: within 1e-12, not 0.
        a.val_mut()[1] = -1.0 + 2e-14;
        assert_eq!(a.first_asymmetry(1e-12), None);
        assert_eq!(a.first_asymmetry(0.0), Some((1, 0)));
        a.val_mut()[1] = f64::NAN;
        assert_eq!(a.first_asymmetry(1e-12), Some((1, 0)));
        // A missing mirror counts as zero: fails unless the entry is small on the scale.
        for (v, expect) in [(1.0, Some((0, 2))), (1e-15, None)] {
            let b = SparseMatrix::try_new_from_triplets(
                3,
                3,
                &[
                    Triplet::new(0, 0, 1.0),
                    Triplet::new(1, 1, 1.0),
                    Triplet::new(2, 2, 1.0),
                    Triplet::new(0, 2, v),
                ],
            )
            .unwrap();
            assert_eq!(b.first_asymmetry(1e-12), expect);
        }
        // The scale is √(|a_ii| |a_jj|) = 6 for a_00 = 4, a_11 = 9 (not their sum, 13, nor their
        // quotient): a difference of 0.9 times the tolerance passes, of 1.1 times fails.
        let rel_tol = 1e-10;
        for (factor, expect) in [(0.9, None), (1.1, Some((1, 0)))] {
            let b = SparseMatrix::try_new_from_triplets(
                2,
                2,
                &[
                    Triplet::new(0, 0, 4.0),
                    Triplet::new(1, 0, 1.0),
                    Triplet::new(0, 1, 1.0 + factor * 6.0 * rel_tol),
                    Triplet::new(1, 1, 9.0),
                ],
            )
            .unwrap();
            assert_eq!(b.first_asymmetry(rel_tol), expect, "{factor}");
        }
        let rect = SparseMatrix::try_new_from_triplets(2, 3, &[Triplet::new(0, 0, 1.0)]).unwrap();
        assert_eq!(rect.first_asymmetry(1.0), Some((2, 3)));
    }

    #[test]
    fn symmetry() {
        let mut a = tridiag(6);
        assert!(a.is_symmetric());
        // One value changed: unsymmetric; restored: symmetric again.
        a.val_mut()[1] = -1.5;
        assert!(!a.is_symmetric());
        a.val_mut()[1] = -1.0;
        assert!(a.is_symmetric());
        // A NaN is not equal to itself.
        a.val_mut()[1] = f64::NAN;
        assert!(!a.is_symmetric());
        // An entry without its mirror, above or below the diagonal.
        for t in [Triplet::new(0, 2, 1.0), Triplet::new(2, 0, 1.0)] {
            let b = SparseMatrix::try_new_from_triplets(
                3,
                3,
                &[Triplet::new(0, 0, 1.0), Triplet::new(1, 1, 1.0), t],
            )
            .unwrap();
            assert!(!b.is_symmetric());
        }
        // Mirror entries present with the same values in a denser pattern.
        let mut t = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                if (i + j) % 2 == 0 {
                    t.push(Triplet::new(i, j, (i * j + i + j) as f64));
                }
            }
        }
        assert!(
            SparseMatrix::try_new_from_triplets(5, 5, &t)
                .unwrap()
                .is_symmetric()
        );
        // Not square.
        let r = SparseMatrix::try_new_from_triplets(2, 3, &[Triplet::new(0, 0, 1.0)]).unwrap();
        assert!(!r.is_symmetric());
    }

    #[test]
    fn errors() {
        let a = tridiag(3);
        assert_eq!(
            SparseMatrix::new(Arc::clone(a.pattern()), vec![0.0; 2]).unwrap_err(),
            SparseError::ValueCount {
                expected: 7,
                found: 2
            }
        );
        assert!(matches!(
            SparseMatrix::try_new_from_triplets(2, 2, &[Triplet::new(2, 0, 1.0)]),
            Err(SparseError::Triplets { .. })
        ));
        // An index beyond the 32-bit index type is refused before faer sees it.
        let big = Triplet::new(0, 5_000_000_000usize, 1.0);
        match SparseMatrix::try_new_from_triplets(2, 2, &[big]) {
            Err(SparseError::Triplets { reason }) => assert!(reason.contains("32-bit"), "{reason}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn mul_vec_is_the_dense_product_and_checks_lengths() {
        let t = [
            Triplet::new(0, 0, 2.0),
            Triplet::new(2, 0, -1.0),
            Triplet::new(1, 1, 3.0),
            Triplet::new(0, 2, 4.0),
        ];
        let a = SparseMatrix::try_new_from_triplets(3, 3, &t).unwrap();
        let x = [1.0, 2.0, 3.0];
        assert_eq!(a.mul_vec(&x).unwrap(), vec![14.0, 6.0, -1.0]);
        let mut y = [7.0; 3];
        a.mul_vec_into(&x, &mut y).unwrap();
        assert_eq!(y, [14.0, 6.0, -1.0]);
        let rect = SparseMatrix::try_new_from_triplets(2, 3, &[Triplet::new(1, 2, 1.0)]).unwrap();
        assert_eq!(rect.mul_vec(&x).unwrap(), vec![0.0, 3.0]);
        assert_eq!(
            a.mul_vec(&x[..2]),
            Err(SparseError::Dimension {
                what: "x",
                expected: 3,
                found: 2
            })
        );
        assert_eq!(
            rect.mul_vec_into(&x, &mut y),
            Err(SparseError::Dimension {
                what: "y",
                expected: 2,
                found: 3
            })
        );
    }
}
