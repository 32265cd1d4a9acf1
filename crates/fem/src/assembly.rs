//! Generic assembly of bilinear and linear forms into a sparsity pattern built once.
//!
//! For a bilinear form `a(u, v) = ∫_Ω k(x; u, v) dx` the assembler computes
//! `A[i][j] = Σ_cells Σ_q JxW_q · k(q; φ_j, φ_i)` — kernel arguments are **trial then test**, so
//! row `i` is the test function. A linear form `ℓ(v) = ∫_Ω k(x; v) dx` gives `b[i] = ℓ(φ_i)`.
//! Boundary forms integrate over the boundary edges of the mesh with an [`EdgePoint`].
//!
//! How it runs (see `pattern`): the nodes are split into fixed ranges, and one task per range
//! owns the matrix columns of its nodes — contiguous in the value arrays — and visits, in
//! increasing order, the cells with a node in its range: it computes each cell's element
//! matrices on the stack and adds them straight into its own columns. Every column therefore
//! sums the cells around its node in increasing cell order, the order of a serial cell-by-cell
//! scatter, so every entry is the same sum in the same order whatever the number of threads:
//! results are bit-identical with 1 or many threads and with the `parallel` feature on or off.
//! A cell with `det J ≤ 0` at a quadrature point is an error naming the lowest such cell; the
//! output's values are then unspecified. (A [`QuadMesh`] cannot hold such a cell: it refuses
//! inverted cells on construction and every move, and `det J` of a bilinear map is affine in
//! each reference coordinate, so positive corners mean positive everywhere.) So is a NaN or
//! infinite value in the output: each task checks the entries it owns once they are summed and,
//! only if one is not finite, computes its cells again to name the lowest cell with a
//! non-finite element matrix or vector ([`FemError::NonFinite`]: a kernel that returned NaN, or a
//! cell out of the range of `f64`, e.g. of side 1e-160, where `1/det J` overflows) or, if there is
//! none, the entry where finite contributions overflow ([`FemError::NonFiniteSum`]). Boundary
//! forms check each edge's element matrix or vector, then the sums. Re-assembly overwrites the
//! values of an existing matrix and allocates nothing.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use std::sync::Arc;

use faer::sparse::SymbolicSparseColMat;
use motile_mesh::QuadMesh;
use motile_sparse::Index;
use nalgebra::{Matrix2, Point2, Vector2};

use crate::SparseMatrix;
use crate::dofs::{DofMap, Space};
use crate::element::{Q1Quad, Tabulation};
use crate::error::{FemError, Result, check_same_mesh};
use crate::failure::{self, Failure, Kind, Slot, first_non_finite, position_non_finite};
use crate::pattern::{NODES_PER_TASK, Pattern, Tasks};
use crate::quadrature::{EdgeRule, QuadratureRule};
use crate::values::{
    EdgePoint, EdgeTabulation, Geometry, QPoint, ShapeFn, VecShapeFn, for_cell_points,
    map_gradients, positive,
};

/// Cells per parallel task (small enough to balance, large enough to amortise scheduling).
#[cfg(feature = "parallel")]
const MIN_CELLS_PER_TASK: usize = 256;

/// Shape functions of one space at a point: `L` local dofs per cell.
pub(crate) trait Basis<const L: usize>: Copy + Send + Sync {
    /// All `L` basis functions from the four scalar values and physical gradients.
    fn basis(values: &[f64; 4], grads: &[Vector2<f64>; 4]) -> [Self; L];
    /// The global dofs of a cell with these nodes.
    fn dofs(nodes: &[usize; 4]) -> [usize; L];
    /// The space.
    const SPACE: Space;
}

impl Basis<4> for ShapeFn {
    #[inline(always)]
    fn basis(values: &[f64; 4], grads: &[Vector2<f64>; 4]) -> [Self; 4] {
        std::array::from_fn(|k| ShapeFn {
            value: values[k],
            grad: grads[k],
        })
    }
    #[inline(always)]
    fn dofs(nodes: &[usize; 4]) -> [usize; 4] {
        *nodes
    }
    const SPACE: Space = Space::Scalar;
}

impl Basis<8> for VecShapeFn {
    #[inline(always)]
    fn basis(values: &[f64; 4], grads: &[Vector2<f64>; 4]) -> [Self; 8] {
        std::array::from_fn(|l| {
            let (a, c) = (l / 2, l % 2);
            let (v, g) = (values[a], grads[a]);
            if c == 0 {
                VecShapeFn {
                    value: Vector2::new(v, 0.0),
                    grad: Matrix2::new(g.x, g.y, 0.0, 0.0),
                }
            } else {
                VecShapeFn {
                    value: Vector2::new(0.0, v),
                    grad: Matrix2::new(0.0, 0.0, g.x, g.y),
                }
            }
        })
    }
    #[inline(always)]
    fn dofs(nodes: &[usize; 4]) -> [usize; 8] {
        std::array::from_fn(|l| 2 * nodes[l / 2] + l % 2)
    }
    const SPACE: Space = Space::Vector;
}

/// A degenerate point found while computing element matrices: `(cell or edge, point, det)`.
type Bad = (usize, usize, f64);

/// The failure of a degenerate point.
fn degenerate((at, point, det): Bad) -> Failure {
    Failure {
        at,
        kind: Kind::Degenerate { point, det },
    }
}

/// The failure of a non-finite element matrix or vector of cell `at`.
fn non_finite(at: usize, value: f64) -> Failure {
    Failure {
        at,
        kind: Kind::NonFinite { value },
    }
}

