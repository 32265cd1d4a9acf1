//! Assembly: patterns, standard forms, patch tests, invariances, re-assembly and determinism.

use approx::assert_relative_eq;
use motile_fem::{Assembler, FemError, SparseMatrix, forms, linear_combination_into};
use motile_mesh::{Point2, QuadMesh, Vector2, disk, rectangle};
use proptest::prelude::*;

use crate::common::{bits, dense, distorted_square, matvec, nodal};

fn mk(mesh: &QuadMesh) -> (Assembler, SparseMatrix, SparseMatrix) {
    let mut asm = Assembler::scalar(mesh).unwrap();
    let m = asm.bilinear(mesh, forms::mass()).unwrap();
    let k = asm.bilinear(mesh, forms::laplace()).unwrap();
    (asm, m, k)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// K u for a linear u equals the boundary flux ∮ (∇u·n) φ_i: the patch test. Returns the largest
/// residual and the largest entry of K u.
fn patch_residual(mesh: &QuadMesh, asm: &mut Assembler, k: &SparseMatrix) -> (f64, f64) {
    let g = Vector2::new(0.7, -1.3);
    let u = nodal(mesh, |p| 0.4 + g.dot(&p.coords));
    let ku = matvec(k, &u);
    let mut b = asm.zero_vector();
    asm.boundary_linear_into(mesh, &mut b, forms::neumann(|e| g.dot(&e.normal)))
        .unwrap();
    let r: Vec<f64> = ku.iter().zip(&b).map(|(a, b)| a - b).collect();
    (max_abs(&r), max_abs(&ku))
}

#[test]
fn mass_sums_to_area() {
    for mesh in [
        disk(Point2::new(0.3, -0.2), 1.7, 3).unwrap(),
        distorted_square(7),
    ] {
        let (mut asm, m, _) = mk(&mesh);
        let area = mesh.area();
        assert_relative_eq!(m.val().iter().sum::<f64>(), area, epsilon = 1e-13 * area);
        let lumped = asm.linear(&mesh, forms::lumped_mass()).unwrap();
        assert_relative_eq!(lumped.iter().sum::<f64>(), area, epsilon = 1e-13 * area);
        // Lumped mass = row sums of M.
        let rows = matvec(&m, &vec![1.0; mesh.num_vertices()]);
        for (a, b) in rows.iter().zip(&lumped) {
            assert_relative_eq!(a, b, epsilon = 1e-15, max_relative = 1e-13);
        }
        // Symmetric.
        let d = dense(&m);
        assert!((&d - d.transpose()).amax() < 1e-16);
    }
}

#[test]
fn stiffness_kills_constants_and_passes_patch_test() {
    for mesh in [disk(Point2::origin(), 1.0, 3).unwrap(), distorted_square(6)] {
        let (mut asm, _, k) = mk(&mesh);
        let k1 = matvec(&k, &vec![1.0; mesh.num_vertices()]);
        assert!(max_abs(&k1) < 1e-13, "K·1 = {}", max_abs(&k1));
        let (r, scale) = patch_residual(&mesh, &mut asm, &k);
        assert!(r < 1e-13 * scale.max(1.0), "patch test residual {r}");
        // Interior rows of K u vanish for linear u.
        let d = dense(&k);
        assert!((&d - d.transpose()).amax() < 1e-14);
    }
}

#[test]
fn pattern_is_the_q1_adjacency() {
    // 2×2 cells: 9 nodes; centre couples to all 9, corners to 4, edge midpoints to 6.
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let asm = Assembler::scalar(&mesh).unwrap();
    assert_eq!(asm.num_nonzeros(), 4 * 4 + 4 * 6 + 9);
    let vasm = Assembler::vector(&mesh).unwrap();
    assert_eq!(vasm.num_nonzeros(), 4 * asm.num_nonzeros());
    assert_eq!(vasm.num_dofs(), 18);
    // r = 3 disk: 320 cells, 337 nodes.
    let mesh = disk(Point2::origin(), 1.0, 3).unwrap();
    let asm = Assembler::scalar(&mesh).unwrap();
    let p = asm.pattern();
    for j in 0..mesh.num_vertices() {
        let rows = &p.row_idx()[p.col_range(j)];
        assert!(rows.windows(2).all(|w| w[0] < w[1]) && rows.contains(&(j as u32)));
    }
}

/// A fan of `n` quads around the origin (cell k: the centre, spoke point k on the unit circle, a
/// point beyond the chord at radius 1.5, spoke point k + 1; convex and counter-clockwise): the
/// centre shares a cell with all `2n + 1` vertices.
fn fan(n: usize) -> QuadMesh {
    let step = std::f64::consts::TAU / n as f64;
    let mut v = vec![Point2::origin()];
    for k in 0..n {
        let t = k as f64 * step;
        v.push(Point2::new(t.cos(), t.sin()));
        let t = t + 0.5 * step;
        v.push(Point2::new(1.5 * t.cos(), 1.5 * t.sin()));
    }
    let spoke = |k: usize| 1 + 2 * (k % n);
    let cells = (0..n)
        .map(|k| [0, spoke(k), spoke(k) + 1, spoke(k + 1)])
        .collect();
    QuadMesh::new(v, cells).unwrap()
}

/// The scatter plan addresses a column by 16-bit offsets, so a column holds at most 65 535 rows.
/// At the centre of a fan of 16 384 quads the node couples to all 32 769 nodes: its vector
/// column has 2 × 32 769 = 65 538 rows, and the vector assembler refuses the mesh with
/// `TooLarge`, naming the centre and its neighbour count (itself included). (Its scalar column
/// of 32 769 rows fits; building that plan scans the long column once per cell, ~5·10⁸ steps,
/// too slow for the unoptimised builds of the mutation runs.)
#[test]
fn a_column_too_long_for_16_bit_offsets_is_refused() {
    let mesh = fan(16_384);
    assert_eq!(mesh.num_vertices(), 32_769);
    assert!(matches!(
        Assembler::vector(&mesh),
        Err(FemError::TooLarge {
            node: 0,
            neighbours: 32_769
        })
    ));
    // A small fan is assembled: the centre's column holds every node.
    let small = fan(8);
    let asm = Assembler::scalar(&small).unwrap();
    assert_eq!(asm.pattern().col_range(0).len(), 17);
}

#[test]
fn weighted_and_advection_forms() {
    let mesh = distorted_square(5);
    let (mut asm, _, k) = mk(&mesh);
    // Constant actin: D(ρ) = 1/(1 + aρ) is the constant 1/(1 + 2·0.5) = 1/2.
    let rho = vec![0.5; mesh.num_vertices()];
    let mut s = asm.zero_matrix();
    asm.bilinear_into(
        &mesh,
        &mut s,
        forms::weighted_laplace_field(&mesh, &rho, |r| 1.0 / (1.0 + 2.0 * r)).unwrap(),
    )
    .unwrap();
    for (a, b) in s.val().iter().zip(k.val()) {
        assert_relative_eq!(*a, 0.5 * b, epsilon = 1e-15);
    }
    // A non-constant weight: ∫ x ∇u·∇v applied to u = y is ∮-consistent: 1ᵀ S u = 0.
    let w = nodal(&mesh, |p| 1.0 + p.x);
    asm.bilinear_into(
        &mesh,
        &mut s,
        forms::weighted_laplace_field(&mesh, &w, |r| r).unwrap(),
    )
    .unwrap();
    assert!(max_abs(&matvec(&s, &vec![1.0; mesh.num_vertices()])) < 1e-13);
    // Constant velocity and linear u: (A u)_i = (w·∇u) ∫ φ_i.
    let vel = vec![Vector2::new(0.3, -2.0); mesh.num_vertices()];
    let a = asm
        .bilinear(&mesh, forms::advection(&mesh, &vel).unwrap())
        .unwrap();
    let u = nodal(&mesh, |p| 2.0 * p.x + p.y);
    let au = matvec(&a, &u);
    let lumped = asm.linear(&mesh, forms::lumped_mass()).unwrap();
    let wg = 0.3 * 2.0 - 2.0;
    for (x, l) in au.iter().zip(&lumped) {
        assert_relative_eq!(*x, wg * l, epsilon = 1e-14);
    }
    // 3M + 2τK from value arrays.
    let m = asm.bilinear(&mesh, forms::mass()).unwrap();
    let mut sys = asm.zero_matrix();
    linear_combination_into(&mut sys, &[(3.0, &m), (2.0 * 0.01, &k)]).unwrap();
    for i in 0..sys.val().len() {
        assert_eq!(sys.val()[i], 0.0 + 3.0 * m.val()[i] + 0.02 * k.val()[i]);
    }
}

#[test]
fn loads_and_boundary_forms() {
    let mesh = disk(Point2::origin(), 1.0, 3).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    // ∫ f φ_i summed over i is ∫ f (partition of unity); f = x² + 1.
    let b = asm.linear(&mesh, forms::load(|p| p.x * p.x + 1.0)).unwrap();
    let exact =
        motile_fem::integral_of_fn(&mesh, &motile_fem::QuadratureRule::gauss(2).unwrap(), |p| {
            p.x * p.x + 1.0
        })
        .unwrap();
    assert_relative_eq!(b.iter().sum::<f64>(), exact, epsilon = 1e-13);
    // Load from a nodal field equals M f.
    let f = nodal(&mesh, |p| p.y.sin());
    let m = asm.bilinear(&mesh, forms::mass()).unwrap();
    let bf = asm
        .linear(&mesh, forms::load_field(&mesh, &f).unwrap())
        .unwrap();
    for (a, b) in bf.iter().zip(matvec(&m, &f)) {
        assert_relative_eq!(*a, b, epsilon = 1e-15, max_relative = 1e-12);
    }
    // Boundary mass ∮ u v: entries sum to the perimeter.
    let mut r = asm.zero_matrix();
    asm.boundary_bilinear_into(&mesh, &mut r, |_, u, v| u.value * v.value)
        .unwrap();
    assert_relative_eq!(
        r.val().iter().sum::<f64>(),
        mesh.perimeter(),
        epsilon = 1e-13
    );
}

/// Matrices share the assembler's pattern; a copy with equal indices is accepted, a matrix of
/// the same size and number of entries but another pattern is an error, not a silent scatter.
#[test]
fn matrices_must_be_on_the_pattern() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let m = asm.bilinear(&mesh, forms::mass()).unwrap();
    assert!(m.shares_pattern(&asm.zero_matrix()));
    // An equal pattern in a separate allocation.
    let mut copy = SparseMatrix::from(m.to_faer());
    assert!(!copy.shares_pattern(&m));
    asm.bilinear_into(&mesh, &mut copy, forms::mass()).unwrap();
    assert_eq!(copy.val(), m.val());
    // Same size and count, one row index moved: column 0 holds nodes 0, 1, 3, 4 of the 3×3
    // grid; replace node 4 by node 5.
    let p = m.symbolic();
    let mut rows = p.row_idx().to_vec();
    assert_eq!(&rows[..4], &[0, 1, 3, 4]);
    rows[3] = 5;
    let other =
        faer::sparse::SymbolicSparseColMat::new_checked(9, 9, p.col_ptr().to_vec(), None, rows);
    let mut wrong = SparseMatrix::zeros(std::sync::Arc::new(other));
    assert_eq!(wrong.nnz(), m.nnz());
    assert!(matches!(
        asm.bilinear_into(&mesh, &mut wrong, forms::mass()),
        Err(FemError::PatternMismatch { rows: 9, .. })
    ));
    let mut out = asm.zero_matrix();
    assert!(matches!(
        linear_combination_into(&mut out, &[(1.0, &m), (1.0, &wrong)]),
        Err(FemError::PatternMismatch { .. })
    ));
    linear_combination_into(&mut out, &[(1.0, &m), (2.0, &copy)]).unwrap();
    assert_eq!(out.val()[0], 3.0 * m.val()[0]);
}

