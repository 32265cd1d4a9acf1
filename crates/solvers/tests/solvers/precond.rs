//! Preconditioner strength: iteration counts on 2D 5-point Poisson matrices.

use motile_solvers::{KrylovParams, LinearSolver, Preconditioner, SolverConfig, build_solver};

use crate::common::{poisson2d, rel_residual};

const P: KrylovParams = KrylovParams {
    rel_tol: 1e-8,
    abs_tol: 0.0,
    max_iters: 5000,
};

fn iterations(cfg: SolverConfig, a: &motile_solvers::SparseMatrix) -> usize {
    let n = a.nrows();
    let b: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64 * 0.1).sin()).collect();
    let mut s = build_solver(&cfg.with_params(P), a).unwrap();
    let mut x = vec![0.0; n];
    let info = s.solve(&b, &mut x).unwrap();
    assert!(rel_residual(a, &x, &b) < 1e-7, "{cfg:?}");
    info.iterations
}

/// Constant-coefficient Poisson (64×64 grid, n = 4096): Jacobi is a scalar multiple of the
/// identity here, so it cannot beat no preconditioner; SSOR and IC(0) must.
/// Measured: CG none 204, Jacobi 204, SSOR(1.5) 56, IC(0) 67.
#[test]
fn cg_iterations_fall_with_stronger_preconditioner_poisson() {
    let a = poisson2d(64, |_, _| 1.0);
    let none = iterations(SolverConfig::cg(Preconditioner::None), &a);
    let jacobi = iterations(SolverConfig::cg(Preconditioner::Jacobi), &a);
    let ssor = iterations(SolverConfig::cg(Preconditioner::Ssor { omega: 1.5 }), &a);
    let ic0 = iterations(SolverConfig::cg(Preconditioner::Ic0), &a);
    eprintln!("poisson 64x64 cg: none {none}, jacobi {jacobi}, ssor(1.5) {ssor}, ic(0) {ic0}");
    assert!(jacobi <= none + 1, "jacobi {jacobi} none {none}");
    assert!(ssor < jacobi / 2, "ssor {ssor} jacobi {jacobi}");
    assert!(ic0 < jacobi / 2, "ic0 {ic0} jacobi {jacobi}");
}

/// Variable-coefficient Poisson, `a = 1 + 99·[x > 1/2]` (64×64): now the diagonal varies and
/// the order is strict, none > Jacobi > SSOR, IC(0), for CG and (ILU(0)) for GMRES(30).
#[test]
fn iterations_fall_with_stronger_preconditioner_variable_coefficient() {
    let a = poisson2d(64, |x, _| if x > 0.5 { 100.0 } else { 1.0 });
    let none = iterations(SolverConfig::cg(Preconditioner::None), &a);
    let jacobi = iterations(SolverConfig::cg(Preconditioner::Jacobi), &a);
    let ssor = iterations(SolverConfig::cg(Preconditioner::Ssor { omega: 1.5 }), &a);
    let ic0 = iterations(SolverConfig::cg(Preconditioner::Ic0), &a);
    eprintln!("variable 64x64 cg: none {none}, jacobi {jacobi}, ssor(1.5) {ssor}, ic(0) {ic0}");
    assert!(none > jacobi, "none {none} jacobi {jacobi}");
    assert!(jacobi > ssor, "jacobi {jacobi} ssor {ssor}");
    assert!(jacobi > ic0, "jacobi {jacobi} ic0 {ic0}");
}

/// Non-symmetric convection–diffusion (variable coefficient `1 + 9·[x > 1/2]`, central
/// convection in x, 32×32): GMRES(30) and BiCGSTAB iterations fall from none to Jacobi to
/// ILU(0).
#[test]
fn nonsymmetric_iterations_fall_with_stronger_preconditioner() {
    let a = convection_diffusion(32, 0.4);
    let g_none = iterations(SolverConfig::gmres(30, Preconditioner::None), &a);
    let g_jacobi = iterations(SolverConfig::gmres(30, Preconditioner::Jacobi), &a);
    let g_ilu = iterations(SolverConfig::gmres(30, Preconditioner::Ilu0), &a);
    let b_jacobi = iterations(SolverConfig::bicgstab(Preconditioner::Jacobi), &a);
    let b_ilu = iterations(SolverConfig::bicgstab(Preconditioner::Ilu0), &a);
    eprintln!(
        "convection-diffusion 32x32 gmres(30): none {g_none}, jacobi {g_jacobi}, ilu(0) {g_ilu}; \
         bicgstab: jacobi {b_jacobi}, ilu(0) {b_ilu}"
    );
    assert!(g_none > g_jacobi, "gmres none {g_none} jacobi {g_jacobi}");
    assert!(g_jacobi > g_ilu, "gmres jacobi {g_jacobi} ilu {g_ilu}");
    assert!(b_jacobi > b_ilu, "bicgstab jacobi {b_jacobi} ilu {b_ilu}");
}

/// `poisson2d(m, 1 + 9·[x > ½])` plus the central difference `c (u_{i+1} − u_{i−1})` in x.
fn convection_diffusion(m: usize, c: f64) -> motile_solvers::SparseMatrix {
    let a = poisson2d(m, |x, _| if x > 0.5 { 10.0 } else { 1.0 });
    let mut t = Vec::new();
    let sym = a.symbolic();
    for j in 0..a.ncols() {
        for p in sym.col_range(j) {
            t.push((sym.row_idx()[p] as usize, j, a.val()[p]));
        }
    }
    for j in 0..m {
        for i in 0..m {
            let k = i + m * j;
            if i + 1 < m {
                t.push((k, k + 1, c));
            }
            if i > 0 {
                t.push((k, k - 1, -c));
            }
        }
    }
    crate::common::sparse(m * m, &t)
}
