//! The error type of `motile-fem`.

/// Result alias of this crate.
pub type Result<T, E = FemError> = std::result::Result<T, E>;

/// Everything that can go wrong when building rules, dof maps or assemblers, or when assembling.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FemError {
    /// The isoparametric map of a cell has a non-positive (or NaN) Jacobian determinant at a
    /// quadrature point: the cell is degenerate or inverted. The lowest such cell is named.
    #[error(
        "cell {cell} is degenerate or inverted: det J = {jacobian:e} at quadrature point {point}"
    )]
    DegenerateCell {
        /// Index of the cell.
        cell: usize,
        /// Index of the quadrature point in the rule.
        point: usize,
        /// The determinant found there.
        jacobian: f64,
    },
    /// A boundary edge has zero (or NaN) length.
    #[error("boundary edge {edge} (of cell {cell}) has zero length")]
    DegenerateEdge {
        /// Index of the boundary edge (into `QuadMesh::boundary_edges`).
        edge: usize,
        /// The cell that owns it.
        cell: usize,
    },
    /// A quadrature order below 1 or above [`MAX_ORDER`](crate::MAX_ORDER) was asked
    /// for.
    #[error("invalid quadrature order {order}: need 1 to 1000 points per direction")]
    InvalidOrder {
        /// The order asked for.
        order: usize,
    },
    /// A slice does not have the length the operation needs.
    #[error("{what} has length {found}, expected {expected}")]
    LengthMismatch {
        /// What the slice is.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The length needed.
        expected: usize,
    },
    /// The mesh is not (in size) the one the dof map or assembler was built for.
    #[error(
        "the mesh has {found_vertices} vertices and {found_cells} cells, \
         but this was built for {expected_vertices} vertices and {expected_cells} cells"
    )]
    MeshMismatch {
        /// Vertices of the mesh passed.
        found_vertices: usize,
        /// Cells of the mesh passed.
        found_cells: usize,
        /// Vertices of the mesh this was built for.
        expected_vertices: usize,
        /// Cells of the mesh this was built for.
        expected_cells: usize,
    },
    /// The mesh has the size of the one this was built for but other cells (another
    /// [`connectivity_key`](motile_mesh::QuadMesh::connectivity_key)).
    #[error(
        "the mesh has the size of the one this was built for but other cells \
         (connectivity key {found:#018x}, expected {expected:#018x}): build it for this mesh"
    )]
    ConnectivityMismatch {
        /// The key of the mesh passed.
        found: u64,
        /// The key of the mesh this was built for.
        expected: u64,
    },
    /// An explicit quadrature rule has a point outside the reference square `[0, 1]²` or a
    /// weight or coordinate that is not finite.
    #[error("quadrature point {index}: {reason}")]
    InvalidRule {
        /// The point.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A matrix does not have the sparsity pattern of the assembler it is given to.
    #[error(
        "the matrix ({rows}x{cols}, {nonzeros} nonzeros) does not have this assembler's sparsity pattern"
    )]
    PatternMismatch {
        /// Rows of the matrix passed.
        rows: usize,
        /// Columns of the matrix passed.
        cols: usize,
        /// Stored entries of the matrix passed.
        nonzeros: usize,
    },
    /// A scalar operation was asked of a vector assembler, or the reverse.
    #[error("this operation needs a {expected} space, but the assembler's space is {found}")]
    WrongSpace {
        /// The space the operation needs.
        expected: &'static str,
        /// The assembler's space.
        found: &'static str,
    },
    /// A node has too many neighbours for the 16-bit offsets of the scatter plan.
    #[error("node {node} has {neighbours} neighbours, too many for the 16-bit scatter offsets")]
    TooLarge {
        /// The node.
        node: usize,
        /// Its number of neighbours (nodes sharing a cell with it, itself included).
        neighbours: usize,
    },
    /// An element matrix or vector has a NaN or infinite entry: the kernel returned one, or the
    /// cell is out of the range of `f64` (a cell of side 1e-160 has `det J` ≈ 1e-320, whose
    /// reciprocal is infinite). The lowest such cell is named; for boundary forms, the cell that
    /// owns the lowest such edge. The output's values are then unspecified.
    #[error(
        "the {what} is not finite: cell {cell} contributes {value} (the kernel returned it, or \
         the cell is too small or too large for f64)"
    )]
    NonFinite {
        /// What was assembled: `"matrix"`, `"vector"`, `"boundary matrix"`, `"boundary
        /// vector"` or `"field load"`.
        what: &'static str,
        /// The cell.
        cell: usize,
        /// The first non-finite entry of its element matrix or vector.
        value: f64,
    },
    /// The exact solution (or gradient) given to an error norm ([`l2_error`](crate::l2_error),
    /// [`h1_error`](crate::h1_error), [`l2_error_vector`](crate::l2_error_vector),
    /// [`h1_error_vector`](crate::h1_error_vector)) returned a NaN or infinite value at a
    /// quadrature point. The lowest such cell is named, with the point.
    #[error("the {what} is not finite at ({}, {}) in cell {cell}: {value}", x[0], x[1])]
    NonFiniteExact {
        /// `"exact solution"` or `"exact gradient"`.
        what: &'static str,
        /// The cell.
        cell: usize,
        /// The physical quadrature point where it was evaluated.
        x: [f64; 2],
        /// The first non-finite value (component) it returned there.
        value: f64,
    },
    /// A point given to a point evaluation ([`evaluate_at`](crate::evaluate_at),
    /// [`PointLocator`](crate::PointLocator)) is in no cell of the mesh.
    #[error("the point ({}, {}) is outside the mesh: no cell contains it", x[0], x[1])]
    PointOutsideMesh {
        /// The point.
        x: [f64; 2],
    },
    /// A point given to a point evaluation has a NaN or infinite coordinate.
    #[error("the point ({}, {}) has a coordinate that is not finite", x[0], x[1])]
    NonFinitePoint {
        /// The point.
        x: [f64; 2],
    },
    /// Every element contribution is finite but their sum at one entry overflows to ±inf. The
    /// output's values are then unspecified.
    #[error("entry ({row}, {col}) of the {what} overflows to {value}")]
    NonFiniteSum {
        /// What was assembled, as for [`FemError::NonFinite`].
        what: &'static str,
        /// The row (dof) of the entry.
        row: usize,
        /// Its column (dof); 0 for a vector.
        col: usize,
        /// Its value.
        value: f64,
    },
    /// A Dirichlet value cannot be imposed on a dof ([`apply_dirichlet`](crate::apply_dirichlet)).
    #[error("cannot impose the Dirichlet value of dof {dof}: {reason}")]
    InvalidDirichlet {
        /// The dof.
        dof: usize,
        /// Why: a value that is not finite, or no stored diagonal entry.
        reason: String,
    },
    /// The mesh has more cells, or the space more dofs or matrix entries, than the assembly
    /// plan's and the sparse pattern's 32-bit indices address.
    #[error("{count} {what} exceed the assembly plan's limit of {limit}")]
    MeshTooLarge {
        /// `"cells"`, `"dofs"` or `"nonzeros"`.
        what: &'static str,
        /// How many there are.
        count: usize,
        /// The limit.
        limit: usize,
    },
}

