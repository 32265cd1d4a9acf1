//! Krylov solvers: preconditioned CG, restarted GMRES(m) and BiCGSTAB.
//!
//! - **CG** (symmetric positive definite `A` and `P`): ours by default (Hestenes–Stiefel
//!   PCG, Saad Alg. 9.1, with the `x`, `r`, `‖r‖²` updates fused into one pass); faer's
//!   [`faer::matrix_free::conjugate_gradient::conjugate_gradient`] on request
//!   ([`KrylovSolver::set_faer_cg`]).
//! - **BiCGSTAB** (non-symmetric): ours, van der Vorst's method on `A P y = b`, `x = P y`
//!   (right preconditioning, so the monitored residual is the unpreconditioned `b − A x`);
//!   convergence is also tested after the half-step.
//! - **GMRES(m)** (non-symmetric): ours (faer has none). Each cycle minimises
//!   `‖b − A(x₀ + P V y)‖₂` over the Krylov space of `A P` built by Arnoldi with modified
//!   Gram–Schmidt, reduced by Givens rotations (Saad, *Iterative Methods for Sparse Linear
//!   Systems*, Alg. 6.9, §9.3.2). A cycle ends after `m` steps, when the rotated estimate meets
//!   the tolerance, or on a lucky breakdown; at **every restart the true residual** `b − A x` is
//!   recomputed and only it decides convergence. Iterations count Arnoldi steps.
//!
//! **Which implementation, and why.** The issue asked for faer's CG and BiCGSTAB unless a
//! benchmark shows ours faster. faer's CG plugs in through its
//! [`LinOp`](faer::matrix_free::LinOp) / [`Precond`](faer::matrix_free::Precond) traits with our
//! operator (a row-oriented, deterministic, rayon-parallel product) and our preconditioners, and
//! it is kept behind [`KrylovSolver::set_faer_cg`]. But it is a *block* CG: for one right-hand
//! side each iteration still runs small triangular products, a pivoted 1 × 1 Cholesky and
//! permutations, and separate passes for `x`, `r` and `‖r‖`. `motile bench solvers` (same
//! operator, preconditioner, iteration counts) measured on the thesis mesh (r = 5, 5185 dofs,
//! `3M + 2τA`): CG+Jacobi 8.9 ms (faer) vs 3.8 ms (ours) per cold solve, 9.6 vs 2.5 ms warm;
//! CG+IC(0) 4.8 vs 2.8 ms cold; on r = 7 (82 177 dofs) 0.40 vs 0.38 s (the product dominates).
//! (A 2-core machine shared with concurrent builds: the absolute figures are noisy, the ratio at
//! r = 5 held in every run.) So CG is ours by default.
//! BiCGSTAB is **ours**, not faer's [`bicgstab`](faer::matrix_free::bicgstab::bicgstab): faer's
//! has no breakdown test (on `r̂·A p = 0` it divides by zero and iterates on NaN up to the
//! iteration cap) and its no-convergence error reports the *initial* residual. Ours stops with
//! [`SolverError::Breakdown`] at the iteration where `ρ`, `r̂·v` or `ω` vanish, and has the same
//! cost per iteration (two products, two preconditioner applications, no allocation).
//!
//! **Tolerances** (all methods): the iteration stops when `‖r‖₂ ≤ max(abs_tol, rel_tol·‖b‖₂)`.
//! CG and BiCGSTAB test their recursively updated residual; GMRES tests the true residual. The
//! recursive residual can part from the true one `b − A x`: on a singular, inconsistent system
//! (a pure Neumann stiffness matrix with `∫f ≠ 0`) CG drives the recursive residual to `1e-10`
//! while the true one stays `O(‖b‖)` and `x` grows to `1e14`; below the attainable accuracy of
//! an ill-conditioned system (a tolerance under about `ε·κ(A)`) it goes on falling while the
//! true one stagnates. So when CG (ours or faer's) or BiCGSTAB stops as converged, the true
//! residual is **recomputed once** (one product with `A`; none when the initial guess already
//! met the tolerance, whose residual was computed directly), and the solve is
//! [`SolverError::NotConverged`], with the iterations and the true residual, if it exceeds
//! [`TRUE_RESIDUAL_MARGIN`] times the threshold. GMRES already decides convergence by the true
//! residual alone. The returned [`SolveInfo::rel_residual`] is, for every method, the true
//! relative residual `‖b − A x‖₂/‖b‖₂` of the returned `x` (for CG and BiCGSTAB it may exceed
//! the tolerance, by at most the margin); on [`SolverError::NotConverged`] too.
//!
//! A zero right-hand side returns `x = 0` after 0 iterations. Inputs are checked for size and
//! finiteness; a non-finite iterate is reported as [`SolverError::Breakdown`]. A right-hand
//! side whose `‖b‖₂²` would over- or underflow (`‖b‖₂` outside about `[1e-90, 1e90]`: before,
//! `b·1e160` made the threshold ∞ and `b·1e-170` looked like a zero right-hand side, and both
//! returned `x = 0` as converged) is solved as `2^k·b`, its largest entry in `[1, 2)`, from the
//! guess `2^k·x` with `abs_tol` scaled alike, and the solution scaled back: scaling by a power
//! of two is exact, so the tolerances mean what they mean at any scale. A solution that
//! overflows when scaled back is [`SolverError::Breakdown`].

