//! Your own model under motile's driver: a reaction–diffusion equation with an exact solution.
//!
//! The problem: `u_t = Δu − c u` on the unit disk with zero flux, `c = 2`, from
//! `u⁰ = 1 + ½ J₀(k r)` where `k = j'₀,₁ ≈ 3.8317` is the first positive zero of `J₀'`, so that
//! `J₀(k r)` is a Neumann eigenfunction of `−Δ` with eigenvalue `k²`. The exact solution is
//! `u = e^{−ct} + ½ e^{−(k² + c)t} J₀(k r)`.
//!
//! What it shows: the ~100 lines a model needs. A struct holding the mesh, the fields and an
//! [`ImexStepper`] (2-SBDF, Cholesky factored once); a [`FieldLoad`] that assembles the
//! reaction term `∫ −c u_h φ_i` by quadrature from the finite-element field every step (as the
//! thesis models do); the [`Model`] trait (step, fields, diagnostics, checkpoint state); and the
//! [`driver`] running it with `.vtu`/`.pvd` output, `diagnostics.csv` and checkpoints. The run
//! is then resumed from a mid-run checkpoint, as `motile run --resume` does.
//!
//! The run ends with checks, failing the example if one does not hold:
//! - the mean of `u` relative to its initial value follows `e^{−ct}` to 1e-6 (measured
//!   1.2e-7): the stiffness rows sum to zero, so only the reaction changes the mean (the
//!   interpolated mode's own mean is O(h²), not zero, hence the ratio);
//! - the nodal error against the exact solution at t = 0.5 is below 2e-4 (measured 9.0e-5
//!   on the r = 4 mesh with τ = 10⁻³);
//! - the resumed run ends with the same field, bit for bit;
//! - the checkpoint is refused by a model with another `c` (its fingerprint records `τ` and
//!   `c` and the mesh).
//!
//! Usage: `cargo run --release --example custom_model [-- OUT_DIR]` (default `custom_model_out`).

use std::collections::BTreeMap;
use std::path::PathBuf;

use motile::fem::{Assembler, FieldLoad, QuadratureRule, forms};
use motile::mesh::io::Field;
use motile::mesh::{Point2, QuadMesh, disk};
use motile::models::driver::{self, RunOptions};
use motile::models::turing::spectrum::{bessel_j, bessel_jp_zero};
use motile::models::{Fingerprint, Model, ModelError, ModelState};
use motile::solvers::{ImexScheme, ImexStepper, SolverConfig};

/// `u_t = Δu − c u` with the reaction load assembled from the field.
struct LinearDecay {
    mesh: QuadMesh,
    tau: f64,
    c: f64,
    steps: usize,
    u: Vec<f64>,
    load: Vec<f64>,
    quadrature: FieldLoad,
    stepper: ImexStepper,
    area: f64,
    /// The diagnostic: the mean `∫u_h / |Ω|` (after the last step; of the initial data before
    /// the first).
    mean: f64,
    /// The mesh and parameters, saved with the state and checked when one is restored.
    fingerprint: Fingerprint,
}

impl LinearDecay {
    fn new(
        refine: u32,
        tau: f64,
        c: f64,
        u0: impl Fn(Point2<f64>) -> f64,
    ) -> Result<Self, ModelError> {
        let setup = |source| ModelError::Fem {
            step: 0,
            time: 0.0,
            source,
        };
        let mesh = disk(Point2::origin(), 1.0, refine)?;
        let mut asm = Assembler::scalar(&mesh).map_err(setup)?;
        let m = asm.bilinear(&mesh, forms::mass()).map_err(setup)?;
        let k = asm.bilinear(&mesh, forms::laplace()).map_err(setup)?;
        let u: Vec<f64> = mesh.vertices().iter().map(|&p| u0(p)).collect();
        let stepper = ImexStepper::new(
            ImexScheme::Sbdf2,
            tau,
            &SolverConfig::cholesky(),
            &m,
            &k,
            &u,
        )
        .map_err(|source| ModelError::Solver {
            step: 0,
            time: 0.0,
            source,
        })?;
        let rule = QuadratureRule::gauss(2).map_err(setup)?;
        let quadrature = FieldLoad::new(&mesh, &rule).map_err(setup)?;
        let area = m.val().iter().sum();
        let mean = stepper.mass_products().0.iter().sum::<f64>() / area;
        let n = u.len();
        // Everything the steps depend on but the mesh and the state (the initial data are
        // replaced by a restored state, so they are not part of it).
        let fingerprint = Fingerprint::new(&mesh, &BTreeMap::from([("tau", tau), ("c", c)]))?;
        Ok(Self {
            mesh,
            tau,
            c,
            steps: 0,
            u,
            load: vec![0.0; n],
            quadrature,
            stepper,
            area,
            mean,
            fingerprint,
        })
    }
}

