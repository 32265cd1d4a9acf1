//! Krylov methods against dense solves on random systems (proptest).

use motile_solvers::{
    KrylovParams, LinearSolver, Preconditioner, SolverConfig, SparseMatrix, build_solver,
};
use proptest::prelude::*;

use crate::common::{dense_solve, rel_err_inf, rel_residual, sparse};

const TIGHT: KrylovParams = KrylovParams {
    rel_tol: 1e-12,
    abs_tol: 0.0,
    max_iters: 5000,
};

/// A random sparse matrix of size `n` with off-diagonal density about `density`:
/// symmetric with a dominant positive diagonal (SPD) if `symmetric`, otherwise non-symmetric
/// and row diagonally dominant.
fn random_matrix(
    n: usize,
    vals: &[f64],
    mask: &[f64],
    density: f64,
    symmetric: bool,
) -> SparseMatrix {
    let mut t = Vec::new();
    let mut rowsum = vec![0.0; n];
    let mut k = 0;
    for i in 0..n {
        let lo = if symmetric { i + 1 } else { 0 };
        for j in lo..n {
            if i == j {
                continue;
            }
            let (v, keep) = (vals[k % vals.len()], mask[k % mask.len()]);
            k += 1;
            if keep.abs() < density {
                t.push((i, j, v));
                rowsum[i] += v.abs();
                if symmetric {
                    t.push((j, i, v));
                    rowsum[j] += v.abs();
                }
            }
        }
    }
    for (i, s) in rowsum.iter().enumerate() {
        t.push((i, i, s + 0.5 + vals[i % vals.len()].abs()));
    }
    sparse(n, &t)
}

fn strategy() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (5usize..60).prop_flat_map(|n| {
        (
            Just(n),
            prop::collection::vec(-1.0f64..1.0, 97),
            prop::collection::vec(-1.0f64..1.0, 89),
            prop::collection::vec(-10.0f64..10.0, n),
        )
    })
}

fn check(cfg: SolverConfig, a: &SparseMatrix, b: &[f64], exact: &[f64]) {
    check_solver(cfg, build_solver(&cfg, a).unwrap(), a, b, exact);
    if cfg.method == motile_solvers::Method::Cg {
        // faer's CG loop as well as ours (the default).
        let mut faer_cg = motile_solvers::KrylovSolver::new(&cfg, a).unwrap();
        faer_cg.set_faer_cg(true);
        check_solver(cfg, Box::new(faer_cg), a, b, exact);
    }
}

fn check_solver(
    cfg: SolverConfig,
    mut s: Box<dyn LinearSolver + Send>,
    a: &SparseMatrix,
    b: &[f64],
    exact: &[f64],
) {
    let mut x = vec![0.0; b.len()];
    let info = s.solve(b, &mut x).unwrap();
    let res = rel_residual(a, &x, b);
    assert!(res < 1e-10, "{cfg:?}: residual {res:e}, info {info:?}");
    let err = rel_err_inf(&x, exact);
    assert!(err < 1e-9, "{cfg:?}: error vs dense {err:e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn spd_systems_match_dense((n, vals, mask, b) in strategy()) {
        let a = random_matrix(n, &vals, &mask, 0.3, true);
        let exact = dense_solve(&a, &b);
        let pcs = [
            Preconditioner::None,
            Preconditioner::Jacobi,
            Preconditioner::Ssor { omega: 1.2 },
            Preconditioner::Ic0,
            Preconditioner::Ilu0,
        ];
        for pc in pcs {
            check(SolverConfig::cg(pc).with_params(TIGHT), &a, &b, &exact);
            check(SolverConfig::gmres(20, pc).with_params(TIGHT), &a, &b, &exact);
            check(SolverConfig::bicgstab(pc).with_params(TIGHT), &a, &b, &exact);
        }
        check(SolverConfig::cholesky(), &a, &b, &exact);
        check(SolverConfig::lu(), &a, &b, &exact);
    }

    #[test]
    fn nonsymmetric_systems_match_dense((n, vals, mask, b) in strategy()) {
        let a = random_matrix(n, &vals, &mask, 0.3, false);
        let exact = dense_solve(&a, &b);
        for pc in [
            Preconditioner::None,
            Preconditioner::Jacobi,
            Preconditioner::Ssor { omega: 1.0 },
            Preconditioner::Ilu0,
        ] {
            check(SolverConfig::gmres(10, pc).with_params(TIGHT), &a, &b, &exact);
            check(SolverConfig::bicgstab(pc).with_params(TIGHT), &a, &b, &exact);
        }
        check(SolverConfig::lu(), &a, &b, &exact);
    }
}