#[test]
fn errors_name_the_problem() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let other = rectangle([0.0, 0.0], [1.0, 1.0], 3, 3).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let mut vasm = Assembler::vector(&mesh).unwrap();
    let mut m = asm.zero_matrix();
    assert!(matches!(
        asm.bilinear_into(&other, &mut m, forms::mass()),
        Err(FemError::MeshMismatch {
            found_cells: 9,
            expected_cells: 4,
            ..
        })
    ));
    // The same number of cells: a 4 × 1 strip has 10 vertices; a ring of four cells around a
    // square hole has 8 vertices and, like the 2 × 2 grid, 8 boundary edges.
    let strip = rectangle([0.0, 0.0], [4.0, 1.0], 4, 1).unwrap();
    assert!(matches!(
        asm.bilinear_into(&strip, &mut m, forms::mass()),
        Err(FemError::MeshMismatch {
            found_vertices: 10,
            expected_vertices: 9,
            found_cells: 4,
            expected_cells: 4,
        })
    ));
    let p = |x: f64, y: f64| Point2::new(x, y);
    let ring = QuadMesh::new(
        vec![
            p(1.0, 1.0),
            p(2.0, 1.0),
            p(2.0, 2.0),
            p(1.0, 2.0),
            p(0.0, 0.0),
            p(3.0, 0.0),
            p(3.0, 3.0),
            p(0.0, 3.0),
        ],
        vec![[4, 5, 1, 0], [5, 6, 2, 1], [6, 7, 3, 2], [7, 4, 0, 3]],
    )
    .unwrap();
    assert_eq!(ring.num_boundary_edges(), mesh.num_boundary_edges());
    assert!(matches!(
        asm.bilinear_into(&ring, &mut m, forms::mass()),
        Err(FemError::MeshMismatch {
            found_vertices: 8,
            expected_vertices: 9,
            ..
        })
    ));
    let mut vm = vasm.zero_matrix();
    assert!(matches!(
        asm.bilinear_into(&mesh, &mut vm, forms::mass()),
        Err(FemError::PatternMismatch { rows: 18, .. })
    ));
    assert!(matches!(
        vasm.bilinear_into(&mesh, &mut vm, forms::mass()),
        Err(FemError::WrongSpace {
            expected: "scalar",
            found: "vector"
        })
    ));
    let mut short = vec![0.0; 3];
    assert!(matches!(
        asm.linear_into(&mesh, &mut short, forms::lumped_mass()),
        Err(FemError::LengthMismatch {
            found: 3,
            expected: 9,
            ..
        })
    ));
    // The messages are lower case and carry the numbers.
    let e = FemError::DegenerateCell {
        cell: 7,
        point: 2,
        jacobian: -1.0,
    };
    assert_eq!(
        e.to_string(),
        "cell 7 is degenerate or inverted: det J = -1e0 at quadrature point 2"
    );
}

