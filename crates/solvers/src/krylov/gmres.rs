//! Restarted GMRES(m) with right preconditioning (ours: faer has none).
//!
//! With `P ≈ A⁻¹`, each cycle minimises `‖b − A(x₀ + P V_j y)‖₂` over the Krylov space
//! `V_j = span{r₀, A P r₀, …, (A P)^{j−1} r₀}`, `r₀ = b − A x₀`, built by the Arnoldi process with
//! modified Gram–Schmidt; the small least-squares problem is reduced by Givens rotations
//! (Saad, *Iterative Methods for Sparse Linear Systems*, 2nd ed., Alg. 6.9 and §9.3.2). Right
//! preconditioning keeps the minimised residual the true residual of the unpreconditioned
//! system, so the tolerance means the same as for the other methods.
//!
//! A cycle ends after `m` Arnoldi steps, when the rotated residual estimate `|g_{j+1}|` meets
//! the tolerance, or on a lucky breakdown (`h_{j+1,j} = 0`: the solution lies in the space).
//! At every restart the **true residual** `b − A x` is recomputed; only it decides convergence,
//! so round-off in the estimate never reports a false success. Iterations count Arnoldi steps
//! (one matrix–vector product and one preconditioner application each).

use crate::csr::{dot, norm2};
use crate::{KrylovParams, Result, SolveInfo, SolverError};

/// Work arrays of GMRES(m), allocated once for a dimension and restart length.
#[derive(Debug, Clone)]
pub(crate) struct Gmres {
    n: usize,
    m: usize,
    /// Krylov basis, `m + 1` vectors of length `n`, one after the other.
    v: Vec<f64>,
    /// Hessenberg matrix, column-major `(m + 1) × m`.
    h: Vec<f64>,
    cs: Vec<f64>,
    sn: Vec<f64>,
    g: Vec<f64>,
    y: Vec<f64>,
    w: Vec<f64>,
    z: Vec<f64>,
}

impl Gmres {
    /// Work arrays for dimension `n` and restart length `m`, taken as `min(m, n)` (at least 1):
    /// a Krylov space of a dimension-`n` system has at most `n` dimensions, so GMRES(m) with
    /// `m ≥ n` is full GMRES either way.
    ///
    /// # Errors
    /// [`SolverError::OutOfMemory`] if the basis (`n·(m + 1)` values) or the Hessenberg matrix
    /// (`(m + 1)·m`) cannot be allocated.
    pub(crate) fn new(n: usize, m: usize) -> Result<Self> {
        let m = m.min(n).max(1);
        let oom = || SolverError::OutOfMemory {
            context: "gmres basis",
        };
        let zeros = |len: Option<usize>| -> Result<Vec<f64>> {
            let len = len.ok_or_else(oom)?;
            let mut v = Vec::new();
            v.try_reserve_exact(len).map_err(|_| oom())?;
            v.resize(len, 0.0);
            Ok(v)
        };
        Ok(Self {
            n,
            m,
            v: zeros(n.checked_mul(m + 1))?,
            h: zeros(m.checked_mul(m + 1))?,
            cs: vec![0.0; m],
            sn: vec![0.0; m],
            g: vec![0.0; m + 1],
            y: vec![0.0; m],
            w: vec![0.0; n],
            z: vec![0.0; n],
        })
    }

