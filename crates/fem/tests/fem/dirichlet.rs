//! `apply_dirichlet`: symmetric elimination of Dirichlet dofs on an assembled system.

use faer::sparse::Triplet;
use motile_fem::{
    Assembler, FemError, QuadratureRule, SparseMatrix, apply_dirichlet, forms, h1_error, l2_error,
    linear_combination_into,
};
use motile_mesh::{Point2, QuadMesh, Vector2, disk, rectangle};

use crate::common::{dense, distorted_square, solve};

fn exact(p: Point2<f64>) -> f64 {
    p.x.exp() * (2.0 * p.y).cos() + p.x * p.y
}

fn exact_grad(p: Point2<f64>) -> Vector2<f64> {
    Vector2::new(
        p.x.exp() * (2.0 * p.y).cos() + p.y,
        -2.0 * p.x.exp() * (2.0 * p.y).sin() + p.x,
    )
}

/// −Δu + u = f with u = g on the boundary nodes; the L² and H¹-seminorm errors.
fn errors(mesh: &QuadMesh) -> (f64, f64) {
    let mut asm = Assembler::scalar(mesh).unwrap();
    let m = asm.bilinear(mesh, forms::mass()).unwrap();
    let k = asm.bilinear(mesh, forms::laplace()).unwrap();
    let mut a = asm.zero_matrix();
    linear_combination_into(&mut a, &[(1.0, &m), (1.0, &k)]).unwrap();
    // −Δu = 3 eˣ cos 2y.
    let mut b = asm
        .linear(
            mesh,
            forms::load(|p| 3.0 * p.x.exp() * (2.0 * p.y).cos() + exact(p)),
        )
        .unwrap();
    let g: Vec<f64> = mesh.vertices().iter().map(|&p| exact(p)).collect();
    apply_dirichlet(&mut a, &mut b, mesh.boundary_vertex_flags(), &g).unwrap();
    assert!(
        a.is_symmetric(),
        "the elimination keeps the matrix symmetric"
    );
    let u = solve(&a, &b);
    for (i, &on) in mesh.boundary_vertex_flags().iter().enumerate() {
        if on {
            assert!(
                (u[i] - g[i]).abs() <= 1e-12 * (1.0 + g[i].abs()),
                "node {i}"
            );
        }
    }
    let rule = QuadratureRule::gauss(4).unwrap();
    (
        l2_error(mesh, &rule, &u, exact).unwrap(),
        h1_error(mesh, &rule, &u, exact_grad).unwrap(),
    )
}

#[test]
fn dirichlet_rates_are_two_and_one() {
    for (name, meshes) in [
        (
            "disk",
            (2..6)
                .map(|r| disk(Point2::origin(), 1.0, r).unwrap())
                .collect::<Vec<_>>(),
        ),
        (
            "distorted square",
            [8, 16, 32, 64].into_iter().map(distorted_square).collect(),
        ),
    ] {
        let e: Vec<(f64, f64)> = meshes.iter().map(errors).collect();
        for w in e.windows(2) {
            let (rl2, rh1) = ((w[0].0 / w[1].0).log2(), (w[0].1 / w[1].1).log2());
            assert!(rl2 >= 1.9 && rh1 >= 0.95, "{name}: rates {rl2} {rh1}");
        }
    }
}

#[test]
fn dirichlet_elimination_is_exact_on_a_small_system() {
    // On a 2×2 square, fix the four nodes of the left and bottom sides... compare with the
    // reduced system solved densely.
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let a0 = asm.bilinear(&mesh, forms::laplace()).unwrap();
    let b0: Vec<f64> = (0..9).map(|i| 1.0 + i as f64).collect();
    let fixed: Vec<bool> = mesh
        .vertices()
        .iter()
        .map(|p| p.x == 0.0 || p.y == 0.0)
        .collect();
    let g: Vec<f64> = (0..9)
        .map(|i| if fixed[i] { 0.5 * i as f64 } else { f64::NAN })
        .collect();
    let (mut a, mut b) = (a0.clone(), b0.clone());
    apply_dirichlet(&mut a, &mut b, &fixed, &g).unwrap();
    assert!(a.shares_pattern(&a0), "the pattern is kept");
    let (d0, d) = (dense(&a0), dense(&a));
    for i in 0..9 {
        for j in 0..9 {
            let expect = if !fixed[i] && !fixed[j] {
                d0[(i, j)]
            } else if i == j {
                d0[(i, i)]
            } else {
                0.0
            };
            assert_eq!(d[(i, j)], expect, "entry ({i}, {j})");
        }
        let expect = if fixed[i] {
            d0[(i, i)] * g[i]
        } else {
            b0[i]
                - (0..9)
                    .filter(|&j| fixed[j])
                    .map(|j| d0[(i, j)] * g[j])
                    .sum::<f64>()
        };
        assert!(
            (b[i] - expect).abs() < 1e-14,
            "b[{i}] = {} against {expect}",
            b[i]
        );
    }
}

