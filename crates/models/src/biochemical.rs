//! The biochemical F-actin / myosin II model on a fixed domain (thesis §3.2.3, SPEC 5.3).
//!
//! # Equations
//! (3.2.49)–(3.2.50) on a fixed domain Ω with zero flux on ∂Ω:
//!
//! ```text
//! ρ_m,t = ∇·(D(ρ_a) ∇ρ_m),                 D(ρ_a) = 1/(1 + aρ_a),
//! ρ_a,t = dΔρ_a + (k3 ρ_a²/(1 + ρ_a²) + k4) ρ_cyt − e ρ_a,
//! ρ_cyt = (ρ_tot − ∫_Ω ρ_a)/|Ω|            (3.2.48, the well-mixed monomer pool),
//! ```
//!
//! with the Table 3.3 defaults a = 2, k3 = 500, k4 = 5, d = 0.4, e = 500, ρ_tot = 8
//! ([`BiochemicalParams`]). Myosin is conserved (`∫ρ_m` constant), and so is the total actin
//! `∫ρ_a + |Ω|ρ_cyt = ρ_tot`. Actin does not depend on myosin; myosin diffuses more slowly where
//! actin is high.
//!
//! # Discretisation
//! Q1 elements: mass `M`, stiffness `A`, and the weighted stiffness
//! `S(ρ_a)_ij = ∫ D(ρ_a,h) ∇φ_j·∇φ_i` with `D` evaluated at the quadrature points from the
//! finite-element field ρ_a,h (3.2.70). The actin reaction load
//! `F_i = ∫ (k3 ρ_a,h²/(1 + ρ_a,h²) + k4) ρ_cyt φ_i` is assembled by quadrature every step
//! (3.2.71 with 3.2.69), with ρ_cyt from the **current** actin,
//! `ρ_cyt^n = (ρ_tot − 1ᵀMρ_a^n)/|Ω|`, `|Ω| = 1ᵀM1`. In time, 2-SBDF (3.2.65)–(3.2.66) after one
//! 1-SBDF step:
//!
//! ```text
//! (3M + 2τS(ρ_a^*)) ρ_m^{n+1} = 4Mρ_m^n − Mρ_m^{n−1},
//! (3M + 2τ(dA + eM)) ρ_a^{n+1} = 4Mρ_a^n − Mρ_a^{n−1} + 2τ(2F^n − F^{n−1}).
//! ```
//!
//! **The decay −eρ_a is implicit** by default (in the constant matrix, [`DecayTreatment`]): with
//! e = 500 and τ = 2·10⁻³ the explicit part would have `eτ = 1`, close to the real stability limit
//! `4/3` of 2-SBDF's extrapolation `2Fⁿ − F^{n−1}`, while in the matrix it costs nothing (the
//! matrix stays constant, so it is factorised once, twice counting the start-up step), keeps the
//! order 2 and conservation, and leaves only the bounded polymerisation term explicit. The
//! thesis' (3.2.66) puts it in the explicit part; `numerics.decay = "explicit"` does that.
//!
//! **The myosin coefficient `ρ_a^*`** ([`MyosinCoefficient`]): the thesis uses `ρ_a^n` (3.2.65),
//! which makes the myosin equation first order in τ (the coefficient lags by one step). Since
//! actin does not depend on myosin, motile by default solves actin first and assembles
//! `S(ρ_a^{n+1})`: the myosin equation is then exactly 2-SBDF for a known coefficient, second
//! order. `numerics.myosin_coefficient = "lagged"` is the thesis' choice. Where a discrete ρ_a
//! undershoots below 0 (possible at sharp fronts), `D` uses `max(ρ_a, 0)`, so `D ∈ (0, 1]` and
//! `S` stays symmetric positive semidefinite.
//!
//! **Solvers.** `S(ρ_a)` is symmetric positive semidefinite with `S1 = 0` (the thesis calls it
//! non-symmetric and uses GMRES; SPEC 5.4 item 4), so the myosin system `3M + 2τS` is symmetric
//! positive definite and is solved by CG with IC(0) (`numerics.myosin_solver`), re-assembled into
//! the fixed pattern every step. The actin system is constant and factored once by Cholesky
//! (`numerics.actin_solver`). Conservation of myosin is exact in exact arithmetic
//! (`1ᵀS = 0`, so `3·1ᵀMρ_m^{n+1} = 4·1ᵀMρ_m^n − 1ᵀMρ_m^{n−1}`); in floating point it holds up to
//! the CG residual, hence the tight default tolerance (`rel_tol = 1e-13`).
//!
//! # Initial data ([`BiochemicalInitial`])
//! Seeded random noise about given values (the thesis: ρ_a = ρ_m = 1; the thesis does not state
//! the amplitude, motile uses 0.01), a half-disk actin profile (ρ_a = value where x > `split_x`,
//! 0 elsewhere, myosin random), or nodal fields `rho_m`, `rho_a` from a `.vtu`.
//!
//! # Homogeneous steady states
//! A uniform state `ρ_a = ρ` satisfies the scalar balance
//! `g(ρ) = (k3ρ²/(1 + ρ²) + k4)(ρ_tot/|Ω| − ρ) − eρ = 0` on `[0, ρ_tot/|Ω|]`.
//! [`homogeneous_steady_states`] finds every root by fine sampling and bisection (several roots
//! where the kinetics are bistable: on the unit disk Table 3.3 has one, ρ ≈ 0.0270, for ρ_tot = 8
//! and one, ρ ≈ 0.0162, for ρ_tot = 5, but three, ρ ≈ 0.0918, 0.1174 (unstable) and 2.350, for
//! ρ_tot = 16; the count depends on ρ_tot/|Ω|, so a coarse polygonal disk may differ), and
//! [`attracting_state`] the one uniform data run into (the well-mixed ODE `ρ' = g(ρ)` is
//! monotone). The discrete scheme keeps uniform data uniform (`A1 = 0`, `S1 = 0`), so it follows
//! the same ODE.
//!
//! # Diagnostics (every step, [`DIAGNOSTICS`])
//! `myosin_total = 1ᵀMρ_m`, `actin_total = 1ᵀMρ_a`, `rho_cyt = (ρ_tot − 1ᵀMρ_a)/|Ω|`,
//! `total_actin = 1ᵀMρ_a + |Ω|ρ_cyt` (ρ_tot by that definition, up to rounding: bookkeeping, not
//! a conservation law; the actin integral's discrete balance is tested instead),
//! min/max of both fields, `actin_area_fraction` (lumped: `Σ m_i [ρ_a,i > θ]/|Ω|` with
//! `m = M1`, θ = `params.actin_threshold`), `rate_m_l2`, `rate_a_l2 = ‖(ρ^{n+1} − ρⁿ)/τ‖_{L²}`
//! (`√(δᵀMδ)/τ`), and the CG iterations of the myosin solve.

