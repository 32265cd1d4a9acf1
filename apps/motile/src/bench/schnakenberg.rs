//! `motile bench schnakenberg`: the thesis run (r = 5 disk, τ = 2·10⁻³, t = 10, 5000 steps) with
//! output off; time per step and its parts.
//!
//! Also measured, as a reference for the solve time on this machine: `factor_stream_s`, the
//! time to read the values of both species' Cholesky factors once forward and once backward
//! (one species per core, as the model solves them) with plain vectorised sums — the memory
//! traffic any exact substitution with these factors needs, without any of its arithmetic or
//! indexing — and `cholesky_solves_s`, the time of the two species' Cholesky solves alone
//! (the 2-SBDF systems factored once, one species per core, nothing else of a step): the least
//! any step with the default solver costs. Each is the minimum over batches of a batch's mean.
//!
//! With `--repeats N` the thesis run is made N times, each from a new model, and the fastest
//! is reported with the median over the runs; the runs must end in the same fields.

use std::time::Instant;

use clap::Args;
use motile::fem::{Assembler, forms};
use motile::models::Model;
use motile::models::schnakenberg::{SchnakenbergConfig, SchnakenbergModel};
use motile::solvers::{DirectSolver, LinearSolver, SparseMatrix};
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
    /// Runs of the benchmark, each from a new model: the fastest run's figures are reported,
    /// with the median time per step (every run must end in the same fields, bit for bit).
    #[arg(long, default_value_t = 1, value_parser = super::at_least_one)]
    repeats: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the benchmark.
