//! Mesh files: VTK XML `.vtu` (write and read), `.pvd` time-series collections (write and read),
//! and Gmsh `.msh` 4.1 and 2.2 ASCII (read).
//!
//! - [`write_vtu`] / [`VtuWriter`]: the mesh with named point and cell fields ([`Field`]), scalars
//!   and 2-vectors, in [`VtuFormat::Ascii`] or [`VtuFormat::Binary`]. A [`VtuWriter`] keeps its
//!   buffers, so a model writing its nodal fields every N steps allocates nothing after the first
//!   file.
//! - [`PvdWriter`]: a `.pvd` collection of `(time, file)` entries, rewritten after every entry.
//! - [`read_vtu`], [`read_msh`] and [`read_mesh`] (by extension) return a [`ReadMesh`]: the
//!   validated mesh, the point and cell fields found in the file, the cells that had to be
//!   reoriented, and warnings for the caller to show.
//!
//! # Conventions
//! - **Every file is written atomically**: the bytes go to a temporary file in the same directory
//!   (`.NAME.PID.N.tmp`), which is then renamed over `NAME`. A run that crashes mid-write leaves
//!   the previous version of the file (or none), never a half-written one; a `.pvd` therefore
//!   always lists complete `.vtu` files. Files are not `fsync`ed (that would make frequent output
//!   slow): the guarantee is against the process dying, not against power loss.
//! - `.vtu` files are `UnstructuredGrid`, `version="1.0"`, `byte_order="LittleEndian"`,
//!   `header_type="UInt64"`. Points are `Float64` with 3 components (z = 0); cells are `VTK_QUAD`
//!   (type 9) with `Int64` connectivity and offsets and `UInt8` types; fields are `Float64`, and a
//!   2-vector is written with 3 components and z = 0, as ParaView expects for vectors.
//! - Field names (`.vtu`) and file names (`.pvd`) are XML attributes, escaped so that they read
//!   back exactly: `<`, `>`, `&`, `'`, `"` as entities, and a tab, newline or carriage return as
//!   a character reference (`&#9;`, `&#10;`, `&#13;`) — written literally, XML attribute-value
//!   normalisation would turn each into a space. A name with a character XML 1.0 cannot hold at
//!   all (another control character, U+FFFE, U+FFFF) is refused. The readers decode character
//!   references and entities, and a malformed attribute value is a [`MeshError::Parse`].
//! - [`VtuFormat::Ascii`] writes every `f64` in Rust's shortest round-trip form (`{:?}`), so an
//!   ASCII file reads back bit for bit too, in VTK as well (subnormals included). A NaN or
//!   infinity is written as `NaN`, `inf`, `-inf`, which this reader and meshio read back, but
//!   VTK 9.7 reads `-inf` as `+inf`: write fields that may blow up in binary.
//!   [`VtuFormat::Binary`] writes `format="binary"` arrays inline: base64 of a UInt64 byte
//!   count followed by the little-endian values, uncompressed — the layout VTK, ParaView and
//!   meshio all read.
//! - The `.vtu` reader accepts what VTK, ParaView and meshio write: `ascii`, inline `binary`
//!   and `appended` arrays (`raw` or `base64`), `UInt32` or `UInt64` headers, either byte order,
//!   uncompressed or `vtkZLibDataCompressor` data (meshio's default), any integer or float
//!   type. Cells of dimension 0 or 1 (vertices, lines) are ignored; any other non-quad cell is an
//!   error naming the cell. Points used by no quad are dropped (with a warning), and so are
//!   their point-data values. The mesh must lie in a plane `z = const`.
//! - The Gmsh reader takes ASCII MSH 4.1 and 2.x. Quads are element type 3; lines (types 1, 8,
//!   26, 27, 28) only mark boundary edges, points (15) are ignored, any other element (a
//!   triangle, a 9-node quad, a volume element) is an error naming the element and its line.
//!   Nodes that no quad uses are dropped. Physical groups are read as deal.II reads them (see
//!   [`read_msh`]): the quads' groups and entities as the cell fields `gmsh:physical` and
//!   `gmsh:geometrical`, the lines' groups as [`ReadMesh::boundary_ids`], the names as
//!   [`ReadMesh::physical_names`]; other sections are skipped.
//! - Validation on read is that of [`QuadMesh::new_reorienting`]: clockwise cells are reversed
//!   (listed in [`ReadMesh::reoriented`] and reported in [`ReadMesh::warnings`]); out-of-range
//!   node references, degenerate, duplicate or non-manifold cells and disconnected meshes are
//!   errors. Malformed or truncated files give [`MeshError::Parse`] with the line; invalid meshes
//!   give [`MeshError::InvalidMeshFile`] naming the cell (VTK cell index or Gmsh element tag, with
//!   its line).
//!
//! # Why these crates
//! The formats are written and parsed here on top of `quick-xml` (XML events, escaping), `base64`
//! and `flate2` (zlib, for compressed `.vtu` from meshio and ParaView), rather than with `vtkio`
//! or `mshio`. `vtkio` 0.7 is still a release candidate; it brings a second copy of `quick-xml`
//! (0.36) and `base64` (0.22) plus `serde`, `nom` and `byteorder`, converts our fields through
//! its own data model, and its errors carry no line or cell, which the reader must name. `mshio`
//! (0.4, on `nom` 5, `num` 0.3 and `thiserror` 1) reads only MSH 4.1 (ASCII and binary), so MSH
//! 2.2 would need a second parser anyway, and its errors name neither line nor element; the one
//! thing we give up is binary MSH 4.1, which is refused with a message to save as ASCII. Both
//! formats are small and line- or element-structured, and owning these ~2000 lines lets every
//! error name its place, the writer reuse its buffers, and the round trip be exact; the output is
//! checked against meshio by `.ci/check_meshio.py`.
//!
//! # Example
//! ```
//! use motile_mesh::{disk, Point2};
//! use motile_mesh::io::{read_vtu, write_vtu, Field, VtuFormat};
//! let mesh = disk(Point2::origin(), 1.0, 2)?;
//! let u: Vec<f64> = mesh.vertices().iter().map(|p| p.x * p.y).collect();
//! let dir = std::env::temp_dir().join(format!("motile-io-doc-{}", std::process::id()));
//! # use motile_mesh::{IoAction, MeshError};
//! std::fs::create_dir_all(&dir)
//!     .map_err(|e| MeshError::Io { action: IoAction::Create, path: dir.clone(), source: e })?;
//! let path = dir.join("disk.vtu");
//! write_vtu(&path, &mesh, &[Field::point_scalar("u", &u)], VtuFormat::Binary)?;
//! let read = read_vtu(&path)?;
//! assert_eq!(read.mesh.vertices(), mesh.vertices());
//! assert_eq!(read.point_scalar("u"), Some(&u[..]));
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), motile_mesh::MeshError>(())
//! ```