#[test]
fn dirichlet_refuses_bad_input_and_changes_nothing() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let a0 = asm.bilinear(&mesh, forms::laplace()).unwrap();
    let b0 = vec![1.0; 9];
    let fixed = mesh.boundary_vertex_flags().to_vec();
    let g = vec![0.0; 9];
    let (mut a, mut b) = (a0.clone(), b0.clone());
    let e = apply_dirichlet(&mut a, &mut b[..8], &fixed, &g).unwrap_err();
    assert!(
        matches!(
            e,
            FemError::LengthMismatch {
                found: 8,
                expected: 9,
                ..
            }
        ),
        "{e}"
    );
    let e = apply_dirichlet(&mut a, &mut b, &fixed[..3], &g).unwrap_err();
    assert!(
        matches!(e, FemError::LengthMismatch { found: 3, .. }),
        "{e}"
    );
    let e = apply_dirichlet(&mut a, &mut b, &fixed, &g[..1]).unwrap_err();
    assert!(
        matches!(e, FemError::LengthMismatch { found: 1, .. }),
        "{e}"
    );
    let mut bad = g.clone();
    bad[2] = f64::NAN;
    let e = apply_dirichlet(&mut a, &mut b, &fixed, &bad).unwrap_err();
    assert!(
        matches!(e, FemError::InvalidDirichlet { dof: 2, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("dof 2"), "{e}");
    // A value at a free dof is not used: NaN there is fine.
    let mut free_nan = g.clone();
    free_nan[4] = f64::NAN;
    assert!(!fixed[4]);
    assert_eq!(a.val(), a0.val());
    assert_eq!(b, b0);
    apply_dirichlet(&mut a, &mut b, &fixed, &free_nan).unwrap();
    assert!(b.iter().all(|x| x.is_finite()));
}

/// The matrix of `(row, col, value)` entries, `n × n`.
fn matrix(n: usize, entries: &[(usize, usize, f64)]) -> SparseMatrix {
    let t: Vec<Triplet<usize, usize, f64>> = entries
        .iter()
        .map(|&(i, j, v)| Triplet::new(i, j, v))
        .collect();
    SparseMatrix::try_new_from_triplets(n, n, &t).unwrap()
}

/// A fixed dof whose stored diagonal is zero or not finite gets the diagonal 1 and `b_i = g_i`
/// (so the eliminated system still gives `u_i = g_i`); a free dof's zero diagonal and a fixed
/// dof's finite non-zero diagonal are kept.
#[test]
fn a_zero_or_non_finite_diagonal_of_a_fixed_dof_becomes_one() {
    // Dofs 0, 2, 4 fixed with diagonals 0, NaN and 5; dof 1 free with diagonal 4, dof 3 free
    // with diagonal 0. Off-diagonal couplings −1 between neighbours.
    let mut entries = vec![
        (0, 0, 0.0),
        (1, 1, 4.0),
        (2, 2, f64::NAN),
        (3, 3, 0.0),
        (4, 4, 5.0),
    ];
    for i in 0..4 {
        entries.extend([(i, i + 1, -1.0), (i + 1, i, -1.0)]);
    }
    let mut a = matrix(5, &entries);
    let mut b = vec![10.0, 20.0, 30.0, 40.0, 50.0];
    let fixed = [true, false, true, false, true];
    let g = [2.0, f64::NAN, 3.0, f64::NAN, 7.0];
    apply_dirichlet(&mut a, &mut b, &fixed, &g).unwrap();
    let d = dense(&a);
    let diag = [1.0, 4.0, 1.0, 0.0, 5.0];
    for i in 0..5 {
        for j in 0..5 {
            let expect = if i == j { diag[i] } else { 0.0 };
            assert_eq!(d[(i, j)], expect, "entry ({i}, {j})");
        }
    }
    // b_i = a_ii g_i at fixed dofs; b_j − Σ a_ji g_i (a_ji = −1) at the free ones.
    assert_eq!(b, [2.0, 20.0 + 2.0 + 3.0, 3.0, 40.0 + 3.0 + 7.0, 35.0]);
}

/// A fixed dof whose column stores no diagonal entry cannot be eliminated: the error names it
/// and `A` and `b` are unchanged.
#[test]
fn a_fixed_dof_without_a_stored_diagonal_is_refused() {
    // Column 1 stores only its off-diagonal entries.
    let a0 = matrix(
        3,
        &[
            (0, 0, 2.0),
            (0, 1, -1.0),
            (1, 0, -1.0),
            (1, 2, -1.0),
            (2, 1, -1.0),
            (2, 2, 2.0),
        ],
    );
    let b0 = vec![1.0, 2.0, 3.0];
    let (mut a, mut b) = (a0.clone(), b0.clone());
    let e = apply_dirichlet(&mut a, &mut b, &[false, true, false], &[0.0; 3]).unwrap_err();
    assert!(
        matches!(&e, FemError::InvalidDirichlet { dof: 1, reason } if reason.contains("diagonal")),
        "{e}"
    );
    assert_eq!(a.val(), a0.val());
    assert_eq!(b, b0);
    // The dofs whose columns have a diagonal can be fixed.
    apply_dirichlet(&mut a, &mut b, &[true, false, true], &[1.0, 0.0, 1.0]).unwrap();
    assert_eq!(b, [2.0, 4.0, 2.0]);
}