pub(crate) mod bicgstab;
pub(crate) mod cg;
pub(crate) mod gmres;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::matrix_free::InitialGuessStatus;
use faer::matrix_free::conjugate_gradient::{
    CgError, CgParams, conjugate_gradient, conjugate_gradient_scratch,
};
use faer::{MatMut, MatRef, Par};

use crate::csr::{Csr, check_finite, check_len, mul_pow2, norm2_robust, scale_exponent};
use crate::precond::{MatOp, PrecondData, PrecondOp};
use crate::{
    KrylovParams, LinearSolver, Method, Preconditioner, Result, SolveInfo, SolverConfig,
    SolverError, SparseMatrix,
};
use bicgstab::Bicgstab;
use cg::Cg;
use gmres::Gmres;

/// How far above the threshold `max(abs_tol, rel_tol·‖b‖₂)` the true residual `‖b − A x‖₂` of a
/// CG or BiCGSTAB solve may be when the recursively updated residual has met it, before the
/// solve is [`SolverError::NotConverged`] instead of `Ok` (see the module docs).
///
/// The two residuals legitimately differ by round-off: the recursion drifts from `b − A x` by
/// about `ε·k·‖A‖·max‖x_j‖` over `k` iterations, and evaluating `b − A x` errs by about
/// `ε·‖A‖‖x‖`. Solved to `rel_tol` from `1e-8` to `1e-14` (5-point Poisson on 32² and 64²
/// grids, `I + 0.01·K`; CG, faer's CG and BiCGSTAB with no preconditioner, Jacobi and IC(0))
/// the true residual was at most 1.51 times the threshold. A gap of ten is not round-off of a
/// solve that reached its tolerance: it is a singular, inconsistent system (`10¹¹` times the
/// threshold on the pure Neumann disk) or a tolerance below the accuracy the system's
/// conditioning allows, where the recursive residual goes on falling and the true one
/// stagnates (`10⁴`–`10⁷` times on Poisson with a `10⁶` coefficient jump at `rel_tol ≤
/// 1e-12`; 3–13 times on the 64² grid at `1e-15`, about 5ε), and either way `x` does not meet
/// the tolerance asked for. (GMRES, which tests the true residual, does not converge on such
/// a system either: it runs to the iteration cap.)
pub const TRUE_RESIDUAL_MARGIN: f64 = 10.0;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Cg,
    Gmres,
    Bicgstab,
}

/// A preconditioned Krylov solver on a fixed sparsity pattern.
///
/// Built once for a pattern ([`KrylovSolver::new`]): the row-oriented copy of the pattern,
/// the preconditioner's storage, faer's scratch and the GMRES basis are allocated there. Each
/// [`update`](LinearSolver::update) copies the values and recomputes the preconditioner; each
/// [`solve`](LinearSolver::solve) starts from the given `x` and allocates nothing.
pub struct KrylovSolver {
    kind: Kind,
    precond_kind: Preconditioner,
    params: KrylovParams,
    csr: Csr,
    vals: Vec<f64>,
    precond: PrecondData,
    stack: MemBuffer,
    gmres: Option<Gmres>,
    bicgstab: Option<Bicgstab>,
    /// motile's CG loop (the default for CG).
    cg: Option<Cg>,
    /// Use faer's CG loop instead of ours.
    faer_cg: bool,
    r: Vec<f64>,
    /// The right-hand side scaled by a power of two, for a solve whose `‖b‖²` would over- or
    /// underflow.
    b_scaled: Vec<f64>,
    /// Why the last [`update`](LinearSolver::update) failed, if it did: solves are refused
    /// until an update succeeds.
    failed_update: Option<SolverError>,
}

