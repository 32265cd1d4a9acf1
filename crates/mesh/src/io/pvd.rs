//! `.pvd` time-series collections (ParaView's `Collection` format).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use quick_xml::Reader;
use quick_xml::events::Event;

use super::{
    Field, VtuWriter, escape_attribute, first_non_xml_char, parse_error, read_file, write_atomic,
    xml_attribute,
};
use crate::error::{MeshError, Result};
use crate::mesh::QuadMesh;

/// One entry of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// The model time of the data set.
    pub time: f64,
    /// The data set's file, relative to the directory of the `.pvd` (with `/` separators), or
    /// absolute.
    pub file: String,
}

/// Writes a `.pvd` collection that grows by one entry per output step.
///
/// After every [`PvdWriter::add`] the whole collection is rewritten atomically (temporary file,
/// then rename), so at any moment the `.pvd` on disk is complete and valid, and lists only files
/// that were completely written before it — a crashed run leaves a collection ParaView opens.
///
/// # Examples
/// ```
/// use motile_mesh::{rectangle, io::{Field, PvdWriter, VtuFormat, VtuWriter, read_pvd}};
/// let dir = std::env::temp_dir().join(format!("motile-pvd-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).ok();
/// let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 4, 4)?;
/// let mut vtu = VtuWriter::new(VtuFormat::Binary);
/// let mut pvd = PvdWriter::create(dir.join("run.pvd"))?;
/// let mut u = vec![0.0; mesh.num_vertices()];
/// for step in 0..3 {
///     u.iter_mut().for_each(|x| *x += 1.0);
///     pvd.write_step(0.1 * step as f64, &format!("u_{step:05}.vtu"), &mut vtu, &mesh, &[Field::point_scalar("u", &u)])?;
/// }
/// assert_eq!(read_pvd(dir.join("run.pvd"))?.len(), 3);
/// # std::fs::remove_dir_all(&dir).ok();
/// # Ok::<(), motile_mesh::MeshError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<PvdEntry>,
    buf: String,
}

impl PvdWriter {
    /// Starts an empty collection at `path` (written at once, replacing any file there).
    ///
    /// # Errors
    /// [`MeshError::Io`] if the file cannot be written.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        Self::with_entries(path, Vec::new())
    }

    /// Continues the collection at `path` after a restart: keeps its entries with
    /// `time <= up_to` (the time of the checkpoint) and rewrites it.
    ///
    /// # Errors
    /// [`MeshError::InvalidParameter`] for a non-finite `up_to` (nothing is read or written),
    /// and those of [`read_pvd`] and [`PvdWriter::create`].
    pub fn resume(path: impl AsRef<Path>, up_to: f64) -> Result<Self> {
        // A NaN bound would keep nothing and rewrite the file empty.
        if !up_to.is_finite() {
            return Err(bad_time(up_to));
        }
        let mut entries = read_pvd(path.as_ref())?;
        entries.retain(|e| e.time <= up_to);
        Self::with_entries(path, entries)
    }

    /// A collection with the given entries (validated and written at once).
    ///
    /// # Errors
    /// [`MeshError::InvalidParameter`] for a non-finite time or a file name with a character XML
    /// cannot hold (a control character other than tab, newline and carriage return, which are
    /// written as character references and read back), [`MeshError::Io`] if the file cannot be
    /// written.
    pub fn with_entries(path: impl AsRef<Path>, entries: Vec<PvdEntry>) -> Result<Self> {
        if let Some(e) = entries.iter().find(|e| !e.time.is_finite()) {
            return Err(bad_time(e.time));
        }
        if let Some(e) = entries
            .iter()
            .find(|e| first_non_xml_char(&e.file).is_some())
        {
            return Err(bad_file(&e.file));
        }
        let mut w = Self {
            path: path.as_ref().to_path_buf(),
            entries,
            buf: String::new(),
        };
        w.flush()?;
        Ok(w)
    }

    /// The `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The entries so far.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// The directory that relative entries refer to (the `.pvd`'s own).
    pub fn directory(&self) -> &Path {
        match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        }
    }

    /// Adds the data set `file` at `time` and rewrites the collection.
    ///
    /// `file` is relative to the `.pvd`'s directory; an absolute path inside that directory is
    /// made relative. On error the entry is not kept.
    ///
    /// # Errors
    /// [`MeshError::InvalidParameter`] for a non-finite time, a file name that is not UTF-8 or
    /// one with a character XML cannot hold (as for [`PvdWriter::with_entries`]),
    /// [`MeshError::Io`] if the collection cannot be written.
    pub fn add(&mut self, time: f64, file: impl AsRef<Path>) -> Result<()> {
        if !time.is_finite() {
            return Err(bad_time(time));
        }
        let file = file.as_ref();
        let file = file.strip_prefix(self.directory()).unwrap_or(file);
        let name = file.to_str().ok_or_else(|| MeshError::InvalidParameter {
            name: "pvd entry",
            reason: format!("{} is not valid UTF-8", file.display()),
        })?;
        let name = if std::path::MAIN_SEPARATOR == '/' {
            name.to_owned()
        } else {
            name.replace(std::path::MAIN_SEPARATOR, "/")
        };
        if first_non_xml_char(&name).is_some() {
            return Err(bad_file(&name));
        }
        self.entries.push(PvdEntry { time, file: name });
        if let Err(e) = self.flush() {
            self.entries.pop();
            return Err(e);
        }
        Ok(())
    }

    /// Writes `mesh` and `fields` to `file_name` in the `.pvd`'s directory with `writer`, then
    /// adds it at `time`: the usual output step of a model. Returns the path written.
    ///
    /// # Errors
    /// Those of [`VtuWriter::write`] and [`PvdWriter::add`].
    pub fn write_step(
        &mut self,
        time: f64,
        file_name: &str,
        writer: &mut VtuWriter,
        mesh: &QuadMesh,
        fields: &[Field<'_>],
    ) -> Result<PathBuf> {
        if !time.is_finite() {
            return Err(bad_time(time));
        }
        // Checked before the data set is written: a name the collection cannot list would
        // leave a file that no entry refers to.
        if first_non_xml_char(file_name).is_some() {
            return Err(bad_file(file_name));
        }
        let path = self.directory().join(file_name);
        writer.write(&path, mesh, fields)?;
        self.add(time, file_name)?;
        Ok(path)
    }

    fn flush(&mut self) -> Result<()> {
        self.buf.clear();
        self.buf.push_str(concat!(
            "<?xml version=\"1.0\"?>\n",
            "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n",
            "  <Collection>\n"
        ));
        for e in &self.entries {
            let _ = writeln!(
                self.buf,
                "    <DataSet timestep=\"{:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
                e.time,
                escape_attribute(&e.file)
            );
        }
        self.buf.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, self.buf.as_bytes())
    }
}

