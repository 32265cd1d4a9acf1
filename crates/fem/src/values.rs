//! The per-cell and per-edge evaluation context (deal.II's `FEValues` / `FEFaceValues`).
//!
//! On a cell with corners `x_k` the isoparametric map is `x(ξ) = Σ_k x_k φ_k(ξ)` with Jacobian
//! `J(ξ) = Σ_k x_k ⊗ ∇_ξ φ_k(ξ)`, evaluated at **every** quadrature point. Physical gradients are
//! `∇φ_k = J⁻ᵀ ∇_ξ φ_k`, and the quadrature weight of the physical point is `JxW = w_q det J`.
//! A determinant `≤ 0` (or NaN) is [`FemError::DegenerateCell`].
//!
//! Kernels see one quadrature point through a [`QPoint`] (cells) or an [`EdgePoint`] (boundary
//! edges) and the trial and test functions as [`ShapeFn`] (scalar) or [`VecShapeFn`] (2-vector).
//! [`CellValues`] and [`EdgeValues`] give the same data cell by cell for code outside an
//! assembler.

use motile_mesh::QuadMesh;
use nalgebra::{Matrix2, Point2, Vector2};

use crate::element::{Q1Quad, ReferenceElement, Tabulation};
use crate::error::{FemError, Result};
use crate::quadrature::{EdgeRule, QuadratureRule};

/// A scalar shape function at a quadrature point: its value and physical gradient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeFn {
    /// `φ(x_q)`.
    pub value: f64,
    /// `∇φ(x_q)` (physical).
    pub grad: Vector2<f64>,
}

/// A vector shape function `φ_a e_c` at a quadrature point.
///
/// `grad[(r, d)] = ∂(φ_a e_c)_r / ∂x_d`, i.e. row `c` holds `∇φ_a` and the other row is zero
/// (the convention `(∇β)_{rd} = ∂β_r/∂x_d`, so `∇·β` is the trace).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VecShapeFn {
    /// The value, `φ_a e_c`.
    pub value: Vector2<f64>,
    /// The gradient, `e_c ⊗ ∇φ_a`.
    pub grad: Matrix2<f64>,
}

impl VecShapeFn {
    /// The divergence `∇·(φ_a e_c) = ∂φ_a/∂x_c`.
    #[inline]
    pub fn div(&self) -> f64 {
        self.grad.trace()
    }
}

/// `x > 0`, false for NaN: the test every Jacobian determinant and edge length must pass.
#[inline(always)]
pub(crate) fn positive(x: f64) -> bool {
    x > 0.0
}

/// The Jacobian `[j00, j01, j10, j11]` at one point, from the corners and the reference
/// gradients there.
#[inline(always)]
fn jacobian(p: &[Point2<f64>; 4], g: &[Vector2<f64>; 4]) -> [f64; 4] {
    let (mut j00, mut j01, mut j10, mut j11) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..4 {
        j00 += p[k].x * g[k].x;
        j01 += p[k].x * g[k].y;
        j10 += p[k].y * g[k].x;
        j11 += p[k].y * g[k].y;
    }
    [j00, j01, j10, j11]
}

/// Jacobian determinant and physical gradients at one point, from the corners and the
/// reference gradients there.
#[inline(always)]
pub(crate) fn map_gradients(
    p: &[Point2<f64>; 4],
    g: &[Vector2<f64>; 4],
) -> (f64, [Vector2<f64>; 4]) {
    let [j00, j01, j10, j11] = jacobian(p, g);
    let det = j00 * j11 - j01 * j10;
    let inv = 1.0 / det;
    // ∇φ = J⁻ᵀ ∇_ξ φ with J = [[j00, j01], [j10, j11]].
    let grads =
        g.map(|g| Vector2::new((j11 * g.x - j10 * g.y) * inv, (j00 * g.y - j01 * g.x) * inv));
    (det, grads)
}

/// Current coordinates, reference coordinates and cells of a mesh.
pub(crate) type Geometry<'a> = (&'a [Point2<f64>], &'a [Point2<f64>], &'a [[usize; 4]]);

