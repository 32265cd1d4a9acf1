//! The Schnakenberg model on a fixed domain (thesis §3.2.2, SPEC 5.1): the validation model.
//!
//! # Equations
//! `u_t = Δu + γ(a − u + u²v)`, `v_t = dΔv + γ(b − u²v)` in Ω, zero flux on ∂Ω, with the thesis
//! defaults a = 0.1, b = 0.9, d = 10, γ = 29 ([`Schnakenberg`]).
//!
//! # Discretisation
//! Q1 finite elements: mass `M`, stiffness `A`, and the reaction loads assembled **by
//! quadrature from the finite-element fields** every step (3.2.45),
//! `F_u[i] = ∫ γ(a − u_h + u_h² v_h) φ_i`, `F_v[i] = ∫ γ(b − u_h² v_h) φ_i`, with the configured
//! Gauss rule (default 2×2). Only `u²v` is non-linear: with `N[i] = ∫ u_h² v_h φ_i` by
//! quadrature, `F_u = γ(a M𝟙 − MUⁿ + N)` and `F_v = γ(b M𝟙 − N)`, where `M` is assembled with
//! the same rule, so this is the same quadrature of the whole integrand (up to rounding), and
//! `MUⁿ` is the product the time stepper keeps anyway: one quadrature load per step instead of
//! two. In time, 2-SBDF (3.2.39)–(3.2.40) after one 1-SBDF step:
//! `(3M + 2τA) U^{n+1} = 4MUⁿ − MU^{n−1} + 2τ(2F_uⁿ − F_u^{n−1})`, and the same for `v` with
//! `dA`; 1-SBDF and CNAB are available (`time.scheme`). The matrices are constant, so with the
//! default Cholesky solver each system is factorised once per scheme phase (twice per run); its
//! residual check is off by default (`numerics.solver.check_residual`: nothing in the time loop
//! reads it, and it costs a sparse product per solve, ~12 % of a step).
//!
//! # Diagnostics (every step)
//! `rate_u_l2 = ‖(u^{n+1} − uⁿ)/τ‖_{L²}` (exact L² norm of the finite-element function,
//! `√(δᵀMδ)/τ`), the same for v, the relative change (3.2.46)
//! `√(Σ|U^{n+1} − Uⁿ|² / Σ|U^{n+1}|²)` of the nodal vector of u (and of v), and the minima and
//! maxima of u and v.

use std::path::PathBuf;
use std::time::Instant;

use motile_fem::{Assembler, DofMap, EdgeRule, FieldLoad, QuadratureRule, SparseMatrix, forms};
use motile_mesh::QuadMesh;
use motile_mesh::io::Field;
use motile_solvers::{ImexScheme, ImexStepper, SolverConfig};
use serde::{Deserialize, Serialize};

use crate::config::{
    ConfigError, MeshConfig, NumericsConfig, OutputConfig, Rule, TimeConfig, check,
};
use crate::error::ModelError;
use crate::kinetics::Schnakenberg;
use crate::model::{Fingerprint, Model, ModelState, RunParameters, TimeStep};
use crate::random::UniformNoise;

/// Configuration of a Schnakenberg run (`motile run schnakenberg`); every section defaults to
/// the thesis run (r = 5 disk, τ = 2·10⁻³, t = 10, 2-SBDF, Cholesky).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SchnakenbergConfig {
    /// Always `"schnakenberg"`.
    #[serde(default = "model_name")]
    pub model: String,
    /// The mesh.
    #[serde(default)]
    pub mesh: MeshConfig,
    /// Time step, final time, scheme.
    #[serde(default = "default_time")]
    pub time: TimeConfig,
    /// Quadrature and linear solver.
    #[serde(default = "default_numerics")]
    pub numerics: NumericsConfig,
    /// Output cadence and format.
    #[serde(default)]
    pub output: OutputConfig,
    /// The kinetics (a, b, d, γ).
    #[serde(default)]
    pub params: Schnakenberg,
    /// The initial data.
    #[serde(default)]
    pub initial: SchnakenbergInitial,
}

