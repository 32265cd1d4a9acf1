//! The Q1 reference element and the per-cell context.

use approx::assert_relative_eq;
use motile_fem::{CellValues, EdgeRule, EdgeValues, Q1Quad, QuadratureRule, ReferenceElement};
use motile_mesh::{Matrix2, Point2, Vector2};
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

/// The accessors of `CellValues` agree with its point view, and describe the cell's map: the
/// shape values interpolate the corners to the mapped point and the physical gradients of the
/// coordinate fields are the identity, `Σ_k x_k ⊗ ∇φ_k = I`, at every point of a distorted
/// (non-affine) cell. Cells are visited out of order so that `cell()` is the last one.
#[test]
fn cell_values_accessors_describe_the_map() {
    let mesh = distorted_square(3);
    let mut cv = CellValues::new(&QuadratureRule::gauss(2).unwrap());
    assert_eq!(cv.len(), 4);
    assert!(!cv.is_empty());
    for c in [4, 0, 7, 1] {
        cv.reinit(&mesh, c).unwrap();
        assert_eq!(cv.cell(), c);
        let nodes = mesh.cells()[c];
        for q in 0..cv.len() {
            let p = cv.point(&mesh, q);
            assert_eq!((p.cell, p.index), (c, q));
            assert_eq!(p.nodes(), &nodes);
            let reference = Q1Quad.values(&p.xi);
            let (mut x, mut dx) = (Vector2::zeros(), Matrix2::zeros());
            for k in 0..4 {
                assert_eq!(cv.shape_value(k, q), p.shape(k).value);
                assert_eq!(cv.shape_value(k, q), reference[k]);
                assert_eq!(cv.shape_grad(k, q), p.shape(k).grad);
                let xk = mesh.vertices()[nodes[k]].coords;
                x += xk * cv.shape_value(k, q);
                dx += xk * cv.shape_grad(k, q).transpose();
            }
            assert_relative_eq!(x, p.x().coords, epsilon = 1e-15);
            assert_relative_eq!(dx, Matrix2::identity(), epsilon = 1e-12);
        }
    }
}

/// `EdgeValues` on every boundary edge of a distorted square: the point at parameter `t` is
/// `a + t (b − a)` for the edge's vertices `a → b`, the shape functions there are `1 − t` and
/// `t` at `a` and `b` (zero at the other two), the weights add up to the edge length, the
/// normal is the mesh's outward unit normal, and the physical gradients of the coordinate
/// fields are the identity.
#[test]
fn edge_values_parametrise_each_edge() {
    let mesh = distorted_square(3);
    let rule = EdgeRule::gauss(3).unwrap();
    let mut ev = EdgeValues::new(&rule);
    assert_eq!(ev.len(), 3);
    assert!(!ev.is_empty());
    for e in 0..mesh.num_boundary_edges() {
        ev.reinit(&mesh, e).unwrap();
        let be = mesh.boundary_edges()[e];
        let [a, b] = be.vertices.map(|v| mesh.vertices()[v]);
        assert_eq!(ev.normal(), mesh.boundary_edge_normal(e));
        assert_relative_eq!(ev.normal().norm(), 1.0, epsilon = 1e-15);
        let mut length = 0.0;
        for q in 0..ev.len() {
            let p = ev.point(&mesh, q);
            assert_eq!(
                (p.edge, p.cell, p.local, p.index),
                (e, be.cell, be.local, q)
            );
            assert_eq!(p.jxw, ev.jxw(q));
            assert_eq!(p.normal, ev.normal());
            length += ev.jxw(q);
            assert_relative_eq!(p.x(), a + (b - a) * p.t, epsilon = 1e-15);
            let v = p.shape_values();
            assert_relative_eq!(v[be.local], 1.0 - p.t, epsilon = 1e-15);
            assert_relative_eq!(v[(be.local + 1) % 4], p.t, epsilon = 1e-15);
            assert_eq!(v[(be.local + 2) % 4], 0.0);
            assert_eq!(v[(be.local + 3) % 4], 0.0);
            let dx: Matrix2<f64> = (0..4)
                .map(|k| mesh.vertices()[p.nodes()[k]].coords * p.shape_grads()[k].transpose())
                .sum();
            assert_relative_eq!(dx, Matrix2::identity(), epsilon = 1e-12);
        }
        assert_relative_eq!(length, (b - a).norm(), epsilon = 1e-15);
    }
}
