//! Shared helpers: meshes, a sparse direct solve, dense conversion.

use faer::linalg::solvers::SolveCore;
use motile_fem::SparseMatrix;
use motile_mesh::{Point2, QuadMesh, Vector2, rectangle};

/// The unit square `nx × nx`, with interior nodes moved by the smooth map
/// `x + 0.07·(sin 2πx sin πy, sin πx sin 2πy)` so that no cell is a parallelogram.
pub fn distorted_square(n: usize) -> QuadMesh {
    let mut mesh = rectangle([0.0, 0.0], [1.0, 1.0], n, n).unwrap();
    let tau = std::f64::consts::TAU;
    let pi = std::f64::consts::PI;
    let d: Vec<Vector2<f64>> = mesh
        .vertices()
        .iter()
        .map(|p| {
            0.07 * Vector2::new(
                (tau * p.x).sin() * (pi * p.y).sin(),
                (pi * p.x).sin() * (tau * p.y).sin(),
            )
        })
        .collect();
    mesh.displace(&d).unwrap();
    mesh.reset_reference();
    mesh
}

/// Solves `a x = b` with faer's sparse LU.
pub fn solve(a: &SparseMatrix, b: &[f64]) -> Vec<f64> {
    let lu = a.as_ref().sp_lu().unwrap();
    let mut x = b.to_vec();
    let n = x.len();
    lu.solve_in_place_with_conj(
        faer::Conj::No,
        faer::MatMut::from_column_major_slice_mut(&mut x, n, 1),
    );
    x
}

/// `a x`.
pub fn matvec(a: &SparseMatrix, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; a.nrows()];
    for (j, &xj) in x.iter().enumerate() {
        for k in a.symbolic().col_range(j) {
            y[a.symbolic().row_idx()[k] as usize] += a.val()[k] * xj;
        }
    }
    y
}

/// Dense copy of `a`.
pub fn dense(a: &SparseMatrix) -> nalgebra::DMatrix<f64> {
    let mut d = nalgebra::DMatrix::zeros(a.nrows(), a.ncols());
    for j in 0..a.ncols() {
        for k in a.symbolic().col_range(j) {
            d[(a.symbolic().row_idx()[k] as usize, j)] += a.val()[k];
        }
    }
    d
}

/// Bit patterns of a value array, for exact comparisons.
pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A node field from a function of the current coordinates.
pub fn nodal(mesh: &QuadMesh, f: impl Fn(Point2<f64>) -> f64) -> Vec<f64> {
    mesh.vertices().iter().map(|&p| f(p)).collect()
}
