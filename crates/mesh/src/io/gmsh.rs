//! Gmsh `.msh` files, ASCII MSH 4.1 and 2.x: reader. Conventions in [`crate::io`].

use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::path::Path;
use std::str::FromStr;

use nalgebra::Point2;

use super::{ReadMesh, build_mesh, compact_vertices, non_planar, parse_error, read_file};
use crate::error::{MeshError, Result};

/// Gmsh element type of a 4-node quadrangle.
const GMSH_QUAD: u32 = 3;

/// Reads a Gmsh `.msh` file (ASCII, format 4.1 or 2.x) with quadrangles.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read; [`MeshError::Parse`] (with the line) for a
/// malformed, truncated, binary or unsupported file, a non-quad 2D or 3D element, or a reference to
/// a node that does not exist; [`MeshError::InvalidMeshFile`] (naming the element and its line) for
/// an invalid mesh.
pub fn read_msh(path: impl AsRef<Path>) -> Result<ReadMesh> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    read_msh_str(&String::from_utf8_lossy(&bytes), path)
}

/// Reads `.msh` content from memory; `path` only names it in errors.
///
/// # Errors
/// As [`read_msh`], except [`MeshError::Io`].
pub fn read_msh_str(text: &str, path: &Path) -> Result<ReadMesh> {
    let mut p = Parser {
        lines: text.lines().enumerate(),
        last: 0,
        path,
    };
    let mut version = None;
    let mut nodes = Nodes::default();
    let mut quads = Quads::default();
    let (mut seen_nodes, mut seen_elements) = (false, false);
    let mut physical_names = false;
    while let Some((line, l)) = p.next() {
        let Some(section) = l.strip_prefix('$') else {
            return Err(p.err(line, format!("unexpected {l:?} outside a section")));
        };
        match section {
            "MeshFormat" => {
                let (fl, f) = p.need(section)?;
                let words: Vec<&str> = f.split_ascii_whitespace().collect();
                version = Some(match words.first().copied() {
                    Some("4.1") => Version::V41,
                    Some(v) if v.starts_with("2.") || v == "2" => Version::V2,
                    Some(v) => {
                        return Err(p.err(
                            fl,
                            format!("MSH format {v} is not supported (save as MSH 4.1 or 2.2)"),
                        ));
                    }
                    None => return Err(p.err(fl, "empty $MeshFormat")),
                });
                if words.get(1).copied() != Some("0") {
                    return Err(p.err(
                        fl,
                        "binary MSH files are not supported (save as ASCII, Mesh.Binary = 0)",
                    ));
                }
                p.end(section)?;
            }
            "Nodes" | "Elements" => {
                let v = version.ok_or_else(|| p.err(line, "no $MeshFormat before this section"))?;
                if section == "Nodes" {
                    seen_nodes = true;
                    match v {
                        Version::V41 => p.nodes_41(&mut nodes)?,
                        Version::V2 => p.nodes_2(&mut nodes)?,
                    }
                } else {
                    seen_elements = true;
                    match v {
                        Version::V41 => p.elements_41(&mut quads)?,
                        Version::V2 => p.elements_2(&mut quads)?,
                    }
                }
                p.end(section)?;
            }
            s if s.starts_with("End") => {
                return Err(p.err(line, format!("${s} without a matching opening")));
            }
            s => {
                physical_names |= s == "PhysicalNames";
                p.skip(s)?
            }
        }
    }
    if version.is_none() {
        return Err(p.err(1, "not a Gmsh file (no $MeshFormat)"));
    }
    if !(seen_nodes && seen_elements) {
        let missing = if seen_nodes { "$Elements" } else { "$Nodes" };
        return Err(p.err(p.last, format!("no {missing} section (truncated?)")));
    }
    // Node tags to indices.
    let mut cells = Vec::with_capacity(quads.tags.len());
    for (&(tag, line), nodes_of) in quads.tags.iter().zip(&quads.nodes) {
        let mut cell = [0usize; 4];
        for (c, &n) in cell.iter_mut().zip(nodes_of) {
            *c = *nodes.index.get(&n).ok_or_else(|| {
                p.err(
                    line,
                    format!("element {tag} refers to node {n}, which is not in $Nodes"),
                )
            })?;
        }
        cells.push(cell);
    }
    let kept = compact_vertices(nodes.coords.len(), &mut cells);
    let mut warnings = Vec::new();
    if physical_names {
        // Boundary and region markers: read nowhere, so say so rather than drop them silently.
        warnings.push(
            "physical groups ($PhysicalNames) are not read: the mesh is its quadrangles alone; \
             select parts of the boundary by position or normal in a boundary form's kernel"
                .to_string(),
        );
    }
    if kept.len() < nodes.coords.len() && !cells.is_empty() {
        warnings.push(format!(
            "{} node(s) used by no quadrangle dropped",
            nodes.coords.len() - kept.len()
        ));
    }
    if let Some((i, z, z0)) = non_planar(kept.iter().map(|&o| nodes.coords[o][2])) {
        return Err(MeshError::Parse {
            path: path.to_path_buf(),
            message: format!(
                "node {} has z = {z:?} but node {} has z = {z0:?}; the mesh must be planar",
                nodes.tags[kept[i]], nodes.tags[kept[0]]
            ),
        });
    }
    let vertices: Vec<Point2<f64>> = kept
        .iter()
        .map(|&o| Point2::new(nodes.coords[o][0], nodes.coords[o][1]))
        .collect();
    let (mesh, reoriented) = build_mesh(
        path,
        vertices,
        cells,
        &|c| {
            let (tag, line) = quads.tags[c];
            format!("element {tag} (line {line})")
        },
        &|v| format!("node {}", nodes.tags[kept[v]]),
        &mut warnings,
    )?;
    Ok(ReadMesh {
        mesh,
        point_fields: Vec::new(),
        cell_fields: Vec::new(),
        reoriented,
        warnings,
    })
}

