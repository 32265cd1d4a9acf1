//! Mesh generators: the disk (deal.II `GridGenerator::hyper_ball` plus global refinement) and
//! rectangles.

use nalgebra::{Point2, Vector2};

use crate::error::{MeshError, Result};
use crate::mesh::QuadMesh;
use crate::refine::check_size;
use crate::shape::Circle;

/// Default memory limit of the generators: meshes estimated to need more are refused before
/// anything is allocated (16 GiB, two thirds of the project's 24 GiB machines).
pub const DEFAULT_MEMORY_LIMIT: u128 = 16 << 30;

/// The coarse 5-cell disk of deal.II's `hyper_ball`: a central square with corners at
/// `±(1/√2)/(1+√2)·R` and four outer quads with outer corners `(±R/√2, ±R/√2)` on the circle.
///
/// # Errors
/// [`MeshError::InvalidParameter`] for a radius that is not positive and finite or whose square
/// is not (beyond about `10^±154`), or a non-finite centre.
pub fn disk_coarse(center: Point2<f64>, radius: f64) -> Result<QuadMesh> {
    // Areas and Jacobians scale with R², which must stay a positive finite number too.
    let r2 = radius * radius;
    if !(radius > 0.0 && r2 > 0.0 && r2.is_finite()) {
        return Err(MeshError::InvalidParameter {
            name: "radius",
            reason: format!(
                "must be positive and finite (and so its square), got {}",
                crate::error::Num(radius)
            ),
        });
    }
    if !(center.x.is_finite() && center.y.is_finite()) {
        return Err(MeshError::InvalidParameter {
            name: "center",
            reason: "must be finite".into(),
        });
    }
    let a = std::f64::consts::FRAC_1_SQRT_2;
    let s = a / (1.0 + std::f64::consts::SQRT_2);
    let unit = [
        (-s, -s),
        (s, -s),
        (s, s),
        (-s, s),
        (-a, -a),
        (a, -a),
        (a, a),
        (-a, a),
    ];
    let vertices = unit
        .iter()
        .map(|&(x, y)| center + Vector2::new(x, y) * radius)
        .collect();
    let cells = vec![
        [0, 1, 2, 3],
        [4, 5, 1, 0],
        [5, 6, 2, 1],
        [6, 7, 3, 2],
        [7, 4, 0, 3],
    ];
    QuadMesh::new(vertices, cells)
}

/// The disk of given centre and radius, refined `refine` times (`5·4^refine` cells).
///
/// Refinement `r = 5` is the thesis mesh: 5120 cells, 5185 nodes, 128 boundary edges.
///
/// # Errors
/// As [`disk_coarse`], and [`MeshError::TooLarge`] if the mesh would need more than
/// [`DEFAULT_MEMORY_LIMIT`] bytes.
///
/// # Examples
/// ```
/// use motile_mesh::{disk, Point2};
/// let mesh = disk(Point2::origin(), 1.0, 2)?;
/// assert_eq!((mesh.num_cells(), mesh.num_vertices(), mesh.num_boundary_edges()), (80, 89, 16));
/// # Ok::<(), motile_mesh::MeshError>(())
/// ```
pub fn disk(center: Point2<f64>, radius: f64, refine: u32) -> Result<QuadMesh> {
    disk_with_limit(center, radius, refine, DEFAULT_MEMORY_LIMIT)
}

/// [`disk`] with an explicit memory limit in bytes.
///
/// # Errors
/// As [`disk`].
pub fn disk_with_limit(
    center: Point2<f64>,
    radius: f64,
    refine: u32,
    bytes_limit: u128,
) -> Result<QuadMesh> {
    check_size(5, refine, bytes_limit)?;
    let coarse = disk_coarse(center, radius)?;
    coarse.refined_times(&Circle { center, radius }, refine, bytes_limit)
}

/// The rectangle `[lower.x, upper.x] × [lower.y, upper.y]` with `nx × ny` equal cells.
///
/// Vertices are numbered row by row from the lower left corner; cell `(i, j)` is `j·nx + i`.
///
/// # Errors
/// [`MeshError::InvalidParameter`] for zero cells, a non-finite corner or an empty rectangle,
/// and [`MeshError::TooLarge`] past [`DEFAULT_MEMORY_LIMIT`].
pub fn rectangle(lower: [f64; 2], upper: [f64; 2], nx: usize, ny: usize) -> Result<QuadMesh> {
    if nx == 0 || ny == 0 {
        return Err(MeshError::InvalidParameter {
            name: "nx, ny",
            reason: format!("need at least one cell in each direction, got {nx} x {ny}"),
        });
    }
    if !lower.iter().chain(&upper).all(|v| v.is_finite()) {
        return Err(MeshError::InvalidParameter {
            name: "corners",
            reason: "must be finite".into(),
        });
    }
    if !(upper[0] > lower[0] && upper[1] > lower[1]) {
        return Err(MeshError::InvalidParameter {
            name: "corners",
            reason: format!("upper corner {upper:?} must exceed lower corner {lower:?} in x and y"),
        });
    }
    check_size((nx as u128) * (ny as u128), 0, DEFAULT_MEMORY_LIMIT)?;
    let (hx, hy) = (
        (upper[0] - lower[0]) / nx as f64,
        (upper[1] - lower[1]) / ny as f64,
    );
    let mut vertices = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        // The last row and column are set to the corner exactly.
        let y = if j == ny {
            upper[1]
        } else {
            lower[1] + j as f64 * hy
        };
        for i in 0..=nx {
            let x = if i == nx {
                upper[0]
            } else {
                lower[0] + i as f64 * hx
            };
            vertices.push(Point2::new(x, y));
        }
    }
    let mut cells = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let v = j * (nx + 1) + i;
            cells.push([v, v + 1, v + nx + 2, v + nx + 1]);
        }
    }
    QuadMesh::new(vertices, cells)
}
