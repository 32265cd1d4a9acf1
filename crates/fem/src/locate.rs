//! Point evaluation of nodal Q1 fields (deal.II's `VectorTools::point_value`, FEniCS's
//! `u(x)`): find the cell that contains a physical point, invert its bilinear map by Newton's
//! method to get the reference coordinates `ξ`, and interpolate there.
//!
//! - [`evaluate_at`], [`evaluate_vector_at`], [`evaluate_gradient_at`]: one-off evaluations; each
//!   scans the cells in order with a bounding-box test, so a call costs `O(num_cells)`.
//! - [`PointLocator`]: built once for a mesh (`O(num_cells)` time and memory), it bins the cells'
//!   bounding boxes on a uniform grid of about `num_cells` bins, so a query tests only the cells
//!   of one bin (`O(1)` for a mesh of cells of comparable size). Use it for many points.
//!
//! A point lies in a cell when Newton's method converges to `ξ ∈ [0, 1]²` up to a tolerance of
//! `1e-10`, so points on an edge or at a vertex are found (in the lowest of the cells that share
//! them; a continuous Q1 field has the same value there in all of them, up to rounding). The
//! domain is the mesh's polygon: a point of the disk that is outside the polygon of its boundary
//! nodes is outside the mesh. Coordinates are the current ones
//! ([`QuadMesh::vertices`](motile_mesh::QuadMesh::vertices)).

use motile_mesh::QuadMesh;
use nalgebra::{Matrix2, Point2, Vector2};

use crate::element::{Q1Quad, ReferenceElement};
use crate::error::{FemError, Result, check_same_mesh};
use crate::functionals::{check_field, check_vector_field};
use crate::values::{map_gradients, positive};

/// How far outside `[0, 1]²` a Newton solution may be and still count as inside the cell.
const TOL: f64 = 1e-10;
/// Newton iterations before a cell is given up (a bilinear map converges in a few from the
/// centre for any point of a non-degenerate cell).
const MAX_ITERATIONS: usize = 30;
/// Newton stops when the update of `ξ` is below this (quadratic convergence: the next error is
/// at rounding level).
const STEP_TOL: f64 = 1e-12;

/// A cell's bounding box `[x_min, y_min, x_max, y_max]`, padded by [`TOL`] times its extent so
/// that points on its edges pass the test despite rounding.
fn cell_box(c: &[Point2<f64>; 4]) -> [f64; 4] {
    let mut b = [c[0].x, c[0].y, c[0].x, c[0].y];
    for p in &c[1..] {
        b[0] = b[0].min(p.x);
        b[1] = b[1].min(p.y);
        b[2] = b[2].max(p.x);
        b[3] = b[3].max(p.y);
    }
    let pad = TOL * (b[2] - b[0]).max(b[3] - b[1]);
    [b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad]
}

fn in_box(b: &[f64; 4], p: Point2<f64>) -> bool {
    p.x >= b[0] && p.x <= b[2] && p.y >= b[1] && p.y <= b[3]
}

/// The reference coordinates of `p` in the cell with corners `c`, if it lies in it: Newton's
/// method on `x(ξ) = p` from the centre, accepted if it converges to `ξ ∈ [0, 1]²` (within
/// [`TOL`], then clamped) with `det J > 0` there.
fn invert(c: &[Point2<f64>; 4], p: Point2<f64>) -> Option<Point2<f64>> {
    let mut xi = Point2::new(0.5, 0.5);
    for _ in 0..MAX_ITERATIONS {
        let (v, g) = (Q1Quad.values(&xi), Q1Quad.gradients(&xi));
        let (mut r, mut j) = (-p.coords, Matrix2::zeros());
        for k in 0..4 {
            r += c[k].coords * v[k];
            j += c[k].coords * g[k].transpose();
        }
        let det = j.determinant();
        if !positive(det.abs()) {
            return None;
        }
        // δ = J⁻¹ r with J = [[j00, j01], [j10, j11]].
        let step = Vector2::new(
            (j[(1, 1)] * r.x - j[(0, 1)] * r.y) / det,
            (j[(0, 0)] * r.y - j[(1, 0)] * r.x) / det,
        );
        xi -= step;
        let far = |v: f64| v.is_nan() || v.abs() >= 10.0;
        if far(xi.x) || far(xi.y) {
            return None; // diverging (or NaN): far outside this cell
        }
        if step.amax() <= STEP_TOL {
            let inside = (-TOL..=1.0 + TOL).contains(&xi.x) && (-TOL..=1.0 + TOL).contains(&xi.y);
            if !inside {
                return None;
            }
            let xi = Point2::new(xi.x.clamp(0.0, 1.0), xi.y.clamp(0.0, 1.0));
            let (det, _) = map_gradients(c, &Q1Quad.gradients(&xi));
            return positive(det).then_some(xi);
        }
    }
    None
}

