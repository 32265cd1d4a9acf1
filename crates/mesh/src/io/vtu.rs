//! VTK XML `UnstructuredGrid` (`.vtu`) files: writer and reader. Conventions in [`crate::io`].

use std::borrow::Cow;
use std::fmt::Write as _;
use std::io::Read as _;
use std::path::Path;

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as B64;
use nalgebra::Point2;
use quick_xml::Reader;
use quick_xml::events::Event;

use super::{
    Field, FieldData, NonFiniteAt, ReadField, ReadMesh, build_mesh, compact_vertices,
    escape_attribute, first_non_xml_char, non_planar, parse_error, read_file, write_atomic,
    xml_attribute,
};
use crate::error::{MeshError, Result};
use crate::mesh::QuadMesh;

/// VTK cell type of a 4-node quadrilateral.
const VTK_QUAD: u8 = 9;

/// How a `.vtu` stores its arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VtuFormat {
    /// Human-readable text, every `f64` in shortest round-trip form (exact on reading back).
    Ascii,
    /// Inline base64 (`format="binary"`), uncompressed: about 2.5 times smaller than ASCII,
    /// and faster to write and read.
    #[default]
    Binary,
}

/// Writes `.vtu` files, keeping its buffers between files (so writing the fields of a model
/// every N steps allocates only for the first file).
///
/// # Examples
/// ```
/// use motile_mesh::{rectangle, io::{Field, VtuFormat, VtuWriter}};
/// let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2)?;
/// let u = vec![0.5; mesh.num_vertices()];
/// let mut writer = VtuWriter::new(VtuFormat::Ascii);
/// let text = String::from_utf8(writer.render(&mesh, &[Field::point_scalar("u", &u)])?.to_vec()).unwrap();
/// assert!(text.contains(r#"<DataArray type="Float64" Name="u" format="ascii">"#));
/// # Ok::<(), motile_mesh::MeshError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct VtuWriter {
    format: VtuFormat,
    out: String,
    raw: Vec<u8>,
}

