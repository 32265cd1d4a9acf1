//! Uniform (global) refinement: every quad is split into four.
//!
//! New points follow deal.II's rules for a mesh with a curved boundary: the midpoint of a boundary
//! edge goes through [`BoundaryShape::project`], the midpoint of an interior edge is the chord
//! midpoint, and the centre of a cell is the transfinite (Coons) position
//! `½·Σ(its 4 new edge points) − ¼·Σ(its 4 old vertices)`; for cells without a boundary edge this
//! is the vertex average, which is what is used there.
//!
//! Numbering: old vertices keep their indices, then come the edge midpoints (in edge order), then
//! the cell centres (in cell order). Child `k` of cell `c` is cell `4c + k` and sits at the parent's
//! local vertex `k`: its vertices are `[v_k, m_k, centre, m_{k−1}]` (`m_k` the midpoint of local
//! edge `k`). The topology of the children is derived from the parent's in linear time, so no
//! search or sort is needed.

use nalgebra::Point2;

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use crate::error::{MeshError, Result};
use crate::mesh::{BoundaryEdge, NO_CELL, QuadMesh, Topology, first_degenerate_cell};
use crate::overlap::find_overlap;
use crate::shape::BoundaryShape;

/// Bytes a refined mesh needs per cell, for the estimate of [`estimate_bytes`] (coordinates,
/// reference coordinates, cells, edges, cell edges, edge cells, adjacency).
const BYTES_PER_CELL: u128 = 400;

/// Estimated memory of a mesh with `cells` cells, including the transient of its last refinement.
pub fn estimate_bytes(cells: u128) -> u128 {
    cells.saturating_mul(BYTES_PER_CELL)
}

