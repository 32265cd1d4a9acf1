//! NaN and ±inf in assembly are errors naming the cell (or the entry, for an overflowing sum):
//! before, a mesh of side 1e-160 assembled an infinite stiffness matrix and a kernel that
//! returned NaN assembled a NaN matrix, both without an error.

use motile_fem::{Assembler, FemError, FieldLoad, QuadratureRule, forms};
use motile_mesh::{Point2, QuadMesh, Vector2, disk, rectangle};

/// The `n × n` square `[0, side]²`.
fn square(side: f64, n: usize) -> QuadMesh {
    rectangle([0.0, 0.0], [side, side], n, n).unwrap()
}

fn non_finite(r: Result<(), FemError>) -> Option<(&'static str, usize, f64)> {
    match r {
        Err(FemError::NonFinite { what, cell, value }) => Some((what, cell, value)),
        _ => None,
    }
}

#[test]
fn a_mesh_of_side_1e_minus_160_is_an_error_not_an_infinite_stiffness() {
    let mesh = square(1e-160, 2);
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let (mut m, mut k) = (asm.zero_matrix(), asm.zero_matrix());
    // det J ≈ 1.6e-322 > 0 (subnormal): not degenerate, but 1/det J overflows.
    let r = asm.mass_and_stiffness_into(&mesh, &mut m, &mut k);
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 0, v)) if !v.is_finite()),
        "{r:?}"
    );
    let r = asm.bilinear_into(&mesh, &mut k, forms::laplace());
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 0, _))),
        "{r:?}"
    );
    let r = asm.bilinear_many_into(&mesh, [&mut m, &mut k], |_, u, v| {
        [u.value * v.value, u.grad.dot(&v.grad)]
    });
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 0, _))),
        "{r:?}"
    );
    let mut vasm = Assembler::vector(&mesh).unwrap();
    let mut vk = vasm.zero_matrix();
    let r = vasm.bilinear_vector_into(&mesh, &mut vk, forms::viscous_stress(0.0));
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 0, _))),
        "{r:?}"
    );
    // A linear form with gradients overflows too.
    let mut b = asm.zero_vector();
    let r = asm.linear_into(&mesh, &mut b, |_, v| v.grad.x);
    assert!(
        matches!(non_finite(r.clone()), Some(("vector", 0, _))),
        "{r:?}"
    );
    // The message names the cell and the value.
    let msg = r.unwrap_err().to_string();
    assert!(msg.contains("cell 0") && msg.contains("vector"), "{msg}");
}

/// The re-assembly after a motion (what a moving-domain model does every step) checks too: a
/// mesh shrunk from side 1e-150 (fine: `1/det J` ≈ 1e300) to 1e-160 is refused, and grown
/// back it assembles again.
#[test]
fn reassembly_after_a_move_checks_the_new_geometry() {
    let mut mesh = square(1e-150, 3);
    let unit = square(1.0, 3);
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let (mut m, mut k) = (asm.zero_matrix(), asm.zero_matrix());
    asm.mass_and_stiffness_into(&mesh, &mut m, &mut k).unwrap();
    // Near the limit nothing is refused: K is scale-invariant in 2D and M scales by side².
    let mut uasm = Assembler::scalar(&unit).unwrap();
    let (mut mu, mut ku) = (uasm.zero_matrix(), uasm.zero_matrix());
    uasm.mass_and_stiffness_into(&unit, &mut mu, &mut ku)
        .unwrap();
    for (a, b) in k.val().iter().zip(ku.val()) {
        assert!((a - b).abs() <= 1e-13 * b.abs().max(1.0), "{a} {b}");
    }
    for (a, b) in m.val().iter().zip(mu.val()) {
        assert!(
            (a - 1e-300 * b).abs() <= 1e-13 * (1e-300 * b).abs(),
            "{a} {b}"
        );
    }
    let shrink: Vec<Vector2<f64>> = mesh
        .vertices()
        .iter()
        .map(|p| p.coords * (1e-10 - 1.0))
        .collect();
    mesh.displace(&shrink).unwrap();
    let r = asm.mass_and_stiffness_into(&mesh, &mut m, &mut k);
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 0, _))),
        "{r:?}"
    );
    let grow: Vec<Vector2<f64>> = mesh
        .vertices()
        .iter()
        .map(|p| p.coords * (1e10 - 1.0))
        .collect();
    mesh.displace(&grow).unwrap();
    asm.mass_and_stiffness_into(&mesh, &mut m, &mut k).unwrap();
    assert!(k.val().iter().chain(m.val()).all(|v| v.is_finite()));
}

