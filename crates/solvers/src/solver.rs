//! The one linear-solver interface and its constructor.

use crate::{DirectSolver, KrylovSolver, Method, Result, SolverConfig, SparseMatrix};

/// What a successful solve reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveInfo {
    /// Iterations of a Krylov method (GMRES: Arnoldi steps); 0 for a direct solve or when the
    /// initial guess already met the tolerance.
    pub iterations: usize,
    /// The true relative residual `‖b − A x‖₂ / ‖b‖₂` of the returned `x` (`‖b − A x‖₂` for
    /// `b = 0`). The Krylov methods compute it directly (GMRES, which decides convergence by
    /// it, and CG and BiCGSTAB after 0 iterations) or recompute it once at the end (CG, motile's
    /// or faer's, and BiCGSTAB, which iterate on a recursively updated residual that can part
    /// from the true one; a true residual above
    /// [`TRUE_RESIDUAL_MARGIN`](crate::TRUE_RESIDUAL_MARGIN) times the threshold is
    /// [`NotConverged`](crate::SolverError::NotConverged), so on `Ok` `‖b − A x‖₂ ≤
    /// TRUE_RESIDUAL_MARGIN · max(abs_tol, rel_tol·‖b‖₂)`). A direct solve computes it with its
    /// residual check on, and reports NaN with it off
    /// ([`SolverConfig::check_residual`](crate::SolverConfig)).
    pub rel_residual: f64,
}

/// A linear solver for `A x = b` on one fixed sparsity pattern.
///
/// Set up once for a pattern (by [`build_solver`] or the concrete constructors), then
/// [`update`](Self::update) with new values as often as they change and [`solve`](Self::solve)
/// as often as needed. Only numeric work is redone by `update`: the factorisation or the
/// preconditioner.
pub trait LinearSolver {
    /// The dimension `n` of the system.
    fn dim(&self) -> usize;

    /// Takes new values of the matrix, on the pattern this solver was built for.
    ///
    /// # Errors
    /// [`SolverError::PatternChanged`](crate::SolverError::PatternChanged) for another pattern,
    /// [`NonFinite`](crate::SolverError::NonFinite) for NaN/∞ values,
    /// [`NotSymmetric`](crate::SolverError::NotSymmetric) for Cholesky and CG, and the factorisation or
    /// preconditioner failures ([`NotPositiveDefinite`](crate::SolverError::NotPositiveDefinite),
    /// [`Singular`](crate::SolverError::Singular), [`ZeroPivot`](crate::SolverError::ZeroPivot)).
    /// After a failed update the solver does not solve with a half-taken matrix: solves return
    /// an error until an update succeeds.
    fn update(&mut self, a: &SparseMatrix) -> Result<()>;

    /// Solves `A x = b`; on entry `x` is the initial guess of an iterative method (typically
    /// the previous time step's solution), on success it is the solution.
    ///
    /// # Errors
    /// [`DimensionMismatch`](crate::SolverError::DimensionMismatch),
    /// [`NonFinite`](crate::SolverError::NonFinite) inputs,
    /// [`NotConverged`](crate::SolverError::NotConverged),
    /// [`Breakdown`](crate::SolverError::Breakdown),
    /// [`NotPositiveDefinite`](crate::SolverError::NotPositiveDefinite) (CG),
    /// [`Singular`](crate::SolverError::Singular) (direct). On error `x` is unspecified.
    fn solve(&mut self, b: &[f64], x: &mut [f64]) -> Result<SolveInfo>;
}

impl<S: LinearSolver + ?Sized> LinearSolver for Box<S> {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn update(&mut self, a: &SparseMatrix) -> Result<()> {
        (**self).update(a)
    }
    fn solve(&mut self, b: &[f64], x: &mut [f64]) -> Result<SolveInfo> {
        (**self).solve(b, x)
    }
}

/// Builds the solver chosen by `config` for the pattern of `a`, and sets it up with the values
/// of `a` (factorisation or preconditioner computed).
///
/// # Errors
/// [`InvalidParameter`](crate::SolverError::InvalidParameter) for bad parameters,
/// [`DimensionMismatch`](crate::SolverError::DimensionMismatch) for a non-square matrix, and the
/// errors of [`LinearSolver::update`].
///
/// # Examples
/// ```
/// use motile_solvers::faer::sparse::Triplet;
/// use motile_solvers::SparseMatrix;
/// use motile_solvers::{build_solver, LinearSolver, Preconditioner, SolverConfig};
/// let a = SparseMatrix::try_new_from_triplets(
///     2, 2, &[Triplet::new(0, 0, 4.0), Triplet::new(1, 0, 1.0),
///             Triplet::new(0, 1, 1.0), Triplet::new(1, 1, 3.0)]).unwrap();
/// let mut s = build_solver(&SolverConfig::cg(Preconditioner::Ic0), &a)?;
/// let mut x = vec![0.0; 2];
/// s.solve(&[1.0, 2.0], &mut x)?;
/// assert!((4.0 * x[0] + x[1] - 1.0).abs() < 1e-9);
/// # Ok::<(), motile_solvers::SolverError>(())
/// ```
pub fn build_solver(
    config: &SolverConfig,
    a: &SparseMatrix,
) -> Result<Box<dyn LinearSolver + Send>> {
    config.validate()?;
    Ok(match config.method {
        Method::Cholesky => {
            Box::new(DirectSolver::cholesky(a)?.with_residual_check(config.check_residual))
        }
        Method::Lu => Box::new(DirectSolver::lu(a)?.with_residual_check(config.check_residual)),
        Method::Cg | Method::Gmres { .. } | Method::Bicgstab => {
            Box::new(KrylovSolver::new(config, a)?)
        }
    })
}
