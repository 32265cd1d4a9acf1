//! Geometry on the current coordinates: areas, diameters, perimeter, centroid, Jacobians
//! (quality), boundary vertex normals and the boundary-normal error of thesis Table 3.4.

use nalgebra::{Point2, Vector2};

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use crate::error::{MeshError, Result};
use crate::mesh::{QuadMesh, corner_jacobians};
use crate::shape::BoundaryShape;

/// The 2-point Gauss–Legendre nodes on `[0, 1]`.
pub const GAUSS2_01: [f64; 2] = [0.5 - 0.288_675_134_594_812_9, 0.5 + 0.288_675_134_594_812_9];

/// Quality measures of a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Smallest Jacobian determinant (map from `[0,1]²`) over the corners and 2×2 Gauss points of
    /// all cells. Since the determinant is affine in each reference coordinate, the corner minimum
    /// is the minimum over the whole cell.
    pub min_jacobian: f64,
    /// The lowest-numbered cell where [`Quality::min_jacobian`] is attained.
    pub worst_cell: usize,
    /// Smallest scaled Jacobian (corner determinant over the product of the two edge lengths),
    /// 1 for rectangles, ≤ 0 for inverted cells.
    pub min_scaled_jacobian: f64,
    /// Largest ratio of longest to shortest edge of a cell.
    pub max_aspect_ratio: f64,
}

/// Jacobian determinant of the bilinear map from `[0,1]²` of the quad `p` at reference `(s, t)`.
#[inline]
pub fn jacobian_at(p: &[Point2<f64>; 4], s: f64, t: f64) -> f64 {
    let dxs = (p[1] - p[0]) * (1.0 - t) + (p[2] - p[3]) * t;
    let dxt = (p[3] - p[0]) * (1.0 - s) + (p[2] - p[1]) * s;
    dxs.x * dxt.y - dxs.y * dxt.x
}

/// Exact area of a straight-edged quad (shoelace formula; equals the integral of the Jacobian).
#[inline]
pub fn quad_area(p: &[Point2<f64>; 4]) -> f64 {
    0.5 * ((p[2] - p[0]).perp(&(p[3] - p[1])))
}

impl QuadMesh {
    /// Area of `cell`.
    ///
    /// # Panics
    /// If `cell >= num_cells()`.
    pub fn cell_area(&self, cell: usize) -> f64 {
        quad_area(&self.cell_points(cell))
    }
    /// Diameter of `cell`: its longest diagonal (the thesis' `h`).
    ///
    /// # Panics
    /// If `cell >= num_cells()`.
    pub fn cell_diameter(&self, cell: usize) -> f64 {
        let p = self.cell_points(cell);
        (p[2] - p[0]).norm().max((p[3] - p[1]).norm())
    }
    /// Areas of all cells.
    pub fn cell_areas(&self) -> Vec<f64> {
        self.map_cells(|m, c| m.cell_area(c))
    }
    /// Diameters of all cells.
    pub fn cell_diameters(&self) -> Vec<f64> {
        self.map_cells(|m, c| m.cell_diameter(c))
    }
    /// Area of the domain: the sum of the cell areas (summed in cell order, so reproducible).
    pub fn area(&self) -> f64 {
        self.cell_areas().iter().sum()
    }
    /// Largest cell diameter `h_max` (thesis Table 3.4, column h).
    pub fn h_max(&self) -> f64 {
        self.cell_diameters().into_iter().fold(0.0, f64::max)
    }
    /// Smallest cell diameter.
    pub fn h_min(&self) -> f64 {
        self.cell_diameters()
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    }
    /// Length of the boundary (sum of boundary edge lengths).
    pub fn perimeter(&self) -> f64 {
        (0..self.num_boundary_edges())
            .map(|i| self.boundary_edge_length(i))
            .sum()
    }
    /// Centroid of the domain (area-weighted centroids of the cells).
    pub fn centroid(&self) -> Point2<f64> {
        let mut a = 0.0;
        let mut m = Vector2::zeros();
        for c in 0..self.num_cells() {
            let p = self.cell_points(c);
            // Split into two triangles (0,1,2) and (0,2,3).
            for tri in [[p[0], p[1], p[2]], [p[0], p[2], p[3]]] {
                let at = 0.5 * (tri[1] - tri[0]).perp(&(tri[2] - tri[0]));
                a += at;
                m += (tri[0].coords + tri[1].coords + tri[2].coords) * (at / 3.0);
            }
        }
        Point2::from(m / a)
    }
    /// Jacobian determinants of `cell` at its four corners (local vertex order).
    ///
    /// # Panics
    /// If `cell >= num_cells()`.
    pub fn vertex_jacobians(&self, cell: usize) -> [f64; 4] {
        corner_jacobians(&self.cell_points(cell))
    }
    /// Jacobian determinants of `cell` at the 2×2 Gauss points of `[0,1]²`, ordered
    /// `(s0,t0), (s1,t0), (s0,t1), (s1,t1)`.
    ///
    /// # Panics
    /// If `cell >= num_cells()`.
    pub fn gauss_jacobians(&self, cell: usize) -> [f64; 4] {
        let p = self.cell_points(cell);
        let g = GAUSS2_01;
        [
            jacobian_at(&p, g[0], g[0]),
            jacobian_at(&p, g[1], g[0]),
            jacobian_at(&p, g[0], g[1]),
            jacobian_at(&p, g[1], g[1]),
        ]
    }
    /// Quality measures over all cells.
    pub fn quality(&self) -> Quality {
        let per_cell = self.map_cells(|m, c| {
            let p = m.cell_points(c);
            let corner = corner_jacobians(&p);
            let gauss = m.gauss_jacobians(c);
            let min_j = corner
                .iter()
                .chain(&gauss)
                .copied()
                .fold(f64::INFINITY, f64::min);
            let len = [0, 1, 2, 3].map(|k| (p[(k + 1) % 4] - p[k]).norm());
            let scaled = (0..4)
                .map(|k| corner[k] / (len[k] * len[(k + 3) % 4]))
                .fold(f64::INFINITY, f64::min);
            let lmax = len.iter().copied().fold(0.0, f64::max);
            let lmin = len.iter().copied().fold(f64::INFINITY, f64::min);
            (min_j, scaled, lmax / lmin)
        });
        let mut q = Quality {
            min_jacobian: f64::INFINITY,
            worst_cell: 0,
            min_scaled_jacobian: f64::INFINITY,
            max_aspect_ratio: 0.0,
        };
        for (c, &(j, s, r)) in per_cell.iter().enumerate() {
            if j < q.min_jacobian {
                q.min_jacobian = j;
                q.worst_cell = c;
            }
            q.min_scaled_jacobian = q.min_scaled_jacobian.min(s);
            q.max_aspect_ratio = q.max_aspect_ratio.max(r);
        }
        q
    }
    /// Boundary vertex normals: at each boundary vertex the normalised sum of the unit normals of
    /// its two boundary edges (the thesis' "parallelogram law", §3.2.3); zero at interior vertices.
    pub fn boundary_vertex_normals(&self) -> Vec<Vector2<f64>> {
        let mut out = vec![Vector2::zeros(); self.num_vertices()];
        self.boundary_vertex_normals_into(&mut out);
        out
    }
    /// [`QuadMesh::boundary_vertex_normals`] into caller storage (overwritten).
    ///
    /// # Panics
    /// If `out.len() != num_vertices()`.
    pub fn boundary_vertex_normals_into(&self, out: &mut [Vector2<f64>]) {
        assert_eq!(out.len(), self.num_vertices(), "one normal per vertex");
        out.iter_mut().for_each(|n| *n = Vector2::zeros());
        for (i, b) in self.boundary_edges().iter().enumerate() {
            let n = self.boundary_edge_normal(i);
            out[b.vertices[0]] += n;
            out[b.vertices[1]] += n;
        }
        for n in out.iter_mut() {
            let len = n.norm();
            if len > 0.0 {
                *n /= len;
            }
        }
    }
    /// The boundary-normal error of thesis Table 3.4: the root mean square, over the two
    /// Gauss–Legendre points `x_q` of every boundary edge, of `|n_edge − n_exact(x_q)|`.
    ///
    /// Returns `None` if the shape does not know its normal at some point.
    pub fn boundary_normal_rms_error(&self, shape: &dyn BoundaryShape) -> Option<f64> {
        let mut sum = 0.0;
        let mut count = 0usize;
        for (i, b) in self.boundary_edges().iter().enumerate() {
            let n = self.boundary_edge_normal(i);
            let (a, e) = (self.vertices[b.vertices[0]], self.vertices[b.vertices[1]]);
            for g in GAUSS2_01 {
                let x = a + (e - a) * g;
                let exact = shape.normal(x)?;
                sum += (n - exact).norm_squared();
                count += 1;
            }
        }
        Some((sum / count as f64).sqrt())
    }

