//! The quadrilateral mesh type: coordinates, reference coordinates, cells and the topology derived
//! from them once (edges, boundary edges, vertex-to-cell adjacency).

use nalgebra::{Point2, Vector2};

use crate::error::{MeshError, Result};
use crate::overlap::find_overlap;

/// Marker for "no cell" in [`QuadMesh::edge_cells`].
pub const NO_CELL: usize = usize::MAX;

/// A boundary edge: the local edge `local` (from local vertex `local` to `local + 1 mod 4`) of `cell`.
///
/// Its outward normal depends on the current coordinates; see [`QuadMesh::boundary_edge_normal`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundaryEdge {
    /// The cell that owns the edge.
    pub cell: usize,
    /// The local edge of that cell, 0..4.
    pub local: usize,
    /// The global edge index (into [`QuadMesh::edges`]).
    pub edge: usize,
    /// The two vertices, in the cell's counter-clockwise order (so the domain lies to the left).
    pub vertices: [usize; 2],
}

/// A 2D mesh of strictly convex quadrilaterals (no inverted, degenerate or non-convex cell: the
/// bilinear map of each has a positive Jacobian determinant at all four corners).
///
/// Conventions owned by this type:
/// - cells list their four vertices **counter-clockwise** (VTK `VTK_QUAD` order); local edge `k`
///   runs from local vertex `k` to local vertex `k + 1 mod 4`;
/// - the bilinear map of a cell is taken from the reference square `[0,1]²` with reference corners
///   `(0,0) (1,0) (1,1) (0,1)`; Jacobian determinants in this crate are those of that map;
/// - every vertex keeps its **reference** coordinates (the coordinates at construction), which
///   label material points when the nodes move;
/// - connectivity (cells, edges, boundary edges, adjacency) never changes after construction; only
///   the current coordinates move, and never so that a cell inverts.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadMesh {
    pub(crate) vertices: Vec<Point2<f64>>,
    pub(crate) reference: Vec<Point2<f64>>,
    pub(crate) cells: Vec<[usize; 4]>,
    pub(crate) topology: Topology,
    /// [`QuadMesh::connectivity_key`], computed once (the cells never change).
    pub(crate) key: u64,
}

/// A 64-bit hash of the vertex count and the cells in order (FNV-1a over their indices).
fn connectivity_key(num_vertices: usize, cells: &[[usize; 4]]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mix = |h: u64, x: usize| (h ^ x as u64).wrapping_mul(PRIME);
    let h = mix(0xcbf2_9ce4_8422_2325, num_vertices);
    let h = mix(h, cells.len());
    cells.iter().flatten().fold(h, |h, &v| mix(h, v))
}

/// Connectivity derived from the cells once.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Topology {
    /// Unique edges as vertex pairs.
    pub(crate) edges: Vec<[usize; 2]>,
    /// Edge of each local edge of each cell.
    pub(crate) cell_edges: Vec<[usize; 4]>,
    /// The one or two cells of each edge (`NO_CELL` for the missing neighbour of a boundary edge).
    pub(crate) edge_cells: Vec<[usize; 2]>,
    /// Boundary edges.
    pub(crate) boundary: Vec<BoundaryEdge>,
    /// CSR offsets of vertex-to-cell adjacency.
    pub(crate) vertex_cell_offsets: Vec<usize>,
    /// CSR entries of vertex-to-cell adjacency.
    pub(crate) vertex_cell_list: Vec<usize>,
    /// Whether each vertex lies on the boundary.
    pub(crate) on_boundary: Vec<bool>,
}

/// Relative threshold below which a corner Jacobian counts as degenerate: `det ≤ ε·d²`, with `d`
/// the cell's longest diagonal.
pub(crate) const DEGENERACY_TOLERANCE: f64 = 1e-12;