#[derive(Debug, Clone, Copy)]
enum Version {
    V41,
    V2,
}

#[derive(Default)]
struct Nodes {
    tags: Vec<u64>,
    coords: Vec<[f64; 3]>,
    index: HashMap<u64, usize>,
}

impl Nodes {
    fn push(&mut self, p: &Parser<'_>, line: usize, tag: u64, xyz: [f64; 3]) -> Result<()> {
        match self.index.entry(tag) {
            Entry::Occupied(_) => Err(p.err(line, format!("node {tag} is defined twice"))),
            Entry::Vacant(v) => {
                v.insert(self.coords.len());
                self.tags.push(tag);
                self.coords.push(xyz);
                Ok(())
            }
        }
    }
}

/// The quadrangles read: (element tag, line) and node tags.
#[derive(Default)]
struct Quads {
    tags: Vec<(u64, usize)>,
    nodes: Vec<[u64; 4]>,
}

struct Parser<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    /// The last line number read.
    last: usize,
    path: &'a Path,
}

impl<'a> Parser<'a> {
    /// The next non-blank line, trimmed, with its 1-based number.
    fn next(&mut self) -> Option<(usize, &'a str)> {
        for (i, l) in self.lines.by_ref() {
            self.last = i + 1;
            let l = l.trim();
            if !l.is_empty() {
                return Some((i + 1, l));
            }
        }
        None
    }

    fn err(&self, line: usize, message: impl std::fmt::Display) -> MeshError {
        parse_error(self.path, line, message)
    }

    /// The next line inside `section`, or a truncation error.
    fn need(&mut self, section: &str) -> Result<(usize, &'a str)> {
        self.next().ok_or_else(|| {
            self.err(
                self.last,
                format!("the file ends inside ${section} (truncated?)"),
            )
        })
    }

    /// Expects `$End<section>`.
    fn end(&mut self, section: &str) -> Result<()> {
        let (line, l) = self.need(section)?;
        if l.strip_prefix("$End") == Some(section) {
            Ok(())
        } else {
            Err(self.err(line, format!("expected $End{section}, found {l:?}")))
        }
    }

    /// Skips an unknown section.
    fn skip(&mut self, section: &str) -> Result<()> {
        loop {
            let (_, l) = self.need(section)?;
            if l.strip_prefix("$End") == Some(section) {
                return Ok(());
            }
        }
    }

    /// Parses exactly `N` numbers from a line.
    fn numbers<T: FromStr + Copy + Default, const N: usize>(
        &self,
        line: usize,
        l: &str,
        what: &str,
    ) -> Result<[T; N]> {
        let mut out = [T::default(); N];
        let mut words = l.split_ascii_whitespace();
        for (i, o) in out.iter_mut().enumerate() {
            let w = words.next().ok_or_else(|| {
                self.err(line, format!("{what}: expected {N} numbers, found {i}"))
            })?;
            *o = w
                .parse()
                .map_err(|_| self.err(line, format!("{what}: {w:?} is not a valid number")))?;
        }
        Ok(out)
    }

    /// Parses all the numbers of a line.
    fn all_numbers(&self, line: usize, l: &str, what: &str) -> Result<Vec<u64>> {
        l.split_ascii_whitespace()
            .map(|w| {
                w.parse()
                    .map_err(|_| self.err(line, format!("{what}: {w:?} is not a valid tag")))
            })
            .collect()
    }

    fn count(&self, line: usize, n: u64) -> Result<usize> {
        usize::try_from(n).map_err(|_| self.err(line, "count out of range"))
    }