use std::path::PathBuf;
use std::time::Instant;

use motile_fem::{Assembler, DofMap, EdgeRule, FieldLoad, QuadratureRule, SparseMatrix, forms};
use motile_mesh::QuadMesh;
use motile_mesh::io::Field;
use motile_solvers::{ImexScheme, ImexStepper, KrylovParams, Preconditioner, SolverConfig};
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, MeshConfig, OutputConfig, Rule, TimeConfig, check};
use crate::error::ModelError;
use crate::model::{Fingerprint, Model, ModelState, RunParameters, TimeStep};
use crate::random::UniformNoise;
use crate::schnakenberg::quadratic_form;

/// Parameters of the biochemical model (3.2.49)–(3.2.50); `Default` is Table 3.3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BiochemicalParams {
    /// Strength of the actin-dependent slowing of myosin diffusion, `D = 1/(1 + aρ_a)`.
    pub a: f64,
    /// Autocatalytic (nucleation-promoted) polymerisation rate.
    pub k3: f64,
    /// Basal polymerisation rate.
    pub k4: f64,
    /// Diffusivity of F-actin.
    pub d: f64,
    /// Depolymerisation rate.
    pub e: f64,
    /// Total actin (F-actin and monomers) in the cell, `ρ_tot` (thesis `ρ_a^tot`).
    pub rho_tot: f64,
    /// Threshold θ of the diagnostic `actin_area_fraction` (not a model parameter).
    pub actin_threshold: f64,
}

impl Default for BiochemicalParams {
    fn default() -> Self {
        Self {
            a: 2.0,
            k3: 500.0,
            k4: 5.0,
            d: 0.4,
            e: 500.0,
            rho_tot: 8.0,
            actin_threshold: 1.0,
        }
    }
}

impl BiochemicalParams {
    /// Checks the parameters: all finite, `a, k3, k4 ≥ 0`, `d, e, ρ_tot > 0`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the first offending parameter.
    pub fn validate(&self) -> Result<(), ModelError> {
        let check = |name: &'static str, value: f64, ok: bool, reason: &'static str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(ModelError::InvalidParameter {
                    name,
                    value,
                    reason: if value.is_finite() {
                        reason
                    } else {
                        "must be finite"
                    },
                })
            }
        };
        check("a", self.a, self.a >= 0.0, "must be non-negative")?;
        check("k3", self.k3, self.k3 >= 0.0, "must be non-negative")?;
        check("k4", self.k4, self.k4 >= 0.0, "must be non-negative")?;
        check("d", self.d, self.d > 0.0, "diffusivity must be positive")?;
        check("e", self.e, self.e > 0.0, "must be positive")?;
        check(
            "rho_tot",
            self.rho_tot,
            self.rho_tot > 0.0,
            "must be positive",
        )?;
        check(
            "actin_threshold",
            self.actin_threshold,
            true,
            "must be finite",
        )?;
        Ok(())
    }

    /// The polymerisation rate per monomer, `k3ρ²/(1 + ρ²) + k4`.
    pub fn polymerisation(&self, rho_a: f64) -> f64 {
        let r2 = rho_a * rho_a;
        self.k3 * r2 / (1.0 + r2) + self.k4
    }

    /// The myosin diffusivity `D(ρ_a) = 1/(1 + a·max(ρ_a, 0))`.
    pub fn myosin_diffusivity(&self, rho_a: f64) -> f64 {
        1.0 / (1.0 + self.a * rho_a.max(0.0))
    }

    /// The well-mixed balance `g(ρ) = (k3ρ²/(1 + ρ²) + k4)(ρ_tot/|Ω| − ρ) − eρ` of uniform actin
    /// `ρ` on a domain of area `area`.
    pub fn balance(&self, rho: f64, area: f64) -> f64 {
        self.polymerisation(rho) * (self.rho_tot / area - rho) - self.e * rho
    }
}

/// When the myosin diffusivity `D(ρ_a)` is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MyosinCoefficient {
    /// `S(ρ_a^{n+1})`, after the actin solve: second order (motile's default).
    #[default]
    Updated,
    /// `S(ρ_a^n)` as in the thesis (3.2.65): first order in the coupling.
    Lagged,
}

