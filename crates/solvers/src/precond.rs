//! Preconditioners: Jacobi, SSOR(ω), ILU(0) and IC(0).
//!
//! Each preconditioner approximates `A⁻¹`; the Krylov methods apply it as `z = P r`.
//!
//! - **Jacobi** (the thesis' diagonal preconditioner, §3.2.2): `P = D⁻¹`, `D = diag(A)`.
//! - **SSOR(ω)**, `0 < ω < 2`, with `A = L + D + U` (strict lower, diagonal, strict upper):
//!   `P⁻¹ = ω/(2−ω) · (D/ω + L) (D/ω)⁻¹ (D/ω + U)`, symmetric positive definite when `A` is.
//!   It needs no storage beyond `A` itself: two triangular sweeps over the matrix values.
//! - **ILU(0)**: `A ≈ L̃U` with `L̃` unit lower and `U` upper triangular on the pattern of `A`
//!   (no fill), computed by the IKJ variant of Gaussian elimination (Saad, *Iterative Methods
//!   for Sparse Linear Systems*, 2nd ed., Alg. 10.4). A zero pivot is [`SolverError::ZeroPivot`].
//! - **IC(0)**: for symmetric `A` the ILU(0) factors satisfy `L̃ = Uᵀ D_U⁻¹` (`D_U = diag(U)`), so
//!   the incomplete Cholesky factor is `Uᵀ D_U^{-1/2}` and `P⁻¹ = Uᵀ D_U⁻¹ U`. motile computes
//!   the ILU(0) sweep and applies `P = U⁻¹ D_U U⁻ᵀ` from `U` alone, which is exactly symmetric
//!   as an operator (CG needs that). A pivot `u_ii ≤ 0` means `A` is not (numerically) positive
//!   definite: [`SolverError::NotPositiveDefinite`] with context `"ic(0)"`.
//!
//! Set-up on a pattern happens once (the row-oriented copy of the pattern, the diagonal
//! positions, the work arrays); [`LinearSolver::update`](crate::LinearSolver::update) only
//! redoes the numeric part. Applying a preconditioner never allocates.
//!
//! The preconditioners implement faer's [`Precond`] trait (through a borrowed view), so they plug
//! into faer's conjugate gradient and BiCGSTAB unchanged; GMRES calls them directly.

use faer::dyn_stack::{MemStack, StackReq};
use faer::matrix_free::{LinOp, Precond};
use faer::reborrow::ReborrowMut;
use faer::{MatMut, MatRef, Par};
use serde::{Deserialize, Serialize};

use crate::csr::Csr;
use crate::{Result, SolverError};

/// Which preconditioner a Krylov solver uses.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(
    rename_all = "snake_case",
    deny_unknown_fields,
    expecting = "a preconditioner: \"none\", \"jacobi\", \"ilu0\", \"ic0\" or { ssor = { omega = W } }"
)]
pub enum Preconditioner {
    /// No preconditioning (`P = I`).
    None,
    /// Jacobi, `P = diag(A)⁻¹` (the thesis' choice).
    #[default]
    Jacobi,
    /// Symmetric successive over-relaxation with relaxation factor `omega` in (0, 2).
    Ssor {
        /// The relaxation factor ω; 1 gives symmetric Gauss–Seidel.
        omega: f64,
    },
    /// Incomplete LU factorisation without fill.
    Ilu0,
    /// Incomplete Cholesky factorisation without fill (symmetric positive definite `A`).
    Ic0,
}

impl Preconditioner {
    /// Checks the parameters (SSOR's ω in the open interval (0, 2)).
    ///
    /// # Errors
    /// [`SolverError::InvalidParameter`] with key `precond.ssor.omega` when ω is out of range.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Self::Ssor { omega } => {
                let ok = omega > 0.0 && omega < 2.0;
                if ok {
                    Ok(())
                } else {
                    Err(SolverError::InvalidParameter {
                        key: "precond.ssor.omega",
                        reason: format!("must lie in (0, 2), got {}", crate::error::Num(omega)),
                    })
                }
            }
            _ => Ok(()),
        }
    }
}