/// The initial guess is used: starting from the solution takes 0 iterations, and a good guess
/// takes fewer iterations than zero.
#[test]
fn initial_guess_is_used() {
    let a = crate::common::poisson2d(16, |_, _| 1.0);
    let b = vec![1.0; 256];
    for cfg in [
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::gmres(30, Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        let mut s = build_solver(&cfg, &a).unwrap();
        let mut x = vec![0.0; 256];
        let cold = s.solve(&b, &mut x).unwrap();
        let again = s.solve(&b, &mut x).unwrap();
        assert!(cold.iterations > 10, "{cfg:?}: {cold:?}");
        assert_eq!(again.iterations, 0, "{cfg:?}: {again:?}");
        let mut y: Vec<f64> = x.iter().map(|v| v * (1.0 + 1e-4)).collect();
        let warm = s.solve(&b, &mut y).unwrap();
        assert!(
            warm.iterations < cold.iterations,
            "{cfg:?}: warm {warm:?} cold {cold:?}"
        );
    }
}

/// GMRES with a restart shorter than the iteration count still converges (true-residual
/// restarts), and the residual it reports is the true one.
#[test]
fn gmres_restarts_report_true_residual() {
    let a = crate::common::poisson2d(20, |x, y| 1.0 + 10.0 * x * y);
    let b: Vec<f64> = (0..400).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut s = build_solver(
        &SolverConfig::gmres(5, Preconditioner::None).with_params(TIGHT),
        &a,
    )
    .unwrap();
    let mut x = vec![0.0; 400];
    let info = s.solve(&b, &mut x).unwrap();
    assert!(info.iterations > 5, "{info:?}");
    let res = rel_residual(&a, &x, &b);
    assert!(res <= 1e-12, "{res:e}");
    approx::assert_relative_eq!(info.rel_residual, res, max_relative = 1e-6);
}

/// GMRES stops as soon as the rotated residual estimate meets the tolerance, not only at the
/// end of a cycle: for `A = I + u vᵀ` (8 × 8, `1 + vᵀu ≠ 0`) every Krylov space
/// `span{b, A b, …}` lies in `span{b, u}`, so GMRES(8) is exact after 2 Arnoldi steps (and not
/// after 1, `b` not being an eigenvector) and must report exactly 2 iterations, although the
/// basis vector it has built next is round-off and the cycle has 6 more steps to go.
#[test]
fn gmres_stops_when_the_estimate_converges() {
    let n = 8;
    let u: Vec<f64> = (0..n).map(|i| 0.25 + 0.1 * i as f64).collect();
    let v: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 0.3 } else { -0.2 } * (1.0 + 0.05 * i as f64))
        .collect();
    let mut t = Vec::new();
    for (i, ui) in u.iter().enumerate() {
        for (j, vj) in v.iter().enumerate() {
            t.push((i, j, ui * vj + if i == j { 1.0 } else { 0.0 }));
        }
    }
    let a = sparse(n, &t);
    let b: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.7).sin()).collect();
    let mut s = build_solver(
        &SolverConfig::gmres(n, Preconditioner::None).with_params(TIGHT),
        &a,
    )
    .unwrap();
    let mut x = vec![0.0; n];
    let info = s.solve(&b, &mut x).unwrap();
    assert_eq!(info.iterations, 2, "{info:?}");
    let res = rel_residual(&a, &x, &b);
    assert!(res <= 1e-12, "{res:e}");
}