fn model_name() -> String {
    "schnakenberg".into()
}
fn default_time() -> TimeConfig {
    TimeConfig {
        tau: 2e-3,
        t_end: 10.0,
        steps: None,
        scheme: ImexScheme::Sbdf2,
    }
}
fn default_numerics() -> NumericsConfig {
    NumericsConfig::with_solver(SolverConfig::cholesky().with_residual_check(false))
}

impl Default for SchnakenbergConfig {
    fn default() -> Self {
        Self {
            model: model_name(),
            mesh: MeshConfig::default(),
            time: default_time(),
            numerics: default_numerics(),
            output: OutputConfig::default(),
            params: Schnakenberg::default(),
            initial: SchnakenbergInitial::default(),
        }
    }
}

/// Initial data of the Schnakenberg model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    rename_all = "lowercase",
    deny_unknown_fields,
    expecting = "initial data: a table with kind = \"random\" or \"file\""
)]
pub enum SchnakenbergInitial {
    /// The homogeneous steady state `(a + b, b/(a + b)²)` plus independent uniform noise in
    /// `[−amplitude, amplitude]` at every node, from a seeded generator (ChaCha8).
    Random {
        /// Seed of the generator.
        #[serde(
            default = "default_seed",
            deserialize_with = "crate::config::deserialize_seed"
        )]
        seed: u64,
        /// Half-width of the noise.
        #[serde(default = "default_amplitude")]
        amplitude: f64,
    },
    /// Nodal fields `u` and `v` read from a `.vtu` on the same mesh; nodes are matched by
    /// position within `tolerance`.
    File {
        /// The `.vtu` file.
        path: PathBuf,
        /// Largest distance between matched nodes.
        #[serde(default = "default_match_tolerance")]
        tolerance: f64,
    },
}

fn default_seed() -> u64 {
    1
}
fn default_amplitude() -> f64 {
    0.01
}
fn default_match_tolerance() -> f64 {
    1e-8
}

impl Default for SchnakenbergInitial {
    fn default() -> Self {
        Self::Random {
            seed: default_seed(),
            amplitude: default_amplitude(),
        }
    }
}

impl SchnakenbergConfig {
    /// Refuses a run on this configuration's mesh (of `cells` cells, if known) that would need
    /// more than `bytes_limit` bytes (see [`crate::config::check_run_size`]; both species'
    /// systems are solved by `numerics.solver`).
    ///
    /// # Errors
    /// [`crate::config::ConfigError::Invalid`] naming the key that sets the mesh's size.
    pub fn check_memory(&self, cells: Option<usize>, bytes_limit: u128) -> Result<(), ModelError> {
        let factors = 2 * crate::config::factor_weight(&self.numerics.solver);
        Ok(crate::config::check_run_size(
            &self.mesh,
            cells,
            factors,
            bytes_limit,
        )?)
    }

    /// Checks every section.
    ///
    /// # Errors
    /// [`ModelError::Config`] naming the offending key (`params.d` for the kinetics'
    /// parameters).
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.model != "schnakenberg" {
            return Err(ConfigError::Invalid {
                key: "model".into(),
                reason: format!("expected \"schnakenberg\", got \"{}\"", self.model),
            }
            .into());
        }
        self.mesh.validate()?;
        self.time.validate()?;
        self.numerics.validate()?;
        self.params
            .validate()
            .map_err(crate::config::as_params_error)?;
        match &self.initial {
            SchnakenbergInitial::Random { amplitude, seed } => {
                check("initial.amplitude", *amplitude, Rule::NonNegative)?;
                crate::config::check_seed("initial.seed", *seed)?;
            }
            SchnakenbergInitial::File { tolerance, .. } => {
                check("initial.tolerance", *tolerance, Rule::Positive)?;
            }
        }
        Ok(())
    }
}

/// Wall time spent in the parts of the steps so far (for benchmarks).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTiming {
    /// Assembling the reaction loads.
    pub reaction_s: f64,
    /// The two linear solves (and the stepper's history update).
    pub solve_s: f64,
    /// Diagnostics.
    pub diagnostics_s: f64,
}