#[test]
fn parallel_and_serial_are_bit_identical() {
    // r = 6: 20 480 cells, 20 737 nodes: six assembly tasks of 4096 nodes.
    let mesh = disk(Point2::origin(), 1.0, 6).unwrap();
    let rho = nodal(&mesh, |p| (3.0 * p.x).sin() + p.y * p.y);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut asm = Assembler::scalar(&mesh).unwrap();
            let m = asm.bilinear(&mesh, forms::mass()).unwrap();
            let k = asm
                .bilinear(
                    &mesh,
                    forms::weighted_laplace_field(&mesh, &rho, |r| 1.0 / (1.0 + 2.0 * r * r))
                        .unwrap(),
                )
                .unwrap();
            let b = asm
                .linear(&mesh, |q, v| q.value_of(&rho).powi(2) * v.value)
                .unwrap();
            let mut vasm = Assembler::vector(&mesh).unwrap();
            let mut a = vasm.zero_matrix();
            vasm.bilinear_vector_into(&mesh, &mut a, forms::viscous_stress(2.0))
                .unwrap();
            let i =
                motile_fem::l2_norm(&mesh, &motile_fem::QuadratureRule::gauss(3).unwrap(), &rho)
                    .unwrap();
            let (mut mf, mut kf) = (asm.zero_matrix(), asm.zero_matrix());
            asm.mass_and_stiffness_into(&mesh, &mut mf, &mut kf)
                .unwrap();
            (
                bits(mf.val()),
                bits(kf.val()),
                bits(m.val()),
                bits(k.val()),
                bits(&b),
                bits(a.val()),
                i.to_bits(),
            )
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one == two, "1 and 2 threads differ");
}