fn check_point(p: Point2<f64>) -> Result<()> {
    if p.x.is_finite() && p.y.is_finite() {
        Ok(())
    } else {
        Err(FemError::NonFinitePoint { x: [p.x, p.y] })
    }
}

/// The first of `cells` (in the order given) that contains `p`, with the reference coordinates.
fn find(
    mesh: &QuadMesh,
    cells: impl IntoIterator<Item = usize>,
    p: Point2<f64>,
) -> Result<(usize, Point2<f64>)> {
    for cell in cells {
        let c = mesh.cell_points(cell);
        if in_box(&cell_box(&c), p)
            && let Some(xi) = invert(&c, p)
        {
            return Ok((cell, xi));
        }
    }
    Err(FemError::PointOutsideMesh { x: [p.x, p.y] })
}

/// `u_h` at reference point `xi` of `cell`.
fn value_in(mesh: &QuadMesh, u: &[f64], cell: usize, xi: Point2<f64>) -> f64 {
    let v = Q1Quad.values(&xi);
    let n = &mesh.cells()[cell];
    (0..4).map(|k| u[n[k]] * v[k]).sum()
}

/// The interleaved vector field `u_h` at reference point `xi` of `cell`.
fn vector_value_in(mesh: &QuadMesh, u: &[f64], cell: usize, xi: Point2<f64>) -> Vector2<f64> {
    let v = Q1Quad.values(&xi);
    let n = &mesh.cells()[cell];
    (0..4)
        .map(|k| Vector2::new(u[2 * n[k]], u[2 * n[k] + 1]) * v[k])
        .sum()
}

/// `∇u_h` (physical) at reference point `xi` of `cell`.
fn gradient_in(mesh: &QuadMesh, u: &[f64], cell: usize, xi: Point2<f64>) -> Vector2<f64> {
    let (_, g) = map_gradients(&mesh.cell_points(cell), &Q1Quad.gradients(&xi));
    let n = &mesh.cells()[cell];
    (0..4).map(|k| g[k] * u[n[k]]).sum()
}

/// The value at the physical point `p` of the nodal Q1 field `u` (one entry per node).
///
/// Scans the cells in order (bounding box, then Newton on the bilinear map): `O(num_cells)` per
/// call. For many points build a [`PointLocator`] once.
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `u` has one entry per node; [`FemError::NonFinitePoint`]
/// if a coordinate of `p` is NaN or infinite; [`FemError::PointOutsideMesh`] naming `p` if no
/// cell contains it.
///
/// # Examples
/// ```
/// use motile_fem::evaluate_at;
/// use motile_mesh::Point2;
/// let mesh = motile_mesh::disk(Point2::origin(), 1.0, 2)?;
/// let u: Vec<f64> = mesh.vertices().iter().map(|p| 1.0 + 2.0 * p.x - p.y).collect();
/// let v = evaluate_at(&mesh, &u, Point2::new(0.3, -0.2))?;
/// assert!((v - 1.8).abs() < 1e-13); // Q1 reproduces linear functions on any quad
/// assert!(evaluate_at(&mesh, &u, Point2::new(2.0, 0.0)).is_err()); // outside
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn evaluate_at(mesh: &QuadMesh, u: &[f64], p: Point2<f64>) -> Result<f64> {
    check_field(mesh, u)?;
    check_point(p)?;
    let (cell, xi) = find(mesh, 0..mesh.num_cells(), p)?;
    Ok(value_in(mesh, u, cell, xi))
}

