//! Node motion: valid moves keep quality positive, invalid ones are refused and leave the mesh
//! bit for bit unchanged; ALE keeps the boundary motion and smooths the interior.

use approx::assert_relative_eq;
use motile_mesh::{AleMover, AleParams, MeshError, Point2, QuadMesh, Vector2, disk};
use proptest::prelude::*;

fn smooth_velocity(m: &QuadMesh, a: [f64; 6]) -> Vec<Vector2<f64>> {
    m.vertices()
        .iter()
        .map(|p| {
            Vector2::new(
                a[0] + a[1] * p.x + a[2] * (3.0 * p.y).sin(),
                a[3] + a[4] * p.y + a[5] * (2.0 * p.x).cos(),
            )
        })
        .collect()
}

#[test]
fn reference_coordinates_are_kept() {
    let mut m = disk(Point2::origin(), 1.0, 2).unwrap();
    let reference = m.vertices().to_vec();
    let w = vec![Vector2::new(0.3, -0.1); m.num_vertices()];
    m.advance(&w, 0.5).unwrap();
    assert_eq!(m.reference_vertices(), reference.as_slice());
    assert_relative_eq!(m.vertices()[0].x, reference[0].x + 0.15, epsilon = 1e-15);
}

#[test]
fn inverting_move_names_the_cell() {
    let mut m = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 2, 1).unwrap();
    // Push the top-right corner (vertex 5) left past the middle column: cell 1 inverts.
    let mut w = vec![Vector2::zeros(); m.num_vertices()];
    w[5] = Vector2::new(-1.5, 0.0);
    let before = m.clone();
    let err = m.advance(&w, 1.0).unwrap_err();
    assert!(
        matches!(err, MeshError::InvertedByMotion { cell: 1, .. }),
        "{err}"
    );
    assert_eq!(m, before);
}

#[test]
fn bad_motion_input() {
    let mut m = disk(Point2::origin(), 1.0, 1).unwrap();
    let n = m.num_vertices();
    assert!(matches!(
        m.advance(&vec![Vector2::zeros(); n - 1], 1.0),
        Err(MeshError::LengthMismatch { .. })
    ));
    let mut w = vec![Vector2::zeros(); n];
    w[3].y = f64::INFINITY;
    assert!(matches!(
        m.advance(&w, 1.0),
        Err(MeshError::NonFiniteMotion { vertex: 3, .. })
    ));
    assert!(matches!(
        m.advance(&vec![Vector2::zeros(); n], f64::NAN),
        Err(MeshError::NonFiniteMotion { .. })
    ));
}

#[test]
fn ale_follows_the_boundary_and_smooths_the_interior() {
    let mut m = disk(Point2::origin(), 1.0, 4).unwrap();
    let mut lag = m.clone();
    // A velocity that is wild in the interior but a translation on the boundary.
    let w: Vec<Vector2<f64>> = m
        .vertices()
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if m.is_boundary_vertex(i) {
                Vector2::new(1.0, 0.5)
            } else {
                Vector2::new(1.0 + 40.0 * (20.0 * p.y).sin(), 0.5)
            }
        })
        .collect();
    let mut ale = AleMover::new(
        &m,
        AleParams {
            max_sweeps: 2000,
            tolerance: 1e-10,
        },
    )
    .unwrap();
    let info = ale.advance(&mut m, &w, 0.01).unwrap();
    assert!(info.relative_change < 1e-10, "{info:?}");
    // The harmonic extension of a translation is that translation.
    for (p, q) in m.vertices().iter().zip(m.reference_vertices()) {
        assert_relative_eq!(p.x - q.x, 0.01, epsilon = 1e-8);
        assert_relative_eq!(p.y - q.y, 0.005, epsilon = 1e-8);
    }
    let mut v = vec![Vector2::zeros(); m.num_vertices()];
    ale.mesh_velocity_into(&mut v).unwrap();
    assert_relative_eq!(v[0].x, 1.0, epsilon = 1e-6);
    // The Lagrangian move with the same velocity inverts cells.
    assert!(matches!(
        lag.advance(&w, 0.01),
        Err(MeshError::InvertedByMotion { .. })
    ));
}