impl std::fmt::Debug for KrylovSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KrylovSolver")
            .field("method", &self.method_name())
            .field("precond", &self.precond_kind)
            .field("params", &self.params)
            .field("n", &self.csr.n())
            .finish_non_exhaustive()
    }
}

impl KrylovSolver {
    /// Sets up the solver of `config` for the pattern of the square matrix `a` and computes the
    /// preconditioner from its values.
    ///
    /// # Errors
    /// [`SolverError::InvalidConfig`] for a direct method, [`SolverError::InvalidParameter`]
    /// for GMRES restart 0, SSOR ω outside (0, 2), a negative tolerance or `max_iters = 0`; [`SolverError::DimensionMismatch`] for a non-square
    /// matrix; the errors of [`update`](LinearSolver::update).
    pub fn new(config: &SolverConfig, a: &SparseMatrix) -> Result<Self> {
        config.validate()?;
        let (kind, restart) = match config.method {
            Method::Cg => (Kind::Cg, 0),
            Method::Gmres { restart } => (Kind::Gmres, restart),
            Method::Bicgstab => (Kind::Bicgstab, 0),
            Method::Cholesky | Method::Lu => {
                return Err(SolverError::InvalidConfig {
                    reason: "a direct method is not a krylov solver",
                });
            }
        };
        let csr = Csr::new(a)?;
        let n = csr.n();
        let precond = PrecondData::new(config.precond, &csr)?;
        let vals = vec![0.0; csr.nnz()];
        let req = {
            let op = MatOp {
                csr: &csr,
                vals: &vals,
            };
            let pc = PrecondOp {
                data: &precond,
                csr: &csr,
                vals: &vals,
            };
            match kind {
                Kind::Cg => conjugate_gradient_scratch(pc, op, 1, Par::Seq),
                Kind::Bicgstab | Kind::Gmres => StackReq::EMPTY,
            }
        };
        let stack = MemBuffer::try_new(req).map_err(|_| SolverError::OutOfMemory {
            context: "krylov workspace",
        })?;
        let gmres = match kind {
            Kind::Gmres => Some(Gmres::new(n, restart)?),
            Kind::Cg | Kind::Bicgstab => None,
        };
        let bicgstab = (kind == Kind::Bicgstab).then(|| Bicgstab::new(n));
        let cg = (kind == Kind::Cg).then(|| Cg::new(n));
        let mut s = Self {
            kind,
            precond_kind: config.precond,
            params: config.params,
            csr,
            vals,
            precond,
            stack,
            gmres,
            bicgstab,
            cg,
            faer_cg: false,
            r: vec![0.0; n],
            b_scaled: vec![0.0; n],
            failed_update: None,
        };
        s.update(a)?;
        Ok(s)
    }

    /// The preconditioner in use.
    pub fn preconditioner(&self) -> Preconditioner {
        self.precond_kind
    }

    /// The tolerances and iteration cap.
    pub fn params(&self) -> &KrylovParams {
        &self.params
    }

    /// Replaces the tolerances and iteration cap.
    ///
    /// # Errors
    /// [`SolverError::InvalidParameter`] as [`KrylovParams::validate`]; the parameters are
    /// then unchanged.
    pub fn set_params(&mut self, params: KrylovParams) -> Result<()> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// Runs CG through faer's loop
    /// ([`faer::matrix_free::conjugate_gradient::conjugate_gradient`]) instead of motile's
    /// own (`false`, the default). Both use the same operator and preconditioner and agree to
    /// round-off; the switch exists so `motile bench solvers` can time one against the other
    /// (see the module docs). No effect on GMRES or BiCGSTAB.
    pub fn set_faer_cg(&mut self, faer: bool) {
        self.faer_cg = faer;
    }

