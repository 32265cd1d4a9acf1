//! Dirichlet conditions on an assembled system, by symmetric elimination.

use motile_sparse::SparseMatrix;

use crate::error::{FemError, Result};

/// Imposes `u_i = values[i]` on every dof `i` with `fixed[i]`, on the assembled system
/// `A u = b`, keeping `A`'s pattern and symmetry (deal.II's
/// `MatrixTools::apply_boundary_values` with column elimination).
///
/// For every fixed dof `i` with value `g_i`: `b_j −= a_ji g_i` for every free `j`; row and
/// column `i` of `A` become zero except the diagonal, which keeps its value `a_ii` (so the
/// scaling of the matrix is unchanged; an `a_ii` that is zero or not finite is replaced by 1);
/// and `b_i = a_ii g_i`. The free dofs then satisfy `A_ff u_f = b_f − A_fc g_c`, and a
/// symmetric positive definite `A_ff` gives a symmetric positive definite system, for CG or
/// Cholesky. Apply it after all other contributions (boundary terms included), on a matrix and
/// vector of their own: `A`'s values are changed, so assemble into a fresh matrix (or a copy)
/// when the unconstrained one is needed again.
///
/// Dofs are those of the assembler: for a scalar space `fixed` can be
/// [`QuadMesh::boundary_vertex_flags`](motile_mesh::QuadMesh::boundary_vertex_flags); for a
/// vector space dof `2·node + c` is component `c` of `node`. `values` is read only at fixed
/// dofs (a NaN elsewhere is ignored).
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `A` is square and `b`, `fixed` and `values` have one entry
/// per row; [`FemError::InvalidDirichlet`] for a fixed dof whose value is not finite or whose
/// column stores no diagonal entry. `A` and `b` are then unchanged.
///
/// # Examples
/// `−Δu = 0` on the unit square with `u = x` on the boundary: the solution is `x` (Q1 is exact).
/// ```
/// use motile_fem::{Assembler, apply_dirichlet, faer, forms};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 4, 4)?;
/// let mut asm = Assembler::scalar(&mesh)?;
/// let mut a = asm.bilinear(&mesh, forms::laplace())?;
/// let mut b = asm.zero_vector();
/// let g: Vec<f64> = mesh.vertices().iter().map(|p| p.x).collect();
/// apply_dirichlet(&mut a, &mut b, mesh.boundary_vertex_flags(), &g)?;
/// let llt = a.as_ref().sp_cholesky(faer::Side::Lower)?;
/// let mut u = b.clone();
/// faer::linalg::solvers::SolveCore::solve_in_place_with_conj(
///     &llt, faer::Conj::No, faer::MatMut::from_column_major_slice_mut(&mut u, b.len(), 1));
/// assert!(u.iter().zip(&g).all(|(u, x)| (u - x).abs() < 1e-12));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn apply_dirichlet(
    a: &mut SparseMatrix,
    b: &mut [f64],
    fixed: &[bool],
    values: &[f64],
) -> Result<()> {
    let n = a.nrows();
    for (what, found) in [
        ("matrix columns", a.ncols()),
        ("right-hand side", b.len()),
        ("Dirichlet flags", fixed.len()),
        ("Dirichlet values", values.len()),
    ] {
        if found != n {
            return Err(FemError::LengthMismatch {
                what,
                found,
                expected: n,
            });
        }
    }
    let pattern = std::sync::Arc::clone(a.pattern());
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    let col = |j: usize| col_ptr[j] as usize..col_ptr[j + 1] as usize;
    // Every check before anything changes.
    for j in (0..n).filter(|&j| fixed[j]) {
        if !values[j].is_finite() {
            return Err(FemError::InvalidDirichlet {
                dof: j,
                reason: format!("its value {} is not finite", values[j]),
            });
        }
        if !col(j).any(|k| row_idx[k] as usize == j) {
            return Err(FemError::InvalidDirichlet {
                dof: j,
                reason: "its column stores no diagonal entry".into(),
            });
        }
    }
    let val = a.val_mut();
    // The known values move to the right-hand side of the free rows.
    for j in (0..n).filter(|&j| fixed[j]) {
        for k in col(j) {
            let i = row_idx[k] as usize;
            if !fixed[i] {
                b[i] -= val[k] * values[j];
            }
        }
    }
    for j in 0..n {
        for k in col(j) {
            let i = row_idx[k] as usize;
            if i == j && fixed[j] {
                let d = val[k];
                let d = if d != 0.0 && d.is_finite() { d } else { 1.0 };
                val[k] = d;
                b[j] = d * values[j];
            } else if fixed[i] || fixed[j] {
                val[k] = 0.0;
            }
        }
    }
    Ok(())
}
