//! `motile bench biochemical`: the thesis run (r = 5 disk, τ = 2·10⁻³, t = 6, 3000 steps) with
//! output off; time per step and its parts (reaction load, re-assembly of `S(ρ_a)`, the myosin
//! CG solve, the actin Cholesky solve, diagnostics).

use std::time::Instant;

use clap::Args;
use motile::models::Model;
use motile::models::biochemical::{BiochemicalConfig, BiochemicalModel};
use serde_json::json;

use crate::report::{CliResult, print_json};

/// Arguments of `motile bench biochemical`.
#[derive(Args, Debug)]
pub struct BiochemicalBench {
    /// Disk refinement.
    #[arg(long, default_value_t = 5)]
    refine: u32,
    /// Number of steps (3000 = t = 6 at τ = 2·10⁻³).
    #[arg(long, default_value_t = 3000, value_parser = super::at_least_one)]
    steps: usize,
    /// Override a configuration value, e.g. --set numerics.myosin_solver.precond=jacobi
    /// (repeatable; not mesh.*, time.steps, time.t_end or output.*: use --refine and --steps).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the benchmark.
pub fn run(args: BiochemicalBench) -> CliResult {
    let doc = super::model_document(args.refine, &args.sets)?;
    let cfg = motile::models::config::interpret_over(&BiochemicalConfig::default(), doc, None)?;
    let t = Instant::now();
    let mut model = BiochemicalModel::new(&cfg)?;
    let setup_s = t.elapsed().as_secs_f64();
    let m0 = model.integral(model.rho_m());
    let mut iterations = 0.0;
    let t = Instant::now();
    for _ in 0..args.steps {
        model.step()?;
        iterations += model.diagnostic("myosin_iterations").unwrap_or(0.0);
    }
    let total = t.elapsed().as_secs_f64();
    let timing = model.timing();
    let n = args.steps as f64;
    let myosin_drift = model
        .diagnostic("myosin_total")
        .map(|m| (m - m0).abs() / m0);
    let v = json!({
        "refine": args.refine,
        "cells": model.mesh().num_cells(),
        "dofs": model.num_dofs(),
        "steps": args.steps,
        "setup_s": setup_s,
        "total_s": total,
        "per_step_s": total / n,
        "reaction_s": timing.reaction_s / n,
        "assembly_s": timing.assembly_s / n,
        "myosin_solve_s": timing.myosin_solve_s / n,
        "actin_solve_s": timing.actin_solve_s / n,
        "diagnostics_s": timing.diagnostics_s / n,
        "myosin_cg_iterations_mean": iterations / n,
        "myosin_relative_drift": myosin_drift,
        "rho_a_min": model.diagnostic("rho_a_min"),
        "rho_a_max": model.diagnostic("rho_a_max"),
        "rate_a_l2": model.diagnostic("rate_a_l2"),
        "myosin_solver": format!("{:?}/{:?}", cfg.numerics.myosin_solver.method, cfg.numerics.myosin_solver.precond),
        "actin_solver": format!("{:?}", cfg.numerics.actin_solver.method),
    });
    if args.json {
        print_json(&v)
    } else {
        outln!(
            "biochemical r = {} ({} dofs), {} steps: {:.3} s, {:.4} ms per step",
            args.refine,
            model.num_dofs(),
            args.steps,
            total,
            1e3 * total / n
        )?;
        outln!(
            "  per step: reaction {:.4} ms, S assembly {:.4} ms, myosin solve {:.4} ms ({:.1} CG \
             iterations), actin solve {:.4} ms, diagnostics {:.4} ms; set-up {:.3} s",
            1e3 * timing.reaction_s / n,
            1e3 * timing.assembly_s / n,
            1e3 * timing.myosin_solve_s / n,
            iterations / n,
            1e3 * timing.actin_solve_s / n,
            1e3 * timing.diagnostics_s / n,
            setup_s
        )?;
        Ok(())
    }
}
