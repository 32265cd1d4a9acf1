//! Integration tests of `motile-solvers`: Krylov methods and preconditioners against dense
//! solves, direct solvers, every error variant, and the IMEX stepper (order, stiffness,
//! restart). One binary; submodules mirror `src/`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
mod direct;
mod errors;
mod imex;
mod krylov;
mod precond;