/// Signed corner Jacobian determinants of a quad: `det J` of the bilinear map from `[0,1]²` at
/// each corner, `(x_{k+1} − x_k) × (x_{k−1} − x_k)`. The determinant is affine in each reference
/// coordinate, so positive corner values mean a positive determinant everywhere in the cell.
#[inline]
pub fn corner_jacobians(p: &[Point2<f64>; 4]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (k, o) in out.iter_mut().enumerate() {
        let a = p[(k + 1) % 4] - p[k];
        let b = p[(k + 3) % 4] - p[k];
        *o = a.x * b.y - a.y * b.x;
    }
    out
}

/// Checks the corner Jacobians of one cell: returns `(corner, det)` of the smallest if the cell is
/// inverted or degenerate.
#[inline]
pub(crate) fn check_cell(p: &[Point2<f64>; 4]) -> Option<(usize, f64)> {
    let jac = corner_jacobians(p);
    let d2 = (p[2] - p[0])
        .norm_squared()
        .max((p[3] - p[1]).norm_squared());
    let mut worst = 0;
    for k in 1..4 {
        if jac[k] < jac[worst] {
            worst = k;
        }
    }
    // `is_gt` is false for NaN too, so NaN coordinates count as degenerate.
    let ok = jac[worst]
        .partial_cmp(&(DEGENERACY_TOLERANCE * d2))
        .is_some_and(|o| o.is_gt());
    if ok { None } else { Some((worst, jac[worst])) }
}

/// The lowest cell that is inverted or degenerate ([`check_cell`]) with its vertices placed at
/// `point(v)`, with the corner and determinant found there; in parallel with the `parallel`
/// feature (the result does not depend on it).
pub(crate) fn first_degenerate_cell(
    cells: &[[usize; 4]],
    point: impl Fn(usize) -> Point2<f64> + Sync,
) -> Option<(usize, usize, f64)> {
    let bad = |c: usize| -> Option<(usize, usize, f64)> {
        check_cell(&cells[c].map(&point)).map(|(corner, j)| (c, corner, j))
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        (0..cells.len()).into_par_iter().find_map_first(bad)
    }
    #[cfg(not(feature = "parallel"))]
    (0..cells.len()).find_map(bad)
}

impl QuadMesh {
    /// Builds a mesh from vertices and counter-clockwise cells, validating it completely.
    ///
    /// The reference coordinates are set to `vertices`.
    ///
    /// # Errors
    /// [`MeshError::Empty`], [`MeshError::VertexOutOfRange`], [`MeshError::NonFiniteVertex`],
    /// [`MeshError::RepeatedVertex`], [`MeshError::Clockwise`] (a cell whose corners are all
    /// negative), [`MeshError::DegenerateCell`], [`MeshError::DuplicateCell`],
    /// [`MeshError::NonManifoldEdge`], [`MeshError::NonManifoldVertex`],
    /// [`MeshError::UnusedVertex`], [`MeshError::Disconnected`], or, for a mesh that overlaps
    /// itself, [`MeshError::BoundaryIntersection`] or [`MeshError::Overlap`] (see
    /// [`QuadMesh::check_overlap`]).
    ///
    /// # Examples
    /// ```
    /// use motile_mesh::{QuadMesh, Point2};
    /// let v = vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(1.0, 1.0), Point2::new(0.0, 1.0)];
    /// let mesh = QuadMesh::new(v, vec![[0, 1, 2, 3]])?;
    /// assert_eq!(mesh.num_boundary_edges(), 4);
    /// # Ok::<(), motile_mesh::MeshError>(())
    /// ```
    pub fn new(vertices: Vec<Point2<f64>>, cells: Vec<[usize; 4]>) -> Result<Self> {
        validate_cells(&vertices, &cells, false)?;
        let topology = Topology::build(vertices.len(), &cells)?;
        if let Some(e) = find_overlap(&topology.boundary, &cells, |v| vertices[v]) {
            return Err(e);
        }
        Ok(Self {
            key: connectivity_key(vertices.len(), &cells),
            reference: vertices.clone(),
            vertices,
            cells,
            topology,
        })
    }

