//! Row-oriented copy of a matrix pattern (crate-internal).
//!
//! faer stores matrices by columns; the triangular sweeps of SSOR, ILU(0) and IC(0) and a
//! deterministic parallel matrix–vector product want rows. [`Csr`] is built once per pattern and
//! maps each row-ordered entry to its position in the column-ordered value array, so a numeric
//! refresh is one gather.

use rayon::prelude::*;

use std::sync::Arc;

use motile_sparse::{Index, Pattern, same_pattern};

use crate::{Result, SolverError, SparseMatrix};

/// Rows per parallel task in [`Csr::spmv`]; below `PAR_MIN_ROWS` rows the product is serial.
const CHUNK: usize = 2048;
const PAR_MIN_ROWS: usize = 8192;

/// A square sparsity pattern in compressed-row form, with the map back to faer's value array.
#[derive(Debug, Clone)]
pub(crate) struct Csr {
    n: usize,
    /// The (shared) pattern this was built from, to recognise it on `update`.
    pattern: Arc<Pattern>,
    /// Row pointers (`n + 1`) and column indices, ascending within each row (32-bit, like the
    /// pattern's: half the memory traffic of the products and sweeps).
    pub(crate) row_ptr: Vec<usize>,
    pub(crate) col_idx: Vec<Index>,
    /// `src[k]`: index into faer's value array of the `k`-th row-ordered entry.
    src: Vec<usize>,
    /// Position of the diagonal entry of each row in `col_idx`, `usize::MAX` if absent.
    pub(crate) diag: Vec<usize>,
    /// Whether the pattern is structurally symmetric: then the row-ordered entry `k` (row `i`,
    /// column `j`) is the mirror image of faer's column-ordered entry `k` (row `j`, column `i`).
    mirrored: bool,
}

