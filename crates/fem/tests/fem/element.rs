//! The Q1 reference element and the per-cell context.

use approx::assert_relative_eq;
use motile_fem::{CellValues, EdgeRule, EdgeValues, Q1Quad, QuadratureRule, ReferenceElement};
use motile_mesh::{Point2, Vector2};
use proptest::prelude::*;

use crate::common::distorted_square;

proptest! {
    /// Σφ = 1, Σ∇φ = 0, and the gradients match central differences.
    #[test]
    fn partition_of_unity_and_gradients(x in 0.0f64..1.0, y in 0.0f64..1.0) {
        let p = Point2::new(x, y);
        let v = Q1Quad.values(&p);
        let g = Q1Quad.gradients(&p);
        prop_assert!((v.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        prop_assert!(g.iter().sum::<Vector2<f64>>().norm() < 1e-15);
        let h = 1e-6;
        let vx = Q1Quad.values(&Point2::new(x + h, y));
        let vy = Q1Quad.values(&Point2::new(x, y + h));
        let wx = Q1Quad.values(&Point2::new(x - h, y));
        let wy = Q1Quad.values(&Point2::new(x, y - h));
        for k in 0..4 {
            prop_assert!(((vx[k] - wx[k]) / (2.0 * h) - g[k].x).abs() < 1e-9);
            prop_assert!(((vy[k] - wy[k]) / (2.0 * h) - g[k].y).abs() < 1e-9);
        }
    }
}

#[test]
fn cell_values_reproduce_linear_fields() {
    let mesh = distorted_square(4);
    let mut cv = CellValues::new(&QuadratureRule::gauss(3).unwrap());
    let u: Vec<f64> = mesh
        .vertices()
        .iter()
        .map(|p| 1.0 + 2.0 * p.x - 3.0 * p.y)
        .collect();
    let mut area = 0.0;
    for c in 0..mesh.num_cells() {
        cv.reinit(&mesh, c).unwrap();
        for q in 0..cv.len() {
            let qp = cv.point(&mesh, q);
            let x = qp.x();
            assert_relative_eq!(
                qp.value_of(&u),
                1.0 + 2.0 * x.x - 3.0 * x.y,
                epsilon = 1e-13
            );
            assert_relative_eq!(qp.grad_of(&u), Vector2::new(2.0, -3.0), epsilon = 1e-12);
            // The mesh has not moved since reset_reference: material point = mapped point.
            assert_relative_eq!(qp.x_ref(), x, epsilon = 1e-15);
            area += cv.jxw(q);
        }
    }
    assert_relative_eq!(area, mesh.area(), epsilon = 1e-13);
}

#[test]
fn edge_values_normals_and_lengths() {
    let mesh = motile_mesh::disk(Point2::origin(), 1.0, 2).unwrap();
    let mut ev = EdgeValues::new(&EdgeRule::gauss(2).unwrap());
    let (mut perimeter, mut flux) = (0.0, Vector2::zeros());
    for e in 0..mesh.num_boundary_edges() {
        ev.reinit(&mesh, e).unwrap();
        for q in 0..ev.len() {
            let p = ev.point(&mesh, q);
            perimeter += ev.jxw(q);
            flux += ev.normal() * ev.jxw(q);
            // Only the two vertices of the edge carry a value on it.
            let be = mesh.boundary_edges()[e];
            let on: f64 = (0..2).map(|k| p.shape((be.local + k) % 4).value).sum();
            assert_relative_eq!(on, 1.0, epsilon = 1e-15);
            assert!(p.normal.dot(&p.x().coords) > 0.9); // outward on the disk
        }
    }
    assert_relative_eq!(perimeter, mesh.perimeter(), epsilon = 1e-13);
    assert!(flux.norm() < 1e-14, "∮ n ds = {flux}");
}
