//! motile: finite elements for reaction–diffusion and cell-migration models on fixed and moving
//! 2D domains.
//!
//! This facade re-exports the workspace crates:
//! - [`mesh`]: quadrilateral meshes, geometry, node motion and mesh files (`motile-mesh`).
//! - [`sparse`]: the sparse matrix type, with a pattern shared between matrices (`motile-sparse`).
//! - [`fem`]: Q1 elements, quadrature, assembly and norms (`motile-fem`).
//! - [`solvers`]: linear solvers, preconditioners and IMEX time stepping (`motile-solvers`).
//! - [`models`]: reaction kinetics, Turing analysis and dispersion validation (`motile-models`).

/// Q1 finite elements: quadrature, dof maps, assembly, standard forms, norms.
pub use motile_fem as fem;
pub use motile_mesh as mesh;
/// Models: reaction kinetics, Turing analysis, the discrete dispersion test.
pub use motile_models as models;
/// Linear solvers (CG, GMRES, BiCGSTAB, sparse Cholesky/LU), preconditioners and IMEX stepping.
pub use motile_solvers as solvers;
/// The sparse matrix type: compressed sparse columns with a shared pattern.
pub use motile_sparse as sparse;
