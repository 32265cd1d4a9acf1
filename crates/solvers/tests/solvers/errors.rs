//! Every `SolverError` variant, produced by a crafted input.
//!
//! Not crafted: `OutOfMemory` (a failed allocation inside faer) — it needs a matrix too large
//! for the machine.

use motile_solvers::{
    DirectSolver, ImexScheme, ImexStepper, KrylovParams, KrylovSolver, LinearSolver, Method,
    Preconditioner, SolverConfig, SolverError, build_solver,
};

use crate::common::{poisson2d, rel_residual, sparse};

fn swap2() -> motile_solvers::SparseMatrix {
    sparse(2, &[(0, 1, 1.0), (1, 0, 1.0)])
}

#[test]
fn not_converged() {
    let a = poisson2d(16, |_, _| 1.0);
    let b = vec![1.0; 256];
    let p = KrylovParams {
        rel_tol: 1e-12,
        abs_tol: 0.0,
        max_iters: 3,
    };
    for cfg in [
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::gmres(2, Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        let mut s = build_solver(&cfg.with_params(p), &a).unwrap();
        let mut x = vec![0.0; 256];
        match s.solve(&b, &mut x) {
            Err(SolverError::NotConverged {
                iterations,
                residual,
                ..
            }) => {
                assert_eq!(iterations, 3, "{cfg:?}");
                // CG residuals need not decrease monotonically; after 3 steps they are O(1).
                assert!(residual > 1e-3 && residual < 10.0, "{cfg:?}: {residual}");
            }
            other => panic!("{cfg:?}: {other:?}"),
        }
    }
}

/// CG tests its recursively updated residual. On a singular, inconsistent system (the pure
/// Neumann grid Laplacian with `Σb ≠ 0`) that residual can fall to the tolerance while the true
/// one stays above `‖b‖` and `x` grows to ~10¹⁷: motile's CG (m = 10) and faer's (m = 16)
/// used to return such an `x` as `Ok` with the recursive residual (the audit's pure Neumann
/// FE disk: reported 9.9e-11, true 48). The true residual is recomputed at convergence:
/// `NotConverged`, well before the iteration cap, with the true residual.
#[test]
fn cg_on_a_singular_inconsistent_system_is_not_converged() {
    for (m, faer) in [(10, false), (16, true)] {
        let a = crate::common::neumann2d(m);
        let n = m * m;
        let b: Vec<f64> = (0..n).map(|k| 1.0 + (k % m) as f64 / m as f64).collect();
        let mut s = KrylovSolver::new(&SolverConfig::cg(Preconditioner::None), &a).unwrap();
        s.set_faer_cg(faer);
        let mut x = vec![0.0; n];
        match s.solve(&b, &mut x) {
            Err(SolverError::NotConverged {
                method: "cg",
                iterations,
                residual,
            }) => {
                assert!(iterations < 1000, "m = {m}: {iterations}");
                // Worse than x = 0. (At |x| ~ 1e17 the residual b − Ax is itself rounding
                // noise of size ε‖A‖‖x‖, so only its size is checked.)
                assert!(residual > 1.0, "m = {m}: {residual}");
                assert!(rel_residual(&a, &x, &b) > 1.0, "m = {m}");
            }
            other => panic!("m = {m}, faer {faer}: {other:?}"),
        }
    }
}

#[test]
fn breakdown() {
    // BiCGSTAB: r̃ = r₀ = e₁ and A e₁ = e₂, so r̃ · A p = 0 at the first step.
    let mut s = build_solver(&SolverConfig::bicgstab(Preconditioner::None), &swap2()).unwrap();
    let mut x = vec![0.0; 2];
    match s.solve(&[1.0, 0.0], &mut x) {
        Err(SolverError::Breakdown {
            method: "bicgstab",
            iteration,
        }) => assert_eq!(iteration, 1),
        other => panic!("{other:?}"),
    }
    // GMRES on a singular matrix with b in its kernel's complement: A v₁ = 0.
    let a = sparse(2, &[(0, 0, 1.0), (1, 1, 0.0)]);
    let mut s = build_solver(&SolverConfig::gmres(5, Preconditioner::None), &a).unwrap();
    let mut x = vec![0.0; 2];
    match s.solve(&[0.0, 1.0], &mut x) {
        Err(SolverError::Breakdown {
            method: "gmres",
            iteration,
        }) => assert_eq!(iteration, 1),
        other => panic!("{other:?}"),
    }
}

/// GMRES reports a product `A P v` that overflows as `Breakdown` at the step that made it:
/// with every entry of the 3 × 3 matrix `1.5e308` and `b = (1, 1, 1)`, the first Arnoldi vector
/// is `b/√3` and `A v₁ = 1.5e308·√3·(1, 1, 1)` overflows, so the Gram–Schmidt remainder is not
/// finite at Arnoldi step 1 (the residual `b − A·0 = b` was finite).
#[test]
fn gmres_breakdown_on_an_overflowing_product() {
    let big: Vec<(usize, usize, f64)> = (0..9).map(|k| (k / 3, k % 3, 1.5e308)).collect();
    let a = sparse(3, &big);
    let mut s = build_solver(&SolverConfig::gmres(3, Preconditioner::None), &a).unwrap();
    let mut x = vec![0.0; 3];
    match s.solve(&[1.0; 3], &mut x) {
        Err(SolverError::Breakdown {
            method: "gmres",
            iteration,
        }) => assert_eq!(iteration, 1),
        other => panic!("{other:?}"),
    }
}

#[test]
fn dimension_mismatch() {
    let a = poisson2d(3, |_, _| 1.0);
    let mut s = build_solver(&SolverConfig::default(), &a).unwrap();
    let mut x = vec![0.0; 9];
    assert_eq!(
        s.solve(&[1.0; 8], &mut x),
        Err(SolverError::DimensionMismatch {
            what: "rhs",
            expected: 9,
            found: 8
        })
    );
    let mut y = vec![0.0; 10];
    assert_eq!(
        s.solve(&[1.0; 9], &mut y),
        Err(SolverError::DimensionMismatch {
            what: "solution",
            expected: 9,
            found: 10
        })
    );
    let rect = motile_solvers::SparseMatrix::try_new_from_triplets(
        2,
        3,
        &[faer::sparse::Triplet::new(0, 0, 1.0)],
    )
    .unwrap();
    for cfg in [
        SolverConfig::default(),
        SolverConfig::cholesky(),
        SolverConfig::lu(),
    ] {
        assert!(
            matches!(
                build_solver(&cfg, &rect),
                Err(SolverError::DimensionMismatch {
                    expected: 2,
                    found: 3,
                    ..
                })
            ),
            "{cfg:?}"
        );
    }
}

#[test]
fn not_positive_definite() {
    let indefinite = sparse(2, &[(0, 0, 1.0), (0, 1, 2.0), (1, 0, 2.0), (1, 1, 1.0)]);
    assert!(matches!(
        DirectSolver::cholesky(&indefinite),
        Err(SolverError::NotPositiveDefinite {
            context: "cholesky",
            ..
        })
    ));
    assert!(matches!(
        build_solver(&SolverConfig::cg(Preconditioner::Ic0), &indefinite),
        Err(SolverError::NotPositiveDefinite {
            context: "ic(0)",
            index: 1
        })
    ));
    let negative = sparse(2, &[(0, 0, -1.0), (1, 1, -2.0)]);
    let mut s = build_solver(&SolverConfig::cg(Preconditioner::None), &negative).unwrap();
    let mut x = vec![0.0; 2];
    assert!(matches!(
        s.solve(&[1.0, 1.0], &mut x),
        Err(SolverError::NotPositiveDefinite {
            context: "cg",
            index: 1
        })
    ));
}

/// A Cholesky pivot failure names the row of the matrix given, counted from 0 — not the
/// position in faer's fill-reducing (AMD) order, nor faer's 1-based count of the simplicial
/// factor — for the small (simplicial) and the large (supernodal) factor alike.
#[test]
fn cholesky_names_the_row_of_the_non_positive_pivot() {
    for m in [4, 12, 70] {
        let n = m * m;
        for row in [0, n / 3, n - 1] {
            // Diagonally dominant (every other pivot stays positive), with a_rr < 0: the first
            // non-positive pivot is the one of row `row`, wherever AMD puts it.
            let mut a = poisson2d(m, |_, _| 1.0);
            let sym = std::sync::Arc::clone(a.pattern());
            for j in 0..n {
                for p in sym.col_range(j) {
                    if sym.row_idx()[p] as usize == j {
                        a.val_mut()[p] = if j == row { -100.0 } else { 10.0 };
                    }
                }
            }
            let e = DirectSolver::cholesky(&a).err();
            assert!(
                matches!(
                    e,
                    Some(SolverError::NotPositiveDefinite {
                        context: "cholesky",
                        index
                    }) if index == row
                ),
                "{m}x{m} grid, row {row}: {e:?}"
            );
        }
    }
    // A dense pattern: faer's supernodal factor.
    let n = 150;
    for row in [0, 77, n - 1] {
        let mut entries = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let v = match (i == j, i == row) {
                    (true, true) => -1e4,
                    (true, false) => 2.0 * n as f64,
                    _ => 1.0,
                };
                entries.push((i, j, v));
            }
        }
        let e = DirectSolver::cholesky(&sparse(n, &entries)).err();
        assert!(
            matches!(
                e,
                Some(SolverError::NotPositiveDefinite {
                    context: "cholesky",
                    index
                }) if index == row
            ),
            "dense {n}x{n}, row {row}: {e:?}"
        );
    }
}

