//! The error type of `motile-mesh`.

use std::path::PathBuf;

/// Result alias of this crate.
pub type Result<T, E = MeshError> = std::result::Result<T, E>;

/// Everything that can go wrong when building, moving, reading or writing a mesh.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no cells.
    #[error("the mesh has no cells")]
    Empty,
    /// A cell refers to a vertex that does not exist.
    #[error("cell {cell} refers to vertex {vertex}, but the mesh has {num_vertices} vertices")]
    VertexOutOfRange {
        /// Index of the offending cell.
        cell: usize,
        /// The vertex index it refers to.
        vertex: usize,
        /// Number of vertices in the mesh.
        num_vertices: usize,
    },
    /// A cell uses the same vertex twice.
    #[error("cell {cell} uses vertex {vertex} more than once")]
    RepeatedVertex {
        /// Index of the offending cell.
        cell: usize,
        /// The repeated vertex.
        vertex: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFiniteVertex {
        /// The vertex index.
        vertex: usize,
    },
    /// A cell is degenerate or inverted: its Jacobian determinant is not positive at a corner.
    #[error(
        "cell {cell} is degenerate or inverted: Jacobian determinant {jacobian:e} at its local vertex {corner}"
    )]
    DegenerateCell {
        /// Index of the offending cell.
        cell: usize,
        /// Local vertex (0..4) where the determinant is smallest.
        corner: usize,
        /// The determinant found there.
        jacobian: f64,
    },
    /// Refinement with a boundary shape put new boundary points where a child cell is
    /// inverted or degenerate: the shape is not the boundary this mesh approximates (another
    /// circle, the disk's circle after the mesh has moved) or gives non-finite points.
    #[error(
        "refining with this boundary shape makes cell {cell} of the refined mesh degenerate or \
         inverted (Jacobian determinant {jacobian:e} at its local vertex {corner}): the shape \
         does not describe this mesh's boundary (refine with the boundary it approximates, or \
         with straight edges)"
    )]
    ShapeDoesNotFit {
        /// The lowest such child cell (index in the refined mesh).
        cell: usize,
        /// Its local vertex (0..4) where the determinant is smallest.
        corner: usize,
        /// The determinant found there.
        jacobian: f64,
    },
    /// A cell is clockwise where counter-clockwise cells are required.
    #[error("cell {cell} is clockwise; cells must be counter-clockwise")]
    Clockwise {
        /// Index of the offending cell.
        cell: usize,
    },
    /// Two cells have the same vertices.
    #[error("cells {first} and {second} have the same vertices")]
    DuplicateCell {
        /// The first of the two cells.
        first: usize,
        /// The second of the two cells.
        second: usize,
    },
    /// More than two cells share an edge, or two cells traverse a shared edge in the same direction.
    #[error("edge ({a}, {b}) is shared inconsistently by cells {cells:?}")]
    NonManifoldEdge {
        /// First vertex of the edge.
        a: usize,
        /// Second vertex of the edge.
        b: usize,
        /// The cells that share it.
        cells: Vec<usize>,
    },
    /// A boundary vertex where the boundary touches itself (not exactly two boundary edges).
    #[error(
        "vertex {vertex} lies on {count} boundary edges; a boundary vertex must lie on exactly 2"
    )]
    NonManifoldVertex {
        /// The vertex index.
        vertex: usize,
        /// Number of boundary edges through it.
        count: usize,
    },
    /// Two boundary edges meet (cross, touch or overlap) where they should not: the mesh
    /// overlaps itself or its boundary touches itself.
    #[error(
        "the boundary meets itself: boundary edges ({}, {}) and ({}, {}) have a point in common",
        first[0], first[1], second[0], second[1]
    )]
    BoundaryIntersection {
        /// The vertices of one of the edges.
        first: [usize; 2],
        /// The vertices of the other.
        second: [usize; 2],
    },
    /// The cells cover part of the plane more than once (or, impossibly for valid cells, not
    /// at all) next to a boundary edge, although the boundary does not meet itself: the mesh
    /// winds round a point more than once.
    #[error(
        "the cells overlap: the plane next to boundary edge ({}, {}) of cell {cell} is covered {cover} times",
        edge[0], edge[1]
    )]
    Overlap {
        /// The cell that owns the edge.
        cell: usize,
        /// The edge's vertices.
        edge: [usize; 2],
        /// How many times the cells cover the point next to it.
        cover: i64,
    },
    /// A vertex belongs to no cell.
    #[error("vertex {vertex} belongs to no cell")]
    UnusedVertex {
        /// The vertex index.
        vertex: usize,
    },
    /// The cells fall into several pieces that share no edge.
    #[error(
        "the mesh is disconnected: {components} pieces (cell {cell} is not connected to cell 0)"
    )]
    Disconnected {
        /// Number of connected pieces.
        components: usize,
        /// A cell outside the piece of cell 0.
        cell: usize,
    },
    /// The requested mesh would not fit in memory.
    #[error(
        "a mesh of {} cells needs {} bytes, more than the limit of {} bytes",
        Count(*cells, ""),
        Count(*bytes_needed, "about "),
        Count(*bytes_limit, "")
    )]
    TooLarge {
        /// Number of cells requested (`u128::MAX` if it overflows).
        cells: u128,
        /// Estimated memory use (`u128::MAX` if it overflows).
        bytes_needed: u128,
        /// The limit it exceeds.
        bytes_limit: u128,
    },
    /// An invalid parameter (negative size, zero cells, non-finite value, ...).
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The mesh has the size of the one an object (an ALE mover) was built for but other cells
    /// (another [`QuadMesh::connectivity_key`](crate::QuadMesh::connectivity_key)).
    #[error(
        "the mesh has the size of the one this was built for but other cells \
         (connectivity key {found:#018x}, expected {expected:#018x})"
    )]
    ConnectivityMismatch {
        /// The key of the mesh passed.
        found: u64,
        /// The key of the mesh this was built for.
        expected: u64,
    },
    /// A nodal field has the wrong length.
    #[error("{what} has {found} entries, but the mesh has {expected} vertices")]
    LengthMismatch {
        /// What the field is.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The number of vertices.
        expected: usize,
    },
    /// A move would invert or degenerate a cell; the mesh was left unchanged.
    #[error(
        "moving the nodes would invert cell {cell} (Jacobian determinant {jacobian:e} at local vertex {corner}); the mesh was not moved"
    )]
    InvertedByMotion {
        /// Index of the offending cell.
        cell: usize,
        /// Local vertex where the determinant is smallest.
        corner: usize,
        /// The determinant the move would produce.
        jacobian: f64,
    },
    /// A node motion would make the mesh overlap itself ([`MeshError::BoundaryIntersection`] or
    /// [`MeshError::Overlap`] on the moved nodes).
    #[error("moving the nodes would make the mesh overlap itself ({0}); the mesh was not moved")]
    OverlapByMotion(Box<MeshError>),
    /// A velocity or time step is not finite.
    #[error("the motion has a non-finite {what} (at vertex {vertex})")]
    NonFiniteMotion {
        /// Which quantity.
        what: &'static str,
        /// The vertex (0 for the time step).
        vertex: usize,
    },
    /// A vertex has no point within the tolerance when matching nodal data by position.
    #[error(
        "vertex {vertex} at ({}, {}) has no matching point within {}",
        Num(*x),
        Num(*y),
        Num(*tolerance)
    )]
    UnmatchedVertex {
        /// The vertex of the mesh.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// An I/O error while reading or writing a file: `cannot read PATH`, `cannot create PATH`,
    /// `cannot write PATH`, `cannot rename the written file to PATH`.
    #[error("cannot {action} {}", path.display())]
    Io {
        /// What was attempted.
        action: IoAction,
        /// The file (for a write, the file asked for, not the temporary file written first).
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A path that names no mesh file this crate reads: a directory, or a file whose extension
    /// is neither `.vtu` nor `.msh`.
    #[error("{path}: {reason}")]
    NotAMeshFile {
        /// The path.
        path: PathBuf,
        /// Why: `"a directory, not a mesh file"` or `"unknown extension (expected .vtu or
        /// .msh)"`.
        reason: &'static str,
    },
    /// A malformed mesh file.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong and where (line or element).
        message: String,
    },
    /// A mesh file whose contents are readable but invalid as a mesh.
    #[error("{path}: invalid mesh")]
    InvalidFile {
        /// The file.
        path: PathBuf,
        /// Why the mesh is invalid.
        #[source]
        source: Box<MeshError>,
    },
    /// A field to write does not have one entry per vertex (point data) or per cell (cell data).
    #[error("field {name:?} has {found} entries, but the mesh has {expected} {entities}")]
    FieldLength {
        /// The field's name.
        name: String,
        /// Its number of entries.
        found: usize,
        /// The number of vertices or cells.
        expected: usize,
        /// `"vertices"` or `"cells"`.
        entities: &'static str,
    },
    /// A field to write has an empty or repeated name, or a character XML 1.0 cannot hold.
    #[error("invalid field name {name:?}: {reason}")]
    InvalidFieldName {
        /// The name.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A field asked for by name is not in a file that was read.
    #[error("no point field {name:?} with {components} component(s); the file has {available:?}")]
    MissingField {
        /// The name asked for.
        name: String,
        /// The number of components asked for.
        components: usize,
        /// The point fields the file has.
        available: Vec<String>,
    },
    /// A field asked for as finite (initial data) has a NaN or infinite value.
    #[error("line {line}: DataArray {name:?}: value {index} is not finite")]
    NonFiniteField {
        /// The field's name.
        name: String,
        /// The index of the value in the file's array (as in the messages on values that are
        /// not numbers: entry × components + component).
        index: usize,
        /// The line of the field's `DataArray` element.
        line: usize,
    },
    /// A mesh file whose mesh is invalid, naming the place in the file (VTK cell index, Gmsh
    /// element tag and line, node).
    #[error("{path}: {place}: {error}")]
    InvalidMeshFile {
        /// The file.
        path: PathBuf,
        /// Where in the file, e.g. `element 17 (line 42)` or `cell 3`.
        place: String,
        /// What is wrong, in the mesh's own numbering (cells and vertices after dropping ignored
        /// elements and unused nodes). Shown in the message, so not also a `source`.
        error: Box<MeshError>,
    },
}

/// What a failed I/O operation attempted on its file ([`MeshError::Io`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum IoAction {
    /// Reading the file.
    Read,
    /// Creating the file (for an atomic write, its temporary file in the same directory).
    Create,
    /// Writing the bytes (for an atomic write, to the temporary file): a full disk, a file
    /// size limit.
    Write,
    /// Renaming the written temporary file over the file (the last step of an atomic write).
    Rename,
    /// Removing the file.
    Remove,
}

