//! Whether a mesh overlaps itself: its boundary must not meet itself, and the cells must cover
//! every point of the plane at most once.
//!
//! Every cell is positively oriented (checked separately), so the cells map the mesh onto the
//! plane as an orientation-preserving local homeomorphism away from the vertices (a branched
//! cover at an interior vertex whose cells go round it more than once). For a point `p` off the
//! boundary the number of cells covering it, with multiplicity, is then the total winding number
//! `c(p)` of the boundary loops (domain to the left of each edge) around `p`. The mesh is
//! embedded exactly when
//! 1. no two boundary edges meet, except consecutive ones at their shared vertex (and those
//!    not folded back onto each other), and
//! 2. `c(p) ≤ 1` everywhere.
//!
//! Given (1), the loops are disjoint simple closed curves and `c` is constant on each piece of
//! the plane they bound, changing by one across a loop (higher on its left, the mesh's side).
//! If `c` exceeded 1 somewhere, the piece where it is largest would have every loop bounding it
//! on its left, so the point just left of any edge of such a loop would have `c ≥ 2`. Checking
//! one point just inside each loop therefore checks (2).
//!
//! Orientation tests are exact (adaptive-precision predicates of the `robust` crate), so
//! touching and collinear edges are decided without a tolerance. Candidate pairs of edges come
//! from a uniform grid over the boundary's bounding box, so the check costs about linear time in
//! the number of boundary edges when the edges are about as long as the distances between them,
//! as in generated, refined and Gmsh meshes. Many long edges close together make it quadratic:
//! the zigzag boundary of a fan of `n` thin quads around one vertex (`2n` edges of length 0.5,
//! `π/n` apart) took 0.08 s to validate at n = 1024, 0.46 s at 2048, 3.4 s at 4096 and about two
//! minutes at 16 384 (release build).

use nalgebra::Point2;
use robust::{Coord, orient2d};

use crate::error::MeshError;
use crate::mesh::BoundaryEdge;

fn orient(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>) -> f64 {
    let k = |p: Point2<f64>| Coord { x: p.x, y: p.y };
    orient2d(k(a), k(b), k(c))
}

/// Whether `q`, collinear with `a` and `b`, lies on the closed segment `ab`.
fn on_segment(a: Point2<f64>, b: Point2<f64>, q: Point2<f64>) -> bool {
    a.x.min(b.x) <= q.x && q.x <= a.x.max(b.x) && a.y.min(b.y) <= q.y && q.y <= a.y.max(b.y)
}

