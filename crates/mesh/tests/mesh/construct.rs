//! Validation in `QuadMesh::new`: every error variant from a crafted input.

use motile_mesh::{MeshError, Point2, QuadMesh};

fn grid(nx: usize, ny: usize) -> (Vec<Point2<f64>>, Vec<[usize; 4]>) {
    let m = motile_mesh::rectangle([0.0, 0.0], [nx as f64, ny as f64], nx, ny).unwrap();
    (m.vertices().to_vec(), m.cells().to_vec())
}

#[test]
fn empty_mesh() {
    assert!(matches!(
        QuadMesh::new(vec![], vec![]),
        Err(MeshError::Empty)
    ));
}

#[test]
fn vertex_out_of_range() {
    let (v, mut c) = grid(2, 1);
    c[1][2] = 99;
    assert!(matches!(
        QuadMesh::new(v, c),
        Err(MeshError::VertexOutOfRange {
            cell: 1,
            vertex: 99,
            ..
        })
    ));
}

#[test]
fn repeated_vertex() {
    let (v, mut c) = grid(2, 1);
    c[0][3] = c[0][0];
    assert!(matches!(
        QuadMesh::new(v, c),
        Err(MeshError::RepeatedVertex { cell: 0, .. })
    ));
}

#[test]
fn non_finite_vertex() {
    let (mut v, c) = grid(2, 1);
    v[3].x = f64::NAN;
    assert!(matches!(
        QuadMesh::new(v, c),
        Err(MeshError::NonFiniteVertex { vertex: 3 })
    ));
}

#[test]
fn clockwise_cell_refused_or_reoriented() {
    let (v, mut c) = grid(2, 2);
    c[2].swap(1, 3);
    assert!(matches!(
        QuadMesh::new(v.clone(), c.clone()),
        Err(MeshError::Clockwise { cell: 2 })
    ));
    let (mesh, reversed) = QuadMesh::new_reorienting(v, c).unwrap();
    assert_eq!(reversed, vec![2]);
    assert!(mesh.quality().min_jacobian > 0.0);
}

#[test]
fn degenerate_and_bow_tie_cells() {
    // Collapse vertex 4 (centre of a 2x2 grid) onto vertex 0: cell 0 degenerates.
    let (mut v, c) = grid(2, 2);
    v[4] = v[0];
    let err = QuadMesh::new(v, c).unwrap_err();
    assert!(
        matches!(err, MeshError::DegenerateCell { cell: 0, .. }),
        "{err}"
    );
    // A bow tie (self-intersecting quad) has corners of both signs.
    let v = vec![
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(0.0, 1.0),
        Point2::new(1.0, 1.0),
    ];
    assert!(matches!(
        QuadMesh::new(v, vec![[0, 1, 2, 3]]),
        Err(MeshError::DegenerateCell { cell: 0, .. })
    ));
}

#[test]
fn duplicate_cell() {
    let (v, mut c) = grid(2, 1);
    c.push([c[0][1], c[0][2], c[0][3], c[0][0]]);
    assert!(matches!(
        QuadMesh::new(v, c),
        Err(MeshError::DuplicateCell {
            first: 0,
            second: 2
        })
    ));
}

#[test]
fn non_manifold_edge() {
    // Three cells on one edge: a third quad hanging off the shared edge of a 2x1 grid.
    let (mut v, mut c) = grid(2, 1);
    // Shared edge is (1, 4). Add a quad folded over cell 1 that also uses edge 4 -> 1.
    v.push(Point2::new(1.5, 0.5));
    v.push(Point2::new(1.6, 0.2));
    let n = v.len();
    c.push([4, 1, n - 1, n - 2]);
    let err = QuadMesh::new(v, c).unwrap_err();
    assert!(matches!(err, MeshError::NonManifoldEdge { .. }), "{err}");
}

#[test]
fn unused_vertex() {
    let (mut v, c) = grid(1, 1);
    v.push(Point2::new(5.0, 5.0));
    assert!(matches!(
        QuadMesh::new(v, c),
        Err(MeshError::UnusedVertex { vertex: 4 })
    ));
}

#[test]
fn disconnected() {
    let (mut v, mut c) = grid(1, 1);
    let n = v.len();
    for p in [(3.0, 0.0), (4.0, 0.0), (4.0, 1.0), (3.0, 1.0)] {
        v.push(Point2::new(p.0, p.1));
    }
    c.push([n, n + 1, n + 2, n + 3]);
    assert!(matches!(
        QuadMesh::new(v, c),
        Err(MeshError::Disconnected {
            components: 2,
            cell: 1
        })
    ));
}