/// Runs `f(qp)` at every quadrature point of cell `c` (current coordinates `x`, reference
/// coordinates `reference`, cells `cells`): the one loop behind cell assembly and functionals.
/// Returns `(point, det)` of the first point with `det J ≤ 0` (or NaN), where it stops.
#[inline(always)]
pub(crate) fn for_cell_points(
    (x, reference, cells): Geometry<'_>,
    tab: &Tabulation<4>,
    c: usize,
    mut f: impl FnMut(&QPoint<'_>),
) -> Option<(usize, f64)> {
    let nodes = &cells[c];
    let corners = nodes.map(|v| x[v]);
    for q in 0..tab.len() {
        let (det, grads) = map_gradients(&corners, &tab.ref_grads[q]);
        if !positive(det) {
            return Some((q, det));
        }
        f(&QPoint {
            cell: c,
            index: q,
            xi: tab.points[q],
            jxw: tab.weights[q] * det,
            values: &tab.values[q],
            grads: &grads,
            corners: &corners,
            nodes,
            reference,
        });
    }
    None
}

/// Shared field evaluation of [`QPoint`] and [`EdgePoint`].
macro_rules! field_methods {
    () => {
        /// The shape function of local vertex `k` (0..4) here.
        ///
        /// # Panics
        /// If `k >= 4`.
        #[inline]
        pub fn shape(&self, k: usize) -> ShapeFn {
            ShapeFn {
                value: self.values[k],
                grad: self.grads[k],
            }
        }
        /// The four shape-function values here.
        #[inline]
        pub fn shape_values(&self) -> &[f64; 4] {
            self.values
        }
        /// The four physical shape gradients here.
        #[inline]
        pub fn shape_grads(&self) -> &[Vector2<f64>; 4] {
            self.grads
        }
        /// The global vertices (nodes) of the cell.
        #[inline]
        pub fn nodes(&self) -> &[usize; 4] {
            self.nodes
        }
        /// The mapped (current, physical) point `x = Σ x_k φ_k`.
        #[inline]
        pub fn x(&self) -> Point2<f64> {
            let v = self.values;
            let p = self.corners;
            Point2::from(
                p[0].coords * v[0] + p[1].coords * v[1] + p[2].coords * v[2] + p[3].coords * v[3],
            )
        }
        /// The material (reference) point: the same combination of the nodes' reference
        /// coordinates ([`QuadMesh::reference_vertices`]).
        #[inline]
        pub fn x_ref(&self) -> Point2<f64> {
            let v = self.values;
            let n = self.nodes;
            let r = self.reference;
            Point2::from(
                r[n[0]].coords * v[0]
                    + r[n[1]].coords * v[1]
                    + r[n[2]].coords * v[2]
                    + r[n[3]].coords * v[3],
            )
        }
        /// The value here of a nodal scalar field (one entry per mesh node).
        ///
        /// A field of another length (another mesh's, or a vector field's two entries per
        /// node) gives NaN, so the assembly refuses the kernel's value as non-finite, naming
        /// the first cell ([`crate::FemError::NonFinite`]): never a panic, nor values read from
        /// the wrong entries. Checking the length before assembling, as the field forms of
        /// [`crate::forms`] do, gives the clearer error.
        ///
        /// The guard is a comparison and selects, not a branch: the node indices are clamped to
        /// the field, and read through `get` (NaN past the end, for a field shorter than one
        /// node's entries), so nothing is read out of bounds whatever its length. Under
        /// callgrind (`motile bench biochemical --steps 100`, one thread) an early `return` for
        /// the empty field alone added 17 % to the whole run's instructions (and an early
        /// `return` on the length 7 % to the assembly of a field form); the selects and `get`
        /// add 0.4 %.
        #[inline(always)]
        pub fn value_of(&self, field: &[f64]) -> f64 {
            let (n, ok) = self.clamped(field.len(), 1);
            let v = self.values;
            let at = |k: usize| *field.get(n[k]).unwrap_or(&f64::NAN);
            let x = at(0) * v[0] + at(1) * v[1] + at(2) * v[2] + at(3) * v[3];
            if ok { x } else { f64::NAN }
        }
        /// The physical gradient here of a nodal scalar field; NaN for a field of another
        /// length (as [`Self::value_of`]).
        #[inline(always)]
        pub fn grad_of(&self, field: &[f64]) -> Vector2<f64> {
            let (n, ok) = self.clamped(field.len(), 1);
            let g = self.grads;
            let at = |k: usize| *field.get(n[k]).unwrap_or(&f64::NAN);
            let x = g[0] * at(0) + g[1] * at(1) + g[2] * at(2) + g[3] * at(3);
            if ok { x } else { Vector2::repeat(f64::NAN) }
        }
        /// The value here of an interleaved vector field (`field[2·node + c]`, the vector dof
        /// ordering): twice as many entries as mesh nodes; NaN for another length (as
        /// [`Self::value_of`]).
        #[inline(always)]
        pub fn vector_value_of(&self, field: &[f64]) -> Vector2<f64> {
            let (n, ok) = self.clamped(field.len(), 2);
            let v = self.values;
            let mut s = Vector2::zeros();
            let at = |i: usize| *field.get(i).unwrap_or(&f64::NAN);
            for k in 0..4 {
                s += Vector2::new(at(n[k]), at(n[k] + 1)) * v[k];
            }
            if ok { s } else { Vector2::repeat(f64::NAN) }
        }
        /// The gradient here of an interleaved vector field, `(∇β)_{rd} = ∂β_r/∂x_d`; NaN
        /// for a field of another length than twice the mesh nodes (as
        /// [`Self::vector_value_of`]).
        #[inline(always)]
        pub fn vector_grad_of(&self, field: &[f64]) -> Matrix2<f64> {
            let (n, ok) = self.clamped(field.len(), 2);
            let g = self.grads;
            let mut s = Matrix2::zeros();
            let at = |i: usize| *field.get(i).unwrap_or(&f64::NAN);
            for k in 0..4 {
                s += Vector2::new(at(n[k]), at(n[k] + 1)) * g[k].transpose();
            }
            if ok { s } else { Matrix2::repeat(f64::NAN) }
        }
        /// The value here of a nodal field of 2-vectors (one `Vector2` per node); NaN for a
        /// field of another length (as [`Self::value_of`]).
        #[inline(always)]
        pub fn point_value_of(&self, field: &[Vector2<f64>]) -> Vector2<f64> {
            let (n, ok) = self.clamped(field.len(), 1);
            let v = self.values;
            const NAN: Vector2<f64> = Vector2::new(f64::NAN, f64::NAN);
            let at = |k: usize| *field.get(n[k]).unwrap_or(&NAN);
            let x = at(0) * v[0] + at(1) * v[1] + at(2) * v[2] + at(3) * v[3];
            if ok { x } else { NAN }
        }
        /// The first entries of the cell's nodes in a nodal field of `len` entries, `per_node`
        /// per node, clamped so that the `per_node` entries from each are in the field
        /// whenever it has at least `per_node` entries (shorter ones are read through `get`,
        /// as NaN), and whether `len` is the mesh's node count times `per_node` (else the
        /// values read are not the nodes').
        #[inline(always)]
        fn clamped(&self, len: usize, per_node: usize) -> ([usize; 4], bool) {
            let last = len.saturating_sub(per_node);
            (
                self.nodes.map(|i| (per_node * i).min(last)),
                len == per_node * self.reference.len(),
            )
        }
    };
}

/// One quadrature point of a cell, as a kernel sees it.
///
/// The assembler multiplies the kernel by [`QPoint::jxw`]; kernels use the point only for
/// coefficients (`q.value_of(&rho)`, `q.x()`, `q.x_ref()`, …).
#[derive(Debug, Clone, Copy)]
pub struct QPoint<'a> {
    /// The cell.
    pub cell: usize,
    /// Index of the point in the quadrature rule.
    pub index: usize,
    /// The reference point `ξ_q` in `[0, 1]²`.
    pub xi: Point2<f64>,
    /// `w_q det J(ξ_q)`.
    pub jxw: f64,
    pub(crate) values: &'a [f64; 4],
    pub(crate) grads: &'a [Vector2<f64>; 4],
    pub(crate) corners: &'a [Point2<f64>; 4],
    pub(crate) nodes: &'a [usize; 4],
    pub(crate) reference: &'a [Point2<f64>],
}