/// Whether the closed segments `ab` and `cd` have a point in common.
fn segments_meet(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>, d: Point2<f64>) -> bool {
    // Disjoint bounding boxes (most candidate pairs): no exact test needed.
    if a.x.max(b.x) < c.x.min(d.x)
        || c.x.max(d.x) < a.x.min(b.x)
        || a.y.max(b.y) < c.y.min(d.y)
        || c.y.max(d.y) < a.y.min(b.y)
    {
        return false;
    }
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// Whether consecutive edges `a → b → c` fold back onto each other (`c` on the ray from `b`
/// through `a`), the only way two edges that share a vertex can overlap.
fn folds_back(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>) -> bool {
    orient(a, b, c) == 0.0 && (a - b).dot(&(c - b)) > 0.0
}

/// The first overlap found of the mesh with boundary edges `boundary` and cells `cells`, its
/// vertices placed at `point(v)`: [`MeshError::BoundaryIntersection`] or [`MeshError::Overlap`].
/// The boundary must be closed loops, each a contiguous run of `boundary` in order (every
/// boundary vertex on exactly two boundary edges, one arriving and one leaving), as
/// [`QuadMesh`](crate::QuadMesh) keeps its boundary edges.
pub(crate) fn find_overlap(
    boundary: &[BoundaryEdge],
    cells: &[[usize; 4]],
    point: impl Fn(usize) -> Point2<f64>,
) -> Option<MeshError> {
    let nb = boundary.len();
    if nb == 0 {
        return None;
    }
    let ends: Vec<[Point2<f64>; 2]> = boundary
        .iter()
        .map(|e| [point(e.vertices[0]), point(e.vertices[1])])
        .collect();
    if let Some(e) = crossing(boundary, &ends) {
        return Some(e);
    }
    // The loops are contiguous runs of `boundary`, each closing where its last edge ends at
    // its first edge's start (as `QuadMesh` keeps them); one probe point per loop.
    let mut start = 0;
    while start < nb {
        let mut end = start;
        while boundary[end].vertices[1] != boundary[start].vertices[0] {
            debug_assert!(
                end + 1 < nb && boundary[end + 1].vertices[0] == boundary[end].vertices[1],
                "boundary edges are not in loops"
            );
            end += 1;
            if end == nb {
                break;
            }
        }
        // A point just inside the mesh next to this loop's first edge: from the edge's midpoint
        // a millionth of the way towards the centroid of its (convex) cell.
        let e = &boundary[start];
        let [a, b] = ends[start];
        let mid = Point2::from((a.coords + b.coords) * 0.5);
        let centroid = Point2::from(
            cells[e.cell]
                .iter()
                .fold(nalgebra::Vector2::zeros(), |s, &v| s + point(v).coords)
                * 0.25,
        );
        let p = mid + (centroid - mid) * 1e-6;
        let cover = winding(&ends, p);
        if cover != 1 {
            return Some(MeshError::Overlap {
                cell: e.cell,
                edge: e.vertices,
                cover,
            });
        }
        start = end + 1;
    }
    None
}

/// The first pair of boundary edges that meet where they should not.
fn crossing(boundary: &[BoundaryEdge], ends: &[[Point2<f64>; 2]]) -> Option<MeshError> {
    let nb = boundary.len();
    let (mut lo, mut hi) = (ends[0][0], ends[0][0]);
    for p in ends.iter().flatten() {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    // About one edge per grid cell: ⌈√nb⌉ cells a side.
    let side = ((nb as f64).sqrt().ceil() as usize).clamp(1, 4096);
    let span = |l: f64, h: f64| if h > l { h - l } else { 1.0 };
    let (sx, sy) = (span(lo.x, hi.x), span(lo.y, hi.y));
    let index = |x: f64, l: f64, s: f64| (((x - l) / s * side as f64) as usize).min(side - 1);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); side * side];
    for (i, [a, b]) in ends.iter().enumerate() {
        let (x0, x1) = (index(a.x.min(b.x), lo.x, sx), index(a.x.max(b.x), lo.x, sx));
        let (y0, y1) = (index(a.y.min(b.y), lo.y, sy), index(a.y.max(b.y), lo.y, sy));
        for gy in y0..=y1 {
            for gx in x0..=x1 {
                grid[gy * side + gx].push(i as u32);
            }
        }
    }
    let error = |i: usize, j: usize| MeshError::BoundaryIntersection {
        first: boundary[i.min(j)].vertices,
        second: boundary[i.max(j)].vertices,
    };
    for bucket in &grid {
        for (k, &i) in bucket.iter().enumerate() {
            let (i, [a, b]) = (i as usize, ends[i as usize]);
            for &j in &bucket[k + 1..] {
                let (j, [c, d]) = (j as usize, ends[j as usize]);
                let (vi, vj) = (boundary[i].vertices, boundary[j].vertices);
                let bad = if vi[1] == vj[0] {
                    folds_back(a, b, d)
                } else if vj[1] == vi[0] {
                    folds_back(c, d, b)
                } else {
                    segments_meet(a, b, c, d)
                };
                if bad {
                    return Some(error(i, j));
                }
            }
        }
    }
    None
}

