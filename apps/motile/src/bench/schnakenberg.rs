//! `motile bench schnakenberg`: the thesis run (r = 5 disk, τ = 2·10⁻³, t = 10, 5000 steps) with
//! output off; time per step and its parts.
//!
//! Also measured, as a reference for the solve time on this machine: `factor_stream_s`, the
//! time to read the values of both species' Cholesky factors once forward and once backward
//! (one species per core, as the model solves them) with plain vectorised sums — the memory
//! traffic any exact substitution with these factors needs, without any of its arithmetic or
//! indexing.

use std::time::Instant;

use clap::Args;
use motile::fem::{Assembler, forms};
use motile::models::Model;
use motile::models::schnakenberg::{SchnakenbergConfig, SchnakenbergModel};
use motile::solvers::DirectSolver;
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
    /// Override a configuration value, e.g. --set numerics.solver.method=cg (repeatable; not
    /// mesh.*, time.steps, time.t_end or output.*: use --refine and --steps).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the benchmark.
pub fn run(args: SchnakenbergBench) -> CliResult {
    let doc = super::model_document(args.refine, &args.sets)?;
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
    let (factor_entries, factor_stream_s) = factor_stream(model.mesh(), cfg.time.tau)?;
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
        "factor_entries": factor_entries,
        "factor_stream_s": factor_stream_s,
        "solver": format!("{:?}", cfg.numerics.solver.method),
    });
    if args.json {
        print_json(&v)
    } else {
        outln!(
            "schnakenberg r = {} ({} dofs), {} steps: {:.3} s, {:.4} ms per step",
            args.refine,
            model.num_dofs(),
            args.steps,
            total,
            1e3 * total / n
        )?;
        outln!(
            "  per step: reaction {:.4} ms, solve {:.4} ms, diagnostics {:.4} ms; set-up {:.3} s",
            1e3 * timing.reaction_s / n,
            1e3 * timing.solve_s / n,
            1e3 * timing.diagnostics_s / n,
            setup_s
        )?;
        outln!(
            "  reference: reading both factors ({factor_entries} entries each) forward and back, one per core: {:.4} ms",
            1e3 * factor_stream_s
        )?;
        Ok(())
    }
}

/// The entries of the Cholesky factor of `3M + 2τA` on `mesh` (both species' systems have this
/// pattern), and the minimum over batches of the mean time to sum two arrays of that length
/// forward and then backward, one array per core.
fn factor_stream(mesh: &motile::mesh::QuadMesh, tau: f64) -> CliResult<(usize, f64)> {
    let mut asm = Assembler::scalar(mesh)?;
    let mut sys = asm.bilinear(mesh, forms::mass())?;
    let a = asm.bilinear(mesh, forms::laplace())?;
    for (s, &k) in sys.val_mut().iter_mut().zip(a.val()) {
        *s = 3.0 * *s + 2.0 * tau * k;
    }
    let entries = DirectSolver::cholesky(&sys)?
        .factor_entries()
        .ok_or("no Cholesky factor")?;
    let (x, y) = (vec![1.0f64; entries], vec![1.0f64; entries]);
    // Four partial sums, so that the sum vectorises and streams at the memory's pace.
    let sum = |v: &[f64], rev: bool| -> f64 {
        let mut acc = [0.0; 4];
        let chunks = v.chunks_exact(4);
        let add = |acc: &mut [f64; 4], c: &[f64]| {
            for k in 0..4 {
                acc[k] += c[k];
            }
        };
        if rev {
            chunks.rev().for_each(|c| add(&mut acc, c));
        } else {
            chunks.for_each(|c| add(&mut acc, c));
        }
        acc.iter().sum()
    };
    let both = |v: &[f64]| std::hint::black_box(sum(v, false) + sum(v, true));
    // About 2·10⁷ entries per batch (100 repetitions at r = 5), so that fine meshes stay quick.
    let (batches, per_batch) = (20, (20_000_000 / entries.max(1)).clamp(1, 100));
    let mut best = f64::INFINITY;
    for _ in 0..batches {
        let t = Instant::now();
        for _ in 0..per_batch {
            rayon::join(|| both(&x), || both(&y));
        }
        best = best.min(t.elapsed().as_secs_f64() / per_batch as f64);
    }
    Ok((entries, best))
}