/// The Schnakenberg model, ready to step.
pub struct SchnakenbergModel {
    kinetics: Schnakenberg,
    mesh: QuadMesh,
    load: FieldLoad,
    mass: SparseMatrix,
    u: Vec<f64>,
    v: Vec<f64>,
    /// `Uⁿ` during a step, then `U^{n+1} − Uⁿ`.
    du: Vec<f64>,
    dv: Vec<f64>,
    /// Row sums of `M`: `M𝟙[i] = ∫ φ_i`.
    mass_ones: Vec<f64>,
    /// `N[i] = ∫ u_h² v_h φ_i`.
    nonlinear: Vec<f64>,
    /// The reaction loads `F_uⁿ`, `F_vⁿ`.
    fu: Vec<f64>,
    fv: Vec<f64>,
    stepper_u: ImexStepper,
    stepper_v: ImexStepper,
    tau: f64,
    steps: usize,
    diagnostics: [f64; DIAGNOSTICS.len()],
    timing: StepTiming,
    /// The mesh and parameters, recorded in and checked against checkpoints.
    fingerprint: Fingerprint,
}

/// Names of the diagnostics, in CSV order.
///
/// `rate_u_l2` is the thesis' `‖(u^{n+1} − uⁿ)/τ‖` as an L² norm of the finite-element function;
/// `rate_u_nodal` is the Euclidean norm of the nodal vector `(U^{n+1} − Uⁿ)/τ`, the quantity
/// in the last column of the thesis' Table 3.1 (about 1/h times the L² norm).
pub const DIAGNOSTICS: [&str; 10] = [
    "rate_u_l2",
    "rate_v_l2",
    "relative_change",
    "relative_change_v",
    "u_min",
    "u_max",
    "v_min",
    "v_max",
    "rate_u_nodal",
    "rate_v_nodal",
];

impl SchnakenbergModel {
    /// Builds the model from a validated configuration: the mesh, the matrices, the initial
    /// data and the two time steppers.
    ///
    /// # Errors
    /// Invalid configurations, mesh errors, unreadable or mismatched initial data
    /// ([`ModelError::InitialData`]), and assembly or factorisation failures.
    pub fn new(config: &SchnakenbergConfig) -> Result<Self, ModelError> {
        config.validate()?;
        config.check_memory(None, motile_mesh::DEFAULT_MEMORY_LIMIT)?;
        let (mesh, _warnings) = config.mesh.build()?;
        Self::on_mesh(config, mesh)
    }

    /// Builds the model on a given mesh (the configuration's mesh section is ignored).
    ///
    /// # Errors
    /// As [`SchnakenbergModel::new`].
    pub fn on_mesh(config: &SchnakenbergConfig, mesh: QuadMesh) -> Result<Self, ModelError> {
        config.validate()?;
        let setup = |source| ModelError::Fem {
            step: 0,
            time: 0.0,
            source,
        };
        let rule = QuadratureRule::gauss(config.numerics.quadrature).map_err(setup)?;
        let edge_rule = EdgeRule::gauss(2).map_err(setup)?;
        let mut asm =
            Assembler::new(&mesh, &DofMap::scalar(&mesh), &rule, &edge_rule).map_err(setup)?;
        let mass = asm.bilinear(&mesh, forms::mass()).map_err(setup)?;
        let stiffness = asm.bilinear(&mesh, forms::laplace()).map_err(setup)?;
        let mut stiffness_v = stiffness.clone();
        let d = config.params.d;
        for x in stiffness_v.val_mut() {
            *x *= d;
        }
        let load = FieldLoad::new(&mesh, &rule).map_err(setup)?;
        let (u, v) = initial_data(config, &mesh)?;
        let solver_err = |source| ModelError::Solver {
            step: 0,
            time: 0.0,
            source,
        };
        let tau = config.time.tau;
        let scheme = config.time.scheme;
        let solver = &config.numerics.solver;
        let stepper_u =
            ImexStepper::new(scheme, tau, solver, &mass, &stiffness, &u).map_err(solver_err)?;
        let stepper_v =
            ImexStepper::new(scheme, tau, solver, &mass, &stiffness_v, &v).map_err(solver_err)?;
        let n = mesh.num_vertices();
        let mass_ones = mass.row_sums();
        let fingerprint = Fingerprint::new(
            &mesh,
            &RunParameters {
                params: &config.params,
                time: TimeStep { tau, scheme },
                numerics: &config.numerics,
            },
        )?;
        let mut model = Self {
            kinetics: config.params,
            mesh,
            load,
            mass,
            u,
            v,
            du: vec![0.0; n],
            dv: vec![0.0; n],
            mass_ones,
            nonlinear: vec![0.0; n],
            fu: vec![0.0; n],
            fv: vec![0.0; n],
            stepper_u,
            stepper_v,
            tau,
            steps: 0,
            diagnostics: [f64::NAN; DIAGNOSTICS.len()],
            timing: StepTiming::default(),
            fingerprint,
        };
        model.update_extrema();
        Ok(model)
    }

