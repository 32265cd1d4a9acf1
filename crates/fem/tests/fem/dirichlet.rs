//! `apply_dirichlet`: symmetric elimination of Dirichlet dofs on an assembled system.

use motile_fem::{
    Assembler, FemError, QuadratureRule, apply_dirichlet, forms, h1_error, l2_error,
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
