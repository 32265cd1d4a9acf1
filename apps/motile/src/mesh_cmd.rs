//! `motile mesh disk|rectangle|info`: generate or read a mesh, print its statistics, optionally
//! write it as `.vtu`.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use motile::mesh::{self, BoundaryShape, Circle, Point2, Polygonal, QuadMesh};
use serde_json::{Value, json};

use crate::report::{CliResult, print_json};

/// Arguments of `motile mesh`.
#[derive(Args, Debug)]
pub struct MeshArgs {
    #[command(subcommand)]
    which: Which,
}

#[derive(Subcommand, Debug)]
enum Which {
    /// The disk: deal.II `hyper_ball` (5 cells) refined R times (5·4^R cells).
    Disk(DiskArgs),
    /// The rectangle `[x0,x1]×[y0,y1]` with NX×NY cells, optionally refined.
    Rectangle(RectangleArgs),
    /// Statistics of a mesh file (.vtu with quad cells, or Gmsh .msh 2.2/4.1 ASCII).
    Info(InfoArgs),
}

#[derive(Args, Debug)]
struct Output {
    /// Write the mesh as VTK XML (.vtu) with cell data `area`, `diameter`, `min_jacobian`.
    #[arg(long, value_name = "FILE.vtu", value_parser = vtu_path)]
    out: Option<PathBuf>,
    /// Write the .vtu in ASCII instead of binary.
    #[arg(long, requires = "out")]
    ascii: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct DiskArgs {
    /// Number of global refinements (0 = the 5-cell coarse mesh; 5 = the thesis mesh).
    #[arg(long, short, default_value_t = 5)]
    refine: u32,
    /// Radius of the disk.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    radius: f64,
    /// Centre of the disk as X,Y.
    #[arg(long, value_name = "X,Y", default_value = "0,0", value_parser = parse_pair, allow_hyphen_values = true)]
    center: (f64, f64),
    #[command(flatten)]
    output: Output,
}

#[derive(Args, Debug)]
struct RectangleArgs {
    /// Lower-left corner as X,Y.
    #[arg(long, value_name = "X,Y", default_value = "0,0", value_parser = parse_pair, allow_hyphen_values = true)]
    lower: (f64, f64),
    /// Upper-right corner as X,Y.
    #[arg(long, value_name = "X,Y", default_value = "1,1", value_parser = parse_pair, allow_hyphen_values = true)]
    upper: (f64, f64),
    /// Number of cells as NX,NY.
    #[arg(long, value_name = "NX,NY", default_value = "10,10", value_parser = parse_counts, allow_hyphen_values = true)]
    cells: (usize, usize),
    /// Number of uniform refinements applied afterwards.
    #[arg(long, short, default_value_t = 0)]
    refine: u32,
    #[command(flatten)]
    output: Output,
}

#[derive(Args, Debug)]
struct InfoArgs {
    /// The mesh file.
    file: PathBuf,
    /// With --out, the file's scalar cell fields (a Gmsh file's `gmsh:physical` and
    /// `gmsh:geometrical`) are written too, e.g. to look at the groups in ParaView.
    #[command(flatten)]
    output: Output,
}

/// A path ending in `.vtu` (any case), the only format written: a mesh written as `x.txt`
/// would not be read back (`motile mesh info` chooses the reader by extension).
fn vtu_path(s: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(s);
    let is_vtu = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("vtu"));
    if is_vtu {
        Ok(path)
    } else {
        Err("the file name must end in .vtu (meshes are written as VTK XML)".into())
    }
}

fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("expected two numbers X,Y, got '{s}'"));
    };
    let parse = |t: &str| {
        t.parse::<f64>()
            .map_err(|_| format!("'{t}' is not a number"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if !(a.is_finite() && b.is_finite()) {
        return Err(format!("'{s}' is not finite"));
    }
    Ok((a, b))
}

fn parse_counts(s: &str) -> Result<(usize, usize), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("expected two counts NX,NY, got '{s}'"));
    };
    let parse = |t: &str| {
        t.parse::<usize>().map_err(|_| {
            if t.parse::<i128>().is_ok_and(|n| n < 0) {
                format!("'{t}' is negative: a cell count must be at least 1")
            } else {
                format!("'{t}' is not a cell count")
            }
        })
    };
    Ok((parse(a)?, parse(b)?))
}

/// Memory the mesh may use: the machine's available memory if known, else the library default.
pub fn memory_limit() -> u128 {
    available_memory().map_or(mesh::DEFAULT_MEMORY_LIMIT, |m| {
        m.min(mesh::DEFAULT_MEMORY_LIMIT)
    })
}

fn available_memory() -> Option<u128> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Runs `motile mesh`.
pub fn run(args: MeshArgs) -> CliResult {
    match args.which {
        Which::Disk(a) => {
            let refine = a.refine;
            let center = Point2::new(a.center.0, a.center.1);
            let m = mesh::disk_with_limit(center, a.radius, refine, memory_limit())?;
            let circle = Circle {
                center,
                radius: a.radius,
            };
            let mut stats = statistics(&m, Some(&circle));
            stats["kind"] = json!("disk");
            stats["refine"] = json!(refine);
            stats["radius"] = json!(a.radius);
            stats["center"] = json!([a.center.0, a.center.1]);
            stats["area_error"] = json!(m.area() - std::f64::consts::PI * a.radius * a.radius);
            finish(&m, stats, &a.output)
        }
        Which::Rectangle(a) => {
            let refine = a.refine;
            let (nx, ny) = a.cells;
            let cells = (nx as u128) * (ny as u128);
            let needed = mesh::estimate_bytes(cells.saturating_mul(4u128.saturating_pow(refine)));
            if needed > memory_limit() {
                return Err(format!(
                    "a {nx}x{ny} rectangle refined {refine} times needs about {needed} bytes, more than the limit of {} bytes",
                    memory_limit()
                )
                .into());
            }
            let base = mesh::rectangle([a.lower.0, a.lower.1], [a.upper.0, a.upper.1], nx, ny)?;
            let m = base.refined_times(&Polygonal, refine, memory_limit())?;
            let mut stats = statistics(&m, None);
            stats["kind"] = json!("rectangle");
            stats["refine"] = json!(refine);
            finish(&m, stats, &a.output)
        }
        Which::Info(a) => {
            let read = mesh::io::read_mesh(&a.file)?;
            for w in &read.warnings {
                errln!("warning: {}: {w}", a.file.display());
            }
            let mut stats = statistics(&read.mesh, None);
            stats["file"] = json!(a.file.display().to_string());
            stats["point_fields"] = json!(
                read.point_fields
                    .iter()
                    .map(|f| f.name.clone())
                    .collect::<Vec<_>>()
            );
            stats["cell_fields"] = json!(
                read.cell_fields
                    .iter()
                    .map(|f| f.name.clone())
                    .collect::<Vec<_>>()
            );
            stats["physical_names"] = json!(
                read.physical_names
                    .iter()
                    .map(|p| json!({"dim": p.dim, "tag": p.tag, "name": p.name}))
                    .collect::<Vec<_>>()
            );
            // Boundary edges per boundary id (a Gmsh line group), by tag.
            let mut by_id = std::collections::BTreeMap::<i64, usize>::new();
            for id in read.boundary_ids.iter().flatten() {
                *by_id.entry(*id).or_default() += 1;
            }
            stats["boundary_ids"] = json!(
                by_id
                    .iter()
                    .map(|(id, n)| (id.to_string(), json!(n)))
                    .collect::<serde_json::Map<_, _>>()
            );
            let extra: Vec<(&str, &[f64])> = read
                .cell_fields
                .iter()
                .filter_map(|f| Some((f.name.as_str(), f.as_scalar()?)))
                .collect();
            finish_with(&read.mesh, stats, &a.output, &extra)
        }
    }
}