/// Whether `mesh` is the mesh a structure was built for: [`FemError::MeshMismatch`] unless it
/// has `vertices` vertices and `cells` cells (and `same_boundary`), then
/// [`FemError::ConnectivityMismatch`] unless its connectivity key is `key`.
pub(crate) fn check_same_mesh(
    mesh: &motile_mesh::QuadMesh,
    vertices: usize,
    cells: usize,
    same_boundary: bool,
    key: u64,
) -> Result<()> {
    if mesh.num_vertices() != vertices || mesh.num_cells() != cells || !same_boundary {
        return Err(FemError::MeshMismatch {
            found_vertices: mesh.num_vertices(),
            found_cells: mesh.num_cells(),
            expected_vertices: vertices,
            expected_cells: cells,
        });
    }
    if mesh.connectivity_key() != key {
        return Err(FemError::ConnectivityMismatch {
            found: mesh.connectivity_key(),
            expected: key,
        });
    }
    Ok(())
}

/// [`FemError::LengthMismatch`] naming `what` unless `found == expected`.
pub(crate) fn check_len(what: &'static str, found: usize, expected: usize) -> Result<()> {
    if found == expected {
        Ok(())
    } else {
        Err(FemError::LengthMismatch {
            what,
            found,
            expected,
        })
    }
}