#[test]
fn a_kernel_returning_nan_or_inf_names_the_lowest_cell() {
    let mesh = square(1.0, 3);
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let mut a = asm.zero_matrix();
    // NaN in cells 4 and 7 only.
    let nan_in = |c: usize| if c == 4 || c == 7 { f64::NAN } else { 1.0 };
    let r = asm.bilinear_into(&mesh, &mut a, |q, u, v| nan_in(q.cell) * u.value * v.value);
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 4, v)) if v.is_nan()),
        "{r:?}"
    );
    let r = asm.bilinear_into(
        &mesh,
        &mut a,
        |q, _, _| {
            if q.cell == 8 { f64::INFINITY } else { 0.0 }
        },
    );
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 8, f64::INFINITY))),
        "{r:?}"
    );
    let mut b = asm.zero_vector();
    let r = asm.linear_into(&mesh, &mut b, |q, v| nan_in(q.cell) * v.value);
    assert!(
        matches!(non_finite(r.clone()), Some(("vector", 4, _))),
        "{r:?}"
    );
    // Vector space.
    let mut vasm = Assembler::vector(&mesh).unwrap();
    let mut va = vasm.zero_matrix();
    let r = vasm.bilinear_vector_into(&mesh, &mut va, |q, u, v| {
        nan_in(q.cell) * u.value.dot(&v.value)
    });
    assert!(
        matches!(non_finite(r.clone()), Some(("matrix", 4, _))),
        "{r:?}"
    );
    let mut vb = vasm.zero_vector();
    let r = vasm.linear_vector_into(&mesh, &mut vb, |q, v| nan_in(q.cell) * v.div());
    assert!(
        matches!(non_finite(r.clone()), Some(("vector", 4, _))),
        "{r:?}"
    );
    // Boundary forms name the cell that owns the lowest failing edge.
    let edge = 5;
    let owner = mesh.boundary_edges()[edge].cell;
    let nan_on = |e: usize| if e >= edge { f64::NAN } else { 1.0 };
    let r = asm.boundary_bilinear_into(&mesh, &mut a, |e, u, v| nan_on(e.edge) * u.value * v.value);
    assert!(
        matches!(non_finite(r.clone()), Some(("boundary matrix", c, _)) if c == owner),
        "{r:?}"
    );
    let r = asm.boundary_linear_into(&mesh, &mut b, |e, v| nan_on(e.edge) * v.value);
    assert!(
        matches!(non_finite(r.clone()), Some(("boundary vector", c, _)) if c == owner),
        "{r:?}"
    );
    let r = vasm.boundary_bilinear_vector_into(&mesh, &mut va, |e, u, v| {
        nan_on(e.edge) * u.value.dot(&v.value)
    });
    assert!(
        matches!(non_finite(r.clone()), Some(("boundary matrix", c, _)) if c == owner),
        "{r:?}"
    );
    let r = vasm.boundary_linear_vector_into(&mesh, &mut vb, |e, v| {
        nan_on(e.edge) * v.value.dot(&e.normal)
    });
    assert!(
        matches!(non_finite(r.clone()), Some(("boundary vector", c, _)) if c == owner),
        "{r:?}"
    );
    // The same kernels without the NaN assemble as before.
    asm.bilinear_into(&mesh, &mut a, |_, u, v| u.value * v.value)
        .unwrap();
    assert!((a.val().iter().sum::<f64>() - 1.0).abs() < 1e-14);
    asm.boundary_linear_into(&mesh, &mut b, |_, v| v.value)
        .unwrap();
    assert!((b.iter().sum::<f64>() - 4.0).abs() < 1e-14);
}

/// With several assembly tasks (r = 6 disk: 20 737 nodes), the lowest failing cell is named
/// whichever task finds it, and the same with a degenerate-free NaN in two tasks' cells.
#[test]
fn the_lowest_cell_is_named_across_tasks() {
    let mesh = disk(Point2::origin(), 1.0, 6).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let mut a = asm.zero_matrix();
    let last = mesh.num_cells() - 1;
    for bad in [[last, last], [17, last], [last / 2, last / 3]] {
        let r = asm.bilinear_into(&mesh, &mut a, |q, u, v| {
            if bad.contains(&q.cell) {
                f64::NAN
            } else {
                u.value * v.value
            }
        });
        let lowest = bad[0].min(bad[1]);
        assert!(
            matches!(non_finite(r.clone()), Some(("matrix", c, _)) if c == lowest),
            "{r:?}"
        );
    }
}