/// Cholesky reads one triangle and CG assumes symmetry: a non-symmetric matrix is refused, at
/// set-up and at a later update, not solved as the symmetric matrix of its lower triangle.
#[test]
fn not_symmetric() {
    let sym = sparse(2, &[(0, 0, 4.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 5.0)]);
    let unsym = sparse(2, &[(0, 0, 4.0), (0, 1, 3.0), (1, 0, 1.0), (1, 1, 5.0)]);
    let refused = |r: Result<(), SolverError>, what: &str| match r {
        Err(SolverError::NotSymmetric { context, row, col }) => {
            assert_eq!((context, row, col), (what, 1, 0))
        }
        other => panic!("{what}: {other:?}"),
    };
    refused(DirectSolver::cholesky(&unsym).map(|_| ()), "cholesky");
    refused(
        build_solver(&SolverConfig::cg(Preconditioner::Jacobi), &unsym).map(|_| ()),
        "cg",
    );
    for cfg in [
        SolverConfig::cholesky(),
        SolverConfig::cg(Preconditioner::Ic0),
    ] {
        let mut s = build_solver(&cfg, &sym).unwrap();
        let what = if cfg.method == Method::Cg {
            "cg"
        } else {
            "cholesky"
        };
        refused(s.update(&unsym), what);
        // No solve with the refused matrix; a valid update makes the solver usable again.
        let mut x = vec![0.0; 2];
        refused(s.solve(&[5.0, 6.0], &mut x).map(|_| ()), what);
        s.update(&sym).unwrap();
        s.solve(&[5.0, 6.0], &mut x).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-9 && (x[1] - 1.0).abs() < 1e-9,
            "{x:?}"
        );
    }
    // Rounding-size differences pass; the methods for general matrices take the matrix.
    let nearly = sparse(
        2,
        &[(0, 0, 4.0), (0, 1, 1.0 + 1e-15), (1, 0, 1.0), (1, 1, 5.0)],
    );
    assert!(DirectSolver::cholesky(&nearly).is_ok());
    let mut x = vec![0.0; 2];
    for cfg in [
        SolverConfig::lu(),
        SolverConfig::gmres(2, Preconditioner::None),
    ] {
        let mut s = build_solver(&cfg, &unsym).unwrap();
        s.solve(&[7.0, 6.0], &mut x).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12,
            "{x:?}"
        );
    }
}