/// How the depolymerisation `−eρ_a` enters the scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DecayTreatment {
    /// In the constant actin matrix `3M + 2τ(dA + eM)` (motile's default).
    #[default]
    Implicit,
    /// In the explicit load, as in the thesis (3.2.66).
    Explicit,
}

/// Discretisation choices of the biochemical model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BiochemicalNumerics {
    /// Gauss points per direction on cells (2 = deal.II's `QGauss(2)`).
    #[serde(default = "default_quadrature")]
    pub quadrature: usize,
    /// Solver of the myosin system `3M + 2τS(ρ_a)`, new values every step (default CG with
    /// IC(0), `rel_tol = 1e-13`, and `check_residual = false` as for the actin solver: nothing
    /// reads the residual of a direct solve).
    #[serde(default = "default_myosin_solver")]
    pub myosin_solver: SolverConfig,
    /// Solver of the constant actin system (default Cholesky, factored once, without the
    /// residual product after each solve: nothing reads it).
    #[serde(default = "default_actin_solver")]
    pub actin_solver: SolverConfig,
    /// When `D(ρ_a)` is evaluated.
    #[serde(default)]
    pub myosin_coefficient: MyosinCoefficient,
    /// Where `−eρ_a` goes.
    #[serde(default)]
    pub decay: DecayTreatment,
}

fn default_quadrature() -> usize {
    2
}
fn default_actin_solver() -> SolverConfig {
    SolverConfig::cholesky().with_residual_check(false)
}
fn default_myosin_solver() -> SolverConfig {
    // check_residual only matters if the method is changed to a direct one; nothing reads the
    // residual, so it is off as for the actin solver.
    SolverConfig::cg(Preconditioner::Ic0)
        .with_params(KrylovParams {
            rel_tol: 1e-13,
            ..KrylovParams::default()
        })
        .with_residual_check(false)
}

impl Default for BiochemicalNumerics {
    fn default() -> Self {
        Self {
            quadrature: default_quadrature(),
            myosin_solver: default_myosin_solver(),
            actin_solver: default_actin_solver(),
            myosin_coefficient: MyosinCoefficient::default(),
            decay: DecayTreatment::default(),
        }
    }
}

impl BiochemicalNumerics {
    /// Checks the quadrature order (2..=10, see [`crate::config::check_quadrature`]) and both
    /// solver configurations.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::config::check_quadrature(self.quadrature)?;
        for (key, s) in [
            ("numerics.myosin_solver", &self.myosin_solver),
            ("numerics.actin_solver", &self.actin_solver),
        ] {
            s.validate()
                .map_err(|e| crate::config::solver_error(key, e))?;
        }
        Ok(())
    }
}

/// Configuration of a biochemical run (`motile run biochemical`); every section defaults to
/// the thesis run (r = 5 disk, τ = 2·10⁻³, t = 6, 2-SBDF, Table 3.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BiochemicalConfig {
    /// Always `"biochemical"`.
    #[serde(default = "model_name")]
    pub model: String,
    /// The mesh.
    #[serde(default)]
    pub mesh: MeshConfig,
    /// Time step, final time, scheme.
    #[serde(default = "default_time")]
    pub time: TimeConfig,
    /// Quadrature, the two solvers, and the treatment of the coupling and the decay.
    #[serde(default)]
    pub numerics: BiochemicalNumerics,
    /// Output cadence and format.
    #[serde(default)]
    pub output: OutputConfig,
    /// The parameters (Table 3.3).
    #[serde(default)]
    pub params: BiochemicalParams,
    /// The initial data.
    #[serde(default)]
    pub initial: BiochemicalInitial,
}

fn model_name() -> String {
    "biochemical".into()
}
fn default_time() -> TimeConfig {
    TimeConfig {
        tau: 2e-3,
        t_end: 6.0,
        steps: None,
        scheme: ImexScheme::Sbdf2,
    }
}

impl Default for BiochemicalConfig {
    fn default() -> Self {
        Self {
            model: model_name(),
            mesh: MeshConfig::default(),
            time: default_time(),
            numerics: BiochemicalNumerics::default(),
            output: OutputConfig::default(),
            params: BiochemicalParams::default(),
            initial: BiochemicalInitial::default(),
        }
    }
}

/// Initial data of the biochemical model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    rename_all = "snake_case",
    deny_unknown_fields,
    expecting = "initial data: a table with kind = \"random\", \"half_disk\" or \"file\""
)]
pub enum BiochemicalInitial {
    /// `ρ_m = rho_m + noise`, `ρ_a = rho_a + noise`, independent uniform noise in
    /// `[−amplitude, amplitude]` at every node from a seeded generator (ChaCha8; myosin first).
    Random {
        /// Seed of the generator.
        #[serde(
            default = "default_seed",
            deserialize_with = "crate::config::deserialize_seed"
        )]
        seed: u64,
        /// Mean myosin.
        #[serde(default = "one")]
        rho_m: f64,
        /// Mean F-actin.
        #[serde(default = "one")]
        rho_a: f64,
        /// Half-width of the noise (0: uniform data).
        #[serde(default = "default_amplitude")]
        amplitude: f64,
    },
    /// `ρ_a = rho_a` at nodes with `x > split_x` and 0 elsewhere; myosin random about `rho_m`.
    HalfDisk {
        /// Seed of the generator of the myosin noise.
        #[serde(
            default = "default_seed",
            deserialize_with = "crate::config::deserialize_seed"
        )]
        seed: u64,
        /// Mean myosin.
        #[serde(default = "one")]
        rho_m: f64,
        /// F-actin on the half `x > split_x`.
        #[serde(default = "one")]
        rho_a: f64,
        /// Half-width of the myosin noise.
        #[serde(default = "default_amplitude")]
        amplitude: f64,
        /// The dividing line `x = split_x`.
        #[serde(default)]
        split_x: f64,
    },
    /// Nodal fields `rho_m` and `rho_a` read from a `.vtu` on the same mesh; nodes are matched
    /// by position within `tolerance`.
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
fn one() -> f64 {
    1.0
}
fn default_amplitude() -> f64 {
    0.01
}
fn default_match_tolerance() -> f64 {
    1e-8
}

