//! A Gmsh mesh with physical groups: a boundary flux on one named group.
//!
//! The problem: `−Δu + u = 0` in Ω with `∂u/∂n = g = 1` on the boundary group named
//! `membrane` (zero flux elsewhere), on a Gmsh mesh whose groups name the parts of the
//! boundary. By default the mesh is a unit disk meshed by Gmsh 4.15 (52 quadrangles, the
//! surface in group `cell`, the circle in group `membrane`), bundled with the mesh crate's
//! tests; give another `.msh` file with a line group called `membrane` to use it instead (the
//! check against the round disk is then skipped).
//!
//! How the groups are used: `read_msh` gives each boundary edge the physical tag of the Gmsh
//! line on it (`ReadMesh::boundary_ids`, indexed like `QuadMesh::boundary_edges`), and the
//! boundary kernel keeps the edges of the `membrane` tag through `EdgePoint::edge`.
//!
//! What it prints and checks: the groups, then `u` at the centre against the exact solution on
//! the round disk, `I₀(r)/I₁(1)` (the mesh is a 24-sided polygon, so only to a few per cent),
//! and the discrete identity behind it: testing the equations with `1` gives
//! `∫ u_h dx = ∮_membrane g ds`, the length of the group's edges, to round-off. It writes
//! `u` and the cells' groups (`gmsh:physical`) to `OUT_DIR/u.vtu`.
//!
//! Usage: `cargo run --release --example gmsh_groups [-- OUT_DIR [FILE.msh]]` (default
//! `gmsh_groups_out` and the bundled disk).

use std::path::{Path, PathBuf};

use motile::fem::{Assembler, forms, linear_combination_into};
use motile::mesh::io::{Field, ReadMesh, VtuFormat, read_msh, read_msh_str, write_vtu};
use motile::solvers::{DirectSolver, LinearSolver};

/// The bundled Gmsh disk (MSH 4.1).
const DISK: &str = include_str!("../crates/mesh/tests/mesh/data/gmsh_disk_41.msh.txt");

/// `I₁(1)`: the exact `u` at the centre of the unit disk is `I₀(0)/I₁(1) = 1/I₁(1)`.
const I1_AT_1: f64 = 0.565_159_103_992_485;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "gmsh_groups_out".into()));
    let file = args.next().map(PathBuf::from);
    let read: ReadMesh = match &file {
        Some(f) => read_msh(f)?,
        None => read_msh_str(DISK, Path::new("gmsh_disk_41.msh"))?,
    };
    for w in &read.warnings {
        eprintln!("warning: {w}");
    }
    let mesh = &read.mesh;
    let cell_groups = read.cell_scalar("gmsh:physical").unwrap_or(&[]);
    for g in &read.physical_names {
        let (count, what) = if g.dim == 1 {
            let edges = read.boundary_ids.iter().filter(|&&id| id == Some(g.tag));
            (edges.count(), "boundary edge(s)")
        } else {
            let cells = cell_groups.iter().filter(|&&c| c == g.tag as f64);
            (cells.count(), "cell(s)")
        };
        println!(
            "group {:>3} (dimension {}) {:?}: {count} {what}",
            g.tag, g.dim, g.name
        );
    }
    let membrane = read
        .physical_names
        .iter()
        .find(|g| g.dim == 1 && g.name == "membrane")
        .ok_or("the mesh has no line group called \"membrane\"")?
        .tag;
    let ids = &read.boundary_ids;

    // A = K + M, b_i = ∮_membrane g φ_i ds.
    let mut asm = Assembler::scalar(mesh)?;
    let k = asm.bilinear(mesh, forms::laplace())?;
    let m = asm.bilinear(mesh, forms::mass())?;
    let mut a = k.clone();
    linear_combination_into(&mut a, &[(1.0, &k), (1.0, &m)])?;
    let g = 1.0;
    let mut b = vec![0.0; mesh.num_vertices()];
    asm.boundary_linear_into(mesh, &mut b, |e, phi| {
        if ids[e.edge] == Some(membrane) {
            g * phi.value
        } else {
            0.0
        }
    })?;
    let mut u = vec![0.0; mesh.num_vertices()];
    DirectSolver::cholesky(&a)?.solve(&b, &mut u)?;

    // ∫ u_h = 1ᵀ M u, and the length of the membrane.
    let integral: f64 = m.mul_vec(&u)?.iter().sum();
    let length: f64 = mesh
        .boundary_edges()
        .iter()
        .enumerate()
        .filter(|(k, _)| ids[*k] == Some(membrane))
        .map(|(k, _)| mesh.boundary_edge_length(k))
        .sum();
    println!(
        "∫ u dx = {integral:.15}, ∮_membrane g ds = {:.15}",
        g * length
    );
    let identity = (integral - g * length).abs() / length;

    let mut report = format!("identity to {identity:.1e}");
    if file.is_none() {
        // The centre node of the bundled disk.
        let (centre, _) = mesh
            .vertices()
            .iter()
            .enumerate()
            .map(|(i, p)| (i, p.coords.norm()))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let exact = 1.0 / I1_AT_1;
        let rel = (u[centre] - exact).abs() / exact;
        println!(
            "u(0) = {:.6}, exact on the round disk I₀(0)/I₁(1) = {exact:.6} ({:.2} %)",
            u[centre],
            100.0 * rel
        );
        if rel > 0.05 {
            return Err(format!("u(0) is {:.1} % from the round disk's", 100.0 * rel).into());
        }
        report += &format!(", centre value to {:.1} %", 100.0 * rel);
    }
    if identity > 1e-12 {
        return Err(format!("∫ u differs from ∮ g by {identity:.1e} of it").into());
    }

    std::fs::create_dir_all(&out)?;
    let mut fields = vec![Field::point_scalar("u", &u)];
    if let Some(groups) = read.cell_scalar("gmsh:physical") {
        fields.push(Field::cell_scalar("gmsh:physical", groups));
    }
    let path = out.join("u.vtu");
    write_vtu(&path, mesh, &fields, VtuFormat::Binary)?;
    println!("written: {} (ParaView)", path.display());
    println!("checks passed: {report}");
    Ok(())
}
