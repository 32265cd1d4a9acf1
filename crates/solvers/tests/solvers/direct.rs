//! Sparse direct solvers: accuracy and reuse of the factorisation.

use motile_solvers::{DirectSolver, LinearSolver};

use crate::common::{dense_solve, poisson2d, rel_err_inf, rel_residual};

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
