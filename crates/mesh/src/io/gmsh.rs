//! Gmsh `.msh` files, ASCII MSH 4.1 and 2.x: reader. Conventions in [`crate::io`].

use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::path::Path;
use std::str::FromStr;

use nalgebra::Point2;

use super::{
    PhysicalName, ReadField, ReadMesh, build_mesh, compact_vertices, first_few, non_planar,
    parse_error, read_file,
};
use crate::error::{MeshError, Result};

/// Gmsh element type of a 4-node quadrangle.
const GMSH_QUAD: u32 = 3;

/// Reads a Gmsh `.msh` file (ASCII, format 4.1 or 2.x) with quadrangles.
///
/// Physical groups are read as deal.II's `GridIn` reads them: a quadrangle's physical tag (the
/// first of its surface, in MSH 4.1 from `$Entities`; 0 for none) and its elementary entity tag
/// become the cell fields `gmsh:physical` and `gmsh:geometrical` (the names meshio gives them),
/// and the physical tag of a line element lying on a boundary edge becomes that edge's
/// [`ReadMesh::boundary_ids`] entry. `$PhysicalNames` gives [`ReadMesh::physical_names`]. Line
/// elements of a group that lie on no boundary edge (interfaces inside the mesh), and
/// entities of several physical groups (all but the first), are dropped with a warning.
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
    let mut quads = Elements::default();
    let mut entities = Entities::default();
    let (mut seen_nodes, mut seen_elements) = (false, false);
    let mut physical_names = Vec::new();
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
                        Version::V41 => p.elements_41(&mut quads, &entities)?,
                        Version::V2 => p.elements_2(&mut quads)?,
                    }
                }
                p.end(section)?;
            }
            s if s.starts_with("End") => {
                return Err(p.err(line, format!("${s} without a matching opening")));
            }
            "PhysicalNames" => {
                physical_names = p.physical_names()?;
                p.end(section)?;
            }
            // Only MSH 4.1 has entities; a 2.x file keeps the groups on its elements.
            "Entities" if matches!(version, Some(Version::V41)) => {
                entities = p.entities_41()?;
                p.end(section)?;
            }
            s => p.skip(s)?,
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
    if !entities.shared.is_empty() {
        let list = first_few(
            entities
                .shared
                .iter()
                .map(|(dim, tag, groups)| format!("entity {tag} (dimension {dim}): {groups:?}")),
        );
        warnings.push(format!(
            "entities of several physical groups keep the first: {list}"
        ));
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
    let cell_fields = quads.cell_fields();
    let boundary_ids = boundary_ids(&mesh, &quads.lines, &nodes, &kept, &mut warnings);
    Ok(ReadMesh {
        mesh,
        point_fields: Vec::new(),
        cell_fields,
        reoriented,
        physical_names,
        boundary_ids,
        warnings,
    })
}