/// The value at `p` of an interleaved vector field (`u[2·node + c]`, the vector dof ordering).
///
/// Cost as [`evaluate_at`].
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `u` has two entries per node; otherwise as
/// [`evaluate_at`].
pub fn evaluate_vector_at(mesh: &QuadMesh, u: &[f64], p: Point2<f64>) -> Result<Vector2<f64>> {
    check_vector_field(mesh, u)?;
    check_point(p)?;
    let (cell, xi) = find(mesh, 0..mesh.num_cells(), p)?;
    Ok(vector_value_in(mesh, u, cell, xi))
}

/// The physical gradient `∇u_h` at `p` of the nodal Q1 field `u`. The gradient is discontinuous
/// across edges: on an edge or at a vertex it is that of the lowest cell containing `p`.
///
/// Cost as [`evaluate_at`].
///
/// # Errors
/// As [`evaluate_at`].
pub fn evaluate_gradient_at(mesh: &QuadMesh, u: &[f64], p: Point2<f64>) -> Result<Vector2<f64>> {
    check_field(mesh, u)?;
    check_point(p)?;
    let (cell, xi) = find(mesh, 0..mesh.num_cells(), p)?;
    Ok(gradient_in(mesh, u, cell, xi))
}

/// Finds the cells of many points: a uniform grid of bins over the mesh's bounding box, each bin
/// listing (in increasing order) the cells whose bounding box meets it.
///
/// Built for the mesh's connectivity and its **current** coordinates: after the nodes move,
/// build it again (a stale locator never returns a wrong value, since every candidate cell is
/// checked on the current coordinates, but it may miss the cell and report
/// [`FemError::PointOutsideMesh`]).
///
/// # Examples
/// ```
/// use motile_fem::PointLocator;
/// use motile_mesh::Point2;
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 8, 4)?;
/// let u: Vec<f64> = mesh.vertices().iter().map(|p| p.x * p.y).collect();
/// let locator = PointLocator::new(&mesh);
/// for p in [Point2::new(0.1, 0.9), Point2::new(1.3, 0.4), Point2::new(2.0, 1.0)] {
///     assert!((locator.value(&mesh, &u, p)? - p.x * p.y).abs() < 1e-14);
/// }
/// let (cell, xi) = locator.locate(&mesh, Point2::new(0.3, 0.1))?;
/// assert_eq!(cell, 1);
/// assert!((xi - Point2::new(0.2, 0.4)).norm() < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct PointLocator {
    lower: Point2<f64>,
    /// Bins per unit length in x and y.
    scale: Vector2<f64>,
    nx: usize,
    ny: usize,
    /// Bin `b` lists `cells[offsets[b]..offsets[b + 1]]`.
    offsets: Vec<usize>,
    cells: Vec<usize>,
    num_vertices: usize,
    num_cells: usize,
    key: u64,
}