    /// Matches the vertices of this mesh to `points` by position: returns `map` with
    /// `points[map[i]]` within `tolerance` of vertex `i`, each point used once. Use it to read
    /// nodal data written on the same mesh in another vertex order.
    ///
    /// # Errors
    /// [`MeshError::InvalidParameter`] if `tolerance` is NaN or negative;
    /// [`MeshError::UnmatchedVertex`] naming the first vertex with no (unused) point within
    /// `tolerance`.
    pub fn match_vertices(&self, points: &[Point2<f64>], tolerance: f64) -> Result<Vec<usize>> {
        if tolerance.is_nan() || tolerance < 0.0 {
            return Err(MeshError::InvalidParameter {
                name: "tolerance",
                reason: format!("must be zero or positive, got {}", crate::Num(tolerance)),
            });
        }
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x));
        let xs: Vec<f64> = order.iter().map(|&j| points[j].x).collect();
        let mut used = vec![false; points.len()];
        let mut map = Vec::with_capacity(self.num_vertices());
        for (i, p) in self.vertices.iter().enumerate() {
            let start = xs.partition_point(|&x| x < p.x - tolerance);
            let mut best: Option<(f64, usize)> = None;
            for (k, &x) in xs.iter().enumerate().skip(start) {
                if x > p.x + tolerance {
                    break;
                }
                let j = order[k];
                let d = (points[j] - p).norm();
                if !used[j] && d <= tolerance && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, j));
                }
            }
            let Some((_, j)) = best else {
                return Err(MeshError::UnmatchedVertex {
                    vertex: i,
                    x: p.x,
                    y: p.y,
                    tolerance,
                });
            };
            used[j] = true;
            map.push(j);
        }
        Ok(map)
    }

    fn map_cells<T: Send>(&self, f: impl Fn(&Self, usize) -> T + Sync) -> Vec<T> {
        #[cfg(feature = "parallel")]
        {
            (0..self.num_cells())
                .into_par_iter()
                .map(|c| f(self, c))
                .collect()
        }
        #[cfg(not(feature = "parallel"))]
        {
            (0..self.num_cells()).map(|c| f(self, c)).collect()
        }
    }
}