/// [`ReadMesh::boundary_ids`]: the physical tag of the line element on each boundary edge.
/// Lines of no group are ignored; lines of a group on no boundary edge are counted in a warning,
/// as are edges that two lines of different groups cover (the first line in the file wins).
fn boundary_ids(
    mesh: &crate::QuadMesh,
    lines: &[LineElement],
    nodes: &Nodes,
    kept: &[usize],
    warnings: &mut Vec<String>,
) -> Vec<Option<i64>> {
    let mut ids = vec![None; mesh.num_boundary_edges()];
    if lines.iter().all(|l| l.physical.is_none()) {
        return ids;
    }
    // Node tag → mesh vertex, and an unordered vertex pair → boundary edge.
    let mut vertex_of = vec![usize::MAX; nodes.coords.len()];
    for (new, &old) in kept.iter().enumerate() {
        vertex_of[old] = new;
    }
    let vertex = |tag: u64| {
        nodes
            .index
            .get(&tag)
            .map(|&i| vertex_of[i])
            .filter(|&v| v != usize::MAX)
    };
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let edge_of: HashMap<(usize, usize), usize> = mesh
        .boundary_edges()
        .iter()
        .enumerate()
        .map(|(k, e)| (key(e.vertices[0], e.vertices[1]), k))
        .collect();
    let (mut inside, mut conflicts) = (Vec::new(), Vec::new());
    for l in lines {
        let Some(physical) = l.physical else {
            continue;
        };
        let edge = match (vertex(l.ends[0]), vertex(l.ends[1])) {
            (Some(a), Some(b)) => edge_of.get(&key(a, b)).copied(),
            _ => None,
        };
        match edge {
            None => inside.push(l.tag),
            Some(k) => match ids[k] {
                None => ids[k] = Some(physical),
                Some(first) if first != physical => conflicts.push(l.tag),
                Some(_) => {}
            },
        }
    }
    let shown = |tags: &[u64]| first_few(tags.iter());
    if !inside.is_empty() {
        warnings.push(format!(
            "{} line element(s) of a physical group lie on no boundary edge and are dropped \
             (interfaces are not kept): {}",
            inside.len(),
            shown(&inside)
        ));
    }
    if !conflicts.is_empty() {
        warnings.push(format!(
            "{} line element(s) cover a boundary edge that an earlier line of another physical \
             group covers, which keeps its group: {}",
            conflicts.len(),
            shown(&conflicts)
        ));
    }
    ids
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

/// The elements read: the quadrangles' (element tag, line), node tags and groups, and the line
/// elements.
#[derive(Default)]
struct Elements {
    tags: Vec<(u64, usize)>,
    nodes: Vec<[u64; 4]>,
    groups: Vec<Groups>,
    lines: Vec<LineElement>,
}

impl Elements {
    /// `gmsh:physical` and `gmsh:geometrical` of the quadrangles, each if any quadrangle has
    /// one (0 for those without).
    fn cell_fields(&self) -> Vec<ReadField> {
        let field = |name: &str, of: fn(&Groups) -> Option<i64>| {
            self.groups
                .iter()
                .any(|g| of(g).is_some())
                .then(|| ReadField {
                    name: name.to_string(),
                    num_components: 1,
                    values: self
                        .groups
                        .iter()
                        .map(|g| of(g).unwrap_or(0) as f64)
                        .collect(),
                    non_finite: None,
                })
        };
        [
            field("gmsh:physical", |g| g.physical),
            field("gmsh:geometrical", |g| g.entity),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}

/// The groups of an element: its elementary entity and its (first) physical group.
#[derive(Debug, Clone, Copy, Default)]
struct Groups {
    entity: Option<i64>,
    physical: Option<i64>,
}

/// A line element (any order): its tag, its two end nodes and its physical group.
struct LineElement {
    tag: u64,
    ends: [u64; 2],
    physical: Option<i64>,
}

/// The physical groups of the entities of an MSH 4.1 file (`$Entities`).
#[derive(Default)]
struct Entities {
    /// `(dimension, entity tag)` → the first physical tag.
    physical: HashMap<(u64, i64), i64>,
    /// Entities of several physical groups: dimension, tag, groups.
    shared: Vec<(u64, i64, Vec<i64>)>,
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

    fn elements_41(&mut self, quads: &mut Elements, entities: &Entities) -> Result<()> {
        let (line, l) = self.need("Elements")?;
        let [blocks, total, _, _] = self.numbers::<u64, 4>(line, l, "$Elements header")?;
        let mut read = 0u64;
        for _ in 0..blocks {
            let (bl, b) = self.need("Elements")?;
            let [dim, entity, ty, n] = self.numbers::<u64, 4>(bl, b, "element block header")?;
            let ty = u32::try_from(ty).unwrap_or(u32::MAX);
            let entity =
                i64::try_from(entity).map_err(|_| self.err(bl, "entity tag out of range"))?;
            let groups = Groups {
                entity: Some(entity),
                physical: entities.physical.get(&(dim, entity)).copied(),
            };
            for _ in 0..n {
                let (el, e) = self.need("Elements")?;
                let words = self.all_numbers(el, e, "element")?;
                let tag = words.first().copied().unwrap_or(0);
                self.element(quads, el, tag, ty, &words[1..], groups)?;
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

    fn elements_2(&mut self, quads: &mut Elements) -> Result<()> {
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
            // The tags: the physical group (0 for none), then the elementary entity.
            let tag_of = |k: usize| {
                words
                    .get(3 + k)
                    .filter(|_| k < ntags)
                    .and_then(|&t| i64::try_from(t).ok())
            };
            let groups = Groups {
                physical: tag_of(0).filter(|&t| t != 0),
                entity: tag_of(1),
            };
            self.element(quads, el, tag, ty, nodes, groups)?;
        }
        Ok(())
    }

    /// `$PhysicalNames`: a count, then `dimension tag "name"` per line.
    fn physical_names(&mut self) -> Result<Vec<PhysicalName>> {
        let (line, l) = self.need("PhysicalNames")?;
        let [n] = self.numbers::<u64, 1>(line, l, "number of physical names")?;
        let n = self.count(line, n)?;
        let mut names = Vec::with_capacity(n.min(1 << 16));
        for _ in 0..n {
            let (nl, t) = self.need("PhysicalNames")?;
            let [dim, tag] = self.numbers::<i64, 2>(nl, t, "physical name")?;
            let dim = u8::try_from(dim).ok().filter(|&d| d <= 3).ok_or_else(|| {
                self.err(nl, format!("physical name: dimension {dim} is not 0 to 3"))
            })?;
            // The name is the rest of the line, in double quotes.
            let rest = t.find('"').map_or("", |i| &t[i..]);
            let name = rest
                .strip_prefix('"')
                .and_then(|r| r.strip_suffix('"'))
                .ok_or_else(|| {
                    self.err(
                        nl,
                        format!("physical name: expected a name in double quotes, found {rest:?}"),
                    )
                })?;
            names.push(PhysicalName {
                dim,
                tag,
                name: name.to_string(),
            });
        }
        Ok(names)
    }

    /// `$Entities` of MSH 4.1: the physical tags of the points, curves and surfaces (volumes are
    /// skipped).
    fn entities_41(&mut self) -> Result<Entities> {
        let (line, l) = self.need("Entities")?;
        let counts = self.numbers::<u64, 4>(line, l, "$Entities header")?;
        let mut entities = Entities::default();
        for (dim, &count) in (0u64..).zip(&counts) {
            for _ in 0..count {
                let (el, e) = self.need("Entities")?;
                if dim == 3 {
                    continue;
                }
                let words: Vec<&str> = e.split_ascii_whitespace().collect();
                // tag, then x y z for a point or the bounding box (6 numbers) otherwise.
                let at = if dim == 0 { 4 } else { 7 };
                let what = "entity";
                let int = |k: usize| -> Result<i64> {
                    let w = words.get(k).ok_or_else(|| {
                        self.err(
                            el,
                            format!(
                                "{what}: expected at least {} numbers, found {}",
                                k + 1,
                                words.len()
                            ),
                        )
                    })?;
                    w.parse()
                        .map_err(|_| self.err(el, format!("{what}: {w:?} is not a valid tag")))
                };
                let tag = int(0)?;
                let n = usize::try_from(int(at)?).map_err(|_| {
                    self.err(el, format!("{what}: negative number of physical tags"))
                })?;
                let groups = (0..n)
                    .map(|k| int(at + 1 + k))
                    .collect::<Result<Vec<i64>>>()?;
                if let Some(&first) = groups.first() {
                    entities.physical.insert((dim, tag), first);
                }
                if groups.len() > 1 {
                    entities.shared.push((dim, tag, groups));
                }
            }
        }
        Ok(entities)
    }

    /// Keeps a quadrangle or a line (its end nodes, for the boundary ids), ignores points,
    /// refuses anything else.
    fn element(
        &self,
        quads: &mut Elements,
        line: usize,
        tag: u64,
        ty: u32,
        nodes: &[u64],
        groups: Groups,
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
                quads.groups.push(groups);
                Ok(())
            }
            // Lines of any order: Gmsh lists the two end nodes first.
            1 | 8 | 26 | 27 | 28 => {
                let &[a, b, ..] = nodes else {
                    return Err(self.err(
                        line,
                        format!(
                            "element {tag} is a line (type {ty}) but lists {} node(s)",
                            nodes.len()
                        ),
                    ));
                };
                quads.lines.push(LineElement {
                    tag,
                    ends: [a, b],
                    physical: groups.physical,
                });
                Ok(())
            }
            // Points: geometry vertices.
            15 => Ok(()),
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