impl std::fmt::Display for IoAction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Read => "read",
            Self::Create => "create",
            Self::Write => "write",
            Self::Rename => "rename the written file to",
            Self::Remove => "remove",
        })
    }
}

/// A count for a message, after its qualifier (`about `): exact below 10¹⁶, in scientific
/// notation above (as [`Num`]), and `more than 3.4e38` (without the qualifier) for
/// `u128::MAX`, which stands for a count that overflowed.
struct Count(u128, &'static str);

impl std::fmt::Display for Count {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            u128::MAX => f.write_str("more than 3.4e38"),
            n if n >= 10u128.pow(16) => write!(f, "{}{}", self.1, Num(n as f64)),
            n => write!(f, "{}{n}", self.1),
        }
    }
}

/// A number for a message or a table as `{}` prints it, but in scientific notation where that
/// would be long or mostly zeros (|x| ≥ 10¹⁶ or 0 < |x| < 10⁻⁴): `1e300`, not 301 digits.
/// Width and alignment apply (`{:>10}`). The messages of `motile-mesh`, `motile-models` and the
/// `motile` tool print their numbers with it (`motile-solvers`, which depends on no mesh, keeps
/// its own copy).
///
/// ```
/// use motile_mesh::Num;
/// assert_eq!(Num(1e300).to_string(), "1e300");
/// assert_eq!(Num(0.25).to_string(), "0.25");
/// assert_eq!(format!("{:>6}", Num(2e-5)), "  2e-5");
/// ```
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        let s = if a.is_finite() && a != 0.0 && !(1e-4..1e16).contains(&a) {
            format!("{:e}", self.0)
        } else {
            format!("{}", self.0)
        };
        f.pad(&s)
    }
}

