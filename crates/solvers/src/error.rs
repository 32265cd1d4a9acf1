//! The error type of `motile-solvers`.

/// Why a linear solve, a factorisation, a preconditioner set-up or a time step failed.
///
/// Every variant carries what is needed to find the problem: the method, the iteration, the
/// residual, the row or pivot. Callers match on it; messages are lower case.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolverError {
    /// An iterative method reached its iteration cap before meeting the tolerance, or CG or
    /// BiCGSTAB stopped on a recursively updated residual that met it while the true residual,
    /// recomputed, exceeds it by more than
    /// [`TRUE_RESIDUAL_MARGIN`](crate::TRUE_RESIDUAL_MARGIN): a singular, inconsistent system
    /// (a pure Neumann problem with `∫f ≠ 0`) or a tolerance below the accuracy the matrix's
    /// conditioning allows.
    #[error(
        "{method} did not converge in {iterations} iterations (relative residual {residual:e})"
    )]
    NotConverged {
        /// The method: `"cg"`, `"gmres"` or `"bicgstab"`.
        method: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Final relative residual `‖b − A x‖ / ‖b‖` (the true residual, recomputed).
        residual: f64,
    },
    /// An iterative method broke down: a division by (numerically) zero or a non-finite value
    /// appeared inside the recurrence, typically because the matrix is singular or the method
    /// does not suit it (BiCGSTAB with `r̃ · A p = 0`).
    #[error("{method} broke down at iteration {iteration}")]
    Breakdown {
        /// The method: `"cg"`, `"gmres"` or `"bicgstab"`.
        method: &'static str,
        /// Iteration (counted from 1) at which the breakdown was detected.
        iteration: usize,
    },
    /// A matrix or vector has the wrong size.
    #[error("dimension mismatch for {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which argument: `"rhs"`, `"solution"`, `"matrix columns"`, `"state u"`, …
        what: &'static str,
        /// The size the solver was set up for.
        expected: usize,
        /// The size it was given.
        found: usize,
    },
    /// A factorisation that needs a symmetric positive definite matrix met a non-positive pivot,
    /// or CG met a direction with `pᵀ A p ≤ 0`.
    #[error("matrix is not positive definite ({context}, index {index})")]
    NotPositiveDefinite {
        /// Where: `"cholesky"`, `"ic(0)"` or `"cg"`.
        context: &'static str,
        /// The row (from 0, of the matrix given, whatever the factorisation's ordering) of the
        /// first non-positive pivot for factorisations, the iteration for CG.
        index: usize,
    },
    /// A method for symmetric matrices (Cholesky, CG) was given a matrix whose entries `a_ij`
    /// and `a_ji` differ beyond rounding (see [`SYMMETRY_TOLERANCE`](crate::SYMMETRY_TOLERANCE)).
    #[error(
        "matrix is not symmetric ({context}: entries ({row}, {col}) and ({col}, {row}) differ); use lu, gmres or bicgstab"
    )]
    NotSymmetric {
        /// Where: `"cholesky"` or `"cg"`.
        context: &'static str,
        /// Row of the first differing entry found.
        row: usize,
        /// Its column.
        col: usize,
    },
    /// A direct solver found the matrix singular: structurally (LU), with a zero column or
    /// pivot (LU's condition estimate at factorisation gave infinities), or a solve produced
    /// non-finite values from finite input.
    #[error("matrix is singular ({context})")]
    Singular {
        /// Where: `"lu"` (structural, or numerical zero pivot) or `"cholesky"`.
        context: &'static str,
    },
    /// A direct solver found the matrix numerically singular: so ill-conditioned that its
    /// solution has no correct digits. At factorisation, whether or not the residual check is
    /// on: Cholesky (simplicial or supernodal factor), a pivot `L_jj²/a_jj` of the diagonally
    /// scaled matrix below `n·ε`, which bounds its condition number below by `1/(n·ε)`; LU, a
    /// condition estimate (one solve with `A`, one with `Aᵀ`) that bounds the condition number
    /// `κ₁` of the column-scaled matrix `A C` below by `1/(n·ε)`. At a solve with the residual
    /// check on:
    /// `‖b − Ax‖/‖b‖` above [`RESIDUAL_LIMIT`](crate::RESIDUAL_LIMIT), or NaN (the product
    /// `A x` overflowed).
    #[error("matrix is numerically singular ({context}): {what} = {value:e}")]
    NumericallySingular {
        /// Where: `"cholesky"` or `"lu"`.
        context: &'static str,
        /// What was measured: `"smallest pivot L_jj²/a_jj"`, `"reciprocal condition estimate
        /// 1/κ₁ of the column-scaled matrix"` (LU) or `"relative residual"`.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A preconditioner needs a non-zero pivot (diagonal entry) that is zero or missing.
    #[error("zero or missing pivot in row {row} ({context})")]
    ZeroPivot {
        /// The preconditioner: `"jacobi"`, `"ssor"`, `"ilu(0)"` or `"ic(0)"`.
        context: &'static str,
        /// The row whose pivot vanished.
        row: usize,
    },
    /// A matrix value or vector entry is NaN or infinite.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which input: `"matrix"`, `"rhs"`, `"initial guess"`, `"load"`, …
        what: &'static str,
        /// Index into the value array or vector.
        index: usize,
    },
    /// `update` was given a matrix whose sparsity pattern differs from the one the solver was
    /// built for (or a stepper was given mass and stiffness matrices on different patterns).
    #[error("sparsity pattern differs from the one the solver was set up for ({what})")]
    PatternChanged {
        /// Which matrix: `"system"`, `"mass"`, `"stiffness"`.
        what: &'static str,
    },
    /// A solver set-up that cannot be used (τ ≤ 0, a restored state of another scheme, a
    /// direct method given to the Krylov solver).
    #[error("invalid configuration: {reason}")]
    InvalidConfig {
        /// What is wrong, in words.
        reason: &'static str,
    },
    /// A saved stepper state ([`crate::ImexState`]) of another scheme or time step than the
    /// stepper asked to restore it.
    #[error("the saved state's {what} is {saved}, this stepper's is {expected}")]
    StateMismatch {
        /// `"scheme"` or `"time step"`.
        what: &'static str,
        /// The saved state's (`sbdf2`, `0.002`).
        saved: String,
        /// The stepper's.
        expected: String,
    },
    /// A parameter of a [`SolverConfig`](crate::SolverConfig) is out of range (GMRES restart 0,
    /// SSOR ω outside (0, 2), a tolerance that is negative or not finite, both tolerances zero,
    /// an iteration cap of 0), whatever the method.
    #[error("invalid {key}: {reason}")]
    InvalidParameter {
        /// The parameter as a key of the configuration's TOML form: `"params.rel_tol"`,
        /// `"params.abs_tol"`, `"params"` (both tolerances zero), `"params.max_iters"`,
        /// `"precond.ssor.omega"` or `"method.gmres.restart"`.
        key: &'static str,
        /// What it must satisfy and the value given, e.g. `must be finite and non-negative, got
        /// -1`.
        reason: String,
    },
    /// Memory for a factorisation or workspace could not be allocated.
    #[error("out of memory ({context})")]
    OutOfMemory {
        /// Where: `"cholesky"`, `"lu"`.
        context: &'static str,
    },
}

/// `Result` with [`SolverError`] as the default error.
pub type Result<T, E = SolverError> = std::result::Result<T, E>;

/// A number in a message as `{}` prints it, but in scientific notation where that would be long
/// or mostly zeros (|x| ≥ 10¹⁶ or 0 < |x| < 10⁻⁴): `1e300`, not 301 digits.
pub(crate) struct Num(pub(crate) f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && a != 0.0 && !(1e-4..1e16).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Num;

    /// As `motile_mesh::Num` (which this crate, depending on no mesh, cannot use): scientific
    /// notation exactly outside `[10⁻⁴, 10¹⁶)` in magnitude.
    #[test]
    fn num_switches_notation_at_the_documented_bounds() {
        for (x, s) in [
            (1e-4, "0.0001"),
            (9.99e-5, "9.99e-5"),
            (-9.99e-5, "-9.99e-5"),
            (9.9e15, "9900000000000000"),
            (1e16, "1e16"),
            (-1e16, "-1e16"),
            (0.0, "0"),
            (-2.5, "-2.5"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(Num(x).to_string(), s, "{x}");
        }
    }
}
