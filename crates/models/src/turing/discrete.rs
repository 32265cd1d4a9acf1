//! The discrete dispersion test (SPEC §5.2): Neumann eigenpairs of the discrete Laplacian, runs
//! of 2-SBDF on the linearised system started from one of them, and the measured growth rate.
//!
//! # Eigenpairs
//! `A x = k_h² M x` with the consistent mass `M` and stiffness `A` of a conforming space (no
//! boundary conditions imposed: zero flux is natural). [`neumann_eigenpairs`] solves it densely:
//! `M = L Lᵀ` (Cholesky), `C = L⁻¹ A L⁻ᵀ` (symmetrised), `C y = k_h² y` by faer's self-adjoint
//! eigensolver, `x = L⁻ᵀ y`, so that `xᵢᵀ M xⱼ = δᵢⱼ`. This costs `O(n³)` time and `3n²` doubles of
//! memory and is meant for the validation meshes (a few thousand nodes at most).
//!
//! # Runs
//! [`LinearisedSbdf2`] steps the linearised scheme of the [parent module](super), one 1-SBDF
//! step then 2-SBDF, with `motile-solvers`' [`ImexStepper`] (one per species, sparse Cholesky
//! factored once per run and coefficient pair), from `ζ⁰ = ε (e_u x, e_v x)` where `e` is the
//! (real part of the) eigenvector of `J − k_h² D` for the dominant `λ`. The amplitudes
//! `cⁿ = (xᵀMζ_uⁿ, xᵀMζ_vⁿ)` are recorded.
//!
//! # Measuring the rate
//! Once the parasitic BDF2 roots (`≈ 1/3` per step) have died out, the state lies in the
//! two-dimensional invariant subspace of the two physical roots, so the amplitudes obey
//! `c^{n+1} = T cⁿ` for a 2×2 matrix `T` whose eigenvalues are those roots. [`measure_growth`]
//! works on the last quarter `[3N/4, N]` of the run:
//! - if the amplitudes there have numerical rank two (`σ₂/σ₁ ≥ 10⁻³` for the SVD of the
//!   normalised `cⁿ`: complex roots, or real roots whose subdominant part is still visible) it
//!   fits `T` by least squares and returns `ln ρ/τ` for the eigenvalue `ρ` of largest modulus
//!   (real part: growth rate; imaginary part: angular frequency);
//! - otherwise (one dominant real root) the rate is the growth of the amplitude,
//!   `(ln|c^N| − ln|c^{3N/4}|)/((N/4)τ)`. (Fitting `T` to rank-deficient data would not do: its
//!   error along the weak direction leaks into `ρ_max`.)
//!
//! The same estimate on `[N/2, 3N/4]` gives the `spread`, an error indicator; [`dispersion_table`]
//! doubles the run length until the spread is below `10⁻¹⁰ (1 + |rate|)`.

use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::{Accum, ColMut, ColRef, Mat, Par, Side};
use motile_solvers::{ImexScheme, ImexStepper, SolverConfig};
use serde::Serialize;

use super::spectrum::ExactMode;
use super::{Complex, TuringAnalysis};
use crate::error::{ModelError, Result};

/// The sparse matrix type of the workspace (as in `motile-fem` and `motile-solvers`).
pub use motile_fem::SparseMatrix;

/// One discrete Neumann eigenpair `A x = k_h² M x`, normalised by `xᵀ M x = 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteMode {
    /// The discrete eigenvalue `k_h²`.
    pub k2: f64,
    /// The nodal eigenvector `x` (`xᵀ M x = 1`, largest-magnitude entry positive).
    pub vector: Vec<f64>,
}

fn check_square(what: &'static str, mat: &SparseMatrix, n: usize) -> Result<()> {
    for found in [mat.nrows(), mat.ncols()] {
        if found != n {
            return Err(ModelError::DimensionMismatch {
                what,
                expected: n,
                found,
            });
        }
    }
    Ok(())
}

