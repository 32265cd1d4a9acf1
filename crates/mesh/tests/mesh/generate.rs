use approx::assert_relative_eq;
use motile_mesh::{Circle, MeshError, Point2, Polygonal, disk, rectangle};

/// Thesis Table 3.4: mesh diameter h and boundary-normal error for refinements 0..5.
const TABLE_3_4: [(&str, &str); 6] = [
    ("1.08239", "0.517638"),
    ("0.709704", "0.234199"),
    ("0.404102", "0.114279"),
    ("0.211681", "0.056795"),
    ("0.109097", "0.028355"),
    ("0.055126", "0.014172"),
];

/// Whether `x` rounds to `printed` at the number of decimals printed.
fn rounds_to(x: f64, printed: &str) -> bool {
    let decimals = printed.split('.').nth(1).map_or(0, str::len) as i32;
    let p: f64 = printed.parse().unwrap();
    (x - p).abs() <= 0.5 * 10f64.powi(-decimals)
}

#[test]
fn disk_reproduces_table_3_4() {
    for (r, &(h, n)) in TABLE_3_4.iter().enumerate() {
        let mesh = disk(Point2::origin(), 1.0, r as u32).unwrap();
        assert_eq!(mesh.num_cells(), 5 * 4usize.pow(r as u32));
        assert_eq!(mesh.num_boundary_edges(), 4 * 2usize.pow(r as u32));
        assert!(
            rounds_to(mesh.h_max(), h),
            "h at r = {r}: {} vs {h}",
            mesh.h_max()
        );
        let err = mesh.boundary_normal_rms_error(&Circle::unit()).unwrap();
        assert!(rounds_to(err, n), "normal error at r = {r}: {err} vs {n}");
    }
}

#[test]
fn thesis_mesh_counts() {
    let mesh = disk(Point2::origin(), 1.0, 5).unwrap();
    assert_eq!(mesh.num_cells(), 5120);
    assert_eq!(mesh.num_vertices(), 5185);
    assert_eq!(mesh.num_boundary_edges(), 128);
}

#[test]
fn rectangle_area_kept_by_refinement() {
    let mut mesh = rectangle([-1.0, 0.5], [2.0, 1.75], 3, 2).unwrap();
    for _ in 0..4 {
        mesh = mesh.refined(&Polygonal).unwrap();
        assert_relative_eq!(mesh.area(), 3.0 * 1.25, epsilon = 1e-13);
    }
}

/// Radii and centres the geometry cannot represent are parameter errors naming the parameter.
#[test]
fn bad_disk_parameters() {
    for (c, r) in [
        (Point2::origin(), 0.0),
        (Point2::origin(), -1.0),
        (Point2::origin(), f64::NAN),
        (Point2::origin(), f64::INFINITY),
        (Point2::origin(), 1e155),  // R² overflows
        (Point2::origin(), 1e-170), // R² underflows to 0
        (Point2::new(f64::NAN, 0.0), 1.0),
    ] {
        match disk(c, r, 1) {
            Err(MeshError::InvalidParameter { name, .. }) => {
                assert!(name == "radius" || name == "center", "{name}")
            }
            other => panic!("{c:?}, {r}: {other:?}"),
        }
    }
    assert!(disk(Point2::origin(), 1e150, 1).is_ok());
}