#[test]
fn touching_at_a_vertex_is_non_manifold() {
    // Two squares sharing only vertex 2.
    let v = vec![
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(1.0, 1.0),
        Point2::new(0.0, 1.0),
        Point2::new(2.0, 1.0),
        Point2::new(2.0, 2.0),
        Point2::new(1.0, 2.0),
    ];
    let err = QuadMesh::new(v, vec![[0, 1, 2, 3], [2, 4, 5, 6]]).unwrap_err();
    assert!(
        matches!(
            err,
            MeshError::NonManifoldVertex {
                vertex: 2,
                count: 4
            }
        ),
        "{err}"
    );
}

#[test]
fn topology_of_a_grid() {
    let m = motile_mesh::rectangle([0.0, 0.0], [3.0, 2.0], 3, 2).unwrap();
    assert_eq!(m.num_edges(), 3 * 3 + 4 * 2);
    assert_eq!(m.num_boundary_edges(), 10);
    assert_eq!(m.vertex_cells(5), &[0, 1, 3, 4]);
    // Boundary edges form one counter-clockwise loop.
    let b = m.boundary_edges();
    for i in 0..b.len() {
        assert_eq!(b[i].vertices[1], b[(i + 1) % b.len()].vertices[0]);
    }
    assert!(m.is_boundary_vertex(0) && !m.is_boundary_vertex(5));
}

/// A strip of `n` cells round the origin between radii 1 and 2, turning by `turn` radians in
/// all (4π: it winds twice round the origin).
fn wound_strip(n: usize, turn: f64) -> (Vec<Point2<f64>>, Vec<[usize; 4]>) {
    let at = |r: f64, k: usize| {
        let t = turn * k as f64 / n as f64;
        Point2::new(r * t.cos(), r * t.sin())
    };
    // Vertex 2k on radius 1, 2k + 1 on radius 2; the strip closes up after n cells.
    let v: Vec<_> = (0..n).flat_map(|k| [at(1.0, k), at(2.0, k)]).collect();
    let c = (0..n)
        .map(|k| {
            let j = (k + 1) % n;
            [2 * k, 2 * k + 1, 2 * j + 1, 2 * j]
        })
        .collect();
    (v, c)
}

#[test]
fn an_annulus_is_embedded_and_a_doubly_wound_strip_is_refused() {
    use std::f64::consts::PI;
    // Wound once, the strip is an annulus: two boundary loops, the inner one clockwise.
    let (v, c) = wound_strip(12, 2.0 * PI);
    let annulus = QuadMesh::new(v, c).unwrap();
    assert_eq!(annulus.num_boundary_edges(), 24);
    // The boundary edges are two loops of 12, each contiguous and in order.
    let b = annulus.boundary_edges();
    for (i, e) in b.iter().enumerate() {
        let next = if i % 12 == 11 { i - 11 } else { i + 1 };
        assert_eq!(e.vertices[1], b[next].vertices[0], "edge {i}");
    }
    annulus.check_overlap().unwrap();
    // Wound twice, with an odd number of cells the chords of the two turns cross; with an even
    // number the second turn's vertices lie on the first's. Every cell is convex and
    // counter-clockwise and the topology is an annulus's, so only the overlap check refuses
    // them.
    for n in [19, 20] {
        let (v, c) = wound_strip(n, 4.0 * PI);
        let err = QuadMesh::new(v, c).unwrap_err();
        assert!(
            matches!(err, MeshError::BoundaryIntersection { .. }),
            "{n}: {err}"
        );
        assert!(err.to_string().contains("boundary meets itself"), "{err}");
    }
}

/// A U of seven unit cells: a bottom row of three, and arms of two cells above its ends. The
/// right arm's upper nodes (y ≥ 2) are moved left by `shift`.
pub(crate) fn u_shape(shift: f64) -> (Vec<Point2<f64>>, Vec<[usize; 4]>) {
    let mut v = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut id = |x: usize, y: usize| {
        *index.entry((x, y)).or_insert_with(|| {
            let dx = if x >= 2 && y >= 2 { shift } else { 0.0 };
            v.push(Point2::new(x as f64 - dx, y as f64));
            v.len() - 1
        })
    };
    let mut c = Vec::new();
    for x in 0..3 {
        c.push([id(x, 0), id(x + 1, 0), id(x + 1, 1), id(x, 1)]);
    }
    for y in 1..3 {
        c.push([id(0, y), id(1, y), id(1, y + 1), id(0, y + 1)]);
        c.push([id(2, y), id(3, y), id(3, y + 1), id(2, y + 1)]);
    }
    (v, c)
}

