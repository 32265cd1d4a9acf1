//! Integration tests of `motile-models`: the Turing analysis against closed forms, the exact
//! Neumann spectra against tabulated values, and the discrete dispersion test (2-SBDF runs on Q1
//! meshes of the unit square and the unit disk) against the dispersion relation.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod biochemical;
mod common;
mod discrete;
mod driver;
mod kinetics;
mod schnakenberg;
mod spectrum;
mod turing;