mod gmsh;
mod pvd;
mod vtu;

use std::borrow::Cow;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Point2, Vector2};

use crate::error::{IoAction, MeshError, Result};
use crate::mesh::QuadMesh;

pub use gmsh::{read_msh, read_msh_str};
pub use pvd::{PvdEntry, PvdWriter, read_pvd};
pub use vtu::{VtuFormat, VtuWriter, read_vtu, read_vtu_bytes, write_vtu};

/// A named field to write: a borrowed slice of nodal or cell values.
///
/// Construct with the shorthands ([`Field::point_scalar`] …) or as a struct literal.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// The name shown in ParaView (any text; escaped in the file). Names must be unique among the
    /// point fields and among the cell fields of one file.
    pub name: &'a str,
    /// The values.
    pub data: FieldData<'a>,
}

/// The values of a [`Field`]: one per vertex (point data) or one per cell (cell data).
#[derive(Debug, Clone, Copy)]
pub enum FieldData<'a> {
    /// One scalar per vertex.
    PointScalar(&'a [f64]),
    /// One 2-vector per vertex (written with 3 components, z = 0).
    PointVector(&'a [Vector2<f64>]),
    /// One scalar per cell.
    CellScalar(&'a [f64]),
    /// One 2-vector per cell (written with 3 components, z = 0).
    CellVector(&'a [Vector2<f64>]),
}

impl<'a> Field<'a> {
    /// A scalar per vertex.
    pub fn point_scalar(name: &'a str, values: &'a [f64]) -> Self {
        Self {
            name,
            data: FieldData::PointScalar(values),
        }
    }
    /// A 2-vector per vertex.
    pub fn point_vector(name: &'a str, values: &'a [Vector2<f64>]) -> Self {
        Self {
            name,
            data: FieldData::PointVector(values),
        }
    }
    /// A scalar per cell.
    pub fn cell_scalar(name: &'a str, values: &'a [f64]) -> Self {
        Self {
            name,
            data: FieldData::CellScalar(values),
        }
    }
    /// A 2-vector per cell.
    pub fn cell_vector(name: &'a str, values: &'a [Vector2<f64>]) -> Self {
        Self {
            name,
            data: FieldData::CellVector(values),
        }
    }
}

impl FieldData<'_> {
    /// Number of entries (vertices or cells).
    pub fn len(&self) -> usize {
        match self {
            Self::PointScalar(v) | Self::CellScalar(v) => v.len(),
            Self::PointVector(v) | Self::CellVector(v) => v.len(),
        }
    }
    /// Whether there are no entries.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Whether the values live on the vertices (else on the cells).
    pub fn on_points(&self) -> bool {
        matches!(self, Self::PointScalar(_) | Self::PointVector(_))
    }
}

/// A field read from a file: `num_components` values per entry, entry-major.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadField {
    /// The field's name in the file.
    pub name: String,
    /// Components per entry (1 for a scalar, 3 for a vector written by VTK tools).
    pub num_components: usize,
    /// The values, `values[num_components * entry + component]`.
    pub values: Vec<f64>,
    /// Where the first NaN or infinite value among `values` is in the file: its index in the
    /// file's array and the line of the array (`None` if all are finite).
    pub(crate) non_finite: Option<NonFiniteAt>,
}

/// Where a field's first non-finite value is in the file it was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NonFiniteAt {
    /// The value's index in the file's array.
    pub(crate) index: usize,
    /// The line of the array's element.
    pub(crate) line: usize,
}

