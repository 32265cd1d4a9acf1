//! The `motile` command-line tool: parses arguments, calls the library, reports.
//!
//! Every failure prints one line (`error: …` with the cause chain) and exits with status 1.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod dispersion_cmd;
mod mesh_cmd;
mod plot;
mod report;
mod run_cmd;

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
    /// Run a model: schnakenberg or biochemical.
    Run(run_cmd::RunArgs),
    /// List the thesis scenarios (presets of `motile run`).
    Presets {
        /// Print one JSON array.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks of the numerical kernels (timings on this machine).
    Bench(bench::BenchArgs),
    /// Turing analysis and the discrete dispersion test: schnakenberg.
    Dispersion(dispersion_cmd::DispersionArgs),
}

fn main() -> ExitCode {
    // Clap's own errors are shown as one line too (help and version print as usual).
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::FAILURE
                } else {
                    ExitCode::SUCCESS
                };
            }
            let text = e.to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("invalid arguments");
            eprintln!("{}", line.trim());
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Mesh(args) => mesh_cmd::run(args),
        Command::Run(args) => run_cmd::run(args),
        Command::Presets { json } => run_cmd::list_presets(json),
        Command::Bench(args) => bench::run(args),
        Command::Dispersion(args) => dispersion_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", report::chain(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}