impl QPoint<'_> {
    field_methods!();
}

/// One quadrature point of a boundary edge, as a boundary kernel sees it.
///
/// Shape functions are those of the owning cell restricted to the edge (the two not on the edge
/// vanish there, but their gradients do not).
#[derive(Debug, Clone, Copy)]
pub struct EdgePoint<'a> {
    /// Index of the boundary edge (into [`QuadMesh::boundary_edges`]).
    pub edge: usize,
    /// The cell that owns the edge.
    pub cell: usize,
    /// The local edge of that cell (from local vertex `local` to `local + 1 mod 4`).
    pub local: usize,
    /// Index of the point in the edge rule.
    pub index: usize,
    /// Position along the edge, `0` at its first vertex and `1` at its second.
    pub t: f64,
    /// The reference point in `[0, 1]²` (on the boundary of the square).
    pub xi: Point2<f64>,
    /// `w_q · |edge|` (edges are straight).
    pub jxw: f64,
    /// The outward unit normal of the edge.
    pub normal: Vector2<f64>,
    pub(crate) values: &'a [f64; 4],
    pub(crate) grads: &'a [Vector2<f64>; 4],
    pub(crate) corners: &'a [Point2<f64>; 4],
    pub(crate) nodes: &'a [usize; 4],
    pub(crate) reference: &'a [Point2<f64>],
}