    fn nodes_41(&mut self, nodes: &mut Nodes) -> Result<()> {
        let (line, l) = self.need("Nodes")?;
        let [blocks, total, _, _] = self.numbers::<u64, 4>(line, l, "$Nodes header")?;
        let mut read = 0u64;
        for _ in 0..blocks {
            let (bl, b) = self.need("Nodes")?;
            let [dim, _, parametric, n] = self.numbers::<u64, 4>(bl, b, "node block header")?;
            let n = self.count(bl, n)?;
            let mut tags = Vec::with_capacity(n.min(1 << 20));
            for _ in 0..n {
                let (tl, t) = self.need("Nodes")?;
                tags.push((tl, self.numbers::<u64, 1>(tl, t, "node tag")?[0]));
            }
            for &(_, tag) in &tags {
                let (cl, c) = self.need("Nodes")?;
                let xyz = self.numbers::<f64, 3>(cl, c, &format!("coordinates of node {tag}"))?;
                // `dim` is an entity dimension, 0 to 3; anything else fails the count below.
                let expected = 3 + if parametric == 1 {
                    dim.min(4) as usize
                } else {
                    0
                };
                let found = c.split_ascii_whitespace().count();
                if found != expected {
                    return Err(self.err(
                        cl,
                        format!("node {tag}: expected {expected} numbers, found {found}"),
                    ));
                }
                nodes.push(self, cl, tag, xyz)?;
            }
            read += n as u64;
        }
        if read != total {
            return Err(self.err(line, format!("$Nodes announces {total} nodes, has {read}")));
        }
        Ok(())
    }

    fn nodes_2(&mut self, nodes: &mut Nodes) -> Result<()> {
        let (line, l) = self.need("Nodes")?;
        let [n] = self.numbers::<u64, 1>(line, l, "number of nodes")?;
        for _ in 0..n {
            let (nl, t) = self.need("Nodes")?;
            let [tag] = self.numbers::<u64, 1>(nl, t, "node tag")?;
            let rest = t.split_once(char::is_whitespace).map_or("", |r| r.1);
            let xyz = self.numbers::<f64, 3>(nl, rest, &format!("coordinates of node {tag}"))?;
            nodes.push(self, nl, tag, xyz)?;
        }
        Ok(())
    }

    fn elements_41(&mut self, quads: &mut Quads) -> Result<()> {
        let (line, l) = self.need("Elements")?;
        let [blocks, total, _, _] = self.numbers::<u64, 4>(line, l, "$Elements header")?;
        let mut read = 0u64;
        for _ in 0..blocks {
            let (bl, b) = self.need("Elements")?;
            let [_, _, ty, n] = self.numbers::<u64, 4>(bl, b, "element block header")?;
            let ty = u32::try_from(ty).unwrap_or(u32::MAX);
            for _ in 0..n {
                let (el, e) = self.need("Elements")?;
                let words = self.all_numbers(el, e, "element")?;
                let tag = words.first().copied().unwrap_or(0);
                self.element(quads, el, tag, ty, &words[1..])?;
            }
            read += n;
        }
        if read != total {
            return Err(self.err(
                line,
                format!("$Elements announces {total} elements, has {read}"),
            ));
        }
        Ok(())
    }

    fn elements_2(&mut self, quads: &mut Quads) -> Result<()> {
        let (line, l) = self.need("Elements")?;
        let [n] = self.numbers::<u64, 1>(line, l, "number of elements")?;
        for _ in 0..n {
            let (el, e) = self.need("Elements")?;
            let words = self.all_numbers(el, e, "element")?;
            if words.len() < 3 {
                return Err(self.err(el, "element: expected tag, type and number of tags"));
            }
            let (tag, ty) = (words[0], u32::try_from(words[1]).unwrap_or(u32::MAX));
            let ntags = self.count(el, words[2])?;
            let nodes = 3usize
                .checked_add(ntags)
                .and_then(|start| words.get(start..));
            let nodes = nodes.ok_or_else(|| {
                self.err(
                    el,
                    format!("element {tag}: fewer than the {ntags} tags it announces"),
                )
            })?;
            self.element(quads, el, tag, ty, nodes)?;
        }
        Ok(())
    }

    /// Keeps a quadrangle, ignores points and lines, refuses anything else.
    fn element(
        &self,
        quads: &mut Quads,
        line: usize,
        tag: u64,
        ty: u32,
        nodes: &[u64],
    ) -> Result<()> {
        match ty {
            GMSH_QUAD => {
                let &[a, b, c, d] = nodes else {
                    return Err(self.err(
                        line,
                        format!(
                            "element {tag} is a quadrangle (type 3) but lists {} nodes, not 4",
                            nodes.len()
                        ),
                    ));
                };
                quads.tags.push((tag, line));
                quads.nodes.push([a, b, c, d]);
                Ok(())
            }
            // Points and lines of any order: boundaries and geometry points.
            15 | 1 | 8 | 26 | 27 | 28 => Ok(()),
            t => Err(self.err(
                line,
                format!(
                    "element {tag} is a {} (Gmsh type {t}); only 4-node quadrangles (type 3) are supported",
                    gmsh_element_name(t)
                ),
            )),
        }
    }
}

/// The name of a Gmsh element type, for error messages.
fn gmsh_element_name(t: u32) -> &'static str {
    match t {
        2 => "3-node triangle",
        4 => "4-node tetrahedron",
        5 => "8-node hexahedron",
        6 => "6-node prism",
        7 => "5-node pyramid",
        9 => "6-node triangle",
        10 => "9-node quadrangle",
        11 => "10-node tetrahedron",
        12 => "27-node hexahedron",
        16 => "8-node quadrangle",
        17 => "20-node hexahedron",
        20..=25 => "high-order triangle",
        36 | 37 => "high-order quadrangle",
        _ => "element of unsupported type",
    }
}