/// CG (motile's and faer's) and BiCGSTAB stop on a recursively updated residual but report the
/// true one of the returned `x`, recomputed at convergence. The claim behind
/// `TRUE_RESIDUAL_MARGIN` (10): on these systems, solved to `rel_tol` from 1e-8 to 1e-14, the
/// true residual is at most 1.51 times the tolerance, so none is refused. Below the accuracy
/// the conditioning allows (Poisson with a 10⁶ coefficient jump, κ ≈ 10⁹, at `rel_tol`
/// 1e-13) the recursive residual goes on falling while the true one stagnates near 1e-9:
/// `NotConverged` with that residual, long before the iteration cap (before, `Ok` with a
/// residual reported 10⁴ times too small).
#[test]
fn cg_and_bicgstab_report_the_true_residual() {
    let systems = [
        crate::common::poisson2d(32, |_, _| 1.0),
        crate::common::poisson2d(64, |_, _| 1.0),
        crate::common::scaled_plus_identity(&crate::common::poisson2d(64, |_, _| 1.0), 0.01, 1.0),
    ];
    let solvers = |cfg: SolverConfig, a: &SparseMatrix| -> Vec<Box<dyn LinearSolver + Send>> {
        let mut out = vec![build_solver(&cfg, a).unwrap()];
        if cfg.method == motile_solvers::Method::Cg {
            let mut f = motile_solvers::KrylovSolver::new(&cfg, a).unwrap();
            f.set_faer_cg(true);
            out.push(Box::new(f));
        }
        out
    };
    for a in &systems {
        let n = a.nrows();
        let b = crate::common::Lcg(7).vec(n);
        for rel_tol in [1e-8, 1e-10, 1e-12, 1e-13, 1e-14] {
            let params = KrylovParams {
                rel_tol,
                abs_tol: 0.0,
                max_iters: 5000,
            };
            for pc in [
                Preconditioner::None,
                Preconditioner::Jacobi,
                Preconditioner::Ic0,
            ] {
                for cfg in [SolverConfig::cg(pc), SolverConfig::bicgstab(pc)] {
                    let cfg = cfg.with_params(params);
                    for mut s in solvers(cfg, a) {
                        let mut x = vec![0.0; n];
                        let info = s.solve(&b, &mut x).unwrap();
                        let res = rel_residual(a, &x, &b);
                        approx::assert_relative_eq!(info.rel_residual, res, max_relative = 1e-6);
                        assert!(res <= 1.51 * rel_tol, "{cfg:?}: {res:e}");
                    }
                }
            }
        }
    }
    let jump = crate::common::poisson2d(64, |x, y| {
        if (x - 0.5).abs() < 0.25 && (y - 0.5).abs() < 0.25 {
            1e6
        } else {
            1.0
        }
    });
    let b = crate::common::Lcg(7).vec(jump.nrows());
    let params = KrylovParams {
        rel_tol: 1e-13,
        abs_tol: 0.0,
        max_iters: 5000,
    };
    for cfg in [
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        for mut s in solvers(cfg.with_params(params), &jump) {
            let mut x = vec![0.0; jump.nrows()];
            match s.solve(&b, &mut x) {
                Err(motile_solvers::SolverError::NotConverged {
                    iterations,
                    residual,
                    ..
                }) => {
                    assert!(iterations < 1000, "{cfg:?}: {iterations}");
                    assert!(
                        residual > 1e4 * 1e-13 && residual < 1e-7,
                        "{cfg:?}: {residual:e}"
                    );
                    approx::assert_relative_eq!(
                        residual,
                        rel_residual(&jump, &x, &b),
                        max_relative = 1e-3
                    );
                }
                other => panic!("{cfg:?}: {other:?}"),
            }
        }
    }
}

