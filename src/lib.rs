//! motile: finite elements for reaction–diffusion and cell-migration models on fixed and moving
//! 2D domains.
//!
//! This facade re-exports the workspace crates:
//! - [`mesh`]: quadrilateral meshes, geometry, node motion and mesh files (`motile-mesh`).
//! - [`solvers`]: linear solvers, preconditioners and IMEX time stepping (`motile-solvers`).

pub use motile_mesh as mesh;
/// Linear solvers (CG, GMRES, BiCGSTAB, sparse Cholesky/LU), preconditioners and IMEX stepping.
pub use motile_solvers as solvers;