impl Default for BiochemicalInitial {
    fn default() -> Self {
        Self::Random {
            seed: default_seed(),
            rho_m: 1.0,
            rho_a: 1.0,
            amplitude: default_amplitude(),
        }
    }
}

impl BiochemicalConfig {
    /// Refuses a run on this configuration's mesh (of `cells` cells, if known) that would need
    /// more than `bytes_limit` bytes (see [`crate::config::check_run_size`]; one system each
    /// for `numerics.myosin_solver` and `numerics.actin_solver`).
    ///
    /// # Errors
    /// [`crate::config::ConfigError::Invalid`] naming the key that sets the mesh's size.
    pub fn check_memory(&self, cells: Option<usize>, bytes_limit: u128) -> Result<(), ModelError> {
        let factors = crate::config::factor_weight(&self.numerics.myosin_solver)
            + crate::config::factor_weight(&self.numerics.actin_solver);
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
    /// [`ModelError::Config`] naming the offending key (`params.e` for the parameters).
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.model != "biochemical" {
            return Err(ConfigError::Invalid {
                key: "model".into(),
                reason: format!("expected \"biochemical\", got \"{}\"", self.model),
            }
            .into());
        }
        self.mesh.validate()?;
        self.time.validate()?;
        self.numerics.validate()?;
        self.params
            .validate()
            .map_err(crate::config::as_params_error)?;
        let densities = |rho_m: f64, rho_a: f64, amplitude: f64| -> Result<(), ModelError> {
            check("initial.rho_m", rho_m, Rule::NonNegative)?;
            check("initial.rho_a", rho_a, Rule::NonNegative)?;
            check("initial.amplitude", amplitude, Rule::NonNegative)?;
            if amplitude > rho_m {
                return Err(ModelError::invalid(
                    "initial.amplitude",
                    format!(
                        "{amplitude} exceeds initial.rho_m = {rho_m}: the myosin density would \
                         be negative"
                    ),
                ));
            }
            Ok(())
        };
        match &self.initial {
            BiochemicalInitial::Random {
                rho_m,
                rho_a,
                amplitude,
                seed,
            } => {
                densities(*rho_m, *rho_a, *amplitude)?;
                crate::config::check_seed("initial.seed", *seed)?;
                if *amplitude > *rho_a {
                    return Err(ModelError::invalid(
                        "initial.amplitude",
                        format!(
                            "{amplitude} exceeds initial.rho_a = {rho_a}: the actin density \
                             would be negative"
                        ),
                    ));
                }
            }
            BiochemicalInitial::HalfDisk {
                rho_m,
                rho_a,
                amplitude,
                split_x,
                seed,
            } => {
                densities(*rho_m, *rho_a, *amplitude)?;
                crate::config::check_seed("initial.seed", *seed)?;
                check("initial.split_x", *split_x, Rule::Finite)?;
            }
            BiochemicalInitial::File { tolerance, .. } => {
                check("initial.tolerance", *tolerance, Rule::Positive)?;
            }
        }
        Ok(())
    }
}

/// A homogeneous steady state of the kinetics with the conserved pool.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyState {
    /// Uniform F-actin ρ_a.
    pub rho_a: f64,
    /// The monomer pool `ρ_tot/|Ω| − ρ_a`.
    pub rho_cyt: f64,
    /// Stable for the well-mixed dynamics (`g'(ρ_a) < 0`).
    pub stable: bool,
}