    /// Like [`QuadMesh::new`], but clockwise cells are reoriented instead of refused.
    ///
    /// Returns the mesh and the indices of the cells that were reversed (so a reader can warn).
    ///
    /// # Errors
    /// As [`QuadMesh::new`], except [`MeshError::Clockwise`].
    pub fn new_reorienting(
        vertices: Vec<Point2<f64>>,
        mut cells: Vec<[usize; 4]>,
    ) -> Result<(Self, Vec<usize>)> {
        validate_indices(&vertices, &cells)?;
        let mut reversed = Vec::new();
        for (c, cell) in cells.iter_mut().enumerate() {
            let p = cell.map(|v| vertices[v]);
            if corner_jacobians(&p).iter().all(|&j| j < 0.0) {
                cell.swap(1, 3);
                reversed.push(c);
            }
        }
        let mesh = Self::new(vertices, cells)?;
        Ok((mesh, reversed))
    }

    /// Builds a mesh from parts known to be valid (generators), with given reference coordinates.
    pub(crate) fn from_parts_unchecked(
        vertices: Vec<Point2<f64>>,
        reference: Vec<Point2<f64>>,
        cells: Vec<[usize; 4]>,
        topology: Topology,
    ) -> Self {
        debug_assert_eq!(vertices.len(), reference.len());
        debug_assert_eq!(cells.len(), topology.cell_edges.len());
        Self {
            key: connectivity_key(vertices.len(), &cells),
            vertices,
            reference,
            cells,
            topology,
        }
    }

    /// A 64-bit key of the connectivity: the vertex count and the cells, in order. It does not
    /// change when the nodes move, and two meshes with the same cells (a clone, the same file
    /// read twice) have the same key. Objects built for one mesh's connectivity (assemblers,
    /// loads, ALE movers) compare it to refuse a mesh that only has the same size.
    pub fn connectivity_key(&self) -> u64 {
        self.key
    }

    /// Checks that the mesh does not overlap itself at its current coordinates: no two boundary
    /// edges meet except consecutive ones at their common vertex, and no point of the plane is
    /// covered by the cells more than once (a mesh winding twice round a point, or folded over
    /// itself). A boundary that only touches itself is refused too, so a domain with a slit of
    /// zero width (a crack whose two faces have nodes at the same points, as deal.II's
    /// `hyper_cube_slit`) is not a valid `QuadMesh`. [`QuadMesh::new`], refinement and node
    /// motion ([`QuadMesh::advance`]) check this; the generators build meshes that pass it. Exact orientation predicates, about linear time in
    /// the number of boundary edges.
    ///
    /// # Errors
    /// [`MeshError::BoundaryIntersection`] naming two boundary edges that meet, or
    /// [`MeshError::Overlap`] naming a boundary edge next to which the cells cover the plane
    /// more than once.
    ///
    /// # Examples
    /// ```
    /// use motile_mesh::disk;
    /// disk([0.0, 0.0].into(), 1.0, 3)?.check_overlap()?;
    /// # Ok::<(), motile_mesh::MeshError>(())
    /// ```
    pub fn check_overlap(&self) -> Result<()> {
        match find_overlap(&self.topology.boundary, &self.cells, |v| self.vertices[v]) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Replaces the reference coordinates (labels of material points).
    ///
    /// # Errors
    /// [`MeshError::LengthMismatch`] if `reference` does not have one point per vertex, and
    /// [`MeshError::NonFiniteVertex`] for a non-finite point.
    pub fn set_reference(&mut self, reference: Vec<Point2<f64>>) -> Result<()> {
        if reference.len() != self.vertices.len() {
            return Err(MeshError::LengthMismatch {
                what: "reference coordinates",
                found: reference.len(),
                expected: self.vertices.len(),
            });
        }
        if let Some(v) = reference
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(MeshError::NonFiniteVertex { vertex: v });
        }
        self.reference = reference;
        Ok(())
    }

    /// Makes the current coordinates the reference coordinates.
    pub fn reset_reference(&mut self) {
        self.reference.clone_from(&self.vertices);
    }