/// The statistics the issue asks for, as a JSON object.
pub fn statistics(m: &QuadMesh, shape: Option<&dyn BoundaryShape>) -> Value {
    let q = m.quality();
    let c = m.centroid();
    let mut v = json!({
        "cells": m.num_cells(),
        "nodes": m.num_vertices(),
        "edges": m.num_edges(),
        "boundary_edges": m.num_boundary_edges(),
        "area": m.area(),
        "perimeter": m.perimeter(),
        "centroid": [c.x, c.y],
        "h_max": m.h_max(),
        "h_min": m.h_min(),
        "min_jacobian": q.min_jacobian,
        "min_scaled_jacobian": q.min_scaled_jacobian,
        "max_aspect_ratio": q.max_aspect_ratio,
    });
    if let Some(err) = shape.and_then(|s| m.boundary_normal_rms_error(s)) {
        v["boundary_normal_rms_error"] = json!(err);
    }
    v
}

fn finish(m: &QuadMesh, stats: Value, output: &Output) -> CliResult {
    finish_with(m, stats, output, &[])
}

/// [`finish`], writing the scalar cell fields `extra` into the `.vtu` too.
fn finish_with(
    m: &QuadMesh,
    mut stats: Value,
    output: &Output,
    extra: &[(&str, &[f64])],
) -> CliResult {
    if let Some(path) = &output.out {
        write(m, path, output.ascii, extra)?;
        stats["written"] = json!(path.display().to_string());
    }
    if output.json {
        print_json(&stats)
    } else {
        print_table(&stats)
    }
}

fn write(m: &QuadMesh, path: &Path, ascii: bool, extra: &[(&str, &[f64])]) -> CliResult {
    use mesh::io::{Field, FieldData, VtuFormat, write_vtu};
    let area = m.cell_areas();
    let diameter = m.cell_diameters();
    let jac: Vec<f64> = (0..m.num_cells())
        .map(|c| {
            m.vertex_jacobians(c)
                .into_iter()
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let boundary: Vec<f64> = m
        .boundary_vertex_flags()
        .iter()
        .map(|&b| f64::from(u8::from(b)))
        .collect();
    let normals = m.boundary_vertex_normals();
    let mut fields = vec![
        Field {
            name: "boundary",
            data: FieldData::PointScalar(&boundary),
        },
        Field {
            name: "normal",
            data: FieldData::PointVector(&normals),
        },
        Field {
            name: "area",
            data: FieldData::CellScalar(&area),
        },
        Field {
            name: "diameter",
            data: FieldData::CellScalar(&diameter),
        },
        Field {
            name: "min_jacobian",
            data: FieldData::CellScalar(&jac),
        },
    ];
    // The file's own fields, but for those written here anew (a mesh written by motile and
    // read back has `area`, `diameter` and `min_jacobian`).
    let fresh: Vec<&str> = fields.iter().map(|f| f.name).collect();
    fields.extend(
        extra
            .iter()
            .filter(|(name, _)| !fresh.contains(name))
            .map(|&(name, values)| Field::cell_scalar(name, values)),
    );
    let format = if ascii {
        VtuFormat::Ascii
    } else {
        VtuFormat::Binary
    };
    write_vtu(path, m, &fields, format)?;
    Ok(())
}

fn print_table(stats: &Value) -> CliResult {
    let Some(obj) = stats.as_object() else {
        return Ok(());
    };
    let width = obj.keys().map(String::len).max().unwrap_or(0);
    for (k, v) in obj {
        let shown = match v {
            Value::Number(n) if n.is_f64() => format!("{:.6e}", n.as_f64().unwrap_or(f64::NAN)),
            Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        outln!("{k:<width$}  {shown}")?;
    }
    Ok(())
}
