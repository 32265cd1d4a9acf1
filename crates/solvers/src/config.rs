//! Solver configuration: which method, which preconditioner, which tolerances.

use serde::{Deserialize, Serialize};

use crate::{Preconditioner, Result, SolverError};

/// Tolerances and iteration cap of the Krylov methods.
///
/// An iteration stops when `‖b − A x‖₂ ≤ max(abs_tol, rel_tol · ‖b‖₂)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KrylovParams {
    /// Tolerance relative to `‖b‖₂`. Default `1e-10`.
    pub rel_tol: f64,
    /// Absolute tolerance on `‖r‖₂`. Default `0`.
    pub abs_tol: f64,
    /// Iteration cap (GMRES: Arnoldi steps over all cycles). Default `10 000`.
    pub max_iters: usize,
}

impl Default for KrylovParams {
    fn default() -> Self {
        Self {
            rel_tol: 1e-10,
            abs_tol: 0.0,
            max_iters: 10_000,
        }
    }
}

impl KrylovParams {
    /// Checks that the tolerances are finite and non-negative and not both zero, and that the
    /// iteration cap is at least 1.
    ///
    /// # Errors
    /// [`SolverError::InvalidParameter`] naming the parameter (`params.rel_tol`,
    /// `params.abs_tol`, `params` for two zero tolerances, `params.max_iters`).
    pub fn validate(&self) -> Result<()> {
        for (key, t) in [
            ("params.rel_tol", self.rel_tol),
            ("params.abs_tol", self.abs_tol),
        ] {
            let ok = t.is_finite() && t >= 0.0;
            if !ok {
                return Err(SolverError::InvalidParameter {
                    key,
                    reason: format!(
                        "must be finite and non-negative, got {}",
                        crate::error::Num(t)
                    ),
                });
            }
        }
        if self.rel_tol == 0.0 && self.abs_tol == 0.0 {
            return Err(SolverError::InvalidParameter {
                key: "params",
                reason: "rel_tol and abs_tol are both zero (one must be positive)".into(),
            });
        }
        if self.max_iters == 0 {
            return Err(SolverError::InvalidParameter {
                key: "params.max_iters",
                reason: "must be at least 1, got 0".into(),
            });
        }
        Ok(())
    }
}

/// The linear solver method.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(
    rename_all = "snake_case",
    deny_unknown_fields,
    expecting = "a method: \"cg\", \"bicgstab\", \"cholesky\", \"lu\" or { gmres = { restart = M } }"
)]
pub enum Method {
    /// Preconditioned conjugate gradients (symmetric positive definite matrices): motile's own
    /// loop, or faer's by [`KrylovSolver::set_faer_cg`](crate::KrylovSolver::set_faer_cg).
    #[default]
    Cg,
    /// Restarted GMRES(m) with right preconditioning (any non-singular matrix), ours.
    Gmres {
        /// Krylov vectors per cycle, m ≥ 1 (typically 30–50; more than the dimension n means n).
        restart: usize,
    },
    /// BiCGSTAB with right preconditioning (non-symmetric matrices), ours.
    Bicgstab,
    /// Sparse Cholesky `LLᵀ` (symmetric positive definite), faer's; no preconditioner.
    Cholesky,
    /// Sparse LU with partial pivoting (any non-singular matrix), faer's; no preconditioner.
    Lu,
}

impl Method {
    /// Whether this is a direct (factorising) method.
    pub fn is_direct(&self) -> bool {
        matches!(self, Self::Cholesky | Self::Lu)
    }
}