/// Every root of the scalar balance `g(ρ) = (k3ρ²/(1 + ρ²) + k4)(ρ_tot/|Ω| − ρ) − eρ` on
/// `[0, ρ_tot/|Ω|]` (`area` = |Ω|), in increasing order.
///
/// `g(0) = k4ρ_tot/|Ω| ≥ 0 > g(ρ_tot/|Ω|)`, so there is at least one root. The interval is
/// sampled at 20 000 points, every sign change is refined by bisection to adjacent floats, and
/// each root is classified by the sign of `g'` (central difference). Two roots closer than the
/// sample spacing `ρ_tot/(20 000|Ω|)` (and a double root, a tangency) can be missed.
///
/// # Errors
/// [`ModelError::InvalidParameter`] for invalid parameters or a non-positive area.
pub fn homogeneous_steady_states(
    params: &BiochemicalParams,
    area: f64,
) -> Result<Vec<SteadyState>, ModelError> {
    params.validate()?;
    if !(area.is_finite() && area > 0.0) {
        return Err(ModelError::InvalidParameter {
            name: "area",
            value: area,
            reason: "the domain area must be positive",
        });
    }
    let c = params.rho_tot / area;
    let g = |r: f64| params.balance(r, area);
    const SAMPLES: usize = 20_000;
    let mut roots = Vec::new();
    let mut x0 = 0.0;
    let mut g0 = g(x0);
    if g0 == 0.0 {
        roots.push(0.0);
    }
    for i in 1..=SAMPLES {
        let x1 = c * i as f64 / SAMPLES as f64;
        let g1 = g(x1);
        if g1 == 0.0 {
            roots.push(x1);
        } else if g0 != 0.0 && (g0 > 0.0) != (g1 > 0.0) {
            let (mut lo, mut hi, glo) = (x0, x1, g0);
            // Bisection to adjacent floats (at most ~64 halvings).
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if (g(mid) > 0.0) == (glo > 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            roots.push(if g(lo).abs() <= g(hi).abs() { lo } else { hi });
        }
        x0 = x1;
        g0 = g1;
    }
    Ok(roots
        .into_iter()
        .map(|r| SteadyState {
            rho_a: r,
            rho_cyt: c - r,
            stable: decreases_through(g, r, c),
        })
        .collect())
}

/// The homogeneous steady state that uniform actin data `rho0` converge to under the
/// well-mixed dynamics `ρ' = g(ρ)`: the smallest root above `rho0` if `g(rho0) > 0`, the
/// largest below it if `g(rho0) < 0`, `rho0` itself if it is a root.
///
/// # Errors
/// As [`homogeneous_steady_states`], and [`ModelError::InvalidParameter`] if `rho0` is not in
/// `[0, ρ_tot/|Ω|]`.
pub fn attracting_state(
    params: &BiochemicalParams,
    area: f64,
    rho0: f64,
) -> Result<SteadyState, ModelError> {
    let states = homogeneous_steady_states(params, area)?;
    let c = params.rho_tot / area;
    if !(rho0.is_finite() && (0.0..=c).contains(&rho0)) {
        return Err(ModelError::InvalidParameter {
            name: "rho0",
            value: rho0,
            reason: "uniform actin must lie in [0, rho_tot/|omega|]",
        });
    }
    let g0 = params.balance(rho0, area);
    let pick = if g0 > 0.0 {
        states.iter().find(|s| s.rho_a >= rho0)
    } else if g0 < 0.0 {
        states.iter().rev().find(|s| s.rho_a <= rho0)
    } else {
        None
    };
    Ok(match pick {
        Some(s) => *s,
        None => SteadyState {
            rho_a: rho0,
            rho_cyt: c - rho0,
            stable: decreases_through(|r| params.balance(r, area), rho0, c),
        },
    })
}

/// Whether `g` decreases through `r` (a root of the well-mixed `ρ' = g(ρ)` that is stable):
/// the sign of the central difference of step `1e-7·max(c, 1)` (`c = ρ_tot/|Ω|`).
fn decreases_through(g: impl Fn(f64) -> f64, r: f64, c: f64) -> bool {
    let h = 1e-7 * c.max(1.0);
    g(r + h) < g(r - h)
}

/// Wall time spent in the parts of the steps so far (for benchmarks).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTiming {
    /// Assembling the actin reaction load (and ρ_cyt).
    pub reaction_s: f64,
    /// Re-assembling `S(ρ_a)` into the fixed pattern.
    pub assembly_s: f64,
    /// The myosin solve (preconditioner update and CG).
    pub myosin_solve_s: f64,
    /// The actin solve (Cholesky, factored once per scheme phase).
    pub actin_solve_s: f64,
    /// Diagnostics.
    pub diagnostics_s: f64,
}

/// Names of the diagnostics, in CSV order.
pub const DIAGNOSTICS: [&str; 12] = [
    "myosin_total",
    "actin_total",
    "rho_cyt",
    "total_actin",
    "rho_m_min",
    "rho_m_max",
    "rho_a_min",
    "rho_a_max",
    "actin_area_fraction",
    "rate_m_l2",
    "rate_a_l2",
    "myosin_iterations",
];

/// The biochemical model, ready to step.
pub struct BiochemicalModel {
    params: BiochemicalParams,
    numerics: BiochemicalNumerics,
    mesh: QuadMesh,
    asm: Assembler,
    load: FieldLoad,
    mass: SparseMatrix,
    /// `M1`: `Σ_i lumped[i] x_i = 1ᵀMx`.
    lumped: Vec<f64>,
    area: f64,
    /// `S(ρ_a)`, re-assembled into the pattern every step.
    s: SparseMatrix,
    rho_m: Vec<f64>,
    rho_a: Vec<f64>,
    /// `ρⁿ` during a step, then `ρ^{n+1} − ρⁿ`.
    dm: Vec<f64>,
    da: Vec<f64>,
    /// Zero load of the myosin equation.
    zero: Vec<f64>,
    fa: Vec<f64>,
    stepper_m: ImexStepper,
    stepper_a: ImexStepper,
    tau: f64,
    steps: usize,
    initial_actin_mean: f64,
    diagnostics: [f64; DIAGNOSTICS.len()],
    timing: StepTiming,
    /// The mesh and parameters, recorded in and checked against checkpoints.
    fingerprint: Fingerprint,
}

impl BiochemicalModel {
    /// Builds the model from a validated configuration: the mesh, the matrices, the initial
    /// data and the two time steppers.
    ///
    /// # Errors
    /// Invalid configurations, mesh errors, unusable initial data
    /// ([`ModelError::InitialData`]: unreadable or mismatched file, negative or non-finite
    /// values, more F-actin than `ρ_tot`), and assembly or factorisation failures.
    pub fn new(config: &BiochemicalConfig) -> Result<Self, ModelError> {
        config.validate()?;
        config.check_memory(None, motile_mesh::DEFAULT_MEMORY_LIMIT)?;
        let (mesh, _warnings) = config.mesh.build()?;
        Self::on_mesh(config, mesh)
    }

