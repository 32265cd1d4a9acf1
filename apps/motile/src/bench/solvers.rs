//! `motile bench solvers`: the linear systems of the time-stepping models on the unit disk.
//!
//! On the disk of refinement R (Q1, 2×2 Gauss, matrices from `motile::fem`) with τ = 2·10⁻³:
//! - the symmetric 2-SBDF system `3M + 2τA` (A the Laplacian stiffness matrix) by CG+Jacobi
//!   (the thesis' choice), CG+SSOR(1.5), CG+IC(0) and sparse Cholesky, and CG+Jacobi, CG+IC(0)
//!   once more through faer's CG loop (`/faer`) to compare it with motile's;
//! - the non-symmetric `M + τ(A + C)`, `C = ∫(w·∇φ_j)φ_i` the advection matrix of the rotation
//!   `w = s·(−y, x)` (speed s, default 100), by GMRES(30)+ILU(0), BiCGSTAB+ILU(0) and sparse LU.
//!
//! For each: set-up (`build_solver`: pattern analysis and the first factorisation or
//! preconditioner), numeric update (new values on the same pattern: refactorisation or
//! preconditioner refresh), and the solve time from a zero initial guess ("cold") and from the
//! solution of a neighbouring right-hand side ("warm", as in a time step). The right-hand sides
//! are `b = 3M u` with `u = 1 + sin 3x cos 2y` and, for the warm start, `u + τ cos(x + y)`.
//! Krylov tolerance: relative 1e-10. Times are the minimum over the repeats (median also given).
//!
//! A solver that fails on its system — GMRES(30)+ILU(0) stalls from a few thousand `--speed`
//! on coarse disks, and at absurd speeds (1e300) the advection swamps `M + τA`, so ILU(0) meets
//! a zero pivot and LU a numerically singular matrix — is a result, not an error of the
//! benchmark: its row says `failed (STAGE): ERROR` (JSON: `"status": "failed"`, `"stage"`
//! `setup`, `update`, `solve` or `warm_solve`, `"error"`), the other rows are timed as usual
//! (`"status": "ok"`), and the command succeeds. Only options whose systems overflow are refused.

use std::time::Instant;

use clap::Args;
use motile::fem::{Assembler, forms};
use motile::mesh::{self, Point2, Vector2};
use motile::solvers::{
    KrylovParams, KrylovSolver, LinearSolver, Preconditioner, SolverConfig, SolverError,
    SparseMatrix, build_solver,
};
use serde_json::{Value, json};

use crate::report::{CliResult, Num, chain, print_json};