impl ReadField {
    /// The values, if this is a scalar field.
    pub fn as_scalar(&self) -> Option<&[f64]> {
        (self.num_components == 1).then_some(&self.values[..])
    }
    /// The first two components of each entry, if this field has 2 or 3 components.
    pub fn to_vectors(&self) -> Option<Vec<Vector2<f64>>> {
        let n = self.num_components;
        (n == 2 || n == 3).then(|| {
            self.values
                .chunks_exact(n)
                .map(|c| Vector2::new(c[0], c[1]))
                .collect()
        })
    }
}

/// What a reader returns: the validated mesh, the fields of the file, and what was repaired.
#[derive(Debug, Clone)]
pub struct ReadMesh {
    /// The mesh (counter-clockwise cells; reference coordinates = the coordinates read).
    pub mesh: QuadMesh,
    /// Point data, one entry per mesh vertex (in the mesh's vertex order), in file order.
    pub point_fields: Vec<ReadField>,
    /// Cell data, one entry per mesh cell, in file order.
    pub cell_fields: Vec<ReadField>,
    /// Mesh cells that were clockwise in the file and have been reversed.
    pub reoriented: Vec<usize>,
    /// The physical groups a Gmsh file names (`$PhysicalNames`), in file order; empty for a
    /// `.vtu` file.
    pub physical_names: Vec<PhysicalName>,
    /// For each boundary edge of the mesh, in the order of [`QuadMesh::boundary_edges`], the
    /// physical tag of the Gmsh line element lying on it (what deal.II's `GridIn` makes the
    /// boundary id): `None` where no line element of a physical group covers the edge, and
    /// for every edge of a `.vtu` file.
    pub boundary_ids: Vec<Option<i64>>,
    /// Human-readable notes on what the reader repaired or dropped (reoriented cells, unused
    /// points, ignored elements), for the caller to show.
    pub warnings: Vec<String>,
}

/// A named physical group of a Gmsh file (`$PhysicalNames`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PhysicalName {
    /// Dimension of its elements: 0 points, 1 lines (boundary markers), 2 surfaces (regions).
    pub dim: u8,
    /// The physical tag (the values of the cell field `gmsh:physical` and of
    /// [`ReadMesh::boundary_ids`]).
    pub tag: i64,
    /// The name, without its quotes.
    pub name: String,
}

