//! IMEX multistep time stepping for `d/dt (M(t) U) = −K(t) U + F(U, t)`.
//!
//! `M` is a mass matrix, `K` a stiffness (diffusion, possibly advection) matrix treated
//! implicitly, `F` a load vector (reaction terms) treated explicitly. With `τ` the step,
//! superscripts the time level, `Mⁿ = M(tⁿ)` assembled on the mesh of `tⁿ`, and `Fⁿ = F(Uⁿ, tⁿ)`:
//!
//! - **1-SBDF** (implicit–explicit Euler):
//!   `(M^{n+1} U^{n+1} − Mⁿ Uⁿ)/τ = −K^{n+1} U^{n+1} + Fⁿ`, i.e.
//!   `(M^{n+1} + τ K^{n+1}) U^{n+1} = Mⁿ Uⁿ + τ Fⁿ`.
//! - **2-SBDF** (thesis 3.2.39–3.2.40; moving-mesh form 3.2.124–3.2.125):
//!   `(3M^{n+1}U^{n+1} − 4MⁿUⁿ + M^{n−1}U^{n−1})/(2τ) = −K^{n+1}U^{n+1} + 2Fⁿ − F^{n−1}`, i.e.
//!   `(3M^{n+1} + 2τK^{n+1}) U^{n+1} = 4MⁿUⁿ − M^{n−1}U^{n−1} + 2τ(2Fⁿ − F^{n−1})`.
//!   The first step is one 1-SBDF step.
//! - **CNAB** (Crank–Nicolson / Adams–Bashforth):
//!   `(M^{n+1}U^{n+1} − MⁿUⁿ)/τ = −½(K^{n+1}U^{n+1} + KⁿUⁿ) + 3/2 Fⁿ − 1/2 F^{n−1}`, i.e.
//!   `(M^{n+1} + τ/2 K^{n+1}) U^{n+1} = MⁿUⁿ − τ/2 KⁿUⁿ + τ(3/2 Fⁿ − 1/2 F^{n−1})`.
//!   The first step uses `F^{−1} = F⁰` (explicit Euler for `F`): its local error is `O(τ²)`,
//!   so the global order stays 2.
//!
//! With a constant `M` these are the familiar forms for `M U' = −K U + F`, e.g. 2-SBDF
//! `M(3U^{n+1} − 4Uⁿ + U^{n−1})/(2τ) = −KU^{n+1} + 2Fⁿ − F^{n−1}`. On a mesh moving with the
//! nodes (Lagrangian or ALE), Reynolds' transport theorem gives exactly `d/dt(M U)` for the
//! time derivative of `∫ρ φᵢ`, which is why the conservative form is the one discretised. A
//! genuine `M(t) U'` with `M` not coming from mesh motion is `d/dt(MU) − M'U`: put `−M'` into
//! `K` or `F`.
//!
//! **History without copies.** The scheme needs old mass matrices only through the products
//! `MⁿUⁿ` and `M^{n−1}U^{n−1}` (and `KⁿUⁿ` for CNAB). The stepper keeps these products, not
//! the value arrays: they hold exactly the same information for the formulas above, cost `n`
//! instead of `nnz` doubles and one sparse product per step (right after the solve, with the
//! matrices of the new geometry), and the two history vectors are rotated by swapping, so a
//! step allocates nothing and copies only `Fⁿ` (which the caller owns).
//!
//! **Fixed-matrix fast path.** [`ImexStepper::step_fixed`] reuses the `M` and `K` the stepper
//! holds. The system matrix `αM + βτK` is re-formed and handed to the solver only when `(α, β)`
//! changes (once, after 2-SBDF's start-up step), so a direct solver factorises once per run
//! (twice for 2-SBDF) and a Krylov preconditioner is computed once.
//!
//! **Restart.** [`ImexStepper::state`] returns an [`ImexState`] (vectors and scalars, serde
//! serialisable); [`ImexStepper::restore`] puts it back, and the continued run reproduces the
//! uninterrupted one bit for bit (all arithmetic here is deterministic).

use serde::{Deserialize, Serialize};

use crate::csr::{check_finite, check_len, mul};
use crate::{
    LinearSolver, Result, SolveInfo, SolverConfig, SolverError, SparseMatrix, build_solver,
};