/// A refinement whose cell count or size overflows `u128` is refused whatever the limit: the
/// size used to saturate to `u128::MAX`, which passed a limit of `u128::MAX`, and
/// `refined_times(&Polygonal, 100, u128::MAX)` ran out of memory instead of returning
/// `TooLarge`.
#[test]
fn an_overflowing_refinement_is_refused_whatever_the_limit() {
    let m = rectangle([0.0, 0.0], [1.0, 1.0], 3, 3).unwrap();
    // 9·4⁶¹ cells fit a u128 but their 400 bytes each do not; 9·4¹⁰⁰ cells do not; 4^u32::MAX
    // does not.
    for (times, cells) in [(61, Some(9 * 4u128.pow(61))), (100, None), (u32::MAX, None)] {
        for limit in [u128::MAX, u128::MAX - 1] {
            match m.refined_times(&Polygonal, times, limit) {
                Err(MeshError::TooLarge {
                    cells: c,
                    bytes_needed,
                    bytes_limit,
                }) => {
                    assert_eq!(c, cells.unwrap_or(u128::MAX), "{times}");
                    assert_eq!((bytes_needed, bytes_limit), (u128::MAX, limit), "{times}");
                }
                other => panic!("{times}, {limit}: {other:?}"),
            }
        }
        let e = motile_mesh::disk_with_limit(Point2::origin(), 1.0, times, u128::MAX);
        assert!(
            matches!(e, Err(MeshError::TooLarge { .. })),
            "{times}: {e:?}"
        );
    }
}

/// The size error prints counts of 10¹⁶ and more in scientific notation, and an overflowed
/// count (`u128::MAX`) as such, not as 39 digits.
#[test]
fn size_errors_print_short_counts() {
    let e = motile_mesh::disk_with_limit(Point2::origin(), 1.0, 40, 1 << 34).unwrap_err();
    assert_eq!(
        e.to_string(),
        "a mesh of 6.044629098073146e24 cells needs about 2.4178516392292583e27 bytes, more than \
         the limit of 17179869184 bytes"
    );
    let m = rectangle([0.0, 0.0], [1.0, 1.0], 3, 3).unwrap();
    let e = m.refined_times(&Polygonal, 100, 1 << 34).unwrap_err();
    assert_eq!(
        e.to_string(),
        "a mesh of more than 3.4e38 cells needs more than 3.4e38 bytes, more than the limit of \
         17179869184 bytes"
    );
}

/// A shape that does not describe the mesh's boundary makes refinement put boundary points
/// where children invert or collapse: an error naming the child, not a broken mesh.
#[test]
fn refining_with_a_shape_that_does_not_fit_is_an_error() {
    let bad = |r: Result<motile_mesh::QuadMesh, MeshError>| match r {
        Err(e @ MeshError::ShapeDoesNotFit { .. }) => {
            // The message says what is wrong, not only which cell.
            assert!(
                e.to_string()
                    .contains("the shape does not describe this mesh's boundary"),
                "{e}"
            );
            match e {
                MeshError::ShapeDoesNotFit { cell, jacobian, .. } => (cell, jacobian),
                _ => unreachable!(),
            }
        }
        other => panic!("expected ShapeDoesNotFit, got {other:?}"),
    };
    // The unit square's boundary midpoints projected onto the unit circle about the origin:
    // (0.5, 0) goes to (1, 0), a corner of the square, and the children there collapse.
    let square = rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
    let (cell, j) = bad(square.refined(&Circle::unit()));
    assert!(
        cell < 4 && (j.is_nan() || j <= 1e-12),
        "cell {cell}, det {j}"
    );
    // The disk moved off its circle, refined with the circle it left.
    let mut moved = disk(Point2::origin(), 1.0, 2).unwrap();
    let shift = vec![motile_mesh::Vector2::new(0.5, 0.0); moved.num_vertices()];
    moved.advance(&shift, 1.0).unwrap();
    bad(moved.refined(&Circle::unit()));
    assert!(
        moved
            .refined(&Circle {
                center: Point2::new(0.5, 0.0),
                radius: 1.0
            })
            .is_ok()
    );
    // A circle with a NaN radius gives NaN points.
    let nan = Circle {
        center: Point2::origin(),
        radius: f64::NAN,
    };
    bad(disk(Point2::origin(), 1.0, 1).unwrap().refined(&nan));
    // With straight edges every valid mesh refines.
    assert!(moved.refined(&Polygonal).is_ok());
}

