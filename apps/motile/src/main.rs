//! The `motile` command-line tool: parses arguments, calls the library, reports.
//!
//! Every failure prints one line (`error: …` with the cause chain) and exits with status 1; a
//! malformed command line (clap's usage errors) exits with status 2. A closed standard output
//! (`motile … | head`) ends the command quietly with status 0.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[macro_use]
mod report;

mod bench;
mod dispersion_cmd;
mod files;
mod mesh_cmd;
mod plot;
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
    /// Generate meshes (written as .vtu with --out) and inspect mesh files.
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

/// Exit status of a malformed command line (as clap's own).
const USAGE: u8 = 2;

/// The first paragraph of a clap error on one line: `error: the following required arguments
/// were not provided: <MODEL>` (clap puts the missing arguments on the lines below).
fn usage_line(text: &str) -> String {
    let mut parts = text
        .lines()
        .map(str::trim)
        .skip_while(|l| l.is_empty())
        .take_while(|l| !l.is_empty());
    let mut line = parts
        .next()
        .unwrap_or("error: invalid arguments")
        .to_string();
    for (i, p) in parts.enumerate() {
        line.push_str(if i == 0 { " " } else { ", " });
        line.push_str(p);
    }
    line
}

fn main() -> ExitCode {
    // Clap's own errors are shown as one line too (help and version print as usual).
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    let _ = e.print();
                    ExitCode::SUCCESS
                }
                // `motile` or `motile mesh` alone: the help, as a usage error.
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    let _ = e.print();
                    ExitCode::from(USAGE)
                }
                _ => {
                    errln!("{}", usage_line(&e.to_string()));
                    ExitCode::from(USAGE)
                }
            };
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
        Err(e) if e.is::<report::StdoutClosed>() => ExitCode::SUCCESS,
        Err(e) => {
            errln!("error: {}", report::chain(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}