/// The numeric data of a preconditioner on a fixed pattern (crate-internal).
#[derive(Debug, Clone)]
pub(crate) enum PrecondData {
    Identity,
    Jacobi {
        inv_diag: Vec<f64>,
    },
    Ssor {
        omega: f64,
        diag: Vec<f64>,
    },
    /// ILU(0) or IC(0): factor values in the row order of [`Csr`], inverse pivots, a marker.
    Ilu {
        symmetric: bool,
        lu: Vec<f64>,
        inv_piv: Vec<f64>,
        marker: Vec<usize>,
    },
}

impl PrecondData {
    /// Allocates the storage of `kind` on the pattern `csr` (no numeric work).
    pub(crate) fn new(kind: Preconditioner, csr: &Csr) -> Result<Self> {
        kind.validate()?;
        let n = csr.n();
        Ok(match kind {
            Preconditioner::None => Self::Identity,
            Preconditioner::Jacobi => Self::Jacobi {
                inv_diag: vec![0.0; n],
            },
            Preconditioner::Ssor { omega } => Self::Ssor {
                omega,
                diag: vec![0.0; n],
            },
            Preconditioner::Ilu0 | Preconditioner::Ic0 => Self::Ilu {
                symmetric: kind == Preconditioner::Ic0,
                lu: vec![0.0; csr.nnz()],
                inv_piv: vec![0.0; n],
                marker: vec![usize::MAX; n],
            },
        })
    }

    /// Recomputes the numeric part from the row-ordered values `vals` of the matrix.
    pub(crate) fn refresh(&mut self, csr: &Csr, vals: &[f64]) -> Result<()> {
        match self {
            Self::Identity => Ok(()),
            Self::Jacobi { inv_diag } => {
                for (i, d) in inv_diag.iter_mut().enumerate() {
                    *d = 1.0 / pivot(csr, vals, i, "jacobi")?;
                }
                Ok(())
            }
            Self::Ssor { diag, .. } => {
                for (i, d) in diag.iter_mut().enumerate() {
                    *d = pivot(csr, vals, i, "ssor")?;
                }
                Ok(())
            }
            Self::Ilu {
                symmetric,
                lu,
                inv_piv,
                marker,
            } => ilu0(csr, vals, *symmetric, lu, inv_piv, marker),
        }
    }

    /// `x ← P x`.
    pub(crate) fn apply_in_place(&self, csr: &Csr, vals: &[f64], x: &mut [f64]) {
        match self {
            Self::Identity => {}
            Self::Jacobi { inv_diag } => {
                for (xi, d) in x.iter_mut().zip(inv_diag) {
                    *xi *= d;
                }
            }
            Self::Ssor { omega, diag } => ssor_apply(csr, vals, *omega, diag, x),
            Self::Ilu {
                symmetric: false,
                lu,
                inv_piv,
                ..
            } => {
                let n = csr.n();
                for i in 0..n {
                    let (lo, d) = (csr.row_ptr[i], csr.diag[i]);
                    let mut s = x[i];
                    for p in lo..d {
                        s -= lu[p] * x[csr.col_idx[p] as usize];
                    }
                    x[i] = s;
                }
                back_substitute(csr, lu, inv_piv, x);
            }
            Self::Ilu {
                symmetric: true,
                lu,
                inv_piv,
                ..
            } => {
                // y = D_U U⁻ᵀ x by a column sweep over the rows of U, then x = U⁻¹ y.
                let n = csr.n();
                for i in 0..n {
                    let w = x[i] * inv_piv[i];
                    for p in csr.diag[i] + 1..csr.row_ptr[i + 1] {
                        x[csr.col_idx[p] as usize] -= lu[p] * w;
                    }
                }
                back_substitute(csr, lu, inv_piv, x);
            }
        }
    }
}

/// The diagonal entry of row `i`, or [`SolverError::ZeroPivot`] if it is missing or zero.
fn pivot(csr: &Csr, vals: &[f64], i: usize, context: &'static str) -> Result<f64> {
    let d = csr.diag[i];
    if d == usize::MAX || vals[d] == 0.0 {
        return Err(SolverError::ZeroPivot { context, row: i });
    }
    Ok(vals[d])
}