    fn method_name(&self) -> &'static str {
        match self.kind {
            Kind::Cg => "cg",
            Kind::Gmres => "gmres",
            Kind::Bicgstab => "bicgstab",
        }
    }

    /// `‖b − A x‖ / ‖b‖` into the scratch residual.
    fn true_rel_residual(&mut self, b: &[f64], x: &[f64]) -> f64 {
        self.csr.spmv(&self.vals, x, &mut self.r);
        for (ri, bi) in self.r.iter_mut().zip(b) {
            *ri = bi - *ri;
        }
        let bn = norm2_robust(b);
        if bn == 0.0 {
            norm2_robust(&self.r)
        } else {
            norm2_robust(&self.r) / bn
        }
    }

    /// A solve whose recursive residual met the tolerance after `info.iterations` iterations,
    /// confirmed by its true residual (one product; none after 0 iterations, whose residual
    /// was computed directly): `Ok` with the true relative residual, or
    /// [`SolverError::NotConverged`] with it when it exceeds [`TRUE_RESIDUAL_MARGIN`] times the
    /// threshold.
    fn confirm(
        &mut self,
        b: &[f64],
        x: &[f64],
        p: &KrylovParams,
        info: SolveInfo,
    ) -> Result<SolveInfo> {
        if info.iterations == 0 {
            return Ok(info);
        }
        let bn = norm2_robust(b);
        let threshold = p.abs_tol.max(p.rel_tol * bn);
        let rel = self.true_rel_residual(b, x);
        let abs = if bn == 0.0 { rel } else { rel * bn };
        // Written so that a NaN fails.
        if abs <= TRUE_RESIDUAL_MARGIN * threshold {
            Ok(SolveInfo {
                iterations: info.iterations,
                rel_residual: rel,
            })
        } else {
            Err(SolverError::NotConverged {
                method: self.method_name(),
                iterations: info.iterations,
                residual: rel,
            })
        }
    }

    fn not_converged(&mut self, b: &[f64], x: &[f64], iterations: usize) -> SolverError {
        let residual = self.true_rel_residual(b, x);
        SolverError::NotConverged {
            method: self.method_name(),
            iterations,
            residual,
        }
    }
}

impl LinearSolver for KrylovSolver {
    fn dim(&self) -> usize {
        self.csr.n()
    }

    fn update(&mut self, a: &SparseMatrix) -> Result<()> {
        // Until this update succeeds the solver holds no valid matrix: `gather` may stop half
        // way, and a refused matrix is already copied.
        self.failed_update = Some(SolverError::InvalidConfig {
            reason: "the last update failed; update with a valid matrix before solving",
        });
        let exactly_symmetric = self.csr.gather(a, &mut self.vals)?;
        // CG on a non-symmetric matrix converges to nothing in particular, or not at all.
        if self.kind == Kind::Cg
            && !exactly_symmetric
            && let Some((row, col)) =
                self.csr
                    .first_asymmetry(a, &self.vals, crate::SYMMETRY_TOLERANCE)
        {
            let err = SolverError::NotSymmetric {
                context: "cg",
                row,
                col,
            };
            self.failed_update = Some(err.clone());
            return Err(err);
        }
        self.precond.refresh(&self.csr, &self.vals)?;
        self.failed_update = None;
        Ok(())
    }

    fn solve(&mut self, b: &[f64], x: &mut [f64]) -> Result<SolveInfo> {
        if let Some(e) = &self.failed_update {
            return Err(e.clone());
        }
        let n = self.csr.n();
        check_len("rhs", n, b.len())?;
        check_len("solution", n, x.len())?;
        check_finite("rhs", b)?;
        check_finite("initial guess", x)?;
        let k = scale_exponent(b);
        if k == 0 {
            return self.run(b, x, self.params);
        }
        // ‖b‖² would over- or underflow (b·1e160, b·1e-170): the threshold would be ∞ or the
        // right-hand side look zero, and x = 0 be returned as converged. Solve the same system
        // for 2^k·b instead, whose largest entry is in [1, 2): scaling by a power of two is
        // exact, and so is scaling the solution back.
        let mut bs = std::mem::take(&mut self.b_scaled);
        for (s, &v) in bs.iter_mut().zip(b) {
            *s = mul_pow2(v, k);
        }
        for v in x.iter_mut() {
            *v = mul_pow2(*v, k);
        }
        if x.iter().any(|v| !v.is_finite()) {
            // An initial guess 2^1000 times larger than the solution is no guess.
            x.fill(0.0);
        }
        let mut params = self.params;
        params.abs_tol = mul_pow2(params.abs_tol, k).min(f64::MAX);
        let res = self.run(&bs, x, params);
        self.b_scaled = bs;
        for v in x.iter_mut() {
            *v = mul_pow2(*v, -k);
        }
        match res {
            // The solution itself overflows.
            Ok(info) if x.iter().any(|v| !v.is_finite()) => Err(SolverError::Breakdown {
                method: self.method_name(),
                iteration: info.iterations.max(1),
            }),
            other => other,
        }
    }
}