pub fn run(args: SchnakenbergBench) -> CliResult {
    let doc = super::model_document(args.refine, &args.sets)?;
    let cfg = motile::models::config::interpret_over(&SchnakenbergConfig::default(), doc, None)?;
    // The runs: (wall time of the steps, set-up time, model), the fastest kept.
    let mut totals = Vec::with_capacity(args.repeats);
    let mut fastest: Option<(f64, f64, SchnakenbergModel)> = None;
    for _ in 0..args.repeats {
        let t = Instant::now();
        let mut model = SchnakenbergModel::new(&cfg)?;
        let setup_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        for _ in 0..args.steps {
            model.step()?;
        }
        let total = t.elapsed().as_secs_f64();
        totals.push(total);
        if let Some((_, _, kept)) = &fastest {
            same_result(kept, &model)?;
        }
        if fastest.as_ref().is_none_or(|(best, _, _)| total < *best) {
            fastest = Some((total, setup_s, model));
        }
    }
    let (total, setup_s, model) = fastest.ok_or("no run")?;
    let (_, median) = super::min_median(totals);
    let timing = model.timing();
    let [au, av] = systems(model.mesh(), cfg.time.tau, cfg.params.d)?;
    let (factor_entries, factor_stream_s) = factor_stream(&au)?;
    let cholesky_solves_s = cholesky_solves(&au, &av, factor_entries)?;
    let n = args.steps as f64;
    let v = json!({
        "refine": args.refine,
        "cells": model.mesh().num_cells(),
        "dofs": model.num_dofs(),
        "steps": args.steps,
        "setup_s": setup_s,
        "total_s": total,
        "per_step_s": total / n,
        "per_step_median_s": median / n,
        "repeats": args.repeats,
        "threads": super::threads(),
        "reaction_s": timing.reaction_s / n,
        "solve_s": timing.solve_s / n,
        "diagnostics_s": timing.diagnostics_s / n,
        "rate_u_l2": model.diagnostic("rate_u_l2"),
        "factor_entries": factor_entries,
        "factor_stream_s": factor_stream_s,
        "cholesky_solves_s": cholesky_solves_s,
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
        if args.repeats > 1 {
            outln!(
                "  fastest of {} runs; median {:.4} ms per step",
                args.repeats,
                1e3 * median / n
            )?;
        }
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
        outln!(
            "  reference: the two species' Cholesky solves alone, one per core: {:.4} ms",
            1e3 * cholesky_solves_s
        )?;
        Ok(())
    }
}

/// Refuses runs of one benchmark that end in different states: every run computes the same
/// numbers (the fields, compared bit for bit).
fn same_result(a: &SchnakenbergModel, b: &SchnakenbergModel) -> CliResult {
    let same = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
    if same(a.u(), b.u()) && same(a.v(), b.v()) {
        Ok(())
    } else {
        Err("the benchmark's runs ended in different states (u or v differ)".into())
    }
}

/// The 2-SBDF systems `3M + 2τA` (u) and `3M + 2τdA` (v) on `mesh`, as the model forms them
/// after its first step (with the default quadrature; the pattern and the work per solve do not
/// depend on the rule).
fn systems(mesh: &motile::mesh::QuadMesh, tau: f64, d: f64) -> CliResult<[SparseMatrix; 2]> {
    let mut asm = Assembler::scalar(mesh)?;
    let m = asm.bilinear(mesh, forms::mass())?;
    let a = asm.bilinear(mesh, forms::laplace())?;
    Ok([1.0, d].map(|diffusion| {
        let mut sys = m.clone();
        for (s, &k) in sys.val_mut().iter_mut().zip(a.val()) {
            *s = 3.0 * *s + 2.0 * tau * diffusion * k;
        }
        sys
    }))
}

/// The entries of the Cholesky factor of `sys` (both species' systems have its pattern), and
/// the minimum over batches of the mean time to sum two arrays of that length forward and then
/// backward, one array per core.
fn factor_stream(sys: &SparseMatrix) -> CliResult<(usize, f64)> {
    let entries = DirectSolver::cholesky(sys)?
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

/// The minimum over batches of the mean time of solving `au x = b_u` and `av y = b_v` with
/// their Cholesky factors (residual check off, as in the model), one system per core. Fails
/// unless both solutions are the one the right-hand sides were made from, to 10⁻¹⁰ of its
/// largest entry: the timed work solves the systems.
fn cholesky_solves(au: &SparseMatrix, av: &SparseMatrix, entries: usize) -> CliResult<f64> {
    let n = au.nrows();
    // A smooth non-constant solution: every unknown takes part.
    let want: Vec<f64> = (0..n).map(|i| 1.0 + (0.37 * i as f64).sin()).collect();
    let (bu, bv) = (au.mul_vec(&want)?, av.mul_vec(&want)?);
    let mut su = DirectSolver::cholesky(au)?.with_residual_check(false);
    let mut sv = DirectSolver::cholesky(av)?.with_residual_check(false);
    let (mut xu, mut xv) = (vec![0.0; n], vec![0.0; n]);
    let (batches, per_batch) = (20, (20_000_000 / entries.max(1)).clamp(1, 100));
    let mut best = f64::INFINITY;
    for _ in 0..batches {
        let t = Instant::now();
        for _ in 0..per_batch {
            let (ru, rv) = rayon::join(|| su.solve(&bu, &mut xu), || sv.solve(&bv, &mut xv));
            ru?;
            rv?;
        }
        best = best.min(t.elapsed().as_secs_f64() / per_batch as f64);
    }
    check_solution("u", &xu, &want)?;
    check_solution("v", &xv, &want)?;
    Ok(best)
}

/// The sanity check of [`cholesky_solves`]: `x` equals `want` to 10⁻¹⁰ of `want`'s largest
/// entry (a NaN fails).
fn check_solution(name: &str, x: &[f64], want: &[f64]) -> CliResult {
    let scale = want.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    // A comparison with NaN is false: a NaN entry fails.
    if x.iter()
        .zip(want)
        .all(|(a, b)| (a - b).abs() <= 1e-10 * scale)
    {
        return Ok(());
    }
    let err = x
        .iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, |m: f64, e| {
            if m.is_nan() || e.is_nan() {
                f64::NAN
            } else {
                m.max(e)
            }
        });
    Err(format!(
        "sanity check failed: the {name} system's Cholesky solve is off by {err:e} (max norm; \
         the solution's max norm is {scale:e})"
    )
    .into())
}

#[cfg(test)]
mod tests {
    use super::{check_solution, same_result, systems};
    use motile::mesh::rectangle;
    use motile::models::Model;
    use motile::models::config::MeshConfig;
    use motile::models::schnakenberg::{
        SchnakenbergConfig, SchnakenbergInitial, SchnakenbergModel,
    };

    /// Runs agree when their fields agree bit for bit: two models from one seed after the same
    /// steps pass, one from another seed, or one step behind, is refused.
    #[test]
    fn runs_must_end_in_the_same_state() {
        let model = |seed: u64, steps: usize| {
            let mut cfg = SchnakenbergConfig {
                mesh: MeshConfig::Disk {
                    refine: 1,
                    radius: 1.0,
                    center: [0.0, 0.0],
                },
                ..SchnakenbergConfig::default()
            };
            cfg.initial = SchnakenbergInitial::Random {
                seed,
                amplitude: 0.01,
            };
            let mut m = SchnakenbergModel::new(&cfg).unwrap();
            for _ in 0..steps {
                m.step().unwrap();
            }
            m
        };
        let a = model(1, 3);
        assert!(same_result(&a, &model(1, 3)).is_ok());
        for other in [model(2, 3), model(1, 2)] {
            let err = same_result(&a, &other).unwrap_err().to_string();
            assert_eq!(
                err,
                "the benchmark's runs ended in different states (u or v differ)"
            );
        }
    }

    /// The systems are `3M + 2τDA` with D = 1 for u and d for v: on the unit square,
    /// `𝟙ᵀS𝟙 = 3|Ω|` (A𝟙 = 0) and, for the coordinate x (a Q1 function), `xᵀSx = 3∫x² + 2τD∫|∇x|²
    /// = 1 + 2τD`.
    #[test]
    fn systems_are_the_sbdf2_matrices() {
        let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 4, 4).unwrap();
        let (tau, d) = (0.01, 10.0);
        let [su, sv] = systems(&mesh, tau, d).unwrap();
        let ones = vec![1.0; mesh.num_vertices()];
        let x: Vec<f64> = mesh.vertices().iter().map(|p| p.x).collect();
        let form = |s: &motile::solvers::SparseMatrix, v: &[f64]| -> f64 {
            s.mul_vec(v)
                .unwrap()
                .iter()
                .zip(v)
                .map(|(a, b)| a * b)
                .sum()
        };
        for (s, diffusion) in [(&su, 1.0), (&sv, d)] {
            assert!((form(s, &ones) - 3.0).abs() < 1e-13, "{}", form(s, &ones));
            let want = 1.0 + 2.0 * tau * diffusion;
            assert!(
                (form(s, &x) - want).abs() < 1e-13,
                "{} vs {want}",
                form(s, &x)
            );
        }
    }

    /// Solutions within 10⁻¹⁰ of the largest entry pass; farther ones, and NaN anywhere, are
    /// refused, naming the system.
    #[test]
    fn sanity_check_refuses_wrong_solutions() {
        let want = [1.0, -2.0, 0.5];
        assert!(check_solution("u", &want, &want).is_ok());
        let off = |d: f64| [1.0, -2.0, 0.5 + d];
        assert!(check_solution("u", &off(0.5e-10 * 2.0), &want).is_ok());
        let err = check_solution("v", &off(2e-10 * 2.0), &want)
            .unwrap_err()
            .to_string();
        // 0.5 + 4·10⁻¹⁰ − 0.5 in floating point: 4.0000003…·10⁻¹⁰.
        assert!(
            err.starts_with("sanity check failed: the v system's Cholesky solve is off by 4.0000")
                && err.contains("e-10 (max norm;"),
            "{err}"
        );
        assert!(err.ends_with("the solution's max norm is 2e0)"), "{err}");
        // The NaN is reported wherever it is (`f64::max` alone would drop it).
        for x in [[f64::NAN, -2.0, 0.5], [1.0, -2.0, f64::NAN]] {
            let err = check_solution("u", &x, &want).unwrap_err().to_string();
            assert!(err.contains("off by NaN"), "{err}");
        }
        assert!(check_solution("u", &[1.0, f64::INFINITY, 0.5], &want).is_err());
    }
}
