//! Integrals, norms and errors.

use approx::assert_relative_eq;
use motile_fem::{
    EdgeRule, FemError, QuadratureRule, h1_error, h1_seminorm, integral_of_field, integral_of_fn,
    integrate_boundary, l2_error, l2_norm,
};
use motile_mesh::{Point2, Vector2, disk};

use crate::common::{distorted_square, nodal};

#[test]
fn integrals_and_norms() {
    let mesh = distorted_square(6);
    let rule = QuadratureRule::gauss(3).unwrap();
    let area = mesh.area();
    // The domain is still the unit square (boundary nodes slide along the sides).
    assert_relative_eq!(area, 1.0, epsilon = 1e-14);
    let one = vec![1.0; mesh.num_vertices()];
    assert_relative_eq!(
        integral_of_field(&mesh, &rule, &one).unwrap(),
        1.0,
        epsilon = 1e-14
    );
    assert_relative_eq!(l2_norm(&mesh, &rule, &one).unwrap(), 1.0, epsilon = 1e-14);
    // ∫ x y over the unit square = 1/4, and Q1 interpolates the bilinear function on any
    // quad only approximately, but integral_of_fn integrates it to quadrature accuracy.
    assert_relative_eq!(
        integral_of_fn(&mesh, &rule, |p| p.x * p.y).unwrap(),
        0.25,
        epsilon = 1e-14
    );
    // A linear field: Q1 reproduces it exactly, so the errors vanish.
    let lin = |p: Point2<f64>| 2.0 - p.x + 3.0 * p.y;
    let u = nodal(&mesh, lin);
    assert!(l2_error(&mesh, &rule, &u, lin).unwrap() < 1e-14);
    assert!(h1_error(&mesh, &rule, &u, |_| Vector2::new(-1.0, 3.0)).unwrap() < 1e-13);
    assert_relative_eq!(
        h1_seminorm(&mesh, &rule, &u).unwrap(),
        10f64.sqrt(),
        epsilon = 1e-13
    );
    // ∫ (2 − x + 3y) = 2 − 1/2 + 3/2 = 3.
    assert_relative_eq!(
        integral_of_field(&mesh, &rule, &u).unwrap(),
        3.0,
        epsilon = 1e-13
    );
    // ‖u‖² = ∫ (2 − x + 3y)² = 4 + 1/3 + 3 − 2 + 6 − 3/2 = 59/6.
    assert_relative_eq!(
        l2_norm(&mesh, &rule, &u).unwrap(),
        (59.0f64 / 6.0).sqrt(),
        epsilon = 1e-13
    );
    assert!(matches!(
        l2_norm(&mesh, &rule, &[1.0; 3]),
        Err(FemError::LengthMismatch { found: 3, .. })
    ));
}

#[test]
fn boundary_integrals() {
    let mesh = disk(Point2::origin(), 2.0, 3).unwrap();
    let rule = EdgeRule::gauss(2).unwrap();
    let per = integrate_boundary(&mesh, &rule, |_| 1.0).unwrap();
    assert_relative_eq!(per, mesh.perimeter(), epsilon = 1e-13);
    // Divergence theorem for the field x: ∮ x n_x ds = |Ω_h|.
    let flux = integrate_boundary(&mesh, &rule, |e| e.x().x * e.normal.x).unwrap();
    assert_relative_eq!(flux, mesh.area(), epsilon = 1e-13);
}
