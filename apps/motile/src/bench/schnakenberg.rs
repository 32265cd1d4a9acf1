//! `motile bench schnakenberg`: the thesis run (r = 5 disk, τ = 2·10⁻³, t = 10, 5000 steps) with
//! output off; time per step and its parts.

use std::time::Instant;

use clap::Args;
use motile::models::Model;
use motile::models::config::apply_override;
use motile::models::schnakenberg::{SchnakenbergConfig, SchnakenbergModel};
use serde_json::json;

use crate::report::{CliResult, print_json};

/// Arguments of `motile bench schnakenberg`.
#[derive(Args, Debug)]
pub struct SchnakenbergBench {
    /// Disk refinement.
    #[arg(long, default_value_t = 5)]
    refine: u32,
    /// Number of steps (5000 = t = 10 at τ = 2·10⁻³).
    #[arg(long, default_value_t = 5000, value_parser = super::at_least_one)]
    steps: usize,
    /// Override a configuration value, e.g. --set numerics.solver.method=cg (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the benchmark.
pub fn run(args: SchnakenbergBench) -> CliResult {
    let mut doc = toml::Table::new();
    apply_override(&mut doc, &format!("mesh.refine={}", args.refine))?;
    for s in &args.sets {
        apply_override(&mut doc, s)?;
    }
    let cfg = motile::models::config::interpret_over(&SchnakenbergConfig::default(), doc, None)?;
    let t = Instant::now();
    let mut model = SchnakenbergModel::new(&cfg)?;
    let setup_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    for _ in 0..args.steps {
        model.step()?;
    }
    let total = t.elapsed().as_secs_f64();
    let timing = model.timing();
    let n = args.steps as f64;
    let v = json!({
        "refine": args.refine,
        "cells": model.mesh().num_cells(),
        "dofs": model.num_dofs(),
        "steps": args.steps,
        "setup_s": setup_s,
        "total_s": total,
        "per_step_s": total / n,
        "reaction_s": timing.reaction_s / n,
        "solve_s": timing.solve_s / n,
        "diagnostics_s": timing.diagnostics_s / n,
        "rate_u_l2": model.diagnostic("rate_u_l2"),
        "solver": format!("{:?}", cfg.numerics.solver.method),
    });
    if args.json {
        print_json(&v)
    } else {
        println!(
            "schnakenberg r = {} ({} dofs), {} steps: {:.3} s, {:.4} ms per step",
            args.refine,
            model.num_dofs(),
            args.steps,
            total,
            1e3 * total / n
        );
        println!(
            "  per step: reaction {:.4} ms, solve {:.4} ms, diagnostics {:.4} ms; set-up {:.3} s",
            1e3 * timing.reaction_s / n,
            1e3 * timing.solve_s / n,
            1e3 * timing.diagnostics_s / n,
            setup_s
        );
        Ok(())
    }
}