/// The IMEX multistep scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImexScheme {
    /// First-order semi-implicit backward differentiation (IMEX Euler).
    Sbdf1,
    /// Second-order semi-implicit BDF (the thesis' scheme); starts with one 1-SBDF step.
    #[default]
    Sbdf2,
    /// Crank–Nicolson for `K`, second-order Adams–Bashforth for `F`.
    Cnab,
}

impl ImexScheme {
    /// The scheme's name as in a configuration (`sbdf1`, `sbdf2`, `cnab`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Sbdf1 => "sbdf1",
            Self::Sbdf2 => "sbdf2",
            Self::Cnab => "cnab",
        }
    }

    /// The system coefficients `(α, β)` of `αM + βτK` at step `steps` (0-based).
    fn system_coeffs(self, steps: usize) -> (f64, f64) {
        match self {
            Self::Sbdf1 => (1.0, 1.0),
            Self::Sbdf2 if steps == 0 => (1.0, 1.0),
            Self::Sbdf2 => (3.0, 2.0),
            Self::Cnab => (1.0, 0.5),
        }
    }
}

/// Everything an [`ImexStepper`] needs to continue a run: the scheme, step and the history
/// vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImexState {
    /// The scheme; a state only restores into a stepper of the same scheme.
    pub scheme: ImexScheme,
    /// The time step; must equal the stepper's bit for bit.
    pub tau: f64,
    /// The initial time `t⁰`.
    pub t0: f64,
    /// Steps taken.
    pub steps: usize,
    /// `MⁿUⁿ`.
    pub mu: Vec<f64>,
    /// `M^{n−1}U^{n−1}` (2-SBDF).
    pub mu_old: Vec<f64>,
    /// `KⁿUⁿ` (CNAB).
    pub ku: Vec<f64>,
    /// `F^{n−1}`.
    pub f_old: Vec<f64>,
}

/// The IMEX time stepper for `d/dt(MU) = −KU + F`, generic over its linear solver.
///
/// # Examples
/// Heat equation `U' = −K U` with a 1×1 "mesh":
/// ```
/// use motile_solvers::faer::sparse::Triplet;
/// use motile_solvers::SparseMatrix;
/// use motile_solvers::{ImexScheme, ImexStepper, SolverConfig};
/// let one = |v: f64| SparseMatrix::try_new_from_triplets(
///     1, 1, &[Triplet::new(0, 0, v)]).unwrap();
/// let (m, k) = (one(1.0), one(2.0));
/// let mut u = vec![1.0];
/// let mut stepper = ImexStepper::new(ImexScheme::Sbdf2, 1e-3, &SolverConfig::cholesky(), &m, &k, &u)?;
/// for _ in 0..1000 {
///     stepper.step_fixed(&mut u, &[0.0])?;
/// }
/// assert!((u[0] - (-2.0f64).exp()).abs() < 1e-5);
/// # Ok::<(), motile_solvers::SolverError>(())
/// ```
#[derive(Debug)]
pub struct ImexStepper<S: LinearSolver = Box<dyn LinearSolver + Send>> {
    scheme: ImexScheme,
    tau: f64,
    solver: S,
    m: SparseMatrix,
    k: SparseMatrix,
    /// Whether `m` and `k` are exactly symmetric (their products are then formed by rows);
    /// checked for the matrices given at construction, `false` after [`Self::step`].
    symmetric: (bool, bool),
    system: SparseMatrix,
    /// `(α, β)` of the values the solver currently holds; `None` after a matrix change.
    coeffs: Option<(f64, f64)>,
    t0: f64,
    steps: usize,
    mu: Vec<f64>,
    mu_old: Vec<f64>,
    ku: Vec<f64>,
    f_old: Vec<f64>,
    rhs: Vec<f64>,
}

impl ImexStepper {
    /// A stepper with the solver chosen by `config`; `m0`, `k0` are the matrices at `t⁰ = 0`
    /// and `u0` the initial data.
    ///
    /// # Errors
    /// The errors of [`ImexStepper::with_solver`] and of [`build_solver`].
    pub fn new(
        scheme: ImexScheme,
        tau: f64,
        config: &SolverConfig,
        m0: &SparseMatrix,
        k0: &SparseMatrix,
        u0: &[f64],
    ) -> Result<Self> {
        check_tau(tau)?;
        check_patterns(m0, k0)?;
        let mut system = m0.clone();
        form_system(&mut system, m0, k0, scheme.system_coeffs(0), tau);
        let solver = build_solver(config, &system)?;
        Self::with_solver(scheme, tau, solver, m0, k0, u0)
    }
}