    /// Number of cells.
    #[inline]
    pub fn num_cells(&self) -> usize {
        self.cells.len()
    }
    /// Number of vertices (nodes).
    #[inline]
    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }
    /// Number of unique edges.
    #[inline]
    pub fn num_edges(&self) -> usize {
        self.topology.edges.len()
    }
    /// Number of boundary edges.
    #[inline]
    pub fn num_boundary_edges(&self) -> usize {
        self.topology.boundary.len()
    }
    /// Current vertex coordinates xⁿ.
    #[inline]
    pub fn vertices(&self) -> &[Point2<f64>] {
        &self.vertices
    }
    /// Reference (initial) vertex coordinates, the labels of material points.
    #[inline]
    pub fn reference_vertices(&self) -> &[Point2<f64>] {
        &self.reference
    }
    /// Cells as counter-clockwise vertex quadruples.
    #[inline]
    pub fn cells(&self) -> &[[usize; 4]] {
        &self.cells
    }
    /// Current coordinates of the corners of `cell`.
    ///
    /// # Panics
    /// If `cell >= num_cells()`.
    #[inline]
    pub fn cell_points(&self, cell: usize) -> [Point2<f64>; 4] {
        self.cells[cell].map(|v| self.vertices[v])
    }
    /// Unique edges as vertex pairs.
    #[inline]
    pub fn edges(&self) -> &[[usize; 2]] {
        &self.topology.edges
    }
    /// The global edge of each local edge of each cell.
    #[inline]
    pub fn cell_edges(&self) -> &[[usize; 4]] {
        &self.topology.cell_edges
    }
    /// The one or two cells of each edge; the second is [`NO_CELL`] for a boundary edge.
    #[inline]
    pub fn edge_cells(&self) -> &[[usize; 2]] {
        &self.topology.edge_cells
    }
    /// Boundary edges, as closed loops: the edges of each loop are consecutive and in order
    /// (the domain to their left). For meshes made by refinement of the disk they run once
    /// around the circle, counter-clockwise.
    #[inline]
    pub fn boundary_edges(&self) -> &[BoundaryEdge] {
        &self.topology.boundary
    }
    /// Whether a vertex lies on the boundary.
    ///
    /// # Panics
    /// If `vertex >= num_vertices()`.
    #[inline]
    pub fn is_boundary_vertex(&self, vertex: usize) -> bool {
        self.topology.on_boundary[vertex]
    }
    /// The boundary flag of every vertex.
    #[inline]
    pub fn boundary_vertex_flags(&self) -> &[bool] {
        &self.topology.on_boundary
    }
    /// The cells that contain `vertex`, in increasing order.
    ///
    /// # Panics
    /// If `vertex >= num_vertices()`.
    #[inline]
    pub fn vertex_cells(&self, vertex: usize) -> &[usize] {
        let t = &self.topology;
        &t.vertex_cell_list[t.vertex_cell_offsets[vertex]..t.vertex_cell_offsets[vertex + 1]]
    }
    /// Outward unit normal of boundary edge `i` (index into [`QuadMesh::boundary_edges`]) on the
    /// current coordinates (thesis 3.2.131).
    ///
    /// # Panics
    /// If `i >= num_boundary_edges()`.
    #[inline]
    pub fn boundary_edge_normal(&self, i: usize) -> Vector2<f64> {
        let [a, b] = self.topology.boundary[i].vertices;
        let t = self.vertices[b] - self.vertices[a];
        Vector2::new(t.y, -t.x) / t.norm()
    }
    /// Length of boundary edge `i` on the current coordinates.
    ///
    /// # Panics
    /// If `i >= num_boundary_edges()`.
    #[inline]
    pub fn boundary_edge_length(&self, i: usize) -> f64 {
        let [a, b] = self.topology.boundary[i].vertices;
        (self.vertices[b] - self.vertices[a]).norm()
    }
}

fn validate_indices(vertices: &[Point2<f64>], cells: &[[usize; 4]]) -> Result<()> {
    if cells.is_empty() {
        return Err(MeshError::Empty);
    }
    if let Some(v) = vertices
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite()))
    {
        return Err(MeshError::NonFiniteVertex { vertex: v });
    }
    let n = vertices.len();
    for (c, cell) in cells.iter().enumerate() {
        for (k, &v) in cell.iter().enumerate() {
            if v >= n {
                return Err(MeshError::VertexOutOfRange {
                    cell: c,
                    vertex: v,
                    num_vertices: n,
                });
            }
            if cell[..k].contains(&v) {
                return Err(MeshError::RepeatedVertex { cell: c, vertex: v });
            }
        }
    }
    Ok(())
}