impl Csr {
    /// Builds the row-oriented pattern of the square matrix `a`.
    pub(crate) fn new(a: &SparseMatrix) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(SolverError::DimensionMismatch {
                what: "matrix columns",
                expected: n,
                found: a.ncols(),
            });
        }
        let sym = a.symbolic();
        let mut counts = vec![0usize; n + 1];
        for j in 0..n {
            for &i in &sym.row_idx()[sym.col_range(j)] {
                counts[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            counts[i + 1] += counts[i];
        }
        let row_ptr = counts.clone();
        let nnz = row_ptr[n];
        let mut next = counts;
        let mut col_idx: Vec<Index> = vec![0; nnz];
        let mut src = vec![0usize; nnz];
        for j in 0..n {
            let range = sym.col_range(j);
            for (p, &i) in range.clone().zip(&sym.row_idx()[range]) {
                let k = next[i as usize];
                // j < n, and n fits the pattern's index type.
                col_idx[k] = j as Index;
                src[k] = p;
                next[i as usize] += 1;
            }
        }
        let mut diag = vec![usize::MAX; n];
        for (i, d) in diag.iter_mut().enumerate() {
            let row = &col_idx[row_ptr[i]..row_ptr[i + 1]];
            if let Ok(p) = row.binary_search(&(i as Index)) {
                *d = row_ptr[i] + p;
            }
        }
        let mirrored = sym
            .col_ptr()
            .iter()
            .map(|&p| p as usize)
            .eq(row_ptr.iter().copied())
            && sym.row_idx() == col_idx.as_slice();
        Ok(Self {
            n,
            pattern: Arc::clone(a.pattern()),
            row_ptr,
            col_idx,
            src,
            diag,
            mirrored,
        })
    }

    /// [`SparseMatrix::first_asymmetry`] of `a` (on this pattern), given `vals`, its values in
    /// row order ([`gather`](Self::gather), which already recognises an exactly symmetric matrix,
    /// as assembled symmetric forms usually are). When the pattern is structurally symmetric the
    /// row-ordered entry `k` is the mirror image of faer's entry `k`, so each entry below the
    /// diagonal is compared with its mirror, in faer's order: the same result as the general
    /// check, without its searches.
    pub(crate) fn first_asymmetry(
        &self,
        a: &SparseMatrix,
        vals: &[f64],
        rel_tol: f64,
    ) -> Option<(usize, usize)> {
        if !self.mirrored {
            return a.first_asymmetry(rel_tol);
        }
        let av = a.val();
        // √|a_ii|, so that an entry costs a product, not a square root.
        let root: Vec<f64> = self
            .diag
            .iter()
            .map(|&k| {
                if k == usize::MAX {
                    0.0
                } else {
                    vals[k].abs().sqrt()
                }
            })
            .collect();
        // Column c of faer's array holds rows col_idx[k] at the positions of row c here.
        for c in 0..self.n {
            let tol_c = rel_tol * root[c];
            for k in self.row_ptr[c]..self.row_ptr[c + 1] {
                let r = self.col_idx[k] as usize;
                if r <= c {
                    continue;
                }
                // Written so that a NaN fails too.
                let ok = (av[k] - vals[k]).abs() <= tol_c * root[r];
                if !ok {
                    return Some((r, c));
                }
            }
        }
        None
    }

    /// The dimension.
    pub(crate) fn n(&self) -> usize {
        self.n
    }

    /// The number of stored entries.
    pub(crate) fn nnz(&self) -> usize {
        self.col_idx.len()
    }

    /// Whether `a` has exactly the pattern this was built from (a pointer comparison when it
    /// shares it).
    pub(crate) fn same_pattern(&self, a: &SparseMatrix) -> bool {
        same_pattern(&self.pattern, a.pattern())
    }

    /// Checks the pattern and finiteness of `a` and copies its values in row order into `vals`.
    /// Returns whether `a` is exactly symmetric as far as this pass can tell: on a structurally
    /// symmetric pattern every copied value equals faer's value at the same position, its
    /// mirror image (`false` for other patterns; see [`first_asymmetry`](Self::first_asymmetry)).
    pub(crate) fn gather(&self, a: &SparseMatrix, vals: &mut [f64]) -> Result<bool> {
        if !self.same_pattern(a) {
            return Err(SolverError::PatternChanged { what: "system" });
        }
        let av = a.val();
        let mut mirror_equal = true;
        for ((v, &p), &mirror) in vals.iter_mut().zip(&self.src).zip(av) {
            let x = av[p];
            if !x.is_finite() {
                return Err(SolverError::NonFinite {
                    what: "matrix",
                    index: p,
                });
            }
            mirror_equal &= x == mirror;
            *v = x;
        }
        Ok(self.mirrored && mirror_equal)
    }

    /// Entries of row `i`: column indices and the matching slice of `vals`.
    #[inline]
    pub(crate) fn row<'a>(&'a self, vals: &'a [f64], i: usize) -> (&'a [Index], &'a [f64]) {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        (&self.col_idx[r.clone()], &vals[r])
    }

    /// `y = A x` with the row-ordered values `vals`. Each row is one serial dot product, so the
    /// result is bitwise the same with any number of threads.
    pub(crate) fn spmv(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        let row_dot = |i: usize| -> f64 {
            let (cols, v) = self.row(vals, i);
            cols.iter().zip(v).map(|(&j, &a)| a * x[j as usize]).sum()
        };
        if self.n < PAR_MIN_ROWS {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = row_dot(i);
            }
        } else {
            y.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ys)| {
                for (k, yi) in ys.iter_mut().enumerate() {
                    *yi = row_dot(c * CHUNK + k);
                }
            });
        }
    }
}

/// `y = A x` for faer's column-oriented storage (serial, deterministic).
pub(crate) fn csc_mul(a: &SparseMatrix, x: &[f64], y: &mut [f64]) {
    y.fill(0.0);
    let sym = a.symbolic();
    let val = a.val();
    for (j, &xj) in x.iter().enumerate() {
        let range = sym.col_range(j);
        for (&i, &v) in sym.row_idx()[range.clone()].iter().zip(&val[range]) {
            y[i as usize] += v * xj;
        }
    }
}