    /// Builds the model on a given mesh (the configuration's mesh section is ignored).
    ///
    /// # Errors
    /// As [`BiochemicalModel::new`].
    pub fn on_mesh(config: &BiochemicalConfig, mesh: QuadMesh) -> Result<Self, ModelError> {
        config.validate()?;
        let setup = |source| ModelError::Fem {
            step: 0,
            time: 0.0,
            source,
        };
        let params = config.params;
        let numerics = config.numerics;
        let rule = QuadratureRule::gauss(numerics.quadrature).map_err(setup)?;
        let edge_rule = EdgeRule::gauss(2).map_err(setup)?;
        let mut asm =
            Assembler::new(&mesh, &DofMap::scalar(&mesh), &rule, &edge_rule).map_err(setup)?;
        let mass = asm.bilinear(&mesh, forms::mass()).map_err(setup)?;
        let mut k_a = asm.bilinear(&mesh, forms::laplace()).map_err(setup)?;
        let e_implicit = match numerics.decay {
            DecayTreatment::Implicit => params.e,
            DecayTreatment::Explicit => 0.0,
        };
        for (k, &m) in k_a.val_mut().iter_mut().zip(mass.val()) {
            *k = params.d * *k + e_implicit * m;
        }
        let n = mesh.num_vertices();
        let lumped = mass.row_sums();
        let area: f64 = lumped.iter().sum();
        let load = FieldLoad::new(&mesh, &rule).map_err(setup)?;
        let (rho_m, rho_a) = initial_data(config, &mesh)?;
        let actin = dot(&lumped, &rho_a);
        if actin > params.rho_tot {
            return Err(ModelError::InitialData {
                reason: format!(
                    "the initial F-actin integral {actin} exceeds rho_tot = {}: the monomer pool \
                     would be negative",
                    params.rho_tot
                ),
            });
        }
        let mut s = asm.zero_matrix();
        asm.bilinear_into(
            &mesh,
            &mut s,
            forms::weighted_laplace_field(&mesh, &rho_a, |r| params.myosin_diffusivity(r))
                .map_err(setup)?,
        )
        .map_err(setup)?;
        let solver_err = |source| ModelError::Solver {
            step: 0,
            time: 0.0,
            source,
        };
        let tau = config.time.tau;
        let scheme = config.time.scheme;
        let stepper_m = ImexStepper::new(scheme, tau, &numerics.myosin_solver, &mass, &s, &rho_m)
            .map_err(solver_err)?;
        let stepper_a = ImexStepper::new(scheme, tau, &numerics.actin_solver, &mass, &k_a, &rho_a)
            .map_err(solver_err)?;
        let fingerprint = Fingerprint::new(
            &mesh,
            &RunParameters {
                params: &params,
                time: TimeStep { tau, scheme },
                numerics: &numerics,
            },
        )?;
        let mut model = Self {
            params,
            numerics,
            mesh,
            asm,
            load,
            mass,
            lumped,
            area,
            s,
            rho_m,
            rho_a,
            dm: vec![0.0; n],
            da: vec![0.0; n],
            zero: vec![0.0; n],
            fa: vec![0.0; n],
            stepper_m,
            stepper_a,
            tau,
            steps: 0,
            initial_actin_mean: actin / area,
            diagnostics: [f64::NAN; DIAGNOSTICS.len()],
            timing: StepTiming::default(),
            fingerprint,
        };
        model.update_state_diagnostics();
        model.diagnostics[11] = 0.0;
        Ok(model)
    }

    /// The myosin field ρ_m.
    pub fn rho_m(&self) -> &[f64] {
        &self.rho_m
    }
    /// The F-actin field ρ_a.
    pub fn rho_a(&self) -> &[f64] {
        &self.rho_a
    }
    /// The parameters.
    pub fn params(&self) -> &BiochemicalParams {
        &self.params
    }
    /// The mass matrix.
    pub fn mass(&self) -> &SparseMatrix {
        &self.mass
    }
    /// The area `|Ω| = 1ᵀM1`.
    pub fn area(&self) -> f64 {
        self.area
    }
    /// The monomer pool `ρ_cyt = (ρ_tot − 1ᵀMρ_a)/|Ω|` of the current actin.
    pub fn rho_cyt(&self) -> f64 {
        (self.params.rho_tot - dot(&self.lumped, &self.rho_a)) / self.area
    }
    /// `1ᵀMx` for a nodal field `x`.
    ///
    /// # Panics
    /// If `x.len()` is not the number of vertices.
    pub fn integral(&self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.lumped.len(), "one value per vertex");
        dot(&self.lumped, x)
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
    /// The homogeneous steady states of the kinetics on this domain.
    ///
    /// # Errors
    /// As [`homogeneous_steady_states`] (never for a built model).
    pub fn steady_states(&self) -> Result<Vec<SteadyState>, ModelError> {
        homogeneous_steady_states(&self.params, self.area)
    }

    fn err_at(&self) -> (usize, f64) {
        (self.steps + 1, (self.steps + 1) as f64 * self.tau)
    }

    /// `F_i = ∫ (k3ρ_a²/(1+ρ_a²) + k4) ρ_cyt φ_i` (minus `∫eρ_a φ_i` if the decay is explicit),
    /// with `ρ_cyt` of the current actin.
    fn assemble_reaction(&mut self) -> Result<(), ModelError> {
        let p = self.params;
        let rho_cyt = self.rho_cyt();
        let e_explicit = match self.numerics.decay {
            DecayTreatment::Implicit => 0.0,
            DecayTreatment::Explicit => p.e,
        };
        let (step, time) = self.err_at();
        self.load
            .assemble_into(&self.mesh, [&self.rho_a], [&mut self.fa], |[r]| {
                [p.polymerisation(r) * rho_cyt - e_explicit * r]
            })
            .map_err(|source| ModelError::Fem { step, time, source })
    }