impl QuadMesh {
    /// Refines every cell into four, placing new boundary points with `shape`.
    ///
    /// The reference coordinates of the refined mesh are its coordinates if this mesh has not
    /// moved (reference equal to current), and otherwise those interpolated from the parent's
    /// reference coordinates by the same rules without projection.
    ///
    /// # Errors
    /// [`MeshError::ShapeDoesNotFit`](crate::MeshError::ShapeDoesNotFit), naming the lowest child
    /// cell (index in the refined mesh) that would be inverted or degenerate, when the new
    /// boundary points do not fit the mesh: a `shape` that is not the boundary this mesh
    /// approximates (another circle, or the disk's circle after the mesh has moved), or one
    /// that gives non-finite points; [`MeshError::BoundaryIntersection`](crate::MeshError::BoundaryIntersection)
    /// or [`MeshError::Overlap`](crate::MeshError::Overlap) if the new boundary points make the
    /// mesh overlap itself. With [`Polygonal`](crate::Polygonal) every valid mesh
    /// refines without error (the bimedians split a convex quad into four convex quads).
    ///
    /// # Examples
    /// ```
    /// use motile_mesh::{QuadMesh, Polygonal, rectangle};
    /// let m = rectangle([0.0, 0.0], [2.0, 1.0], 2, 1)?.refined(&Polygonal)?;
    /// assert_eq!(m.num_cells(), 8);
    /// # Ok::<(), motile_mesh::MeshError>(())
    /// ```
    pub fn refined(&self, shape: &dyn BoundaryShape) -> Result<QuadMesh> {
        let unmoved = self.vertices == self.reference;
        let topo = &self.topology;
        let nv = self.vertices.len();
        let ne = topo.edges.len();
        let nc = self.cells.len();
        let vertices = refine_points(self, &self.vertices, shape, true);
        let reference = if unmoved {
            vertices.clone()
        } else {
            refine_points(self, &self.reference, shape, false)
        };

        // Edges: halves of old edges (2e, 2e + 1), then 4 interior edges per cell.
        let mut edges = Vec::with_capacity(2 * ne + 4 * nc);
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            let m = nv + e;
            edges.push([a, m]);
            edges.push([m, b]);
        }
        for (c, ce) in topo.cell_edges.iter().enumerate() {
            let centre = nv + ne + c;
            for &e in ce {
                edges.push([nv + e, centre]);
            }
        }
        let mut cells = Vec::with_capacity(4 * nc);
        let mut cell_edges = Vec::with_capacity(4 * nc);
        for (c, (cell, ce)) in self.cells.iter().zip(&topo.cell_edges).enumerate() {
            let centre = nv + ne + c;
            for k in 0..4 {
                let km1 = (k + 3) % 4;
                let (ek, ekm1) = (ce[k], ce[km1]);
                cells.push([cell[k], nv + ek, centre, nv + ekm1]);
                // Half of edge k that contains v_k; half of edge k-1 that contains v_k.
                let h0 = if topo.edges[ek][0] == cell[k] {
                    2 * ek
                } else {
                    2 * ek + 1
                };
                let h3 = if topo.edges[ekm1][1] == cell[k] {
                    2 * ekm1 + 1
                } else {
                    2 * ekm1
                };
                cell_edges.push([h0, 2 * ne + 4 * c + k, 2 * ne + 4 * c + km1, h3]);
            }
        }
        if let Some((cell, corner, jacobian)) = first_degenerate_cell(&cells, |v| vertices[v]) {
            return Err(MeshError::ShapeDoesNotFit {
                cell,
                corner,
                jacobian,
            });
        }
        let mut edge_cells = vec![[NO_CELL, NO_CELL]; edges.len()];
        for (c, ce) in cell_edges.iter().enumerate() {
            for &e in ce {
                let slot = &mut edge_cells[e];
                if slot[0] == NO_CELL {
                    slot[0] = c;
                } else {
                    slot[1] = c;
                }
            }
        }
        // Boundary: each parent boundary edge gives two children, in order along the boundary.
        let mut boundary = Vec::with_capacity(2 * topo.boundary.len());
        for b in &topo.boundary {
            let (c0, c1) = (4 * b.cell + b.local, 4 * b.cell + (b.local + 1) % 4);
            boundary.push(BoundaryEdge {
                cell: c0,
                local: 0,
                edge: cell_edges[c0][0],
                vertices: [cells[c0][0], cells[c0][1]],
            });
            boundary.push(BoundaryEdge {
                cell: c1,
                local: 3,
                edge: cell_edges[c1][3],
                vertices: [cells[c1][3], cells[c1][0]],
            });
        }
        // New boundary points placed by a shape that does not fit can also fold the boundary
        // over itself without inverting a cell.
        if let Some(e) = find_overlap(&boundary, &cells, |v| vertices[v]) {
            return Err(e);
        }
        let topology = Topology::from_refinement(
            vertices.len(),
            &cells,
            edges,
            cell_edges,
            edge_cells,
            boundary,
        );
        Ok(QuadMesh::from_parts_unchecked(
            vertices, reference, cells, topology,
        ))
    }

    /// Refines `times` times; see [`QuadMesh::refined`]. The cells are in the refinement-tree
    /// order of [`QuadMesh::refined`] (the children of a cell are consecutive), and the vertices
    /// of the result are then numbered in order of first use by the cells
    /// ([`QuadMesh::with_vertices_in_cell_order`]), which keeps the vertices of neighbouring cells
    /// close in memory and in the matrices.
    ///
    /// # Errors
    /// [`crate::MeshError::TooLarge`] if the result would exceed `bytes_limit` by
    /// [`estimate_bytes`], or its cell count or size overflows `u128` (whatever the limit,
    /// `u128::MAX` included), before anything is allocated.
    pub fn refined_times(
        &self,
        shape: &dyn BoundaryShape,
        times: u32,
        bytes_limit: u128,
    ) -> Result<QuadMesh> {
        check_size(self.num_cells() as u128, times, bytes_limit)?;
        if times == 0 {
            return Ok(self.clone());
        }
        let mut mesh = self.refined(shape)?;
        for _ in 1..times {
            mesh = mesh.refined(shape)?;
        }
        Ok(mesh.with_vertices_in_cell_order().0)
    }
}

