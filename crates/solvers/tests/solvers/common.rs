//! Matrix builders and dense reference solves shared by the tests.

use faer::Mat;
use faer::prelude::*;
use faer::sparse::Triplet;
use motile_solvers::SparseMatrix;

/// `scale · a + shift · I` on the pattern of `a` (which must store its diagonal): a mass-like
/// matrix sharing the stiffness matrix's pattern, as the IMEX stepper requires.
pub fn scaled_plus_identity(a: &SparseMatrix, scale: f64, shift: f64) -> SparseMatrix {
    let mut m = a.clone();
    let sym = a.symbolic();
    for j in 0..a.ncols() {
        for p in sym.col_range(j) {
            let diag = if sym.row_idx()[p] as usize == j {
                shift
            } else {
                0.0
            };
            m.val_mut()[p] = scale * a.val()[p] + diag;
        }
    }
    m
}

/// A sparse matrix from `(row, col, value)` triplets (duplicates summed).
pub fn sparse(n: usize, entries: &[(usize, usize, f64)]) -> SparseMatrix {
    let t: Vec<_> = entries
        .iter()
        .map(|&(i, j, v)| Triplet::new(i, j, v))
        .collect();
    SparseMatrix::try_new_from_triplets(n, n, &t).unwrap()
}

/// The 5-point finite-difference operator `−∇·(a∇u)` on an `m × m` grid of the unit square,
/// Dirichlet boundary, unscaled (`h²` times the operator). The face coefficient is the mean
/// of the two node values of `coef`; `coef = 1` gives the classic `4, −1` stencil.
pub fn poisson2d(m: usize, coef: impl Fn(f64, f64) -> f64) -> SparseMatrix {
    let h = 1.0 / (m + 1) as f64;
    let id = |i: usize, j: usize| i + m * j;
    let c = |i: isize, j: isize| coef((i + 1) as f64 * h, (j + 1) as f64 * h);
    let mut t = Vec::new();
    for j in 0..m {
        for i in 0..m {
            let (ii, jj) = (i as isize, j as isize);
            let mut diag = 0.0;
            for (di, dj) in [(-1isize, 0isize), (1, 0), (0, -1), (0, 1)] {
                let (ni, nj) = (ii + di, jj + dj);
                let face = 0.5 * (c(ii, jj) + c(ni, nj));
                diag += face;
                if ni >= 0 && nj >= 0 && (ni as usize) < m && (nj as usize) < m {
                    t.push((id(i, j), id(ni as usize, nj as usize), -face));
                }
            }
            t.push((id(i, j), id(i, j), diag));
        }
    }
    sparse(m * m, &t)
}

/// The pure Neumann 5-point graph Laplacian on an `m × m` grid (each row: the number of
/// neighbours on the diagonal, −1 for each neighbour): symmetric positive semi-definite,
/// singular, its kernel the constants.
pub fn neumann2d(m: usize) -> SparseMatrix {
    let id = |i: usize, j: usize| i + m * j;
    let mut t = Vec::new();
    for j in 0..m {
        for i in 0..m {
            let mut diag = 0.0;
            for (di, dj) in [(-1isize, 0isize), (1, 0), (0, -1), (0, 1)] {
                let (ni, nj) = (i as isize + di, j as isize + dj);
                if ni >= 0 && nj >= 0 && (ni as usize) < m && (nj as usize) < m {
                    t.push((id(i, j), id(ni as usize, nj as usize), -1.0));
                    diag += 1.0;
                }
            }
            t.push((id(i, j), id(i, j), diag));
        }
    }
    sparse(m * m, &t)
}

/// A deterministic pseudo-random sequence in [−1, 1) (64-bit LCG, fixed seed).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    pub fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
}

/// The dense copy of `a`.
pub fn dense(a: &SparseMatrix) -> Mat<f64> {
    let mut d = Mat::<f64>::zeros(a.nrows(), a.ncols());
    let sym = a.symbolic();
    for j in 0..a.ncols() {
        let r = sym.col_range(j);
        for (&i, &v) in sym.row_idx()[r.clone()].iter().zip(&a.val()[r]) {
            d[(i as usize, j)] += v;
        }
    }
    d
}

/// `A⁻¹ b` by a dense LU with partial pivoting (faer).
pub fn dense_solve(a: &SparseMatrix, b: &[f64]) -> Vec<f64> {
    let d = dense(a);
    let rhs = Mat::<f64>::from_fn(b.len(), 1, |i, _| b[i]);
    let x = d.partial_piv_lu().solve(&rhs);
    (0..b.len()).map(|i| x[(i, 0)]).collect()
}

/// `y = A x`.
pub fn matvec(a: &SparseMatrix, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a.nrows()];
    let sym = a.symbolic();
    for (j, &xj) in x.iter().enumerate() {
        let r = sym.col_range(j);
        for (&i, &v) in sym.row_idx()[r.clone()].iter().zip(&a.val()[r]) {
            y[i as usize] += v * xj;
        }
    }
    y
}

/// `‖x − y‖∞ / max(‖y‖∞, 1e-300)`.
pub fn rel_err_inf(x: &[f64], y: &[f64]) -> f64 {
    let d = x
        .iter()
        .zip(y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let s = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
    d / s.max(1e-300)
}

/// `‖b − A x‖₂ / ‖b‖₂`.
pub fn rel_residual(a: &SparseMatrix, x: &[f64], b: &[f64]) -> f64 {
    let ax = matvec(a, x);
    let r: f64 = ax
        .iter()
        .zip(b)
        .map(|(p, q)| (q - p) * (q - p))
        .sum::<f64>()
        .sqrt();
    r / b.iter().map(|v| v * v).sum::<f64>().sqrt()
}