/// The `count` smallest eigenpairs of `A x = k_h² M x` (dense method, see the module docs),
/// ascending.
///
/// # Errors
/// [`ModelError::DimensionMismatch`] if the matrices are not square of the same size,
/// [`ModelError::TooManyModes`] if `count > n`, [`ModelError::NonFinite`] if an entry of `M`
/// or `A` is not finite, [`ModelError::InvalidParameter`] naming `"mass matrix"` or
/// `"stiffness matrix"` (its value the difference `a_ij − a_ji` of the first offending pair) if
/// `M` or `A` is not symmetric to [`motile_solvers::SYMMETRY_TOLERANCE`] on the `√(a_ii a_jj)`
/// scale (the method would otherwise return the eigenvalues of the symmetrised pencil),
/// [`ModelError::Factorisation`] if `M` is not positive definite, [`ModelError::Eigensolver`]
/// if the eigensolver fails.
pub fn neumann_eigenpairs(
    m: &SparseMatrix,
    a: &SparseMatrix,
    count: usize,
) -> Result<Vec<DiscreteMode>> {
    let n = m.nrows();
    check_square("mass matrix", m, n)?;
    check_square("stiffness matrix", a, n)?;
    if count > n {
        return Err(ModelError::TooManyModes {
            requested: count,
            available: n,
        });
    }
    for (what, mat) in [("mass matrix", m), ("stiffness matrix", a)] {
        if !mat.val().iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite { what, step: None });
        }
        if let Some((i, j)) = mat.first_asymmetry(motile_solvers::SYMMETRY_TOLERANCE) {
            // In range: the matrix is square (checked above), so (i, j) is an entry position.
            let dense = mat.as_ref().to_dense();
            let value = dense[(i, j)] - dense[(j, i)];
            return Err(ModelError::InvalidParameter {
                name: what,
                value,
                reason: "must be symmetric: a_ij - a_ji exceeds 1e-12 sqrt(a_ii a_jj)",
            });
        }
    }
    let par = faer::get_global_parallelism();
    let md = m.as_ref().to_dense();
    let llt = md
        .llt(Side::Lower)
        .map_err(|_| ModelError::Factorisation { matrix: "M" })?;
    let l = llt.L();
    // C = L⁻¹ A L⁻ᵀ = L⁻¹ (L⁻¹ A)ᵀ since A is symmetric.
    let mut x = a.as_ref().to_dense();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut c = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, c.as_mut(), par);
    drop(x);
    for j in 0..n {
        for i in 0..j {
            let s = 0.5 * (c[(i, j)] + c[(j, i)]);
            c[(i, j)] = s;
            c[(j, i)] = s;
        }
    }
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ModelError::Eigensolver { size: n })?;
    let (s, u) = (evd.S(), evd.U());
    let mut y = Mat::<f64>::zeros(n, count);
    for k in 0..count {
        for i in 0..n {
            y[(i, k)] = u[(i, k)];
        }
    }
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), y.as_mut(), par);
    let mut modes = Vec::with_capacity(count);
    for k in 0..count {
        let mut vector: Vec<f64> = (0..n).map(|i| y[(i, k)]).collect();
        let big = vector
            .iter()
            .fold(0.0_f64, |b, v| if v.abs() > b.abs() { *v } else { b });
        if big < 0.0 {
            vector.iter_mut().for_each(|v| *v = -*v);
        }
        let k2 = s[k];
        if !k2.is_finite() {
            return Err(ModelError::NonFinite {
                what: "discrete eigenvalue",
                step: None,
            });
        }
        modes.push(DiscreteMode { k2, vector });
    }
    Ok(modes)
}

/// The consistent Q1 mass matrix `M` and stiffness matrix `A` (`∫∇φ_j·∇φ_i`) of `mesh`, with
/// `motile-fem`'s default 2×2 Gauss rule, on one shared pattern.
///
/// # Errors
/// [`ModelError::Fem`] if assembly fails (a degenerate cell).
pub fn mass_and_stiffness(mesh: &motile_mesh::QuadMesh) -> Result<(SparseMatrix, SparseMatrix)> {
    let fem = |source| ModelError::Fem {
        step: 0,
        time: 0.0,
        source,
    };
    let mut asm = motile_fem::Assembler::scalar(mesh).map_err(fem)?;
    let (mut m, mut a) = (asm.zero_matrix(), asm.zero_matrix());
    asm.bilinear_into(mesh, &mut m, motile_fem::forms::mass())
        .map_err(fem)?;
    asm.bilinear_into(mesh, &mut a, motile_fem::forms::laplace())
        .map_err(fem)?;
    Ok((m, a))
}

/// `out = mat · x`.
fn spmv(mat: &SparseMatrix, x: &[f64], out: &mut [f64]) {
    sparse_dense_matmul(
        ColMut::from_slice_mut(out).as_mat_mut(),
        Accum::Replace,
        mat.as_ref(),
        ColRef::from_slice(x).as_mat(),
        1.0,
        Par::Seq,
    );
}

/// The longest mode run: ten million steps (a trajectory of 240 MB).
pub const MAX_STEPS: usize = 10_000_000;

/// A measured rate counts as settled when its spread is at most this times `1 + |rate|`.
pub const SETTLED_SPREAD: f64 = 1e-10;

