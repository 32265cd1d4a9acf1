//! End-to-end use of the facade: mesh → assembly → solver → model, as a user's crate would.

use motile::fem::{Assembler, linear_combination_into};
use motile::mesh::{Point2, disk};
use motile::models::Model;
use motile::models::schnakenberg::{SchnakenbergConfig, SchnakenbergModel};
use motile::solvers::{DirectSolver, LinearSolver};

/// `(M + K) u = M·1` has the solution `u = 1` because `K·1 = 0`: assembled on the renumbered
/// r = 4 disk and solved by sparse Cholesky.
#[test]
fn mesh_assembly_and_solver_compose() {
    let mesh = disk(Point2::origin(), 1.0, 4).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let (mut m, mut k) = (asm.zero_matrix(), asm.zero_matrix());
    asm.mass_and_stiffness_into(&mesh, &mut m, &mut k).unwrap();
    let mut a = asm.zero_matrix();
    linear_combination_into(&mut a, &[(1.0, &m), (1.0, &k)]).unwrap();
    let n = mesh.num_vertices();
    let mut b = vec![0.0; n];
    let (sym, mv) = (m.symbolic(), m.val());
    for j in 0..n {
        for p in sym.col_range(j) {
            b[sym.row_idx()[p] as usize] += mv[p];
        }
    }
    let mut solver = DirectSolver::cholesky(&a).unwrap();
    let mut u = vec![0.0; n];
    let info = solver.solve(&b, &mut u).unwrap();
    // Backward stable: ‖r‖ ≲ n·ε·‖A‖‖u‖, and ‖A‖ (dominated by K) is far above ‖b‖ = ‖M·1‖.
    assert!(info.rel_residual < 1e-10, "{info:?}");
    let worst = u.iter().fold(0.0f64, |w, x| w.max((x - 1.0).abs()));
    assert!(worst < 1e-10, "{worst:e}");
}

/// A model runs through the facade: ten Schnakenberg steps on the r = 3 disk stay finite and
/// near the steady state they start from.
#[test]
fn a_model_steps_through_the_facade() {
    let cfg = SchnakenbergConfig {
        mesh: motile::models::config::MeshConfig::Disk {
            refine: 3,
            radius: 1.0,
            center: [0.0, 0.0],
        },
        ..SchnakenbergConfig::default()
    };
    let mut model = SchnakenbergModel::new(&cfg).unwrap();
    for _ in 0..10 {
        model.step().unwrap();
    }
    assert_eq!(model.steps_taken(), 10);
    let (u_min, u_max) = (
        model.diagnostic("u_min").unwrap(),
        model.diagnostic("u_max").unwrap(),
    );
    assert!(u_min.is_finite() && u_max.is_finite() && u_min > 0.0 && u_max < 2.0);
}

/// The facade re-exports the crates its API takes types from: `motile::toml` for the
/// configuration documents (`toml::Table`) and `motile::faer` for the matrices, so a crate
/// depending on `motile` alone needs neither (before, it had to add `toml` and `faer` at
/// matching versions itself).
#[test]
fn toml_and_faer_come_with_the_facade() {
    use motile::faer;
    use motile::models::config::{apply_override, interpret_over};
    let mut doc = motile::toml::Table::new();
    apply_override(&mut doc, "mesh.refine=2").unwrap();
    let cfg = interpret_over(&SchnakenbergConfig::default(), doc, None).unwrap();
    assert!(matches!(
        cfg.mesh,
        motile::models::config::MeshConfig::Disk { refine: 2, .. }
    ));
    let a = motile::sparse::SparseMatrix::try_new_from_triplets(
        2,
        2,
        &[
            faer::sparse::Triplet::new(0, 0, 2.0),
            faer::sparse::Triplet::new(1, 1, 4.0),
        ],
    )
    .unwrap();
    let lu = a.as_ref().sp_lu().unwrap();
    let mut x = vec![2.0, 2.0];
    faer::linalg::solvers::SolveCore::solve_in_place_with_conj(
        &lu,
        faer::Conj::No,
        faer::MatMut::from_column_major_slice_mut(&mut x, 2, 1),
    );
    assert_eq!(x, [1.0, 0.5]);
}

/// `Model::summary` returns a `serde_json` map and `Fingerprint::new` takes any serialisable
/// value (a `json!` object names the parameters): the facade re-exports `serde_json` as it does
/// `toml` and `faer`, so a model written against `motile` alone can override `summary` and
/// record its parameters without a `serde_json` dependency of its own.
#[test]
fn serde_json_comes_with_the_facade() {
    use motile::serde_json::{Map, Value, json};
    let mesh = motile::mesh::rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let fp = motile::models::Fingerprint::new(&mesh, &json!({"c": 2.0, "tau": 1e-3})).unwrap();
    assert_eq!(fp.parameters["c"], json!(2.0));
    let mut summary: Map<String, Value> = Map::new();
    summary.insert("steady_u".into(), json!(1.5));
    assert_eq!(
        motile::models::serde_json::to_string(&summary).unwrap(),
        "{\"steady_u\":1.5}"
    );
}

