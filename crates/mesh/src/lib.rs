//! Quadrilateral meshes for motile.
//!
//! - [`QuadMesh`]: current and reference coordinates, counter-clockwise cells, and the topology
//!   derived once from them (edges, boundary edges with their owning cell and local edge,
//!   vertex-to-cell adjacency).
//! - Generators: [`disk`] (deal.II `GridGenerator::hyper_ball` plus global refinement, any centre
//!   and radius) and [`rectangle`]; uniform refinement of any mesh with a [`BoundaryShape`]
//!   placing new boundary points ([`Circle`], [`Polygonal`]).
//! - Geometry and quality on the current coordinates, boundary normals, and the boundary-normal
//!   error of thesis Table 3.4.
//! - Node motion, Lagrangian ([`QuadMesh::advance`]) or ALE ([`AleMover`]), refusing any move that
//!   would invert a cell.
//! - Files ([`io`]): VTK `.vtu` (write and read) and `.pvd` collections, Gmsh `.msh` 4.1/2.2
//!   (read), validated on reading.
//!
//! # Conventions
//! Cells are counter-clockwise (VTK `VTK_QUAD` order); local edge `k` joins local vertices `k` and
//! `k + 1 mod 4`; Jacobians are those of the bilinear map from the reference square `[0,1]²` with
//! corners `(0,0) (1,0) (1,1) (0,1)`; outward normals point away from the cell that owns the edge.
//!
//! # Example
//! ```
//! use motile_mesh::{disk, Circle, Point2};
//! let mesh = disk(Point2::origin(), 1.0, 5)?;
//! assert_eq!((mesh.num_cells(), mesh.num_vertices(), mesh.num_boundary_edges()), (5120, 5185, 128));
//! let err = mesh.boundary_normal_rms_error(&Circle::unit()).unwrap();
//! assert!((err - 0.014172).abs() < 5e-7); // thesis Table 3.4
//! # Ok::<(), motile_mesh::MeshError>(())
//! ```

mod error;
mod generate;
mod geometry;
pub mod io;
mod mesh;
mod motion;
mod order;
mod overlap;
mod refine;
mod shape;

pub use error::{IoAction, MeshError, Num, Result};
pub use generate::{DEFAULT_MEMORY_LIMIT, disk, disk_coarse, disk_with_limit, rectangle};
pub use geometry::{GAUSS2_01, Quality, jacobian_at, quad_area};
pub use mesh::{BoundaryEdge, NO_CELL, QuadMesh, corner_jacobians};
pub use motion::{AleInfo, AleMover, AleParams};
pub use nalgebra::{Matrix2, Point2, Vector2};
pub use refine::estimate_bytes;
pub use shape::{BoundaryShape, Circle, Polygonal};