/// Parameters of one mode run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunParams {
    /// Time step τ.
    pub tau: f64,
    /// Number of steps `N` (40 to [`MAX_STEPS`]; the rate is measured on `[3N/4, N]`, its
    /// spread against `[N/2, 3N/4]`).
    pub steps: usize,
    /// Amplitude ε of the initial perturbation (irrelevant for the linearised scheme except
    /// for scaling; kept for the record).
    pub amplitude: f64,
}

impl Default for RunParams {
    fn default() -> Self {
        Self {
            tau: 1e-3,
            steps: 400,
            amplitude: 1e-6,
        }
    }
}

impl RunParams {
    /// Checks `τ > 0` finite, `40 ≤ steps ≤ MAX_STEPS`, `ε > 0` finite.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the offending parameter.
    pub fn validate(&self) -> Result<()> {
        if !(self.tau.is_finite() && self.tau > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "tau",
                value: self.tau,
                reason: "must be positive and finite",
            });
        }
        if !(40..=MAX_STEPS).contains(&self.steps) {
            return Err(ModelError::InvalidParameter {
                name: "steps",
                value: self.steps as f64,
                reason: "must be between 40 and 10^7",
            });
        }
        if !(self.amplitude.is_finite() && self.amplitude > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "amplitude",
                value: self.amplitude,
                reason: "must be positive and finite",
            });
        }
        Ok(())
    }
}

/// The recorded mode amplitudes of a run: `cⁿ = e^{ℓₙ} ĉⁿ` with `|ĉⁿ| = 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeTrajectory {
    /// Time step of the run.
    pub tau: f64,
    /// Unit directions `ĉⁿ` of the amplitudes, `n = 0..=N`.
    pub directions: Vec<[f64; 2]>,
    /// `ℓₙ = ln|cⁿ|`, `n = 0..=N`.
    pub log_norms: Vec<f64>,
}

/// How a growth rate was measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FitKind {
    /// The 2×2 amplification matrix `T` was fitted (amplitude data of rank two: complex roots,
    /// or real roots whose subdominant part is still visible).
    Matrix,
    /// The amplitude data were of rank one (a single dominant real root): the rate is the
    /// growth of `ln|cⁿ|` over the window.
    Amplitude,
}

/// A measured growth rate `ln ρ/τ` of the dominant root.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Measured {
    /// Growth rate `ln|ρ|/τ`.
    pub rate: f64,
    /// Angular frequency `|arg ρ|/τ` (0 for a real root).
    pub frequency: f64,
    /// Which estimator was used on the last window.
    pub fit: FitKind,
    /// `σ₂/σ₁` of the amplitude data on the last window (the rank indicator).
    pub rank_ratio: f64,
    /// `|rate(last window) − rate(previous window)|`: the estimate's own error indicator.
    pub spread: f64,
    /// Number of steps of the run.
    pub steps: usize,
    /// Whether `spread ≤ SETTLED_SPREAD · (1 + |rate|)`: the estimate agrees with itself over
    /// the last two windows. An unsettled rate is still the best estimate the run allows
    /// (typically a strongly damped mode overtaken by round-off in faster ones), but not one to
    /// trust to many digits.
    pub settled: bool,
}

/// Rank ratio below which the amplitude data count as rank one.
const RANK_ONE: f64 = 1e-3;

/// `(rate, frequency, fit, rank_ratio)` from the steps `from..to` of a trajectory.
fn estimate(traj: &ModeTrajectory, from: usize, to: usize) -> Result<(f64, f64, FitKind, f64)> {
    // Least squares for c^{n+1} = T c^n, each pair scaled by 1/|c^n|: X Tᵀ = Y.
    let rows = to - from;
    let mut x = nalgebra::DMatrix::<f64>::zeros(rows, 2);
    let mut y = nalgebra::DMatrix::<f64>::zeros(rows, 2);
    for (r, n) in (from..to).enumerate() {
        let ratio = (traj.log_norms[n + 1] - traj.log_norms[n]).exp();
        for comp in 0..2 {
            x[(r, comp)] = traj.directions[n][comp];
            y[(r, comp)] = ratio * traj.directions[n + 1][comp];
        }
    }
    let svd = x.svd(true, true);
    let (s_max, s_min) = (svd.singular_values.max(), svd.singular_values.min());
    let rank_ratio = if s_max > 0.0 { s_min / s_max } else { 0.0 };
    let tau = traj.tau;
    if rank_ratio < RANK_ONE {
        let rate = (traj.log_norms[to] - traj.log_norms[from]) / ((to - from) as f64 * tau);
        return Ok((rate, 0.0, FitKind::Amplitude, rank_ratio));
    }
    let tt = svd.solve(&y, 0.0).map_err(|_| ModelError::NonFinite {
        what: "amplification fit",
        step: Some(to),
    })?;
    let (tr, det) = (
        tt[(0, 0)] + tt[(1, 1)],
        tt[(0, 0)] * tt[(1, 1)] - tt[(0, 1)] * tt[(1, 0)],
    );
    let roots = super::quadratic_roots(-tr, det);
    let z = if roots[0].abs() >= roots[1].abs() {
        roots[0]
    } else {
        roots[1]
    };
    let lz = z.ln();
    Ok((lz.re / tau, lz.im.abs() / tau, FitKind::Matrix, rank_ratio))
}

