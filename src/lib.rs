//! motile: finite elements for reaction–diffusion and cell-migration models on fixed and moving
//! 2D domains.
//!
//! This facade re-exports the workspace crates:
//! - [`mesh`]: quadrilateral meshes, geometry, node motion and mesh files (`motile-mesh`).
//! - [`sparse`]: the sparse matrix type, with a pattern shared between matrices (`motile-sparse`).
//! - [`fem`]: Q1 elements, quadrature, assembly and norms (`motile-fem`).
//! - [`solvers`]: linear solvers, preconditioners and IMEX time stepping (`motile-solvers`).
//! - [`models`]: reaction kinetics, Turing analysis and dispersion validation (`motile-models`).
//!
//! and the three crates its public API takes types from, at the versions motile uses, so that a
//! crate depending on `motile` alone needs none of them as a dependency of its own:
//! - [`faer`]: the sparse matrices ([`sparse::SparseMatrix`] views, triplets) and faer's own
//!   solvers on them;
//! - [`toml`]: the configuration documents ([`toml::Table`]) of [`models::config`] and
//!   [`models::run`];
//! - [`serde_json`]: the summaries and fingerprints of the model interface
//!   ([`models::Model::summary`], [`models::Fingerprint`]).

/// Q1 finite elements: quadrature, dof maps, assembly, standard forms, norms.
pub use motile_fem as fem;
pub use motile_mesh as mesh;
/// Models: reaction kinetics, Turing analysis, the discrete dispersion test.
pub use motile_models as models;
/// Linear solvers (CG, GMRES, BiCGSTAB, sparse Cholesky/LU), preconditioners and IMEX stepping.
pub use motile_solvers as solvers;
/// The sparse matrix type: compressed sparse columns with a shared pattern.
pub use motile_sparse as sparse;

/// serde_json, the crate of the model interface's summaries and fingerprints (re-exported from
/// `motile-models`).
pub use motile_models::serde_json;
/// toml, the crate of the configuration documents (re-exported from `motile-models`).
pub use motile_models::toml;
/// faer, the linear-algebra crate of motile's sparse matrices (re-exported from
/// `motile-sparse`).
pub use motile_sparse::faer;
