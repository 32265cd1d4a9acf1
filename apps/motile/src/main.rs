//! The `motile` command-line tool: parses arguments, calls the library, reports.
//!
//! Every failure prints one line (`error: …` with the cause chain) and exits with status 1; a
//! malformed command line (clap's usage errors) exits with status 2. A closed standard output
//! (`motile … | head`) ends the command quietly with status 0.

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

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

/// The command line with every option value allowed to be a negative number (`--modes -1`,
/// `--tau -1`), so that the option's value parser reports what is wrong with it rather than
/// clap reporting `unexpected argument '-1' found`.
fn command() -> clap::Command {
    fn negative_values(cmd: clap::Command) -> clap::Command {
        cmd.mut_args(|a| {
            if a.get_action().takes_values() {
                a.allow_negative_numbers(true)
            } else {
                a
            }
        })
        .mut_subcommands(negative_values)
    }
    negative_values(Cli::command())
}

/// The command line parsed (as `Cli::try_parse`, with [`command`]'s negative values).
fn parse() -> Result<Cli, clap::Error> {
    let mut matches = command().try_get_matches()?;
    Cli::from_arg_matches_mut(&mut matches)
}

/// A negative integer given to an option of an unsigned type: clap's message names the parse
/// error (`invalid digit found in string` for `usize`, `-1 is not in 0..=4294967295` for
/// `u32`), this one what is wrong (`must not be negative`).
fn negative_count(e: &clap::Error) -> Option<String> {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if e.kind() != ErrorKind::ValueValidation {
        return None;
    }
    let source = std::error::Error::source(e)?;
    let digit_error = source
        .downcast_ref::<std::num::ParseIntError>()
        .is_some_and(|p| *p.kind() == std::num::IntErrorKind::InvalidDigit);
    let (Some(ContextValue::String(value)), Some(ContextValue::String(arg))) = (
        e.get(ContextKind::InvalidValue),
        e.get(ContextKind::InvalidArg),
    ) else {
        return None;
    };
    let digits = value.strip_prefix('-')?;
    let negative = digits.bytes().all(|b| b.is_ascii_digit()) && digits.bytes().any(|b| b != b'0');
    if !negative {
        return None;
    }
    let range_error = source
        .to_string()
        .starts_with(&format!("{value} is not in 0..="));
    if !(digit_error || range_error) {
        return None;
    }
    Some(format!(
        "error: invalid value '{value}' for '{arg}': must not be negative"
    ))
}

fn main() -> ExitCode {
    // Clap's own errors are shown as one line too (help and version print as usual).
    let cli = match parse() {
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
                    let line = negative_count(&e).unwrap_or_else(|| usage_line(&e.to_string()));
                    errln!("{line}");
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