/// Measures the dominant growth rate of a trajectory (module docs) on its last quarter, and
/// its spread against the quarter before.
///
/// # Errors
/// [`ModelError::DimensionMismatch`] if `directions` and `log_norms` differ in length,
/// [`ModelError::InvalidParameter`] if the trajectory has fewer than 40 steps or `tau` is not
/// positive and finite, [`ModelError::NonFinite`] if a direction or log-norm is not finite or
/// the fit produces a non-finite rate.
pub fn measure_growth(traj: &ModeTrajectory) -> Result<Measured> {
    if traj.directions.len() != traj.log_norms.len() {
        return Err(ModelError::DimensionMismatch {
            what: "trajectory directions (against log_norms)",
            expected: traj.log_norms.len(),
            found: traj.directions.len(),
        });
    }
    let steps = traj.log_norms.len().saturating_sub(1);
    if steps < 40 {
        return Err(ModelError::InvalidParameter {
            name: "steps",
            value: steps as f64,
            reason: "need at least 40 recorded steps",
        });
    }
    let ok = traj.tau.is_finite() && traj.tau > 0.0;
    if !ok {
        return Err(ModelError::InvalidParameter {
            name: "tau",
            value: traj.tau,
            reason: "must be positive and finite",
        });
    }
    // A NaN direction reached nalgebra's SVD, which panics on it.
    for (what, finite) in [
        (
            "trajectory directions",
            traj.directions.iter().flatten().all(|v| v.is_finite()),
        ),
        (
            "trajectory log_norms",
            traj.log_norms.iter().all(|v| v.is_finite()),
        ),
    ] {
        if !finite {
            return Err(ModelError::NonFinite { what, step: None });
        }
    }
    let (q2, q3) = (steps / 2, 3 * steps / 4);
    let (r_prev, f_prev, _, _) = estimate(traj, q2, q3)?;
    let (rate, frequency, fit, rank_ratio) = estimate(traj, q3, steps)?;
    let spread = (rate - r_prev).abs() + (frequency - f_prev).abs();
    if !(rate.is_finite() && frequency.is_finite()) {
        return Err(ModelError::NonFinite {
            what: "measured growth rate",
            step: Some(steps),
        });
    }
    Ok(Measured {
        rate,
        frequency,
        fit,
        rank_ratio,
        spread,
        steps,
        settled: spread <= SETTLED_SPREAD * (1.0 + rate.abs()),
    })
}

/// The linearised 2-SBDF scheme about a homogeneous steady state on a fixed mesh, run with
/// `motile-solvers`' [`ImexStepper`] (one per species, sparse Cholesky) — the stepper every
/// model uses, so the test validates it.
#[derive(Debug, Clone)]
pub struct LinearisedSbdf2 {
    analysis: TuringAnalysis,
    mass: SparseMatrix,
    /// `d_s A` for `s = u, v`.
    stiffness: [SparseMatrix; 2],
    tau: f64,
}

