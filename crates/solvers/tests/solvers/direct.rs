//! Sparse direct solvers: accuracy and reuse of the factorisation.

use motile_solvers::{DirectSolver, LinearSolver};

use crate::common::{dense_solve, poisson2d, rel_err_inf, rel_residual, sparse};

/// Cholesky and LU agree with a dense solve on a variable-coefficient Poisson matrix.
#[test]
fn cholesky_and_lu_match_dense() {
    let a = poisson2d(12, |x, y| 1.0 + x + 2.0 * y);
    let b: Vec<f64> = (0..144).map(|i| (i as f64).cos()).collect();
    let exact = dense_solve(&a, &b);
    for mut s in [
        DirectSolver::cholesky(&a).unwrap(),
        DirectSolver::lu(&a).unwrap(),
    ] {
        let mut x = vec![0.0; 144];
        let info = s.solve(&b, &mut x).unwrap();
        assert_eq!(info.iterations, 0);
        assert!(info.rel_residual < 1e-14, "{info:?}");
        assert!(rel_err_inf(&x, &exact) < 1e-12);
    }
}

/// The residual check works at any scale of `b`: with `b·1e160` its norm overflowed (the
/// relative residual came out 0 or NaN) and with `b·1e-170` it underflowed to 0 (taken for a
/// zero right-hand side), and whatever came out passed the limit. And a residual that cannot
/// be evaluated — `A x` overflowing for a matrix of size 1e300 — is refused, not passed as NaN.
#[test]
fn the_residual_check_works_at_any_scale() {
    use motile_solvers::SolverError;
    let a = poisson2d(12, |x, y| 1.0 + x + 2.0 * y);
    let b: Vec<f64> = (0..144).map(|i| (i as f64).cos()).collect();
    for mut s in [
        DirectSolver::cholesky(&a).unwrap(),
        DirectSolver::lu(&a).unwrap(),
    ] {
        let mut x = vec![0.0; 144];
        let reference = s.solve(&b, &mut x).unwrap().rel_residual;
        for scale in [1e300, 1e160, 1e-170, 1e-300] {
            let bs: Vec<f64> = b.iter().map(|v| v * scale).collect();
            let info = s.solve(&bs, &mut x).unwrap();
            assert!(
                info.rel_residual > 0.0 && info.rel_residual < 1e-14,
                "{scale:e}: {info:?}"
            );
            assert!(info.rel_residual < 10.0 * reference, "{scale:e}: {info:?}");
        }
    }
    // A = 1e300·[[1, 1], [1, 1 + 1e-12]] (κ ≈ 4e12, not refused by the factorisation tests),
    // x = [1e9, −1e9], b = A x = [0, −1e297]: Cholesky's substitutions (L of size 1e150) are
    // finite, but A x overflows. (LU's back substitution with U, of A's size, overflows as the
    // product does: `Singular`.)
    let big = sparse(
        2,
        &[
            (0, 0, 1e300),
            (0, 1, 1e300),
            (1, 0, 1e300),
            (1, 1, 1e300 * (1.0 + 1e-12)),
        ],
    );
    let b = [0.0, -1e297];
    {
        let mut s = DirectSolver::cholesky(&big).unwrap();
        let mut x = vec![0.0; 2];
        match s.solve(&b, &mut x) {
            Err(SolverError::NumericallySingular {
                what: "relative residual",
                value,
                ..
            }) => assert!(value.is_nan(), "{value}"),
            other => panic!("{other:?}"),
        }
        // With the check off the (finite) solution is returned.
        let mut s = s.with_residual_check(false);
        s.solve(&b, &mut x).unwrap();
        assert!(
            (x[0] / 1e9 - 1.0).abs() < 1e-3 && (x[1] / 1e9 + 1.0).abs() < 1e-3,
            "{x:?}"
        );
    }
}