fn check_tau(tau: f64) -> Result<()> {
    if tau.is_finite() && tau > 0.0 {
        Ok(())
    } else {
        Err(SolverError::InvalidConfig {
            reason: "time step must be positive and finite",
        })
    }
}

fn check_patterns(m: &SparseMatrix, k: &SparseMatrix) -> Result<()> {
    if !m.same_pattern(k) {
        return Err(SolverError::PatternChanged { what: "stiffness" });
    }
    check_finite("mass", m.val())?;
    check_finite("stiffness", k.val())
}

/// `sys ← α M + β τ K` on the shared pattern.
fn form_system(
    sys: &mut SparseMatrix,
    m: &SparseMatrix,
    k: &SparseMatrix,
    c: (f64, f64),
    tau: f64,
) {
    let (alpha, bt) = (c.0, c.1 * tau);
    for ((s, &mv), &kv) in sys.val_mut().iter_mut().zip(m.val()).zip(k.val()) {
        *s = alpha * mv + bt * kv;
    }
}

impl<S: LinearSolver> ImexStepper<S> {
    /// A stepper using `solver`, which must have been built for the pattern of `m0` (its values
    /// are replaced before the first solve).
    ///
    /// # Errors
    /// [`SolverError::InvalidConfig`] for `τ ≤ 0`, [`SolverError::PatternChanged`] if `m0` and
    /// `k0` differ in pattern, [`SolverError::DimensionMismatch`] if `u0` or the solver has
    /// the wrong size, [`SolverError::NonFinite`] for non-finite input.
    pub fn with_solver(
        scheme: ImexScheme,
        tau: f64,
        solver: S,
        m0: &SparseMatrix,
        k0: &SparseMatrix,
        u0: &[f64],
    ) -> Result<Self> {
        check_tau(tau)?;
        check_patterns(m0, k0)?;
        let n = m0.nrows();
        check_len("matrix columns", n, m0.ncols())?;
        check_len("solver", n, solver.dim())?;
        check_len("initial data", n, u0.len())?;
        check_finite("initial data", u0)?;
        let symmetric = (m0.is_symmetric(), k0.is_symmetric());
        let mut mu = vec![0.0; n];
        mul(m0, symmetric.0, u0, &mut mu);
        let mut ku = vec![0.0; n];
        if scheme == ImexScheme::Cnab {
            mul(k0, symmetric.1, u0, &mut ku);
        }
        Ok(Self {
            scheme,
            tau,
            solver,
            m: m0.clone(),
            k: k0.clone(),
            symmetric,
            system: m0.clone(),
            coeffs: None,
            t0: 0.0,
            steps: 0,
            mu,
            mu_old: vec![0.0; n],
            ku,
            f_old: vec![0.0; n],
            rhs: vec![0.0; n],
        })
    }

    /// Sets the initial time `t⁰` (default 0); [`time`](Self::time) is `t⁰ + steps·τ`.
    ///
    /// # Errors
    /// [`SolverError::InvalidConfig`] for a non-finite `t0`, as [`restore`](Self::restore)
    /// refuses one (every later time would be NaN or infinite).
    pub fn with_initial_time(mut self, t0: f64) -> Result<Self> {
        if !t0.is_finite() {
            return Err(SolverError::InvalidConfig {
                reason: "the initial time must be finite",
            });
        }
        self.t0 = t0;
        Ok(self)
    }

    /// The scheme.
    pub fn scheme(&self) -> ImexScheme {
        self.scheme
    }

    /// The time step τ.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The current time `t⁰ + steps·τ` (no accumulated round-off).
    pub fn time(&self) -> f64 {
        self.t0 + self.steps as f64 * self.tau
    }

    /// The mass products the history keeps, `(MⁿUⁿ, M^{n−1}U^{n−1})` after `n` steps (zeros
    /// before there are any). With a fixed mass matrix the discrete rate
    /// `(Uⁿ − U^{n−1})ᵀ M (Uⁿ − U^{n−1})` is then the dot product of `Uⁿ − U^{n−1}` with their
    /// difference, instead of a sparse product.
    pub fn mass_products(&self) -> (&[f64], &[f64]) {
        (&self.mu, &self.mu_old)
    }