/// A 3×3 patch of the unit square with every node moved by up to 0.2 h per coordinate (stays convex).
fn random_patch(d: &[(f64, f64)]) -> QuadMesh {
    let mut mesh = rectangle([0.0, 0.0], [1.0, 1.0], 3, 3).unwrap();
    let h = 1.0 / 3.0;
    let disp: Vec<Vector2<f64>> = d
        .iter()
        .map(|&(a, b)| Vector2::new(a, b) * (0.2 * h))
        .collect();
    mesh.displace(&disp).unwrap();
    mesh
}

fn rotate(mesh: &QuadMesh, theta: f64, shift: Vector2<f64>, scale: f64) -> QuadMesh {
    let (c, s) = (theta.cos(), theta.sin());
    let v = mesh
        .vertices()
        .iter()
        .map(|p| Point2::new(c * p.x - s * p.y, s * p.x + c * p.y) * scale + shift)
        .collect();
    QuadMesh::new(v, mesh.cells().to_vec()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Affine cells: M = det A · M_ref exactly (the reference Q1 mass matrix), K·1 = 0.
    #[test]
    fn affine_cell_maps(a11 in 0.5f64..2.0, a22 in 0.5f64..2.0, a12 in -0.4f64..0.4,
                        a21 in -0.4f64..0.4, bx in -5.0f64..5.0, by in -5.0f64..5.0) {
        let map = |x: f64, y: f64| Point2::new(a11 * x + a12 * y + bx, a21 * x + a22 * y + by);
        let det = a11 * a22 - a12 * a21;
        let mesh = QuadMesh::new(
            vec![map(0.0, 0.0), map(1.0, 0.0), map(1.0, 1.0), map(0.0, 1.0)], vec![[0, 1, 2, 3]],
        ).unwrap();
        let (mut asm, m, k) = mk(&mesh);
        let d = dense(&m);
        for i in 0..4 {
            for j in 0..4 {
                let r = match (i + 4 - j) % 4 { 0 => 4.0, 2 => 1.0, _ => 2.0 } / 36.0;
                prop_assert!((d[(i, j)] - det * r).abs() < 1e-14 * det);
            }
        }
        prop_assert!(max_abs(&matvec(&k, &[1.0; 4])) < 1e-13);
        let (r, scale) = patch_residual(&mesh, &mut asm, &k);
        prop_assert!(r < 1e-13 * scale.max(1.0));
    }

    /// Bilinear (non-affine) cells: M sums to the area, K·1 = 0, the patch test holds.
    #[test]
    fn bilinear_cell_maps(d in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 16)) {
        let mesh = random_patch(&d);
        let (mut asm, m, k) = mk(&mesh);
        prop_assert!((m.val().iter().sum::<f64>() - mesh.area()).abs() < 1e-14);
        prop_assert!(max_abs(&matvec(&k, &[1.0; 16])) < 1e-12);
        let (r, scale) = patch_residual(&mesh, &mut asm, &k);
        prop_assert!(r < 1e-12 * scale.max(1.0), "patch residual {}", r);
    }

    /// Re-assembly into the old pattern after a motion equals a fresh assembly, bit for bit.
    #[test]
    fn reassembly_after_motion_equals_fresh(d in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 16),
                                            w in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 16)) {
        let mut mesh = random_patch(&d);
        let rho = nodal(&mesh, |p| p.x * p.y);
        let (mut asm, mut m, mut k) = mk(&mesh);
        let vel: Vec<Vector2<f64>> = w.iter().map(|&(a, b)| Vector2::new(a, b)).collect();
        mesh.advance(&vel, 0.01).unwrap();
        asm.bilinear_into(&mesh, &mut m, forms::mass()).unwrap();
        asm.bilinear_into(&mesh, &mut k, forms::weighted_laplace_field(&mesh, &rho, |r| 1.0 / (1.0 + r)).unwrap()).unwrap();
        let mut fresh = Assembler::scalar(&mesh).unwrap();
        let m2 = fresh.bilinear(&mesh, forms::mass()).unwrap();
        let k2 = fresh.bilinear(&mesh, forms::weighted_laplace_field(&mesh, &rho, |r| 1.0 / (1.0 + r)).unwrap()).unwrap();
        prop_assert_eq!(bits(m.val()), bits(m2.val()));
        prop_assert_eq!(bits(k.val()), bits(k2.val()));
        prop_assert!((m.val().iter().sum::<f64>() - mesh.area()).abs() < 1e-14);
    }

    /// A rigid motion leaves M and K unchanged; scaling by s multiplies M by s², leaves K alone.
    #[test]
    fn rigid_motion_and_scaling(theta in -3.2f64..3.2, sx in -10.0f64..10.0, sy in -10.0f64..10.0,
                                s in 0.2f64..5.0,
                                d in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 16)) {
        let mesh = random_patch(&d);
        let (_, m, k) = mk(&mesh);
        let (_, m2, k2) = mk(&rotate(&mesh, theta, Vector2::new(sx, sy), 1.0));
        let (_, m3, k3) = mk(&rotate(&mesh, 0.0, Vector2::zeros(), s));
        let (mm, km) = (max_abs(m.val()), max_abs(k.val()));
        for i in 0..m.val().len() {
            prop_assert!((m.val()[i] - m2.val()[i]).abs() < 1e-13 * mm);
            prop_assert!((k.val()[i] - k2.val()[i]).abs() < 1e-12 * km);
            prop_assert!((s * s * m.val()[i] - m3.val()[i]).abs() < 1e-13 * mm * s * s);
            prop_assert!((k.val()[i] - k3.val()[i]).abs() < 1e-12 * km);
        }
    }
}

