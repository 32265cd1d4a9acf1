//! Manufactured solutions: −Δu + u = f with Neumann data ∂u/∂n = g, Q1 with 2×2 Gauss.
//! Observed rates over successive halvings of h must be ≥ 1.9 in L² and ≥ 0.95 in H¹.

use motile_fem::{Assembler, QuadratureRule, forms, h1_error, l2_error, linear_combination_into};
use motile_mesh::{Point2, QuadMesh, Vector2, disk};

use crate::common::{distorted_square, solve};

fn exact(p: Point2<f64>) -> f64 {
    (2.0 * p.x + 0.5).sin() * (1.5 * p.y).cos()
}

fn exact_grad(p: Point2<f64>) -> Vector2<f64> {
    Vector2::new(
        2.0 * (2.0 * p.x + 0.5).cos() * (1.5 * p.y).cos(),
        -1.5 * (2.0 * p.x + 0.5).sin() * (1.5 * p.y).sin(),
    )
}

/// Solves on `mesh`; returns the L² and H¹-seminorm errors.
fn errors(mesh: &QuadMesh) -> (f64, f64) {
    let mut asm = Assembler::scalar(mesh).unwrap();
    let m = asm.bilinear(mesh, forms::mass()).unwrap();
    let k = asm.bilinear(mesh, forms::laplace()).unwrap();
    let mut a = asm.zero_matrix();
    linear_combination_into(&mut a, &[(1.0, &m), (1.0, &k)]).unwrap();
    // −Δu = (4 + 2.25) u.
    let mut b = asm.linear(mesh, forms::load(|p| 7.25 * exact(p))).unwrap();
    let mut g = asm.zero_vector();
    asm.boundary_linear_into(
        mesh,
        &mut g,
        forms::neumann(|e| exact_grad(e.x()).dot(&e.normal)),
    )
    .unwrap();
    for (b, g) in b.iter_mut().zip(&g) {
        *b += g;
    }
    let u = solve(&a, &b);
    let rule = QuadratureRule::gauss(4).unwrap();
    (
        l2_error(mesh, &rule, &u, exact).unwrap(),
        h1_error(mesh, &rule, &u, exact_grad).unwrap(),
    )
}

fn check_rates(name: &str, meshes: &[QuadMesh]) {
    let e: Vec<(f64, f64)> = meshes.iter().map(errors).collect();
    for (i, w) in e.windows(2).enumerate() {
        let (rl2, rh1) = ((w[0].0 / w[1].0).log2(), (w[0].1 / w[1].1).log2());
        eprintln!(
            "{name} level {}: L2 {:.3e} -> {:.3e} rate {rl2:.3}, H1 {:.3e} -> {:.3e} rate {rh1:.3}",
            i + 1,
            w[0].0,
            w[1].0,
            w[0].1,
            w[1].1
        );
        assert!(rl2 >= 1.9, "{name}: L2 rate {rl2} at level {}", i + 1);
        assert!(rh1 >= 0.95, "{name}: H1 rate {rh1} at level {}", i + 1);
    }
}

#[test]
fn mms_neumann_disk() {
    let meshes: Vec<QuadMesh> = (2..6)
        .map(|r| disk(Point2::origin(), 1.0, r).unwrap())
        .collect();
    check_rates("disk", &meshes);
}

#[test]
fn mms_neumann_distorted_square() {
    let meshes: Vec<QuadMesh> = [8, 16, 32, 64].into_iter().map(distorted_square).collect();
    check_rates("distorted square", &meshes);
}
