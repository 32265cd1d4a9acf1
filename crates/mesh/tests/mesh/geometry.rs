//! Geometry: areas, perimeter, centroid, quality, normals; refinement keeps areas and converges
//! to the disk at second order.

use approx::assert_relative_eq;
use motile_mesh::{
    BoundaryShape, Circle, GAUSS2_01, Point2, Polygonal, QuadMesh, Vector2, disk, jacobian_at,
    quad_area, rectangle,
};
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
    // One normal per vertex.
    assert_eq!(normals.len(), m.num_vertices());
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
/// Each offset is at most 0.2 of the spacing per axis, so an edge's components change by at
/// most 0.4 of it and every corner's Jacobian is at least `(1 − 0.4)² − 0.4² = 0.2` of
/// `hx·hy`: the mesh is valid for every offset. (With 0.3 the bound is `0.4² − 0.6² < 0`, and
/// proptest found an inverted cell.)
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
                p + Vector2::new(0.2 * hx * o.0, 0.2 * hy * o.1)
            }
        })
        .collect();
    QuadMesh::new(v, base.cells().to_vec()).unwrap()
}

/// The distorted meshes are valid for extreme offsets, among them the case that inverted a
/// cell when the offsets were 0.3 of the spacing.
#[test]
fn distorted_meshes_are_valid_for_extreme_offsets() {
    let found = [
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.4623439408404769, 0.6530939906847927),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.0),
        (0.8290185825583862, 0.9512538495171856),
        (-0.9665148394945414, -0.9529491653409443),
    ];
    for offsets in [
        &found[..],
        &[(1.0, 1.0), (-1.0, -1.0)],
        &[(1.0, -1.0), (-1.0, 1.0)],
        &[(1.0, 1.0), (-1.0, -1.0), (-1.0, 1.0)],
    ] {
        for nx in 1..6 {
            for ny in 1..6 {
                assert!(distorted(nx, ny, offsets).quality().min_jacobian > 0.0);
            }
        }
    }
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

/// The quad (0,0) (2,0) (3,3) (0,1): its bilinear map from `[0,1]²` has the Jacobian
/// determinant `2 + 4s + t` (the `st` terms cancel), so its area is `∫J = 4.5`.
fn general_quad() -> QuadMesh {
    let v = vec![
        Point2::new(0.0, 0.0),
        Point2::new(2.0, 0.0),
        Point2::new(3.0, 3.0),
        Point2::new(0.0, 1.0),
    ];
    QuadMesh::new(v, vec![[0, 1, 2, 3]]).unwrap()
}

/// The 2-point Gauss–Legendre nodes on `[0, 1]` are the roots of the shifted Legendre
/// polynomial `6x² − 6x + 1` (sum 1, product 1/6), in increasing order, and integrate cubics
/// exactly.
#[test]
fn gauss_nodes_are_the_roots_of_the_shifted_legendre_polynomial() {
    let [g0, g1] = GAUSS2_01;
    assert!(0.0 < g0 && g0 < g1 && g1 < 1.0);
    assert_relative_eq!(g0 + g1, 1.0, epsilon = 1e-15);
    assert_relative_eq!(g0 * g1, 1.0 / 6.0, epsilon = 1e-15);
    for g in GAUSS2_01 {
        assert!((6.0 * g * g - 6.0 * g + 1.0).abs() < 1e-15, "{g}");
    }
    // ∫₀¹ x³ dx = 1/4.
    assert_relative_eq!(0.5 * (g0.powi(3) + g1.powi(3)), 0.25, epsilon = 1e-15);
}

/// `jacobian_at` is the determinant of the bilinear map at any reference point, not only the
/// corners: `2 + 4s + t` for the general quad; `vertex_jacobians` are its corner values and
/// `gauss_jacobians` its values at the Gauss points in the documented order.
#[test]
fn jacobians_of_a_general_quad_are_its_analytic_determinant() {
    let m = general_quad();
    let p = m.cell_points(0);
    let exact = |s: f64, t: f64| 2.0 + 4.0 * s + t;
    for (s, t) in [
        (0.0, 0.0),
        (1.0, 0.0),
        (0.3, 0.8),
        (0.9, 0.1),
        (0.25, 0.5),
        (1.0, 1.0),
    ] {
        assert_relative_eq!(jacobian_at(&p, s, t), exact(s, t), epsilon = 1e-14);
    }
    assert_eq!(m.vertex_jacobians(0), [2.0, 6.0, 7.0, 3.0]);
    let [g0, g1] = GAUSS2_01;
    let expected = [exact(g0, g0), exact(g1, g0), exact(g0, g1), exact(g1, g1)];
    for (j, e) in m.gauss_jacobians(0).iter().zip(expected) {
        assert_relative_eq!(*j, e, epsilon = 1e-14);
    }
    // The Gauss rule integrates the (affine) determinant exactly: the area.
    let mean = m.gauss_jacobians(0).iter().sum::<f64>() / 4.0;
    assert_relative_eq!(mean, m.cell_area(0), epsilon = 1e-14);
    assert_relative_eq!(quad_area(&p), 4.5, epsilon = 1e-15);
}