/// Assembles forms of one Q1 space ([`Space::Scalar`] or [`Space::Vector`]) on one mesh topology.
///
/// Owns everything derived from the topology, built once by [`Assembler::new`]: the sparsity
/// pattern and the assembly plan (where each cell's entries go, and the parallel tasks). It
/// takes the mesh on every call because the coordinates may have moved since the last one; the
/// mesh must keep the topology it was built with (this is checked by size only).
///
/// All matrices from [`Assembler::zero_matrix`] share the pattern, so combinations such as
/// `3M + 2τK` are formed from the value arrays ([`crate::linear_combination_into`]).
///
/// Assembly writes into the existing value arrays and allocates nothing: element matrices live
/// on the stack of the task that adds them.
///
/// # Examples
/// ```
/// use motile_fem::{Assembler, forms};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 4, 4)?;
/// let mut asm = Assembler::scalar(&mesh)?;
/// let (mut m, mut k) = (asm.zero_matrix(), asm.zero_matrix());
/// asm.bilinear_into(&mesh, &mut m, forms::mass())?;
/// asm.bilinear_into(&mesh, &mut k, |_, u, v| u.grad.dot(&v.grad))?;
/// let area: f64 = m.val().iter().sum();
/// assert!((area - 1.0).abs() < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Assembler {
    dofs: DofMap,
    num_vertices: usize,
    num_cells: usize,
    num_boundary_edges: usize,
    /// The mesh's [`QuadMesh::connectivity_key`].
    key: u64,
    tab: Tabulation<4>,
    edge_tab: EdgeTabulation,
    symbolic: Arc<SymbolicSparseColMat<Index>>,
    /// `cell_pos[c][a][b]`: offset of local node `b`'s row in the column of local node `a`.
    cell_pos: Vec<[[u16; 4]; 4]>,
    /// The owner-computes tasks.
    tasks: Tasks,
    /// Per quadrature point, the tables of the specialised mass-and-stiffness kernel.
    ms_points: Vec<MsPoint>,
    /// `edge_slots[e·L² + j·L + i]`: value index of entry (dof i, dof j) of the cell of boundary
    /// edge `e`.
    edge_slots: Vec<usize>,
    /// Per-boundary-edge element matrices.
    edge_local: Vec<f64>,
    /// Per-boundary-edge element vectors.
    edge_local_vec: Vec<f64>,
}

/// The ten entries `(i, j)`, `i ≥ j`, of a symmetric 4×4 element matrix, in the order the
/// specialised kernel accumulates them.
const LOWER: [(usize, usize); 10] = [
    (0, 0),
    (1, 0),
    (2, 0),
    (3, 0),
    (1, 1),
    (2, 1),
    (3, 1),
    (2, 2),
    (3, 2),
    (3, 3),
];

/// What [`Assembler::mass_and_stiffness_into`] needs at one quadrature point, independent of the
/// cell: the point, its weight, and for the ten [`LOWER`] entries `φ_iφ_j` and the products of
/// the reference gradients `ĝ = (a, b)`.
#[derive(Debug, Clone)]
struct MsPoint {
    xi: f64,
    eta: f64,
    w: f64,
    pp: [f64; 10],
    aa: [f64; 10],
    ab: [f64; 10],
    bb: [f64; 10],
}

impl MsPoint {
    fn tabulate(tab: &Tabulation<4>) -> Vec<Self> {
        (0..tab.len())
            .map(|q| {
                let (v, g) = (&tab.values[q], &tab.ref_grads[q]);
                let entry = |f: &dyn Fn(usize, usize) -> f64| {
                    std::array::from_fn(|e| {
                        let (i, j) = LOWER[e];
                        f(i, j)
                    })
                };
                Self {
                    xi: tab.points[q].x,
                    eta: tab.points[q].y,
                    w: tab.weights[q],
                    pp: entry(&|i, j| v[i] * v[j]),
                    aa: entry(&|i, j| g[i].x * g[j].x),
                    ab: entry(&|i, j| g[i].x * g[j].y + g[i].y * g[j].x),
                    bb: entry(&|i, j| g[i].y * g[j].y),
                }
            })
            .collect()
    }
}

impl Assembler {
    /// Builds the pattern and scatter slots of `dofs` on `mesh`, with `rule` on cells and
    /// `edge_rule` on boundary edges.
    ///
    /// # Errors
    /// [`FemError::MeshMismatch`] if `dofs` was made for another mesh, [`FemError::TooLarge`] if
    /// a node has too many neighbours for the 16-bit scatter offsets, and
    /// [`FemError::MeshTooLarge`] for more than `u32::MAX` cells, dofs or nonzeros.
    pub fn new(
        mesh: &QuadMesh,
        dofs: &DofMap,
        rule: &QuadratureRule,
        edge_rule: &EdgeRule,
    ) -> Result<Self> {
        if dofs.num_nodes() != mesh.num_vertices() || dofs.num_cells() != mesh.num_cells() {
            return Err(FemError::MeshMismatch {
                found_vertices: mesh.num_vertices(),
                found_cells: mesh.num_cells(),
                expected_vertices: dofs.num_nodes(),
                expected_cells: dofs.num_cells(),
            });
        }
        let Pattern {
            col_ptr,
            row_idx,
            cell_pos,
        } = crate::pattern::build(mesh, dofs.space())?;
        let l = 4 * dofs.space().components();
        let cells = mesh.cells();
        let mut edge_slots = Vec::with_capacity(mesh.num_boundary_edges() * l * l);
        for be in mesh.boundary_edges() {
            let nodes = &cells[be.cell];
            let dofs_of = |k: usize| nodes[k / (l / 4)] * (l / 4) + k % (l / 4);
            for j in 0..l {
                let gj = dofs_of(j);
                let start = col_ptr[gj] as usize;
                let rows = &row_idx[start..col_ptr[gj + 1] as usize];
                for i in 0..l {
                    edge_slots.push(start + rows.partition_point(|&r| (r as usize) < dofs_of(i)));
                }
            }
        }
        let n = dofs.num_dofs();
        // faer's check of the pattern (one serial pass) and the task lists (another) run side
        // by side.
        let check = move || {
            Arc::new(SymbolicSparseColMat::new_checked(
                n, n, col_ptr, None, row_idx,
            ))
        };
        let plan = || Tasks::new(mesh, NODES_PER_TASK);
        #[cfg(feature = "parallel")]
        let (symbolic, tasks) = rayon::join(check, plan);
        #[cfg(not(feature = "parallel"))]
        let (symbolic, tasks) = (check(), plan());
        let (nc, ne) = (mesh.num_cells(), mesh.num_boundary_edges());
        let tab = Tabulation::new(&Q1Quad, rule);
        let ms_points = MsPoint::tabulate(&tab);
        Ok(Self {
            dofs: *dofs,
            num_vertices: mesh.num_vertices(),
            num_cells: nc,
            num_boundary_edges: ne,
            key: mesh.connectivity_key(),
            tab,
            edge_tab: EdgeTabulation::new(edge_rule),
            symbolic,
            cell_pos,
            tasks,
            ms_points,
            edge_slots,
            edge_local: vec![0.0; ne * l * l],
            edge_local_vec: vec![0.0; ne * l],
        })
    }

