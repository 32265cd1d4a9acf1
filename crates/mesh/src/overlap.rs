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
//! touching and collinear edges are decided without a tolerance. (1) is checked by a sweep over
//! the edges' end points (Shamos and Hoey's test, see `crossing`), which compares only edges
//! that are neighbours along the sweep line: `O(n log n)` orientation tests for `n` boundary
//! edges whatever their lengths and spacing, plus moving the sweep's ordered list of edges on
//! each insertion (its length is the number of edges one line cuts at once: two for a convex
//! domain, two more per hole). The uniform grid of candidate pairs it replaced took quadratic
//! time and more for many long edges close together: the zigzag boundary of a fan of `n` thin
//! quads around one vertex (`2n` edges of length 0.5, `π/n` apart) took 0.19 s to validate at
//! n = 2048, 1.3 s at 4096 and about two minutes at 16 384; with the sweep, 0.004 s, 0.010 s
//! and 0.063 s (0.7 s at 65 536, where that list holds thousands of edges; release build).
//! (The `geo` crate's Bentley–Ottmann iterator would find the same meetings, but it reports
//! every intersecting pair, the `n` allowed touches of consecutive edges included, and brings
//! its dependency tree for what is here a short loop over the predicates already used.)

use std::cmp::Ordering;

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

/// Whether boundary edges `i` and `j` meet where they should not: consecutive edges (sharing a
/// vertex) only if they fold back onto each other, any other two if they have a point in common.
fn bad_pair(boundary: &[BoundaryEdge], ends: &[[Point2<f64>; 2]], i: usize, j: usize) -> bool {
    let ([a, b], [c, d]) = (ends[i], ends[j]);
    let (vi, vj) = (boundary[i].vertices, boundary[j].vertices);
    if vi[1] == vj[0] {
        folds_back(a, b, d)
    } else if vj[1] == vi[0] {
        folds_back(c, d, b)
    } else {
        segments_meet(a, b, c, d)
    }
}

/// Lexicographic order of points: by `x`, then by `y` (the sweep's order). `-0` and `+0` are
/// the same coordinate (the same point must give one event position); `total_cmp` only orders
/// NaN, which a mesh never has.
fn lex(p: Point2<f64>, q: Point2<f64>) -> Ordering {
    let cmp = |a: f64, b: f64| a.partial_cmp(&b).unwrap_or_else(|| a.total_cmp(&b));
    cmp(p.x, q.x).then(cmp(p.y, q.y))
}

/// Whether the segment `s = [s₀, s₁]`, cut by the sweep line, lies below the segment
/// `t = [t₀, t₁]` entering it at `t₀` (each with its points in sweep order, so `s₀ ≤ t₀`):
/// whether `t₀` lies left of the line through `s` (above it), or on that line with `t₁` left
/// of it. Exact. A `t₀` on `s` is a meeting the sweep reports once the two are neighbours, and
/// `t₁` then places `t` next to `s`; a `t` collinear with `s` (which meets it) is placed
/// below it (either side would do).
fn below(s: [Point2<f64>; 2], t: [Point2<f64>; 2]) -> bool {
    let first = orient(s[0], s[1], t[0]);
    first > 0.0 || (first == 0.0 && orient(s[0], s[1], t[1]) > 0.0)
}