    /// Solves `A x = b` from the initial guess in `x`; `matvec(x, y)` sets `y = A x` and
    /// `precond(x)` sets `x ← P x`.
    pub(crate) fn solve(
        &mut self,
        matvec: impl Fn(&[f64], &mut [f64]),
        precond: impl Fn(&mut [f64]),
        params: &KrylovParams,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveInfo> {
        const METHOD: &str = "gmres";
        let (n, m) = (self.n, self.m);
        let b_norm = norm2(b);
        if b_norm == 0.0 {
            x.fill(0.0);
            return Ok(SolveInfo {
                iterations: 0,
                rel_residual: 0.0,
            });
        }
        let threshold = params.abs_tol.max(params.rel_tol * b_norm);
        let mut iterations = 0;
        loop {
            // True residual at the restart.
            let (v0, _) = self.v.split_at_mut(n);
            matvec(x, v0);
            for (vi, bi) in v0.iter_mut().zip(b) {
                *vi = bi - *vi;
            }
            let beta = norm2(v0);
            if !beta.is_finite() {
                return Err(SolverError::Breakdown {
                    method: METHOD,
                    iteration: iterations,
                });
            }
            if beta <= threshold {
                return Ok(SolveInfo {
                    iterations,
                    rel_residual: beta / b_norm,
                });
            }
            if iterations >= params.max_iters {
                return Err(SolverError::NotConverged {
                    method: METHOD,
                    iterations,
                    residual: beta / b_norm,
                });
            }
            for vi in v0.iter_mut() {
                *vi /= beta;
            }
            self.g.fill(0.0);
            self.g[0] = beta;
            let mut k = 0; // Arnoldi steps in this cycle
            while k < m && iterations < params.max_iters {
                let j = k;
                // w = A P v_j
                self.z.copy_from_slice(&self.v[j * n..(j + 1) * n]);
                precond(&mut self.z);
                matvec(&self.z, &mut self.w);
                // Modified Gram–Schmidt.
                let hj = &mut self.h[j * (m + 1)..(j + 1) * (m + 1)];
                for (i, hij) in hj.iter_mut().enumerate().take(j + 1) {
                    let vi = &self.v[i * n..(i + 1) * n];
                    let c = dot(&self.w, vi);
                    *hij = c;
                    for (wk, vk) in self.w.iter_mut().zip(vi) {
                        *wk -= c * vk;
                    }
                }
                let h_next = norm2(&self.w);
                if !h_next.is_finite() {
                    return Err(SolverError::Breakdown {
                        method: METHOD,
                        iteration: iterations + 1,
                    });
                }
                hj[j + 1] = h_next;
                if h_next > 0.0 {
                    let vn = &mut self.v[(j + 1) * n..(j + 2) * n];
                    for (vk, wk) in vn.iter_mut().zip(&self.w) {
                        *vk = wk / h_next;
                    }
                }
                // Apply the previous rotations to column j, then make a new one.
                for i in 0..j {
                    let (a, c) = (hj[i], hj[i + 1]);
                    hj[i] = self.cs[i] * a + self.sn[i] * c;
                    hj[i + 1] = -self.sn[i] * a + self.cs[i] * c;
                }
                let (a, c) = (hj[j], hj[j + 1]);
                let r = a.hypot(c);
                if r == 0.0 || !r.is_finite() {
                    // The projected matrix is singular: A P is singular on the Krylov space.
                    return Err(SolverError::Breakdown {
                        method: METHOD,
                        iteration: iterations + 1,
                    });
                }
                self.cs[j] = a / r;
                self.sn[j] = c / r;
                hj[j] = r;
                hj[j + 1] = 0.0;
                self.g[j + 1] = -self.sn[j] * self.g[j];
                self.g[j] *= self.cs[j];
                iterations += 1;
                k += 1;
                if self.g[j + 1].abs() <= threshold || h_next == 0.0 {
                    break;
                }
            }
            // y = H⁻¹ g (upper triangular k × k), u = V y, x += P u.
            for i in (0..k).rev() {
                let mut s = self.g[i];
                for l in i + 1..k {
                    s -= self.h[l * (m + 1) + i] * self.y[l];
                }
                self.y[i] = s / self.h[i * (m + 1) + i];
            }
            self.z.fill(0.0);
            for (l, &yl) in self.y.iter().enumerate().take(k) {
                for (zi, vi) in self.z.iter_mut().zip(&self.v[l * n..(l + 1) * n]) {
                    *zi += yl * vi;
                }
            }
            precond(&mut self.z);
            for (xi, zi) in x.iter_mut().zip(&self.z) {
                *xi += zi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without restarts GMRES terminates in at most n steps (here a 4×4 non-symmetric matrix).
    #[test]
    fn full_gmres_terminates_in_n_steps() {
        let a = [
            [4.0, 1.0, 0.0, 2.0],
            [0.5, 3.0, 1.0, 0.0],
            [0.0, -1.0, 5.0, 1.0],
            [1.0, 0.0, 0.0, 2.0],
        ];
        let matvec = |x: &[f64], y: &mut [f64]| {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = (0..4).map(|j| a[i][j] * x[j]).sum();
            }
        };
        let b = [1.0, 2.0, 3.0, 4.0];
        let mut x = [0.0; 4];
        let params = KrylovParams {
            rel_tol: 1e-13,
            abs_tol: 0.0,
            max_iters: 100,
        };
        let info = Gmres::new(4, 10)
            .unwrap()
            .solve(matvec, |_| {}, &params, &b, &mut x)
            .unwrap();
        assert!(info.iterations <= 4, "{info:?}");
        let mut r = [0.0; 4];
        matvec(&x, &mut r);
        for (ri, bi) in r.iter().zip(&b) {
            approx::assert_relative_eq!(*ri, *bi, epsilon = 1e-12);
        }
    }
}