    /// The field u.
    pub fn u(&self) -> &[f64] {
        &self.u
    }
    /// The field v.
    pub fn v(&self) -> &[f64] {
        &self.v
    }
    /// The kinetics.
    pub fn kinetics(&self) -> &Schnakenberg {
        &self.kinetics
    }
    /// The mass matrix.
    pub fn mass(&self) -> &SparseMatrix {
        &self.mass
    }
    /// Accumulated wall time of the parts of the steps.
    pub fn timing(&self) -> StepTiming {
        self.timing
    }
    /// The value of the diagnostic `name` after the last step.
    pub fn diagnostic(&self, name: &str) -> Option<f64> {
        DIAGNOSTICS
            .iter()
            .position(|n| *n == name)
            .map(|i| self.diagnostics[i])
    }

    /// The non-linear part `N = ∫ u_h² v_h φ_i` of the reaction loads, by quadrature from the
    /// finite-element fields (3.2.45); the loads are formed from it by [`reaction_load`].
    fn assemble_reaction(&mut self) -> Result<(), ModelError> {
        let (step, time) = (self.steps + 1, (self.steps + 1) as f64 * self.tau);
        self.load
            .assemble_into(
                &self.mesh,
                [&self.u, &self.v],
                [&mut self.nonlinear],
                |[u, v]| [u * u * v],
            )
            .map_err(|source| ModelError::Fem { step, time, source })
    }

    fn update_extrema(&mut self) {
        let (umin, umax) = extrema(&self.u);
        let (vmin, vmax) = extrema(&self.v);
        self.diagnostics[4..8].copy_from_slice(&[umin, umax, vmin, vmax]);
    }
}

/// The homogeneous steady state `(a + b, b/(a + b)²)` (3.2.9).
pub fn steady_state(k: &Schnakenberg) -> [f64; 2] {
    let u = k.a + k.b;
    [u, k.b / (u * u)]
}

/// `f = γ(c₁ M𝟙 + c_M MUⁿ + c_N N)`: the Schnakenberg loads from the row sums of `M`, the
/// stepper's `MUⁿ` and the non-linear load `N` (`(a, −1, 1)` for u, `(b, 0, −1)` for v).
fn reaction_load(f: &mut [f64], gamma: f64, [c1, cm, cn]: [f64; 3], parts: [&[f64]; 3]) {
    let [ones, mu, nl] = parts;
    for (((f, &o), &m), &n) in f.iter_mut().zip(ones).zip(mu).zip(nl) {
        *f = gamma * (c1 * o + cm * m + cn * n);
    }
}

/// The minimum and maximum of a field; a zero is `+0` (a `-0` entry would print as `-0`).
pub(crate) fn extrema(x: &[f64]) -> (f64, f64) {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    (lo + 0.0, hi + 0.0)
}

/// `√q` of a squared norm `q` (a quadratic form that rounding may leave slightly negative), and
/// `+0` for `q ≤ 0`: `(-0.0).max(0.0)` may be `-0`, whose root `-0` would print as `-0`. NaN
/// stays NaN, for the driver to report.
pub(crate) fn norm_of_square(q: f64) -> f64 {
    if q > 0.0 || q.is_nan() { q.sqrt() } else { 0.0 }
}