/// `y = A x` for faer's column-oriented storage of a **symmetric** `A`
/// ([`SparseMatrix::is_symmetric`]): column `i` is then also row `i`, so each `y_i` is one dot
/// product over its column (independent gathers rather than the scatter of [`csc_mul`];
/// 1.3–1.4× faster on the thesis matrices, 38 vs 48 µs for 46,273 entries). Serial,
/// deterministic.
///
/// Columns of nine entries (a vertex inside a Q1 mesh, eight neighbours and itself) take a
/// path whose length the compiler knows, so it unrolls the same left-to-right sum: the result
/// is bit for bit that of the general path, in about three quarters of the time on the thesis
/// mass matrix (5185 rows, most of them of nine entries: 32–39 µs against 44–51 µs, the two
/// versions alternating in one process).
pub(crate) fn sym_mul(a: &SparseMatrix, x: &[f64], y: &mut [f64]) {
    let sym = a.symbolic();
    let (rows, val) = (sym.row_idx(), a.val());
    for (i, yi) in y.iter_mut().enumerate() {
        let range = sym.col_range(i);
        let (r, v) = (&rows[range.clone()], &val[range]);
        *yi = match (<&[Index; 9]>::try_from(r), <&[f64; 9]>::try_from(v)) {
            (Ok(r), Ok(v)) => r.iter().zip(v).map(|(&j, &v)| v * x[j as usize]).sum(),
            _ => r.iter().zip(v).map(|(&j, &v)| v * x[j as usize]).sum(),
        };
    }
}

/// `y = A x`: [`sym_mul`] when `symmetric` (the caller checked [`SparseMatrix::is_symmetric`]),
/// else [`csc_mul`].
pub(crate) fn mul(a: &SparseMatrix, symmetric: bool, x: &[f64], y: &mut [f64]) {
    if symmetric {
        sym_mul(a, x, y);
    } else {
        csc_mul(a, x, y);
    }
}