/// Solves `U x = y` in place, `U` the upper part (diagonal included) of `lu`.
fn back_substitute(csr: &Csr, lu: &[f64], inv_piv: &[f64], x: &mut [f64]) {
    for i in (0..csr.n()).rev() {
        let mut s = x[i];
        for p in csr.diag[i] + 1..csr.row_ptr[i + 1] {
            s -= lu[p] * x[csr.col_idx[p] as usize];
        }
        x[i] = s * inv_piv[i];
    }
}

/// The IKJ ILU(0) sweep (Saad, Alg. 10.4) into `lu`; for IC(0) the pivots must be positive.
fn ilu0(
    csr: &Csr,
    vals: &[f64],
    symmetric: bool,
    lu: &mut [f64],
    inv_piv: &mut [f64],
    marker: &mut [usize],
) -> Result<()> {
    let context = if symmetric { "ic(0)" } else { "ilu(0)" };
    lu.copy_from_slice(vals);
    let n = csr.n();
    for i in 0..n {
        let d = csr.diag[i];
        if d == usize::MAX {
            return Err(SolverError::ZeroPivot { context, row: i });
        }
        let (lo, hi) = (csr.row_ptr[i], csr.row_ptr[i + 1]);
        for p in lo..hi {
            marker[csr.col_idx[p] as usize] = p;
        }
        for p in lo..d {
            let k = csr.col_idx[p] as usize;
            // Row k < i is finished: its pivot is known and non-zero.
            let lik = lu[p] * inv_piv[k];
            lu[p] = lik;
            for q in csr.diag[k] + 1..csr.row_ptr[k + 1] {
                let t = marker[csr.col_idx[q] as usize];
                if t != usize::MAX {
                    lu[t] -= lik * lu[q];
                }
            }
        }
        for p in lo..hi {
            marker[csr.col_idx[p] as usize] = usize::MAX;
        }
        let u = lu[d];
        if symmetric && (u <= 0.0 || u.is_nan()) {
            return Err(SolverError::NotPositiveDefinite { context, index: i });
        }
        if u == 0.0 || !u.is_finite() {
            return Err(SolverError::ZeroPivot { context, row: i });
        }
        inv_piv[i] = 1.0 / u;
    }
    Ok(())
}

/// `x ← P x` for SSOR(ω): forward sweep, diagonal scaling, backward sweep.
fn ssor_apply(csr: &Csr, vals: &[f64], omega: f64, diag: &[f64], x: &mut [f64]) {
    let n = csr.n();
    // (D/ω + L) y = x
    for i in 0..n {
        let (lo, d) = (csr.row_ptr[i], csr.diag[i]);
        let mut s = x[i];
        for p in lo..d {
            s -= vals[p] * x[csr.col_idx[p] as usize];
        }
        x[i] = s * omega / diag[i];
    }
    // y ← (D/ω) y · (2 − ω)/ω, the constant folded in here
    let c = (2.0 - omega) / omega;
    for (xi, &di) in x.iter_mut().zip(diag) {
        *xi *= di / omega * c;
    }
    // (D/ω + U) x = y
    for i in (0..n).rev() {
        let (d, hi) = (csr.diag[i], csr.row_ptr[i + 1]);
        let mut s = x[i];
        for p in d + 1..hi {
            s -= vals[p] * x[csr.col_idx[p] as usize];
        }
        x[i] = s * omega / diag[i];
    }
}

/// A preconditioner borrowed together with the matrix it was computed from, as a faer
/// [`Precond`] (crate-internal).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PrecondOp<'a> {
    pub(crate) data: &'a PrecondData,
    pub(crate) csr: &'a Csr,
    pub(crate) vals: &'a [f64],
}

/// The system matrix in row form as a faer [`LinOp`] (crate-internal).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MatOp<'a> {
    pub(crate) csr: &'a Csr,
    pub(crate) vals: &'a [f64],
}