/// The centroid weights the cells' triangles by their areas: for the general quad, triangles
/// of areas 3 and 1.5 with centroids (5/3, 1) and (1, 4/3) give (13/9, 10/9).
#[test]
fn centroid_of_a_general_quad_is_area_weighted() {
    let g = general_quad().centroid();
    assert_relative_eq!(g.x, 13.0 / 9.0, epsilon = 1e-14);
    assert_relative_eq!(g.y, 10.0 / 9.0, epsilon = 1e-14);
}

/// Quality of the general quad from its corner determinants 2, 6, 7, 3 and edge lengths 2, √10,
/// √13, 1: the smallest determinant 2, the smallest scaled Jacobian `7/(√13·√10)` (at corner 2,
/// between the edges of lengths √10 and √13) and the aspect ratio √13.
#[test]
fn quality_of_a_general_quad_is_analytic() {
    let q = general_quad().quality();
    assert_relative_eq!(q.min_jacobian, 2.0, epsilon = 1e-14);
    assert_eq!(q.worst_cell, 0);
    assert_relative_eq!(q.min_scaled_jacobian, 7.0 / 130f64.sqrt(), epsilon = 1e-14);
    assert_relative_eq!(q.max_aspect_ratio, 13f64.sqrt(), epsilon = 1e-14);
}

/// `worst_cell` is the lowest cell attaining the smallest determinant: cell 0 of a uniform
/// grid (all cells tie), and cell 2 (determinant 0.5 at its top corners) once the top vertex
/// shared by cells 1 and 2 moves right by half a cell. The aspect ratio is then the largest
/// over the cells, √1.25/0.5 in cell 2 (1.5 in cell 1), and the smallest scaled Jacobian
/// 1/√1.25 (corner 1 of cell 1, corner 3 of cell 2).
#[test]
fn quality_names_the_lowest_worst_cell() {
    let m = rectangle([0.0, 0.0], [3.0, 1.0], 3, 1).unwrap();
    let q = m.quality();
    assert_eq!(q.worst_cell, 0);
    assert_relative_eq!(q.min_jacobian, 1.0, epsilon = 1e-14);
    let mut v = m.vertices().to_vec();
    v[6].x += 0.5;
    let moved = QuadMesh::new(v, m.cells().to_vec()).unwrap();
    let q = moved.quality();
    assert_eq!(q.worst_cell, 2);
    assert_relative_eq!(q.min_jacobian, 0.5, epsilon = 1e-14);
    assert_relative_eq!(q.max_aspect_ratio, 1.25f64.sqrt() / 0.5, epsilon = 1e-14);
    assert_relative_eq!(q.min_scaled_jacobian, 1.0 / 1.25f64.sqrt(), epsilon = 1e-14);
}

/// Of several unused points within the tolerance the nearest is matched, wherever it comes in
/// the points: here a decoy just left of each vertex (first in x order) and one farther right.
#[test]
fn match_vertices_takes_the_nearest_point() {
    let m = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let n = m.num_vertices();
    let mut points = Vec::new();
    for p in m.vertices() {
        points.push(p + Vector2::new(-2e-3, 0.0));
        points.push(p + Vector2::new(1e-3, 0.0));
        points.push(p + Vector2::new(3e-3, 0.0));
    }
    let map = m.match_vertices(&points, 0.01).unwrap();
    assert_eq!(map, (0..n).map(|i| 3 * i + 1).collect::<Vec<_>>());
}

/// The circle projects radially onto itself (its centre to the point at angle 0) and its normal
/// is the radial unit vector, unknown at the centre; straight edges project to themselves and
/// know no normal.
#[test]
fn shapes_project_and_give_normals() {
    let c = Circle {
        center: Point2::new(1.0, 2.0),
        radius: 3.0,
    };
    assert_eq!(c.project(c.center), Point2::new(4.0, 2.0));
    let q = c.project(Point2::new(1.0 + 0.8, 2.0 - 0.6));
    assert_relative_eq!(q.x, 1.0 + 2.4, epsilon = 1e-15);
    assert_relative_eq!(q.y, 2.0 - 1.8, epsilon = 1e-15);
    let n = c.normal(Point2::new(1.0 - 6.0, 2.0 + 8.0)).unwrap();
    assert_relative_eq!(n.x, -0.6, epsilon = 1e-15);
    assert_relative_eq!(n.y, 0.8, epsilon = 1e-15);
    assert_eq!(c.normal(c.center), None);
    let u = Circle::unit();
    assert_eq!((u.center, u.radius), (Point2::origin(), 1.0));
    let p = Point2::new(0.25, -7.0);
    assert_eq!(Polygonal.project(p), p);
    assert_eq!(Polygonal.normal(p), None);
}
