//! `motile bench mesh`.

use clap::Args;

use crate::report::CliResult;

/// Arguments of `motile bench mesh`.
#[derive(Args, Debug)]
pub struct MeshBench {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the mesh benchmark.
pub fn run(_args: MeshBench) -> CliResult {
    Ok(())
}
