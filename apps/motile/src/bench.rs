//! `motile bench …`: timings of the numerical kernels, as a table or one JSON object.

use clap::{Args, Subcommand};

use crate::report::CliResult;

mod mesh;

/// Arguments of `motile bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    which: Which,
}

#[derive(Subcommand, Debug)]
enum Which {
    /// Disk generation and a Lagrangian move with the quality check.
    Mesh(mesh::MeshBench),
}

/// Runs a benchmark.
pub fn run(args: BenchArgs) -> CliResult {
    match args.which {
        Which::Mesh(a) => mesh::run(a),
    }
}