#[test]
fn refining_with_a_shape_that_folds_the_boundary_over_is_an_error() {
    use motile_mesh::{BoundaryShape, QuadMesh, Vector2};
    /// Pushes new points on the right arm's inner side (x = 1.25, 2 < y < 3) left by 0.5,
    /// into the left arm (0 ≤ x ≤ 1); every other point stays on its chord.
    struct Bulge;
    impl BoundaryShape for Bulge {
        fn project(&self, p: Point2<f64>) -> Point2<f64> {
            if (p.x - 1.25).abs() < 1e-12 && p.y > 2.0 && p.y < 3.0 {
                Point2::new(p.x - 0.5, p.y)
            } else {
                p
            }
        }
        fn normal(&self, _p: Point2<f64>) -> Option<Vector2<f64>> {
            None
        }
    }
    let (v, c) = crate::construct::u_shape(0.75);
    let mesh = QuadMesh::new(v, c).unwrap();
    // Every child cell is still convex: only the overlap check refuses the result.
    let err = mesh.refined(&Bulge).unwrap_err();
    assert!(
        matches!(err, MeshError::BoundaryIntersection { .. }),
        "{err}"
    );
    mesh.refined(&Polygonal).unwrap().check_overlap().unwrap();
}

/// Refined meshes number their vertices in order of first use by the cells, so the vertices of
/// a cell are close in memory; the geometry is that of the level-by-level numbering of single
/// refinements, permuted.
#[test]
fn refined_disk_numbers_vertices_for_locality() {
    let circle = motile_mesh::Circle::unit();
    let mut level = motile_mesh::disk_coarse(Point2::origin(), 1.0).unwrap();
    for _ in 0..6 {
        level = level.refined(&circle).unwrap();
    }
    let local = disk(Point2::origin(), 1.0, 6).unwrap();
    assert_eq!(local.num_vertices(), level.num_vertices());
    // Same cells, same points, vertex indices permuted.
    for (a, b) in local.cells().iter().zip(level.cells()) {
        for (&i, &j) in a.iter().zip(b) {
            assert_eq!(local.vertices()[i], level.vertices()[j]);
        }
    }
    assert_eq!(local.cells()[0], [0, 1, 2, 3]);
    let mut next = 0;
    for cell in local.cells() {
        for &v in cell {
            assert!(v <= next, "vertex {v} used before vertex {next}");
            next = next.max(v + 1);
        }
    }
    // Mean spread of the vertex numbers within a cell: far smaller than with the level numbering.
    let spread = |m: &motile_mesh::QuadMesh| {
        let total: usize = m
            .cells()
            .iter()
            .map(|c| c.iter().max().unwrap_or(&0) - c.iter().min().unwrap_or(&0))
            .sum();
        total as f64 / m.num_cells() as f64
    };
    let (s_local, s_level) = (spread(&local), spread(&level));
    assert!(s_local * 20.0 < s_level, "{s_local} vs {s_level}");
    // Topology follows: boundary loop on the circle, vertex-cell adjacency consistent.
    for be in local.boundary_edges() {
        for v in be.vertices {
            assert!((local.vertices()[v].coords.norm() - 1.0).abs() < 1e-14);
            assert!(local.is_boundary_vertex(v));
        }
    }
    for v in 0..local.num_vertices() {
        for &c in local.vertex_cells(v) {
            assert!(local.cells()[c].contains(&v));
        }
    }
    assert!((local.area() - level.area()).abs() < 1e-14);
}

/// `estimate_bytes` (the figure the CLI prints) is the bound the generators refuse by: the
/// r = 2 disk (80 cells) fits a limit of exactly its estimate and not one byte less.
#[test]
fn the_size_estimate_is_the_refusal_bound() {
    let need = motile_mesh::estimate_bytes(80);
    assert!(need > 0);
    assert!(motile_mesh::disk_with_limit(Point2::origin(), 1.0, 2, need).is_ok());
    match motile_mesh::disk_with_limit(Point2::origin(), 1.0, 2, need - 1) {
        Err(MeshError::TooLarge {
            cells,
            bytes_needed,
            ..
        }) => assert_eq!((cells, bytes_needed), (80, need)),
        other => panic!("{other:?}"),
    }
}