#[cfg(test)]
mod tests {
    use super::{Count, IoAction, Num};

    /// Scientific notation exactly outside `[10⁻⁴, 10¹⁶)` in magnitude, for either sign; zero,
    /// NaN and infinities as `{}` prints them; width and alignment apply.
    #[test]
    fn num_switches_notation_at_the_documented_bounds() {
        for (x, s) in [
            (1e-4, "0.0001"),
            (9.99e-5, "9.99e-5"),
            (-9.99e-5, "-9.99e-5"),
            (9.9e15, "9900000000000000"),
            (1e16, "1e16"),
            (-1e16, "-1e16"),
            (0.0, "0"),
            (-2.5, "-2.5"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(Num(x).to_string(), s, "{x}");
        }
        assert_eq!(format!("{:<7}|", Num(1e20)), "1e20   |");
    }

    /// Counts are exact below 10¹⁶ (after the qualifier), in scientific notation from there,
    /// and `u128::MAX` (an overflowed count) is `more than 3.4e38` without the qualifier.
    #[test]
    fn counts_for_messages() {
        assert_eq!(Count(123, "about ").to_string(), "about 123");
        assert_eq!(
            Count(10u128.pow(16) - 1, "").to_string(),
            "9999999999999999"
        );
        assert_eq!(Count(10u128.pow(16), "about ").to_string(), "about 1e16");
        assert_eq!(Count(u128::MAX - 1, "").to_string(), "3.402823669209385e38");
        assert_eq!(Count(u128::MAX, "about ").to_string(), "more than 3.4e38");
    }

    #[test]
    fn io_actions_read_as_verbs() {
        let all = [
            IoAction::Read,
            IoAction::Create,
            IoAction::Write,
            IoAction::Rename,
            IoAction::Remove,
        ];
        let words: Vec<String> = all.iter().map(ToString::to_string).collect();
        assert_eq!(
            words,
            [
                "read",
                "create",
                "write",
                "rename the written file to",
                "remove"
            ]
        );
    }
}