impl LinearisedSbdf2 {
    /// The scheme for `analysis` on the matrices `m` (mass) and `a` (stiffness), which must
    /// share one sparsity pattern (as all matrices of one `motile-fem` assembler do), with step
    /// `tau`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] if `tau` is not positive and finite, or so small that
    /// `τ · max|J_ij| < 10⁻⁹` (a step's amplification factor then differs from 1 by less than
    /// ~10⁻⁹, and rates `ln|ρ|/τ` would be mostly rounding);
    /// [`ModelError::DimensionMismatch`] for matrices of different sizes.
    pub fn new(
        analysis: &TuringAnalysis,
        m: &SparseMatrix,
        a: &SparseMatrix,
        tau: f64,
    ) -> Result<Self> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "tau",
                value: tau,
                reason: "must be positive and finite",
            });
        }
        let jscale = analysis
            .jacobian
            .iter()
            .flatten()
            .fold(0.0_f64, |m, x| m.max(x.abs()));
        if tau * jscale < 1e-9 {
            return Err(ModelError::InvalidParameter {
                name: "tau",
                value: tau,
                reason: "too small to measure rates: tau * max|J| < 1e-9, so a step changes a \
                         mode by less than rounding can resolve",
            });
        }
        let n = m.nrows();
        check_square("mass matrix", m, n)?;
        check_square("stiffness matrix", a, n)?;
        let scaled = |d: f64| {
            let mut k = a.clone();
            k.val_mut().iter_mut().for_each(|x| *x *= d);
            k
        };
        let [du, dv] = analysis.diffusivity;
        Ok(Self {
            analysis: *analysis,
            mass: m.clone(),
            stiffness: [scaled(du), scaled(dv)],
            tau,
        })
    }

    /// Time step τ.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The analysis (steady state, Jacobian, diffusivities) the scheme linearises about.
    pub fn analysis(&self) -> &TuringAnalysis {
        &self.analysis
    }

    /// Runs `steps` steps (one 1-SBDF, then 2-SBDF) from `amplitude · (e_u x, e_v x)` and
    /// records the mode amplitudes `cⁿ = (xᵀMζ_uⁿ, xᵀMζ_vⁿ)`.
    ///
    /// Each species is advanced by its own [`ImexStepper`] for `M ζ_s' = −d_s A ζ_s + F_s` with
    /// the explicit load `F_s = M Σ_r J_sr ζ_rⁿ` (the linearised reaction assembled with the
    /// consistent mass, which is what quadrature of `J ζ_h` gives). When the amplitude leaves
    /// `[10⁻¹⁵⁰, 10¹⁵⁰]` the state and the steppers' histories are rescaled together
    /// ([`ImexStepper::map_history`]); the scheme is linear.
    ///
    /// The mode's span is invariant under the scheme (`A x = k_h² M x`, and the reaction is
    /// pointwise), but round-off and the eigenvector's own error (~1e-13) seed every other
    /// mode, and one that grows faster — the fastest Turing mode, or one the scheme itself
    /// destabilises at a large τ — would take over the run of a slower one. So after every step
    /// the state is projected M-orthogonally onto the mode, `ζ_s ← (xᵀMζ_s / xᵀMx) x`, and the
    /// steppers' histories (`MUⁿ`, `MU^{n−1}`, `F^{n−1}`) alike with `Mx`: the recorded amplitudes
    /// are what the scheme computes in the mode, without the rest.
    ///
    /// `mode.k2` must be the eigenvalue of `mode.vector` (`A x = k_h² M x`): it selects the
    /// initial direction `e` and is not checked against the vector (a wrong one is the
    /// caller's business; the run then measures something else).
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] if `mode` has the wrong length,
    /// [`ModelError::InvalidParameter`] for `steps < 40`, a bad amplitude or a non-finite
    /// `mode.k2`, [`ModelError::NonFinite`] for a non-finite entry of `mode.vector`,
    /// [`ModelError::Solver`] if a stepper fails (for example `M` and `A` on different
    /// patterns), [`ModelError::NonFinite`] if the amplitude becomes non-finite.
    pub fn run(&self, mode: &DiscreteMode, steps: usize, amplitude: f64) -> Result<ModeTrajectory> {
        RunParams {
            tau: self.tau,
            steps,
            amplitude,
        }
        .validate()?;
        let n = self.mass.nrows();
        check_mode(mode, n)?;
        let x = &mode.vector;
        let mut mx = vec![0.0; n];
        spmv(&self.mass, x, &mut mx);
        let xmx = dot(&mx, x);
        if !(xmx.is_finite() && xmx > 0.0) {
            return Err(ModelError::NonFinite {
                what: "mode norm xᵀMx",
                step: None,
            });
        }
        let j = self.analysis.jacobian;
        let e = dominant_direction(&self.analysis, mode.k2);
        let tau = self.tau;
        let solver_err = |step: usize| {
            move |source| ModelError::Solver {
                step,
                time: step as f64 * tau,
                source,
            }
        };

        let mut zeta: [Vec<f64>; 2] =
            [0, 1].map(|s| x.iter().map(|xi| amplitude * e[s] * xi).collect());
        let mut steppers = Vec::with_capacity(2);
        for (k, z0) in self.stiffness.iter().zip(&zeta) {
            let config = SolverConfig::cholesky();
            let st = ImexStepper::new(ImexScheme::Sbdf2, tau, &config, &self.mass, k, z0)
                .map_err(solver_err(0))?;
            steppers.push(st);
        }
        let mut traj = ModeTrajectory {
            tau,
            directions: Vec::with_capacity(steps + 1),
            log_norms: Vec::with_capacity(steps + 1),
        };
        let mut log_scale = 0.0;
        let mut record = |zeta: &[Vec<f64>; 2], log_scale: f64, step: usize| -> Result<f64> {
            let c = [dot(&mx, &zeta[0]), dot(&mx, &zeta[1])];
            let norm = c[0].hypot(c[1]);
            if !(norm.is_finite() && norm > 0.0) {
                return Err(ModelError::NonFinite {
                    what: "mode amplitude",
                    step: Some(step),
                });
            }
            traj.directions.push([c[0] / norm, c[1] / norm]);
            traj.log_norms.push(log_scale + norm.ln());
            Ok(norm)
        };
        let mut norm = record(&zeta, log_scale, 0)?;
        let mut react = [vec![0.0; n], vec![0.0; n]];
        let mut load = [vec![0.0; n], vec![0.0; n]];
        for step in 1..=steps {
            if !(1e-150..=1e150).contains(&norm) {
                let inv = 1.0 / norm;
                log_scale += norm.ln();
                for (z, st) in zeta.iter_mut().zip(steppers.iter_mut()) {
                    z.iter_mut().for_each(|v| *v *= inv);
                    st.map_history(|v| v.iter_mut().for_each(|w| *w *= inv));
                }
            }
            // Fⁿ from Uⁿ for both species before either is advanced.
            for s in 0..2 {
                for i in 0..n {
                    react[s][i] = j[s][0] * zeta[0][i] + j[s][1] * zeta[1][i];
                }
                spmv(&self.mass, &react[s], &mut load[s]);
            }
            for s in 0..2 {
                steppers[s]
                    .step_fixed(&mut zeta[s], &load[s])
                    .map_err(solver_err(step))?;
            }
            // Back onto the mode: the state with x, the histories (images under M) with Mx.
            for (z, st) in zeta.iter_mut().zip(steppers.iter_mut()) {
                let c = dot(&mx, z) / xmx;
                z.iter_mut().zip(x).for_each(|(v, &xi)| *v = c * xi);
                // (`KUⁿ`, kept by CNAB only, is an image under K = d·A, and A x = k_h² M x.)
                st.map_history(|v| {
                    let c = dot(x, v) / xmx;
                    v.iter_mut().zip(&mx).for_each(|(w, &m)| *w = c * m);
                });
            }
            norm = record(&zeta, log_scale, step)?;
        }
        Ok(traj)
    }
}