    /// A scalar Q1 assembler with the default rules: 2×2 Gauss on cells, 2-point Gauss on edges.
    ///
    /// # Errors
    /// As [`Assembler::new`].
    pub fn scalar(mesh: &QuadMesh) -> Result<Self> {
        Self::new(
            mesh,
            &DofMap::scalar(mesh),
            &QuadratureRule::gauss(2)?,
            &EdgeRule::gauss(2)?,
        )
    }

    /// A vector Q1 assembler (dofs `2·node + c`) with the default rules.
    ///
    /// # Errors
    /// As [`Assembler::new`].
    pub fn vector(mesh: &QuadMesh) -> Result<Self> {
        Self::new(
            mesh,
            &DofMap::vector(mesh),
            &QuadratureRule::gauss(2)?,
            &EdgeRule::gauss(2)?,
        )
    }

    /// The dof map.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }
    /// Number of dofs (rows and columns of the matrices).
    pub fn num_dofs(&self) -> usize {
        self.dofs.num_dofs()
    }
    /// Number of stored entries of the pattern.
    pub fn num_nonzeros(&self) -> usize {
        self.symbolic.row_idx().len()
    }
    /// The sparsity pattern shared by all matrices of this assembler.
    pub fn pattern(&self) -> &Arc<SymbolicSparseColMat<Index>> {
        &self.symbolic
    }
    /// A matrix with this assembler's pattern and zero values.
    pub fn zero_matrix(&self) -> SparseMatrix {
        SparseMatrix::zeros(Arc::clone(&self.symbolic))
    }
    /// A zero vector with one entry per dof.
    pub fn zero_vector(&self) -> Vec<f64> {
        vec![0.0; self.num_dofs()]
    }

    /// Overwrites the values of `a` with `A[i][j] = ∫ kernel(q, φ_j, φ_i) dx` on the current
    /// coordinates of `mesh` (scalar space; kernel arguments trial, then test).
    ///
    /// # Errors
    /// [`FemError::WrongSpace`] for a vector assembler, [`FemError::MeshMismatch`],
    /// [`FemError::PatternMismatch`] if `a` is not from [`Assembler::zero_matrix`],
    /// [`FemError::DegenerateCell`] naming the lowest cell with `det J ≤ 0` at a quadrature point,
    /// [`FemError::NonFinite`] naming the lowest cell whose element matrix has a NaN or infinite
    /// entry, and [`FemError::NonFiniteSum`] for an entry where finite contributions overflow
    /// (the values of `a` are then unspecified; see the module docs).
    pub fn bilinear_into<K>(
        &mut self,
        mesh: &QuadMesh,
        a: &mut SparseMatrix,
        kernel: K,
    ) -> Result<()>
    where
        K: Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync,
    {
        self.cells_bilinear::<4, 16, 1, ShapeFn, _>(mesh, [a], &|q, u, v| [kernel(q, u, v)])
    }

    /// A new matrix `∫ kernel(q, φ_j, φ_i) dx`: [`Assembler::zero_matrix`] then
    /// [`Assembler::bilinear_into`].
    ///
    /// # Errors
    /// As [`Assembler::bilinear_into`].
    pub fn bilinear<K>(&mut self, mesh: &QuadMesh, kernel: K) -> Result<SparseMatrix>
    where
        K: Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync,
    {
        let mut a = self.zero_matrix();
        self.bilinear_into(mesh, &mut a, kernel)?;
        Ok(a)
    }