/// Refuses a refinement whose result would not fit in `bytes_limit`, or whose cell count or
/// size does not even fit in a `u128` (refused whatever the limit: before, the size saturated
/// to `u128::MAX`, which passed a limit of `u128::MAX`).
pub(crate) fn check_size(cells: u128, times: u32, bytes_limit: u128) -> Result<()> {
    let factor = 4u128.checked_pow(times);
    let total = factor.and_then(|f| f.checked_mul(cells));
    let bytes = total.and_then(|t| t.checked_mul(BYTES_PER_CELL));
    match bytes {
        Some(b) if b <= bytes_limit => Ok(()),
        _ => Err(crate::MeshError::TooLarge {
            cells: total.unwrap_or(u128::MAX),
            bytes_needed: bytes.unwrap_or(u128::MAX),
            bytes_limit,
        }),
    }
}

/// New point positions: old vertices, edge midpoints, cell centres.
fn refine_points(
    mesh: &QuadMesh,
    old: &[Point2<f64>],
    shape: &dyn BoundaryShape,
    project: bool,
) -> Vec<Point2<f64>> {
    let topo = &mesh.topology;
    let nv = old.len();
    let ne = topo.edges.len();
    let nc = mesh.cells.len();
    let mut pts = vec![Point2::origin(); nv + ne + nc];
    let (head, rest) = pts.split_at_mut(nv);
    head.copy_from_slice(old);
    let (mids, centres) = rest.split_at_mut(ne);
    let mid = |e: usize| {
        let [a, b] = topo.edges[e];
        let m = Point2::from((old[a].coords + old[b].coords) * 0.5);
        if project && topo.edge_cells[e][1] == NO_CELL {
            shape.project(m)
        } else {
            m
        }
    };
    #[cfg(feature = "parallel")]
    mids.par_iter_mut()
        .enumerate()
        .for_each(|(e, p)| *p = mid(e));
    #[cfg(not(feature = "parallel"))]
    mids.iter_mut().enumerate().for_each(|(e, p)| *p = mid(e));
    let mids: &[Point2<f64>] = mids;
    let centre = |c: usize| {
        let cell = mesh.cells[c];
        let ce = topo.cell_edges[c];
        let vsum =
            old[cell[0]].coords + old[cell[1]].coords + old[cell[2]].coords + old[cell[3]].coords;
        let curved = project && ce.iter().any(|&e| topo.edge_cells[e][1] == NO_CELL);
        if curved {
            let msum =
                mids[ce[0]].coords + mids[ce[1]].coords + mids[ce[2]].coords + mids[ce[3]].coords;
            Point2::from(msum * 0.5 - vsum * 0.25)
        } else {
            Point2::from(vsum * 0.25)
        }
    };
    #[cfg(feature = "parallel")]
    centres
        .par_iter_mut()
        .enumerate()
        .for_each(|(c, p)| *p = centre(c));
    #[cfg(not(feature = "parallel"))]
    centres
        .iter_mut()
        .enumerate()
        .for_each(|(c, p)| *p = centre(c));
    pts
}

impl Topology {
    /// Completes the topology of a refined mesh whose boundary order is already known.
    pub(crate) fn from_refinement(
        num_vertices: usize,
        cells: &[[usize; 4]],
        edges: Vec<[usize; 2]>,
        cell_edges: Vec<[usize; 4]>,
        edge_cells: Vec<[usize; 2]>,
        boundary: Vec<BoundaryEdge>,
    ) -> Self {
        let mut on_boundary = vec![false; num_vertices];
        for b in &boundary {
            on_boundary[b.vertices[0]] = true;
            on_boundary[b.vertices[1]] = true;
        }
        let (vertex_cell_offsets, vertex_cell_list) =
            crate::mesh::vertex_cells_csr(num_vertices, cells);
        Self {
            edges,
            cell_edges,
            edge_cells,
            boundary,
            vertex_cell_offsets,
            vertex_cell_list,
            on_boundary,
        }
    }
}
