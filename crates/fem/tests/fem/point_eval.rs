//! Point evaluation of nodal fields: locating the cell, inverting the bilinear map, interpolating.

use motile_fem::{
    FemError, PointLocator, Q1Quad, ReferenceElement, evaluate_at, evaluate_gradient_at,
    evaluate_vector_at,
};
use motile_mesh::{Point2, QuadMesh, Vector2, disk, rectangle};

use crate::common::nodal;

/// Fixed pseudo-random numbers in `[0, 1)` (a 64-bit LCG, seeded).
fn uniform(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

/// `n` seeded points in the disk of radius `r` about the origin.
fn points_in_disk(seed: u64, n: usize, r: f64) -> Vec<Point2<f64>> {
    let u = uniform(seed, 2 * n);
    (0..n)
        .map(|i| {
            let (rho, t) = (r * u[2 * i].sqrt(), std::f64::consts::TAU * u[2 * i + 1]);
            Point2::new(rho * t.cos(), rho * t.sin())
        })
        .collect()
}

/// The image `x(ξ)` of a reference point in a cell.
fn map(mesh: &QuadMesh, cell: usize, xi: Point2<f64>) -> Point2<f64> {
    let (c, v) = (mesh.cell_points(cell), Q1Quad.values(&xi));
    Point2::from((0..4).map(|k| c[k].coords * v[k]).sum::<Vector2<f64>>())
}

/// Evaluates with both the one-off function and the locator, which must agree bit for bit.
fn eval(mesh: &QuadMesh, locator: &PointLocator, u: &[f64], p: Point2<f64>) -> f64 {
    let a = evaluate_at(mesh, u, p).unwrap();
    let b = locator.value(mesh, u, p).unwrap();
    assert_eq!(a.to_bits(), b.to_bits(), "at {p}");
    a
}

/// On any mesh: the Q1 field itself (random nodal values) at vertices, on edges and at mapped
/// reference points of every cell, and the linear function `1 + 2x − 3y` at random points.
fn reproduces_q1_fields(mesh: &QuadMesh, points: &[Point2<f64>]) -> usize {
    let locator = PointLocator::new(mesh);
    let u = uniform(7, mesh.num_vertices());
    let mut checked = 0;
    for (i, &p) in mesh.vertices().iter().enumerate() {
        assert!(
            (eval(mesh, &locator, &u, p) - u[i]).abs() < 1e-13,
            "vertex {i}"
        );
        checked += 1;
    }
    // On an edge the Q1 field is linear in the edge parameter.
    for &[a, b] in mesh.edges() {
        for t in [0.5, 0.3, 1e-9] {
            let p = mesh.vertices()[a] + t * (mesh.vertices()[b] - mesh.vertices()[a]);
            let exact = (1.0 - t) * u[a] + t * u[b];
            assert!(
                (eval(mesh, &locator, &u, p) - exact).abs() < 1e-12,
                "edge {a}-{b}"
            );
            checked += 1;
        }
    }
    let xis = [(0.5, 0.5), (0.1, 0.8), (0.93, 0.02), (0.37, 0.61)].map(|(s, t)| Point2::new(s, t));
    for cell in 0..mesh.num_cells() {
        for &xi in &xis {
            let p = map(mesh, cell, xi);
            let v = Q1Quad.values(&xi);
            let n = mesh.cells()[cell];
            let exact: f64 = (0..4).map(|k| u[n[k]] * v[k]).sum();
            assert!(
                (eval(mesh, &locator, &u, p) - exact).abs() < 1e-12,
                "cell {cell}"
            );
            let (found, found_xi) = locator.locate(mesh, p).unwrap();
            assert_eq!(found, cell);
            assert!((found_xi - xi).norm() < 1e-12, "{found_xi} vs {xi}");
            checked += 1;
        }
    }
    // Linear functions are reproduced on any quadrilateral, with their gradient.
    let lin = nodal(mesh, |p| 1.0 + 2.0 * p.x - 3.0 * p.y);
    for &p in points {
        let v = eval(mesh, &locator, &lin, p);
        assert!(
            (v - (1.0 + 2.0 * p.x - 3.0 * p.y)).abs() < 1e-13,
            "{p}: {v}"
        );
        let g = evaluate_gradient_at(mesh, &lin, p).unwrap();
        assert!((g - Vector2::new(2.0, -3.0)).norm() < 1e-12, "{g}");
        assert_eq!(g, locator.gradient(mesh, &lin, p).unwrap());
        checked += 1;
    }
    checked
}

#[test]
fn the_disk_reproduces_q1_fields_at_random_points_vertices_and_edges() {
    let mesh = disk(Point2::origin(), 1.0, 3).unwrap();
    let checked = reproduces_q1_fields(&mesh, &points_in_disk(11, 200, 0.95));
    assert!(checked > 1000, "{checked}");
}

#[test]
fn the_rectangle_reproduces_bilinear_functions() {
    let mesh = rectangle([-1.0, 0.0], [2.0, 1.0], 12, 5).unwrap();
    let locator = PointLocator::new(&mesh);
    let f = |p: Point2<f64>| 2.0 - p.x + 0.5 * p.y + 3.0 * p.x * p.y;
    let u = nodal(&mesh, f);
    let uv: Vec<f64> = mesh
        .vertices()
        .iter()
        .flat_map(|&p| [f(p), p.x * p.y])
        .collect();
    let r = uniform(3, 400);
    let mut points: Vec<Point2<f64>> = (0..200)
        .map(|i| Point2::new(-1.0 + 3.0 * r[2 * i], r[2 * i + 1]))
        .collect();
    // Vertices, edges (of cells and of the boundary) and the corners.
    points.extend(
        [
            (-1.0, 0.0),
            (2.0, 1.0),
            (0.0, 0.4),
            (0.25, 0.6),
            (1.1, 0.0),
            (2.0, 0.77),
        ]
        .map(|(x, y)| Point2::new(x, y)),
    );
    reproduces_q1_fields(&mesh, &points);
    for p in points {
        let v = eval(&mesh, &locator, &u, p);
        assert!((v - f(p)).abs() < 1e-13, "{p}: {v} vs {}", f(p));
        let g = evaluate_gradient_at(&mesh, &u, p).unwrap();
        assert!((g - Vector2::new(-1.0 + 3.0 * p.y, 0.5 + 3.0 * p.x)).norm() < 1e-12);
        let w = evaluate_vector_at(&mesh, &uv, p).unwrap();
        assert!((w - Vector2::new(f(p), p.x * p.y)).norm() < 1e-13, "{w}");
        assert_eq!(w, locator.vector_value(&mesh, &uv, p).unwrap());
    }
}

/// Max error at fixed points of the nodal interpolant of a smooth function on each mesh, and
/// the least-squares slope of `log error` against `log h_max`.
fn pointwise_errors(meshes: &[QuadMesh], points: &[Point2<f64>]) -> (Vec<f64>, f64) {
    let f = |p: Point2<f64>| (2.0 * p.x).sin() * (1.5 * p.y).exp() + p.x * p.x * p.y;
    let errors: Vec<f64> = meshes
        .iter()
        .map(|mesh| {
            let locator = PointLocator::new(mesh);
            let u = nodal(mesh, f);
            points
                .iter()
                .map(|&p| (locator.value(mesh, &u, p).unwrap() - f(p)).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let (lh, le): (Vec<f64>, Vec<f64>) = meshes
        .iter()
        .zip(&errors)
        .map(|(m, e)| (m.h_max().ln(), e.ln()))
        .unzip();
    let n = lh.len() as f64;
    let (mh, me) = (lh.iter().sum::<f64>() / n, le.iter().sum::<f64>() / n);
    let slope = lh
        .iter()
        .zip(&le)
        .map(|(h, e)| (h - mh) * (e - me))
        .sum::<f64>()
        / lh.iter().map(|h| (h - mh).powi(2)).sum::<f64>();
    (errors, slope)
}

fn rates(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn a_smooth_function_converges_at_second_order() {
    // The rectangle [−1, 1]², n = 4·2^k: points at (i + 1/3, j + 1/3)·h₀ sit at reference
    // coordinates 1/3 or 2/3 of their cell at every level, so ξ(1 − ξ) = 2/9 does not change and
    // the error is (2/9)·h²·(f_xx + f_yy)/2 + O(h³): the pairwise rates are close to 2.
    let rects: Vec<QuadMesh> = [4, 8, 16, 32, 64]
        .iter()
        .map(|&n| rectangle([-1.0, -1.0], [1.0, 1.0], n, n).unwrap())
        .collect();
    let h0 = 0.5;
    let grid: Vec<Point2<f64>> = (0..4)
        .flat_map(|i| {
            (0..4).map(move |j| {
                Point2::new(
                    -1.0 + (i as f64 + 1.0 / 3.0) * h0,
                    -1.0 + (j as f64 + 1.0 / 3.0) * h0,
                )
            })
        })
        .collect();
    let (errors, slope) = pointwise_errors(&rects, &grid);
    let r = rates(&errors);
    println!("rectangle: max errors {errors:?}, rates {r:?}, slope {slope}");
    for &rate in &r {
        assert!((rate - 2.0).abs() < 0.1, "rectangle rates {r:?}");
    }
    // The disk, refinements 2 to 6, 2000 seeded points of the disk of radius 0.7: the points
    // sit anywhere in their cells, so pairwise rates scatter about 2; the fitted slope is 2.
    let points = points_in_disk(5, 2000, 0.7);
    let disks: Vec<QuadMesh> = (2..=6)
        .map(|r| disk(Point2::origin(), 1.0, r).unwrap())
        .collect();
    let (errors, slope) = pointwise_errors(&disks, &points);
    let r = rates(&errors);
    println!("disk: max errors {errors:?}, rates {r:?}, slope {slope}");
    assert!((slope - 2.0).abs() < 0.1, "disk slope {slope}, rates {r:?}");
    assert!(r.iter().all(|&rate| rate > 1.7), "disk rates {r:?}");
}

#[test]
fn a_point_outside_or_not_finite_is_an_error() {
    let mesh = disk(Point2::origin(), 1.0, 2).unwrap();
    let locator = PointLocator::new(&mesh);
    let u = vec![1.0; mesh.num_vertices()];
    let uv = vec![1.0; 2 * mesh.num_vertices()];
    // Inside the circle but outside the polygon: just outside the midpoint of a boundary edge.
    let be = mesh.boundary_edges()[3];
    let [a, b] = be.vertices.map(|v| mesh.vertices()[v]);
    let mid = Point2::from((a.coords + b.coords) / 2.0);
    assert!(mid.coords.norm() < 1.0);
    assert_eq!(evaluate_at(&mesh, &u, mid).unwrap(), 1.0);
    let out = mid + 1e-6 * mesh.boundary_edge_normal(3);
    assert!(out.coords.norm() < 1.0);
    for p in [
        Point2::new(1.5, 0.0),
        Point2::new(-3.0, 7.0),
        out,
        Point2::new(1e300, -1e300),
    ] {
        let expect = |r: Result<(), FemError>| {
            assert!(
                matches!(r, Err(FemError::PointOutsideMesh { x }) if x == [p.x, p.y]),
                "{p}: {r:?}"
            );
        };
        expect(evaluate_at(&mesh, &u, p).map(drop));
        expect(evaluate_vector_at(&mesh, &uv, p).map(drop));
        expect(evaluate_gradient_at(&mesh, &u, p).map(drop));
        expect(locator.value(&mesh, &u, p).map(drop));
        expect(locator.locate(&mesh, p).map(drop));
    }
    let msg = evaluate_at(&mesh, &u, Point2::new(1.5, 0.25))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("(1.5, 0.25)") && msg.contains("outside"),
        "{msg}"
    );
    for p in [
        Point2::new(f64::NAN, 0.0),
        Point2::new(0.0, f64::NAN),
        Point2::new(f64::INFINITY, 0.0),
    ] {
        let r = evaluate_at(&mesh, &u, p);
        assert!(matches!(r, Err(FemError::NonFinitePoint { .. })), "{r:?}");
        let r = locator.vector_value(&mesh, &uv, p);
        assert!(matches!(r, Err(FemError::NonFinitePoint { .. })), "{r:?}");
    }
    // Wrong lengths and another mesh.
    assert!(matches!(
        evaluate_at(&mesh, &uv, Point2::origin()),
        Err(FemError::LengthMismatch {
            what: "nodal field",
            ..
        })
    ));
    assert!(matches!(
        evaluate_vector_at(&mesh, &u, Point2::origin()),
        Err(FemError::LengthMismatch {
            what: "nodal vector field",
            ..
        })
    ));
    let other = disk(Point2::origin(), 1.0, 1).unwrap();
    assert!(matches!(
        locator.locate(&other, Point2::origin()),
        Err(FemError::MeshMismatch { .. })
    ));
}