/// The first pair of boundary edges that meet where they should not, found by a sweep over the
/// edges' end points in lexicographic order (Shamos and Hoey's test): the edges cut by the
/// sweep line are kept in their order along it, and only edges that become neighbours in that
/// order are tested. The leftmost point where two edges meet wrongly is reached only after
/// those two (or two others meeting there) have been neighbours, so it is found; before it
/// the order is well defined. `O(n log n)` orientation tests for `n` edges, whatever their
/// shapes and lengths, plus moving the ordered list on each insertion and removal (its length
/// is the number of edges the sweep line cuts at once).
fn crossing(boundary: &[BoundaryEdge], ends: &[[Point2<f64>; 2]]) -> Option<MeshError> {
    let error = |i: usize, j: usize| MeshError::BoundaryIntersection {
        first: boundary[i.min(j)].vertices,
        second: boundary[i.max(j)].vertices,
    };
    // Each edge with its end points in sweep order.
    let seg: Vec<[Point2<f64>; 2]> = ends
        .iter()
        .map(|&[a, b]| if lex(a, b).is_gt() { [b, a] } else { [a, b] })
        .collect();
    // Events: (point, 0 = an edge starts, 1 = an edge ends, edge). Edges starting at a point
    // enter before those ending there leave, so that two edges meeting only at that point
    // (one ending, one starting there: consecutive edges, or a vertex repeated at the
    // position of another) are in the order together and compared.
    let mut events: Vec<(Point2<f64>, u8, u32)> = Vec::with_capacity(2 * seg.len());
    for (i, s) in seg.iter().enumerate() {
        if s[0] == s[1] {
            // An edge of length zero (a degenerate cell) is a point the sweep cannot order:
            // it is tested against every other edge instead.
            if let Some(j) = (0..seg.len()).find(|&j| j != i && bad_pair(boundary, ends, i, j)) {
                return Some(error(i, j));
            }
            continue;
        }
        events.push((s[0], 0, i as u32));
        events.push((s[1], 1, i as u32));
    }
    events.sort_unstable_by(|a, b| lex(a.0, b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let bad = |i: u32, j: u32| bad_pair(boundary, ends, i as usize, j as usize);
    let mut active: Vec<u32> = Vec::new();
    for &(_, kind, e) in &events {
        if kind == 0 {
            let ei = e as usize;
            let at = active.partition_point(|&k| below(seg[k as usize], seg[ei]));
            active.insert(at, e);
            for k in [at.checked_sub(1), Some(at + 1)].into_iter().flatten() {
                if let Some(&other) = active.get(k)
                    && bad(e, other)
                {
                    return Some(error(ei, other as usize));
                }
            }
        } else if let Some(at) = active.iter().position(|&k| k == e) {
            active.remove(at);
            if let Some(below_at) = at.checked_sub(1)
                && let (Some(&lo), Some(&hi)) = (active.get(below_at), active.get(at))
                && bad(lo, hi)
            {
                return Some(error(lo as usize, hi as usize));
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

    /// Loops of boundary edges through `loops` (each at least three points; vertex `k` of the
    /// whole list is point `k`).
    fn loops_of(loops: &[Vec<Point2<f64>>]) -> (Vec<BoundaryEdge>, Vec<[Point2<f64>; 2]>) {
        let (mut boundary, mut ends) = (Vec::new(), Vec::new());
        let mut first = 0;
        for pts in loops {
            let n = pts.len();
            for k in 0..n {
                boundary.push(BoundaryEdge {
                    cell: 0,
                    local: 0,
                    edge: boundary.len(),
                    vertices: [first + k, first + (k + 1) % n],
                });
                ends.push([pts[k], pts[(k + 1) % n]]);
            }
            first += n;
        }
        (boundary, ends)
    }

    /// The sweep against every pair on the boundary `loops`: it finds a wrong meeting exactly
    /// when one exists, and the pair it names is one, of two different edges. Returns whether
    /// one exists.
    fn check_against_all_pairs(
        loops: &[Vec<Point2<f64>>],
    ) -> Result<bool, proptest::test_runner::TestCaseError> {
        use proptest::prelude::*;
        let (boundary, ends) = loops_of(loops);
        let n = ends.len();
        let expected = (0..n).any(|i| (i + 1..n).any(|j| bad_pair(&boundary, &ends, i, j)));
        match crossing(&boundary, &ends) {
            Some(MeshError::BoundaryIntersection { first, second }) => {
                prop_assert!(expected);
                prop_assert_ne!(first, second, "an edge named with itself");
                let at = |v: [usize; 2]| boundary.iter().position(|e| e.vertices == v);
                let (i, j) = (at(first), at(second));
                prop_assert!(
                    i.zip(j)
                        .is_some_and(|(i, j)| bad_pair(&boundary, &ends, i, j))
                );
            }
            None => prop_assert!(!expected, "missed a wrong meeting: {loops:?}"),
            other => prop_assert!(false, "{other:?}"),
        }
        Ok(expected)
    }

    /// The sweep against every pair on random loops. Points on a 6 × 6 integer grid make
    /// touching, collinear and overlapping edges, shared positions and vertical edges common;
    /// the same loops scaled to the unit square and shifted by an irrational amount are
    /// generic.
    #[test]
    fn the_sweep_finds_exactly_the_wrong_meetings() {
        use proptest::prelude::*;
        let point = (0..6u8, 0..6u8).prop_map(|(x, y)| p(f64::from(x), f64::from(y)));
        let a_loop = proptest::collection::vec(point, 3..9);
        let config = ProptestConfig {
            cases: 4000,
            ..ProptestConfig::default()
        };
        let generic_point = |q: &Point2<f64>| {
            p(
                q.x / 5.0 + 0.1 * std::f64::consts::SQRT_2,
                q.y / 7.0 + q.x / 31.0,
            )
        };
        let loops = proptest::collection::vec(a_loop, 1..4);
        proptest!(config, |(loops in loops, generic in any::<bool>())| {
            let loops: Vec<Vec<Point2<f64>>> = if generic {
                loops.iter().map(|l| l.iter().map(generic_point).collect()).collect()
            } else {
                loops
            };
            check_against_all_pairs(&loops)?;
        });
    }

    /// As above for loops that are mostly simple: star-shaped polygons (vertices at increasing
    /// angles, sixteenths of a turn, and radii 1–4 around centres on a 12 × 12 grid) rounded to
    /// integer points, so that rounding makes collinear and repeated points, and loops that
    /// touch or overlap each other.
    #[test]
    fn the_sweep_agrees_on_star_shaped_loops() {
        use proptest::prelude::*;
        let star = (
            0..12u8,
            0..12u8,
            proptest::collection::btree_set(0..16u8, 3..10),
            proptest::collection::vec(1..5u8, 10),
        )
            .prop_map(|(cx, cy, angles, radii)| {
                angles
                    .iter()
                    .zip(&radii)
                    .map(|(&k, &r)| {
                        let t = f64::from(k) * std::f64::consts::TAU / 16.0;
                        let r = f64::from(r);
                        p(
                            (f64::from(cx) + r * t.cos()).round(),
                            (f64::from(cy) + r * t.sin()).round(),
                        )
                    })
                    .collect::<Vec<_>>()
            });
        let config = ProptestConfig {
            cases: 4000,
            ..ProptestConfig::default()
        };
        let (simple, not) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
        proptest!(config, |(loops in proptest::collection::vec(star, 1..4))| {
            let count = if check_against_all_pairs(&loops)? { &not } else { &simple };
            count.set(count.get() + 1);
        });
        // Both kinds of input occur often.
        let (simple, not) = (simple.get(), not.get());
        assert!(simple > 500 && not > 500, "{simple} simple, {not} not");
    }

    /// Of several crossings, the first pair the sweep finds as neighbours is named, not the
    /// lowest-numbered one: a loop with one bow-tie on the right, made by its first edges (0
    /// and 2 cross at (5, 1)), and one on the left, made by later edges (4 and 6 cross at
    /// (1, 1)), which the sweep reaches first.
    #[test]
    fn a_crossing_is_named_in_sweep_order() {
        let pts = [
            p(4.0, 0.0),
            p(6.0, 2.0),
            p(6.0, 0.0),
            p(4.0, 2.0),
            p(2.0, 2.0),
            p(0.0, 0.0),
            p(0.0, 2.0),
            p(2.0, 0.0),
        ];
        let (boundary, ends) = loops_of(&[pts.to_vec()]);
        let pairs: Vec<(usize, usize)> = (0..8)
            .flat_map(|i| (i + 1..8).map(move |j| (i, j)))
            .filter(|&(i, j)| bad_pair(&boundary, &ends, i, j))
            .collect();
        assert_eq!(pairs, [(0, 2), (4, 6)]);
        match crossing(&boundary, &ends) {
            Some(MeshError::BoundaryIntersection { first, second }) => {
                assert_eq!((first, second), ([4, 5], [6, 7]));
            }
            other => panic!("{other:?}"),
        }
    }

    /// Long, thin, nearly parallel edges: the zigzag boundary of a fan of thin quads around
    /// one vertex (2n edges of length 0.5, π/n apart), where a grid of candidate pairs tested
    /// about n² pairs; the sweep compares neighbours only. With one zig moved across its
    /// neighbour the crossing is found.
    #[test]
    fn a_fan_of_thin_edges_is_checked_by_neighbours() {
        let n = 4096;
        let step = std::f64::consts::TAU / n as f64;
        let mut pts = Vec::new();
        for k in 0..n {
            let t = k as f64 * step;
            pts.push(p(1.5 * t.cos(), 1.5 * t.sin()));
            let t = t + 0.5 * step;
            pts.push(p(t.cos(), t.sin()));
        }
        let (boundary, ends) = loops_of(&[pts.clone()]);
        assert!(crossing(&boundary, &ends).is_none());
        // The inner point 15 at angle 7.5·step moved to 8.7·step, past the inner point 17 at
        // 8.5·step: its edges cross the two edges of the next zig, 16 → 17 and 17 → 18.
        let t = 8.7 * step;
        pts[15] = p(t.cos(), t.sin());
        let (boundary, ends) = loops_of(&[pts]);
        match crossing(&boundary, &ends) {
            Some(MeshError::BoundaryIntersection { first, second }) => {
                assert!(
                    [([14, 15], [16, 17]), ([15, 16], [17, 18])].contains(&(first, second)),
                    "{first:?} {second:?}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    /// Two triangles touching at one point, written `(-0, 0)` in one and `(+0, 0)` in the
    /// other: the same position, so the edges of the left one ending there are still in the
    /// sweep when those of the right one start there, and the touch is found.
    #[test]
    fn a_touch_at_minus_and_plus_zero_is_found() {
        let left = vec![p(-1.0, -1.0), p(-0.0, 0.0), p(-1.0, 1.0)];
        let right = vec![p(0.0, 0.0), p(1.0, -1.0), p(1.0, 1.0)];
        let (boundary, ends) = loops_of(&[left.clone(), right]);
        assert!(matches!(
            crossing(&boundary, &ends),
            Some(MeshError::BoundaryIntersection { .. })
        ));
        let apart = vec![p(0.5, 0.0), p(1.0, -1.0), p(1.0, 1.0)];
        let (boundary, ends) = loops_of(&[left, apart]);
        assert!(crossing(&boundary, &ends).is_none());
    }

    /// A self-crossing loop A(−2,−1) B(0,−1) C(2,1) D(2,−1) E(0,1) F(−2,1): edges BC and DE
    /// cross at (1, 0), right of the bounding box's centre, and reach its right and top sides
    /// (where the former grid of candidate pairs had to put both edges into the cells they
    /// cover).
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