/// A right-hand side of extreme size is solved, not returned as `x = 0`: with `‖b‖²`
/// overflowing (`b·1e160`) the threshold was ∞ and CG and BiCGSTAB returned `x = 0` as `Ok`
/// (GMRES `Breakdown`); with it underflowing (`b·1e-170`) all three took `b` for zero. Every
/// method now returns the solution of the unscaled system times the scale, with its residual
/// and iterations; `abs_tol` keeps its meaning at that scale.
#[test]
fn extreme_right_hand_sides_are_solved() {
    let a =
        crate::common::scaled_plus_identity(&crate::common::poisson2d(16, |_, _| 1.0), 1.0, 1.0);
    let b = crate::common::Lcg(3).vec(256);
    let mut faer_cg =
        motile_solvers::KrylovSolver::new(&SolverConfig::cg(Preconditioner::Jacobi), &a).unwrap();
    faer_cg.set_faer_cg(true);
    let solvers: Vec<(&str, Box<dyn LinearSolver + Send>)> = vec![
        (
            "cg",
            build_solver(&SolverConfig::cg(Preconditioner::Jacobi), &a).unwrap(),
        ),
        ("faer cg", Box::new(faer_cg)),
        (
            "gmres",
            build_solver(&SolverConfig::gmres(30, Preconditioner::Jacobi), &a).unwrap(),
        ),
        (
            "bicgstab",
            build_solver(&SolverConfig::bicgstab(Preconditioner::Jacobi), &a).unwrap(),
        ),
    ];
    for (name, mut s) in solvers {
        let mut x_ref = vec![0.0; 256];
        let reference = s.solve(&b, &mut x_ref).unwrap();
        for scale in [1e300, 1e160, 1e-170, 1e-300] {
            let bs: Vec<f64> = b.iter().map(|v| v * scale).collect();
            let mut x = vec![0.0; 256];
            let info = s
                .solve(&bs, &mut x)
                .unwrap_or_else(|e| panic!("{name} {scale:e}: {e}"));
            assert!(
                info.iterations.abs_diff(reference.iterations) <= 1,
                "{name} {scale:e}: {info:?} vs {reference:?}"
            );
            approx::assert_relative_eq!(
                info.rel_residual,
                reference.rel_residual,
                max_relative = 1e-3
            );
            let unscaled: Vec<f64> = x.iter().map(|v| v / scale).collect();
            assert!(rel_err_inf(&unscaled, &x_ref) < 1e-9, "{name} {scale:e}");
            assert!(rel_residual(&a, &unscaled, &b) < 1e-9, "{name} {scale:e}");
        }
    }
    // ‖b‖ = 1e-170·‖b₀‖ is below abs_tol = 1e-8: x = 0 meets the tolerance as asked.
    let p = KrylovParams {
        rel_tol: 1e-10,
        abs_tol: 1e-8,
        max_iters: 100,
    };
    let mut s = build_solver(&SolverConfig::cg(Preconditioner::Jacobi).with_params(p), &a).unwrap();
    let tiny: Vec<f64> = b.iter().map(|v| v * 1e-170).collect();
    let mut x = vec![0.0; 256];
    let info = s.solve(&tiny, &mut x).unwrap();
    assert_eq!((info.iterations, info.rel_residual), (0, 1.0));
}

/// `update` with new values on the same pattern changes the solution accordingly.
#[test]
fn update_takes_new_values() {
    let a = crate::common::poisson2d(10, |_, _| 1.0);
    let mut a2 = a.clone();
    for v in a2.val_mut() {
        *v *= 2.0;
    }
    let b = vec![1.0; 100];
    let mut s = build_solver(
        &SolverConfig::cg(Preconditioner::Ic0).with_params(TIGHT),
        &a,
    )
    .unwrap();
    let mut x = vec![0.0; 100];
    s.solve(&b, &mut x).unwrap();
    s.update(&a2).unwrap();
    let mut y = vec![0.0; 100];
    s.solve(&b, &mut y).unwrap();
    for (p, q) in x.iter().zip(&y) {
        approx::assert_relative_eq!(*p, 2.0 * q, max_relative = 1e-9);
    }
}

/// motile's own CG loop and faer's take the same number of iterations (to ±1, round-off) and
/// agree on the solution.
#[test]
fn native_cg_matches_faer_cg() {
    let a = crate::common::poisson2d(32, |x, y| 1.0 + 5.0 * x * y);
    let b: Vec<f64> = (0..1024).map(|i| (i as f64 * 0.3).sin()).collect();
    for pc in [
        Preconditioner::None,
        Preconditioner::Jacobi,
        Preconditioner::Ic0,
    ] {
        let cfg = SolverConfig::cg(pc).with_params(TIGHT);
        let mut faer_cg = motile_solvers::KrylovSolver::new(&cfg, &a).unwrap();
        faer_cg.set_faer_cg(true);
        let mut ours = motile_solvers::KrylovSolver::new(&cfg, &a).unwrap();
        let (mut x, mut y) = (vec![0.0; 1024], vec![0.0; 1024]);
        let i1 = faer_cg.solve(&b, &mut x).unwrap();
        let i2 = ours.solve(&b, &mut y).unwrap();
        assert!(
            i1.iterations.abs_diff(i2.iterations) <= 1,
            "{pc:?}: {i1:?} vs {i2:?}"
        );
        assert!(rel_err_inf(&x, &y) < 1e-9, "{pc:?}");
    }
}