impl LinearisedSbdf2 {
    /// Runs the mode for `min_steps` steps (at least 40) and measures its rate
    /// ([`measure_growth`]); while the
    /// rate is not settled (`spread > SETTLED_SPREAD (1 + |rate|)`) the run length is doubled,
    /// up to `16 min_steps` (and [`MAX_STEPS`]). The runs stay in the mode
    /// ([`run`](Self::run)), so a long run of a strongly damped mode is not overtaken by
    /// faster ones.
    ///
    /// As for [`run`](Self::run), `mode.k2` must be the eigenvalue of `mode.vector`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for `min_steps` above [`MAX_STEPS`]; those of
    /// [`LinearisedSbdf2::run`] (a non-finite `k2` or vector, a vector of the wrong length) and
    /// [`measure_growth`].
    pub fn measure(
        &self,
        mode: &DiscreteMode,
        min_steps: usize,
        amplitude: f64,
    ) -> Result<Measured> {
        // Fewer than the 40 steps a measurement needs are rounded up, so the only bound a
        // caller can break is the upper one (RunParams' "between 40 and 10^7" would be untrue).
        if min_steps > MAX_STEPS {
            return Err(ModelError::InvalidParameter {
                name: "steps",
                value: min_steps as f64,
                reason: "must be at most 10^7 (fewer than 40 are taken as 40)",
            });
        }
        let min_steps = min_steps.max(40);
        RunParams {
            tau: self.tau,
            steps: min_steps,
            amplitude,
        }
        .validate()?;
        let longest = min_steps.saturating_mul(16).min(MAX_STEPS);
        let mut steps = min_steps;
        loop {
            let measured = measure_growth(&self.run(mode, steps, amplitude)?)?;
            if measured.settled || steps.saturating_mul(2) > longest {
                return Ok(measured);
            }
            steps *= 2;
        }
    }
}

/// What a discrete mode looks like, for matching it with an exact one: the label family of
/// [`ExactMode`] whose basis function it is closest to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ModeContent {
    /// Disk: the angular order `m` of `cos(mθ)`, `sin(mθ)` that carries most of the mode.
    Angular(u32),
    /// Rectangle: the unordered pair `{i, j}` of `cos(iπx/l_x) cos(jπy/l_y)` that carries most
    /// of the mode (a degenerate pair `(i, j)`, `(j, i)` mixes the two).
    Wavenumbers(u32, u32),
}