/// Runs `f(input, output)` on each column pair, through scratch when a column is strided.
fn for_each_col(
    n: usize,
    mut out: MatMut<'_, f64>,
    rhs: MatRef<'_, f64>,
    stack: &mut MemStack,
    f: impl Fn(&[f64], &mut [f64]),
) {
    for j in 0..rhs.ncols() {
        let r = rhs.col(j);
        let o = out.rb_mut().col_mut(j);
        match (r.try_as_col_major(), o.try_as_col_major_mut()) {
            (Some(r), Some(o)) => f(r.as_slice(), o.as_slice_mut()),
            _ => {
                let (mut a, stack) = stack.make_with::<f64>(n, |i| rhs[(i, j)]);
                let (mut b, _) = stack.make_with::<f64>(n, |_| 0.0);
                f(&a, &mut b);
                a.copy_from_slice(&b);
                for i in 0..n {
                    out[(i, j)] = a[i];
                }
            }
        }
    }
}

fn col_scratch(n: usize) -> StackReq {
    StackReq::new::<f64>(n).and(StackReq::new::<f64>(n))
}

impl LinOp<f64> for MatOp<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        col_scratch(self.csr.n())
    }
    fn nrows(&self) -> usize {
        self.csr.n()
    }
    fn ncols(&self) -> usize {
        self.csr.n()
    }
    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, stack: &mut MemStack) {
        for_each_col(self.csr.n(), out, rhs, stack, |x, y| {
            self.csr.spmv(self.vals, x, y)
        });
    }
    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        self.apply(out, rhs, par, stack);
    }
}

impl LinOp<f64> for PrecondOp<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        col_scratch(self.csr.n())
    }
    fn nrows(&self) -> usize {
        self.csr.n()
    }
    fn ncols(&self) -> usize {
        self.csr.n()
    }
    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, stack: &mut MemStack) {
        for_each_col(self.csr.n(), out, rhs, stack, |x, y| {
            y.copy_from_slice(x);
            self.data.apply_in_place(self.csr, self.vals, y);
        });
    }
    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        self.apply(out, rhs, par, stack);
    }
}