impl EdgePoint<'_> {
    field_methods!();
}

/// The reference point at parameter `t` of local edge `k` of `[0, 1]²`.
#[inline]
pub(crate) fn edge_reference_point(k: usize, t: f64) -> Point2<f64> {
    match k {
        0 => Point2::new(t, 0.0),
        1 => Point2::new(1.0, t),
        2 => Point2::new(1.0 - t, 1.0),
        _ => Point2::new(0.0, 1.0 - t),
    }
}

/// Q1 tabulated on the four local edges of the reference square for an edge rule.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct EdgeTabulation {
    pub(crate) t: Vec<f64>,
    pub(crate) weights: Vec<f64>,
    /// One tabulation per local edge.
    pub(crate) edges: [Tabulation<4>; 4],
}

impl EdgeTabulation {
    pub(crate) fn new(rule: &EdgeRule) -> Self {
        let tab = |k: usize| {
            let points: Vec<Point2<f64>> = rule
                .points()
                .iter()
                .map(|&t| edge_reference_point(k, t))
                .collect();
            Tabulation {
                values: points.iter().map(|p| Q1Quad.values(p)).collect(),
                ref_grads: points.iter().map(|p| Q1Quad.gradients(p)).collect(),
                weights: rule.weights().to_vec(),
                points,
            }
        };
        Self {
            t: rule.points().to_vec(),
            weights: rule.weights().to_vec(),
            edges: [tab(0), tab(1), tab(2), tab(3)],
        }
    }
}

/// Per-cell evaluation context of Q1 on a mesh, like deal.II's `FEValues`: re-initialised on a
/// cell, it holds `JxW`, shape values and physical gradients at every point of its rule.
///
/// # Examples
/// ```
/// use motile_fem::{CellValues, QuadratureRule};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 1, 1)?;
/// let mut cv = CellValues::new(&QuadratureRule::gauss(2)?);
/// cv.reinit(&mesh, 0)?;
/// let area: f64 = (0..cv.len()).map(|q| cv.jxw(q)).sum();
/// assert!((area - 2.0).abs() < 1e-15);
/// let x: Vec<f64> = mesh.vertices().iter().map(|p| p.x).collect();
/// assert!((cv.point(&mesh, 0).grad_of(&x).x - 1.0).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct CellValues {
    tab: Tabulation<4>,
    cell: usize,
    nodes: [usize; 4],
    corners: [Point2<f64>; 4],
    jxw: Vec<f64>,
    grads: Vec<[Vector2<f64>; 4]>,
}