fn validate_cells(vertices: &[Point2<f64>], cells: &[[usize; 4]], _reoriented: bool) -> Result<()> {
    validate_indices(vertices, cells)?;
    for (c, cell) in cells.iter().enumerate() {
        let p = cell.map(|v| vertices[v]);
        if corner_jacobians(&p).iter().all(|&j| j < 0.0) {
            return Err(MeshError::Clockwise { cell: c });
        }
        if let Some((corner, jacobian)) = check_cell(&p) {
            return Err(MeshError::DegenerateCell {
                cell: c,
                corner,
                jacobian,
            });
        }
    }
    // Duplicates: the same vertex set.
    let mut keys: Vec<([usize; 4], usize)> = cells
        .iter()
        .enumerate()
        .map(|(c, cell)| {
            let mut s = *cell;
            s.sort_unstable();
            (s, c)
        })
        .collect();
    keys.sort_unstable();
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(MeshError::DuplicateCell {
                first: w[0].1,
                second: w[1].1,
            });
        }
    }
    let mut used = vec![false; vertices.len()];
    for cell in cells {
        for &v in cell {
            used[v] = true;
        }
    }
    if let Some(v) = used.iter().position(|u| !u) {
        return Err(MeshError::UnusedVertex { vertex: v });
    }
    Ok(())
}

impl Topology {
    /// Builds edges, boundary and adjacency from valid cells (indices in range, no repeats).
    pub(crate) fn build(num_vertices: usize, cells: &[[usize; 4]]) -> Result<Self> {
        // (min, max, cell, local), sorted: the occurrences of each edge are adjacent.
        let mut keys: Vec<(usize, usize, usize, usize)> = Vec::with_capacity(4 * cells.len());
        for (c, cell) in cells.iter().enumerate() {
            for k in 0..4 {
                let (a, b) = (cell[k], cell[(k + 1) % 4]);
                keys.push((a.min(b), a.max(b), c, k));
            }
        }
        keys.sort_unstable();
        let mut edges = Vec::with_capacity(2 * cells.len() + 4);
        let mut edge_cells = Vec::with_capacity(2 * cells.len() + 4);
        let mut cell_edges = vec![[0usize; 4]; cells.len()];
        let mut i = 0;
        while i < keys.len() {
            let mut j = i + 1;
            while j < keys.len() && keys[j].0 == keys[i].0 && keys[j].1 == keys[i].1 {
                j += 1;
            }
            let (a, b, c0, k0) = keys[i];
            let e = edges.len();
            let first = [cells[c0][k0], cells[c0][(k0 + 1) % 4]];
            match j - i {
                1 => edge_cells.push([c0, NO_CELL]),
                2 => {
                    let (_, _, c1, k1) = keys[i + 1];
                    // Counter-clockwise neighbours traverse a shared edge in opposite directions.
                    if cells[c1][k1] != first[1] {
                        return Err(MeshError::NonManifoldEdge {
                            a,
                            b,
                            cells: vec![c0, c1],
                        });
                    }
                    edge_cells.push([c0, c1]);
                }
                _ => {
                    return Err(MeshError::NonManifoldEdge {
                        a,
                        b,
                        cells: keys[i..j].iter().map(|t| t.2).collect(),
                    });
                }
            }
            for t in &keys[i..j] {
                cell_edges[t.2][t.3] = e;
            }
            edges.push(first);
            i = j;
        }
        let topo = Self::from_edges(num_vertices, cells, edges, cell_edges, edge_cells)?;
        topo.check_connected(cells.len())?;
        Ok(topo)
    }