/// A file name that XML cannot hold (see [`first_non_xml_char`]); a tab, newline or carriage
/// return is written as a character reference and read back.
fn bad_file(file: &str) -> MeshError {
    MeshError::InvalidParameter {
        name: "pvd entry",
        reason: format!(
            "{file:?} has a control character other than tab, newline and carriage return \
             (or U+FFFE, U+FFFF), which XML 1.0 cannot hold"
        ),
    }
}

fn bad_time(time: f64) -> MeshError {
    MeshError::InvalidParameter {
        name: "pvd time",
        reason: format!("{time} is not finite"),
    }
}

/// Reads the entries of a `.pvd` collection, in file order.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read, [`MeshError::Parse`] (with the line) if it is
/// not a well-formed collection.
pub fn read_pvd(path: impl AsRef<Path>) -> Result<Vec<PvdEntry>> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    let line_of = |pos: u64| {
        let pos = usize::try_from(pos).unwrap_or(usize::MAX).min(bytes.len());
        1 + bytes[..pos].iter().filter(|&&b| b == b'\n').count()
    };
    let mut reader = Reader::from_reader(&bytes[..]);
    let mut entries = Vec::new();
    let (mut depth, mut collection) = (0usize, false);
    loop {
        let event = reader.read_event().map_err(|e| {
            parse_error(
                path,
                line_of(reader.error_position()),
                format!("malformed XML: {e}"),
            )
        })?;
        let (e, empty) = match event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                depth = depth.saturating_sub(1);
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        if !empty {
            depth += 1;
        }
        let line = line_of(reader.buffer_position());
        match e.local_name().as_ref() {
            "Collection" => collection = true,
            "DataSet" => {
                let get = |key: &str| {
                    xml_attribute(&e, key)
                        .map_err(|m| parse_error(path, line, format!("DataSet: {m}")))
                };
                let time = get("timestep")?
                    .and_then(|t| t.trim().parse::<f64>().ok())
                    .filter(|t| t.is_finite())
                    .ok_or_else(|| {
                        parse_error(path, line, "DataSet without a valid (finite) timestep")
                    })?;
                let file = get("file")?
                    .ok_or_else(|| parse_error(path, line, "DataSet without a file"))?;
                entries.push(PvdEntry { time, file });
            }
            _ => {}
        }
    }
    if depth != 0 {
        return Err(parse_error(
            path,
            line_of(u64::MAX),
            "the file ends early (truncated?)",
        ));
    }
    if !collection {
        return Err(parse_error(path, 1, "no <Collection> element"));
    }
    Ok(entries)
}