/// The content of each mode on a disk of centre `center`: for `m = 0..=m_max` the energy
/// `Σ_g (Σ_i w_i g(r_i) x_i cos mθ_i)² + (Σ_i w_i g(r_i) x_i sin mθ_i)²` over the radial
/// weights `g = 1, r, r², r³` (a non-constant `m = 0` mode is orthogonal to `g = 1`), halved for
/// `m = 0`, whose angular function has twice the norm; `w` the lumped mass of the nodes at
/// `points`. The largest wins.
///
/// # Errors
/// [`ModelError::DimensionMismatch`] if `points`, `weights` and a mode vector differ in length.
pub fn disk_mode_content(
    points: &[[f64; 2]],
    weights: &[f64],
    center: [f64; 2],
    modes: &[DiscreteMode],
    m_max: u32,
) -> Result<Vec<ModeContent>> {
    let polar: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            let (dx, dy) = (p[0] - center[0], p[1] - center[1]);
            (dx.hypot(dy), dy.atan2(dx))
        })
        .collect();
    content(points, weights, modes, |x| {
        let mut best = (0u32, f64::NEG_INFINITY);
        for m in 0..=m_max {
            let (mut c, mut s) = ([0.0; 4], [0.0; 4]);
            for ((&(r, t), &w), &xi) in polar.iter().zip(weights).zip(x) {
                let (sin, cos) = (f64::from(m) * t).sin_cos();
                let mut g = w * xi;
                for k in 0..4 {
                    c[k] += g * cos;
                    s[k] += g * sin;
                    g *= r;
                }
            }
            let e: f64 = (0..4).map(|k| c[k] * c[k] + s[k] * s[k]).sum::<f64>()
                * if m == 0 { 0.5 } else { 1.0 };
            if e > best.1 {
                best = (m, e);
            }
        }
        ModeContent::Angular(best.0)
    })
}

/// The content of each mode on the rectangle `[lower, lower + size]`: the `{i, j}`, `i, j ≤
/// max`, whose normalised `cos(iπx/l_x) cos(jπy/l_y)` has the largest lumped-mass inner product
/// with the mode.
///
/// # Errors
/// As [`disk_mode_content`].
pub fn rectangle_mode_content(
    points: &[[f64; 2]],
    weights: &[f64],
    lower: [f64; 2],
    size: [f64; 2],
    modes: &[DiscreteMode],
    max: u32,
) -> Result<Vec<ModeContent>> {
    let pi = std::f64::consts::PI;
    // cos(iπ(x − x₀)/l_x) and cos(jπ(y − y₀)/l_y) at every node, for i, j ≤ max.
    let table = |axis: usize| -> Vec<Vec<f64>> {
        (0..=max)
            .map(|i| {
                points
                    .iter()
                    .map(|p| (f64::from(i) * pi * (p[axis] - lower[axis]) / size[axis]).cos())
                    .collect()
            })
            .collect()
    };
    let (cx, cy) = (table(0), table(1));
    content(points, weights, modes, |x| {
        let mut best = ((0u32, 0u32), f64::NEG_INFINITY);
        for i in 0..=max {
            let wx: Vec<f64> = (0..x.len())
                .map(|k| weights[k] * x[k] * cx[i as usize][k])
                .collect();
            for j in 0..=max {
                let c: f64 = wx.iter().zip(&cy[j as usize]).map(|(a, b)| a * b).sum();
                // ∫cos² over a side is half its length, or all of it for the constant.
                let norm = if i == 0 { 1.0 } else { 0.5 } * if j == 0 { 1.0 } else { 0.5 };
                let e = c * c / norm;
                if e > best.1 {
                    best = ((i.min(j), i.max(j)), e);
                }
            }
        }
        ModeContent::Wavenumbers(best.0.0, best.0.1)
    })
}

fn content(
    points: &[[f64; 2]],
    weights: &[f64],
    modes: &[DiscreteMode],
    f: impl Fn(&[f64]) -> ModeContent,
) -> Result<Vec<ModeContent>> {
    let n = points.len();
    for (what, len) in std::iter::once(("weights", weights.len()))
        .chain(modes.iter().map(|m| ("mode vector", m.vector.len())))
    {
        if len != n {
            return Err(ModelError::DimensionMismatch {
                what,
                expected: n,
                found: len,
            });
        }
    }
    Ok(modes.iter().map(|m| f(&m.vector)).collect())
}

/// The content label of an exact mode, in the terms of [`ModeContent`].
pub fn exact_content(mode: &ExactMode, disk: bool) -> ModeContent {
    if disk {
        ModeContent::Angular(mode.first)
    } else {
        ModeContent::Wavenumbers(mode.first.min(mode.second), mode.first.max(mode.second))
    }
}