#[test]
fn many_matrices_in_one_pass_equal_separate_assembly() {
    let mesh = disk(Point2::origin(), 1.0, 4).unwrap();
    let rho = nodal(&mesh, |p| 1.0 + p.x * p.y);
    let (mut asm, m, k) = mk(&mesh);
    let s = asm
        .bilinear(
            &mesh,
            forms::weighted_laplace_field(&mesh, &rho, |r| 1.0 / (1.0 + r)).unwrap(),
        )
        .unwrap();
    let (mut m2, mut k2, mut s2) = (asm.zero_matrix(), asm.zero_matrix(), asm.zero_matrix());
    asm.bilinear_many_into(&mesh, [&mut m2, &mut k2, &mut s2], |q, u, v| {
        let g = u.grad.dot(&v.grad);
        [u.value * v.value, g, 1.0 / (1.0 + q.value_of(&rho)) * g]
    })
    .unwrap();
    assert!(bits(m.val()) == bits(m2.val()), "M differs");
    assert!(bits(k.val()) == bits(k2.val()), "K differs");
    assert!(bits(s.val()) == bits(s2.val()), "S differs");
    // A single-matrix assembly after a three-matrix one.
    let m3 = asm.bilinear(&mesh, forms::mass()).unwrap();
    assert!(
        bits(m.val()) == bits(m3.val()),
        "M differs after a three-matrix assembly"
    );
}