/// Arguments of `motile bench solvers`.
#[derive(Args, Debug)]
pub struct SolversBench {
    /// Refinement of the unit disk (5: 5120 cells, 7: 81 920, 9: 1 310 720).
    #[arg(long, default_value_t = 5)]
    refine: u32,
    /// Time step τ > 0 in `3M + 2τA` and `M + τ(A + C)`.
    #[arg(long, default_value_t = 2e-3, value_parser = super::positive_finite, allow_hyphen_values = true)]
    tau: f64,
    /// Speed s of the rotation `w = s(−y, x)` in the advection matrix (finite; negative turns
    /// the other way). A solver that fails at a high speed is shown as failed in its row.
    #[arg(long, default_value_t = 100.0, value_parser = super::finite, allow_hyphen_values = true)]
    speed: f64,
    /// Repetitions of each timed operation; the minimum and median are reported.
    #[arg(long, default_value_t = 5, value_parser = super::at_least_one)]
    repeats: usize,
    /// Run only the solver of this name, or else the solvers whose name contains this text
    /// (repeatable), e.g. `--only lu` (LU alone), `--only ilu` (both ILU(0) solvers); a text
    /// that matches no solver is an error listing them.
    #[arg(long)]
    only: Vec<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

fn print_row(r: &Value) -> CliResult {
    if r["status"] == "failed" {
        return outln!(
            "{:<18} {:<11} failed ({}): {}",
            r["solver"].as_str().unwrap_or(""),
            r["system"].as_str().unwrap_or(""),
            r["stage"].as_str().unwrap_or("").replace('_', " "),
            r["error"].as_str().unwrap_or("")
        );
    }
    outln!(
        "{:<18} {:<11} {:>10.4e} {:>10.4e} {:>10.4e} {:>6} {:>10.4e} {:>6} {:>9.2e}",
        r["solver"].as_str().unwrap_or(""),
        r["system"].as_str().unwrap_or(""),
        r["setup_s"].as_f64().unwrap_or(f64::NAN),
        r["update_s"].as_f64().unwrap_or(f64::NAN),
        r["solve_s"].as_f64().unwrap_or(f64::NAN),
        r["iterations"].as_u64().unwrap_or(0),
        r["warm_solve_s"].as_f64().unwrap_or(f64::NAN),
        r["warm_iterations"].as_u64().unwrap_or(0),
        r["rel_residual"].as_f64().unwrap_or(f64::NAN),
    )
}

/// `Σ cᵢ Aᵢ` on the shared pattern of the `Aᵢ`.
fn combine(terms: &[(f64, &SparseMatrix)]) -> SparseMatrix {
    let mut out = terms[0].1.clone();
    for (k, v) in out.val_mut().iter_mut().enumerate() {
        *v = terms.iter().map(|(c, a)| c * a.val()[k]).sum();
    }
    out
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let v = f();
    (v, t.elapsed().as_secs_f64())
}

#[derive(Clone, Copy)]
struct Case {
    name: &'static str,
    system: &'static str,
    config: SolverConfig,
    /// CG through faer's loop instead of motile's own (the default).
    faer: bool,
}

/// Whether `--only only` selects the solver `name`: a solver's full name selects that solver
/// alone (`lu`, not also the ILU(0) solvers), any other text the solvers whose name contains
/// it.
fn selects(only: &str, name: &str, cases: &[Case]) -> bool {
    if cases.iter().any(|c| c.name == only) {
        name == only
    } else {
        name.contains(only)
    }
}

/// A solver that failed on its system: at which stage (`setup`, `update`, `solve`,
/// `warm_solve`) and why.
struct Failure {
    stage: &'static str,
    error: SolverError,
}

/// Times one solver on `a` with right-hand sides `b0` (cold) and `b1` (warm from `x(b0)`).
///
/// # Errors
/// The solver's error (a zero pivot, no convergence, …) and the stage where it arose.
fn bench_case(
    case: &Case,
    a: &SparseMatrix,
    b0: &[f64],
    b1: &[f64],
    repeats: usize,
) -> Result<Value, Failure> {
    let at = |stage| move |error| Failure { stage, error };
    let n = a.nrows();
    let (solver, setup_s) = timed(
        || -> motile::solvers::Result<Box<dyn LinearSolver + Send>> {
            if case.faer {
                let mut s = KrylovSolver::new(&case.config, a)?;
                s.set_faer_cg(true);
                Ok(Box::new(s))
            } else {
                build_solver(&case.config, a)
            }
        },
    );
    let mut solver = solver.map_err(at("setup"))?;
    // Values that differ in the last bits force a real numeric update.
    let mut a2 = a.clone();
    for v in a2.val_mut() {
        *v *= 1.0 + 1e-12;
    }
    let mut updates = Vec::with_capacity(repeats);
    for r in 0..repeats {
        let m = if r % 2 == 0 { &a2 } else { a };
        let (res, t) = timed(|| solver.update(m));
        res.map_err(at("update"))?;
        updates.push(t);
    }
    solver.update(a).map_err(at("update"))?;
    let mut cold = Vec::with_capacity(repeats);
    let mut x0 = vec![0.0; n];
    let mut info = Default::default();
    for _ in 0..repeats {
        x0.fill(0.0);
        let (res, t) = timed(|| solver.solve(b0, &mut x0));
        info = res.map_err(at("solve"))?;
        cold.push(t);
    }
    let mut warm = Vec::with_capacity(repeats);
    let mut x1 = x0.clone();
    let mut warm_info = Default::default();
    for _ in 0..repeats {
        x1.copy_from_slice(&x0);
        let (res, t) = timed(|| solver.solve(b1, &mut x1));
        warm_info = res.map_err(at("warm_solve"))?;
        warm.push(t);
    }
    let (up_min, up_med) = super::min_median(updates);
    let (cold_min, cold_med) = super::min_median(cold);
    let (warm_min, warm_med) = super::min_median(warm);
    let info: motile::solvers::SolveInfo = info;
    let warm_info: motile::solvers::SolveInfo = warm_info;
    Ok(json!({
        "solver": case.name,
        "system": case.system,
        "status": "ok",
        "setup_s": setup_s,
        "update_s": up_min,
        "update_median_s": up_med,
        "solve_s": cold_min,
        "solve_median_s": cold_med,
        "iterations": info.iterations,
        "rel_residual": info.rel_residual,
        "warm_solve_s": warm_min,
        "warm_solve_median_s": warm_med,
        "warm_iterations": warm_info.iterations,
        "warm_rel_residual": warm_info.rel_residual,
    }))
}

/// Runs the solver benchmark.
pub fn run(args: SolversBench) -> CliResult {
    let repeats = args.repeats;
    let tau = args.tau;
    let params = KrylovParams {
        rel_tol: 1e-10,
        abs_tol: 0.0,
        max_iters: 20_000,
    };
    let s = "3M+2tauA";
    let ns = "M+tau(A+C)";
    let case = |name, system, config| Case {
        name,
        system,
        config,
        faer: false,
    };
    let faer = |name, config| Case {
        name,
        system: s,
        config,
        faer: true,
    };
    let cases = [
        case("cg+jacobi", s, SolverConfig::cg(Preconditioner::Jacobi)),
        faer("cg+jacobi/faer", SolverConfig::cg(Preconditioner::Jacobi)),
        case(
            "cg+ssor(1.5)",
            s,
            SolverConfig::cg(Preconditioner::Ssor { omega: 1.5 }),
        ),
        case("cg+ic(0)", s, SolverConfig::cg(Preconditioner::Ic0)),
        faer("cg+ic(0)/faer", SolverConfig::cg(Preconditioner::Ic0)),
        case("cholesky", s, SolverConfig::cholesky()),
        case(
            "gmres(30)+ilu(0)",
            ns,
            SolverConfig::gmres(30, Preconditioner::Ilu0),
        ),
        case(
            "bicgstab+ilu(0)",
            ns,
            SolverConfig::bicgstab(Preconditioner::Ilu0),
        ),
        case("lu", ns, SolverConfig::lu()),
    ];
    // Every --only must select a solver: a benchmark of nothing is a user error.
    for o in &args.only {
        if !cases.iter().any(|c| selects(o, c.name, &cases)) {
            let names: Vec<&str> = cases.iter().map(|c| c.name).collect();
            return Err(format!(
                "--only {o} matches no solver (solvers: {})",
                names.join(", ")
            )
            .into());
        }
    }
    let (disk, mesh_s) = timed(|| mesh::disk(Point2::origin(), 1.0, args.refine));
    let disk = disk?;
    let (mac, assembly_s) = timed(|| -> CliResult<_> {
        let mut asm = Assembler::scalar(&disk)?;
        let m = asm.bilinear(&disk, forms::mass())?;
        let a = asm.bilinear(&disk, forms::laplace())?;
        let w: Vec<Vector2<f64>> = disk
            .vertices()
            .iter()
            .map(|p| args.speed * Vector2::new(-p.y, p.x))
            .collect();
        let c = asm.bilinear(&disk, forms::advection(&disk, &w)?)?;
        Ok((m, a, c))
    });
    let (m, a, c) = mac?;
    let n = m.nrows();
    let sym = combine(&[(3.0, &m), (2.0 * tau, &a)]);
    let nonsym = combine(&[(1.0, &m), (tau, &a), (tau, &c)]);
    // Each option finite, the systems can still overflow (τ = 1e300 and s = 1e300).
    for (name, matrix) in [(s, &sym), (ns, &nonsym)] {
        if !matrix.val().iter().all(|v| v.is_finite()) {
            return Err(format!(
                "the system {name} is not finite with --tau {} and --speed {}: use smaller values",
                Num(tau),
                Num(args.speed)
            )
            .into());
        }
    }
    let u0: Vec<f64> = disk
        .vertices()
        .iter()
        .map(|p| 1.0 + (3.0 * p.x).sin() * (2.0 * p.y).cos())
        .collect();
    let u1: Vec<f64> = disk
        .vertices()
        .iter()
        .zip(&u0)
        .map(|(p, u)| u + tau * (p.x + p.y).cos())
        .collect();
    let m3 = combine(&[(3.0, &m)]);
    let (b0, b1) = (m3.mul_vec(&u0)?, m3.mul_vec(&u1)?);

    if !args.json {
        outln!(
            "disk r = {} ({} cells, {n} dofs, {} nonzeros), tau = {}, speed = {}, rel_tol = {:e}",
            args.refine,
            disk.num_cells(),
            m.val().len(),
            Num(tau),
            Num(args.speed),
            params.rel_tol
        )?;
        outln!(
            "{:<18} {:<11} {:>10} {:>10} {:>10} {:>6} {:>10} {:>6} {:>9}",
            "solver",
            "system",
            "setup s",
            "update s",
            "solve s",
            "iters",
            "warm s",
            "iters",
            "residual"
        )?;
    }
    let mut results = Vec::new();
    for case in &cases {
        if !args.only.is_empty() && !args.only.iter().any(|o| selects(o, case.name, &cases)) {
            continue;
        }
        let matrix = if case.system == s { &sym } else { &nonsym };
        let config = if case.config.method.is_direct() {
            case.config
        } else {
            case.config.with_params(params)
        };
        let case = Case { config, ..*case };
        let (b0, b1) = if case.system == s {
            (b0.clone(), b1.clone())
        } else {
            (m.mul_vec(&u0)?, m.mul_vec(&u1)?)
        };
        // A solver that fails on its system (ILU(0) meeting a zero pivot, GMRES stalling at a
        // high cell Péclet number) is a result of the benchmark: its row says so, and the
        // table goes on with the others.
        let r = bench_case(&case, matrix, &b0, &b1, repeats).unwrap_or_else(|f| {
            json!({
                "solver": case.name,
                "system": case.system,
                "status": "failed",
                "stage": f.stage,
                "error": chain(&f.error),
            })
        });
        if !args.json {
            print_row(&r)?;
        }
        results.push(r);
    }
    let threads = super::threads();
    if args.json {
        return print_json(&json!({
            "refine": args.refine,
            "cells": disk.num_cells(),
            "dofs": n,
            "nonzeros": m.val().len(),
            "tau": tau,
            "speed": args.speed,
            "rel_tol": params.rel_tol,
            "mesh_s": mesh_s,
            "assembly_mac_s": assembly_s,
            "repeats": repeats,
            "threads": threads,
            "results": results,
        }));
    }
    outln!("threads: {threads}, repeats: {repeats} (times are minima)")?;
    Ok(())
}