/// The harmonic extension of a still boundary is zero, whatever the interior velocity; of a
/// tiny boundary motion, tiny (started from zero, not from the velocity); a refused move keeps
/// the last good displacement and mesh velocity; `τ = 0` moves nothing.
#[test]
fn ale_extends_the_boundary_motion_only() {
    let m0 = disk(Point2::origin(), 1.0, 3).unwrap();
    let n = m0.num_vertices();
    let interior_fast = |boundary: Vector2<f64>| -> Vec<Vector2<f64>> {
        (0..n)
            .map(|i| {
                if m0.is_boundary_vertex(i) {
                    boundary
                } else {
                    Vector2::new(0.05, -0.03)
                }
            })
            .collect()
    };
    let mut ale = AleMover::new(&m0, AleParams::default()).unwrap();
    let mut m = m0.clone();
    let info = ale
        .advance(&mut m, &interior_fast(Vector2::zeros()), 1.0)
        .unwrap();
    assert_eq!(info.sweeps, 0);
    assert_eq!(m.vertices(), m0.vertices());
    assert!(ale.displacement().iter().all(|d| *d == Vector2::zeros()));

    // A translation by 1e-9 extends to the same translation, to the tolerance (a sweep change
    // below 1e-6 of it leaves an error of a few 1e-5 of it; the interior velocity would be 0.05).
    let info = ale
        .advance(&mut m, &interior_fast(Vector2::new(1e-9, 0.0)), 1.0)
        .unwrap();
    assert!(info.relative_change < 1e-6, "{info:?}");
    for d in ale.displacement() {
        assert!((d.x - 1e-9).abs() < 1e-13 && d.y.abs() < 1e-13, "{d:?}");
    }
    let mut v = vec![Vector2::zeros(); n];
    ale.mesh_velocity_into(&mut v).unwrap();
    let good = v.clone();

    // Boundary nodes driven across the disk invert cells: refused, nothing changes.
    let before = m.clone();
    let crush: Vec<Vector2<f64>> = m.vertices().iter().map(|p| -2.0 * p.coords).collect();
    assert!(matches!(
        ale.advance(&mut m, &crush, 1.0),
        Err(MeshError::InvertedByMotion { .. })
    ));
    assert_eq!(m, before);
    ale.mesh_velocity_into(&mut v).unwrap();
    assert_eq!(v, good);
    assert!(matches!(
        ale.mesh_velocity_into(&mut v[1..]),
        Err(MeshError::LengthMismatch { .. })
    ));

    // τ = 0: no move, zero mesh velocity; a non-finite τ is refused.
    ale.advance(&mut m, &crush, 0.0).unwrap();
    assert_eq!(m, before);
    ale.mesh_velocity_into(&mut v).unwrap();
    assert!(v.iter().all(|w| *w == Vector2::zeros()));
    assert!(matches!(
        ale.advance(&mut m, &crush, f64::NAN),
        Err(MeshError::NonFiniteMotion { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Small smooth motions are accepted and keep every Jacobian positive.
    #[test]
    fn valid_motions_keep_quality(a in proptest::array::uniform6(-1.0f64..1.0), tau in 0.0f64..0.05) {
        let mut m = disk(Point2::origin(), 1.0, 3).unwrap();
        let w = smooth_velocity(&m, a);
        m.advance(&w, tau).unwrap();
        prop_assert!(m.quality().min_jacobian > 0.0);
    }

    /// Large random motions are either accepted with positive quality, or refused with the mesh
    /// unchanged bit for bit.
    #[test]
    fn invalid_motions_leave_mesh_unchanged(
        w in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 89),
        tau in 0.05f64..2.0,
    ) {
        let mut m = disk(Point2::origin(), 1.0, 2).unwrap();
        let before = m.clone();
        let w: Vec<Vector2<f64>> = w.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
        match m.advance(&w, tau) {
            Ok(()) => prop_assert!(m.quality().min_jacobian > 0.0),
            Err(MeshError::InvertedByMotion { cell, .. }) => {
                prop_assert!(cell < m.num_cells());
                prop_assert_eq!(m.vertices(), before.vertices());
                prop_assert_eq!(&m, &before);
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
        let mut ale = AleMover::new(&before, AleParams::default()).unwrap();
        let mut m2 = before.clone();
        if ale.advance(&mut m2, &w, tau).is_err() {
            prop_assert_eq!(&m2, &before);
        }
    }
}

/// ALE parameters are checked when the mover is built: with `max_sweeps = 0` no interior node
/// moved (0 of 305 on the r = 3 disk under a translation) and the move reported a relative
/// change of 0, as if converged; a NaN tolerance silently ran every sweep.
#[test]
fn ale_parameters_are_validated() {
    let mesh = disk(Point2::origin(), 1.0, 3).unwrap();
    for (params, name, says) in [
        (
            AleParams {
                max_sweeps: 0,
                ..AleParams::default()
            },
            "max_sweeps",
            "must be at least 1, got 0",
        ),
        (
            AleParams {
                tolerance: f64::NAN,
                ..AleParams::default()
            },
            "tolerance",
            "must be finite and non-negative, got NaN",
        ),
        (
            AleParams {
                tolerance: -1e-6,
                ..AleParams::default()
            },
            "tolerance",
            "got -0.000001",
        ),
        (
            AleParams {
                tolerance: f64::INFINITY,
                ..AleParams::default()
            },
            "tolerance",
            "got inf",
        ),
    ] {
        match AleMover::new(&mesh, params) {
            Err(MeshError::InvalidParameter { name: n, reason }) => {
                assert_eq!(n, name, "{params:?}");
                assert!(reason.contains(says), "{params:?}: {reason}");
            }
            other => panic!("{params:?}: {other:?}"),
        }
        assert!(params.validate().is_err());
    }
    // One sweep and a zero tolerance are valid: a sweep runs and moves the interior.
    let mut ale = AleMover::new(
        &mesh,
        AleParams {
            max_sweeps: 1,
            tolerance: 0.0,
        },
    )
    .unwrap();
    let mut m = mesh.clone();
    let w = vec![Vector2::new(0.1, 0.0); m.num_vertices()];
    let info = ale.advance(&mut m, &w, 0.1).unwrap();
    assert_eq!(info.sweeps, 1);
    assert!(info.relative_change > 0.0, "{info:?}");
}

/// An ALE mover refuses a mesh of its mesh's size with other cells (it would move it with
/// the other mesh's vertex graph); the same mesh generated again is accepted.
#[test]
fn ale_refuses_a_mesh_with_other_cells() {
    let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 2, 3).unwrap();
    let mut other = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 3, 2).unwrap();
    let mut ale = AleMover::new(&mesh, AleParams::default()).unwrap();
    let w = vec![Vector2::new(0.1, 0.0); mesh.num_vertices()];
    assert!(matches!(
        ale.advance(&mut other, &w, 0.1),
        Err(MeshError::ConnectivityMismatch { .. })
    ));
    let mut again = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 2, 3).unwrap();
    ale.advance(&mut again, &w, 0.1).unwrap();
}

#[test]
fn a_move_that_makes_the_mesh_overlap_itself_is_refused() {
    let (v, c) = crate::construct::u_shape(0.0);
    let mut mesh = QuadMesh::new(v, c).unwrap();
    let before = mesh.vertices().to_vec();
    // The right arm's upper nodes moved left by 1.5 (its top cell then covers part of the left
    // arm's) without inverting a cell: refused, and the mesh stays where it was.
    let d: Vec<_> = before
        .iter()
        .map(|p| {
            if p.x >= 2.0 && p.y >= 2.0 {
                motile_mesh::Vector2::new(-1.5, 0.0)
            } else {
                motile_mesh::Vector2::zeros()
            }
        })
        .collect();
    let err = mesh.displace(&d).unwrap_err();
    assert!(matches!(err, MeshError::OverlapByMotion(_)), "{err}");
    assert!(err.to_string().contains("the mesh was not moved"), "{err}");
    assert_eq!(mesh.vertices(), &before[..]);
    // Half as far is allowed.
    let half: Vec<_> = d.iter().map(|d| d * 0.5).collect();
    mesh.displace(&half).unwrap();
    assert_eq!(
        mesh.vertices()[before.len() - 1].x,
        before[before.len() - 1].x - 0.75
    );
}

/// The sweep order and the over-relaxation `AleMover::new` sets up. The interior is swept by
/// graph distance to the boundary, so one sweep moves every interior vertex (in another order
/// a vertex swept before any neighbour moved would stay put). The over-relaxed sweeps converge
/// in a number of sweeps proportional to the depth of the interior, not to its square: to a
/// change of 1e-8 on a 40×40 square, optimal SOR needs about ln(1e8)/(2π/40) ≈ 117 sweeps and
/// Gauss–Seidel (ω = 1) ln(1e8)/(π/40)² ≈ 3000; measured 136. On the r = 5 disk (49 layers)
/// 470 sweeps (643 with the earlier ω; with ω = 1 the change is still 1e-5 after 5000).
#[test]
fn ale_sweeps_reach_the_whole_interior_and_converge_in_order_depth() {
    let disk5 = disk(Point2::origin(), 1.0, 5).unwrap();
    let n = disk5.num_vertices();
    let mut one = AleMover::new(
        &disk5,
        AleParams {
            max_sweeps: 1,
            tolerance: 0.0,
        },
    )
    .unwrap();
    let mut m = disk5.clone();
    one.advance(&mut m, &vec![Vector2::new(1.0, 0.0); n], 0.01)
        .unwrap();
    assert!(
        one.displacement().iter().all(|d| d.x > 0.0),
        "a vertex did not move in the first sweep"
    );
    // A boundary motion whose extension is not itself (a quadratic field).
    let square = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 40, 40).unwrap();
    for (mesh, most) in [(&square, 160), (&disk5, 520)] {
        let w: Vec<Vector2<f64>> = mesh
            .vertices()
            .iter()
            .map(|p| Vector2::new(p.x * p.y, 0.5 * p.x * p.x))
            .collect();
        let mut ale = AleMover::new(
            mesh,
            AleParams {
                max_sweeps: 5000,
                tolerance: 1e-8,
            },
        )
        .unwrap();
        let mut m = mesh.clone();
        let info = ale.advance(&mut m, &w, 0.01).unwrap();
        assert!(info.relative_change < 1e-8, "{info:?}");
        assert!(info.sweeps < most, "{info:?}");
    }
    // The default parameters converge on the thesis mesh (318 sweeps to 1e-6).
    let params = AleParams::default();
    let w: Vec<Vector2<f64>> = disk5
        .vertices()
        .iter()
        .map(|p| Vector2::new(p.x * p.y, 0.5 * p.x * p.x))
        .collect();
    let mut m = disk5.clone();
    let info = AleMover::new(&disk5, params)
        .unwrap()
        .advance(&mut m, &w, 0.01)
        .unwrap();
    assert!(info.relative_change < params.tolerance, "{info:?}");
}