impl ReadMesh {
    /// The point field called `name`.
    pub fn point_field(&self, name: &str) -> Option<&ReadField> {
        self.point_fields.iter().find(|f| f.name == name)
    }
    /// The cell field called `name`.
    pub fn cell_field(&self, name: &str) -> Option<&ReadField> {
        self.cell_fields.iter().find(|f| f.name == name)
    }
    /// The scalar point field called `name` (one value per vertex).
    pub fn point_scalar(&self, name: &str) -> Option<&[f64]> {
        self.point_field(name).and_then(ReadField::as_scalar)
    }
    /// The scalar cell field called `name` (one value per cell), e.g. a Gmsh file's
    /// `gmsh:physical`.
    pub fn cell_scalar(&self, name: &str) -> Option<&[f64]> {
        self.cell_field(name).and_then(ReadField::as_scalar)
    }
    /// The 2-vector point field called `name` (the x and y components of a 2- or 3-component
    /// field).
    pub fn point_vector(&self, name: &str) -> Option<Vec<Vector2<f64>>> {
        self.point_field(name).and_then(ReadField::to_vectors)
    }
    /// Like [`ReadMesh::point_scalar`], for initial data that must be there.
    ///
    /// # Errors
    /// [`MeshError::MissingField`] naming the point fields the file has.
    pub fn require_point_scalar(&self, name: &str) -> Result<&[f64]> {
        self.point_scalar(name)
            .ok_or_else(|| MeshError::MissingField {
                name: name.to_owned(),
                components: 1,
                available: self.point_fields.iter().map(|f| f.name.clone()).collect(),
            })
    }

    /// The scalar point field called `name`, all of whose values must be finite (initial data:
    /// a NaN read from a file would otherwise surface later, far from the file).
    ///
    /// # Errors
    /// As [`ReadMesh::require_point_scalar`], and [`MeshError::NonFiniteField`] naming the
    /// field, the index of its first NaN or infinite value in the file and the line.
    pub fn require_finite_point_scalar(&self, name: &str) -> Result<&[f64]> {
        let values = self.require_point_scalar(name)?;
        match self.point_field(name).and_then(|f| f.non_finite) {
            Some(at) => Err(MeshError::NonFiniteField {
                name: name.to_owned(),
                index: at.index,
                line: at.line,
            }),
            None => Ok(values),
        }
    }
}

/// Reads a mesh file, choosing the format by extension: `.vtu` ([`read_vtu`]) or `.msh`
/// ([`read_msh`]).
///
/// # Errors
/// [`MeshError::NotAMeshFile`] for a directory or another extension, else those of the
/// reader.
pub fn read_mesh(path: impl AsRef<Path>) -> Result<ReadMesh> {
    let path = path.as_ref();
    if path.is_dir() {
        return Err(MeshError::NotAMeshFile {
            path: path.to_path_buf(),
            reason: "a directory, not a mesh file",
        });
    }
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("vtu") => read_vtu(path),
        Some("msh") => read_msh(path),
        _ => Err(MeshError::NotAMeshFile {
            path: path.to_path_buf(),
            reason: "unknown extension (expected .vtu or .msh)",
        }),
    }
}

/// Makes each temporary name unique within the process.
static TEMP_COUNTER: AtomicUsize = AtomicUsize::new(0);

/// Writes `bytes` to `path` atomically: to a temporary file in the same directory, then renamed.
///
/// # Errors
/// [`MeshError::Io`] naming `path` and what failed: creating the temporary file
/// ([`IoAction::Create`]), writing to it ([`IoAction::Write`]: a full disk) or renaming it over
/// `path` ([`IoAction::Rename`]: `path` is a directory); the previous file, if any, is then
/// intact.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |action| {
        move |source| MeshError::Io {
            action,
            path: path.to_path_buf(),
            source,
        }
    };
    let name = path.file_name().ok_or_else(|| {
        io(IoAction::Create)(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let (tmp, mut file) = loop {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{}.{n}.tmp", std::process::id()));
        let tmp = dir.join(tmp_name);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            // The error names the file asked for: the temporary name means nothing to the user.
            Err(e) => return Err(io(IoAction::Create)(e)),
        }
    };
    let written = file
        .write_all(bytes)
        .and_then(|()| file.flush())
        .map_err(io(IoAction::Write));
    drop(file);
    let renamed = written.and_then(|()| std::fs::rename(&tmp, path).map_err(io(IoAction::Rename)));
    if renamed.is_err() {
        // Best effort: the temporary file is garbage either way.
        let _ = std::fs::remove_file(&tmp);
    }
    renamed
}

/// Reads a whole file.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| MeshError::Io {
        action: IoAction::Read,
        path: path.to_path_buf(),
        source,
    })
}