impl PointLocator {
    /// Bins the cells of `mesh` at its current coordinates: about one bin per cell,
    /// `O(num_cells)` time and memory for a mesh of cells of comparable size.
    pub fn new(mesh: &QuadMesh) -> Self {
        let boxes: Vec<[f64; 4]> = (0..mesh.num_cells())
            .map(|c| cell_box(&mesh.cell_points(c)))
            .collect();
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for cb in &boxes {
            b = [
                b[0].min(cb[0]),
                b[1].min(cb[1]),
                b[2].max(cb[2]),
                b[3].max(cb[3]),
            ];
        }
        let (w, h) = (b[2] - b[0], b[3] - b[1]);
        // About num_cells bins, shaped like the bounding box.
        let n = mesh.num_cells().max(1) as f64;
        let aspect = if w > 0.0 && h > 0.0 { w / h } else { 1.0 };
        let nx = ((n * aspect).sqrt().ceil() as usize).clamp(1, 1 << 12);
        let ny = ((n / aspect).sqrt().ceil() as usize).clamp(1, 1 << 12);
        let scale = Vector2::new(
            if w > 0.0 { nx as f64 / w } else { 0.0 },
            if h > 0.0 { ny as f64 / h } else { 0.0 },
        );
        let mut locator = Self {
            lower: Point2::new(b[0], b[1]),
            scale,
            nx,
            ny,
            offsets: vec![0; nx * ny + 1],
            cells: Vec::new(),
            num_vertices: mesh.num_vertices(),
            num_cells: mesh.num_cells(),
            key: mesh.connectivity_key(),
        };
        // Two passes: count, then fill (cells in increasing order within each bin).
        for cb in &boxes {
            locator.for_bins(cb, |bin, offsets| offsets[bin + 1] += 1);
        }
        for i in 0..nx * ny {
            locator.offsets[i + 1] += locator.offsets[i];
        }
        let mut next = locator.offsets.clone();
        let mut cells = vec![0; locator.offsets[nx * ny]];
        for (c, cb) in boxes.iter().enumerate() {
            locator.for_bins(cb, |bin, _| {
                cells[next[bin]] = c;
                next[bin] += 1;
            });
        }
        locator.cells = cells;
        locator
    }

    /// The bin column and row of a point (clamped to the grid).
    fn bin_of(&self, x: f64, y: f64) -> (usize, usize) {
        // `as usize` saturates: negative offsets give 0.
        let i = (((x - self.lower.x) * self.scale.x) as usize).min(self.nx - 1);
        let j = (((y - self.lower.y) * self.scale.y) as usize).min(self.ny - 1);
        (i, j)
    }

    fn for_bins(&mut self, cb: &[f64; 4], mut f: impl FnMut(usize, &mut [usize])) {
        let (i0, j0) = self.bin_of(cb[0], cb[1]);
        let (i1, j1) = self.bin_of(cb[2], cb[3]);
        for j in j0..=j1 {
            for i in i0..=i1 {
                f(j * self.nx + i, &mut self.offsets);
            }
        }
    }

    fn check_mesh(&self, mesh: &QuadMesh) -> Result<()> {
        check_same_mesh(mesh, self.num_vertices, self.num_cells, true, self.key)
    }

    /// The cell that contains `p` (the lowest, for a point on an edge or at a vertex) and the
    /// reference coordinates `ξ ∈ [0, 1]²` of `p` in it.
    ///
    /// # Errors
    /// [`FemError::MeshMismatch`] or [`FemError::ConnectivityMismatch`] for a mesh other than
    /// the one this was built for; [`FemError::NonFinitePoint`] if a coordinate of `p` is NaN or
    /// infinite; [`FemError::PointOutsideMesh`] naming `p` if no cell contains it.
    pub fn locate(&self, mesh: &QuadMesh, p: Point2<f64>) -> Result<(usize, Point2<f64>)> {
        self.check_mesh(mesh)?;
        check_point(p)?;
        let (i, j) = self.bin_of(p.x, p.y);
        let bin = j * self.nx + i;
        // A point outside the grid is clamped to a border bin, whose cells all reject it.
        find(
            mesh,
            self.cells[self.offsets[bin]..self.offsets[bin + 1]]
                .iter()
                .copied(),
            p,
        )
    }

    /// The value at `p` of the nodal Q1 field `u`, as [`evaluate_at`].
    ///
    /// # Errors
    /// [`FemError::LengthMismatch`] unless `u` has one entry per node; as [`Self::locate`].
    pub fn value(&self, mesh: &QuadMesh, u: &[f64], p: Point2<f64>) -> Result<f64> {
        check_field(mesh, u)?;
        let (cell, xi) = self.locate(mesh, p)?;
        Ok(value_in(mesh, u, cell, xi))
    }

    /// The value at `p` of an interleaved vector field, as [`evaluate_vector_at`].
    ///
    /// # Errors
    /// [`FemError::LengthMismatch`] unless `u` has two entries per node; as [`Self::locate`].
    pub fn vector_value(&self, mesh: &QuadMesh, u: &[f64], p: Point2<f64>) -> Result<Vector2<f64>> {
        check_vector_field(mesh, u)?;
        let (cell, xi) = self.locate(mesh, p)?;
        Ok(vector_value_in(mesh, u, cell, xi))
    }

