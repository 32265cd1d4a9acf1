//! Errors and norms of interleaved vector fields, and exact functions that are not finite.

use approx::assert_relative_eq;
use motile_fem::{
    FemError, QuadratureRule, h1_error, h1_error_vector, h1_seminorm, h1_seminorm_vector, l2_error,
    l2_error_vector, l2_norm, l2_norm_vector,
};
use motile_mesh::{Point2, QuadMesh, Vector2, rectangle};
use nalgebra::Matrix2;
use std::f64::consts::PI;

use crate::common::distorted_square;

/// The smooth field `(sin πx cos πy, eˣ y²)` and its gradient, rows = components.
fn smooth(p: Point2<f64>) -> Vector2<f64> {
    Vector2::new((PI * p.x).sin() * (PI * p.y).cos(), p.x.exp() * p.y * p.y)
}
fn smooth_grad(p: Point2<f64>) -> Matrix2<f64> {
    Matrix2::new(
        PI * (PI * p.x).cos() * (PI * p.y).cos(),
        -PI * (PI * p.x).sin() * (PI * p.y).sin(),
        p.x.exp() * p.y * p.y,
        2.0 * p.x.exp() * p.y,
    )
}

/// The interleaved nodal interpolant `u[2·node + c] = f_c(x_node)`.
fn interpolate(mesh: &QuadMesh, f: impl Fn(Point2<f64>) -> Vector2<f64>) -> Vec<f64> {
    mesh.vertices()
        .iter()
        .flat_map(|&p| {
            let v = f(p);
            [v.x, v.y]
        })
        .collect()
}

/// Component `c` of an interleaved field.
fn component(u: &[f64], c: usize) -> Vec<f64> {
    u.iter().skip(c).step_by(2).copied().collect()
}

#[test]
fn vector_interpolation_errors_converge_at_rates_2_and_1() {
    let rule = QuadratureRule::gauss(4).unwrap();
    let mut errors = Vec::new();
    for n in [4, 8, 16, 32, 64] {
        let mesh = rectangle([0.0, 0.0], [2.0, 1.0], 2 * n, n).unwrap();
        let u = interpolate(&mesh, smooth);
        errors.push((
            l2_error_vector(&mesh, &rule, &u, smooth).unwrap(),
            h1_error_vector(&mesh, &rule, &u, smooth_grad).unwrap(),
        ));
    }
    let rates: Vec<(f64, f64)> = errors
        .windows(2)
        .map(|w| ((w[0].0 / w[1].0).log2(), (w[0].1 / w[1].1).log2()))
        .collect();
    println!("errors {errors:?}\nrates {rates:?}");
    let (l2, h1) = rates[rates.len() - 1];
    assert!((l2 - 2.0).abs() < 0.1, "L2 rate {l2}, rates {rates:?}");
    assert!((h1 - 1.0).abs() < 0.1, "H1 rate {h1}, rates {rates:?}");
    for &(l2, h1) in &rates[1..] {
        assert!(
            (l2 - 2.0).abs() < 0.1 && (h1 - 1.0).abs() < 0.1,
            "{rates:?}"
        );
    }
}

#[test]
fn vector_errors_are_the_root_sum_of_squares_of_the_component_errors() {
    let rule = QuadratureRule::gauss(4).unwrap();
    let mesh = distorted_square(7);
    let u = interpolate(&mesh, smooth);
    let (u0, u1) = (component(&u, 0), component(&u, 1));
    let l2 = l2_error_vector(&mesh, &rule, &u, smooth).unwrap();
    let l2_0 = l2_error(&mesh, &rule, &u0, |p| smooth(p).x).unwrap();
    let l2_1 = l2_error(&mesh, &rule, &u1, |p| smooth(p).y).unwrap();
    assert!(l2_0 > 1e-3 && l2_1 > 1e-4, "{l2_0} {l2_1}");
    assert_relative_eq!(l2, l2_0.hypot(l2_1), max_relative = 1e-12);
    let h1 = h1_error_vector(&mesh, &rule, &u, smooth_grad).unwrap();
    let row = |p: Point2<f64>, r: usize| smooth_grad(p).row(r).transpose();
    let h1_0 = h1_error(&mesh, &rule, &u0, |p| row(p, 0)).unwrap();
    let h1_1 = h1_error(&mesh, &rule, &u1, |p| row(p, 1)).unwrap();
    assert_relative_eq!(h1, h1_0.hypot(h1_1), max_relative = 1e-12);
    // Rows are components: the transposed gradient is another (wrong) exact gradient.
    let transposed = h1_error_vector(&mesh, &rule, &u, |p| smooth_grad(p).transpose()).unwrap();
    assert!(transposed > 2.0 * h1, "{transposed} vs {h1}");
    // The norms likewise.
    assert_relative_eq!(
        l2_norm_vector(&mesh, &rule, &u).unwrap(),
        l2_norm(&mesh, &rule, &u0)
            .unwrap()
            .hypot(l2_norm(&mesh, &rule, &u1).unwrap()),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        h1_seminorm_vector(&mesh, &rule, &u).unwrap(),
        h1_seminorm(&mesh, &rule, &u0)
            .unwrap()
            .hypot(h1_seminorm(&mesh, &rule, &u1).unwrap()),
        max_relative = 1e-12
    );
}