/// `xᵀ M x` for a symmetric CSC matrix, without scratch: `Σ_j x_j Σ_{k ∈ col j} M_kj x_k`.
pub(crate) fn quadratic_form(m: &SparseMatrix, x: &[f64]) -> f64 {
    let (sym, vals) = (m.symbolic(), m.val());
    let rows = sym.row_idx();
    let mut sum = 0.0;
    for (j, &xj) in x.iter().enumerate() {
        let mut col = 0.0;
        for k in sym.col_range(j) {
            col += vals[k] * x[rows[k] as usize];
        }
        sum += xj * col;
    }
    sum
}

/// Initial data from the configuration.
fn initial_data(
    config: &SchnakenbergConfig,
    mesh: &QuadMesh,
) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let n = mesh.num_vertices();
    match &config.initial {
        SchnakenbergInitial::Random { seed, amplitude } => {
            let [us, vs] = steady_state(&config.params);
            let mut noise = UniformNoise::new(*seed, *amplitude);
            let u: Vec<f64> = (0..n).map(|_| us + noise.sample()).collect();
            let v: Vec<f64> = (0..n).map(|_| vs + noise.sample()).collect();
            Ok((u, v))
        }
        SchnakenbergInitial::File { path, tolerance } => {
            let fields = crate::initial::read_nodal_fields(path, mesh, &["u", "v"], *tolerance)?;
            let mut it = fields.into_iter();
            match (it.next(), it.next()) {
                (Some(u), Some(v)) => Ok((u, v)),
                _ => Err(ModelError::InitialData {
                    reason: "expected fields u and v".into(),
                }),
            }
        }
    }
}