/// Writes `mesh` and `fields` to the `.vtu` file `path` (atomically; see [`crate::io`]).
///
/// For repeated output prefer one [`VtuWriter`], which reuses its buffers.
///
/// # Errors
/// As [`VtuWriter::write`].
pub fn write_vtu(
    path: impl AsRef<Path>,
    mesh: &QuadMesh,
    fields: &[Field<'_>],
    format: VtuFormat,
) -> Result<()> {
    VtuWriter::new(format).write(path, mesh, fields)
}

impl VtuWriter {
    /// A writer producing `format`.
    pub fn new(format: VtuFormat) -> Self {
        Self {
            format,
            out: String::new(),
            raw: Vec::new(),
        }
    }

    /// The format this writer produces.
    pub fn format(&self) -> VtuFormat {
        self.format
    }

    /// Writes `mesh` (its current coordinates) and `fields` to `path`, atomically.
    ///
    /// # Errors
    /// [`MeshError::FieldLength`] if a field does not have one entry per vertex (point data) or
    /// per cell (cell data), [`MeshError::InvalidFieldName`] for an empty or repeated name or one
    /// with a character XML cannot hold (a control character other than tab, newline and
    /// carriage return, which are written as character references and read back), and
    /// [`MeshError::Io`] if the file cannot be written (the previous file, if any, is then intact).
    pub fn write(
        &mut self,
        path: impl AsRef<Path>,
        mesh: &QuadMesh,
        fields: &[Field<'_>],
    ) -> Result<()> {
        self.render(mesh, fields)?;
        write_atomic(path.as_ref(), self.out.as_bytes())
    }

    /// Renders the file into the writer's buffer and returns its bytes.
    ///
    /// # Errors
    /// [`MeshError::FieldLength`] or [`MeshError::InvalidFieldName`], as [`VtuWriter::write`].
    pub fn render(&mut self, mesh: &QuadMesh, fields: &[Field<'_>]) -> Result<&[u8]> {
        validate_fields(mesh, fields)?;
        self.out.clear();
        let (np, nc) = (mesh.num_vertices(), mesh.num_cells());
        self.out.push_str(concat!(
            "<?xml version=\"1.0\"?>\n",
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" ",
            "header_type=\"UInt64\">\n  <UnstructuredGrid>\n"
        ));
        let _ = writeln!(
            self.out,
            "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">"
        );
        for (tag, on_points) in [("PointData", true), ("CellData", false)] {
            if !fields.iter().any(|f| f.data.on_points() == on_points) {
                continue;
            }
            let _ = writeln!(self.out, "      <{tag}>");
            for f in fields.iter().filter(|f| f.data.on_points() == on_points) {
                match f.data {
                    FieldData::PointScalar(v) | FieldData::CellScalar(v) => {
                        self.float_array(Some(f.name), 1, v.iter().copied());
                    }
                    FieldData::PointVector(v) | FieldData::CellVector(v) => {
                        self.float_array(Some(f.name), 3, v.iter().flat_map(|w| [w.x, w.y, 0.0]));
                    }
                }
            }
            let _ = writeln!(self.out, "      </{tag}>");
        }
        self.out.push_str("      <Points>\n");
        self.float_array(
            None,
            3,
            mesh.vertices().iter().flat_map(|p| [p.x, p.y, 0.0]),
        );
        self.out.push_str("      </Points>\n      <Cells>\n");
        self.int_array(
            "connectivity",
            "Int64",
            4,
            mesh.cells().iter().flatten().map(|&v| v as u64),
        );
        self.int_array("offsets", "Int64", 1, (1..=nc).map(|c| 4 * c as u64));
        self.int_array("types", "UInt8", 1, (0..nc).map(|_| u64::from(VTK_QUAD)));
        self.out
            .push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
        Ok(self.out.as_bytes())
    }

    fn open_array(&mut self, ty: &str, name: Option<&str>, ncomp: usize) {
        let _ = write!(self.out, "        <DataArray type=\"{ty}\"");
        if let Some(name) = name {
            let _ = write!(self.out, " Name=\"{}\"", escape_attribute(name));
        }
        if ncomp != 1 {
            let _ = write!(self.out, " NumberOfComponents=\"{ncomp}\"");
        }
        let format = match self.format {
            VtuFormat::Ascii => "ascii",
            VtuFormat::Binary => "binary",
        };
        let _ = write!(self.out, " format=\"{format}\">");
    }

    fn float_array(&mut self, name: Option<&str>, ncomp: usize, values: impl Iterator<Item = f64>) {
        self.open_array("Float64", name, ncomp);
        match self.format {
            VtuFormat::Ascii => {
                for (i, x) in values.enumerate() {
                    let sep = if i % ncomp == 0 { "\n          " } else { " " };
                    let _ = write!(self.out, "{sep}{x:?}");
                }
                self.out.push_str("\n        ");
            }
            VtuFormat::Binary => {
                self.raw.clear();
                self.raw.extend_from_slice(&[0; 8]);
                for x in values {
                    self.raw.extend_from_slice(&x.to_le_bytes());
                }
                self.finish_binary();
            }
        }
        self.out.push_str("</DataArray>\n");
    }

    fn int_array(
        &mut self,
        name: &str,
        ty: &str,
        per_line: usize,
        values: impl Iterator<Item = u64>,
    ) {
        self.open_array(ty, Some(name), 1);
        match self.format {
            VtuFormat::Ascii => {
                for (i, x) in values.enumerate() {
                    let sep = if i % (8 * per_line) == 0 {
                        "\n          "
                    } else {
                        " "
                    };
                    let _ = write!(self.out, "{sep}{x}");
                }
                self.out.push_str("\n        ");
            }
            VtuFormat::Binary => {
                self.raw.clear();
                self.raw.extend_from_slice(&[0; 8]);
                let small = ty == "UInt8";
                for x in values {
                    if small {
                        self.raw.push(u8::try_from(x).unwrap_or(u8::MAX));
                    } else {
                        self.raw.extend_from_slice(&x.to_le_bytes());
                    }
                }
                self.finish_binary();
            }
        }
        self.out.push_str("</DataArray>\n");
    }

    /// Fills in the UInt64 byte-count header of `raw` and appends it base64-encoded, as one stream.
    fn finish_binary(&mut self) {
        let bytes = (self.raw.len() - 8) as u64;
        self.raw[..8].copy_from_slice(&bytes.to_le_bytes());
        self.out.push_str("\n          ");
        B64.encode_string(&self.raw, &mut self.out);
        self.out.push_str("\n        ");
    }
}

fn validate_fields(mesh: &QuadMesh, fields: &[Field<'_>]) -> Result<()> {
    for (i, f) in fields.iter().enumerate() {
        let (expected, entities) = if f.data.on_points() {
            (mesh.num_vertices(), "vertices")
        } else {
            (mesh.num_cells(), "cells")
        };
        if f.data.len() != expected {
            return Err(MeshError::FieldLength {
                name: f.name.to_owned(),
                found: f.data.len(),
                expected,
                entities,
            });
        }
        if f.name.is_empty() {
            return Err(MeshError::InvalidFieldName {
                name: String::new(),
                reason: "a field needs a name",
            });
        }
        if first_non_xml_char(f.name).is_some() {
            return Err(MeshError::InvalidFieldName {
                name: f.name.to_owned(),
                reason: "XML 1.0 cannot hold a control character other than tab, newline and \
                         carriage return, nor U+FFFE or U+FFFF",
            });
        }
        if fields[..i]
            .iter()
            .any(|g| g.name == f.name && g.data.on_points() == f.data.on_points())
        {
            return Err(MeshError::InvalidFieldName {
                name: f.name.to_owned(),
                reason: "two fields of the same kind (point or cell) have this name",
            });
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Reader

/// Reads a `.vtu` file with quadrilateral cells (see [`crate::io`] for what is accepted).
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read, [`MeshError::Parse`] (with the line) for
/// malformed, truncated or unsupported content and non-quad cells, and
/// [`MeshError::InvalidMeshFile`] (naming the VTK cell) for an invalid mesh.
pub fn read_vtu(path: impl AsRef<Path>) -> Result<ReadMesh> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    read_vtu_bytes(&bytes, path)
}

/// Reads `.vtu` content from memory; `path` only names it in errors.
///
/// # Errors
/// As [`read_vtu`], except [`MeshError::Io`].
pub fn read_vtu_bytes(bytes: &[u8], path: &Path) -> Result<ReadMesh> {
    let doc = Document::parse(bytes, path)?;
    doc.build(path)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl DType {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "Int8" | "Char" => Self::I8,
            "UInt8" | "UChar" => Self::U8,
            "Int16" => Self::I16,
            "UInt16" => Self::U16,
            "Int32" => Self::I32,
            "UInt32" => Self::U32,
            "Int64" => Self::I64,
            "UInt64" => Self::U64,
            "Float32" => Self::F32,
            "Float64" => Self::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::I64 | Self::U64 | Self::F64 => 8,
        }
    }
    fn is_float(self) -> bool {
        matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary,
    Appended(usize),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    Points,
    Cells,
    PointData,
    CellData,
}

#[derive(Debug)]
struct Array {
    name: String,
    dtype: DType,
    ncomp: usize,
    encoding: Encoding,
    section: Section,
    line: usize,
    text: Vec<u8>,
}

/// How binary blocks are laid out.
#[derive(Debug, Clone, Copy)]
struct Layout {
    header8: bool,
    big_endian: bool,
    compressed: bool,
}

impl Layout {
    fn header_size(self) -> usize {
        if self.header8 { 8 } else { 4 }
    }
    fn uint(self, b: &[u8]) -> u64 {
        let mut a = [0u8; 8];
        let n = b.len().min(8);
        if self.big_endian {
            a[8 - n..].copy_from_slice(&b[..n]);
            u64::from_be_bytes(a)
        } else {
            a[..n].copy_from_slice(&b[..n]);
            u64::from_le_bytes(a)
        }
    }
    /// The `i`-th header word of `h`.
    fn word(self, h: &[u8], i: usize) -> std::result::Result<usize, String> {
        let s = self.header_size();
        let w = h.get(i * s..(i + 1) * s).ok_or("truncated block header")?;
        usize::try_from(self.uint(w)).map_err(|_| "block header out of range".to_owned())
    }
}

/// The appended-data section.
struct Appended<'a> {
    raw: bool,
    data: &'a [u8],
}

struct Document<'a> {
    layout: Layout,
    num_points: usize,
    num_cells: usize,
    arrays: Vec<Array>,
    appended: Option<Appended<'a>>,
}

/// Counts lines up to byte positions that only move forward.
struct LineCounter<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

impl LineCounter<'_> {
    fn at(&mut self, pos: u64) -> usize {
        let pos = usize::try_from(pos)
            .unwrap_or(usize::MAX)
            .min(self.text.len());
        if pos < self.pos {
            self.pos = 0;
            self.line = 1;
        }
        self.line += self.text[self.pos..pos]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.pos = pos;
        self.line
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn rfind(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).rposition(|w| w == needle)
}

impl<'a> Document<'a> {
    fn parse(bytes: &'a [u8], path: &Path) -> Result<Self> {
        let mut lines = LineCounter {
            text: bytes,
            pos: 0,
            line: 1,
        };
        // The XML before `<AppendedData`, whose raw payload need not be text.
        let (xml, appended) = match find(bytes, b"<AppendedData") {
            None => (bytes, None),
            Some(start) => {
                let line = lines.at(start as u64);
                let truncated = || {
                    parse_error(
                        path,
                        line,
                        "the file ends inside <AppendedData> (truncated?)",
                    )
                };
                let rest = &bytes[start..];
                let tag_end = rest.iter().position(|&b| b == b'>').ok_or_else(truncated)?;
                let tag = String::from_utf8_lossy(&rest[..tag_end]);
                let raw = tag.contains("encoding=\"raw\"") || tag.contains("encoding='raw'");
                let after = &rest[tag_end + 1..];
                let underscore = after
                    .iter()
                    .position(|&b| b == b'_')
                    .ok_or_else(truncated)?;
                let body = &after[underscore + 1..];
                let end = rfind(body, b"</AppendedData>").ok_or_else(truncated)?;
                if find(&body[end..], b"</VTKFile>").is_none() {
                    return Err(parse_error(
                        path,
                        line,
                        "the file ends before </VTKFile> (truncated?)",
                    ));
                }
                let mut data = &body[..end];
                if !raw {
                    while let Some((last, init)) = data.split_last() {
                        if !last.is_ascii_whitespace() {
                            break;
                        }
                        data = init;
                    }
                }
                (&bytes[..start], Some(Appended { raw, data }))
            }
        };
        let mut doc = Document {
            layout: Layout {
                header8: false,
                big_endian: false,
                compressed: false,
            },
            num_points: 0,
            num_cells: 0,
            arrays: Vec::new(),
            appended,
        };
        let mut reader = Reader::from_reader(xml);
        let mut stack: Vec<(String, usize)> = Vec::new();
        let mut current: Option<Array> = None;
        let (mut pieces, mut seen_root) = (0usize, false);
        loop {
            let event = reader.read_event().map_err(|e| {
                let line = lines.at(reader.error_position());
                let hint = if e.to_string().contains("end of input") {
                    " (truncated?)"
                } else {
                    ""
                };
                parse_error(path, line, format!("malformed XML: {e}{hint}"))
            })?;
            let line = lines.at(reader.buffer_position());
            let (e, empty) = match event {
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(_) => {
                    if let Some((name, _)) = stack.pop()
                        && name == "DataArray"
                        && let Some(a) = current.take()
                    {
                        doc.arrays.push(a);
                    }
                    continue;
                }
                Event::Text(t) => {
                    if let Some(a) = current.as_mut() {
                        a.text.extend_from_slice(t.as_bytes());
                    }
                    continue;
                }
                Event::CData(t) => {
                    if let Some(a) = current.as_mut() {
                        a.text.extend_from_slice(t.as_bytes());
                    }
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let name = e.local_name().as_ref().to_owned();
            let fail = |m: String| parse_error(path, line, m);
            let attr =
                |key: &str| xml_attribute(&e, key).map_err(|m| fail(format!("<{name}>: {m}")));
            match name.as_str() {
                "VTKFile" => {
                    seen_root = true;
                    match attr("type")?.as_deref() {
                        Some("UnstructuredGrid") => {}
                        other => {
                            return Err(fail(format!(
                                "a VTK file of type {other:?}; expected \"UnstructuredGrid\""
                            )));
                        }
                    }
                    doc.layout.big_endian = attr("byte_order")?.as_deref() == Some("BigEndian");
                    doc.layout.header8 = match attr("header_type")?.as_deref() {
                        None | Some("UInt32") => false,
                        Some("UInt64") => true,
                        Some(h) => return Err(fail(format!("unsupported header_type {h:?}"))),
                    };
                    doc.layout.compressed = match attr("compressor")?.as_deref() {
                        None | Some("") => false,
                        Some("vtkZLibDataCompressor") => true,
                        Some(c) => {
                            return Err(fail(format!(
                                "unsupported compressor {c:?} (only vtkZLibDataCompressor)"
                            )));
                        }
                    };
                }
                "Piece" => {
                    pieces += 1;
                    if pieces > 1 {
                        return Err(fail("more than one <Piece> is not supported".into()));
                    }
                    let count = |key: &str| -> Result<usize> {
                        attr(key)?
                            .and_then(|s| s.trim().parse().ok())
                            .ok_or_else(|| fail(format!("<Piece> lacks a valid {key}")))
                    };
                    doc.num_points = count("NumberOfPoints")?;
                    doc.num_cells = count("NumberOfCells")?;
                }
                "DataArray" => 'array: {
                    let section = match stack.last().map(|s| s.0.as_str()) {
                        Some("Points") => Section::Points,
                        Some("Cells") => Section::Cells,
                        Some("PointData") => Section::PointData,
                        Some("CellData") => Section::CellData,
                        // Field data (time values, names, ...) and faces of polyhedra: unused.
                        _ => break 'array,
                    };
                    let array_name = attr("Name")?.unwrap_or_default();
                    let fail_array = |m: &str| fail(format!("DataArray {array_name:?}: {m}"));
                    let ty = attr("type")?.unwrap_or_default();
                    let dtype = DType::parse(&ty)
                        .ok_or_else(|| fail_array(&format!("unsupported type {ty:?}")))?;
                    let ncomp = match attr("NumberOfComponents")? {
                        None => 1,
                        Some(s) => s
                            .trim()
                            .parse::<usize>()
                            .ok()
                            .filter(|&n| n > 0)
                            .ok_or_else(|| fail_array("invalid NumberOfComponents"))?,
                    };
                    let encoding = match attr("format")?.as_deref() {
                        Some("ascii") => Encoding::Ascii,
                        Some("binary") => Encoding::Binary,
                        Some("appended") => {
                            let offset = attr("offset")?
                                .and_then(|s| s.trim().parse().ok())
                                .ok_or_else(|| fail_array("appended without a valid offset"))?;
                            Encoding::Appended(offset)
                        }
                        other => {
                            return Err(fail_array(&format!("unsupported format {other:?}")));
                        }
                    };
                    let a = Array {
                        name: array_name.clone(),
                        dtype,
                        ncomp,
                        encoding,
                        section,
                        line,
                        text: Vec::new(),
                    };
                    if empty {
                        doc.arrays.push(a);
                    } else {
                        current = Some(a);
                    }
                }
                _ => {}
            }
            if !empty {
                stack.push((name, line));
            }
        }
        if !seen_root {
            return Err(parse_error(
                path,
                1,
                "not a VTK XML file (no <VTKFile> element)",
            ));
        }
        if doc.appended.is_none()
            && let Some((name, line)) = stack.last()
        {
            return Err(parse_error(
                path,
                *line,
                format!("the file ends inside <{name}> opened here (truncated?)"),
            ));
        }
        if pieces == 0 {
            return Err(parse_error(path, lines.at(u64::MAX), "no <Piece> element"));
        }
        Ok(doc)
    }

    /// The bytes of a binary or appended array.
    fn block(&self, a: &Array, expected: Option<usize>) -> std::result::Result<Vec<u8>, String> {
        match a.encoding {
            Encoding::Ascii => Err("not binary".into()),
            Encoding::Binary => {
                // Base64 may be wrapped over lines; usually it is one run, used as it is.
                let text = a.text.trim_ascii();
                let text: Cow<'_, [u8]> = if text.iter().any(u8::is_ascii_whitespace) {
                    text.iter()
                        .copied()
                        .filter(|b| !b.is_ascii_whitespace())
                        .collect()
                } else {
                    Cow::Borrowed(text)
                };
                decode_base64_block(&text, self.layout, expected)
            }
            Encoding::Appended(offset) => {
                let app = self
                    .appended
                    .as_ref()
                    .ok_or("appended array, but no <AppendedData>")?;
                let data = app.data.get(offset..).ok_or_else(|| {
                    format!("offset {offset} is beyond the appended data (truncated?)")
                })?;
                if app.raw {
                    decode_raw_block(data, self.layout, expected)
                } else {
                    decode_base64_block(data, self.layout, expected)
                }
            }
        }
    }

    /// The values of an array as `f64`, checking that there are `expected` of them.
    fn floats(&self, a: &Array, expected: usize, path: &Path) -> Result<Vec<f64>> {
        let fail = |m: String| parse_error(path, a.line, format!("DataArray {:?}: {m}", a.name));
        let values = match a.encoding {
            Encoding::Ascii => {
                let mut v = Vec::with_capacity(expected.min(a.text.len() / 2 + 1));
                for (i, t) in tokens(&a.text).enumerate() {
                    let x = std::str::from_utf8(t)
                        .ok()
                        .and_then(|s| s.parse::<f64>().ok());
                    v.push(x.ok_or_else(|| {
                        fail(format!(
                            "value {i} ({:?}) is not a number",
                            String::from_utf8_lossy(t)
                        ))
                    })?);
                }
                v
            }
            _ => {
                let bytes = self
                    .block(a, expected.checked_mul(a.dtype.size()))
                    .map_err(&fail)?;
                floats_of(&bytes, a.dtype, self.layout.big_endian)
            }
        };
        if values.len() != expected {
            return Err(fail(format!(
                "expected {expected} values, found {} (truncated or wrong size?)",
                values.len()
            )));
        }
        Ok(values)
    }

    /// The values of an integer array, checking the count if `expected` is given.
    fn ints(&self, a: &Array, expected: Option<usize>, path: &Path) -> Result<Vec<i64>> {
        let fail = |m: String| parse_error(path, a.line, format!("DataArray {:?}: {m}", a.name));
        if a.dtype.is_float() {
            return Err(fail("must have an integer type".into()));
        }
        let values = match a.encoding {
            Encoding::Ascii => {
                let mut v = Vec::with_capacity(expected.unwrap_or(0).min(a.text.len() / 2 + 1));
                for (i, t) in tokens(&a.text).enumerate() {
                    let x = std::str::from_utf8(t)
                        .ok()
                        .and_then(|s| s.parse::<i64>().ok());
                    v.push(x.ok_or_else(|| {
                        fail(format!(
                            "value {i} ({:?}) is not an integer",
                            String::from_utf8_lossy(t)
                        ))
                    })?);
                }
                v
            }
            _ => {
                let bytes = self
                    .block(a, expected.and_then(|n| n.checked_mul(a.dtype.size())))
                    .map_err(&fail)?;
                ints_of(&bytes, a.dtype, self.layout.big_endian).map_err(fail)?
            }
        };
        if let Some(expected) = expected
            && values.len() != expected
        {
            return Err(fail(format!(
                "expected {expected} values, found {} (truncated or wrong size?)",
                values.len()
            )));
        }
        Ok(values)
    }

    fn find_array(&self, section: Section, name: Option<&str>) -> Option<&Array> {
        self.arrays
            .iter()
            .find(|a| a.section == section && name.is_none_or(|n| a.name == n))
    }

    fn build(&self, path: &Path) -> Result<ReadMesh> {
        let (np, nc) = (self.num_points, self.num_cells);
        let missing = |what: &str| MeshError::Parse {
            path: path.to_path_buf(),
            message: format!("no {what} array"),
        };
        // Points.
        let pa = self
            .find_array(Section::Points, None)
            .ok_or_else(|| missing("<Points>"))?;
        if pa.ncomp != 3 && pa.ncomp != 2 {
            return Err(parse_error(
                path,
                pa.line,
                "points must have 2 or 3 components",
            ));
        }
        let k = pa.ncomp;
        let xyz = self.floats(pa, np.saturating_mul(k), path)?;
        // Cells.
        let get = |n: &str| {
            self.find_array(Section::Cells, Some(n))
                .ok_or_else(|| missing(&format!("Cells/{n}")))
        };
        let (ca, oa, ta) = (get("connectivity")?, get("offsets")?, get("types")?);
        let offsets = self.ints(oa, Some(nc), path)?;
        let types = self.ints(ta, Some(nc), path)?;
        let total = offsets.last().map_or(Ok(0), |&o| {
            usize::try_from(o).map_err(|_| parse_error(path, oa.line, "negative offset"))
        })?;
        let conn = self.ints(ca, Some(total), path)?;
        let mut cells = Vec::with_capacity(nc);
        let mut file_cell = Vec::with_capacity(nc);
        let (mut start, mut ignored) = (0usize, 0usize);
        for (i, (&end, &ty)) in offsets.iter().zip(&types).enumerate() {
            let end = usize::try_from(end)
                .ok()
                .filter(|&e| e >= start && e <= conn.len())
                .ok_or_else(|| {
                    parse_error(
                        path,
                        oa.line,
                        format!(
                            "cell {i}: offset {end} is not between {start} and {}",
                            conn.len()
                        ),
                    )
                })?;
            let nodes = &conn[start..end];
            start = end;
            match ty {
                9 => {
                    if nodes.len() != 4 {
                        return Err(parse_error(
                            path,
                            ca.line,
                            format!("cell {i} is a quad (type 9) with {} points", nodes.len()),
                        ));
                    }
                    let mut cell = [0usize; 4];
                    for (c, &p) in cell.iter_mut().zip(nodes) {
                        *c = usize::try_from(p).ok().filter(|&p| p < np).ok_or_else(|| {
                            MeshError::InvalidMeshFile {
                                path: path.to_path_buf(),
                                place: format!("cell {i}"),
                                error: Box::new(MeshError::VertexOutOfRange {
                                    cell: i,
                                    vertex: usize::try_from(p).unwrap_or(usize::MAX),
                                    num_vertices: np,
                                }),
                            }
                        })?;
                    }
                    cells.push(cell);
                    file_cell.push(i);
                }
                // Vertices, poly-vertices, lines, poly-lines, quadratic/cubic/Lagrange curves.
                1 | 2 | 3 | 4 | 21 | 35 | 68 => ignored += 1,
                t => {
                    return Err(parse_error(
                        path,
                        ta.line,
                        format!(
                            "cell {i} is a {} (VTK type {t}); only quadrilaterals (VTK_QUAD, type 9) are supported",
                            vtk_cell_name(t)
                        ),
                    ));
                }
            }
        }
        let mut warnings = Vec::new();
        if ignored > 0 {
            warnings.push(format!("{ignored} vertex or line cell(s) ignored"));
        }
        let kept = compact_vertices(np, &mut cells);
        // Planarity of the points the cells use (the others are dropped below).
        if k == 3
            && let Some((i, z, z0)) = non_planar(kept.iter().map(|&o| xyz[3 * o + 2]))
        {
            return Err(parse_error(
                path,
                pa.line,
                format!(
                    "point {} has z = {z:?} but point {} has z = {z0:?}; the mesh must be planar",
                    kept[i], kept[0]
                ),
            ));
        }
        if kept.len() < np {
            warnings.push(format!(
                "{} point(s) used by no quadrilateral dropped, with their point data",
                np - kept.len()
            ));
        }
        let vertices: Vec<Point2<f64>> = kept
            .iter()
            .map(|&o| Point2::new(xyz[k * o], xyz[k * o + 1]))
            .collect();
        let mut point_fields = Vec::new();
        let mut cell_fields = Vec::new();
        for a in &self.arrays {
            let (n, index, out) = match a.section {
                Section::PointData => (np, &kept, &mut point_fields),
                Section::CellData => (nc, &file_cell, &mut cell_fields),
                Section::Points | Section::Cells => continue,
            };
            let all = self.floats(a, n.saturating_mul(a.ncomp), path)?;
            let m = a.ncomp;
            // The first non-finite value of the entries kept, numbered as in the file.
            let non_finite = if all.iter().all(|x| x.is_finite()) {
                None
            } else {
                let mut used = vec![index.len() == n; n];
                for &o in index.iter() {
                    used[o] = true;
                }
                all.iter()
                    .enumerate()
                    .find(|&(i, x)| !x.is_finite() && used[i / m.max(1)])
                    .map(|(i, _)| NonFiniteAt {
                        index: i,
                        line: a.line,
                    })
            };
            let values = if index.len() == n {
                all
            } else {
                index
                    .iter()
                    .flat_map(|&o| all[m * o..m * (o + 1)].iter().copied())
                    .collect()
            };
            out.push(ReadField {
                name: a.name.clone(),
                num_components: m,
                values,
                non_finite,
            });
        }
        let (mesh, reoriented) = build_mesh(
            path,
            vertices,
            cells,
            &|c| format!("cell {}", file_cell[c]),
            &|v| format!("point {}", kept[v]),
            &mut warnings,
        )?;
        Ok(ReadMesh {
            boundary_ids: vec![None; mesh.num_boundary_edges()],
            mesh,
            point_fields,
            cell_fields,
            reoriented,
            physical_names: Vec::new(),
            warnings,
        })
    }
}

fn tokens(text: &[u8]) -> impl Iterator<Item = &[u8]> {
    text.split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
}

fn b64_len(bytes: usize) -> usize {
    bytes.div_ceil(3).saturating_mul(4)
}

fn b64(text: &[u8]) -> std::result::Result<Vec<u8>, String> {
    B64.decode(text)
        .map_err(|e| format!("invalid base64 data: {e}"))
}

fn truncated(what: &str) -> String {
    format!("the {what} is cut short (truncated?)")
}

/// Decodes one base64 block (header, then data) from the start of `text`. VTK encodes the header
/// and the data of an uncompressed block either as one stream or as two; the padding of the
/// header's encoding tells which. A compressed block's header is always encoded on its own.
fn decode_base64_block(
    text: &[u8],
    layout: Layout,
    expected: Option<usize>,
) -> std::result::Result<Vec<u8>, String> {
    let hs = layout.header_size();
    let first = text
        .get(..b64_len(hs))
        .ok_or_else(|| truncated("block header"))?;
    let head = b64(first)?;
    if layout.compressed {
        let nblocks = layout.word(&head, 0)?;
        let hlen = nblocks
            .checked_add(3)
            .and_then(|n| n.checked_mul(hs))
            .ok_or("bad header")?;
        if b64_len(hlen) > text.len() {
            return Err(truncated("compressed block header"));
        }
        let hchars = b64_len(hlen);
        let header = b64(&text[..hchars])?;
        let csizes = compressed_sizes(&header, layout, nblocks)?;
        let total = checked_total(&csizes)?;
        let data_text = text
            .get(hchars..hchars.saturating_add(b64_len(total)))
            .ok_or_else(|| truncated("compressed data"))?;
        let data = b64(data_text)?;
        inflate(&header, &data, &csizes, layout, expected)
    } else {
        let n = layout.word(&head, 0)?;
        if n / 3 > text.len() / 4 + 1 {
            return Err(truncated("data block"));
        }
        check_expected(n, expected)?;
        let mut data = if first.contains(&b'=') {
            let t = text
                .get(first.len()..first.len() + b64_len(n))
                .ok_or_else(|| truncated("data block"))?;
            b64(t)?
        } else {
            let t = text
                .get(..b64_len(hs + n))
                .ok_or_else(|| truncated("data block"))?;
            let mut all = b64(t)?;
            all.drain(..hs.min(all.len()));
            all
        };
        if data.len() < n {
            return Err(truncated("data block"));
        }
        data.truncate(n);
        Ok(data)
    }
}

/// Decodes one raw (appended, unencoded) block from the start of `data`.
fn decode_raw_block(
    data: &[u8],
    layout: Layout,
    expected: Option<usize>,
) -> std::result::Result<Vec<u8>, String> {
    let hs = layout.header_size();
    if layout.compressed {
        let nblocks = layout.word(data, 0)?;
        let hlen = nblocks
            .checked_add(3)
            .and_then(|n| n.checked_mul(hs))
            .ok_or("bad header")?;
        let header = data
            .get(..hlen)
            .ok_or_else(|| truncated("compressed block header"))?;
        let csizes = compressed_sizes(header, layout, nblocks)?;
        let total = checked_total(&csizes)?;
        let body = data
            .get(hlen..hlen.saturating_add(total))
            .ok_or_else(|| truncated("compressed data"))?;
        inflate(header, body, &csizes, layout, expected)
    } else {
        let n = layout.word(data, 0)?;
        check_expected(n, expected)?;
        let body = data
            .get(hs..hs.saturating_add(n))
            .ok_or_else(|| truncated("data block"))?;
        Ok(body.to_vec())
    }
}

fn checked_total(sizes: &[usize]) -> std::result::Result<usize, String> {
    sizes
        .iter()
        .try_fold(0usize, |t, &c| t.checked_add(c))
        .ok_or_else(|| "bad compressed header".to_owned())
}

fn check_expected(n: usize, expected: Option<usize>) -> std::result::Result<(), String> {
    match expected {
        Some(e) if e != n => Err(format!(
            "expected {e} bytes of data, the block header says {n}"
        )),
        _ => Ok(()),
    }
}

fn compressed_sizes(
    header: &[u8],
    layout: Layout,
    nblocks: usize,
) -> std::result::Result<Vec<usize>, String> {
    (0..nblocks).map(|i| layout.word(header, 3 + i)).collect()
}

/// Inflates the zlib blocks of a compressed block (header `[n, block size, last size, sizes…]`).
fn inflate(
    header: &[u8],
    data: &[u8],
    csizes: &[usize],
    layout: Layout,
    expected: Option<usize>,
) -> std::result::Result<Vec<u8>, String> {
    let nblocks = csizes.len();
    let block = layout.word(header, 1)?;
    let last = layout.word(header, 2)?;
    let total = match nblocks {
        0 => 0,
        n => (n - 1)
            .checked_mul(block)
            .and_then(|t| t.checked_add(if last == 0 { block } else { last }))
            .ok_or("bad compressed header")?,
    };
    check_expected(total, expected)?;
    if checked_total(csizes)? > data.len() {
        return Err(truncated("compressed data"));
    }
    let mut out = Vec::with_capacity(total.min(data.len().saturating_mul(1032)));
    let mut at = 0;
    for (i, &c) in csizes.iter().enumerate() {
        let want = if i + 1 == nblocks && last != 0 {
            last
        } else {
            block
        };
        let before = out.len();
        flate2::read::ZlibDecoder::new(&data[at..at + c])
            .take(want as u64)
            .read_to_end(&mut out)
            .map_err(|e| format!("corrupt zlib data in block {i}: {e}"))?;
        if out.len() - before != want {
            return Err(format!(
                "zlib block {i} inflates to {} bytes, not {want}",
                out.len() - before
            ));
        }
        at += c;
    }
    Ok(out)
}

macro_rules! convert {
    ($bytes:expr, $t:ty, $big:expr, $f:expr) => {{
        const N: usize = std::mem::size_of::<$t>();
        $bytes
            .chunks_exact(N)
            .map(|c| {
                let mut a = [0u8; N];
                a.copy_from_slice(c);
                $f(if $big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                })
            })
            .collect()
    }};
}

fn floats_of(bytes: &[u8], t: DType, big: bool) -> Vec<f64> {
    match t {
        DType::I8 => convert!(bytes, i8, big, f64::from),
        DType::U8 => convert!(bytes, u8, big, f64::from),
        DType::I16 => convert!(bytes, i16, big, f64::from),
        DType::U16 => convert!(bytes, u16, big, f64::from),
        DType::I32 => convert!(bytes, i32, big, f64::from),
        DType::U32 => convert!(bytes, u32, big, f64::from),
        DType::I64 => convert!(bytes, i64, big, |x: i64| x as f64),
        DType::U64 => convert!(bytes, u64, big, |x: u64| x as f64),
        DType::F32 => convert!(bytes, f32, big, f64::from),
        DType::F64 => convert!(bytes, f64, big, |x: f64| x),
    }
}

fn ints_of(bytes: &[u8], t: DType, big: bool) -> std::result::Result<Vec<i64>, String> {
    Ok(match t {
        DType::I8 => convert!(bytes, i8, big, i64::from),
        DType::U8 => convert!(bytes, u8, big, i64::from),
        DType::I16 => convert!(bytes, i16, big, i64::from),
        DType::U16 => convert!(bytes, u16, big, i64::from),
        DType::I32 => convert!(bytes, i32, big, i64::from),
        DType::U32 => convert!(bytes, u32, big, i64::from),
        DType::I64 => convert!(bytes, i64, big, |x: i64| x),
        // Values beyond i64 are out of range for any index check anyway.
        DType::U64 => convert!(bytes, u64, big, |x: u64| i64::try_from(x)
            .unwrap_or(i64::MAX)),
        DType::F32 | DType::F64 => return Err("must have an integer type".into()),
    })
}

/// The name of a VTK cell type, for error messages.
fn vtk_cell_name(t: i64) -> &'static str {
    match t {
        5 => "triangle",
        6 => "triangle strip",
        7 => "polygon",
        8 => "pixel",
        10 => "tetrahedron",
        11 => "voxel",
        12 => "hexahedron",
        13 => "wedge",
        14 => "pyramid",
        22 => "quadratic triangle",
        23 => "quadratic (8-node) quad",
        28 => "biquadratic (9-node) quad",
        69 => "Lagrange triangle",
        70 => "Lagrange quadrilateral",
        _ => "non-quadrilateral cell",
    }
}