/// Refinement keeps reference coordinates: a mesh that has not moved refines to one whose
/// reference is its (projected) coordinates; a moved mesh keeps its parent's reference for the
/// old vertices, not the moved positions.
#[test]
fn refinement_keeps_the_reference_coordinates() {
    let m = disk(Point2::origin(), 1.0, 1).unwrap();
    let fine = m.refined(&Circle::unit()).unwrap();
    assert_eq!(fine.reference_vertices(), fine.vertices());
    let mut moved = m.clone();
    let w = vec![motile_mesh::Vector2::new(1e-3, 0.0); moved.num_vertices()];
    moved.advance(&w, 1.0).unwrap();
    let fine = moved.refined(&Polygonal).unwrap();
    assert_ne!(fine.reference_vertices(), fine.vertices());
    // Refinement renumbers the vertices; the parent's reference points are all still there.
    for p in m.vertices() {
        assert!(fine.reference_vertices().contains(p), "{p}");
    }
}

/// Rectangles the generator cannot build are parameter errors naming the parameter: no cells in
/// one direction, a non-finite corner coordinate (any of the four), an upper corner not above
/// the lower one in x or in y; and one too large for the memory limit is `TooLarge` (2²⁰ × 2²⁰
/// cells, refused before anything is allocated).
#[test]
fn bad_rectangle_parameters() {
    let name = |r: Result<motile_mesh::QuadMesh, MeshError>| match r {
        Err(MeshError::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    for (nx, ny) in [(0, 1), (1, 0), (0, 0)] {
        assert_eq!(name(rectangle([0.0, 0.0], [1.0, 1.0], nx, ny)), "nx, ny");
    }
    for k in 0..4 {
        for bad in [f64::NAN, f64::INFINITY] {
            let mut c = [0.0, 0.0, 1.0, 1.0];
            c[k] = bad;
            assert_eq!(name(rectangle([c[0], c[1]], [c[2], c[3]], 1, 1)), "corners");
        }
    }
    for (lower, upper) in [
        ([0.0, 0.0], [1.0, 0.0]),
        ([0.0, 0.0], [1.0, -1.0]),
        ([0.0, 0.0], [0.0, 1.0]),
        ([0.0, 0.0], [-1.0, 1.0]),
    ] {
        assert_eq!(name(rectangle(lower, upper, 1, 1)), "corners", "{upper:?}");
    }
    let n = 1 << 20;
    match rectangle([0.0, 0.0], [1.0, 1.0], n, n) {
        Err(MeshError::TooLarge { cells, .. }) => assert_eq!(cells, (n * n) as u128),
        other => panic!("{other:?}"),
    }
}

/// The rectangle's vertices are numbered row by row from the lower left, with spacing
/// `(upper − lower)/n`, and its last row and column are the upper corner exactly where
/// `lower + n·h` rounds below it (0.1 + 3 · 0.3 < 1 and 0.2 + 7 · 0.1 < 0.9); cell `(i, j)` is
/// `j·nx + i`, counter-clockwise from its lower left vertex.
#[test]
fn rectangle_numbering_and_exact_corners() {
    let (lower, upper) = ([0.1, 0.2], [1.0, 0.9]);
    let m = rectangle(lower, upper, 3, 7).unwrap();
    let (hx, hy) = ((upper[0] - lower[0]) / 3.0, (upper[1] - lower[1]) / 7.0);
    assert!(lower[0] + 3.0 * hx < upper[0] && lower[1] + 7.0 * hy < upper[1]);
    assert_eq!(m.num_vertices(), 4 * 8);
    for j in 0..=7 {
        for i in 0..=3 {
            let p = m.vertices()[j * 4 + i];
            let x = if i == 3 {
                upper[0]
            } else {
                lower[0] + i as f64 * hx
            };
            let y = if j == 7 {
                upper[1]
            } else {
                lower[1] + j as f64 * hy
            };
            assert_eq!((p.x, p.y), (x, y), "vertex ({i}, {j})");
        }
    }
    for j in 0..7 {
        for i in 0..3 {
            let v = j * 4 + i;
            assert_eq!(m.cells()[j * 3 + i], [v, v + 1, v + 5, v + 4]);
        }
    }
}