/// The specialised M/K kernel (closed-form bilinear map, stiffness from `adj(JᵀJ)`) equals the
/// generic forms for Gauss rules of 1–4 points per direction on the (non-affine) disk and a
/// distorted square.
#[test]
fn mass_and_stiffness_kernel_equals_the_generic_forms_for_any_rule() {
    use motile_fem::{DofMap, EdgeRule, QuadratureRule};
    let meshes = [disk(Point2::origin(), 1.0, 3).unwrap(), distorted_square(6)];
    for mesh in &meshes {
        for n in 1..=4 {
            let rule = QuadratureRule::gauss(n).unwrap();
            let edge = EdgeRule::gauss(2).unwrap();
            let mut asm = Assembler::new(mesh, &DofMap::scalar(mesh), &rule, &edge).unwrap();
            let m = asm.bilinear(mesh, forms::mass()).unwrap();
            let k = asm.bilinear(mesh, forms::laplace()).unwrap();
            let (mut mf, mut kf) = (asm.zero_matrix(), asm.zero_matrix());
            asm.mass_and_stiffness_into(mesh, &mut mf, &mut kf).unwrap();
            for (a, b) in [(&m, &mf), (&k, &kf)] {
                let scale = max_abs(a.val());
                for (x, y) in a.val().iter().zip(b.val()) {
                    assert!((x - y).abs() <= 1e-13 * scale, "n = {n}: {x} vs {y}");
                }
            }
        }
    }
}