    /// The linear solver.
    pub fn solver(&self) -> &S {
        &self.solver
    }

    /// The linear solver, mutably (to change tolerances, say).
    pub fn solver_mut(&mut self) -> &mut S {
        &mut self.solver
    }

    /// Advances `u` from `Uⁿ` to `U^{n+1}` with the matrices `m = M^{n+1}`, `k = K^{n+1}` of the
    /// new time level (new geometry) and the explicit load `f = Fⁿ = F(Uⁿ, tⁿ)`. On entry `u`
    /// is `Uⁿ` and serves as the initial guess of an iterative solver.
    ///
    /// # Errors
    /// [`SolverError::PatternChanged`] if `m` or `k` is not on the stepper's pattern,
    /// [`SolverError::DimensionMismatch`], [`SolverError::NonFinite`] and the solver's errors.
    /// On error the history is unchanged (the step can be retried from a saved `u`), `u` is
    /// unspecified, and the stepper holds the new `m`, `k`.
    pub fn step(
        &mut self,
        m: &SparseMatrix,
        k: &SparseMatrix,
        u: &mut [f64],
        f: &[f64],
    ) -> Result<SolveInfo> {
        if !self.m.same_pattern(m) {
            return Err(SolverError::PatternChanged { what: "mass" });
        }
        if !self.m.same_pattern(k) {
            return Err(SolverError::PatternChanged { what: "stiffness" });
        }
        check_finite("mass", m.val())?;
        check_finite("stiffness", k.val())?;
        self.m.val_mut().copy_from_slice(m.val());
        self.k.val_mut().copy_from_slice(k.val());
        // Checking symmetry would cost about the product it speeds up: general products.
        self.symmetric = (false, false);
        self.coeffs = None;
        self.advance(u, f)
    }

    /// Advances one step with the matrices the stepper holds (from construction or the last
    /// [`step`](Self::step)): the fixed-domain fast path, where the solver is updated only
    /// when the system coefficients change.
    ///
    /// # Errors
    /// As [`step`](Self::step).
    pub fn step_fixed(&mut self, u: &mut [f64], f: &[f64]) -> Result<SolveInfo> {
        self.advance(u, f)
    }

    fn advance(&mut self, u: &mut [f64], f: &[f64]) -> Result<SolveInfo> {
        let n = self.mu.len();
        check_len("solution", n, u.len())?;
        check_len("load", n, f.len())?;
        check_finite("load", f)?;
        let tau = self.tau;
        let first = self.steps == 0;
        let c = self.scheme.system_coeffs(self.steps);
        match self.scheme {
            ImexScheme::Sbdf1 => {
                for ((r, &mu), &fi) in self.rhs.iter_mut().zip(&self.mu).zip(f) {
                    *r = mu + tau * fi;
                }
            }
            ImexScheme::Sbdf2 if first => {
                for ((r, &mu), &fi) in self.rhs.iter_mut().zip(&self.mu).zip(f) {
                    *r = mu + tau * fi;
                }
            }
            // Zipped rather than indexed: indexing `self.mu[i]` beside stores to `self.rhs`
            // reloads and bounds-checks every vector each iteration (10.7 against 2.9 µs at
            // 5185 rows in a probe).
            ImexScheme::Sbdf2 => {
                let inputs = self.mu.iter().zip(&self.mu_old).zip(f).zip(&self.f_old);
                for (r, (((&mu, &mu_old), &fi), &f_old)) in self.rhs.iter_mut().zip(inputs) {
                    *r = 4.0 * mu - mu_old + 2.0 * tau * (2.0 * fi - f_old);
                }
            }
            ImexScheme::Cnab => {
                let inputs = self.mu.iter().zip(&self.ku).zip(f).zip(&self.f_old);
                for (r, (((&mu, &ku), &fi), &f_old)) in self.rhs.iter_mut().zip(inputs) {
                    let f_ex = if first { fi } else { 1.5 * fi - 0.5 * f_old };
                    *r = mu - 0.5 * tau * ku + tau * f_ex;
                }
            }
        }
        if self.coeffs != Some(c) {
            form_system(&mut self.system, &self.m, &self.k, c, tau);
            self.solver.update(&self.system)?;
            self.coeffs = Some(c);
        }
        let info = self.solver.solve(&self.rhs, u)?;
        // Rotate: M^{n}U^{n} becomes the old product, the new one overwrites the older buffer.
        std::mem::swap(&mut self.mu, &mut self.mu_old);
        mul(&self.m, self.symmetric.0, u, &mut self.mu);
        if self.scheme == ImexScheme::Cnab {
            mul(&self.k, self.symmetric.1, u, &mut self.ku);
        }
        self.f_old.copy_from_slice(f);
        self.steps += 1;
        Ok(info)
    }

