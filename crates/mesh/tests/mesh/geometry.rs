//! Geometry: areas, perimeter, centroid, quality, normals; refinement keeps areas and converges
//! to the disk at second order.

use approx::assert_relative_eq;
use motile_mesh::{Circle, Point2, Polygonal, QuadMesh, Vector2, disk, rectangle};
use proptest::prelude::*;

#[test]
fn disk_area_converges_to_pi_at_second_order() {
    let errs: Vec<f64> = (1..=6)
        .map(|r| (disk(Point2::origin(), 1.0, r).unwrap().area() - std::f64::consts::PI).abs())
        .collect();
    for w in errs.windows(2) {
        let rate = (w[0] / w[1]).log2();
        assert!(
            (1.95..2.05).contains(&rate),
            "rate {rate} from errors {errs:?}"
        );
    }
}

#[test]
fn disk_any_center_and_radius() {
    let c = Point2::new(2.5, -1.0);
    let m = disk(c, 3.0, 4).unwrap();
    let unit = disk(Point2::origin(), 1.0, 4).unwrap();
    assert_relative_eq!(m.area(), 9.0 * unit.area(), epsilon = 1e-12);
    assert_relative_eq!(m.perimeter(), 3.0 * unit.perimeter(), epsilon = 1e-12);
    let g = m.centroid();
    assert_relative_eq!(g.x, 2.5, epsilon = 1e-12);
    assert_relative_eq!(g.y, -1.0, epsilon = 1e-12);
    // Every boundary vertex lies on the circle.
    for (v, p) in m.vertices().iter().enumerate() {
        if m.is_boundary_vertex(v) {
            assert_relative_eq!((p - c).norm(), 3.0, epsilon = 1e-14);
        }
    }
    let err = m
        .boundary_normal_rms_error(&Circle {
            center: c,
            radius: 3.0,
        })
        .unwrap();
    let err_unit = unit.boundary_normal_rms_error(&Circle::unit()).unwrap();
    assert_relative_eq!(err, err_unit, epsilon = 1e-12);
}

#[test]
fn perimeter_converges_to_two_pi() {
    let m = disk(Point2::origin(), 1.0, 6).unwrap();
    // Chord polygon of 256 sides: 256 · 2 sin(π/256).
    let n = 256.0;
    assert_relative_eq!(
        m.perimeter(),
        n * 2.0 * (std::f64::consts::PI / n).sin(),
        epsilon = 1e-12
    );
}

#[test]
fn vertex_normals_are_the_parallelogram_average() {
    let m = disk(Point2::origin(), 1.0, 3).unwrap();
    let normals = m.boundary_vertex_normals();
    let mut worst: f64 = 0.0;
    for (v, n) in normals.iter().enumerate() {
        if m.is_boundary_vertex(v) {
            assert_relative_eq!(n.norm(), 1.0, epsilon = 1e-14);
            // On a uniformly refined circle the averaged normal is exactly radial.
            worst = worst.max((n - m.vertices()[v].coords).norm());
        } else {
            assert_eq!(n.norm(), 0.0);
        }
    }
    assert!(worst < 1e-13, "{worst}");
}

#[test]
fn rectangle_geometry() {
    let m = rectangle([-1.0, 2.0], [3.0, 3.0], 8, 2).unwrap();
    assert_relative_eq!(m.area(), 4.0, epsilon = 1e-14);
    assert_relative_eq!(m.perimeter(), 10.0, epsilon = 1e-14);
    assert_relative_eq!(m.centroid().x, 1.0, epsilon = 1e-14);
    assert_relative_eq!(m.centroid().y, 2.5, epsilon = 1e-14);
    let q = m.quality();
    assert_relative_eq!(q.min_jacobian, 0.5 * 0.5, epsilon = 1e-14);
    assert_relative_eq!(q.min_scaled_jacobian, 1.0, epsilon = 1e-14);
    assert_relative_eq!(m.h_max(), 0.5 * 2f64.sqrt(), epsilon = 1e-14);
    assert_relative_eq!(m.h_min(), m.h_max(), epsilon = 1e-14);
}

/// A rectangle grid with interior nodes displaced by bounded random offsets (straight edges).
fn distorted(nx: usize, ny: usize, offsets: &[(f64, f64)]) -> QuadMesh {
    let base = rectangle([0.0, 0.0], [1.0, 1.0], nx, ny).unwrap();
    let (hx, hy) = (1.0 / nx as f64, 1.0 / ny as f64);
    let v: Vec<Point2<f64>> = base
        .vertices()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if base.is_boundary_vertex(i) {
                *p
            } else {
                let o = offsets[i % offsets.len()];
                p + Vector2::new(0.3 * hx * o.0, 0.3 * hy * o.1)
            }
        })
        .collect();
    QuadMesh::new(v, base.cells().to_vec()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Refinement of a straight-edged mesh keeps every cell's area exactly (to round-off) and
    /// the total area.
    #[test]
    fn refinement_keeps_area(offsets in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 1..40),
                             nx in 1usize..6, ny in 1usize..6) {
        let m = distorted(nx, ny, &offsets);
        let r = m.refined(&Polygonal).unwrap();
        prop_assert_eq!(r.num_cells(), 4 * m.num_cells());
        for c in 0..m.num_cells() {
            let children: f64 = (0..4).map(|k| r.cell_area(4 * c + k)).sum();
            prop_assert!((children - m.cell_area(c)).abs() <= 1e-15 * 8.0);
        }
        prop_assert!((r.area() - 1.0).abs() < 1e-13);
        prop_assert!(r.quality().min_jacobian > 0.0);
    }
}

#[test]
fn match_vertices_by_position() {
    let m = disk(Point2::origin(), 1.0, 2).unwrap();
    let mut points: Vec<Point2<f64>> = m.vertices().iter().rev().copied().collect();
    points[3].x += 1e-12;
    let map = m.match_vertices(&points, 1e-9).unwrap();
    let n = m.num_vertices();
    for (i, &j) in map.iter().enumerate() {
        assert_eq!(j, n - 1 - i);
    }
    points[5].y += 1e-3;
    let err = m.match_vertices(&points, 1e-9).unwrap_err();
    assert!(
        matches!(err, motile_mesh::MeshError::UnmatchedVertex { vertex, .. } if vertex == n - 1 - 5),
        "{err}"
    );
}

/// A tolerance that is NaN or negative matches nothing: it is refused as a parameter, not
/// reported as vertex 0 having no point (as it was), however exact the points are.
#[test]
fn match_vertices_refuses_a_nan_or_negative_tolerance() {
    let m = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let points = m.vertices().to_vec();
    for tol in [f64::NAN, -1.0, f64::NEG_INFINITY] {
        let err = m.match_vertices(&points, tol).unwrap_err();
        assert!(
            matches!(
                err,
                motile_mesh::MeshError::InvalidParameter {
                    name: "tolerance",
                    ..
                }
            ),
            "{tol}: {err}"
        );
    }
    assert_eq!(
        m.match_vertices(&points, 0.0).unwrap(),
        (0..9).collect::<Vec<_>>()
    );
}