    /// Re-assembles `S(ρ_a)` into the pattern from the current actin.
    fn assemble_s(&mut self) -> Result<(), ModelError> {
        let p = self.params;
        let (step, time) = self.err_at();
        let fem = |source| ModelError::Fem { step, time, source };
        let s = forms::weighted_laplace_field(&self.mesh, &self.rho_a, |r| p.myosin_diffusivity(r))
            .map_err(fem)?;
        self.asm
            .bilinear_into(&self.mesh, &mut self.s, s)
            .map_err(fem)
    }

    fn solve_myosin(&mut self) -> Result<(), ModelError> {
        let (step, time) = self.err_at();
        let info = self
            .stepper_m
            .step(&self.mass, &self.s, &mut self.rho_m, &self.zero)
            .map_err(|source| ModelError::Solver { step, time, source })?;
        self.diagnostics[11] = info.iterations as f64;
        Ok(())
    }

    /// The diagnostics that depend only on the current state.
    fn update_state_diagnostics(&mut self) {
        let myosin = dot(&self.lumped, &self.rho_m);
        let actin = dot(&self.lumped, &self.rho_a);
        let rho_cyt = (self.params.rho_tot - actin) / self.area;
        let (m_min, m_max) = extrema(&self.rho_m);
        let (a_min, a_max) = extrema(&self.rho_a);
        let theta = self.params.actin_threshold;
        // A fold from +0, not `sum()`: the empty sum of f64 is -0, which the CSV printed as
        // `-0` whenever no node is above the threshold.
        let above = self
            .lumped
            .iter()
            .zip(&self.rho_a)
            .filter(|&(_, &r)| r > theta)
            .fold(0.0, |s, (m, _)| s + m);
        self.diagnostics[0..9].copy_from_slice(&[
            myosin,
            actin,
            rho_cyt,
            actin + self.area * rho_cyt,
            m_min,
            m_max,
            a_min,
            a_max,
            above / self.area,
        ]);
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

use crate::schnakenberg::{extrema, norm_of_square};

/// Initial data from the configuration, checked to be finite and non-negative.
fn initial_data(
    config: &BiochemicalConfig,
    mesh: &QuadMesh,
) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let n = mesh.num_vertices();
    let (rho_m, rho_a) = match &config.initial {
        BiochemicalInitial::Random {
            seed,
            rho_m,
            rho_a,
            amplitude,
        } => {
            let mut noise = UniformNoise::new(*seed, *amplitude);
            let m: Vec<f64> = (0..n).map(|_| rho_m + noise.sample()).collect();
            let a: Vec<f64> = (0..n).map(|_| rho_a + noise.sample()).collect();
            (m, a)
        }
        BiochemicalInitial::HalfDisk {
            seed,
            rho_m,
            rho_a,
            amplitude,
            split_x,
        } => {
            let mut noise = UniformNoise::new(*seed, *amplitude);
            let m: Vec<f64> = (0..n).map(|_| rho_m + noise.sample()).collect();
            let a: Vec<f64> = mesh
                .vertices()
                .iter()
                .map(|p| if p.x > *split_x { *rho_a } else { 0.0 })
                .collect();
            (m, a)
        }
        BiochemicalInitial::File { path, tolerance } => {
            let fields =
                crate::initial::read_nodal_fields(path, mesh, &["rho_m", "rho_a"], *tolerance)?;
            let mut it = fields.into_iter();
            match (it.next(), it.next()) {
                (Some(m), Some(a)) => (m, a),
                _ => {
                    return Err(ModelError::InitialData {
                        reason: "expected fields rho_m and rho_a".into(),
                    });
                }
            }
        }
    };
    for (name, f) in [("rho_m", &rho_m), ("rho_a", &rho_a)] {
        if let Some((i, v)) = f
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
        {
            return Err(ModelError::InitialData {
                reason: format!(
                    "{name} = {v} at node {i}: densities must be finite and non-negative"
                ),
            });
        }
    }
    Ok((rho_m, rho_a))
}

impl Model for BiochemicalModel {
    fn name(&self) -> &'static str {
        "biochemical"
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
        self.dm.copy_from_slice(&self.rho_m);
        self.da.copy_from_slice(&self.rho_a);
        let lagged = self.numerics.myosin_coefficient == MyosinCoefficient::Lagged;
        let (mut assembly, mut myosin) = (0.0, 0.0);
        if lagged {
            let ta = Instant::now();
            self.assemble_s()?;
            let tb = Instant::now();
            self.solve_myosin()?;
            assembly += (tb - ta).as_secs_f64();
            myosin += tb.elapsed().as_secs_f64();
        }
        let ta = Instant::now();
        let (step, time) = self.err_at();
        self.stepper_a
            .step_fixed(&mut self.rho_a, &self.fa)
            .map_err(|source| ModelError::Solver { step, time, source })?;
        let actin = ta.elapsed().as_secs_f64();
        if !lagged {
            let ta = Instant::now();
            self.assemble_s()?;
            let tb = Instant::now();
            self.solve_myosin()?;
            assembly += (tb - ta).as_secs_f64();
            myosin += tb.elapsed().as_secs_f64();
        }
        let t2 = Instant::now();
        self.steps += 1;
        for (name, f) in [("rho_m", &self.rho_m), ("rho_a", &self.rho_a)] {
            if f.iter().any(|v| !v.is_finite()) {
                return Err(ModelError::NonFiniteField {
                    step: self.steps,
                    time: self.time(),
                    field: name.into(),
                });
            }
        }
        for (d, &x) in self.dm.iter_mut().zip(&self.rho_m) {
            *d = x - *d;
        }
        for (d, &x) in self.da.iter_mut().zip(&self.rho_a) {
            *d = x - *d;
        }
        let inv_tau = 1.0 / self.tau;
        self.diagnostics[9] = norm_of_square(quadratic_form(&self.mass, &self.dm)) * inv_tau;
        self.diagnostics[10] = norm_of_square(quadratic_form(&self.mass, &self.da)) * inv_tau;
        self.update_state_diagnostics();
        let (integral, rho_cyt) = (self.diagnostics[1], self.diagnostics[2]);
        let what = if rho_cyt < 0.0 {
            Some(format!(
                "the monomer pool rho_cyt = {rho_cyt:.6e} is negative (the F-actin integral \
                 exceeds rho_tot)"
            ))
        } else if integral < 0.0 {
            Some(format!("the F-actin integral {integral:.6e} is negative"))
        } else {
            None
        };
        if let Some(what) = what {
            let hint = match self.numerics.decay {
                DecayTreatment::Explicit => "; explicit decay needs tau * e well below 1",
                DecayTreatment::Implicit => "",
            };
            return Err(ModelError::Unphysical {
                step: self.steps,
                time: self.time(),
                reason: format!("{what}: the time step is too large for the kinetics{hint}"),
            });
        }
        let t3 = Instant::now();
        self.timing.reaction_s += (t1 - t0).as_secs_f64();
        self.timing.assembly_s += assembly;
        self.timing.myosin_solve_s += myosin;
        self.timing.actin_solve_s += actin;
        self.timing.diagnostics_s += (t3 - t2).as_secs_f64();
        Ok(())
    }