impl KrylovSolver {
    /// [`LinearSolver::solve`] after its checks, with the parameters `p`.
    fn run(&mut self, b: &[f64], x: &mut [f64], p: KrylovParams) -> Result<SolveInfo> {
        let n = self.csr.n();
        let method = self.method_name();
        let op = MatOp {
            csr: &self.csr,
            vals: &self.vals,
        };
        let pc = PrecondOp {
            data: &self.precond,
            csr: &self.csr,
            vals: &self.vals,
        };
        let mut iters = 0usize;
        let outcome = match self.kind {
            Kind::Gmres => {
                let Some(g) = self.gmres.as_mut() else {
                    return Err(SolverError::InvalidConfig {
                        reason: "gmres workspace missing",
                    });
                };
                return g.solve(
                    |x, y| op.csr.spmv(op.vals, x, y),
                    |x| pc.data.apply_in_place(pc.csr, pc.vals, x),
                    &p,
                    b,
                    x,
                );
            }
            Kind::Cg if !self.faer_cg => {
                let Some(w) = self.cg.as_mut() else {
                    return Err(SolverError::InvalidConfig {
                        reason: "cg workspace missing",
                    });
                };
                let res = w.solve(
                    |x, y| op.csr.spmv(op.vals, x, y),
                    |x| pc.data.apply_in_place(pc.csr, pc.vals, x),
                    &p,
                    b,
                    x,
                );
                return match res {
                    Ok(info) => self.confirm(b, x, &p, info),
                    Err(SolverError::NotConverged { iterations, .. }) => {
                        Err(self.not_converged(b, x, iterations))
                    }
                    Err(e) => Err(e),
                };
            }
            Kind::Cg => {
                let params = CgParams {
                    initial_guess: InitialGuessStatus::MaybeNonZero,
                    abs_tolerance: p.abs_tol,
                    rel_tolerance: p.rel_tol,
                    max_iters: p.max_iters,
                    ..Default::default()
                };
                let res = conjugate_gradient(
                    MatMut::from_column_major_slice_mut(x, n, 1),
                    pc,
                    op,
                    MatRef::from_column_major_slice(b, n, 1),
                    params,
                    |_| iters += 1,
                    Par::Seq,
                    MemStack::new(&mut self.stack),
                );
                match res {
                    Ok(info) => Ok((info.iter_count, info.rel_residual)),
                    Err(CgError::NoConvergence { .. }) => Err(None),
                    Err(_) => Err(Some(SolverError::NotPositiveDefinite {
                        context: "cg",
                        index: iters + 1,
                    })),
                }
            }
            Kind::Bicgstab => {
                let Some(w) = self.bicgstab.as_mut() else {
                    return Err(SolverError::InvalidConfig {
                        reason: "bicgstab workspace missing",
                    });
                };
                let res = w.solve(
                    |x, y| op.csr.spmv(op.vals, x, y),
                    |x| pc.data.apply_in_place(pc.csr, pc.vals, x),
                    &p,
                    b,
                    x,
                );
                return match res {
                    Ok(info) => self.confirm(b, x, &p, info),
                    Err(SolverError::NotConverged { iterations, .. }) => {
                        Err(self.not_converged(b, x, iterations))
                    }
                    Err(e) => Err(e),
                };
            }
        };
        // faer propagates NaN/inf silently: a division by zero in the recurrence.
        let broke = x.iter().any(|v| !v.is_finite());
        match outcome {
            _ if broke => Err(SolverError::Breakdown {
                method,
                iteration: iters.max(1),
            }),
            Ok((iterations, rel)) if rel.is_finite() => self.confirm(
                b,
                x,
                &p,
                SolveInfo {
                    iterations,
                    rel_residual: rel,
                },
            ),
            Ok(_) => Err(SolverError::Breakdown {
                method,
                iteration: iters.max(1),
            }),
            Err(Some(e)) => Err(e),
            Err(None) => Err(self.not_converged(b, x, iters)),
        }
    }
}