#[test]
fn a_bilinear_vector_field_has_zero_error() {
    let rule = QuadratureRule::gauss(3).unwrap();
    let mesh = rectangle([-1.0, 0.5], [2.0, 1.5], 6, 5).unwrap();
    let f = |p: Point2<f64>| {
        Vector2::new(
            1.0 + 2.0 * p.x - p.y + 3.0 * p.x * p.y,
            -p.x + 0.5 * p.y + p.x * p.y,
        )
    };
    let grad =
        |p: Point2<f64>| Matrix2::new(2.0 + 3.0 * p.y, -1.0 + 3.0 * p.x, -1.0 + p.y, 0.5 + p.x);
    let u = interpolate(&mesh, f);
    let l2 = l2_error_vector(&mesh, &rule, &u, f).unwrap();
    let h1 = h1_error_vector(&mesh, &rule, &u, grad).unwrap();
    println!("bilinear: L2 {l2:e}, H1 {h1:e}");
    assert!(l2 < 1e-14, "{l2:e}");
    assert!(h1 < 1e-13, "{h1:e}");
    // Not vacuous: a perturbed field has an error.
    let mut v = u.clone();
    v[7] += 1e-3;
    assert!(l2_error_vector(&mesh, &rule, &v, f).unwrap() > 1e-5);
}

#[test]
fn vector_errors_check_the_length() {
    let rule = QuadratureRule::gauss(2).unwrap();
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let scalar = vec![0.0; mesh.num_vertices()];
    for r in [
        l2_error_vector(&mesh, &rule, &scalar, |_| Vector2::zeros()),
        h1_error_vector(&mesh, &rule, &scalar, |_| Matrix2::zeros()),
        l2_norm_vector(&mesh, &rule, &scalar),
        h1_seminorm_vector(&mesh, &rule, &scalar),
    ] {
        assert!(
            matches!(
                r,
                Err(FemError::LengthMismatch {
                    what: "nodal vector field",
                    found: 9,
                    expected: 18
                })
            ),
            "{r:?}"
        );
    }
}

/// The lowest cell of the 4 × 2 rectangle `[0, 2] × [0, 1]` with quadrature points at `x > 1.5`:
/// cell 3 (the last of the first row).
fn nan_right_of_1_5(p: Point2<f64>) -> f64 {
    if p.x > 1.5 { f64::NAN } else { p.x }
}

fn non_finite_exact(r: Result<f64, FemError>) -> Option<(&'static str, usize, [f64; 2], f64)> {
    match r {
        Err(FemError::NonFiniteExact {
            what,
            cell,
            x,
            value,
        }) => Some((what, cell, x, value)),
        _ => None,
    }
}

#[test]
fn a_non_finite_exact_function_is_an_error_not_nan() {
    let rule = QuadratureRule::gauss(4).unwrap();
    let mesh = rectangle([0.0, 0.0], [2.0, 1.0], 4, 2).unwrap();
    let u = vec![0.0; mesh.num_vertices()];
    let uv = vec![0.0; 2 * mesh.num_vertices()];
    // Scalar L2.
    let r = l2_error(&mesh, &rule, &u, nan_right_of_1_5);
    let msg = r.as_ref().map_err(ToString::to_string).err();
    let (what, cell, x, value) = non_finite_exact(r).unwrap();
    assert_eq!((what, cell), ("exact solution", 3));
    assert!(x[0] > 1.5 && x[0] < 2.0 && value.is_nan(), "{x:?} {value}");
    let msg = msg.unwrap();
    assert!(
        msg.contains("exact solution is not finite") && msg.contains("cell 3"),
        "{msg}"
    );
    // Scalar H1: an infinite component of the gradient.
    let r = h1_error(&mesh, &rule, &u, |p| {
        Vector2::new(0.0, if p.x > 1.5 { f64::INFINITY } else { 1.0 })
    });
    assert!(matches!(non_finite_exact(r), Some(("exact gradient", 3, _, v)) if v == f64::INFINITY));
    // Vector L2, the NaN in the second component only.
    let r = l2_error_vector(&mesh, &rule, &uv, |p| {
        Vector2::new(p.y, nan_right_of_1_5(p))
    });
    assert!(matches!(non_finite_exact(r), Some(("exact solution", 3, _, v)) if v.is_nan()));
    // Vector H1, −inf in entry (1, 0).
    let r = h1_error_vector(&mesh, &rule, &uv, |p| {
        Matrix2::new(
            0.0,
            0.0,
            if p.x > 1.5 { f64::NEG_INFINITY } else { 0.0 },
            0.0,
        )
    });
    assert!(
        matches!(non_finite_exact(r), Some(("exact gradient", 3, _, v)) if v == f64::NEG_INFINITY)
    );
    // A NaN everywhere names cell 0; finite exact functions still give finite errors.
    let r = l2_error(&mesh, &rule, &u, |_| f64::NAN);
    assert!(matches!(
        non_finite_exact(r),
        Some(("exact solution", 0, _, _))
    ));
    assert!(l2_error(&mesh, &rule, &u, |p| p.x).unwrap().is_finite());
}
