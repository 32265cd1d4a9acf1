//! Models for motile: reaction kinetics, the Turing (diffusion-driven instability) analysis of
//! two-species systems, and the discrete dispersion test that validates the finite-element
//! schemes against it.
//!
//! - [`kinetics`]: the [`Reaction`] trait (pointwise `F(u)`, its Jacobian, a closed-form steady
//!   state) and [`Schnakenberg`] (thesis §3.2.2).
//! - [`turing`]: steady states (closed form or Newton), the Turing conditions (3.2.25)–(3.2.26),
//!   the dispersion relation (3.2.20)–(3.2.22), the unstable band and the fastest mode, the exact
//!   2-SBDF amplification factor of a mode; [`turing::spectrum`]: exact Neumann eigenvalues of the
//!   square and the disk; [`turing::discrete`]: discrete eigenpairs and measured growth rates.
//!
//! # Conventions
//! Species are ordered as in [`Reaction::SPECIES`]; Jacobians are `[[∂F_i/∂u_j; j]; i]` (row =
//! equation) and include every factor of `F` (for Schnakenberg: `γ J` of the thesis).
//!
//! # Example
//! ```
//! use motile_models::{Schnakenberg, turing::TuringAnalysis};
//! let kin = Schnakenberg::default(); // a = 0.1, b = 0.9, d = 10, γ = 29
//! let an = TuringAnalysis::of(&kin, kin.diffusivities(), [1.0, 1.0])?;
//! assert!(an.conditions().is_turing_unstable());
//! let (k1, k2) = an.unstable_band().unwrap();
//! assert!((k1 - 29.0 / 5.0).abs() < 1e-12 && (k2 - 29.0 / 2.0).abs() < 1e-12);
//! # Ok::<(), motile_models::ModelError>(())
//! ```

pub mod biochemical;
pub mod config;
pub mod driver;
mod error;
pub mod initial;
pub mod kinetics;
pub mod model;
pub mod presets;
pub mod random;
pub mod run;
pub mod schnakenberg;
pub mod turing;

pub use error::{ModelError, Result, chain};
pub use kinetics::{Reaction, Schnakenberg};
pub use model::{Fingerprint, Model, ModelState};
/// The serde_json crate of the model interface ([`Model::summary`] returns a
/// `serde_json::Map`, [`Fingerprint::parameters`] and the driver's summaries are
/// `serde_json::Value`s), re-exported so that a model written against motile needs no
/// `serde_json` dependency of its own.
pub use serde_json;
/// The toml crate of the configuration API ([`config::parse_document`],
/// [`config::apply_override`], [`config::interpret_over`] and [`run`] take and return
/// [`toml::Table`]), re-exported so that a user builds those documents with the version
/// motile uses, without depending on toml itself.
pub use toml;