    /// Assembles `P` matrices in one pass: `mats[p][i][j] = ∫ kernel(q, φ_j, φ_i)[p] dx`.
    ///
    /// The geometry is evaluated once per quadrature point and the assembly plan is read once,
    /// so assembling M and K together (`|_, u, v| [u.value * v.value, u.grad.dot(&v.grad)]`)
    /// costs less than two calls (about 25 % less at r = 9, `motile bench assembly`; the
    /// specialised [`Assembler::mass_and_stiffness_into`] is faster still). Each result is bit-identical to what
    /// [`Assembler::bilinear_into`] gives for the same component. Nothing is allocated.
    ///
    /// # Errors
    /// As [`Assembler::bilinear_into`], for every matrix.
    ///
    /// # Examples
    /// ```
    /// use motile_fem::Assembler;
    /// let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 4, 4)?;
    /// let mut asm = Assembler::scalar(&mesh)?;
    /// let (mut m, mut k) = (asm.zero_matrix(), asm.zero_matrix());
    /// asm.bilinear_many_into(&mesh, [&mut m, &mut k], |_, u, v| {
    ///     [u.value * v.value, u.grad.dot(&v.grad)]
    /// })?;
    /// assert!((m.val().iter().sum::<f64>() - 1.0).abs() < 1e-14);
    /// assert!(k.val().iter().sum::<f64>().abs() < 1e-13);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn bilinear_many_into<const P: usize, K>(
        &mut self,
        mesh: &QuadMesh,
        mats: [&mut SparseMatrix; P],
        kernel: K,
    ) -> Result<()>
    where
        K: Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> [f64; P] + Sync,
    {
        self.cells_bilinear::<4, 16, P, ShapeFn, K>(mesh, mats, &kernel)
    }

    /// Vector-space twin of [`Assembler::bilinear_into`]: the kernel takes [`VecShapeFn`]s.
    ///
    /// # Errors
    /// As [`Assembler::bilinear_into`], with [`FemError::WrongSpace`] for a scalar assembler.
    pub fn bilinear_vector_into<K>(
        &mut self,
        mesh: &QuadMesh,
        a: &mut SparseMatrix,
        kernel: K,
    ) -> Result<()>
    where
        K: Fn(&QPoint<'_>, VecShapeFn, VecShapeFn) -> f64 + Sync,
    {
        self.cells_bilinear::<8, 64, 1, VecShapeFn, _>(mesh, [a], &|q, u, v| [kernel(q, u, v)])
    }

    /// Overwrites `b` with `b[i] = ∫ kernel(q, φ_i) dx` (scalar space).
    ///
    /// # Errors
    /// [`FemError::WrongSpace`], [`FemError::MeshMismatch`], [`FemError::LengthMismatch`] if
    /// `b.len() != num_dofs()`, [`FemError::DegenerateCell`], [`FemError::NonFinite`] and
    /// [`FemError::NonFiniteSum`] as for [`Assembler::bilinear_into`] (then `b` is unspecified).
    pub fn linear_into<K>(&mut self, mesh: &QuadMesh, b: &mut [f64], kernel: K) -> Result<()>
    where
        K: Fn(&QPoint<'_>, ShapeFn) -> f64 + Sync,
    {
        self.cells_linear::<4, ShapeFn, K>(mesh, b, &kernel)
    }

    /// A new vector `b[i] = ∫ kernel(q, φ_i) dx`.
    ///
    /// # Errors
    /// As [`Assembler::linear_into`].
    pub fn linear<K>(&mut self, mesh: &QuadMesh, kernel: K) -> Result<Vec<f64>>
    where
        K: Fn(&QPoint<'_>, ShapeFn) -> f64 + Sync,
    {
        let mut b = self.zero_vector();
        self.linear_into(mesh, &mut b, kernel)?;
        Ok(b)
    }

    /// Vector-space twin of [`Assembler::linear_into`].
    ///
    /// # Errors
    /// As [`Assembler::linear_into`].
    pub fn linear_vector_into<K>(&mut self, mesh: &QuadMesh, b: &mut [f64], kernel: K) -> Result<()>
    where
        K: Fn(&QPoint<'_>, VecShapeFn) -> f64 + Sync,
    {
        self.cells_linear::<8, VecShapeFn, K>(mesh, b, &kernel)
    }

    /// Overwrites `a` with the boundary integral `A[i][j] = ∮ kernel(e, φ_j, φ_i) ds` over all
    /// boundary edges (e.g. a Robin term `∮ α u v`); the matrix is on the assembler's pattern,
    /// so [`linear_combination_into`] adds it to a cell matrix. Select a part of the boundary
    /// in the kernel by the point (`e.x()`) or the normal (`e.normal`), returning 0 elsewhere.
    ///
    /// # Errors
    /// As [`Assembler::bilinear_into`], plus [`FemError::DegenerateEdge`]; a non-finite element
    /// matrix names the cell that owns the lowest such edge.
    pub fn boundary_bilinear_into<K>(
        &mut self,
        mesh: &QuadMesh,
        a: &mut SparseMatrix,
        kernel: K,
    ) -> Result<()>
    where
        K: Fn(&EdgePoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync,
    {
        self.edges_bilinear::<4, 16, ShapeFn, K>(mesh, a, &kernel)
    }

    /// Vector-space twin of [`Assembler::boundary_bilinear_into`].
    ///
    /// # Errors
    /// As [`Assembler::boundary_bilinear_into`].
    pub fn boundary_bilinear_vector_into<K>(
        &mut self,
        mesh: &QuadMesh,
        a: &mut SparseMatrix,
        kernel: K,
    ) -> Result<()>
    where
        K: Fn(&EdgePoint<'_>, VecShapeFn, VecShapeFn) -> f64 + Sync,
    {
        self.edges_bilinear::<8, 64, VecShapeFn, K>(mesh, a, &kernel)
    }

    /// Overwrites `b` with `b[i] = ∮ kernel(e, φ_i) ds` (e.g. Neumann data `∮ g φ_i`).
    ///
    /// # Errors
    /// As [`Assembler::linear_into`], plus [`FemError::DegenerateEdge`]; a non-finite element
    /// vector names the cell that owns the lowest such edge.
    pub fn boundary_linear_into<K>(
        &mut self,
        mesh: &QuadMesh,
        b: &mut [f64],
        kernel: K,
    ) -> Result<()>
    where
        K: Fn(&EdgePoint<'_>, ShapeFn) -> f64 + Sync,
    {
        self.edges_linear::<4, ShapeFn, K>(mesh, b, &kernel)
    }

    /// Vector-space twin of [`Assembler::boundary_linear_into`].
    ///
    /// # Errors
    /// As [`Assembler::boundary_linear_into`].
    pub fn boundary_linear_vector_into<K>(
        &mut self,
        mesh: &QuadMesh,
        b: &mut [f64],
        kernel: K,
    ) -> Result<()>
    where
        K: Fn(&EdgePoint<'_>, VecShapeFn) -> f64 + Sync,
    {
        self.edges_linear::<8, VecShapeFn, K>(mesh, b, &kernel)
    }

    fn check<const L: usize, S: Basis<L>>(&self, mesh: &QuadMesh) -> Result<()> {
        if S::SPACE != self.dofs.space() {
            return Err(FemError::WrongSpace {
                expected: S::SPACE.name(),
                found: self.dofs.space().name(),
            });
        }
        check_same_mesh(
            mesh,
            self.num_vertices,
            self.num_cells,
            mesh.num_boundary_edges() == self.num_boundary_edges,
            self.key,
        )
    }

    /// A matrix on this assembler's pattern: shared (from [`zero_matrix`](Self::zero_matrix) or
    /// a clone of it: a pointer comparison), or a separate copy with equal index arrays.
    fn check_matrix(&self, a: &SparseMatrix) -> Result<()> {
        let s = a.symbolic();
        let ok = Arc::ptr_eq(a.pattern(), &self.symbolic)
            || a.nrows() == self.num_dofs()
                && a.ncols() == self.num_dofs()
                && s.col_nnz().is_none()
                && s.col_ptr() == self.symbolic.col_ptr()
                && s.row_idx() == self.symbolic.row_idx();
        if !ok {
            return Err(FemError::PatternMismatch {
                rows: a.nrows(),
                cols: a.ncols(),
                nonzeros: a.val().len(),
            });
        }
        Ok(())
    }

    fn check_vector(&self, b: &[f64]) -> Result<()> {
        if b.len() != self.num_dofs() {
            return Err(FemError::LengthMismatch {
                what: "right-hand side",
                found: b.len(),
                expected: self.num_dofs(),
            });
        }
        Ok(())
    }

    fn cells_bilinear<const L: usize, const LL: usize, const P: usize, S, K>(
        &mut self,
        mesh: &QuadMesh,
        mats: [&mut SparseMatrix; P],
        kernel: &K,
    ) -> Result<()>
    where
        S: Basis<L>,
        K: Fn(&QPoint<'_>, S, S) -> [f64; P] + Sync,
    {
        debug_assert_eq!(L * L, LL);
        self.check::<L, S>(mesh)?;
        let tab = &self.tab;
        let geometry = (mesh.vertices(), mesh.reference_vertices(), mesh.cells());
        self.scatter_cells::<L, LL, P, _>(mesh, mats, &|c| {
            element_matrices::<L, LL, P, S, K>(geometry, tab, c, kernel)
        })
    }

    /// Overwrites `m` and `k` with the mass matrix `∫ φ_j φ_i` and the stiffness matrix
    /// `∫ ∇φ_j·∇φ_i` (scalar space): the two matrices a moving-domain model re-assembles every
    /// step, by a specialised element routine (the job a form compiler's generated kernel does
    /// in FEniCS) instead of the generic kernel interface.
    ///
    /// The routine uses the structure of the bilinear map: `∂x/∂ξ = e₁ + η h`,
    /// `∂x/∂η = e₃ + ξ h` from three vectors of the cell, and the stiffness as the three entries of
    /// `adj(JᵀJ)·w/det J` weighing tabulated products of reference gradients, so no physical
    /// gradient is formed; only the ten entries `i ≥ j` are accumulated: about 200 fewer
    /// instructions per cell than forming `J⁻ᵀ∇̂φ` at every point (callgrind, r = 8 disk).
    ///
    /// The values equal those of [`Assembler::bilinear_many_into`] with
    /// `[u.value * v.value, u.grad.dot(&v.grad)]` up to rounding (the sums are grouped
    /// differently); like every assembly here they are bit-identical for any number of threads.
    ///
    /// # Errors
    /// As [`Assembler::bilinear_into`].
    ///
    /// # Examples
    /// ```
    /// use motile_fem::Assembler;
    /// let mesh = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 4, 2)?;
    /// let mut asm = Assembler::scalar(&mesh)?;
    /// let (mut m, mut k) = (asm.zero_matrix(), asm.zero_matrix());
    /// asm.mass_and_stiffness_into(&mesh, &mut m, &mut k)?;
    /// assert!((m.val().iter().sum::<f64>() - 2.0).abs() < 1e-14);
    /// assert!(k.val().iter().sum::<f64>().abs() < 1e-13);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn mass_and_stiffness_into(
        &mut self,
        mesh: &QuadMesh,
        m: &mut SparseMatrix,
        k: &mut SparseMatrix,
    ) -> Result<()> {
        self.check::<4, ShapeFn>(mesh)?;
        let (x, cells) = (mesh.vertices(), mesh.cells());
        let points = &self.ms_points;
        self.scatter_cells::<4, 16, 2, _>(mesh, [m, k], &|c| {
            let p = cells[c].map(|v| x[v]);
            // x(ξ, η) = p₀ + ξ e₁ + η e₃ + ξη h, so ∂x/∂ξ = e₁ + η h and ∂x/∂η = e₃ + ξ h.
            let (e1, e3) = (p[1] - p[0], p[3] - p[0]);
            let h = (p[0] - p[1]) + (p[2] - p[3]);
            let mut mass = [0.0; 10];
            let mut stiff = [0.0; 10];
            for (q, t) in points.iter().enumerate() {
                let xs = e1 + h * t.eta;
                let xt = e3 + h * t.xi;
                let det = xs.x * xt.y - xt.x * xs.y;
                if !positive(det) {
                    return Err((c, q, det));
                }
                // ∇φ_i·∇φ_j = ĝ_iᵀ (JᵀJ)⁻¹ ĝ_j = ĝ_iᵀ adj(G) ĝ_j / det², G = JᵀJ: times
                // w·det, the three entries of adj(G) scaled by w/det weigh the reference
                // products a_i a_j, a_i b_j + b_i a_j, b_i b_j (ĝ = (a, b)).
                let (wd, s) = (t.w * det, t.w / det);
                let (s1, s2, s3) = (s * xt.dot(&xt), -s * xs.dot(&xt), s * xs.dot(&xs));
                for e in 0..10 {
                    mass[e] += wd * t.pp[e];
                    stiff[e] += s1 * t.aa[e] + s2 * t.ab[e] + s3 * t.bb[e];
                }
            }
            let mut out = [[0.0; 16]; 2];
            for (e, &(i, j)) in LOWER.iter().enumerate() {
                for (o, v) in out.iter_mut().zip([mass[e], stiff[e]]) {
                    o[4 * j + i] = v;
                    o[4 * i + j] = v;
                }
            }
            Ok(out)
        })
    }

    /// Adds the element matrices `element(c)` of every cell into `mats` by the owner-computes
    /// tasks (see the module docs), after zeroing them; `element` reports a degenerate cell.
    /// Non-finite values are found by checking each task's own entries once they are summed
    /// (see `failure`), and then traced to the lowest cell of the task with a non-finite element
    /// matrix by computing its elements again.
    fn scatter_cells<const L: usize, const LL: usize, const P: usize, E>(
        &self,
        mesh: &QuadMesh,
        mats: [&mut SparseMatrix; P],
        element: &E,
    ) -> Result<()>
    where
        E: Fn(usize) -> std::result::Result<[[f64; LL]; P], Bad> + Sync,
    {
        for a in &mats {
            self.check_matrix(a)?;
        }
        let nc = L / 4;
        let cell_pos = &self.cell_pos;
        let cells = mesh.cells();
        let col_ptr = self.symbolic.col_ptr();
        let row_idx = self.symbolic.row_idx();
        let bad = Slot::new(None);
        let fill = |t: usize, nodes: std::ops::Range<usize>, data: &mut [&mut [f64]; P]| {
            let base = col_ptr[nc * nodes.start] as usize;
            for d in data.iter_mut() {
                d.fill(0.0);
            }
            // The first failing cell of this task before `end` (error path only).
            let first_failure = |end: usize| {
                failure::first_in_cells(self.tasks.cells(t), end, |c| {
                    element(c).map(|acc| first_non_finite(acc.as_flattened()))
                })
            };
            for &c in self.tasks.cells(t) {
                let c = c as usize;
                let acc = match element(c) {
                    Ok(acc) => acc,
                    Err(b) => {
                        let f = first_failure(c).unwrap_or(degenerate(b));
                        failure::record(&bad, f);
                        return;
                    }
                };
                let pos = &cell_pos[c];
                for (a, &v) in cells[c].iter().enumerate() {
                    if !nodes.contains(&v) {
                        continue;
                    }
                    for e in 0..nc {
                        let g = nc * v + e;
                        let (start, end) =
                            (col_ptr[g] as usize - base, col_ptr[g + 1] as usize - base);
                        let first = (nc * a + e) * L;
                        for (dst, acc) in data.iter_mut().zip(&acc) {
                            let column = &mut dst[start..end];
                            let src = &acc[first..first + L];
                            for (b, &pb) in pos[a].iter().enumerate() {
                                let r = usize::from(pb);
                                for dd in 0..nc {
                                    column[r + dd] += src[nc * b + dd];
                                }
                            }
                        }
                    }
                }
            }
            for d in data.iter() {
                if let Some((k, value)) = position_non_finite(d) {
                    let f = first_failure(usize::MAX).unwrap_or_else(|| {
                        // Finite contributions whose sum overflows.
                        let index = base + k;
                        let col = col_ptr.partition_point(|&p| p as usize <= index) - 1;
                        Failure::sum(row_idx[index] as usize, col, value)
                    });
                    failure::record(&bad, f);
                    return;
                }
            }
        };
        let vals = mats.map(|a| a.val_mut());
        self.tasks
            .run(&|v: usize| col_ptr[nc * v] as usize, vals, &fill);
        cell_result(bad, "matrix")
    }

    fn cells_linear<const L: usize, S, K>(
        &mut self,
        mesh: &QuadMesh,
        b: &mut [f64],
        kernel: &K,
    ) -> Result<()>
    where
        S: Basis<L>,
        K: Fn(&QPoint<'_>, S) -> f64 + Sync,
    {
        self.check::<L, S>(mesh)?;
        self.check_vector(b)?;
        let nc = L / 4;
        let tab = &self.tab;
        let geometry = (mesh.vertices(), mesh.reference_vertices(), mesh.cells());
        let element = |c: usize| -> std::result::Result<[f64; L], Bad> {
            let mut acc = [0.0; L];
            let bad_point = for_cell_points(geometry, tab, c, |qp| {
                let sh = S::basis(qp.values, qp.grads);
                for (o, &s) in acc.iter_mut().zip(&sh) {
                    *o += qp.jxw * kernel(qp, s);
                }
            });
            match bad_point {
                Some((q, det)) => Err((c, q, det)),
                None => Ok(acc),
            }
        };
        let bad = Slot::new(None);
        // As `scatter_cells`.
        let fill = |t: usize, nodes: std::ops::Range<usize>, data: &mut [&mut [f64]; 1]| {
            let base = nc * nodes.start;
            let out = &mut *data[0];
            out.fill(0.0);
            let first_failure = |end: usize| {
                failure::first_in_cells(self.tasks.cells(t), end, |c| {
                    element(c).map(|acc| first_non_finite(&acc))
                })
            };
            for &c in self.tasks.cells(t) {
                let c = c as usize;
                let acc = match element(c) {
                    Ok(acc) => acc,
                    Err(b) => {
                        let f = first_failure(c).unwrap_or(degenerate(b));
                        failure::record(&bad, f);
                        return;
                    }
                };
                let nodes_c = &geometry.2[c];
                for (a, &v) in nodes_c.iter().enumerate() {
                    if nodes.contains(&v) {
                        for e in 0..nc {
                            out[nc * v + e - base] += acc[nc * a + e];
                        }
                    }
                }
            }
            if let Some((k, value)) = position_non_finite(out) {
                let f = first_failure(usize::MAX).unwrap_or(Failure::sum(base + k, 0, value));
                failure::record(&bad, f);
            }
        };
        self.tasks.run(&|v: usize| nc * v, [b], &fill);
        cell_result(bad, "vector")
    }

    fn edges_bilinear<const L: usize, const LL: usize, S, K>(
        &mut self,
        mesh: &QuadMesh,
        a: &mut SparseMatrix,
        kernel: &K,
    ) -> Result<()>
    where
        S: Basis<L>,
        K: Fn(&EdgePoint<'_>, S, S) -> f64 + Sync,
    {
        self.check::<L, S>(mesh)?;
        self.check_matrix(a)?;
        let tab = &self.edge_tab;
        let compute = |e: usize, out: &mut [f64]| -> Option<Failure> {
            out.fill(0.0);
            let bad = edge_points::<L, S>(mesh, tab, e, |ep, sh| {
                for j in 0..L {
                    for i in 0..L {
                        out[j * L + i] += ep.jxw * kernel(ep, sh[j], sh[i]);
                    }
                }
            });
            edge_failure(e, bad, out)
        };
        const WHAT: &str = "boundary matrix";
        if let Some(bad) = for_each_chunk(&mut self.edge_local, LL, compute) {
            return Err(bad.edge_error(WHAT, mesh.boundary_edges()[bad.at].cell));
        }
        let val = a.val_mut();
        val.fill(0.0);
        for (s, l) in self
            .edge_slots
            .chunks_exact(LL)
            .zip(self.edge_local.chunks_exact(LL))
        {
            for (&k, &v) in s.iter().zip(l) {
                val[k] += v;
            }
        }
        if let Some((index, value)) = position_non_finite(val) {
            let col_ptr = self.symbolic.col_ptr();
            let col = col_ptr.partition_point(|&p| p as usize <= index) - 1;
            let row = self.symbolic.row_idx()[index] as usize;
            return Err(Failure::sum(row, col, value).cell_error(WHAT));
        }
        Ok(())
    }

    fn edges_linear<const L: usize, S, K>(
        &mut self,
        mesh: &QuadMesh,
        b: &mut [f64],
        kernel: &K,
    ) -> Result<()>
    where
        S: Basis<L>,
        K: Fn(&EdgePoint<'_>, S) -> f64 + Sync,
    {
        self.check::<L, S>(mesh)?;
        self.check_vector(b)?;
        let tab = &self.edge_tab;
        let compute = |e: usize, out: &mut [f64]| -> Option<Failure> {
            out.fill(0.0);
            let bad = edge_points::<L, S>(mesh, tab, e, |ep, sh| {
                for (o, &s) in out.iter_mut().zip(sh) {
                    *o += ep.jxw * kernel(ep, s);
                }
            });
            edge_failure(e, bad, out)
        };
        const WHAT: &str = "boundary vector";
        if let Some(bad) = for_each_chunk(&mut self.edge_local_vec, L, compute) {
            return Err(bad.edge_error(WHAT, mesh.boundary_edges()[bad.at].cell));
        }
        b.fill(0.0);
        let cells = mesh.cells();
        for (be, l) in mesh
            .boundary_edges()
            .iter()
            .zip(self.edge_local_vec.chunks_exact(L))
        {
            for (d, v) in S::dofs(&cells[be.cell]).into_iter().zip(l) {
                b[d] += v;
            }
        }
        if let Some((row, value)) = position_non_finite(b) {
            return Err(Failure::sum(row, 0, value).cell_error(WHAT));
        }
        Ok(())
    }
}

/// The `P` element matrices of cell `c`, column-major: `acc[p][j·L + i] = a_p(φ_j, φ_i)`; or
/// the first degenerate point.
#[inline(always)]
fn element_matrices<const L: usize, const LL: usize, const P: usize, S, K>(
    geometry: Geometry<'_>,
    tab: &Tabulation<4>,
    c: usize,
    kernel: &K,
) -> std::result::Result<[[f64; LL]; P], Bad>
where
    S: Basis<L>,
    K: Fn(&QPoint<'_>, S, S) -> [f64; P],
{
    let mut acc = [[0.0; LL]; P];
    let degenerate = for_cell_points(geometry, tab, c, |qp| {
        let sh = S::basis(qp.values, qp.grads);
        for j in 0..L {
            for i in 0..L {
                let k = kernel(qp, sh[j], sh[i]);
                for p in 0..P {
                    acc[p][j * L + i] += qp.jxw * k[p];
                }
            }
        }
    });
    if let Some((q, det)) = degenerate {
        return Err((c, q, det));
    }
    Ok(acc)
}

/// The error of the lowest failure the tasks of a cell assembly of a `what` left in `slot`.
fn cell_result(slot: Slot, what: &'static str) -> Result<()> {
    match failure::take(slot) {
        Some(f) => Err(f.cell_error(what)),
        None => Ok(()),
    }
}

/// The failure of boundary edge `e`: its degenerate point (`bad`, from [`edge_points`]) or a
/// non-finite value of its element matrix or vector `local`.
fn edge_failure(e: usize, bad: Option<Bad>, local: &[f64]) -> Option<Failure> {
    match bad {
        Some((_, usize::MAX, _)) => Some(Failure {
            at: e,
            kind: Kind::ZeroLength,
        }),
        Some(b) => Some(degenerate(b)),
        None => first_non_finite(local).map(|value| non_finite(e, value)),
    }
}

/// Runs `f` on every point of boundary edge `e`; returns a degenerate point if there is one.
#[inline]
fn edge_points<const L: usize, S: Basis<L>>(
    mesh: &QuadMesh,
    tab: &EdgeTabulation,
    e: usize,
    mut f: impl FnMut(&EdgePoint<'_>, &[S; L]),
) -> Option<Bad> {
    let be = mesh.boundary_edges()[e];
    let len = mesh.boundary_edge_length(e);
    if !positive(len) {
        return Some((e, usize::MAX, len));
    }
    let normal = mesh.boundary_edge_normal(e);
    let x = mesh.vertices();
    let nodes = &mesh.cells()[be.cell];
    let corners: [Point2<f64>; 4] = nodes.map(|v| x[v]);
    let et = &tab.edges[be.local];
    for q in 0..et.len() {
        let (det, grads) = map_gradients(&corners, &et.ref_grads[q]);
        if !positive(det) {
            return Some((e, q, det));
        }
        let ep = EdgePoint {
            edge: e,
            cell: be.cell,
            local: be.local,
            index: q,
            t: tab.t[q],
            xi: et.points[q],
            jxw: tab.weights[q] * len,
            normal,
            values: &et.values[q],
            grads: &grads,
            corners: &corners,
            nodes,
            reference: mesh.reference_vertices(),
        };
        f(&ep, &S::basis(&et.values[q], &grads));
    }
    None
}

/// Runs `f(i, chunk_i)` on the consecutive chunks of `data` (in parallel with the `parallel`
/// feature) and returns the failure with the lowest index, if any.
fn for_each_chunk<F>(data: &mut [f64], chunk: usize, f: F) -> Option<Failure>
where
    F: Fn(usize, &mut [f64]) -> Option<Failure> + Sync,
{
    #[cfg(feature = "parallel")]
    {
        data.par_chunks_mut(chunk)
            .enumerate()
            .with_min_len(MIN_CELLS_PER_TASK)
            .filter_map(|(i, d)| f(i, d))
            .min_by_key(|b| b.at)
    }
    #[cfg(not(feature = "parallel"))]
    {
        data.chunks_mut(chunk)
            .enumerate()
            .find_map(|(i, d)| f(i, d))
    }
}

/// Overwrites `out` with `Σ_k c_k A_k` for matrices sharing `out`'s pattern (e.g. `3M + 2τK`).
///
/// # Errors
/// [`FemError::PatternMismatch`] if a term is not on `out`'s pattern (a pointer comparison for
/// matrices sharing it, else the index arrays are compared).
///
/// # Examples
/// ```
/// use motile_fem::{Assembler, forms, linear_combination_into};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 2, 2)?;
/// let mut asm = Assembler::scalar(&mesh)?;
/// let m = asm.bilinear(&mesh, forms::mass())?;
/// let k = asm.bilinear(&mesh, forms::laplace())?;
/// let mut sys = asm.zero_matrix();
/// linear_combination_into(&mut sys, &[(3.0, &m), (0.02, &k)])?;
/// assert_eq!(sys.val()[0], 3.0 * m.val()[0] + 0.02 * k.val()[0]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn linear_combination_into(
    out: &mut SparseMatrix,
    terms: &[(f64, &SparseMatrix)],
) -> Result<()> {
    for (_, t) in terms {
        if !t.same_pattern(out) {
            return Err(FemError::PatternMismatch {
                rows: t.nrows(),
                cols: t.ncols(),
                nonzeros: t.val().len(),
            });
        }
    }
    let val = out.val_mut();
    val.fill(0.0);
    for (c, t) in terms {
        for (o, v) in val.iter_mut().zip(t.val()) {
            *o += c * v;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverted_cell_is_reported_with_its_point() {
        // Two cells; the second is clockwise (inverted). The mesh type refuses such cells, so
        // the element routine is tested on raw coordinates.
        let x = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (2.0, 0.0),
            (2.0, 1.0),
        ]
        .map(|(a, b)| Point2::new(a, b));
        let cells = [[0, 1, 2, 3], [1, 2, 5, 4]];
        let tab = Tabulation::new(
            &Q1Quad,
            &QuadratureRule::gauss(2).unwrap_or_else(|_| unreachable!()),
        );
        let k = |_: &QPoint<'_>, u: ShapeFn, v: ShapeFn| [u.value * v.value];
        let good = element_matrices::<4, 16, 1, ShapeFn, _>((&x, &x, &cells), &tab, 0, &k);
        let sum: f64 = good.map_or(f64::NAN, |m| m[0].iter().sum());
        assert!((sum - 1.0).abs() < 1e-15);
        let bad = element_matrices::<4, 16, 1, ShapeFn, _>((&x, &x, &cells), &tab, 1, &k);
        assert!(
            matches!(bad, Err((1, 0, d)) if (d + 1.0).abs() < 1e-15),
            "{:?}",
            bad.err()
        );
        // The lowest failing index wins.
        let mut data = vec![0.0; 8];
        let low = for_each_chunk(&mut data, 1, |i, _| {
            (i % 3 == 2).then_some(degenerate((i, 0, -1.0)))
        });
        assert_eq!(low.map(|b| b.at), Some(2));
    }
}
