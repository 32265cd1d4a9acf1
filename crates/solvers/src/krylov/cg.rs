//! motile's own preconditioned CG loop, the default (crate-internal; the parent module's docs
//! say why not faer's).
//!
//! Hestenes–Stiefel PCG (Saad, Alg. 9.1) with the updates of `x`, `r` and `‖r‖²` fused into one
//! pass over memory.

use crate::csr::{dot, norm2};
use crate::{KrylovParams, Result, SolveInfo, SolverError};

const METHOD: &str = "cg";

/// Work vectors of CG, allocated once.
#[derive(Debug, Clone)]
pub(crate) struct Cg {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
}

impl Cg {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
        }
    }

    /// Solves `A x = b` from the initial guess in `x`.
    pub(crate) fn solve(
        &mut self,
        matvec: impl Fn(&[f64], &mut [f64]),
        precond: impl Fn(&mut [f64]),
        params: &KrylovParams,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveInfo> {
        let b_norm = norm2(b);
        if b_norm == 0.0 {
            x.fill(0.0);
            return Ok(SolveInfo {
                iterations: 0,
                rel_residual: 0.0,
            });
        }
        let threshold = params.abs_tol.max(params.rel_tol * b_norm);
        let Self { r, z, p, q } = self;
        matvec(x, r);
        for (ri, bi) in r.iter_mut().zip(b) {
            *ri = bi - *ri;
        }
        let r_norm = norm2(r);
        if r_norm <= threshold {
            return Ok(SolveInfo {
                iterations: 0,
                rel_residual: r_norm / b_norm,
            });
        }
        z.copy_from_slice(r);
        precond(z);
        p.copy_from_slice(z);
        let mut rz = dot(r, z);
        for it in 1..=params.max_iters {
            matvec(p, q);
            let pq = dot(p, q);
            if pq.is_nan() || pq <= 0.0 {
                return Err(SolverError::NotPositiveDefinite {
                    context: METHOD,
                    index: it,
                });
            }
            let alpha = rz / pq;
            let mut rr = 0.0;
            for (((xi, ri), pi), qi) in x.iter_mut().zip(r.iter_mut()).zip(p.iter()).zip(q.iter()) {
                *xi += alpha * pi;
                *ri -= alpha * qi;
                rr += *ri * *ri;
            }
            let r_norm = rr.sqrt();
            if !r_norm.is_finite() {
                return Err(SolverError::Breakdown {
                    method: METHOD,
                    iteration: it,
                });
            }
            if r_norm <= threshold {
                return Ok(SolveInfo {
                    iterations: it,
                    rel_residual: r_norm / b_norm,
                });
            }
            z.copy_from_slice(r);
            precond(z);
            let rz_new = dot(r, z);
            let beta = rz_new / rz;
            rz = rz_new;
            for (pi, zi) in p.iter_mut().zip(z.iter()) {
                *pi = zi + beta * *pi;
            }
        }
        Err(SolverError::NotConverged {
            method: METHOD,
            iterations: params.max_iters,
            residual: f64::NAN, // replaced by the true residual by the caller
        })
    }
}