/// The vector H¹ error takes the exact gradient as a `Matrix2` (rows = components), which the
/// facade provides next to `Point2` and `Vector2`: a user needs no nalgebra dependency.
#[test]
fn vector_errors_and_point_values_through_the_facade() {
    use motile::fem::{QuadratureRule, evaluate_at, h1_error_vector, l2_error_vector};
    use motile::mesh::{Matrix2, Point2, Vector2};
    let mesh = motile::mesh::rectangle([0.0, 0.0], [1.0, 1.0], 4, 4).unwrap();
    // u = (x, 2y): linear, so Q1 holds it exactly.
    let u: Vec<f64> = mesh
        .vertices()
        .iter()
        .flat_map(|p| [p.x, 2.0 * p.y])
        .collect();
    let rule = QuadratureRule::gauss(2).unwrap();
    let l2 = l2_error_vector(&mesh, &rule, &u, |p| Vector2::new(p.x, 2.0 * p.y)).unwrap();
    let h1 = h1_error_vector(&mesh, &rule, &u, |_| Matrix2::new(1.0, 0.0, 0.0, 2.0)).unwrap();
    assert!(l2 < 1e-14 && h1 < 1e-13, "{l2} {h1}");
    let ux: Vec<f64> = u.iter().step_by(2).copied().collect();
    let v = evaluate_at(&mesh, &ux, Point2::new(0.3, 0.7)).unwrap();
    assert!((v - 0.3).abs() < 1e-14, "{v}");
}

/// The audit's pure Neumann Poisson problem: the stiffness matrix of the r = 3 disk (singular,
/// the constants in its kernel) with the load of `sin 3x + y²` (`∫f ≠ 0`, so no solution).
/// CG used to return `Ok` (Jacobi: 2800 iterations, reported residual 9.9e-11, true 48,
/// `|x|` = 1e14; likewise with no preconditioner and IC(0)); GMRES, BiCGSTAB and the direct
/// solvers already refused it. Now every solver and preconditioner does, CG with the true
/// residual it left. With a mass term the system is regular, and CG solves it.
#[test]
fn no_solver_accepts_the_pure_neumann_disk() {
    use motile::fem::forms;
    use motile::solvers::{KrylovSolver, Preconditioner, SolverConfig, SolverError, build_solver};
    let mesh = disk(Point2::origin(), 1.0, 3).unwrap();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let k = asm.bilinear(&mesh, forms::laplace()).unwrap();
    let b = asm
        .linear(&mesh, forms::load(|p| (3.0 * p.x).sin() + p.y * p.y))
        .unwrap();
    let n = b.len();
    for pc in [
        Preconditioner::None,
        Preconditioner::Jacobi,
        Preconditioner::Ic0,
    ] {
        for faer in [false, true] {
            let mut cg = KrylovSolver::new(&SolverConfig::cg(pc), &k).unwrap();
            cg.set_faer_cg(faer);
            let mut x = vec![0.0; n];
            match cg.solve(&b, &mut x) {
                Err(SolverError::NotConverged { residual, .. }) => {
                    assert!(residual > 1.0, "{pc:?}, faer {faer}: {residual}")
                }
                Err(SolverError::NotPositiveDefinite { .. } | SolverError::Breakdown { .. }) => {}
                other => panic!("{pc:?}, faer {faer}: {other:?}"),
            }
        }
    }
    for cfg in [
        SolverConfig::gmres(30, Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        let mut s = build_solver(&cfg, &k).unwrap();
        let mut x = vec![0.0; n];
        assert!(s.solve(&b, &mut x).is_err(), "{cfg:?}");
    }
    for cfg in [SolverConfig::cholesky(), SolverConfig::lu()] {
        assert!(build_solver(&cfg, &k).is_err(), "{cfg:?}");
    }
    let m = asm.bilinear(&mesh, forms::mass()).unwrap();
    let mut a = asm.zero_matrix();
    linear_combination_into(&mut a, &[(1.0, &m), (1.0, &k)]).unwrap();
    let mut s = build_solver(&SolverConfig::cg(Preconditioner::Jacobi), &a).unwrap();
    let mut x = vec![0.0; n];
    let info = s.solve(&b, &mut x).unwrap();
    assert!(info.rel_residual < 1e-9, "{info:?}");
}