impl CellValues {
    /// A context for Q1 with the given rule (not yet on a cell: call [`CellValues::reinit`]).
    pub fn new(rule: &QuadratureRule) -> Self {
        let tab = Tabulation::new(&Q1Quad, rule);
        let n = tab.len();
        Self {
            tab,
            cell: 0,
            nodes: [0; 4],
            corners: [Point2::origin(); 4],
            jxw: vec![0.0; n],
            grads: vec![[Vector2::zeros(); 4]; n],
        }
    }

    /// Evaluates the map of `cell` of `mesh` (current coordinates) at every point.
    ///
    /// # Errors
    /// [`FemError::DegenerateCell`] if `det J ≤ 0` at a point; the context is then invalid
    /// until the next successful `reinit`.
    ///
    /// # Panics
    /// If `cell >= mesh.num_cells()`.
    pub fn reinit(&mut self, mesh: &QuadMesh, cell: usize) -> Result<()> {
        self.cell = cell;
        self.nodes = mesh.cells()[cell];
        self.corners = mesh.cell_points(cell);
        for q in 0..self.tab.len() {
            let (det, g) = map_gradients(&self.corners, &self.tab.ref_grads[q]);
            if !positive(det) {
                return Err(FemError::DegenerateCell {
                    cell,
                    point: q,
                    jacobian: det,
                });
            }
            self.jxw[q] = self.tab.weights[q] * det;
            self.grads[q] = g;
        }
        Ok(())
    }
    /// Number of quadrature points.
    pub fn len(&self) -> usize {
        self.jxw.len()
    }
    /// Whether the rule has no points.
    pub fn is_empty(&self) -> bool {
        self.jxw.is_empty()
    }
    /// The cell of the last `reinit`.
    pub fn cell(&self) -> usize {
        self.cell
    }
    /// `w_q det J` at point `q`.
    pub fn jxw(&self, q: usize) -> f64 {
        self.jxw[q]
    }
    /// `φ_k` at point `q`.
    pub fn shape_value(&self, k: usize, q: usize) -> f64 {
        self.tab.values[q][k]
    }
    /// The physical gradient `∇φ_k` at point `q`.
    pub fn shape_grad(&self, k: usize, q: usize) -> Vector2<f64> {
        self.grads[q][k]
    }
    /// Point `q` as a kernel sees it (mapped point, material point, field values, …).
    ///
    /// `mesh` must be the mesh of the last `reinit` (it supplies the reference coordinates,
    /// and the number of nodes the point's field accessors expect: see [`QPoint::value_of`]).
    ///
    /// # Panics
    /// If `q >= self.len()`.
    pub fn point<'a>(&'a self, mesh: &'a QuadMesh, q: usize) -> QPoint<'a> {
        QPoint {
            cell: self.cell,
            index: q,
            xi: self.tab.points[q],
            jxw: self.jxw[q],
            values: &self.tab.values[q],
            grads: &self.grads[q],
            corners: &self.corners,
            nodes: &self.nodes,
            reference: mesh.reference_vertices(),
        }
    }
}

/// Per-boundary-edge evaluation context (deal.II's `FEFaceValues`): `JxW`, outward normal and the
/// owning cell's shape functions at the points of an edge rule.
///
/// # Examples
/// ```
/// use motile_fem::{EdgeRule, EdgeValues};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 1, 1)?;
/// let mut ev = EdgeValues::new(&EdgeRule::gauss(2)?);
/// let perimeter: f64 = (0..mesh.num_boundary_edges())
///     .map(|e| { ev.reinit(&mesh, e).unwrap(); (0..ev.len()).map(|q| ev.jxw(q)).sum::<f64>() })
///     .sum();
/// assert!((perimeter - 6.0).abs() < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct EdgeValues {
    tab: EdgeTabulation,
    edge: usize,
    cell: usize,
    local: usize,
    normal: Vector2<f64>,
    nodes: [usize; 4],
    corners: [Point2<f64>; 4],
    jxw: Vec<f64>,
    grads: Vec<[Vector2<f64>; 4]>,
}