/// With the residual check off the solution is the same, bit for bit, and the residual is
/// reported as not computed (NaN); `SolverConfig::check_residual` reaches the built solver, and
/// a configuration without the key keeps the check on.
#[test]
fn residual_check_can_be_turned_off() {
    use motile_solvers::{SolverConfig, build_solver};
    let a = poisson2d(12, |x, y| 1.0 + x * y);
    let b: Vec<f64> = (0..144).map(|i| (0.3 * i as f64).sin()).collect();
    for on in [SolverConfig::cholesky(), SolverConfig::lu()] {
        let off = on.with_residual_check(false);
        let (mut x_on, mut x_off) = (vec![0.0; 144], vec![0.0; 144]);
        let info_on = build_solver(&on, &a).unwrap().solve(&b, &mut x_on).unwrap();
        let info_off = build_solver(&off, &a)
            .unwrap()
            .solve(&b, &mut x_off)
            .unwrap();
        assert!(info_on.rel_residual < 1e-14, "{info_on:?}");
        assert!(info_off.rel_residual.is_nan(), "{info_off:?}");
        assert!(
            x_on.iter()
                .zip(&x_off)
                .all(|(p, q)| p.to_bits() == q.to_bits())
        );
        assert!(rel_residual(&a, &x_off, &b) < 1e-14);
    }
    let mut direct = DirectSolver::cholesky(&a)
        .unwrap()
        .with_residual_check(false);
    let mut x = vec![0.0; 144];
    assert!(direct.solve(&b, &mut x).unwrap().rel_residual.is_nan());
    let parsed: SolverConfig = serde_json::from_str(r#"{"method": "cholesky"}"#).unwrap();
    assert!(parsed.check_residual);
    let parsed: SolverConfig =
        serde_json::from_str(r#"{"method": "cholesky", "check_residual": false}"#).unwrap();
    assert!(!parsed.check_residual);
}

/// `update` with bitwise identical values keeps the factorisation; new values refactorise
/// (reusing the symbolic analysis) and give the new solution.
#[test]
fn factorisation_reused_while_values_unchanged() {
    let a = poisson2d(10, |_, _| 1.0);
    let b = vec![1.0; 100];
    let mut s = DirectSolver::cholesky(&a).unwrap();
    assert_eq!(s.factorizations(), 1);
    for _ in 0..5 {
        s.update(&a.clone()).unwrap();
    }
    assert_eq!(s.factorizations(), 1);
    let mut a2 = a.clone();
    for v in a2.val_mut() {
        *v *= 3.0;
    }
    s.update(&a2).unwrap();
    assert_eq!(s.factorizations(), 2);
    let mut x = vec![0.0; 100];
    s.solve(&b, &mut x).unwrap();
    assert!(rel_residual(&a2, &x, &b) < 1e-14);
    s.update(&a2).unwrap();
    assert_eq!(s.factorizations(), 2);
}

/// The single-right-hand-side simplicial solve of `DirectSolver` equals faer's own sparse
/// Cholesky solve (same factor, different loops) on a 3600-unknown Poisson matrix.
#[test]
fn simplicial_fast_path_equals_faers_solve() {
    let a = poisson2d(60, |x, y| 1.0 + x * y);
    let n = a.nrows();
    let b: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
    let mut s = DirectSolver::cholesky(&a).unwrap();
    let mut x = vec![0.0; n];
    s.solve(&b, &mut x).unwrap();
    let llt = a.as_ref().sp_cholesky(faer::Side::Lower).unwrap();
    let mut y = faer::Mat::<f64>::from_fn(n, 1, |i, _| b[i]);
    faer::linalg::solvers::SolveCore::solve_in_place_with_conj(&llt, faer::Conj::No, y.as_mut());
    let scale = y.col(0).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..n {
        assert!(
            (x[i] - y[(i, 0)]).abs() <= 1e-13 * scale,
            "{i}: {} vs {}",
            x[i],
            y[(i, 0)]
        );
    }
}

/// The fill of `L`: AMD eliminates a path (a tridiagonal matrix) without fill, `2n − 1`
/// entries; a dense matrix has the full triangle; LU reports none.
#[test]
fn factor_entries_count_the_stored_factor() {
    let n = 50;
    let mut t = Vec::new();
    for i in 0..n {
        t.push((i, i, 2.0));
        if i > 0 {
            t.push((i, i - 1, -1.0));
            t.push((i - 1, i, -1.0));
        }
    }
    let tri = sparse(n, &t);
    assert_eq!(
        DirectSolver::cholesky(&tri).unwrap().factor_entries(),
        Some(2 * n - 1)
    );
    let dense: Vec<_> = (0..5)
        .flat_map(|i| (0..5).map(move |j| (i, j, if i == j { 10.0 } else { 1.0 })))
        .collect();
    let d = DirectSolver::cholesky(&sparse(5, &dense)).unwrap();
    assert_eq!(d.factor_entries(), Some(15));
    assert_eq!(DirectSolver::lu(&tri).unwrap().factor_entries(), None);
}

/// The `Debug` form names the method, the dimension, the stored entries and the
/// factorisations counted.
#[test]
fn debug_names_method_size_and_factorisations() {
    let a = sparse(2, &[(0, 0, 2.0), (0, 1, -1.0), (1, 0, -1.0), (1, 1, 2.0)]);
    let mut s = DirectSolver::cholesky(&a).unwrap();
    let mut a2 = a.clone();
    a2.val_mut()[0] = 3.0;
    s.update(&a2).unwrap();
    let d = format!("{s:?}");
    assert!(d.starts_with("DirectSolver"), "{d}");
    for part in ["\"cholesky\"", "n: 2", "nnz: 4", "factorizations: 2"] {
        assert!(d.contains(part), "{part} in {d}");
    }
    let d = format!("{:?}", DirectSolver::lu(&a).unwrap());
    for part in ["\"lu\"", "n: 2", "factorizations: 1"] {
        assert!(d.contains(part), "{part} in {d}");
    }
}