/// A complete linear-solver choice; [`build_solver`](crate::build_solver) turns it into a
/// solver.
///
/// The default is CG with the Jacobi preconditioner, the thesis' choice for the symmetric
/// systems `3M + 2τA`. `precond` and `params` are ignored by the direct methods (but must be
/// valid all the same), `check_residual` by the Krylov methods (which always know their
/// residual).
///
/// ```
/// use motile_solvers::{KrylovParams, Method, Preconditioner, SolverConfig};
/// let cfg = SolverConfig {
///     method: Method::Gmres { restart: 30 },
///     precond: Preconditioner::Ilu0,
///     params: KrylovParams { rel_tol: 1e-12, ..Default::default() },
///     ..Default::default()
/// };
/// assert!(cfg.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverConfig {
    /// The method.
    pub method: Method,
    /// The preconditioner of a Krylov method.
    pub precond: Preconditioner,
    /// Tolerances of a Krylov method.
    pub params: KrylovParams,
    /// Direct methods: compute the true residual `‖b − A x‖₂/‖b‖₂` after every solve (one
    /// sparse product, about a fifth of a Cholesky substitution on the thesis mesh) and report
    /// it in [`SolveInfo::rel_residual`](crate::SolveInfo::rel_residual); `false` skips the
    /// product and reports NaN ("not computed"). Either way a non-finite solution is an error,
    /// and a numerically singular matrix is refused at factorisation (pivot test for Cholesky,
    /// condition estimate for LU; see [`SolverError::NumericallySingular`](crate::SolverError)).
    /// Default `true`.
    pub check_residual: bool,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            method: Method::default(),
            precond: Preconditioner::default(),
            params: KrylovParams::default(),
            check_residual: true,
        }
    }
}

impl SolverConfig {
    /// CG with `precond` and default tolerances.
    pub fn cg(precond: Preconditioner) -> Self {
        Self {
            method: Method::Cg,
            precond,
            ..Default::default()
        }
    }

    /// GMRES(`restart`) with `precond` and default tolerances.
    pub fn gmres(restart: usize, precond: Preconditioner) -> Self {
        Self {
            method: Method::Gmres { restart },
            precond,
            ..Default::default()
        }
    }

    /// BiCGSTAB with `precond` and default tolerances.
    pub fn bicgstab(precond: Preconditioner) -> Self {
        Self {
            method: Method::Bicgstab,
            precond,
            ..Default::default()
        }
    }

    /// Sparse Cholesky.
    pub fn cholesky() -> Self {
        Self {
            method: Method::Cholesky,
            precond: Preconditioner::None,
            ..Default::default()
        }
    }

    /// Sparse LU.
    pub fn lu() -> Self {
        Self {
            method: Method::Lu,
            precond: Preconditioner::None,
            ..Default::default()
        }
    }

    /// The same configuration with the residual check of direct solves on or off (see
    /// [`SolverConfig::check_residual`]).
    pub fn with_residual_check(self, check_residual: bool) -> Self {
        Self {
            check_residual,
            ..self
        }
    }

    /// The same configuration with other tolerances.
    pub fn with_params(self, params: KrylovParams) -> Self {
        Self { params, ..self }
    }

    /// Checks the parameters: GMRES restart ≥ 1, SSOR ω in (0, 2), valid tolerances and
    /// iteration cap ([`KrylovParams::validate`]). The preconditioner and the tolerances are
    /// checked for the direct methods too, which ignore them, so that a configuration is valid
    /// or not whatever its method.
    ///
    /// # Errors
    /// [`SolverError::InvalidParameter`] naming the offending parameter.
    pub fn validate(&self) -> Result<()> {
        if let Method::Gmres { restart: 0 } = self.method {
            return Err(SolverError::InvalidParameter {
                key: "method.gmres.restart",
                reason: "must be at least 1, got 0".into(),
            });
        }
        self.precond.validate()?;
        self.params.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The constructors give the method and preconditioner asked for (none for the direct
    /// methods, which ignore it), the default tolerances and the residual check on;
    /// `is_direct` tells the factorising methods from the Krylov ones.
    #[test]
    fn constructors_and_is_direct() {
        let with = |method, precond| SolverConfig {
            method,
            precond,
            params: KrylovParams::default(),
            check_residual: true,
        };
        let pc = Preconditioner::Ic0;
        for (cfg, expected, direct) in [
            (SolverConfig::cg(pc), with(Method::Cg, pc), false),
            (
                SolverConfig::gmres(30, pc),
                with(Method::Gmres { restart: 30 }, pc),
                false,
            ),
            (
                SolverConfig::bicgstab(pc),
                with(Method::Bicgstab, pc),
                false,
            ),
            (
                SolverConfig::cholesky(),
                with(Method::Cholesky, Preconditioner::None),
                true,
            ),
            (
                SolverConfig::lu(),
                with(Method::Lu, Preconditioner::None),
                true,
            ),
        ] {
            assert_eq!(cfg, expected);
            assert_eq!(cfg.method.is_direct(), direct, "{cfg:?}");
        }
    }
}