impl EdgeValues {
    /// A context for Q1 with the given edge rule.
    pub fn new(rule: &EdgeRule) -> Self {
        let n = rule.len();
        Self {
            tab: EdgeTabulation::new(rule),
            edge: 0,
            cell: 0,
            local: 0,
            normal: Vector2::zeros(),
            nodes: [0; 4],
            corners: [Point2::origin(); 4],
            jxw: vec![0.0; n],
            grads: vec![[Vector2::zeros(); 4]; n],
        }
    }

    /// Evaluates boundary edge `edge` (index into [`QuadMesh::boundary_edges`]).
    ///
    /// # Errors
    /// [`FemError::DegenerateEdge`] for an edge of zero length, [`FemError::DegenerateCell`] if
    /// the owning cell's map is degenerate at an edge point.
    ///
    /// # Panics
    /// If `edge >= mesh.num_boundary_edges()`.
    pub fn reinit(&mut self, mesh: &QuadMesh, edge: usize) -> Result<()> {
        let be = mesh.boundary_edges()[edge];
        self.edge = edge;
        self.cell = be.cell;
        self.local = be.local;
        self.nodes = mesh.cells()[be.cell];
        self.corners = mesh.cell_points(be.cell);
        let len = mesh.boundary_edge_length(edge);
        if !positive(len) {
            return Err(FemError::DegenerateEdge {
                edge,
                cell: be.cell,
            });
        }
        self.normal = mesh.boundary_edge_normal(edge);
        let tab = &self.tab.edges[be.local];
        for q in 0..tab.len() {
            let (det, g) = map_gradients(&self.corners, &tab.ref_grads[q]);
            if !positive(det) {
                return Err(FemError::DegenerateCell {
                    cell: be.cell,
                    point: q,
                    jacobian: det,
                });
            }
            self.jxw[q] = tab.weights[q] * len;
            self.grads[q] = g;
        }
        Ok(())
    }
    /// Number of quadrature points.
    pub fn len(&self) -> usize {
        self.jxw.len()
    }
    /// Whether the rule has no points.
    pub fn is_empty(&self) -> bool {
        self.jxw.is_empty()
    }
    /// `w_q · |edge|` at point `q`.
    pub fn jxw(&self, q: usize) -> f64 {
        self.jxw[q]
    }
    /// The outward unit normal of the edge.
    pub fn normal(&self) -> Vector2<f64> {
        self.normal
    }
    /// Point `q` as a boundary kernel sees it.
    ///
    /// `mesh` must be the mesh of the last `reinit`.
    pub fn point<'a>(&'a self, mesh: &'a QuadMesh, q: usize) -> EdgePoint<'a> {
        let tab = &self.tab.edges[self.local];
        EdgePoint {
            edge: self.edge,
            cell: self.cell,
            local: self.local,
            index: q,
            t: self.tab.t[q],
            xi: tab.points[q],
            jxw: self.jxw[q],
            normal: self.normal,
            values: &tab.values[q],
            grads: &self.grads[q],
            corners: &self.corners,
            nodes: &self.nodes,
            reference: mesh.reference_vertices(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `det J = 0` is degenerate, not only `det J < 0`: a cell collapsed onto a line (which the
    /// mesh type refuses, so raw coordinates are used) stops at its first point with the zero
    /// determinant, and no kernel is called.
    #[test]
    fn a_zero_determinant_is_degenerate() {
        assert!(positive(f64::MIN_POSITIVE) && positive(5e-324));
        assert!(!positive(0.0) && !positive(-0.0) && !positive(f64::NAN));
        let x = [(0.0, 0.0), (1.0, 0.0), (3.0, 0.0), (2.0, 0.0)].map(|(a, b)| Point2::new(a, b));
        let tab = Tabulation::new(
            &Q1Quad,
            &QuadratureRule::gauss(2).unwrap_or_else(|_| unreachable!()),
        );
        let mut calls = 0;
        let r = for_cell_points((&x, &x, &[[0, 1, 2, 3]]), &tab, 0, |_| calls += 1);
        assert_eq!(r, Some((0, 0.0)));
        assert_eq!(calls, 0);
    }
}