/// faer's CG is given the parameters it is asked for: `max_iters` (a solve that needs more is
/// `NotConverged` after exactly that many iterations, like ours), `abs_tol` (a loose absolute
/// tolerance stops it early, with the true residual within it, like ours), and an initial
/// guess (the solution of a previous solve takes 0 iterations).
#[test]
fn faer_cg_honours_the_parameters() {
    let a = crate::common::poisson2d(24, |x, y| 1.0 + x * y);
    let n = a.nrows();
    let b = crate::common::Lcg(11).vec(n);
    let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let solver = |params: KrylovParams, faer: bool| {
        let cfg = SolverConfig::cg(Preconditioner::Jacobi).with_params(params);
        let mut s = motile_solvers::KrylovSolver::new(&cfg, &a).unwrap();
        s.set_faer_cg(faer);
        s
    };
    for faer in [false, true] {
        let capped = KrylovParams {
            max_iters: 7,
            ..TIGHT
        };
        let mut x = vec![0.0; n];
        match solver(capped, faer).solve(&b, &mut x) {
            Err(motile_solvers::SolverError::NotConverged { iterations, .. }) => {
                assert_eq!(iterations, 7, "faer {faer}");
            }
            other => panic!("faer {faer}: {other:?}"),
        }
        let mut x = vec![0.0; n];
        let tight = solver(TIGHT, faer).solve(&b, &mut x).unwrap();
        let again = solver(TIGHT, faer).solve(&b, &mut x).unwrap();
        assert_eq!(again.iterations, 0, "faer {faer}: {again:?}");
        let loose = KrylovParams {
            abs_tol: 1e-3 * bn,
            ..TIGHT
        };
        let mut y = vec![0.0; n];
        let early = solver(loose, faer).solve(&b, &mut y).unwrap();
        assert!(
            early.iterations < tight.iterations / 2,
            "faer {faer}: {early:?} vs {tight:?}"
        );
        let abs = rel_residual(&a, &y, &b) * bn;
        assert!(abs <= 1e-3 * bn, "faer {faer}: {abs:e}");
    }
}

/// faer's CG reports a non-positive curvature `pᵀAp ≤ 0` at the same (1-based) iteration as
/// ours: the first on a negative definite matrix, the second on `diag(1, −1/4)` from `(1, 1)`
/// (`pᵀAp = 3/4` first).
#[test]
fn faer_cg_reports_indefiniteness_at_the_same_iteration() {
    for (a, want) in [
        (sparse(2, &[(0, 0, -1.0), (1, 1, -2.0)]), 1),
        (sparse(2, &[(0, 0, 1.0), (1, 1, -0.25)]), 2),
    ] {
        for faer in [false, true] {
            let mut s =
                motile_solvers::KrylovSolver::new(&SolverConfig::cg(Preconditioner::None), &a)
                    .unwrap();
            s.set_faer_cg(faer);
            let mut x = vec![0.0; 2];
            match s.solve(&[1.0, 1.0], &mut x) {
                Err(motile_solvers::SolverError::NotPositiveDefinite {
                    context: "cg",
                    index,
                }) => assert_eq!(index, want, "faer {faer}"),
                other => panic!("faer {faer}: {other:?}"),
            }
        }
    }
}

/// The check of the true residual at convergence is invariant under scaling `b`: the system
/// that CG and BiCGSTAB cannot solve to 1e-13 (Poisson with a 10⁶ jump, true residual
/// stagnating near 1e-9) is refused with the same relative residual for `b`, `10⁴·b` and
/// `10⁻⁴·b` (no rescaling happens at these sizes), and the same solve to 1e-8 is accepted.
#[test]
fn the_true_residual_check_does_not_depend_on_the_scale_of_b() {
    let jump = crate::common::poisson2d(64, |x, y| {
        if (x - 0.5).abs() < 0.25 && (y - 0.5).abs() < 0.25 {
            1e6
        } else {
            1.0
        }
    });
    let n = jump.nrows();
    let b0 = crate::common::Lcg(7).vec(n);
    for cfg in [
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        for scale in [1.0, 1e4, 1e-4] {
            let b: Vec<f64> = b0.iter().map(|v| v * scale).collect();
            let strict = KrylovParams {
                rel_tol: 1e-13,
                abs_tol: 0.0,
                max_iters: 5000,
            };
            let mut s = build_solver(&cfg.with_params(strict), &jump).unwrap();
            let mut x = vec![0.0; n];
            match s.solve(&b, &mut x) {
                Err(motile_solvers::SolverError::NotConverged { residual, .. }) => {
                    assert!(residual > 1e-12 && residual < 1e-7, "{scale}: {residual:e}");
                }
                other => panic!("{cfg:?} {scale}: {other:?}"),
            }
            let mild = KrylovParams {
                rel_tol: 1e-8,
                ..strict
            };
            let mut s = build_solver(&cfg.with_params(mild), &jump).unwrap();
            let mut x = vec![0.0; n];
            let info = s.solve(&b, &mut x).unwrap();
            assert!(info.rel_residual <= 1.51e-8, "{cfg:?} {scale}: {info:?}");
        }
    }
}