impl Model for LinearDecay {
    fn name(&self) -> &'static str {
        "decay"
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
        self.u.len()
    }
    fn step(&mut self) -> Result<(), ModelError> {
        let (step, time) = (self.steps + 1, (self.steps + 1) as f64 * self.tau);
        let c = self.c;
        // F = ∫ −c u_h φ_i, by 2×2 Gauss quadrature of the finite-element field.
        self.quadrature
            .assemble_into(&self.mesh, [&self.u], [&mut self.load], |[u]| [-c * u])
            .map_err(|source| ModelError::Fem { step, time, source })?;
        self.stepper
            .step_fixed(&mut self.u, &self.load)
            .map_err(|source| ModelError::Solver { step, time, source })?;
        self.steps += 1;
        // The stepper keeps M U^{n+1}: its sum is ∫u_h.
        self.mean = self.stepper.mass_products().0.iter().sum::<f64>() / self.area;
        Ok(())
    }
    fn fields(&self) -> Vec<Field<'_>> {
        vec![Field::point_scalar("u", &self.u)]
    }
    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        vec![("mean_u", self.mean)]
    }
    fn fingerprint(&self) -> Option<&Fingerprint> {
        Some(&self.fingerprint)
    }
    fn save_state(&self) -> ModelState {
        let mut state = ModelState {
            model: self.name().into(),
            step: self.steps,
            fingerprint: Some(self.fingerprint.clone()),
            vectors: [
                ("u".to_string(), self.u.clone()),
                ("mean".to_string(), vec![self.mean]),
            ]
            .into_iter()
            .collect(),
        };
        state.insert_stepper("stepper", &self.stepper);
        state
    }
    fn restore_state(&mut self, state: &ModelState) -> Result<(), ModelError> {
        // A state of another model, mesh or parameters is refused before anything changes.
        state.expect_model(self.name())?;
        state.expect_fingerprint(&self.fingerprint)?;
        let n = self.u.len();
        let u = state.finite_vector("u", n)?;
        let mean = state.vector("mean", 1)?[0];
        state.check_stepper("stepper", n)?;
        state.restore_stepper("stepper", &mut self.stepper, n, self.tau)?;
        self.u.copy_from_slice(u);
        self.mean = mean;
        self.steps = state.step;
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("custom_model_out"), PathBuf::from);
    let (refine, tau, c, t_end) = (4, 1e-3, 2.0, 0.5);
    let k = bessel_jp_zero(0, 1)?;
    let u0 = |p: Point2<f64>| 1.0 + 0.5 * bessel_j(0, k * p.coords.norm());
    let exact = |p: Point2<f64>, t: f64| {
        (-c * t).exp() + 0.5 * (-(k * k + c) * t).exp() * bessel_j(0, k * p.coords.norm())
    };

    let options = RunOptions {
        t_end,
        output_every: 100,
        checkpoint_every: 200,
        out_dir: Some(out.join("whole")),
        ..RunOptions::default()
    };
    std::fs::create_dir_all(out.join("whole"))?;
    let mut model = LinearDecay::new(refine, tau, c, u0)?;
    // The interpolated mode has a small non-zero mean (O(h²)); the mean then decays exactly
    // like e^{−ct} in the semi-discrete problem (the stiffness rows sum to zero), up to the
    // 2-SBDF error O(τ²).
    let mean0 = model.mean;
    let report = driver::run(&mut model, &options, &mut |_| {})?;
    let mean = report.last("mean_u").ok_or("no mean_u")?;
    let err = model
        .mesh()
        .vertices()
        .iter()
        .zip(&model.u)
        .map(|(&p, &u)| (u - exact(p, t_end)).abs())
        .fold(0.0, f64::max);
    println!(
        "u_t = Δu − {c}u on the r = {refine} disk, τ = {tau}, {} steps: mean u / mean u⁰ = {:.10} (exact e^(-ct) = {:.10}), max nodal error {err:.3e}",
        report.steps,
        mean / mean0,
        (-c * t_end).exp()
    );

    // Interrupted at t = 0.2 (checkpoint at step 200), then resumed by a fresh model.
    let part = out.join("resumed");
    std::fs::create_dir_all(&part)?;
    let first = RunOptions {
        t_end: 0.2,
        out_dir: Some(part.clone()),
        ..options.clone()
    };
    driver::run(
        &mut LinearDecay::new(refine, tau, c, u0)?,
        &first,
        &mut |_| {},
    )?;
    // The checkpoint belongs to c = 2: a model with another c refuses it, naming c.
    let refused = LinearDecay::new(refine, tau, 2.5, u0)?
        .restore_state(&driver::read_checkpoint(&part)?)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    let mut resumed = LinearDecay::new(refine, tau, c, u0)?;
    let rest = RunOptions {
        out_dir: Some(part.clone()),
        ..options.clone()
    };
    driver::resume(&mut resumed, &rest, &mut |_| {})?;
    println!(
        "written: {} and {} (ParaView: decay.pvd)",
        out.join("whole").display(),
        part.display()
    );

    let mean_err = (mean / mean0 - (-c * t_end).exp()).abs();
    if mean_err > 1e-6 {
        return Err(format!("mean u / mean u0 off e^(-ct) by {mean_err:e}").into());
    }
    if err > 2e-4 {
        return Err(format!("nodal error {err:e} above 2e-4").into());
    }
    if resumed.u != model.u {
        return Err("the resumed run ends with another field".into());
    }
    if !refused.contains("c = 2.0 there, 2.5 in this model") {
        return Err(
            format!("the checkpoint was not refused by a model with c = 2.5: {refused:?}").into(),
        );
    }
    println!(
        "checks passed: mean to {mean_err:.1e}, nodal error {err:.1e}, resumed run bit-identical, checkpoint refused with c = 2.5"
    );
    Ok(())
}