    /// Applies `f` in place to each history vector the stepper keeps — `MUⁿ`, `MU^{n−1}`, `KUⁿ`
    /// (CNAB) and `F^{n−1}` — for a linear change of the run's state (a rescaling, a projection)
    /// without copying it out and back through [`state`](Self::state) /
    /// [`restore`](Self::restore). The vectors are images of states under `M` or `K`, or loads,
    /// so `f` must be the change as it acts on those (e.g. a projection with `Mx` where the
    /// state is projected with `x`).
    pub fn map_history(&mut self, mut f: impl FnMut(&mut [f64])) {
        for v in [
            &mut self.mu,
            &mut self.mu_old,
            &mut self.ku,
            &mut self.f_old,
        ] {
            f(v);
        }
    }

    /// The state needed to continue this run.
    pub fn state(&self) -> ImexState {
        ImexState {
            scheme: self.scheme,
            tau: self.tau,
            t0: self.t0,
            steps: self.steps,
            mu: self.mu.clone(),
            mu_old: self.mu_old.clone(),
            ku: self.ku.clone(),
            f_old: self.f_old.clone(),
        }
    }

    /// Continues from `state` (saved by [`state`](Self::state), possibly in another process).
    /// The stepper keeps its matrices: for [`step_fixed`](Self::step_fixed) they must be the
    /// ones of the saved run (reassembly is deterministic); on a moving mesh the next
    /// [`step`](Self::step) brings the new ones anyway.
    ///
    /// # Errors
    /// [`SolverError::StateMismatch`] if the scheme or τ differs (naming both),
    /// [`SolverError::InvalidConfig`] for an impossible start time or step count,
    /// [`SolverError::DimensionMismatch`] if a vector has the wrong length,
    /// [`SolverError::NonFinite`] for a corrupt state.
    pub fn restore(&mut self, state: &ImexState) -> Result<()> {
        if state.scheme != self.scheme {
            return Err(SolverError::StateMismatch {
                what: "scheme",
                saved: state.scheme.name().into(),
                expected: self.scheme.name().into(),
            });
        }
        if state.tau.to_bits() != self.tau.to_bits() {
            // Shortest round-trip forms: two τ that differ print differently.
            return Err(SolverError::StateMismatch {
                what: "time step",
                saved: crate::error::Num(state.tau).to_string(),
                expected: crate::error::Num(self.tau).to_string(),
            });
        }
        // A NaN start time would make every later time NaN, and a step count at the top of
        // the range would wrap to 0 (a silent 1-SBDF restart) at the next step.
        if !state.t0.is_finite() {
            return Err(SolverError::InvalidConfig {
                reason: "saved state has a non-finite start time",
            });
        }
        if state.steps >= usize::MAX / 2 {
            return Err(SolverError::InvalidConfig {
                reason: "saved state has an impossible step count",
            });
        }
        let n = self.mu.len();
        for (what, v) in [
            ("state mu", &state.mu),
            ("state mu_old", &state.mu_old),
            ("state ku", &state.ku),
            ("state f_old", &state.f_old),
        ] {
            check_len(what, n, v.len())?;
            check_finite(what, v)?;
        }
        self.t0 = state.t0;
        self.steps = state.steps;
        self.mu.copy_from_slice(&state.mu);
        self.mu_old.copy_from_slice(&state.mu_old);
        self.ku.copy_from_slice(&state.ku);
        self.f_old.copy_from_slice(&state.f_old);
        self.coeffs = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn system_coefficients() {
        assert_eq!(ImexScheme::Sbdf1.system_coeffs(5), (1.0, 1.0));
        assert_eq!(ImexScheme::Sbdf2.system_coeffs(0), (1.0, 1.0));
        assert_eq!(ImexScheme::Sbdf2.system_coeffs(1), (3.0, 2.0));
        assert_eq!(ImexScheme::Cnab.system_coeffs(0), (1.0, 0.5));
    }
}