    /// Completes a topology from edges, their cells and the cell-edge map (linear time).
    pub(crate) fn from_edges(
        num_vertices: usize,
        cells: &[[usize; 4]],
        edges: Vec<[usize; 2]>,
        cell_edges: Vec<[usize; 4]>,
        edge_cells: Vec<[usize; 2]>,
    ) -> Result<Self> {
        let mut boundary = Vec::new();
        for (c, ce) in cell_edges.iter().enumerate() {
            for (k, &e) in ce.iter().enumerate() {
                if edge_cells[e][1] == NO_CELL {
                    boundary.push(BoundaryEdge {
                        cell: c,
                        local: k,
                        edge: e,
                        vertices: [cells[c][k], cells[c][(k + 1) % 4]],
                    });
                }
            }
        }
        let boundary = order_boundary(num_vertices, boundary)?;
        let mut on_boundary = vec![false; num_vertices];
        for b in &boundary {
            on_boundary[b.vertices[0]] = true;
            on_boundary[b.vertices[1]] = true;
        }
        let (vertex_cell_offsets, vertex_cell_list) = vertex_cells_csr(num_vertices, cells);
        Ok(Self {
            edges,
            cell_edges,
            edge_cells,
            boundary,
            vertex_cell_offsets,
            vertex_cell_list,
            on_boundary,
        })
    }

    fn check_connected(&self, num_cells: usize) -> Result<()> {
        // Union-find over cells through shared edges.
        let mut parent: Vec<usize> = (0..num_cells).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for ec in &self.edge_cells {
            if ec[1] != NO_CELL {
                let (a, b) = (find(&mut parent, ec[0]), find(&mut parent, ec[1]));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let root0 = find(&mut parent, 0);
        let mut components = 0;
        let mut outside = None;
        for c in 0..num_cells {
            let r = find(&mut parent, c);
            if r == c {
                components += 1;
            }
            if r != root0 && outside.is_none() {
                outside = Some(c);
            }
        }
        match outside {
            Some(cell) => Err(MeshError::Disconnected { components, cell }),
            None => Ok(()),
        }
    }
}

/// Orders boundary edges into closed loops (each loop counter-clockwise around the domain), the
/// loops in order of their first edge. Fails on a boundary vertex with other than two edges.
fn order_boundary(num_vertices: usize, boundary: Vec<BoundaryEdge>) -> Result<Vec<BoundaryEdge>> {
    // Each boundary vertex starts exactly one boundary edge and ends exactly one.
    let mut starts = vec![usize::MAX; num_vertices];
    let mut count = vec![0u8; num_vertices];
    for (i, b) in boundary.iter().enumerate() {
        let [a, e] = b.vertices;
        count[a] = count[a].saturating_add(1);
        count[e] = count[e].saturating_add(1);
        if starts[a] != usize::MAX {
            return Err(MeshError::NonManifoldVertex {
                vertex: a,
                count: count_at(&boundary, a),
            });
        }
        starts[a] = i;
    }
    if let Some(v) = count.iter().position(|&c| c != 0 && c != 2) {
        return Err(MeshError::NonManifoldVertex {
            vertex: v,
            count: count_at(&boundary, v),
        });
    }
    let mut done = vec![false; boundary.len()];
    let mut ordered = Vec::with_capacity(boundary.len());
    for first in 0..boundary.len() {
        let mut i = first;
        while !done[i] {
            done[i] = true;
            ordered.push(boundary[i]);
            i = starts[boundary[i].vertices[1]];
        }
    }
    Ok(ordered)
}

fn count_at(boundary: &[BoundaryEdge], v: usize) -> usize {
    boundary.iter().filter(|b| b.vertices.contains(&v)).count()
}

pub(crate) fn vertex_cells_csr(
    num_vertices: usize,
    cells: &[[usize; 4]],
) -> (Vec<usize>, Vec<usize>) {
    let mut offsets = vec![0usize; num_vertices + 1];
    for cell in cells {
        for &v in cell {
            offsets[v + 1] += 1;
        }
    }
    for i in 0..num_vertices {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut list = vec![0usize; offsets[num_vertices]];
    for (c, cell) in cells.iter().enumerate() {
        for &v in cell {
            list[fill[v]] = c;
            fill[v] += 1;
        }
    }
    (offsets, list)
}
