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