/// Euclidean dot product, summed left to right (deterministic).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Euclidean norm (the plain sum of squares: it overflows for entries beyond ~1e154 and
/// underflows below ~1e-154; see [`norm2_robust`]).
#[inline]
pub(crate) fn norm2(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// Sums of squares in `[SAFE_SQUARES, 1/SAFE_SQUARES]` (`2^±600`) are far from overflow and
/// from the subnormal range: squares that underflowed to 0 (entries below `2^-537`) changed
/// such a sum by less than `n·2^-1074`, a relative `n·2^-474`.
const SAFE_SQUARES: f64 = f64::from_bits((1023 - 600) << 52);

/// `2^k` for `−1022 ≤ k ≤ 1023` (a normal number, exact).
fn pow2(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// `x · 2^k` for `|k| ≤ 2044`, in two exact multiplications (exact unless the result
/// overflows or is subnormal).
#[inline]
pub(crate) fn mul_pow2(x: f64, k: i32) -> f64 {
    let h = k / 2;
    x * pow2(h) * pow2(k - h)
}

/// The `k` for which `2^k·a` has its largest entry in `[1, 2)` when `‖a‖₂²` is outside
/// `[2^-600, 2^600]` (it would over- or underflow in [`norm2`], or in the Krylov
/// recurrences that start from it), else 0. `a` must be finite; 0 for `a = 0`.
pub(crate) fn scale_exponent(a: &[f64]) -> i32 {
    let ss = dot(a, a);
    if ss == 0.0 && a.iter().all(|&v| v == 0.0) {
        return 0;
    }
    if ss.is_finite() && (SAFE_SQUARES..=1.0 / SAFE_SQUARES).contains(&ss) {
        return 0;
    }
    let max = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // max is finite and positive: a subnormal max has log2 down to −1074, so k ≤ 1074.
    -(max.log2().floor() as i32)
}

/// Euclidean norm without overflow or underflow: [`norm2`] when the sum of squares is safely
/// in range, otherwise the norm of `a` scaled by a power of two (exact) and scaled back (so
/// `‖1e200·𝟙‖` and `‖1e-200·𝟙‖` are right, not ∞ and 0). NaN if an entry is NaN, ∞ if one is
/// infinite.
pub(crate) fn norm2_robust(a: &[f64]) -> f64 {
    let ss = dot(a, a);
    if ss.is_nan() || ss.is_finite() && (SAFE_SQUARES..=1.0 / SAFE_SQUARES).contains(&ss) {
        return ss.sqrt();
    }
    let max = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 || !max.is_finite() {
        return max;
    }
    let k = -(max.log2().floor() as i32);
    let scaled: f64 = a
        .iter()
        .map(|&v| {
            let w = mul_pow2(v, k);
            w * w
        })
        .sum();
    mul_pow2(scaled.sqrt(), -k)
}

/// The first non-finite entry of `v`, as a [`SolverError::NonFinite`] naming `what`.
pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SolverError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// A [`SolverError::DimensionMismatch`] unless `found == expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if found == expected {
        Ok(())
    } else {
        Err(SolverError::DimensionMismatch {
            what,
            expected,
            found,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The robust norm is right where the plain one over- or underflows, and both agree in
    /// range; the scale exponent brings the largest entry into [1, 2).
    #[test]
    fn robust_norm_and_scale_exponent() {
        let v = [3.0, -4.0, 0.0];
        assert_eq!(norm2_robust(&v), 5.0);
        assert_eq!(scale_exponent(&v), 0);
        // ‖w‖² beyond 2^±600 is rescaled, whether it overflows (1e160) or not (1e100), and
        // whether it underflows (1e-160) or not (1e-100).
        for s in [1e300, 1e160, 1e100, 1e-100, 1e-160, 1e-170, 1e-300, 1e-310] {
            let w: Vec<f64> = v.iter().map(|x| x * s).collect();
            let n = norm2_robust(&w);
            assert!((n / (5.0 * s) - 1.0).abs() < 1e-12, "{s:e}: {n:e}");
            let k = scale_exponent(&w);
            assert_ne!(k, 0, "{s:e}");
            let max = w.iter().fold(0.0f64, |m, x| m.max(mul_pow2(*x, k).abs()));
            assert!((1.0..2.0).contains(&max), "{s:e}: {max}");
        }
        assert_eq!(norm2_robust(&[f64::MAX, f64::MAX]), f64::INFINITY);
        assert_eq!(norm2_robust(&[1.0, f64::INFINITY]), f64::INFINITY);
        assert!(norm2_robust(&[1.0, f64::NAN]).is_nan());
        assert_eq!(norm2_robust(&[0.0, 0.0]), 0.0);
        assert_eq!(scale_exponent(&[0.0, -0.0]), 0);
        assert_eq!(scale_exponent(&[5e-324]), 1074);
        assert_eq!(mul_pow2(5e-324, 1074), 1.0);
        assert_eq!(mul_pow2(1.0, -1074), 5e-324);
    }
    use faer::sparse::Triplet;

    fn m() -> SparseMatrix {
        let t = [
            (0, 0, 4.0),
            (1, 0, -1.0),
            (0, 2, 2.0),
            (1, 1, 3.0),
            (2, 1, 5.0),
            (2, 2, 6.0),
        ];
        let t: Vec<_> = t.iter().map(|&(i, j, v)| Triplet::new(i, j, v)).collect();
        SparseMatrix::try_new_from_triplets(3, 3, &t).unwrap()
    }

    /// The one-pass check on a structurally symmetric pattern finds what the sparse crate's
    /// searching check finds, entry for entry; an unsymmetric pattern falls back to it.
    #[test]
    fn mirrored_asymmetry_check_agrees_with_the_general_one() {
        let mut t = Vec::new();
        for i in 0..6usize {
            t.push(Triplet::new(i, i, 4.0 + i as f64));
            for j in 0..i {
                if (i * 7 + j * 3) % 4 != 0 {
                    let v = -((i + 2 * j) as f64) / 10.0;
                    t.push(Triplet::new(i, j, v));
                    t.push(Triplet::new(j, i, v));
                }
            }
        }
        let sym = SparseMatrix::try_new_from_triplets(6, 6, &t).unwrap();
        let csr = Csr::new(&sym).unwrap();
        assert!(csr.mirrored);
        let rows = |a: &SparseMatrix| -> Vec<f64> { csr.src.iter().map(|&p| a.val()[p]).collect() };
        assert_eq!(csr.first_asymmetry(&sym, &rows(&sym), 1e-12), None);
        let mut v = vec![0.0; csr.nnz()];
        assert!(csr.gather(&sym, &mut v).unwrap(), "exactly symmetric");
        for k in 0..sym.nnz() {
            for delta in [1e-15, 1e-3, f64::NAN] {
                let mut b = sym.clone();
                b.val_mut()[k] += delta;
                if delta.is_finite() {
                    let exact = csr.gather(&b, &mut v).unwrap();
                    assert_eq!(
                        exact,
                        csr.src[k] == k,
                        "entry {k}: only a diagonal change keeps it"
                    );
                }
                assert_eq!(
                    csr.first_asymmetry(&b, &rows(&b), 1e-12),
                    b.first_asymmetry(1e-12),
                    "entry {k}, delta {delta}"
                );
            }
        }
        let a = m();
        let csr = Csr::new(&a).unwrap();
        assert!(!csr.mirrored);
        let mut vals = vec![0.0; csr.nnz()];
        csr.gather(&a, &mut vals).unwrap();
        assert_eq!(
            csr.first_asymmetry(&a, &vals, 1e-12),
            a.first_asymmetry(1e-12)
        );
        assert!(a.first_asymmetry(1e-12).is_some());
    }

    /// The one-pass check's tolerance is `rel_tol·√(|a_ii| |a_jj|)`, as in the general check,
    /// at any scale of the matrix: a change of half the tolerance passes, one of twice fails.
    #[test]
    fn mirrored_asymmetry_tolerance_is_relative_to_the_diagonal() {
        let rel_tol = 1e-10;
        for scale in [1e-8, 1.0, 1e8] {
            // [[4, 1, 0], [1, 9, 2], [0, 2, 16]]·scale: √(a_ii a_jj) is 6·scale for (1, 0),
            // 12·scale for (2, 1); they are the values at 1 and 4 in faer's column order.
            let t: Vec<_> = [
                (0, 0, 4.0),
                (1, 0, 1.0),
                (0, 1, 1.0),
                (1, 1, 9.0),
                (2, 1, 2.0),
                (1, 2, 2.0),
                (2, 2, 16.0),
            ]
            .iter()
            .map(|&(i, j, v)| Triplet::new(i, j, v * scale))
            .collect();
            let a = SparseMatrix::try_new_from_triplets(3, 3, &t).unwrap();
            let csr = Csr::new(&a).unwrap();
            assert!(csr.mirrored);
            for (k, pair, root) in [(1, (1, 0), 6.0), (4, (2, 1), 12.0)] {
                for (factor, expect) in [(0.5, None), (2.0, Some(pair))] {
                    let mut b = a.clone();
                    b.val_mut()[k] += factor * rel_tol * root * scale;
                    let mut vals = vec![0.0; csr.nnz()];
                    csr.gather(&b, &mut vals).unwrap();
                    let what = format!("scale {scale:e}, entry {pair:?}, {factor} × tolerance");
                    assert_eq!(csr.first_asymmetry(&b, &vals, rel_tol), expect, "{what}");
                    assert_eq!(b.first_asymmetry(rel_tol), expect, "{what}");
                }
            }
        }
    }

    /// From `PAR_MIN_ROWS` rows on, the product is formed in parallel chunks of `CHUNK` rows:
    /// the same rows, bit for bit, as the column product (here with a last, partial chunk).
    #[test]
    fn parallel_product_by_rows_equals_the_column_product() {
        let n = PAR_MIN_ROWS + CHUNK + 7;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 3.0 + (i % 5) as f64));
            if i >= 1 {
                t.push(Triplet::new(i, i - 1, -1.0 - (i % 3) as f64 / 4.0));
            }
            if i + 7 < n {
                t.push(Triplet::new(i, i + 7, 0.5 + (i % 7) as f64 / 8.0));
            }
        }
        let a = SparseMatrix::try_new_from_triplets(n, n, &t).unwrap();
        let csr = Csr::new(&a).unwrap();
        let mut vals = vec![0.0; csr.nnz()];
        csr.gather(&a, &mut vals).unwrap();
        let x: Vec<f64> = (0..n).map(|i| 1.0 + (i % 11) as f64 / 3.0).collect();
        let (mut y, mut z) = (vec![0.0; n], vec![0.0; n]);
        csr.spmv(&vals, &x, &mut y);
        csc_mul(&a, &x, &mut z);
        assert_eq!(y, z);
    }

    #[test]
    fn rows_sorted_diagonal_found_and_products_agree() {
        let a = m();
        let csr = Csr::new(&a).unwrap();
        assert_eq!(csr.row_ptr, vec![0, 2, 4, 6]);
        assert_eq!(csr.col_idx, vec![0, 2, 0, 1, 1, 2]);
        assert_eq!(csr.diag, vec![0, 3, 5]);
        let mut vals = vec![0.0; csr.nnz()];
        csr.gather(&a, &mut vals).unwrap();
        assert_eq!(vals, vec![4.0, 2.0, -1.0, 3.0, 5.0, 6.0]);
        let x = [1.0, 2.0, 3.0];
        let (mut y, mut z) = ([0.0; 3], [0.0; 3]);
        csr.spmv(&vals, &x, &mut y);
        csc_mul(&a, &x, &mut z);
        assert_eq!(y, [10.0, 5.0, 28.0]);
        assert_eq!(y, z);
    }

    #[test]
    fn symmetric_product_by_rows_equals_the_column_product() {
        // A symmetric matrix with an uneven pattern: the gather form equals the scatter form.
        let t = [
            (0, 0, 4.0),
            (1, 0, -1.0),
            (0, 1, -1.0),
            (3, 0, 0.5),
            (0, 3, 0.5),
            (1, 1, 3.0),
            (2, 2, 6.0),
            (3, 2, 2.0),
            (2, 3, 2.0),
            (3, 3, 1.0),
        ];
        let t: Vec<_> = t.iter().map(|&(i, j, v)| Triplet::new(i, j, v)).collect();
        let a = SparseMatrix::try_new_from_triplets(4, 4, &t).unwrap();
        assert!(a.is_symmetric());
        let x = [1.0, -2.0, 3.0, 0.25];
        let (mut y, mut z, mut w) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        sym_mul(&a, &x, &mut y);
        csc_mul(&a, &x, &mut z);
        mul(&a, true, &x, &mut w);
        assert_eq!(y, [6.125, -7.0, 18.5, 6.75]);
        assert_eq!(y, z);
        assert_eq!(y, w);
        // The unsymmetric `m()` goes through the column product.
        assert!(!m().is_symmetric());
        mul(&m(), false, &[1.0, 2.0, 3.0], &mut z[..3]);
        assert_eq!(z[..3], [10.0, 5.0, 28.0]);
    }

    /// Columns of nine entries take the unrolled path: the same left-to-right sums as the
    /// others, bit for bit, next to columns of other lengths.
    #[test]
    fn nine_entry_columns_sum_in_the_same_order() {
        // A symmetric 11 × 11 matrix: the leading 9 × 9 block dense (nine entries per column),
        // columns 9 and 10 coupled to column 0 only (two entries each; column 0 has eleven).
        let n = 11;
        let entry = |i: usize, j: usize| 1.0 / (1.0 + (i + j) as f64) + 0.1 * ((i * j) % 5) as f64;
        let mut t = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let coupled = (i < 9 && j < 9) || i == j || (i == 0 || j == 0);
                if coupled {
                    t.push(Triplet::new(i, j, entry(i.min(j), i.max(j))));
                }
            }
        }
        let a = SparseMatrix::try_new_from_triplets(n, n, &t).unwrap();
        assert!(a.is_symmetric());
        let lens: Vec<usize> = (0..n).map(|i| a.symbolic().col_range(i).len()).collect();
        assert_eq!(lens, [11, 9, 9, 9, 9, 9, 9, 9, 9, 2, 2]);
        let x: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).sin() + 0.3).collect();
        let mut y = vec![0.0; n];
        sym_mul(&a, &x, &mut y);
        // Each column's products summed from the top (faer keeps rows sorted).
        let sym = a.symbolic();
        for (i, yi) in y.iter().enumerate() {
            let mut expected = -0.0;
            for k in sym.col_range(i) {
                expected += a.val()[k] * x[sym.row_idx()[k] as usize];
            }
            assert_eq!(yi.to_bits(), expected.to_bits(), "row {i}");
        }
    }

    #[test]
    fn other_pattern_is_refused() {
        let a = m();
        let csr = Csr::new(&a).unwrap();
        let id: Vec<_> = (0..3).map(|i| Triplet::new(i, i, 1.0)).collect();
        let b = SparseMatrix::try_new_from_triplets(3, 3, &id).unwrap();
        assert!(!csr.same_pattern(&b));
        assert!(!a.same_pattern(&b));
        let mut vals = vec![0.0; csr.nnz()];
        assert_eq!(
            csr.gather(&b, &mut vals),
            Err(SolverError::PatternChanged { what: "system" })
        );
    }
}