/// Matches discrete modes with exact ones by content: the `k`-th discrete mode (in the given
/// order) of content `c` is matched with the `k`-th exact mode of content `c`, so that where
/// the mesh reorders close eigenvalues (on the disk r = 4 the m = 4 pair splits around the
/// (1, 2) pair) each discrete mode still gets its own label and exact `k²`. `None` where the
/// exact list has no more modes of that content.
pub fn match_modes(
    content: &[ModeContent],
    exact: &[ExactMode],
    disk: bool,
) -> Vec<Option<ExactMode>> {
    let mut used = vec![false; exact.len()];
    content
        .iter()
        .map(|c| {
            let k = exact
                .iter()
                .enumerate()
                .position(|(i, e)| !used[i] && exact_content(e, disk) == *c)?;
            used[k] = true;
            Some(exact[k])
        })
        .collect()
}

/// A mode of length `n` with a finite eigenvalue and finite entries.
fn check_mode(mode: &DiscreteMode, n: usize) -> Result<()> {
    if mode.vector.len() != n {
        return Err(ModelError::DimensionMismatch {
            what: "mode vector",
            expected: n,
            found: mode.vector.len(),
        });
    }
    if !mode.k2.is_finite() {
        return Err(ModelError::InvalidParameter {
            name: "k2",
            value: mode.k2,
            reason: "the mode's eigenvalue must be finite",
        });
    }
    if !mode.vector.iter().all(|v| v.is_finite()) {
        return Err(ModelError::NonFinite {
            what: "mode vector",
            step: None,
        });
    }
    Ok(())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Unit real direction `e` of the dominant eigenvector of `J − k² D` (its real part if complex).
fn dominant_direction(analysis: &TuringAnalysis, k2: f64) -> [f64; 2] {
    let l = analysis.dispersion(k2)[0];
    let m = analysis.mode_matrix(k2);
    // (J − K − λ) v = 0 from the row with the larger entries.
    let cands = [[m[0][1], l.re - m[0][0]], [l.re - m[1][1], m[1][0]]];
    let v = if cands[0][0].hypot(cands[0][1]) >= cands[1][0].hypot(cands[1][1]) {
        cands[0]
    } else {
        cands[1]
    };
    let norm = v[0].hypot(v[1]);
    if norm > 0.0 && norm.is_finite() {
        [v[0] / norm, v[1] / norm]
    } else {
        [std::f64::consts::FRAC_1_SQRT_2; 2]
    }
}

/// One row of the dispersion table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeRow {
    /// Index of the discrete mode (0 = constant).
    pub index: usize,
    /// The exact eigenvalue `k²` of the continuous domain, when known.
    pub k2_exact: Option<f64>,
    /// The discrete eigenvalue `k_h²`.
    pub k2_h: f64,
    /// Both roots `λ(k_h²)` of the continuous dispersion relation.
    pub lambda: [Complex; 2],
    /// The theory's growth rate `Re λ₊(k_h²)`.
    pub rate_theory: f64,
    /// The exact 2-SBDF rate `ln|ρ_max|/τ` for this mode.
    pub rate_sbdf2: f64,
    /// The rate measured from the run.
    pub measured: Measured,
    /// `|measured − theory| / |theory|`.
    pub rel_diff_theory: f64,
    /// `|measured − sbdf2| / |sbdf2|`.
    pub rel_diff_sbdf2: f64,
    /// `Re λ₊(k_h²) > 0`.
    pub unstable: bool,
}

/// Runs every mode with the scheme `scheme` ([`LinearisedSbdf2::measure`], at least `steps`
/// steps) and tabulates theory against measurement.
///
/// `exact`, if given, lists the exact eigenvalues in the same order as `modes`
/// (missing entries give `None`).
///
/// # Errors
/// Those of [`LinearisedSbdf2::run`] and [`measure_growth`].
pub fn dispersion_table(
    scheme: &LinearisedSbdf2,
    modes: &[DiscreteMode],
    exact: Option<&[f64]>,
    steps: usize,
    amplitude: f64,
) -> Result<Vec<ModeRow>> {
    let analysis = &scheme.analysis;
    let tau = scheme.tau;
    modes
        .iter()
        .enumerate()
        .map(|(index, mode)| {
            let measured = scheme.measure(mode, steps, amplitude)?;
            let lambda = analysis.dispersion(mode.k2);
            let rate_theory = lambda[0].re;
            let rate_sbdf2 = analysis.sbdf2_growth_rate(mode.k2, tau)?;
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
            Ok(ModeRow {
                index,
                k2_exact: exact.and_then(|e| e.get(index).copied()),
                k2_h: mode.k2,
                lambda,
                rate_theory,
                rate_sbdf2,
                measured,
                rel_diff_theory: rel(measured.rate, rate_theory),
                rel_diff_sbdf2: rel(measured.rate, rate_sbdf2),
                unstable: rate_theory > 0.0,
            })
        })
        .collect()
}