/// A restart longer than the dimension is full GMRES, not an allocation of its length; one
/// whose basis cannot be allocated is an error, not an abort.
#[test]
fn huge_gmres_restart() {
    let a = poisson2d(4, |_, _| 1.0);
    let b = vec![1.0; 16];
    for restart in [16, 1_000_000_000_000, usize::MAX] {
        let mut s = build_solver(&SolverConfig::gmres(restart, Preconditioner::None), &a).unwrap();
        let mut x = vec![0.0; 16];
        let info = s.solve(&b, &mut x).unwrap();
        assert!(
            info.iterations <= 16 && info.rel_residual < 1e-10,
            "{info:?}"
        );
    }
    // 2^23 × 2^23 basis values: 560 TB, beyond any address space.
    let big = sparse(1 << 23, &[(0, 0, 1.0)]);
    assert!(matches!(
        build_solver(&SolverConfig::gmres(1 << 40, Preconditioner::None), &big),
        Err(SolverError::OutOfMemory { .. })
    ));
}

#[test]
fn singular() {
    // Numerically singular: rank one.
    let rank_one = sparse(2, &[(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0)]);
    let r = DirectSolver::lu(&rank_one).and_then(|mut s| {
        let mut x = vec![0.0; 2];
        s.solve(&[1.0, 2.0], &mut x)
    });
    assert_eq!(r, Err(SolverError::Singular { context: "lu" }));
    // Structurally singular: an empty column.
    let empty_col = sparse(2, &[(0, 0, 1.0), (1, 0, 1.0)]);
    assert_eq!(
        DirectSolver::lu(&empty_col).err(),
        Some(SolverError::Singular { context: "lu" })
    );
}

/// Singular to rounding: the factorisation succeeds with a pivot of rounding size and the
/// solve would return huge numbers (|x| ~ 1e16 before). Cholesky of [[1, 1], [1, 1 + ε]] and
/// LU of [[1,2,3],[4,5,6],[7,8,9]] are refused at factorisation (LU used to be refused only at
/// the solve, by its residual). A badly scaled but well-conditioned matrix is not refused.
#[test]
fn numerically_singular() {
    let n = 10;
    let mut entries = Vec::new();
    for i in 0..n {
        let deg = if i == 0 || i == n - 1 { 1.0 } else { 2.0 };
        entries.push((i, i, deg));
        if i + 1 < n {
            entries.push((i, i + 1, -1.0));
            entries.push((i + 1, i, -1.0));
        }
    }
    // Integer entries: the last pivot is exactly 0, refused as before (naming a row of the
    // matrix, from 0: faer's own count was 10 here).
    let neumann = sparse(n, &entries);
    assert!(matches!(
        DirectSolver::cholesky(&neumann).err(),
        Some(SolverError::NotPositiveDefinite {
            context: "cholesky",
            index
        }) if index < n
    ));
    // [[1, 1], [1, 1 + ε]]: positive definite, but its last pivot is ε (κ ≈ 4/ε).
    let eps = f64::EPSILON;
    let nearly = sparse(
        2,
        &[(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0 + eps)],
    );
    match DirectSolver::cholesky(&nearly).err() {
        Some(SolverError::NumericallySingular {
            context: "cholesky",
            value,
            ..
        }) => assert!(value < 2.0 * eps, "{value}"),
        other => panic!("{other:?}"),
    }
    let mut nine = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            nine.push((i, j, (3 * i + j + 1) as f64));
        }
    }
    match DirectSolver::lu(&sparse(3, &nine)).err() {
        Some(SolverError::NumericallySingular {
            context: "lu",
            value,
            ..
        }) => assert!(value < 3.0 * eps, "{value}"),
        other => panic!("{other:?}"),
    }
    // diag(1e-20, 1): κ = 1e20, but the scaled matrix is the identity.
    let scaled = sparse(2, &[(0, 0, 1e-20), (1, 1, 1.0)]);
    let mut s = DirectSolver::cholesky(&scaled).unwrap();
    let mut x = vec![0.0; 2];
    s.solve(&[1e-20, 2.0], &mut x).unwrap();
    assert!(
        (x[0] - 1.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15,
        "{x:?}"
    );
}