impl Precond<f64> for PrecondOp<'_> {
    fn apply_in_place_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        col_scratch(self.csr.n())
    }
    fn apply_in_place(&self, mut rhs: MatMut<'_, f64>, _par: Par, stack: &mut MemStack) {
        let n = self.csr.n();
        for j in 0..rhs.ncols() {
            if let Some(c) = rhs.rb_mut().col_mut(j).try_as_col_major_mut() {
                self.data
                    .apply_in_place(self.csr, self.vals, c.as_slice_mut());
            } else {
                let (mut a, _) = stack.make_with::<f64>(n, |i| rhs[(i, j)]);
                self.data.apply_in_place(self.csr, self.vals, &mut a);
                for i in 0..n {
                    rhs[(i, j)] = a[i];
                }
            }
        }
    }
    fn conj_apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply_in_place(rhs, par, stack);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SparseMatrix;
    use faer::Mat;
    use faer::prelude::*;
    use faer::sparse::Triplet;

    /// tridiag(−1, 3, −1) of size n.
    fn tridiag(n: usize) -> (Csr, Vec<f64>, crate::SparseMatrix) {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 3.0));
            if i > 0 {
                t.push(Triplet::new(i, i - 1, -1.0));
                t.push(Triplet::new(i - 1, i, -1.0));
            }
        }
        let a = SparseMatrix::try_new_from_triplets(n, n, &t).unwrap();
        let csr = Csr::new(&a).unwrap();
        let mut vals = vec![0.0; csr.nnz()];
        csr.gather(&a, &mut vals).unwrap();
        (csr, vals, a)
    }

    /// For a tridiagonal matrix ILU(0) and IC(0) have no dropped fill: `P A x = x`.
    #[test]
    fn incomplete_factorisations_are_exact_without_fill() {
        let (csr, vals, _) = tridiag(12);
        for kind in [Preconditioner::Ilu0, Preconditioner::Ic0] {
            let mut p = PrecondData::new(kind, &csr).unwrap();
            p.refresh(&csr, &vals).unwrap();
            let x: Vec<f64> = (0..12).map(|i| (i as f64).sin() + 2.0).collect();
            let mut y = vec![0.0; 12];
            csr.spmv(&vals, &x, &mut y);
            p.apply_in_place(&csr, &vals, &mut y);
            for (a, b) in x.iter().zip(&y) {
                approx::assert_relative_eq!(*a, *b, max_relative = 1e-13);
            }
        }
    }

    /// SSOR and IC(0) are symmetric operators (`uᵀ P v = vᵀ P u`), as CG needs.
    #[test]
    fn symmetric_preconditioners_are_symmetric() {
        let (csr, vals, _) = tridiag(9);
        for kind in [
            Preconditioner::Ssor { omega: 1.3 },
            Preconditioner::Ic0,
            Preconditioner::Jacobi,
        ] {
            let mut p = PrecondData::new(kind, &csr).unwrap();
            p.refresh(&csr, &vals).unwrap();
            let u: Vec<f64> = (0..9).map(|i| (i as f64 * 0.7).cos()).collect();
            let v: Vec<f64> = (0..9).map(|i| (i as f64 * 1.3).sin()).collect();
            let (mut pu, mut pv) = (u.clone(), v.clone());
            p.apply_in_place(&csr, &vals, &mut pu);
            p.apply_in_place(&csr, &vals, &mut pv);
            let a: f64 = v.iter().zip(&pu).map(|(x, y)| x * y).sum();
            let b: f64 = u.iter().zip(&pv).map(|(x, y)| x * y).sum();
            approx::assert_relative_eq!(a, b, max_relative = 1e-13);
        }
    }

    #[test]
    fn ssor_omega_is_checked() {
        for omega in [0.0, 2.0, -1.0, f64::NAN] {
            assert!(Preconditioner::Ssor { omega }.validate().is_err());
        }
        assert!(Preconditioner::Ssor { omega: 1.0 }.validate().is_ok());
    }

    /// The 5-point operator on an m × m grid plus `c` times a central difference in x
    /// (non-symmetric for `c ≠ 0`), with the diagonal `4 + shift`.
    fn grid(m: usize, c: f64, shift: f64) -> (Csr, Vec<f64>, SparseMatrix) {
        let n = m * m;
        let mut t = Vec::new();
        for j in 0..m {
            for i in 0..m {
                let k = i + m * j;
                t.push(Triplet::new(k, k, 4.0 + shift));
                if i + 1 < m {
                    t.push(Triplet::new(k, k + 1, -1.0 + c));
                }
                if i > 0 {
                    t.push(Triplet::new(k, k - 1, -1.0 - c));
                }
                if j + 1 < m {
                    t.push(Triplet::new(k, k + m, -1.0));
                }
                if j > 0 {
                    t.push(Triplet::new(k, k - m, -1.0));
                }
            }
        }
        let a = SparseMatrix::try_new_from_triplets(n, n, &t).unwrap();
        let csr = Csr::new(&a).unwrap();
        let mut vals = vec![0.0; csr.nnz()];
        csr.gather(&a, &mut vals).unwrap();
        (csr, vals, a)
    }

    /// The dense matrix of the operator `P` of `kind` (column j = P e_j).
    fn operator(kind: Preconditioner, csr: &Csr, vals: &[f64]) -> Mat<f64> {
        let n = csr.n();
        let mut p = PrecondData::new(kind, csr).unwrap();
        p.refresh(csr, vals).unwrap();
        let mut m = Mat::zeros(n, n);
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            p.apply_in_place(csr, vals, &mut e);
            for (i, v) in e.into_iter().enumerate() {
                m[(i, j)] = v;
            }
        }
        m
    }

    /// Saad's characterisation of ILU(0) (§10.3.2): the product `L̃U` equals `A` on the pattern
    /// of `A` (the dropped fill lies outside it). `P⁻¹ = L̃U` is recovered from the operator
    /// `P` by a dense LU (faer) and compared with `A` on its pattern; for symmetric `A`, IC(0)'s
    /// `Uᵀ D_U⁻¹ U` is the same product. On a 4 × 4 grid (5-point stencil, so fill is
    /// dropped), non-symmetric for ILU(0) and symmetric for both.
    #[test]
    fn incomplete_factors_reproduce_a_on_its_pattern() {
        for (kind, c) in [
            (Preconditioner::Ilu0, 0.0),
            (Preconditioner::Ilu0, 0.4),
            (Preconditioner::Ic0, 0.0),
        ] {
            let (csr, vals, a) = grid(4, c, 0.0);
            let n = csr.n();
            let p = operator(kind, &csr, &vals);
            // P⁻¹ by LU (P is well conditioned here).
            let lu = p
                .partial_piv_lu()
                .solve(Mat::<f64>::identity(n, n).as_ref());
            let ad = a.as_ref().to_dense();
            let s = a.symbolic();
            let mut dropped = 0.0f64;
            for j in 0..n {
                for p in s.col_range(j) {
                    let i = s.row_idx()[p] as usize;
                    assert!(
                        (lu[(i, j)] - ad[(i, j)]).abs() < 1e-12,
                        "{kind:?} c = {c}: ({i}, {j}): {} vs {}",
                        lu[(i, j)],
                        ad[(i, j)]
                    );
                }
                for i in 0..n {
                    dropped = dropped.max((lu[(i, j)] - ad[(i, j)]).abs());
                }
            }
            // Fill was dropped: P⁻¹ ≠ A off the pattern.
            assert!(dropped > 1e-3, "{kind:?}: {dropped}");
        }
    }

    /// SSOR(ω) is `P⁻¹ = ω/(2−ω)·(D/ω + L)(D/ω)⁻¹(D/ω + U)` (L, D, U: strict lower, diagonal,
    /// strict upper part of A): `P⁻¹ (P e_j) = e_j`, the product formed densely here, on a
    /// non-symmetric matrix (so L and U differ) for several ω; Jacobi is `P = D⁻¹`.
    #[test]
    fn ssor_and_jacobi_are_the_textbook_operators() {
        let (csr, vals, a) = grid(3, 0.3, 0.5);
        let n = csr.n();
        let ad = a.as_ref().to_dense();
        for omega in [0.7, 1.0, 1.6] {
            let p = operator(Preconditioner::Ssor { omega }, &csr, &vals);
            // D/ω + L (`side` Less) or D/ω + U (`side` Greater), dense.
            let triangle = |side: std::cmp::Ordering| {
                Mat::from_fn(n, n, |i, j| match j.cmp(&i) {
                    std::cmp::Ordering::Equal => ad[(i, i)] / omega,
                    o if o == side => ad[(i, j)],
                    _ => 0.0,
                })
            };
            let lower = triangle(std::cmp::Ordering::Less);
            let upper = triangle(std::cmp::Ordering::Greater);
            let inv_d = Mat::from_fn(n, n, |i, j| {
                if i == j {
                    omega / (2.0 - omega) * omega / ad[(i, i)]
                } else {
                    0.0
                }
            });
            let id = &lower * &inv_d * &upper * &p;
            for i in 0..n {
                for j in 0..n {
                    let e = if i == j { 1.0 } else { 0.0 };
                    assert!(
                        (id[(i, j)] - e).abs() < 1e-13,
                        "ω {omega}: ({i}, {j}) {}",
                        id[(i, j)]
                    );
                }
            }
        }
        let p = operator(Preconditioner::Jacobi, &csr, &vals);
        for i in 0..n {
            for j in 0..n {
                let e = if i == j { 1.0 / ad[(i, i)] } else { 0.0 };
                assert_eq!(p[(i, j)], e, "({i}, {j})");
            }
        }
        let none = operator(Preconditioner::None, &csr, &vals);
        assert_eq!(none, Mat::<f64>::identity(n, n));
    }

    /// The faer views (`MatOp` as `LinOp`, `PrecondOp` as `LinOp` and `Precond`) give the
    /// products of the crate's own routines for every column, whether the columns are
    /// contiguous or strided (then through scratch of the size the view asks for), and their
    /// conjugate forms are the same real operators.
    #[test]
    fn faer_views_apply_the_same_operators_to_strided_columns() {
        use faer::dyn_stack::MemBuffer;
        let (csr, vals, _) = grid(3, 0.3, 0.5);
        let n = csr.n();
        let mut data = PrecondData::new(Preconditioner::Ilu0, &csr).unwrap();
        data.refresh(&csr, &vals).unwrap();
        let op = MatOp {
            csr: &csr,
            vals: &vals,
        };
        let pc = PrecondOp {
            data: &data,
            csr: &csr,
            vals: &vals,
        };
        assert_eq!(
            (op.nrows(), op.ncols(), pc.nrows(), pc.ncols()),
            (n, n, n, n)
        );
        // Two right-hand sides, stored row-major (a transposed view: strided columns).
        let cols: Vec<Vec<f64>> = (0..2)
            .map(|j| (0..n).map(|i| ((i + 3 * j) as f64 * 0.7).sin()).collect())
            .collect();
        let rows = Mat::<f64>::from_fn(2, n, |j, i| cols[j][i]);
        let strided = rows.as_ref().transpose();
        let contiguous = Mat::<f64>::from_fn(n, 2, |i, j| cols[j][i]);
        let want_a: Vec<Vec<f64>> = cols
            .iter()
            .map(|c| {
                let mut y = vec![0.0; n];
                csr.spmv(&vals, c, &mut y);
                y
            })
            .collect();
        let want_p: Vec<Vec<f64>> = cols
            .iter()
            .map(|c| {
                let mut y = c.clone();
                data.apply_in_place(&csr, &vals, &mut y);
                y
            })
            .collect();
        let check = |out: &Mat<f64>, want: &[Vec<f64>], what: &str| {
            for (j, w) in want.iter().enumerate() {
                for i in 0..n {
                    assert_eq!(out[(i, j)], w[i], "{what}: ({i}, {j})");
                }
            }
        };
        for (name, rhs) in [("strided", strided), ("contiguous", contiguous.as_ref())] {
            for conj in [false, true] {
                let what = format!("{name}, conj {conj}");
                let mut buf = MemBuffer::new(op.apply_scratch(2, Par::Seq));
                let mut out = Mat::<f64>::zeros(n, 2);
                if conj {
                    op.conj_apply(out.as_mut(), rhs, Par::Seq, MemStack::new(&mut buf));
                } else {
                    op.apply(out.as_mut(), rhs, Par::Seq, MemStack::new(&mut buf));
                }
                check(&out, &want_a, &format!("A, {what}"));
                let mut buf = MemBuffer::new(pc.apply_scratch(2, Par::Seq));
                let mut out = Mat::<f64>::zeros(n, 2);
                if conj {
                    LinOp::conj_apply(&pc, out.as_mut(), rhs, Par::Seq, MemStack::new(&mut buf));
                } else {
                    LinOp::apply(&pc, out.as_mut(), rhs, Par::Seq, MemStack::new(&mut buf));
                }
                check(&out, &want_p, &format!("P, {what}"));
                // In place: on a copy with the same layout.
                let mut buf = MemBuffer::new(pc.apply_in_place_scratch(2, Par::Seq));
                let mut rows_copy = Mat::<f64>::from_fn(2, n, |j, i| cols[j][i]);
                let mut col_copy = Mat::<f64>::from_fn(n, 2, |i, j| cols[j][i]);
                let target = if name == "strided" {
                    rows_copy.as_mut().transpose_mut()
                } else {
                    col_copy.as_mut()
                };
                if conj {
                    pc.conj_apply_in_place(target, Par::Seq, MemStack::new(&mut buf));
                } else {
                    Precond::apply_in_place(&pc, target, Par::Seq, MemStack::new(&mut buf));
                }
                let done = if name == "strided" {
                    Mat::<f64>::from_fn(n, 2, |i, j| rows_copy[(j, i)])
                } else {
                    col_copy
                };
                check(&done, &want_p, &format!("P in place, {what}"));
            }
        }
    }
}