/// `value` escaped for an XML attribute between double quotes: quick-xml's `escape` (`<`, `>`,
/// `&`, `'`, `"` as entities, a carriage return as `&#13;`) and a tab and a line feed as `&#9;`
/// and `&#10;`. Written literally, those three would read back as spaces (XML attribute-value
/// normalisation); as character references they are kept, by this crate's readers and by any
/// conforming parser (VTK's expat included).
pub(crate) fn escape_attribute(value: &str) -> Cow<'_, str> {
    let escaped = quick_xml::escape::escape(value);
    if escaped.contains(['\t', '\n']) {
        Cow::Owned(escaped.replace('\t', "&#9;").replace('\n', "&#10;"))
    } else {
        escaped
    }
}

/// The first character of `value` that an XML 1.0 document cannot hold at all, neither
/// literally nor as a character reference: a control character other than tab, line feed and
/// carriage return, or U+FFFE, U+FFFF. Such a name is refused rather than written into a file
/// that ParaView would reject.
pub(crate) fn first_non_xml_char(value: &str) -> Option<char> {
    value.chars().find(|&c| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
    })
}

/// The value of attribute `key` of an element, normalised as XML prescribes (character
/// references and the predefined entities decoded, so `&#9;`, `&#10;`, `&#13;` give back a tab,
/// a line feed and a carriage return); `None` if the element does not have it.
///
/// # Errors
/// A message naming the attribute if it is malformed (an unknown entity, an invalid character
/// reference, an `&` without `;`): such a value used to be taken as missing.
pub(crate) fn xml_attribute(
    e: &quick_xml::events::BytesStart<'_>,
    key: &str,
) -> std::result::Result<Option<String>, String> {
    for a in e.attributes() {
        let a = a.map_err(|err| format!("malformed attribute: {err}"))?;
        if a.key.as_ref() == key {
            return a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map(|v| Some(v.into_owned()))
                .map_err(|err| format!("attribute {key}: {err}"));
        }
    }
    Ok(None)
}

/// A parse error at a line of a file.
pub(crate) fn parse_error(path: &Path, line: usize, message: impl std::fmt::Display) -> MeshError {
    MeshError::Parse {
        path: path.to_path_buf(),
        message: format!("line {line}: {message}"),
    }
}

/// Drops the vertices no cell uses: returns the kept vertices' old indices, and renumbers `cells`.
pub(crate) fn compact_vertices(num_vertices: usize, cells: &mut [[usize; 4]]) -> Vec<usize> {
    let mut new_index = vec![usize::MAX; num_vertices];
    for cell in cells.iter() {
        for &v in cell {
            new_index[v] = 0;
        }
    }
    let mut kept = Vec::with_capacity(num_vertices);
    for (old, n) in new_index.iter_mut().enumerate() {
        if *n == 0 {
            *n = kept.len();
            kept.push(old);
        }
    }
    for cell in cells.iter_mut() {
        for v in cell.iter_mut() {
            *v = new_index[*v];
        }
    }
    kept
}

