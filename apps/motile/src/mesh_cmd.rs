//! `motile mesh …`.

use clap::Args;

use crate::report::CliResult;

/// Arguments of `motile mesh`.
#[derive(Args, Debug)]
pub struct MeshArgs {}

/// Runs `motile mesh`.
pub fn run(_args: MeshArgs) -> CliResult {
    Ok(())
}
