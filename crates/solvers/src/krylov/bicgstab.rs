//! BiCGSTAB with right preconditioning (ours; the parent module's docs say why not faer's).
//!
//! van der Vorst's method (Saad, *Iterative Methods for Sparse Linear Systems*, 2nd ed.,
//! Alg. 7.7) on `A P y = b`, `x = P y`, so the residual it monitors, `r = b − A x`, is the
//! unpreconditioned one. Each iteration costs two products with `A` and two applications of
//! `P`; convergence is also tested after the first half-step (`s = r − α v`). The method breaks
//! down when `ρ = r̂·r` or `r̂·v` vanishes relative to the norms of its factors (below
//! `ε²‖r̂‖‖·‖`), or when the stabilisation step gives `ω = 0`: that is reported as
//! [`SolverError::Breakdown`] at once instead of iterating on NaN.

use crate::csr::{dot, norm2};
use crate::{KrylovParams, Result, SolveInfo, SolverError};

const METHOD: &str = "bicgstab";

/// Work vectors of BiCGSTAB, allocated once.
#[derive(Debug, Clone)]
pub(crate) struct Bicgstab {
    r: Vec<f64>,
    r_hat: Vec<f64>,
    p: Vec<f64>,
    v: Vec<f64>,
    p_hat: Vec<f64>,
    s_hat: Vec<f64>,
    t: Vec<f64>,
}

/// Whether `a·b` is negligible against `‖a‖‖b‖` (or not finite).
fn vanishes(ab: f64, na: f64, nb: f64) -> bool {
    !ab.is_finite() || ab.abs() <= f64::EPSILON * f64::EPSILON * na * nb
}

impl Bicgstab {
    pub(crate) fn new(n: usize) -> Self {
        let z = vec![0.0; n];
        Self {
            r: z.clone(),
            r_hat: z.clone(),
            p: z.clone(),
            v: z.clone(),
            p_hat: z.clone(),
            s_hat: z.clone(),
            t: z,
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
        let Self {
            r,
            r_hat,
            p,
            v,
            p_hat,
            s_hat,
            t,
        } = self;
        matvec(x, r);
        for (ri, bi) in r.iter_mut().zip(b) {
            *ri = bi - *ri;
        }
        let mut r_norm = norm2(r);
        if r_norm <= threshold {
            return Ok(SolveInfo {
                iterations: 0,
                rel_residual: r_norm / b_norm,
            });
        }
        r_hat.copy_from_slice(r);
        let r_hat_norm = r_norm;
        let (mut rho_old, mut alpha, mut omega) = (1.0, 1.0, 1.0);
        for it in 1..=params.max_iters {
            let breakdown = || SolverError::Breakdown {
                method: METHOD,
                iteration: it,
            };
            let rho = dot(r_hat, r);
            if vanishes(rho, r_hat_norm, r_norm) {
                return Err(breakdown());
            }
            if it == 1 {
                p.copy_from_slice(r);
            } else {
                let beta = (rho / rho_old) * (alpha / omega);
                for ((pi, ri), vi) in p.iter_mut().zip(r.iter()).zip(v.iter()) {
                    *pi = ri + beta * (*pi - omega * vi);
                }
            }
            p_hat.copy_from_slice(p);
            precond(p_hat);
            matvec(p_hat, v);
            let den = dot(r_hat, v);
            if vanishes(den, r_hat_norm, norm2(v)) {
                return Err(breakdown());
            }
            alpha = rho / den;
            // s = r − α v, stored in r.
            for (ri, vi) in r.iter_mut().zip(v.iter()) {
                *ri -= alpha * vi;
            }
            let s_norm = norm2(r);
            if s_norm <= threshold {
                for (xi, pi) in x.iter_mut().zip(p_hat.iter()) {
                    *xi += alpha * pi;
                }
                return Ok(SolveInfo {
                    iterations: it,
                    rel_residual: s_norm / b_norm,
                });
            }
            s_hat.copy_from_slice(r);
            precond(s_hat);
            matvec(s_hat, t);
            let tt = dot(t, t);
            omega = if tt > 0.0 { dot(t, r) / tt } else { 0.0 };
            if !omega.is_finite() {
                return Err(breakdown());
            }
            for ((xi, pi), si) in x.iter_mut().zip(p_hat.iter()).zip(s_hat.iter()) {
                *xi += alpha * pi + omega * si;
            }
            for (ri, ti) in r.iter_mut().zip(t.iter()) {
                *ri -= omega * ti;
            }
            r_norm = norm2(r);
            if !r_norm.is_finite() {
                return Err(breakdown());
            }
            if r_norm <= threshold {
                return Ok(SolveInfo {
                    iterations: it,
                    rel_residual: r_norm / b_norm,
                });
            }
            if omega == 0.0 {
                return Err(breakdown());
            }
            rho_old = rho;
        }
        Err(SolverError::NotConverged {
            method: METHOD,
            iterations: params.max_iters,
            residual: f64::NAN, // replaced by the true residual by the caller
        })
    }
}
