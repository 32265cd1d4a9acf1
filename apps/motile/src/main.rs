//! The `motile` command-line tool: parses arguments, calls the library, reports.
//!
//! Every failure prints one line (`error: …` with the cause chain) and exits with status 1.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod mesh_cmd;
mod report;

/// Finite elements for reaction–diffusion and cell-migration models on fixed and moving domains.
#[derive(Parser, Debug)]
#[command(name = "motile", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Generate, inspect and convert meshes.
    Mesh(mesh_cmd::MeshArgs),
    /// Benchmarks of the numerical kernels (timings on this machine).
    Bench(bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Mesh(args) => mesh_cmd::run(args),
        Command::Bench(args) => bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", report::chain(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}
