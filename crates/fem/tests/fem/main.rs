//! Integration tests of motile-fem: quadrature, the Q1 element, assembly (patterns, re-assembly,
//! invariances, determinism), standard forms, functionals and manufactured-solution convergence.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod assembly;
mod common;
mod convergence;
mod dirichlet;
mod element;
mod field_forms;
mod functionals;
mod nonfinite;
mod point_eval;
mod quadrature;
mod vector_errors;
mod viscous;