/// The owner-computes assembly over several tasks equals a plain serial cell-by-cell scatter
/// (entry by entry, to rounding), and the specialised M/K routine equals the generic kernel and
/// gives bitwise symmetric matrices.
#[test]
fn multi_task_assembly_equals_a_serial_scatter() {
    let mut mesh = disk(Point2::origin(), 1.0, 6).unwrap();
    // Move the nodes so that no two cells are alike.
    let w: Vec<Vector2<f64>> = mesh
        .vertices()
        .iter()
        .map(|p| Vector2::new((3.0 * p.y).sin(), (2.0 * p.x).cos()) * 0.02)
        .collect();
    mesh.advance(&w, 1.0).unwrap();
    let (mut asm, m, k) = mk(&mesh);
    // Serial reference: per cell, 2×2 Gauss by hand, into a map (row, col) -> value.
    let g = 0.5 / 3f64.sqrt();
    let pts = [0.5 - g, 0.5 + g];
    let mut reference = std::collections::HashMap::<(usize, usize), (f64, f64)>::new();
    for cell in mesh.cells() {
        let p = cell.map(|v| mesh.vertices()[v]);
        for &s in &pts {
            for &t in &pts {
                let phi = [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t];
                let ds = [-(1.0 - t), 1.0 - t, t, -t];
                let dt = [-(1.0 - s), -s, s, 1.0 - s];
                let (mut j00, mut j01, mut j10, mut j11) = (0.0, 0.0, 0.0, 0.0);
                for a in 0..4 {
                    j00 += p[a].x * ds[a];
                    j01 += p[a].x * dt[a];
                    j10 += p[a].y * ds[a];
                    j11 += p[a].y * dt[a];
                }
                let det = j00 * j11 - j01 * j10;
                let grad = |a: usize| {
                    Vector2::new(j11 * ds[a] - j10 * dt[a], j00 * dt[a] - j01 * ds[a]) / det
                };
                for a in 0..4 {
                    for b in 0..4 {
                        let e = reference.entry((cell[b], cell[a])).or_default();
                        e.0 += 0.25 * det * phi[a] * phi[b];
                        e.1 += 0.25 * det * grad(a).dot(&grad(b));
                    }
                }
            }
        }
    }
    let (mut mf, mut kf) = (asm.zero_matrix(), asm.zero_matrix());
    asm.mass_and_stiffness_into(&mesh, &mut mf, &mut kf)
        .unwrap();
    let sym = m.symbolic();
    let row_idx = sym.row_idx();
    assert_eq!(reference.len(), row_idx.len());
    let (mmax, kmax) = (max_abs(m.val()), max_abs(k.val()));
    for j in 0..mesh.num_vertices() {
        for at in sym.col_range(j) {
            let (rm, rk) = reference[&(row_idx[at] as usize, j)];
            for (mat, r, scale) in [
                (&m, rm, mmax),
                (&mf, rm, mmax),
                (&k, rk, kmax),
                (&kf, rk, kmax),
            ] {
                let v = mat.val()[at];
                assert!(
                    (v - r).abs() <= 1e-13 * scale,
                    "({}, {j}): {v} vs {r}",
                    row_idx[at]
                );
            }
            // The specialised kernel's element matrices are exactly symmetric, and (i, j) and
            // (j, i) sum the same cells in the same order: M and K are bitwise symmetric.
            let i = row_idx[at] as usize;
            let rows_i = &row_idx[sym.col_range(i)];
            let mirror = sym.col_range(i).start + rows_i.partition_point(|&r| (r as usize) < j);
            assert_eq!(row_idx[mirror] as usize, j);
            for mat in [&mf, &kf] {
                assert_eq!(
                    mat.val()[at].to_bits(),
                    mat.val()[mirror].to_bits(),
                    "({i}, {j})"
                );
            }
        }
    }
}

/// A mesh of the same size but other cells (2×3 against 3×2 cells: same vertex, cell and
/// boundary-edge counts) is refused by the assembler and the field load; before, `bilinear`
/// panicked with an index out of bounds and `linear`/`FieldLoad` returned wrong sums. A clone,
/// a moved copy and the same mesh generated again are accepted.
#[test]
fn a_mesh_of_the_same_size_with_other_cells_is_refused() {
    use motile_fem::{FieldLoad, QuadratureRule};
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 3).unwrap();
    let other = rectangle([0.0, 0.0], [1.0, 1.0], 3, 2).unwrap();
    assert_eq!(
        (
            mesh.num_vertices(),
            mesh.num_cells(),
            mesh.num_boundary_edges()
        ),
        (
            other.num_vertices(),
            other.num_cells(),
            other.num_boundary_edges()
        )
    );
    assert_ne!(mesh.connectivity_key(), other.connectivity_key());
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let refused = |r: Result<_, FemError>| matches!(r, Err(FemError::ConnectivityMismatch { .. }));
    assert!(refused(asm.bilinear(&other, forms::mass()).map(|_| ())));
    assert!(refused(
        asm.linear(&other, forms::load(|_| 1.0)).map(|_| ())
    ));
    let mut load = FieldLoad::new(&mesh, &QuadratureRule::gauss(2).unwrap()).unwrap();
    let u = vec![1.0; mesh.num_vertices()];
    let mut out = vec![0.0; mesh.num_vertices()];
    assert!(refused(load.assemble_into(
        &other,
        [&u],
        [&mut out],
        |[u]| [u]
    )));
    // Same connectivity: accepted.
    let again = rectangle([0.0, 0.0], [1.0, 1.0], 2, 3).unwrap();
    let mut moved = mesh.clone();
    moved
        .advance(&vec![Vector2::new(0.1, 0.0); mesh.num_vertices()], 0.1)
        .unwrap();
    for m in [&mesh, &again, &moved] {
        assert_eq!(m.connectivity_key(), mesh.connectivity_key());
        asm.bilinear(m, forms::mass()).unwrap();
        load.assemble_into(m, [&u], [&mut out], |[u]| [u]).unwrap();
    }
}

