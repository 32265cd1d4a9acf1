//! `motile bench …`: timings of the numerical kernels, as a table or one JSON object.

use clap::{Args, Subcommand};

use crate::report::CliResult;

mod assembly;
mod biochemical;
mod mesh;
mod schnakenberg;
mod solvers;

/// Arguments of `motile bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    which: Which,
}

#[derive(Subcommand, Debug)]
enum Which {
    /// Q1 mass and stiffness assembly: pattern + first assembly, and re-assembly after a move.
    Assembly(assembly::AssemblyBench),
    /// The thesis biochemical run (r = 5, τ = 2·10⁻³, 3000 steps), output off.
    Biochemical(biochemical::BiochemicalBench),
    /// Disk generation and a Lagrangian move with the quality check.
    Mesh(mesh::MeshBench),
    /// The thesis Schnakenberg run (r = 5, τ = 2·10⁻³, 5000 steps), output off.
    Schnakenberg(schnakenberg::SchnakenbergBench),
    /// Linear solvers on the disk: CG (Jacobi, SSOR, IC(0)), Cholesky, GMRES/BiCGSTAB+ILU(0), LU.
    Solvers(solvers::SolversBench),
}

/// Parses a count of steps or repetitions: a benchmark of nothing is a user error, not a
/// table of zeros (nor is a negative count a digit error).
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) if s.parse::<i128>().is_ok() => Err("must be at least 1".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Parses a time step: positive and finite (a τ of 0 benchmarks the mass matrix alone).
fn positive_finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(_) => Err("must be positive and finite".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Parses a finite number (a NaN would only surface as an assembly error).
fn finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err("must be finite".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Runs a benchmark.
pub fn run(args: BenchArgs) -> CliResult {
    match args.which {
        Which::Assembly(a) => assembly::run(a),
        Which::Biochemical(a) => biochemical::run(a),
        Which::Mesh(a) => mesh::run(a),
        Which::Schnakenberg(a) => schnakenberg::run(a),
        Which::Solvers(a) => solvers::run(a),
    }
}
