//! Linear solvers, preconditioners and IMEX time stepping for motile.
//!
//! This crate knows neither meshes nor elements, only faer's sparse matrices
//! ([`SparseMatrix`]: column-compressed, 32-bit [`motile_sparse::Index`]es, `f64` values). It
//! provides
//!
//! - one [`LinearSolver`] interface, built by [`build_solver`] from a [`SolverConfig`]: set up
//!   once for a sparsity pattern, [`update`](LinearSolver::update) with new values,
//!   [`solve`](LinearSolver::solve) from an initial guess, returning [`SolveInfo`] or a typed
//!   [`SolverError`];
//! - Krylov methods ([`krylov`]): preconditioned CG (motile's own loop by default, faer's on
//!   request), BiCGSTAB and restarted GMRES(m) (motile's own), with [`KrylovParams`]
//!   tolerances; every `Ok` reports the true residual of the returned solution;
//! - preconditioners ([`precond`]): Jacobi, SSOR(ω), ILU(0), IC(0);
//! - sparse direct solvers ([`direct`]): faer's Cholesky and LU, symbolic analysis reused for
//!   the pattern, numeric factorisation reused while the values are unchanged;
//! - the IMEX multistep stepper ([`imex`]) for `d/dt(M U) = −K U + F(U, t)`: 1-SBDF, 2-SBDF and
//!   CNAB, on fixed or moving meshes, with save/restore.
//!
//! # Example
//! Solve a 1D Poisson problem by CG with IC(0), then by Cholesky:
//! ```
//! use motile_solvers::faer::sparse::Triplet;
//! use motile_solvers::SparseMatrix;
//! use motile_solvers::{build_solver, LinearSolver, Preconditioner, SolverConfig};
//!
//! let n = 50;
//! let mut t = Vec::new();
//! for i in 0..n {
//!     t.push(Triplet::new(i, i, 2.0));
//!     if i > 0 { t.push(Triplet::new(i, i - 1, -1.0)); t.push(Triplet::new(i - 1, i, -1.0)); }
//! }
//! let a = SparseMatrix::try_new_from_triplets(n, n, &t).unwrap();
//! let b = vec![1.0; n];
//!
//! let mut cg = build_solver(&SolverConfig::cg(Preconditioner::Ic0), &a)?;
//! let mut x = vec![0.0; n];
//! let info = cg.solve(&b, &mut x)?;
//! assert!(info.rel_residual <= 1e-10);
//!
//! let mut chol = build_solver(&SolverConfig::cholesky(), &a)?;
//! let mut y = vec![0.0; n];
//! chol.solve(&b, &mut y)?;
//! assert!(x.iter().zip(&y).all(|(p, q)| (p - q).abs() < 1e-6));
//! # Ok::<(), motile_solvers::SolverError>(())
//! ```
//!
//! # Conventions
//! - A solver is bound to the **pattern** it was built for (dimensions, column pointers, row
//!   indices); values may change at every `update`, the pattern may not
//!   ([`SolverError::PatternChanged`]). All matrices of one finite-element assembler share a
//!   pattern, so systems such as `3M + 2τK` are formed on value arrays.
//! - Vectors are plain `&[f64]`/`&mut [f64]` of length `n`. In `solve(b, x)`, `x` is the
//!   initial guess on entry (ignored by direct solvers) and the solution on exit.
//! - Residuals are Euclidean: a Krylov method stops at `‖b − Ax‖₂ ≤ max(abs_tol, rel_tol·‖b‖₂)`.
//! - Every input is checked for size and finiteness; failures are [`SolverError`] variants
//!   carrying iterations, residuals, rows or pivots. Nothing here panics on bad data.
//! - Results are deterministic: serial faer kernels (`Par::Seq`), and a row-parallel
//!   matrix–vector product whose rows are serial dot products, so a run reproduces bit for bit.

mod config;
mod csr;
pub mod direct;
mod error;
pub mod imex;
pub mod krylov;
pub mod precond;
mod solver;
mod supernodal;

pub use config::{KrylovParams, Method, SolverConfig};
pub use direct::DirectSolver;
pub use error::{Result, SolverError};
pub use imex::{ImexScheme, ImexState, ImexStepper};
pub use krylov::{KrylovSolver, TRUE_RESIDUAL_MARGIN};
pub use precond::Preconditioner;
pub use solver::{LinearSolver, SolveInfo, build_solver};

pub use motile_sparse::SparseMatrix;
/// The faer crate of [`SparseMatrix`] (re-exported from `motile-sparse`), e.g. for
/// [`Triplet`](faer::sparse::Triplet) when building a matrix.
pub use motile_sparse::faer;

/// How far from symmetric a matrix given to Cholesky or CG may be:
/// `|a_ij − a_ji| ≤ SYMMETRY_TOLERANCE · √(|a_ii| |a_jj|)` (see
/// [`SparseMatrix::first_asymmetry`]). Rounding differences of assembled symmetric forms are
/// ~10⁻¹⁶ on that scale; an advection term or a mistaken transpose is of order one.
pub const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// The largest relative residual `‖b − Ax‖/‖b‖` a direct solve may leave (when its residual
/// check is on) before it is [`SolverError::NumericallySingular`]: a backward-stable
/// factorisation leaves about `n·ε·κ(A)`, so more than `10⁻⁸` means a condition number past
/// ~10⁸/(n·ε), where the solution has no correct digits.
pub const RESIDUAL_LIMIT: f64 = 1e-8;

/// [`SolverError::NotSymmetric`] unless `a` is symmetric within [`SYMMETRY_TOLERANCE`]; an
/// exactly symmetric matrix is recognised in one pass.
pub(crate) fn check_symmetric(
    a: &SparseMatrix,
    exactly: bool,
    context: &'static str,
) -> Result<()> {
    if exactly {
        return Ok(());
    }
    match a.first_asymmetry(SYMMETRY_TOLERANCE) {
        Some((row, col)) => Err(SolverError::NotSymmetric { context, row, col }),
        None => Ok(()),
    }
}