/// The winding number of the closed boundary `ends` (a union of loops) around `p` (Sunday's
/// crossing rule with exact orientation).
fn winding(ends: &[[Point2<f64>; 2]], p: Point2<f64>) -> i64 {
    let mut w = 0;
    for &[a, b] in ends {
        if a.y <= p.y {
            if b.y > p.y && orient(a, b, p) > 0.0 {
                w += 1;
            }
        } else if b.y <= p.y && orient(a, b, p) < 0.0 {
            w -= 1;
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    #[test]
    fn winding_numbers() {
        let sq = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)];
        let loop_of = |pts: &[Point2<f64>]| -> Vec<[Point2<f64>; 2]> {
            (0..pts.len())
                .map(|k| [pts[k], pts[(k + 1) % pts.len()]])
                .collect()
        };
        let ccw = loop_of(&sq);
        let mut cw = loop_of(&sq);
        cw.iter_mut().for_each(|e| e.swap(0, 1));
        let inside = p(0.5, 0.25);
        assert_eq!(winding(&ccw, inside), 1);
        assert_eq!(winding(&cw, inside), -1);
        assert_eq!(winding(&ccw, p(1.5, 0.5)), 0);
        // At the height of a vertex: the half-open rule counts the crossing once.
        assert_eq!(winding(&ccw, p(0.5, 0.0 + 1e-300)), 1);
        let twice: Vec<_> = ccw.iter().chain(&ccw).copied().collect();
        assert_eq!(winding(&twice, inside), 2);
    }

    #[test]
    fn segment_tests_are_exact() {
        let (a, b) = (p(0.0, 0.0), p(1.0, 0.0));
        // Crossing, touching at an end, collinear overlap, collinear apart, parallel apart.
        assert!(segments_meet(a, b, p(0.5, -1.0), p(0.5, 1.0)));
        assert!(segments_meet(a, b, p(1.0, 0.0), p(2.0, 1.0)));
        assert!(segments_meet(a, b, p(0.5, 0.0), p(2.0, 0.0)));
        assert!(!segments_meet(a, b, p(1.5, 0.0), p(2.0, 0.0)));
        assert!(!segments_meet(a, b, p(0.0, 1e-300), p(1.0, 1e-300)));
        // Consecutive edges folding back onto each other, and a proper corner.
        assert!(folds_back(a, b, p(0.5, 0.0)));
        assert!(!folds_back(a, b, p(2.0, 0.0)));
        assert!(!folds_back(a, b, p(1.0, 1.0)));
    }

    /// A point level with a vertex where the boundary keeps rising (the square's right side
    /// split at (1, 0.5)), or keeps falling (the same loop clockwise): the two edges at that
    /// vertex count one crossing between them, not two.
    #[test]
    fn winding_counts_a_crossing_at_a_vertex_once() {
        let pts = [
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 0.5),
            p(1.0, 1.0),
            p(0.0, 1.0),
        ];
        let ccw: Vec<[Point2<f64>; 2]> = (0..5).map(|k| [pts[k], pts[(k + 1) % 5]]).collect();
        let cw: Vec<[Point2<f64>; 2]> = ccw.iter().map(|&[a, b]| [b, a]).collect();
        assert_eq!(winding(&ccw, p(0.5, 0.5)), 1);
        assert_eq!(winding(&cw, p(0.5, 0.5)), -1);
        assert_eq!(winding(&ccw, p(1.5, 0.5)), 0);
        assert_eq!(winding(&cw, p(1.5, 0.5)), 0);
    }

    /// `segments_meet` of the segments in all eight orders (either end first, either segment
    /// first), which must agree: whether two segments meet does not depend on how they are
    /// named.
    fn meet_every_way(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>, d: Point2<f64>) -> bool {
        let first = segments_meet(a, b, c, d);
        for (s, t) in [((a, b), (c, d)), ((c, d), (a, b))] {
            for (p, q) in [(s.0, s.1), (s.1, s.0)] {
                for (r, u) in [(t.0, t.1), (t.1, t.0)] {
                    assert_eq!(
                        segments_meet(p, q, r, u),
                        first,
                        "{p} {q} / {r} {u} against {a} {b} / {c} {d}"
                    );
                }
            }
        }
        first
    }

    /// Proper crossings in every orientation, ends touching where the bounding boxes only touch
    /// (in x and in y), and segments whose bounding boxes overlap although they do not meet:
    /// one crosses the other's line outside the other, or both lie on one side.
    #[test]
    fn segment_tests_do_not_depend_on_the_order_of_the_ends() {
        // A proper crossing of two diagonals.
        assert!(meet_every_way(
            p(0.0, 0.0),
            p(2.0, 2.0),
            p(2.0, 0.0),
            p(0.0, 2.0)
        ));
        // Ends touching, the bounding boxes touching in x, then in y.
        assert!(meet_every_way(
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 0.0),
            p(2.0, 1.0)
        ));
        assert!(meet_every_way(
            p(0.0, 0.0),
            p(0.0, 1.0),
            p(0.0, 1.0),
            p(1.0, 2.0)
        ));
        // One end on the inside of the other segment (a T).
        assert!(meet_every_way(
            p(0.0, 0.0),
            p(2.0, 2.0),
            p(1.0, 1.0),
            p(2.0, 0.0)
        ));
        // The line x = 1.5 meets the diagonal at (1.5, 1.5), beyond the vertical segment.
        assert!(!meet_every_way(
            p(0.0, 0.0),
            p(2.0, 2.0),
            p(1.5, 0.0),
            p(1.5, 1.0)
        ));
        // Both ends of the short segment below the diagonal.
        assert!(!meet_every_way(
            p(0.0, 0.0),
            p(2.0, 2.0),
            p(1.6, 0.0),
            p(2.0, 1.0)
        ));
        // Collinear, overlapping bounding boxes in x only: apart.
        assert!(!meet_every_way(
            p(0.0, 0.0),
            p(1.0, 1.0),
            p(1.5, 1.5),
            p(2.0, 2.0)
        ));
    }

    /// The loops of a square annulus: the outer square (0,0)–(4,4) counter-clockwise, five edges
    /// (its top split at (2, 4), so the inner loop starts at an odd edge), with the ring cell
    /// along its bottom, and the inner square (1,1)–(3,3) clockwise (an annulus) or
    /// counter-clockwise (the cells then cover the inner square twice).
    fn annulus(inner_ccw: bool) -> (Vec<Point2<f64>>, Vec<BoundaryEdge>, Vec<[usize; 4]>) {
        let v = vec![
            p(0.0, 0.0),
            p(4.0, 0.0),
            p(4.0, 4.0),
            p(0.0, 4.0),
            p(1.0, 1.0),
            p(3.0, 1.0),
            p(3.0, 3.0),
            p(1.0, 3.0),
            p(2.0, 4.0),
        ];
        // The ring cells along the bottom, right, top and left sides, and the inner square; every
        // boundary edge is owned by a cell to its left.
        let cells = vec![
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
            [4, 5, 6, 7],
        ];
        let edge = |cell, vertices| BoundaryEdge {
            cell,
            local: 0,
            edge: 0,
            vertices,
        };
        let mut b: Vec<BoundaryEdge> = [(0, [0, 1]), (1, [1, 2]), (2, [2, 8]), (2, [8, 3])]
            .map(|(c, e)| edge(c, e))
            .to_vec();
        b.push(edge(3, [3, 0]));
        if inner_ccw {
            b.extend((0..4).map(|k| edge(4, [4 + k, 4 + (k + 1) % 4])));
        } else {
            // 5 → 4 → 7 → 6 → 5: the ring to the left.
            b.extend([(0, [5, 4]), (3, [4, 7]), (2, [7, 6]), (1, [6, 5])].map(|(c, e)| edge(c, e)));
        }
        (v, b, cells)
    }

    /// Every loop is probed, not only the first: the annulus passes, and with its inner loop
    /// counter-clockwise the second loop's first edge is named with the plane covered twice
    /// next to it (its boundary edges do not meet, so only the winding number finds this).
    #[test]
    fn a_loop_winding_the_wrong_way_is_an_overlap() {
        let (v, b, cells) = annulus(false);
        assert!(find_overlap(&b, &cells, |i| v[i]).is_none());
        let (v, b, cells) = annulus(true);
        match find_overlap(&b, &cells, |i| v[i]) {
            Some(MeshError::Overlap { cell, edge, cover }) => {
                assert_eq!((cell, edge, cover), (4, [4, 5], 2));
            }
            other => panic!("{other:?}"),
        }
        // The outer loop alone is embedded.
        assert!(find_overlap(&b[..5], &cells, |i| v[i]).is_none());
    }

    /// A self-crossing loop A(−2,−1) B(0,−1) C(2,1) D(2,−1) E(0,1) F(−2,1): edges BC and DE
    /// cross at (1, 0), right of the bounding box's centre, and reach its right and top sides.
    /// The grid of candidate pairs (3 × 3 cells) must put both edges into the cells they cover
    /// for the crossing to be found.
    #[test]
    fn a_crossing_at_the_side_of_the_bounding_box_is_found() {
        let pts = [
            p(-2.0, -1.0),
            p(0.0, -1.0),
            p(2.0, 1.0),
            p(2.0, -1.0),
            p(0.0, 1.0),
            p(-2.0, 1.0),
        ];
        let n = pts.len();
        let boundary: Vec<BoundaryEdge> = (0..n)
            .map(|k| BoundaryEdge {
                cell: 0,
                local: 0,
                edge: k,
                vertices: [k, (k + 1) % n],
            })
            .collect();
        let ends: Vec<[Point2<f64>; 2]> = (0..n).map(|k| [pts[k], pts[(k + 1) % n]]).collect();
        match crossing(&boundary, &ends) {
            Some(MeshError::BoundaryIntersection { first, second }) => {
                assert_eq!((first, second), ([1, 2], [3, 4]));
            }
            other => panic!("{other:?}"),
        }
        // The rectangle with the same bounding box does not cross itself.
        let rect = [pts[0], pts[3], pts[2], pts[5]];
        let ends: Vec<[Point2<f64>; 2]> = (0..4).map(|k| [rect[k], rect[(k + 1) % 4]]).collect();
        let closed: Vec<BoundaryEdge> = (0..4)
            .map(|k| BoundaryEdge {
                vertices: [k, (k + 1) % 4],
                ..boundary[k]
            })
            .collect();
        assert!(crossing(&closed, &ends).is_none());
    }
}