#[test]
fn a_mesh_whose_arms_overlap_is_refused() {
    let (v, c) = u_shape(0.0);
    QuadMesh::new(v, c).unwrap().check_overlap().unwrap();
    // Moved left by 1.5, the right arm's top cell covers part of the left arm's; every cell is
    // still convex and counter-clockwise.
    let (v, c) = u_shape(1.5);
    let err = QuadMesh::new(v, c).unwrap_err();
    assert!(
        matches!(err, MeshError::BoundaryIntersection { .. }),
        "{err}"
    );
    // By 0.75 the arms are 0.25 apart: a valid mesh.
    let (v, c) = u_shape(0.75);
    QuadMesh::new(v, c).unwrap();
}

#[test]
fn a_slit_of_zero_width_is_refused() {
    // 2×2 unit squares on [0,2]², cut along y = 1 from x = 0 to the centre: the node (0, 1) is
    // doubled, 1 for the lower cells and 9 for the upper one.
    let v = [
        (0.0, 0.0),
        (0.0, 1.0),
        (0.0, 2.0),
        (1.0, 0.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (2.0, 2.0),
        (0.0, 1.0),
    ]
    .map(|(x, y)| Point2::new(x, y))
    .to_vec();
    let c = vec![[0, 3, 4, 1], [3, 6, 7, 4], [4, 7, 8, 5], [9, 4, 5, 2]];
    let err = QuadMesh::new(v.clone(), c.clone()).unwrap_err();
    assert!(
        matches!(err, MeshError::BoundaryIntersection { .. }),
        "{err}"
    );
    // Opened by 0.1 at the mouth, the same cells are a valid mesh.
    let mut open = v;
    open[9].y = 1.1;
    QuadMesh::new(open, c).unwrap();
}

/// Reference coordinates: `set_reference` takes one finite point per vertex and refuses a wrong
/// length (`LengthMismatch`) or a non-finite point in x or in y (`NonFiniteVertex` naming it),
/// keeping the old reference; `reset_reference` makes the current coordinates the reference.
#[test]
fn reference_coordinates_are_set_checked_and_reset() {
    let mut m = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
    let shifted: Vec<Point2<f64>> = m
        .vertices()
        .iter()
        .map(|p| p + motile_mesh::Vector2::new(2.0, 0.0))
        .collect();
    m.set_reference(shifted.clone()).unwrap();
    assert_eq!(m.reference_vertices(), &shifted[..]);
    let err = m.set_reference(shifted[..3].to_vec()).unwrap_err();
    assert!(
        matches!(
            err,
            MeshError::LengthMismatch {
                found: 3,
                expected: 4,
                ..
            }
        ),
        "{err}"
    );
    for bad in [Point2::new(f64::NAN, 0.0), Point2::new(0.0, f64::INFINITY)] {
        let mut r = shifted.clone();
        r[2] = bad;
        let err = m.set_reference(r).unwrap_err();
        assert!(
            matches!(err, MeshError::NonFiniteVertex { vertex: 2 }),
            "{err}"
        );
    }
    assert_eq!(m.reference_vertices(), &shifted[..]);
    m.reset_reference();
    assert_eq!(m.reference_vertices(), m.vertices());
}

/// `cell_edges` and `edge_cells` are inverse: local edge `k` of cell `c` is an edge whose
/// cells include `c` and whose vertices are the cell's vertices `k`, `k + 1`; the second cell
/// is `NO_CELL` exactly for boundary edges (a 2 × 1 grid: 7 edges, one interior).
#[test]
fn cell_edges_and_edge_cells_agree() {
    let m = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 2, 1).unwrap();
    assert_eq!(m.cell_edges().len(), 2);
    assert_eq!(m.edge_cells().len(), 7);
    for (c, ce) in m.cell_edges().iter().enumerate() {
        for (k, &e) in ce.iter().enumerate() {
            assert!(m.edge_cells()[e].contains(&c));
            let mut want = [m.cells()[c][k], m.cells()[c][(k + 1) % 4]];
            let mut got = m.edges()[e];
            want.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, want);
        }
    }
    let interior: Vec<usize> = (0..7)
        .filter(|&e| m.edge_cells()[e][1] != motile_mesh::NO_CELL)
        .collect();
    assert_eq!(interior.len(), 1);
    assert_eq!(m.edge_cells()[interior[0]], [0, 1]);
    assert_eq!(m.cell_edges()[0][1], interior[0]);
    assert_eq!(m.cell_edges()[1][3], interior[0]);
}
