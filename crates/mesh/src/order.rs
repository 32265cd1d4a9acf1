//! Locality-preserving vertex numbering.
//!
//! Finite-element assembly walks the cells in order and adds into the matrix columns of their
//! vertices; a sparse factorisation or an incomplete one walks the columns. Both are fastest when
//! the vertices of consecutive cells have nearby numbers, so that the rows and columns they touch
//! share cache lines. Numbering the vertices in order of first use by the cells gives exactly
//! that whenever the cells themselves are in a local order — which the cells of a refined mesh
//! are: the four children of a cell are consecutive and adjacent, recursively (the order of
//! deal.II's active cell iterator on a globally refined mesh).

use crate::mesh::{BoundaryEdge, QuadMesh, Topology};

impl QuadMesh {
    /// The same mesh with its vertices renumbered in order of first use by the cells (cell 0's
    /// four vertices are 0..4, then the new vertices of cell 1, and so on). Cells, edges and
    /// boundary edges keep their indices; only vertex indices change.
    ///
    /// [`QuadMesh::refined_times`] (and so [`crate::disk`]) returns meshes in this numbering,
    /// because the level-by-level numbering of [`QuadMesh::refined`] puts the four vertices of
    /// a cell in three distant ranges (old vertices, edge midpoints, cell centres).
    ///
    /// Also returns `new_of_old`: the new index of each old vertex, to carry nodal data over.
    ///
    /// # Examples
    /// ```
    /// use motile_mesh::{rectangle, Polygonal};
    /// let fine = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2)?.refined(&Polygonal)?;
    /// let (local, new_of_old) = fine.with_vertices_in_cell_order();
    /// assert_eq!(local.cells()[0], [0, 1, 2, 3]);
    /// assert_eq!(local.vertices()[new_of_old[7]], fine.vertices()[7]);
    /// # Ok::<(), motile_mesh::MeshError>(())
    /// ```
    pub fn with_vertices_in_cell_order(&self) -> (QuadMesh, Vec<usize>) {
        const UNSEEN: usize = usize::MAX;
        let n = self.vertices.len();
        let mut new_of_old = vec![UNSEEN; n];
        let mut next = 0;
        for cell in &self.cells {
            for &v in cell {
                if new_of_old[v] == UNSEEN {
                    new_of_old[v] = next;
                    next += 1;
                }
            }
        }
        // A valid mesh uses every vertex; keep any unused one (at the end) rather than lose it.
        for slot in &mut new_of_old {
            if *slot == UNSEEN {
                *slot = next;
                next += 1;
            }
        }
        (self.permute_vertices(&new_of_old), new_of_old)
    }

    /// Applies a vertex permutation (`new_of_old` must be a bijection of `0..num_vertices`).
    pub(crate) fn permute_vertices(&self, new_of_old: &[usize]) -> QuadMesh {
        let n = self.vertices.len();
        debug_assert_eq!(new_of_old.len(), n);
        let permute = |old: &[nalgebra::Point2<f64>]| {
            let mut out = old.to_vec();
            for (o, &p) in new_of_old.iter().zip(old) {
                out[*o] = p;
            }
            out
        };
        let vertices = permute(&self.vertices);
        let reference = permute(&self.reference);
        let map4 = |c: &[usize; 4]| c.map(|v| new_of_old[v]);
        let cells: Vec<[usize; 4]> = self.cells.iter().map(map4).collect();
        let topo = &self.topology;
        let edges = topo
            .edges
            .iter()
            .map(|e| e.map(|v| new_of_old[v]))
            .collect();
        let boundary = topo
            .boundary
            .iter()
            .map(|b| BoundaryEdge {
                vertices: b.vertices.map(|v| new_of_old[v]),
                ..*b
            })
            .collect();
        let topology = Topology::from_refinement(
            n,
            &cells,
            edges,
            topo.cell_edges.clone(),
            topo.edge_cells.clone(),
            boundary,
        );
        QuadMesh::from_parts_unchecked(vertices, reference, cells, topology)
    }
}