/// The nine-matrix [[1,2,3],[4,5,6],[7,8,9]].
fn nine() -> motile_solvers::SparseMatrix {
    let mut t = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            t.push((i, j, (3 * i + j + 1) as f64));
        }
    }
    sparse(3, &t)
}

/// `11ᵀ + δI` of size n, stored dense: faer factors it supernodally.
fn ones_plus(n: usize, delta: f64) -> motile_solvers::SparseMatrix {
    let mut t = Vec::new();
    for i in 0..n {
        for j in 0..n {
            t.push((i, j, if i == j { 1.0 + delta } else { 1.0 }));
        }
    }
    sparse(n, &t)
}

/// With the residual check off (the models' default), a numerically singular matrix used to
/// give `Ok` and a huge solution for LU (|x| ~ 1e16 for the nine-matrix). It is refused at
/// factorisation now (by its condition estimate), and an exactly zero pivot is `Singular`
/// there. Well-conditioned matrices, however badly scaled by columns, are not refused.
#[test]
fn lu_numerically_singular_with_the_residual_check_off() {
    let eps = f64::EPSILON;
    for check in [false, true] {
        // LU: rounding-size pivot.
        let lu = SolverConfig::lu().with_residual_check(check);
        match build_solver(&lu, &nine()).err() {
            Some(SolverError::NumericallySingular {
                context: "lu",
                what,
                value,
            }) => assert!(
                value < 3.0 * eps && what.contains("condition"),
                "{what}: {value}"
            ),
            other => panic!("check {check}: {other:?}"),
        }
        // LU of [[1, 1], [1, 1 + ε]] (nearly) and of a rank-one matrix (exactly zero pivot).
        let nearly = sparse(
            2,
            &[(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0 + eps)],
        );
        assert!(matches!(
            build_solver(&lu, &nearly).err(),
            Some(SolverError::NumericallySingular { context: "lu", .. })
        ));
        let rank_one = sparse(2, &[(0, 0, 1.0), (0, 1, 2.0), (1, 0, 2.0), (1, 1, 4.0)]);
        assert_eq!(
            build_solver(&lu, &rank_one).err(),
            Some(SolverError::Singular { context: "lu" })
        );
    }
    // Badly scaled, well conditioned: the columns of a Poisson matrix scaled by 1e-100, 1 and
    // 1e100 (partial pivoting, and the test, do not depend on the column scaling), and
    // diag(1e-20, 1).
    let p = poisson2d(8, |x, y| 1.0 + x * y);
    let col = |j: usize| 10f64.powi(100 * ((j % 3) as i32 - 1));
    let mut scaled = p.clone();
    for j in 0..64 {
        for k in p.symbolic().col_range(j) {
            scaled.val_mut()[k] *= col(j);
        }
    }
    let exact: Vec<f64> = (0..64).map(|j| (1.0 + j as f64) / col(j)).collect();
    let mut b = vec![0.0; 64];
    for (j, e) in exact.iter().enumerate() {
        for k in p.symbolic().col_range(j) {
            b[p.symbolic().row_idx()[k] as usize] += scaled.val()[k] * e;
        }
    }
    let mut s = build_solver(&SolverConfig::lu().with_residual_check(false), &scaled).unwrap();
    let mut x = vec![0.0; 64];
    s.solve(&b, &mut x).unwrap();
    for j in 0..64 {
        assert!(
            (x[j] / exact[j] - 1.0).abs() < 1e-12,
            "{j}: {} vs {}",
            x[j],
            exact[j]
        );
    }
    let diag = sparse(2, &[(0, 0, 1e-20), (1, 1, 1.0)]);
    let mut s = build_solver(&SolverConfig::lu().with_residual_check(false), &diag).unwrap();
    let mut x = vec![0.0; 2];
    s.solve(&[1e-20, 2.0], &mut x).unwrap();
    assert!(
        (x[0] - 1.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15,
        "{x:?}"
    );
}

/// A supernodal Cholesky factor (faer's choice for large or dense matrices) is pivot-tested
/// like a simplicial one: before, only the simplicial factor was, and 11ᵀ + δI with
/// δ = 1e-14 factorised and solved to `Ok` with the residual check off.
#[test]
fn supernodal_cholesky_numerically_singular() {
    let eps = f64::EPSILON;
    for check in [false, true] {
        // Supernodal Cholesky: 11ᵀ + δI with δ = 1e-14 < nε has pivots ~δ (κ ~ n/δ).
        let n = 200;
        let a = ones_plus(n, 1e-14);
        let symbolic = faer::sparse::linalg::cholesky::factorize_symbolic_cholesky(
            a.symbolic(),
            faer::Side::Lower,
            faer::sparse::linalg::cholesky::SymmetricOrdering::Amd,
            Default::default(),
        )
        .unwrap();
        assert!(matches!(
            symbolic.raw(),
            faer::sparse::linalg::cholesky::SymbolicCholeskyRaw::Supernodal(_)
        ));
        let chol = SolverConfig::cholesky().with_residual_check(check);
        match build_solver(&chol, &a).err() {
            Some(SolverError::NumericallySingular {
                context: "cholesky",
                value,
                ..
            }) => assert!(value < n as f64 * eps, "{value}"),
            other => panic!("check {check}: {other:?}"),
        }
        // The same matrix with δ = 1 is well conditioned (κ = n + 1) and solves.
        let good = ones_plus(n, 1.0);
        let mut s = build_solver(&chol, &good).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = vec![0.0; n];
        s.solve(&b, &mut x).unwrap();
        assert!(rel_residual(&good, &x, &b) < 1e-14);
    }
}

/// A solve whose solution overflows (a well-conditioned matrix, so no factorisation test
/// refuses it) is an error whether or not the residual is checked, for the simplicial and
/// supernodal Cholesky paths and LU: the O(n) scan of every solution, the last guard behind the
/// factorisation tests.
#[test]
fn a_non_finite_solution_is_an_error() {
    let tiny = sparse(2, &[(0, 0, 1e-300), (1, 1, 1.0)]);
    let mut big = ones_plus(200, 1.0);
    for v in big.val_mut() {
        *v *= 1e-10;
    }
    let mut huge_b = vec![1.0; 200];
    huge_b[0] = f64::MAX;
    for check in [false, true] {
        for cfg in [SolverConfig::cholesky(), SolverConfig::lu()] {
            let cfg = cfg.with_residual_check(check);
            let mut s = build_solver(&cfg, &tiny).unwrap();
            let mut x = vec![0.0; 2];
            let r = s.solve(&[1e300, 1.0], &mut x);
            assert!(matches!(r, Err(SolverError::Singular { .. })), "{r:?}");
            // Supernodal Cholesky and (whichever) LU of the dense 200×200 matrix
            // 1e-10·(11ᵀ + I): A⁻¹b with b_0 = f64::MAX is ~1e10·f64::MAX.
            let mut s = build_solver(&cfg, &big).unwrap();
            let mut x = vec![0.0; 200];
            let r = s.solve(&huge_b, &mut x);
            assert!(matches!(r, Err(SolverError::Singular { .. })), "{r:?}");
        }
    }
}

#[test]
fn zero_pivot() {
    for (pc, context) in [
        (Preconditioner::Jacobi, "jacobi"),
        (Preconditioner::Ssor { omega: 1.0 }, "ssor"),
        (Preconditioner::Ilu0, "ilu(0)"),
    ] {
        assert_eq!(
            build_solver(&SolverConfig::gmres(5, pc), &swap2()).err(),
            Some(SolverError::ZeroPivot { context, row: 0 })
        );
    }
    // ILU(0) pivot cancelling to zero: [[1, 1], [1, 1]].
    let rank_one = sparse(2, &[(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0)]);
    assert_eq!(
        build_solver(&SolverConfig::gmres(5, Preconditioner::Ilu0), &rank_one).err(),
        Some(SolverError::ZeroPivot {
            context: "ilu(0)",
            row: 1
        })
    );
}

#[test]
fn non_finite() {
    let a = poisson2d(3, |_, _| 1.0);
    let mut bad = a.clone();
    bad.val_mut()[4] = f64::NAN;
    for cfg in [
        SolverConfig::default(),
        SolverConfig::cholesky(),
        SolverConfig::lu(),
    ] {
        assert_eq!(
            build_solver(&cfg, &bad).err(),
            Some(SolverError::NonFinite {
                what: "matrix",
                index: 4
            }),
            "{cfg:?}"
        );
        let mut s = build_solver(&cfg, &a).unwrap();
        let mut b = vec![1.0; 9];
        b[7] = f64::INFINITY;
        let mut x = vec![0.0; 9];
        assert_eq!(
            s.solve(&b, &mut x),
            Err(SolverError::NonFinite {
                what: "rhs",
                index: 7
            })
        );
        assert_eq!(
            s.update(&bad),
            Err(SolverError::NonFinite {
                what: "matrix",
                index: 4
            })
        );
    }
    let mut s = build_solver(&SolverConfig::default(), &a).unwrap();
    let mut x = vec![0.0; 9];
    x[2] = f64::NAN;
    assert_eq!(
        s.solve(&[1.0; 9], &mut x),
        Err(SolverError::NonFinite {
            what: "initial guess",
            index: 2
        })
    );
}

#[test]
fn pattern_changed() {
    let a = poisson2d(3, |_, _| 1.0);
    let other = sparse(9, &(0..9).map(|i| (i, i, 1.0)).collect::<Vec<_>>());
    for cfg in [
        SolverConfig::default(),
        SolverConfig::cholesky(),
        SolverConfig::lu(),
    ] {
        let mut s = build_solver(&cfg, &a).unwrap();
        assert_eq!(
            s.update(&other),
            Err(SolverError::PatternChanged { what: "system" })
        );
    }
    assert_eq!(
        ImexStepper::new(
            ImexScheme::Sbdf2,
            0.1,
            &SolverConfig::default(),
            &a,
            &other,
            &[0.0; 9]
        )
        .err(),
        Some(SolverError::PatternChanged { what: "stiffness" })
    );
    let mut st = ImexStepper::new(
        ImexScheme::Sbdf2,
        0.1,
        &SolverConfig::default(),
        &a,
        &a,
        &[0.0; 9],
    )
    .unwrap();
    let mut u = vec![0.0; 9];
    assert_eq!(
        st.step(&other, &a, &mut u, &[0.0; 9]),
        Err(SolverError::PatternChanged { what: "mass" })
    );
}

/// After a failed update no solver solves with its previous matrix, as `LinearSolver::update`
/// documents: Cholesky and LU used to go on solving with the old factor after an update with a
/// NaN or on another pattern (the Krylov solvers already refused). Every solve is an error
/// until an update succeeds, with the old matrix (nothing to refactorise) or a new one; after
/// a failed factorisation the error is the factorisation's.
#[test]
fn a_failed_update_refuses_solves_until_one_succeeds() {
    let a = poisson2d(3, |_, _| 1.0);
    let mut nan = a.clone();
    nan.val_mut()[4] = f64::NAN;
    let other = sparse(9, &(0..9).map(|i| (i, i, 1.0)).collect::<Vec<_>>());
    let mut twice = a.clone();
    for v in twice.val_mut() {
        *v *= 2.0;
    }
    let b = [1.0; 9];
    for cfg in [
        SolverConfig::cholesky(),
        SolverConfig::lu(),
        SolverConfig::cg(Preconditioner::Jacobi),
        SolverConfig::gmres(5, Preconditioner::Jacobi),
        SolverConfig::bicgstab(Preconditioner::Jacobi),
    ] {
        let mut s = build_solver(&cfg, &a).unwrap();
        let mut x_a = vec![0.0; 9];
        s.solve(&b, &mut x_a).unwrap();
        for bad in [&nan, &other] {
            assert!(s.update(bad).is_err(), "{cfg:?}");
            let mut x = vec![0.0; 9];
            assert!(
                matches!(
                    s.solve(&b, &mut x),
                    Err(SolverError::InvalidConfig { reason }) if reason.contains("last update failed")
                ),
                "{cfg:?}"
            );
            // Back to the old matrix.
            s.update(&a).unwrap();
            let mut x = vec![0.0; 9];
            s.solve(&b, &mut x).unwrap();
            assert!(crate::common::rel_err_inf(&x, &x_a) < 1e-8, "{cfg:?}");
            // A failure, then a new matrix.
            assert!(s.update(bad).is_err(), "{cfg:?}");
            s.update(&twice).unwrap();
            s.solve(&b, &mut x).unwrap();
            let half: Vec<f64> = x_a.iter().map(|v| v / 2.0).collect();
            assert!(crate::common::rel_err_inf(&x, &half) < 1e-8, "{cfg:?}");
            s.update(&a).unwrap();
        }
    }
    // A factorisation that fails refuses every solve with its error.
    let mut indefinite = a.clone();
    for v in indefinite.val_mut() {
        *v = -*v;
    }
    let mut s = build_solver(&SolverConfig::cholesky(), &a).unwrap();
    let e = s.update(&indefinite).unwrap_err();
    assert!(
        matches!(e, SolverError::NotPositiveDefinite { .. }),
        "{e:?}"
    );
    let mut x = vec![0.0; 9];
    assert_eq!(s.solve(&b, &mut x), Err(e));
}

#[test]
fn invalid_config() {
    let a = poisson2d(3, |_, _| 1.0);
    let tol = |rel_tol, abs_tol, max_iters| KrylovParams {
        rel_tol,
        abs_tol,
        max_iters,
    };
    let bad = [
        (
            SolverConfig::gmres(0, Preconditioner::None),
            "invalid method.gmres.restart: must be at least 1, got 0",
        ),
        (
            SolverConfig::cg(Preconditioner::Ssor { omega: 2.0 }),
            "invalid precond.ssor.omega: must lie in (0, 2), got 2",
        ),
        (
            SolverConfig::cg(Preconditioner::Jacobi).with_params(tol(-1.0, 0.0, 10)),
            "invalid params.rel_tol: must be finite and non-negative, got -1",
        ),
        (
            SolverConfig::cg(Preconditioner::Jacobi).with_params(tol(1e-8, f64::NAN, 10)),
            "invalid params.abs_tol: must be finite and non-negative, got NaN",
        ),
        (
            SolverConfig::cg(Preconditioner::Jacobi).with_params(tol(0.0, 0.0, 10)),
            "invalid params: rel_tol and abs_tol are both zero (one must be positive)",
        ),
        // An iteration cap of 0 would fail at the first solve: refused at once.
        (
            SolverConfig::cg(Preconditioner::Jacobi).with_params(tol(1e-8, 0.0, 0)),
            "invalid params.max_iters: must be at least 1, got 0",
        ),
        // The direct methods ignore precond and params, but they must be valid all the same.
        (
            SolverConfig::cholesky().with_params(tol(-1.0, 0.0, 10)),
            "invalid params.rel_tol: must be finite and non-negative, got -1",
        ),
        (
            SolverConfig::lu().with_params(tol(1e-8, -1.0, 10)),
            "invalid params.abs_tol: must be finite and non-negative, got -1",
        ),
        (
            SolverConfig {
                precond: Preconditioner::Ssor { omega: 3.0 },
                ..SolverConfig::cholesky()
            },
            "invalid precond.ssor.omega: must lie in (0, 2), got 3",
        ),
    ];
    for (cfg, message) in bad {
        match build_solver(&cfg, &a) {
            Err(e @ SolverError::InvalidParameter { .. }) => {
                assert_eq!(e.to_string(), message, "{cfg:?}")
            }
            Err(e) => panic!("{cfg:?}: {e}"),
            Ok(_) => panic!("{cfg:?} accepted"),
        }
        assert!(cfg.validate().is_err(), "{cfg:?}");
    }
    assert!(matches!(
        motile_solvers::KrylovSolver::new(
            &SolverConfig {
                method: Method::Lu,
                ..Default::default()
            },
            &a
        ),
        Err(SolverError::InvalidConfig { .. })
    ));
    assert!(matches!(
        ImexStepper::new(
            ImexScheme::Cnab,
            0.0,
            &SolverConfig::default(),
            &a,
            &a,
            &[0.0; 9]
        ),
        Err(SolverError::InvalidConfig { .. })
    ));
    // A saved state of another scheme.
    let s1 = ImexStepper::new(
        ImexScheme::Sbdf1,
        0.1,
        &SolverConfig::lu(),
        &a,
        &a,
        &[0.0; 9],
    )
    .unwrap();
    let mut s2 = ImexStepper::new(
        ImexScheme::Sbdf2,
        0.1,
        &SolverConfig::lu(),
        &a,
        &a,
        &[0.0; 9],
    )
    .unwrap();
    let e = s2.restore(&s1.state()).unwrap_err();
    assert!(matches!(e, SolverError::StateMismatch { .. }));
    assert_eq!(
        e.to_string(),
        "the saved state's scheme is sbdf1, this stepper's is sbdf2"
    );
    // A saved state of another time step: both are named, in their shortest exact form.
    let s3 = ImexStepper::new(
        ImexScheme::Sbdf2,
        0.1 + 1e-16,
        &SolverConfig::lu(),
        &a,
        &a,
        &[0.0; 9],
    )
    .unwrap();
    assert_eq!(
        s2.restore(&s3.state()).unwrap_err().to_string(),
        "the saved state's time step is 0.1000000000000001, this stepper's is 0.1"
    );
}

/// Messages are lower case, without a final full stop.
#[test]
fn messages() {
    let e = SolverError::NotConverged {
        method: "cg",
        iterations: 7,
        residual: 0.5,
    };
    assert_eq!(
        e.to_string(),
        "cg did not converge in 7 iterations (relative residual 5e-1)"
    );
}

/// `KrylovSolver::set_params` validates like the configuration does (it used to accept any
/// parameters) and keeps the old ones on error.
#[test]
fn set_params_validates() {
    let a = poisson2d(4, |_, _| 1.0);
    let mut s =
        motile_solvers::KrylovSolver::new(&SolverConfig::cg(Preconditioner::Jacobi), &a).unwrap();
    let old = *s.params();
    let bad = KrylovParams {
        max_iters: 0,
        ..old
    };
    assert!(matches!(
        s.set_params(bad),
        Err(SolverError::InvalidParameter {
            key: "params.max_iters",
            ..
        })
    ));
    assert_eq!(*s.params(), old);
}

/// The Cholesky pivot test divides by the diagonal of `A`: `[[1, −1], [−1, 1 + ε]]` is
/// `diag(1, −1)·[[1, 1], [1, 1 + ε]]·diag(1, −1)`, with the same pivots (1 and ε) and the same
/// condition number (≈ 4/ε), and is refused just the same. (Dividing by a negative
/// off-diagonal entry instead, the pivots were skipped and the matrix factorised.)
#[test]
fn cholesky_refuses_nearly_singular_matrices_whatever_the_signs_of_the_off_diagonal() {
    let eps = f64::EPSILON;
    for s in [1.0, -1.0] {
        let nearly = sparse(2, &[(0, 0, 1.0), (0, 1, s), (1, 0, s), (1, 1, 1.0 + eps)]);
        match DirectSolver::cholesky(&nearly).err() {
            Some(SolverError::NumericallySingular {
                context: "cholesky",
                value,
                ..
            }) => assert!(value < 2.0 * eps, "{s}: {value}"),
            other => panic!("{s}: {other:?}"),
        }
    }
}

/// LU's condition estimate is `‖Â‖₁·‖z‖∞`, a lower bound of `κ₁(Â)` (`Â` the column-scaled
/// matrix), and `‖z‖∞ ≤ ‖Â⁻¹‖₁` alone may be well below `κ₁`. For `A = 11ᵀ + δI` of size
/// n = 100 with δ = 2e-13 (every column's largest entry is 1 + δ, so `Â ≈ A`):
/// `‖A‖₁ = n + δ` and `A⁻¹ = (I − 11ᵀ/(n + δ))/δ`, `‖A⁻¹‖₁ = (2n + δ − 2)/(δ(n + δ)) ≈ 1e13`,
/// so `κ₁ ≈ 1e15`, above `1/(nε) ≈ 4.5e13`: refused, with a reciprocal estimate at least
/// `1/κ₁`. The same matrix with δ = 1 (κ₁ < 2n) factorises and solves.
#[test]
fn lu_condition_estimate_includes_the_norm_of_the_matrix() {
    let n = 100;
    let nf = n as f64;
    let delta = 2e-13;
    let kappa1 = (nf + delta) * (2.0 * nf + delta - 2.0) / (delta * (nf + delta));
    assert!(kappa1 * nf * f64::EPSILON > 10.0, "{kappa1:e}");
    match DirectSolver::lu(&ones_plus(n, delta)).err() {
        Some(SolverError::NumericallySingular {
            context: "lu",
            value,
            ..
        }) => assert!(
            value >= 0.99 / kappa1 && value < nf * f64::EPSILON,
            "{value:e} vs 1/κ₁ = {:e}",
            1.0 / kappa1
        ),
        other => panic!("{other:?}"),
    }
    let good = ones_plus(n, 1.0);
    let mut s = DirectSolver::lu(&good).unwrap();
    let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let mut x = vec![0.0; n];
    s.solve(&b, &mut x).unwrap();
    assert!(rel_residual(&good, &x, &b) < 1e-14);
}

/// The errors of a direct solve name the method: an overflowing solution is
/// `Singular { context: "cholesky" }` or `{ context: "lu" }`, and a residual that cannot be
/// evaluated (`A x` overflowing) is `NumericallySingular { context: "cholesky", .. }`.
#[test]
fn direct_solve_errors_name_the_method() {
    let tiny = sparse(2, &[(0, 0, 1e-300), (1, 1, 1.0)]);
    for check in [false, true] {
        for (mut s, context) in [
            (DirectSolver::cholesky(&tiny).unwrap(), "cholesky"),
            (DirectSolver::lu(&tiny).unwrap(), "lu"),
        ] {
            s = s.with_residual_check(check);
            let mut x = vec![0.0; 2];
            assert_eq!(
                s.solve(&[1e300, 1.0], &mut x),
                Err(SolverError::Singular { context })
            );
        }
    }
    let big = sparse(
        2,
        &[
            (0, 0, 1e300),
            (0, 1, 1e300),
            (1, 0, 1e300),
            (1, 1, 1e300 * (1.0 + 1e-12)),
        ],
    );
    let mut x = vec![0.0; 2];
    let r = DirectSolver::cholesky(&big)
        .unwrap()
        .solve(&[0.0, -1e297], &mut x);
    assert!(
        matches!(
            r,
            Err(SolverError::NumericallySingular {
                context: "cholesky",
                what: "relative residual",
                ..
            })
        ),
        "{r:?}"
    );
}

/// BiCGSTAB's breakdown test is relative to the norms: for `A = [[δ, 1, 0], [−1, 1, 0],
/// [0, 0, 1]]` (κ ≈ 2.6) with δ = ε²/2 and `b = 2e₁`, `r̂ = r₀ = b` and `r̂·A r₀ = 4δ = 2ε²`,
/// negligible against `‖r̂‖‖A r₀‖ ≈ 4` (the test is `≤ ε²‖r̂‖‖v‖`): Breakdown at the first
/// iteration. (Iterating on with `α = ρ/(r̂·v) ≈ 1/δ`, the half-step residual, computed from
/// cancelled digits, met the tolerance while the true residual was ‖b‖: NotConverged.)
#[test]
fn bicgstab_breakdown_is_relative_to_the_norms() {
    let delta = 0.5 * f64::EPSILON * f64::EPSILON;
    let a = sparse(
        3,
        &[
            (0, 0, delta),
            (0, 1, 1.0),
            (1, 0, -1.0),
            (1, 1, 1.0),
            (2, 2, 1.0),
        ],
    );
    let params = KrylovParams {
        rel_tol: 1e-10,
        abs_tol: 0.0,
        max_iters: 50,
    };
    let cfg = SolverConfig::bicgstab(Preconditioner::None).with_params(params);
    let mut s = build_solver(&cfg, &a).unwrap();
    let mut x = vec![0.0; 3];
    match s.solve(&[2.0, 0.0, 0.0], &mut x) {
        Err(SolverError::Breakdown {
            method: "bicgstab",
            iteration,
        }) => assert_eq!(iteration, 1),
        other => panic!("{other:?}"),
    }
}