impl Model for SchnakenbergModel {
    fn name(&self) -> &'static str {
        "schnakenberg"
    }
    fn mesh(&self) -> &QuadMesh {
        &self.mesh
    }
    fn tau(&self) -> f64 {
        self.tau
    }
    fn steps_taken(&self) -> usize {
        self.steps
    }
    fn num_dofs(&self) -> usize {
        2 * self.mesh.num_vertices()
    }

    fn step(&mut self) -> Result<(), ModelError> {
        let t0 = Instant::now();
        self.assemble_reaction()?;
        let t1 = Instant::now();
        let (step, time) = (self.steps + 1, (self.steps + 1) as f64 * self.tau);
        let err = |source| ModelError::Solver { step, time, source };
        // The two species are independent given the loads: each core solves one and computes
        // its diagnostics. Each is the same computation whichever thread runs it, so results do
        // not depend on the threads.
        let inv_tau = 1.0 / self.tau;
        let (ones, nl, k) = (&self.mass_ones, &self.nonlinear, self.kinetics);
        let species = |stepper: &mut ImexStepper,
                       x: &mut Vec<f64>,
                       d: &mut Vec<f64>,
                       f: &mut Vec<f64>,
                       coeffs: [f64; 3]| {
            let t = Instant::now();
            reaction_load(f, k.gamma, coeffs, [ones, stepper.mass_products().0, nl]);
            let load_s = t.elapsed().as_secs_f64();
            d.copy_from_slice(x);
            stepper.step_fixed(x, f)?;
            let t = Instant::now();
            // d ← U^{n+1} − Uⁿ.
            for (d, &x) in d.iter_mut().zip(x.iter()) {
                *d = x - *d;
            }
            // ‖d‖²_M = dᵀ(M U^{n+1} − M Uⁿ): the stepper keeps both products.
            let (now, before) = stepper.mass_products();
            let m2: f64 = d
                .iter()
                .zip(now.iter().zip(before))
                .map(|(d, (a, b))| d * (a - b))
                .sum();
            let sq = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>();
            let (lo, hi) = extrema(x);
            let d2 = sq(d);
            let diag = [
                norm_of_square(m2) * inv_tau,
                (d2 / sq(x)).sqrt(),
                lo,
                hi,
                d2.sqrt() * inv_tau,
            ];
            Ok::<_, motile_solvers::SolverError>((diag, t.elapsed().as_secs_f64(), load_s))
        };
        let (su, sv) = (&mut self.stepper_u, &mut self.stepper_v);
        let (u, v, du, dv) = (&mut self.u, &mut self.v, &mut self.du, &mut self.dv);
        let (fu, fv) = (&mut self.fu, &mut self.fv);
        let (cu, cv) = ([k.a, -1.0, 1.0], [k.b, 0.0, -1.0]);
        let (ru, rv) = rayon::join(|| species(su, u, du, fu, cu), || species(sv, v, dv, fv, cv));
        let (du, tu, lu) = ru.map_err(err)?;
        let (dv, tv, lv) = rv.map_err(err)?;
        self.steps += 1;
        self.diagnostics = [
            du[0], dv[0], du[1], dv[1], du[2], du[3], dv[2], dv[3], du[4], dv[4],
        ];
        let t2 = Instant::now();
        // The loads' final step and the diagnostics ran inside the parallel part; their times
        // (the slower species') are reported separately from the solves.
        let (diag_s, load_s) = (tu.max(tv), lu.max(lv));
        self.timing.reaction_s += (t1 - t0).as_secs_f64() + load_s;
        self.timing.solve_s += (t2 - t1).as_secs_f64() - diag_s - load_s;
        self.timing.diagnostics_s += diag_s;
        Ok(())
    }

    fn fields(&self) -> Vec<Field<'_>> {
        vec![
            Field::point_scalar("u", &self.u),
            Field::point_scalar("v", &self.v),
        ]
    }

    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        DIAGNOSTICS
            .iter()
            .copied()
            .zip(self.diagnostics.iter().copied())
            .collect()
    }

    fn summary(&self) -> serde_json::Map<String, serde_json::Value> {
        let [us, vs] = steady_state(&self.kinetics);
        let mut m = serde_json::Map::new();
        m.insert(
            "steady_state".into(),
            serde_json::json!({ "u": us, "v": vs }),
        );
        m
    }

    fn fingerprint(&self) -> Option<&Fingerprint> {
        Some(&self.fingerprint)
    }

    fn save_state(&self) -> ModelState {
        let mut s = ModelState {
            model: self.name().into(),
            step: self.steps,
            fingerprint: Some(self.fingerprint.clone()),
            vectors: Default::default(),
        };
        s.vectors.insert("u".into(), self.u.clone());
        s.vectors.insert("v".into(), self.v.clone());
        s.vectors
            .insert("diagnostics".into(), self.diagnostics.to_vec());
        s.insert_stepper("stepper_u", &self.stepper_u);
        s.insert_stepper("stepper_v", &self.stepper_v);
        s
    }

    fn restore_state(&mut self, state: &ModelState) -> Result<(), ModelError> {
        state.expect_model(self.name())?;
        state.expect_fingerprint(&self.fingerprint)?;
        let n = self.mesh.num_vertices();
        // Everything is checked before anything changes: a refused state leaves the model as
        // it was. (Both steppers have the same scheme and τ, so the second cannot refuse what
        // the first accepted.)
        let u = state.finite_vector("u", n)?;
        let v = state.finite_vector("v", n)?;
        let diagnostics = state.vector("diagnostics", DIAGNOSTICS.len())?;
        state.check_stepper("stepper_u", n)?;
        state.check_stepper("stepper_v", n)?;
        state.restore_stepper("stepper_u", &mut self.stepper_u, n, self.tau)?;
        state.restore_stepper("stepper_v", &mut self.stepper_v, n, self.tau)?;
        self.u.copy_from_slice(u);
        self.v.copy_from_slice(v);
        self.diagnostics.copy_from_slice(diagnostics);
        self.steps = state.step;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinetics::Reaction;

    /// Norms and extrema never print as `-0`; a NaN norm stays NaN for the driver to report.
    #[test]
    fn zeros_are_positive_and_nan_stays() {
        let positive_zero = |x: f64| x == 0.0 && x.is_sign_positive();
        assert!(positive_zero(norm_of_square(-0.0)));
        assert!(positive_zero(norm_of_square(-1e-300)));
        assert_eq!(norm_of_square(4.0), 2.0);
        assert!(norm_of_square(f64::NAN).is_nan());
        let (lo, hi) = extrema(&[-0.0, -0.0]);
        assert!(positive_zero(lo) && positive_zero(hi));
    }

    /// The loads formed from `M𝟙`, `MUⁿ` and `N` equal the quadrature of the whole integrand
    /// `γ(a − u + u²v)`, `γ(b − u²v)` with the same rule, on the (non-affine) disk cells.
    #[test]
    fn loads_equal_the_quadrature_of_the_whole_integrand() {
        for q in [2, 3, 4] {
            let mut config = SchnakenbergConfig {
                mesh: MeshConfig::Disk {
                    refine: 3,
                    radius: 1.0,
                    center: [0.0, 0.0],
                },
                ..Default::default()
            };
            config.numerics.quadrature = q;
            let mut model = SchnakenbergModel::new(&config).unwrap();
            model.step().unwrap();
            model.step().unwrap();
            model.assemble_reaction().unwrap();
            let k = model.kinetics;
            let n = model.mesh.num_vertices();
            let parts = |s: &ImexStepper| -> [Vec<f64>; 3] {
                [
                    model.mass_ones.clone(),
                    s.mass_products().0.to_vec(),
                    model.nonlinear.clone(),
                ]
            };
            let (pu, pv) = (parts(&model.stepper_u), parts(&model.stepper_v));
            let (mut fu, mut fv) = (vec![0.0; n], vec![0.0; n]);
            reaction_load(&mut fu, k.gamma, [k.a, -1.0, 1.0], [&pu[0], &pu[1], &pu[2]]);
            reaction_load(&mut fv, k.gamma, [k.b, 0.0, -1.0], [&pv[0], &pv[1], &pv[2]]);
            let rule = QuadratureRule::gauss(q).unwrap();
            let mut load = FieldLoad::new(&model.mesh, &rule).unwrap();
            let (mut ru, mut rv) = (vec![0.0; n], vec![0.0; n]);
            load.assemble_into(&model.mesh, [&model.u, &model.v], [&mut ru, &mut rv], |w| {
                k.react(w)
            })
            .unwrap();
            // The terms nearly cancel near the steady state: rounding is relative to their
            // size, γ(a∫φ_i + |MUⁿ|_i + N_i).
            for (f, r, p) in [(&fu, &ru, &pu), (&fv, &rv, &pv)] {
                for i in 0..n {
                    let scale = k.gamma * (p[0][i] + p[1][i].abs() + p[2][i].abs());
                    assert!(
                        (f[i] - r[i]).abs() <= 1e-14 * scale,
                        "q = {q}, node {i}: {} vs {}",
                        f[i],
                        r[i]
                    );
                }
            }
        }
    }

    /// `xᵀMx` by columns equals `∫ u_h²` from the generic assembler's load `∫ u_h φ_i` (the
    /// same quadrature), for a field on the non-affine disk cells; with
    /// `x = 𝟙` it is the mesh's area, the sum of `M`'s row sums.
    #[test]
    fn quadratic_form_is_the_l2_norm_squared() {
        let mesh = motile_mesh::disk(motile_mesh::Point2::origin(), 1.0, 3).unwrap();
        let rule = QuadratureRule::gauss(2).unwrap();
        let mut asm = Assembler::new(
            &mesh,
            &DofMap::scalar(&mesh),
            &rule,
            &EdgeRule::gauss(2).unwrap(),
        )
        .unwrap();
        let mass = asm.bilinear(&mesh, forms::mass()).unwrap();
        let u: Vec<f64> = mesh
            .vertices()
            .iter()
            .map(|p| 1.0 + p.x - 2.0 * p.x * p.y)
            .collect();
        let mu = asm
            .linear(&mesh, |q, phi| q.value_of(&u) * phi.value)
            .unwrap();
        let want: f64 = u.iter().zip(&mu).map(|(a, b)| a * b).sum();
        let got = quadratic_form(&mass, &u);
        assert!((got - want).abs() <= 1e-13 * want, "{got} vs {want}");
        let ones = vec![1.0; u.len()];
        let area: f64 = mass.row_sums().iter().sum();
        let got = quadratic_form(&mass, &ones);
        assert!((got - area).abs() <= 1e-13 * area, "{got} vs {area}");
        assert!((area - std::f64::consts::PI).abs() < 0.05, "{area}");
    }
}
