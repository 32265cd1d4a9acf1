//! motile: finite elements for reaction–diffusion and cell-migration models on fixed and moving
//! 2D domains.
//!
//! This facade re-exports the workspace crates:
//! - [`mesh`]: quadrilateral meshes, geometry, node motion and mesh files (`motile-mesh`).

pub use motile_mesh as mesh;