/// A vector load is the two scalar loads of its components interleaved (dof `2·node + c`),
/// also over several assembly tasks (4941 nodes: two tasks of at most 4096 nodes, whose parts
/// of the vector start at dof `2·4096`).
#[test]
fn a_vector_load_interleaves_the_scalar_loads_of_its_components() {
    let mesh = rectangle([0.0, 0.0], [2.0, 1.0], 80, 60).unwrap();
    assert!(mesh.num_vertices() > 4096);
    let f = |p: Point2<f64>| Vector2::new((3.0 * p.x).sin() + p.y, p.x * p.y - 1.0);
    let mut vasm = Assembler::vector(&mesh).unwrap();
    let mut b = vasm.zero_vector();
    vasm.linear_vector_into(&mesh, &mut b, |q, v| f(q.x()).dot(&v.value))
        .unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    for c in 0..2 {
        let bc = asm.linear(&mesh, |q, v| f(q.x())[c] * v.value).unwrap();
        for (i, &x) in bc.iter().enumerate() {
            assert_relative_eq!(b[2 * i + c], x, epsilon = 1e-300, max_relative = 1e-14);
        }
    }
}

/// The boundary mass matrix `B_ij = ∮ φ_j φ_i ds` is symmetric and `uᵀBv = ∮ u v ds` for
/// fields that Q1 reproduces on the edges: on `[0, 2] × [0, 1]`, `∮ (1 + x) y ds = 6` and
/// `∮ (1 + x)² ds = 82/3` (the 2-point edge rule is exact for these quadratics).
#[test]
fn boundary_mass_matrix_integrates_products_on_the_boundary() {
    let mesh = rectangle([0.0, 0.0], [2.0, 1.0], 4, 3).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let mut b = asm.zero_matrix();
    asm.boundary_bilinear_into(&mesh, &mut b, |_, u, v| u.value * v.value)
        .unwrap();
    assert!(b.is_symmetric());
    let u = nodal(&mesh, |p| 1.0 + p.x);
    let v = nodal(&mesh, |p| p.y);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a * b).sum::<f64>();
    assert_relative_eq!(dot(&u, &matvec(&b, &v)), 6.0, epsilon = 1e-13);
    assert_relative_eq!(dot(&u, &matvec(&b, &u)), 82.0 / 3.0, epsilon = 1e-13);
}

/// The boundary ids of a Gmsh file select parts of the boundary in a boundary kernel:
/// `EdgePoint::edge` indexes `ReadMesh::boundary_ids`. On a 2×1 rectangle of two cells whose
/// left edge is group 10 and bottom edges group 11, `Σ_i ∮_part φ_i ds` is each part's length
/// (the shape functions sum to one): 1 and 2, and 3 for the two unmarked edges on the top
/// and the right.
#[test]
fn boundary_ids_select_parts_of_the_boundary() {
    const MSH: &str = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n6\n1 0 0 0\n2 1 0 0\n\
                       3 2 0 0\n4 0 1 0\n5 1 1 0\n6 2 1 0\n$EndNodes\n$Elements\n5\n\
                       1 1 2 10 1 1 4\n2 1 2 11 2 1 2\n3 1 2 11 2 2 3\n\
                       4 3 2 5 1 1 2 5 4\n5 3 2 5 1 2 3 6 5\n$EndElements\n";
    let read = motile_mesh::io::read_msh_str(MSH, std::path::Path::new("groups.msh")).unwrap();
    let (mesh, ids) = (&read.mesh, &read.boundary_ids);
    let mut asm = Assembler::scalar(mesh).unwrap();
    let mut length = |id: Option<i64>| {
        let mut b = vec![0.0; mesh.num_vertices()];
        asm.boundary_linear_into(mesh, &mut b, |e, phi| {
            if ids[e.edge] == id { phi.value } else { 0.0 }
        })
        .unwrap();
        b.iter().sum::<f64>()
    };
    assert_relative_eq!(length(Some(10)), 1.0, epsilon = 1e-14);
    assert_relative_eq!(length(Some(11)), 2.0, epsilon = 1e-14);
    assert_relative_eq!(length(None), 3.0, epsilon = 1e-14);
}
