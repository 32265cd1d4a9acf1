//! Degrees of freedom of Q1 on a mesh.
//!
//! - [`Space::Scalar`]: one dof per mesh node, `dof = node`. Species are separate scalar fields,
//!   so a nodal field `Vec<f64>` indexed by node *is* its dof vector.
//! - [`Space::Vector`]: two dofs per node, **interleaved node-major**: `dof = 2·node + c` for
//!   component `c ∈ {0, 1}` (x, y). On a cell, local dof `2a + c` is component `c` at local vertex
//!   `a`. The sparsity pattern is the scalar one with every entry expanded into a 2×2 block.

use motile_mesh::QuadMesh;

/// The function space of a dof map: scalar Q1 or 2-component vector Q1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Space {
    /// One dof per node.
    Scalar,
    /// Two dofs per node, interleaved `2·node + c`.
    Vector,
}

impl Space {
    /// Components per node: 1 or 2.
    pub fn components(self) -> usize {
        match self {
            Self::Scalar => 1,
            Self::Vector => 2,
        }
    }
    /// `"scalar"` or `"vector"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scalar => "scalar",
            Self::Vector => "vector",
        }
    }
}

/// The dofs of a Q1 space on a mesh (see the module docs for the ordering).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofMap {
    space: Space,
    num_nodes: usize,
    num_cells: usize,
}

impl DofMap {
    /// The dof map of `space` on `mesh`.
    pub fn new(mesh: &QuadMesh, space: Space) -> Self {
        Self {
            space,
            num_nodes: mesh.num_vertices(),
            num_cells: mesh.num_cells(),
        }
    }
    /// Scalar Q1: one dof per node.
    pub fn scalar(mesh: &QuadMesh) -> Self {
        Self::new(mesh, Space::Scalar)
    }
    /// Vector Q1: dofs `2·node + c`.
    pub fn vector(mesh: &QuadMesh) -> Self {
        Self::new(mesh, Space::Vector)
    }
    /// The space.
    pub fn space(&self) -> Space {
        self.space
    }
    /// Number of dofs: nodes times components.
    pub fn num_dofs(&self) -> usize {
        self.num_nodes * self.space.components()
    }
    /// Number of mesh nodes.
    pub fn num_nodes(&self) -> usize {
        self.num_nodes
    }
    /// Number of mesh cells.
    pub fn num_cells(&self) -> usize {
        self.num_cells
    }
    /// The dof of component `c` at `node` (`node` for scalar spaces, where `c` must be 0).
    ///
    /// # Panics
    /// If `node >= num_nodes()` or `c >= space().components()` (the dof would be out of range,
    /// or, for a `c` too large, another node's).
    #[inline]
    pub fn dof(&self, node: usize, c: usize) -> usize {
        let nc = self.space.components();
        assert!(
            node < self.num_nodes && c < nc,
            "dof of node {node}, component {c}: the {} space has {} nodes and {nc} component(s)",
            self.space.name(),
            self.num_nodes
        );
        node * nc + c
    }
    /// The dofs of `cell` in local order (local vertex `a`, component `c` at position
    /// `a·components + c`).
    ///
    /// # Panics
    /// If `cell >= mesh.num_cells()`.
    pub fn cell_dofs(&self, mesh: &QuadMesh, cell: usize) -> Vec<usize> {
        let nc = self.space.components();
        mesh.cells()[cell]
            .iter()
            .flat_map(|&v| (0..nc).map(move |c| v * nc + c))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> QuadMesh {
        motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap()
    }

    #[test]
    fn dofs_are_node_major() {
        let (s, v) = (DofMap::scalar(&square()), DofMap::vector(&square()));
        assert_eq!((s.dof(0, 0), s.dof(8, 0)), (0, 8));
        assert_eq!((v.dof(0, 1), v.dof(4, 0), v.dof(8, 1)), (1, 8, 17));
    }

    /// `cell_dofs` lists, in local order, the dofs `dof(node, c)` of the cell's nodes: for the
    /// vector space `2·node, 2·node + 1` per node.
    #[test]
    fn cell_dofs_are_the_dofs_of_the_cells_nodes_in_local_order() {
        let m = square();
        let (s, v) = (DofMap::scalar(&m), DofMap::vector(&m));
        for cell in 0..m.num_cells() {
            let nodes = m.cells()[cell];
            assert_eq!(s.cell_dofs(&m, cell), nodes.to_vec());
            let expected: Vec<usize> = nodes
                .iter()
                .flat_map(|&n| [v.dof(n, 0), v.dof(n, 1)])
                .collect();
            assert_eq!(v.cell_dofs(&m, cell), expected);
        }
        // Cell 3 of the 2×2 square has nodes 4, 5, 8, 7 (counter-clockwise from its lower left).
        assert_eq!(m.cells()[3], [4, 5, 8, 7]);
        assert_eq!(v.cell_dofs(&m, 3), vec![8, 9, 10, 11, 16, 17, 14, 15]);
    }

    /// A component out of range used to be checked only by a debug assertion: in release
    /// `DofMap::scalar(&m).dof(0, 2)` returned 2, the dof of node 2.
    #[test]
    #[should_panic(expected = "dof of node 0, component 2")]
    fn a_component_out_of_range_panics() {
        DofMap::scalar(&square()).dof(0, 2);
    }

    #[test]
    #[should_panic(expected = "component 2: the vector space has 9 nodes and 2 component(s)")]
    fn a_vector_component_out_of_range_panics() {
        DofMap::vector(&square()).dof(3, 2);
    }

    /// Node 9 of a 9-node mesh: for the vector space dof 18, past the last (17).
    #[test]
    #[should_panic(expected = "dof of node 9, component 0")]
    fn a_node_out_of_range_panics() {
        DofMap::vector(&square()).dof(9, 0);
    }
}