/// A right-hand side of extreme size keeps its initial guess: re-solving from the solution
/// takes 0 iterations at `b·1e160` and `b·1e-170` as at `b` (the guess is scaled with `b`,
/// not dropped).
#[test]
fn extreme_right_hand_sides_use_the_initial_guess() {
    let a =
        crate::common::scaled_plus_identity(&crate::common::poisson2d(16, |_, _| 1.0), 1.0, 1.0);
    let b0 = crate::common::Lcg(3).vec(256);
    for cfg in [
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::gmres(30, Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        for scale in [1.0, 1e160, 1e-170] {
            let b: Vec<f64> = b0.iter().map(|v| v * scale).collect();
            let mut s = build_solver(&cfg.with_params(TIGHT), &a).unwrap();
            let mut x = vec![0.0; 256];
            let cold = s.solve(&b, &mut x).unwrap();
            let again = s.solve(&b, &mut x).unwrap();
            assert!(cold.iterations > 5, "{cfg:?} {scale:e}: {cold:?}");
            assert_eq!(again.iterations, 0, "{cfg:?} {scale:e}: {again:?}");
        }
    }
}

/// A solution too large to represent once scaled back (`A = 10⁻²⁵⁰ I`, `b = 10¹⁰⁰`: the scaled
/// system is solved, `x = 10³⁵⁰` is not a double) is `Breakdown`, not `Ok` with infinities.
#[test]
fn a_solution_that_overflows_when_scaled_back_is_a_breakdown() {
    let a = sparse(3, &[(0, 0, 1e-250), (1, 1, 1e-250), (2, 2, 1e-250)]);
    let b = [1e100, 2e100, 3e100];
    for cfg in [
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::gmres(10, Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        let mut s = build_solver(&cfg, &a).unwrap();
        let mut x = vec![0.0; 3];
        let e = s.solve(&b, &mut x);
        assert!(
            matches!(e, Err(motile_solvers::SolverError::Breakdown { .. })),
            "{cfg:?}: {e:?}"
        );
    }
}

/// The accessors report the configuration the solver was built with (not the defaults).
#[test]
fn accessors_report_the_configuration() {
    let a = crate::common::poisson2d(4, |_, _| 1.0);
    let params = KrylovParams {
        rel_tol: 1e-7,
        abs_tol: 1e-9,
        max_iters: 77,
    };
    for pc in [
        Preconditioner::Jacobi,
        Preconditioner::Ic0,
        Preconditioner::None,
    ] {
        let cfg = SolverConfig::cg(pc).with_params(params);
        let s = motile_solvers::KrylovSolver::new(&cfg, &a).unwrap();
        assert_eq!(s.preconditioner(), pc);
        assert_eq!(*s.params(), params);
    }
}

/// An initial guess that already meets the tolerance: 0 iterations, and the residual reported
/// is the true relative residual `‖b − A x₀‖/‖b‖` of that guess (‖b‖ = 16 here, so a residual
/// scaled the wrong way is off by 256).
#[test]
fn a_converged_initial_guess_reports_its_true_residual() {
    let a = crate::common::poisson2d(16, |_, _| 1.0);
    let b = vec![1.0; 256];
    let exact = dense_solve(&a, &b);
    let guess: Vec<f64> = exact.iter().map(|v| v * (1.0 + 1e-12)).collect();
    let want = rel_residual(&a, &guess, &b);
    assert!(want > 1e-13 && want < 1e-11, "{want:e}");
    for cfg in [
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::gmres(30, Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        let mut s = build_solver(&cfg, &a).unwrap();
        let mut x = guess.clone();
        let info = s.solve(&b, &mut x).unwrap();
        assert_eq!(info.iterations, 0, "{cfg:?}");
        assert_eq!(x, guess, "{cfg:?}");
        approx::assert_relative_eq!(info.rel_residual, want, max_relative = 1e-6);
    }
}