    fn fields(&self) -> Vec<Field<'_>> {
        vec![
            Field::point_scalar("rho_m", &self.rho_m),
            Field::point_scalar("rho_a", &self.rho_a),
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
        let mut m = serde_json::Map::new();
        m.insert("area".into(), serde_json::json!(self.area));
        m.insert("rho_tot".into(), serde_json::json!(self.params.rho_tot));
        match homogeneous_steady_states(&self.params, self.area) {
            Ok(states) => {
                m.insert(
                    "steady_states".into(),
                    serde_json::to_value(&states).unwrap_or(serde_json::Value::Null),
                );
            }
            Err(e) => {
                m.insert("steady_states_error".into(), crate::chain(&e).into());
            }
        }
        if let Ok(s) = attracting_state(&self.params, self.area, self.initial_actin_mean) {
            m.insert(
                "initial_actin_mean".into(),
                serde_json::json!(self.initial_actin_mean),
            );
            m.insert(
                "well_mixed_limit".into(),
                serde_json::to_value(s).unwrap_or(serde_json::Value::Null),
            );
        }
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
        s.vectors.insert("rho_m".into(), self.rho_m.clone());
        s.vectors.insert("rho_a".into(), self.rho_a.clone());
        s.vectors
            .insert("diagnostics".into(), self.diagnostics.to_vec());
        s.insert_stepper("stepper_m", &self.stepper_m);
        s.insert_stepper("stepper_a", &self.stepper_a);
        s
    }

    fn restore_state(&mut self, state: &ModelState) -> Result<(), ModelError> {
        state.expect_model(self.name())?;
        state.expect_fingerprint(&self.fingerprint)?;
        let n = self.mesh.num_vertices();
        // Everything is checked before anything changes: a refused state leaves the model as
        // it was. (Both steppers have the same scheme and τ, so the second cannot refuse what
        // the first accepted.)
        let rho_m = state.finite_vector("rho_m", n)?;
        let rho_a = state.finite_vector("rho_a", n)?;
        let diagnostics = state.vector("diagnostics", DIAGNOSTICS.len())?;
        state.check_stepper("stepper_m", n)?;
        state.check_stepper("stepper_a", n)?;
        state.restore_stepper("stepper_m", &mut self.stepper_m, n, self.tau)?;
        state.restore_stepper("stepper_a", &mut self.stepper_a, n, self.tau)?;
        self.rho_m.copy_from_slice(rho_m);
        self.rho_a.copy_from_slice(rho_a);
        self.diagnostics.copy_from_slice(diagnostics);
        self.steps = state.step;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_3_3_uniform_states_on_the_unit_disk() {
        let pi = std::f64::consts::PI;
        let p8 = BiochemicalParams::default();
        let states = homogeneous_steady_states(&p8, pi).unwrap_or_default();
        assert_eq!(states.len(), 1, "{states:?}");
        assert!(states[0].stable && (states[0].rho_a - 0.027034469).abs() < 1e-8);
        let p16 = BiochemicalParams {
            rho_tot: 16.0,
            ..p8
        };
        let states = homogeneous_steady_states(&p16, pi).unwrap_or_default();
        assert_eq!(states.len(), 3, "{states:?}");
        assert!(states[0].stable && !states[1].stable && states[2].stable);
        for (s, r) in states
            .iter()
            .zip([0.0918463138, 0.1173984368, 2.3499033891])
        {
            assert!((s.rho_a - r).abs() < 1e-9, "{} vs {r}", s.rho_a);
            assert!(p16.balance(s.rho_a, pi).abs() < 1e-9);
        }
    }
}