/// Finite element contributions whose sum overflows are an error naming the entry, on `[0, 4]²`
/// with 2×2 cells: area 4, `JxW = 1` at each of the four Gauss points.
#[test]
fn an_overflowing_sum_names_the_entry() {
    let mesh = square(4.0, 2);
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let big = 0.9 * f64::MAX;
    // ∫_cell c dx = 4c = big on every cell: each element entry is finite; a node in two cells
    // sums 2·big = inf. Node 1 = (2, 0) is in cells 0 and 1; its diagonal is the first such
    // entry in column order (column 0, node 0, is in cell 0 only).
    let mut a = asm.zero_matrix();
    let r = asm.bilinear_into(&mesh, &mut a, |_, _, _| big / 4.0);
    assert_eq!(mesh.vertices()[1], Point2::new(2.0, 0.0));
    assert!(
        matches!(
            r,
            Err(FemError::NonFiniteSum {
                what: "matrix",
                row: 1,
                col: 1,
                value: f64::INFINITY
            })
        ),
        "{r:?}"
    );
    // b_i = ∫ c φ_i = c·area/4 per cell.
    let mut b = asm.zero_vector();
    let r = asm.linear_into(&mesh, &mut b, |_, v| big * v.value);
    assert!(
        matches!(
            r,
            Err(FemError::NonFiniteSum {
                what: "vector",
                row: 1,
                col: 0,
                ..
            })
        ),
        "{r:?}"
    );
    // Edges of length 2: ∮_edge g φ_i = g, and every boundary node, corner 0 too, is on two.
    let r = asm.boundary_linear_into(&mesh, &mut b, |_, v| big * v.value);
    assert!(
        matches!(
            r,
            Err(FemError::NonFiniteSum {
                what: "boundary vector",
                row: 0,
                col: 0,
                ..
            })
        ),
        "{r:?}"
    );
    // ∮_edge g φ_i² = 2g/3 on each edge, 4g/3 at a boundary node.
    let r = asm.boundary_bilinear_into(&mesh, &mut a, |_, u, v| big * u.value * v.value);
    assert!(
        matches!(
            r,
            Err(FemError::NonFiniteSum {
                what: "boundary matrix",
                row: 0,
                col: 0,
                ..
            })
        ),
        "{r:?}"
    );
    let mut out = vec![0.0; mesh.num_vertices()];
    let mut load = FieldLoad::new(&mesh, &QuadratureRule::gauss(2).unwrap()).unwrap();
    let u = vec![1.0; mesh.num_vertices()];
    let r = load.assemble_into(&mesh, [&u], [&mut out], |[_]| [big]);
    assert!(
        matches!(
            r,
            Err(FemError::NonFiniteSum {
                what: "field load",
                row: 1,
                col: 0,
                ..
            })
        ),
        "{r:?}"
    );
    // A quarter as much sums to a finite value at the centre node too (four cells).
    asm.bilinear_into(&mesh, &mut a, |_, _, _| big / 16.0)
        .unwrap();
    asm.linear_into(&mesh, &mut b, |_, v| big / 4.0 * v.value)
        .unwrap();
    asm.boundary_bilinear_into(&mesh, &mut a, |_, u, v| big / 2.0 * u.value * v.value)
        .unwrap();
    load.assemble_into(&mesh, [&u], [&mut out], |[_]| [big / 4.0])
        .unwrap();
}

#[test]
fn field_load_names_the_cell_of_a_non_finite_load() {
    let mesh = square(1.0, 2);
    let mut load = FieldLoad::new(&mesh, &QuadratureRule::gauss(2).unwrap()).unwrap();
    let mut out = vec![0.0; mesh.num_vertices()];
    let mut u: Vec<f64> = mesh.vertices().iter().map(|p| p.x + 2.0).collect();
    load.assemble_into(&mesh, [&u], [&mut out], |[a]| [a * a])
        .unwrap();
    let before = out.clone();
    // Node 8, the corner (1, 1), is in cell 3 only.
    assert_eq!(mesh.vertices()[8], Point2::new(1.0, 1.0));
    for (bad, nan) in [(f64::INFINITY, false), (f64::NAN, true)] {
        u[8] = bad;
        let r = load.assemble_into(&mesh, [&u], [&mut out], |[a]| [a * a]);
        assert!(
            matches!(
                r,
                Err(FemError::NonFinite {
                    what: "field load",
                    cell: 3,
                    value
                }) if value.is_nan() == nan
            ),
            "{r:?}"
        );
    }
    u[8] = 3.0;
    // A kernel returning NaN everywhere: cell 0; in the second output only: still cell 0.
    let r = load.assemble_into(&mesh, [&u], [&mut out], |_| [f64::NAN]);
    assert!(
        matches!(r, Err(FemError::NonFinite { cell: 0, .. })),
        "{r:?}"
    );
    let mut out2 = vec![0.0; mesh.num_vertices()];
    let r = load.assemble_into(&mesh, [&u], [&mut out, &mut out2], |[a]| [a, f64::NAN]);
    assert!(
        matches!(r, Err(FemError::NonFinite { cell: 0, .. })),
        "{r:?}"
    );
    // And the normal load is unchanged, bit for bit.
    load.assemble_into(&mesh, [&u], [&mut out], |[a]| [a * a])
        .unwrap();
    assert_eq!(out, before);
}