/// Builds and validates the mesh of a file, reorienting clockwise cells.
///
/// `cell_place(c)` and `vertex_place(v)` describe mesh cell `c` and mesh vertex `v` in the terms of
/// the file (element tag and line, node tag) for error messages and warnings.
pub(crate) fn build_mesh(
    path: &Path,
    vertices: Vec<Point2<f64>>,
    cells: Vec<[usize; 4]>,
    cell_place: &dyn Fn(usize) -> String,
    vertex_place: &dyn Fn(usize) -> String,
    warnings: &mut Vec<String>,
) -> Result<(QuadMesh, Vec<usize>)> {
    if cells.is_empty() {
        return Err(MeshError::Parse {
            path: path.to_path_buf(),
            message: "the file contains no quadrilateral cells".into(),
        });
    }
    let (mesh, reoriented) = QuadMesh::new_reorienting(vertices, cells).map_err(|e| {
        let place = match &e {
            MeshError::VertexOutOfRange { cell, .. }
            | MeshError::RepeatedVertex { cell, .. }
            | MeshError::DegenerateCell { cell, .. }
            | MeshError::Clockwise { cell }
            | MeshError::Disconnected { cell, .. }
            | MeshError::Overlap { cell, .. } => cell_place(*cell),
            MeshError::BoundaryIntersection { first, second } => format!(
                "boundary edges from {} to {} and from {} to {}",
                vertex_place(first[0]),
                vertex_place(first[1]),
                vertex_place(second[0]),
                vertex_place(second[1])
            ),
            MeshError::DuplicateCell { first, second } => {
                format!("{} and {}", cell_place(*first), cell_place(*second))
            }
            MeshError::NonManifoldEdge { a, b, cells } => format!(
                "edge from {} to {} in {}",
                vertex_place(*a),
                vertex_place(*b),
                cells
                    .iter()
                    .map(|&c| cell_place(c))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            MeshError::NonFiniteVertex { vertex }
            | MeshError::NonManifoldVertex { vertex, .. }
            | MeshError::UnusedVertex { vertex } => vertex_place(*vertex),
            _ => "mesh".to_owned(),
        };
        MeshError::InvalidMeshFile {
            path: path.to_path_buf(),
            place,
            error: Box::new(e),
        }
    })?;
    if !reoriented.is_empty() {
        warnings.push(format!(
            "{} clockwise cell(s) reoriented to counter-clockwise: {}",
            reoriented.len(),
            first_few(reoriented.iter().map(|&c| cell_place(c)))
        ));
    }
    Ok((mesh, reoriented))
}

/// How many items a warning lists before `and N more`.
const LISTED: usize = 5;

/// The first [`LISTED`] of `items`, joined by `, `, then `and N more` for the rest: the list a
/// warning shows.
pub(crate) fn first_few<T: std::fmt::Display>(items: impl ExactSizeIterator<Item = T>) -> String {
    let total = items.len();
    let mut list: Vec<String> = items.take(LISTED).map(|x| x.to_string()).collect();
    if total > LISTED {
        list.push(format!("and {} more", total - LISTED));
    }
    list.join(", ")
}

/// Checks that the points lie in one plane `z = const`; returns the first offender.
pub(crate) fn non_planar(z: impl IntoIterator<Item = f64>) -> Option<(usize, f64, f64)> {
    let mut z0 = None;
    for (i, z) in z.into_iter().enumerate() {
        match z0 {
            None => z0 = Some(z),
            Some(z0) if z != z0 => return Some((i, z, z0)),
            Some(_) => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::{Field, TEMP_COUNTER, first_few, write_atomic};
    use nalgebra::Vector2;
    use std::sync::atomic::Ordering;

    /// A temporary name already taken (by a crashed run's leftover, say) is skipped for the
    /// next number: the write succeeds, and the leftovers are left alone.
    #[test]
    fn write_atomic_skips_temporary_names_that_exist() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vtu");
        let next = TEMP_COUNTER.load(Ordering::Relaxed);
        let taken: Vec<_> = (next..next + 64)
            .map(|n| {
                dir.path()
                    .join(format!(".f.vtu.{}.{n}.tmp", std::process::id()))
            })
            .collect();
        for t in &taken {
            std::fs::write(t, b"leftover").unwrap();
        }
        write_atomic(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert!(
            taken
                .iter()
                .all(|t| std::fs::read(t).unwrap() == b"leftover")
        );
    }

    #[test]
    fn field_data_len_and_emptiness() {
        let v = [Vector2::new(1.0, 2.0); 3];
        for (field, len, on_points) in [
            (Field::point_scalar("a", &[]), 0, true),
            (Field::point_scalar("a", &[1.0, 2.0]), 2, true),
            (Field::point_vector("a", &v), 3, true),
            (Field::cell_scalar("a", &[1.0]), 1, false),
            (Field::cell_vector("a", &v[..0]), 0, false),
        ] {
            assert_eq!(field.data.len(), len);
            assert_eq!(field.data.is_empty(), len == 0);
            assert_eq!(field.data.on_points(), on_points);
        }
    }

    #[test]
    fn warnings_list_five_items_then_how_many_more() {
        assert_eq!(first_few(std::iter::empty::<u8>()), "");
        assert_eq!(first_few([1, 2, 3, 4, 5].iter()), "1, 2, 3, 4, 5");
        assert_eq!(
            first_few([1, 2, 3, 4, 5, 6].iter()),
            "1, 2, 3, 4, 5, and 1 more"
        );
        assert_eq!(
            first_few((10..20).map(|c| format!("cell {c}"))),
            "cell 10, cell 11, cell 12, cell 13, cell 14, and 5 more"
        );
    }
}