    /// The physical gradient at `p` of the nodal Q1 field `u`, as [`evaluate_gradient_at`].
    ///
    /// # Errors
    /// As [`Self::value`].
    pub fn gradient(&self, mesh: &QuadMesh, u: &[f64], p: Point2<f64>) -> Result<Vector2<f64>> {
        check_field(mesh, u)?;
        let (cell, xi) = self.locate(mesh, p)?;
        Ok(gradient_in(mesh, u, cell, xi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bins and the boxes only make the search fast (every candidate is checked by Newton,
    /// so a wrong bin or box changes no value): this checks that they do. A padded cell box
    /// rejects points beyond its pad, and each bin of the locator lists only the few cells near
    /// it, so a query costs `O(1)`, not `O(num_cells)`.
    #[test]
    fn bins_and_boxes_prune_the_search() {
        let c = [(1.0, 2.0), (3.0, 2.0), (3.0, 3.0), (1.0, 3.0)].map(|(x, y)| Point2::new(x, y));
        let b = cell_box(&c);
        let pad = 2.0 * TOL;
        assert_eq!(b, [1.0 - pad, 2.0 - pad, 3.0 + pad, 3.0 + pad]);
        for (x, y) in [(1.0, 2.0), (3.0, 3.0), (2.0, 2.5), (1.0 - pad, 3.0 + pad)] {
            assert!(in_box(&b, Point2::new(x, y)), "({x}, {y})");
        }
        for (x, y) in [
            (0.99, 2.5),
            (3.01, 2.5),
            (2.0, 1.99),
            (2.0, 3.01),
            (0.0, 0.0),
        ] {
            assert!(!in_box(&b, Point2::new(x, y)), "({x}, {y})");
        }
        // The pad follows the larger extent, whichever axis it is on.
        let c = [(2.0, 1.0), (3.0, 1.0), (3.0, 3.0), (2.0, 3.0)].map(|(x, y)| Point2::new(x, y));
        assert_eq!(cell_box(&c), [2.0 - pad, 1.0 - pad, 3.0 + pad, 3.0 + pad]);

        let disk = motile_mesh::disk(Point2::origin(), 1.0, 4).unwrap();
        let rect = motile_mesh::rectangle([-1.0, 2.0], [3.0, 3.0], 32, 8).unwrap();
        for mesh in [&disk, &rect] {
            let l = PointLocator::new(mesh);
            let n = mesh.num_cells();
            let bins = l.nx * l.ny;
            assert!(
                bins >= n && bins <= 2 * n + 2 * (l.nx + l.ny),
                "{bins} bins"
            );
            let most = (0..bins).map(|b| l.offsets[b + 1] - l.offsets[b]).max();
            assert!(
                most.is_some_and(|m| m <= 12),
                "a bin of {most:?} of {n} cells"
            );
            // Every cell is listed in the bin of each of its points.
            for cell in (0..n).step_by(7) {
                let p = mesh.cell_points(cell);
                let centre =
                    Point2::from((p[0].coords + p[1].coords + p[2].coords + p[3].coords) / 4.0);
                for q in [centre, p[0], p[2]] {
                    let (i, j) = l.bin_of(q.x, q.y);
                    let bin = j * l.nx + i;
                    assert!(l.cells[l.offsets[bin]..l.offsets[bin + 1]].contains(&cell));
                }
            }
            // The bins are the uniform grid over the bounding box.
            let (i, j) = l.bin_of(l.lower.x + 0.5 / l.scale.x, l.lower.y + 1.5 / l.scale.y);
            assert_eq!((i, j), (0, 1));
            let (i, j) = l.bin_of(l.lower.x + (l.nx as f64 - 0.5) / l.scale.x, l.lower.y);
            assert_eq!((i, j), (l.nx - 1, 0));
        }
    }
}
