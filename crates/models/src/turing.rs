//! Turing (diffusion-driven) instability of two-species reaction–diffusion systems, and the
//! discrete test that validates a finite-element scheme against it.
//!
//! # Linear stability (thesis §3.2.2, (3.2.10)–(3.2.26))
//! For `u_t = d_u Δu + F(u, v)`, `v_t = d_v Δv + G(u, v)` with zero-flux boundaries, let
//! `(u*, v*)` be a homogeneous steady state, `J = ∂(F, G)/∂(u, v)` there and `D = diag(d_u, d_v)`.
//! A perturbation `c e^{λt} w_k(x)`, where `−Δw_k = k² w_k` with `∂_n w_k = 0`, grows at the rate
//! `λ(k²)`, an eigenvalue of `J − k² D`, i.e. a root of the dispersion relation (3.2.20)–(3.2.22)
//!
//! ```text
//! λ² + β(k²) λ + h(k²) = 0,   β(k²) = (d_u + d_v) k² − tr J,
//!                             h(k²) = d_u d_v k⁴ − (d_v J₁₁ + d_u J₂₂) k² + det J.
//! ```
//! (The thesis prints `λ² + b(k²) + c(k²) = 0`; the `λ` multiplying `b` is missing there. With the
//! thesis' `J = γ(f_u f_v; g_u g_v)` and `d_u = 1`, `d_v = d` these are (3.2.21)–(3.2.22).)
//!
//! The steady state is a Turing instability when it is stable without diffusion (3.2.25),
//! `tr J < 0` and `det J > 0`, and unstable with it (3.2.26): `h` has a negative minimum over
//! `k² > 0`, i.e. `κ = d_v J₁₁ + d_u J₂₂ > 0` and `κ² − 4 d_u d_v det J > 0`. Then `Re λ > 0`
//! exactly on the band `k₁² < k² < k₂²` between the roots `k²_{1,2} = (κ ∓ √(κ² − 4 d_u d_v det J))
//! / (2 d_u d_v)` of `h`, and the fastest-growing `k²` is where `∂λ/∂k² = 0`: from
//! `(2λ + β) λ' + β' λ + h' = 0` this is `λ = −h'/β'`, which substituted into the dispersion
//! relation gives the quadratic (with `s = d_u + d_v`, `p = d_u d_v`, `q = k²`)
//!
//! ```text
//! p(4p − s²) q² + 2p(s tr J − 2κ) q + (κ² − s κ tr J + s² det J) = 0,
//! ```
//! whose root inside the band is returned by [`TuringAnalysis::fastest_growing`].
//!
//! For Schnakenberg with the thesis' `a = 0.1`, `b = 0.9`, `d = 10`: `(u*, v*) = (1, 0.9)`,
//! `J = γ(0.8, 1; −1.8, −1)`, the band is exactly `(γ/5, γ/2)` — `(5.8, 14.5)` for `γ = 29` and
//! `(20, 50)` for `γ = 100` — and the fastest mode is at `k² ≈ 0.31854 γ`. (The thesis quotes no
//! band; these values are derived here and checked in the tests.)
//!
//! # The 2-SBDF scheme on one mode
//! The scheme of the Schnakenberg model (3.2.39)–(3.2.40), linearised about the steady state,
//! is `(3M + 2τ d_s A) ζ_s^{n+1} = M(4ζ_s^n − ζ_s^{n−1}) + 2τ M Σ_r J_{sr}(2ζ_r^n − ζ_r^{n−1})`
//! for the species `s`, with mass `M` and stiffness `A`. If `A x = k_h² M x`, a solution
//! `ζ^n = c^n ⊗ x` stays in the mode and its amplitudes `c^n ∈ ℝ²` obey
//! `(3I + 2τ k_h² D) c^{n+1} = (4I + 4τJ) c^n − (I + 2τJ) c^{n−1}`. With `c^n = ρ^n c` this is the
//! quadratic matrix polynomial (the characteristic polynomial of the scheme, degree 4 in `ρ`)
//!
//! ```text
//! det[ ρ² (3I + 2τ k_h² D) − ρ (4I + 4τJ) + (I + 2τJ) ] = 0,
//! ```
//! the eigenvalues of the companion matrix `[[P⁻¹(4I + 4τJ), −P⁻¹(I + 2τJ)], [I, 0]]`,
//! `P = 3I + 2τ k_h² D`. The discrete growth rate of the mode is `ln|ρ_max|/τ`
//! ([`TuringAnalysis::sbdf2_growth_rate`]). Two roots approximate `e^{λτ}` for the two `λ(k_h²)`;
//! the other two are the parasitic roots of BDF2 (`≈ 1/3` for small `τ`). Expanding the scheme
//! about `μ = λ` gives `F(μ) = (1 + μτ)(μI − J + K) + τ² μ²(μ/6 + (K + J)/2) + O(τ³)` with
//! `K = k_h² D`, so the rate error is second order,
//!
//! ```text
//! λ_h − λ = −τ² λ² (2λ/3 + wᵀKv / wᵀv) + O(τ³)
//! ```
//! with `v`, `w` the right and left eigenvectors of `J − K` for `λ`
//! ([`TuringAnalysis::sbdf2_leading_error`]).
//!
//! # The discrete test (SPEC §5.2)
//! [`discrete`]: the Neumann eigenpairs of the discrete Laplacian `A x = k_h² M x`; runs of the
//! 2-SBDF scheme (one 1-SBDF start) on the linearised system from `ε x`; the measured growth rate
//! compared with `λ(k_h²)` and with `ln|ρ_max|/τ`. [`spectrum`]: the exact Neumann eigenvalues of
//! the unit square and the disk (zeros of `J_m'`).

pub mod discrete;
pub mod spectrum;

use nalgebra::{Matrix2, Matrix4, Vector2};
use serde::Serialize;

use crate::error::{ModelError, Result};
use crate::kinetics::Reaction;

/// A complex number `re + i·im` (the roots of the dispersion relation may be complex).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// `re + i·im`.
    pub const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    /// A real number.
    pub const fn real(re: f64) -> Self {
        Self { re, im: 0.0 }
    }

    /// The modulus `|z|`.
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    /// The principal argument in `(−π, π]`.
    pub fn arg(self) -> f64 {
        self.im.atan2(self.re)
    }

    /// The principal logarithm `ln|z| + i arg z`.
    pub fn ln(self) -> Self {
        Self::new(self.abs().ln(), self.arg())
    }

    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }

    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }

    fn scale(self, s: f64) -> Self {
        Self::new(self.re * s, self.im * s)
    }

    fn div(self, o: Self) -> Self {
        let n = o.re * o.re + o.im * o.im;
        Self::new(
            (self.re * o.re + self.im * o.im) / n,
            (self.im * o.re - self.re * o.im) / n,
        )
    }
}

/// Finds a homogeneous steady state: the closed form of the kinetics if it has one, else
/// Newton's method from `guess`.
///
/// Newton is damped by halving the step until `‖F‖_∞` decreases (at most 30 halvings); it stops
/// when `‖F‖_∞ ≤ 1e-13 (1 + ‖J‖_∞ ‖u‖_∞)`, at most 100 iterations. A trial point where a
/// component of `F` is NaN (outside the kinetics' domain, e.g. `ln u` at `u < 0`) is never
/// accepted.
///
/// # Errors
/// [`ModelError::SteadyStateNotFound`] if Newton does not converge (or reaches a non-finite
/// iterate), with `iterations: 0` if the guess is not finite or `F` is not finite there;
/// [`ModelError::SingularJacobian`] if a Newton system is singular.
pub fn steady_state<const S: usize, R: Reaction<S>>(
    kinetics: &R,
    guess: [f64; S],
) -> Result<[f64; S]> {
    if let Some(u) = kinetics.homogeneous_steady_state() {
        return Ok(u);
    }
    newton_steady_state(kinetics, guess)
}

/// Newton's method for `F(u) = 0` from `guess`, ignoring any closed form (see [`steady_state`]).
///
/// # Errors
/// As [`steady_state`].
pub fn newton_steady_state<const S: usize, R: Reaction<S>>(
    kinetics: &R,
    guess: [f64; S],
) -> Result<[f64; S]> {
    const MAX_ITERS: usize = 100;
    // The max-norm, NaN if any entry is (`f64::max` alone drops a NaN, so `F = (NaN, 0)`
    // would pass for converged).
    let norm = |f: &[f64; S]| {
        f.iter().fold(0.0_f64, |m, x| {
            if m.is_nan() || x.is_nan() {
                f64::NAN
            } else {
                m.max(x.abs())
            }
        })
    };
    let mut u = guess;
    let mut f = kinetics.react(u);
    let mut res = norm(&f);
    if !res.is_finite() || u.iter().any(|x| !x.is_finite()) {
        // A guess outside the domain of F: there is nothing to descend from.
        return Err(ModelError::SteadyStateNotFound {
            iterations: 0,
            residual: res,
        });
    }
    for iteration in 0..MAX_ITERS {
        let jac = kinetics.jacobian(u);
        let jnorm = jac
            .iter()
            .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        if res.is_finite() && res <= 1e-13 * (1.0 + jnorm * norm(&u)) {
            return Ok(u);
        }
        let m = nalgebra::DMatrix::<f64>::from_fn(S, S, |i, j| jac[i][j]);
        let rhs = nalgebra::DVector::<f64>::from_fn(S, |i, _| -f[i]);
        let Some(du) = m
            .lu()
            .solve(&rhs)
            .filter(|d| d.iter().all(|x| x.is_finite()))
        else {
            return Err(ModelError::SingularJacobian { iteration });
        };
        let mut step = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let mut trial = u;
            for (t, d) in trial.iter_mut().zip(du.iter()) {
                *t += step * d;
            }
            let ft = kinetics.react(trial);
            let rt = norm(&ft);
            if rt.is_finite() && rt < res {
                (u, f, res) = (trial, ft, rt);
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            return Err(ModelError::SteadyStateNotFound {
                iterations: iteration + 1,
                residual: res,
            });
        }
    }
    Err(ModelError::SteadyStateNotFound {
        iterations: MAX_ITERS,
        residual: res,
    })
}

/// The Turing conditions (3.2.25)–(3.2.26) at a steady state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TuringConditions {
    /// `tr J` (must be negative without diffusion).
    pub trace: f64,
    /// `det J` (must be positive without diffusion).
    pub determinant: f64,
    /// `κ = d_v J₁₁ + d_u J₂₂` (must be positive, (3.2.23)).
    pub kappa: f64,
    /// `κ² − 4 d_u d_v det J` (must be positive, (3.2.24)).
    pub discriminant: f64,
    /// (3.2.25): `tr J < 0` and `det J > 0`.
    pub stable_without_diffusion: bool,
    /// (3.2.26): `κ > 0` and `κ² − 4 d_u d_v det J > 0`.
    pub unstable_with_diffusion: bool,
}

impl TuringConditions {
    /// Both (3.2.25) and (3.2.26): a diffusion-driven instability.
    pub fn is_turing_unstable(&self) -> bool {
        self.stable_without_diffusion && self.unstable_with_diffusion
    }
}

/// The fastest-growing wavenumber.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FastestMode {
    /// The `k²` that maximises `Re λ(k²)` over `k² ≥ 0`.
    pub k2: f64,
    /// The growth rate `max Re λ` there.
    pub rate: f64,
}

/// Linear stability of a two-species kinetics with diffusivities `(d_u, d_v)` about a
/// homogeneous steady state. See the [module docs](self) for the formulas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TuringAnalysis {
    /// The homogeneous steady state `(u*, v*)`.
    pub steady_state: [f64; 2],
    /// The Jacobian `J = ∂(F, G)/∂(u, v)` at the steady state (rows = equations).
    pub jacobian: [[f64; 2]; 2],
    /// The diffusivities `(d_u, d_v)`.
    pub diffusivity: [f64; 2],
}

impl TuringAnalysis {
    /// Analyses `kinetics` with diffusivities `diffusivity`: the steady state from
    /// [`steady_state`] (closed form or Newton from `guess`) and the Jacobian there.
    ///
    /// # Errors
    /// Those of [`steady_state`] and of [`TuringAnalysis::new`].
    pub fn of<R: Reaction<2>>(
        kinetics: &R,
        diffusivity: [f64; 2],
        guess: [f64; 2],
    ) -> Result<Self> {
        let u = steady_state(kinetics, guess)?;
        Self::new(u, kinetics.jacobian(u), diffusivity)
    }

    /// From a steady state and the Jacobian there.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] if a diffusivity is not positive and finite, or the
    /// two are so extreme that `d_u d_v` underflows or `d_u d_v (d_u + d_v)²` overflows;
    /// [`ModelError::NonFinite`] if the state or the Jacobian is not finite, or the Turing
    /// conditions, the unstable band or the fastest mode are (entries of `J` and `D` so extreme
    /// that these overflow).
    pub fn new(
        steady_state: [f64; 2],
        jacobian: [[f64; 2]; 2],
        diffusivity: [f64; 2],
    ) -> Result<Self> {
        for (name, d) in [("d_u", diffusivity[0]), ("d_v", diffusivity[1])] {
            if !(d.is_finite() && d > 0.0) {
                return Err(ModelError::InvalidParameter {
                    name,
                    value: d,
                    reason: "diffusivity must be positive and finite",
                });
            }
        }
        if !steady_state
            .iter()
            .chain(jacobian.iter().flatten())
            .all(|x| x.is_finite())
        {
            return Err(ModelError::NonFinite {
                what: "steady state or jacobian",
                step: None,
            });
        }
        // The dispersion formulas divide by p = d_u d_v and multiply p by s² = (d_u + d_v)²:
        // refuse diffusivities for which these are not finite normal numbers ([5e-324, 1] gave
        // the band (0, ∞) and a NaN fastest mode).
        let [du, dv] = diffusivity;
        let (s, p) = (du + dv, du * dv);
        if p < f64::MIN_POSITIVE {
            let (name, value) = if du <= dv { ("d_u", du) } else { ("d_v", dv) };
            return Err(ModelError::InvalidParameter {
                name,
                value,
                reason: "diffusivities so small that d_u d_v underflows",
            });
        }
        if !(p * s * s).is_finite() {
            let (name, value) = if du >= dv { ("d_u", du) } else { ("d_v", dv) };
            return Err(ModelError::InvalidParameter {
                name,
                value,
                reason: "diffusivities so large that d_u d_v (d_u + d_v)^2 overflows",
            });
        }
        let analysis = Self {
            steady_state,
            jacobian,
            diffusivity,
        };
        // With extreme Jacobian entries the band or the fastest mode can still overflow.
        let c = analysis.conditions();
        let band_ok = analysis
            .unstable_band()
            .is_none_or(|(a, b)| a.is_finite() && b.is_finite());
        let fastest = analysis.fastest_growing();
        let ok = [c.trace, c.determinant, c.kappa, c.discriminant]
            .iter()
            .all(|x| x.is_finite())
            && band_ok
            && fastest.k2.is_finite()
            && fastest.rate.is_finite();
        if !ok {
            return Err(ModelError::NonFinite {
                what: "dispersion relation (unstable band or fastest mode): the jacobian and \
                       diffusivities are too extreme",
                step: None,
            });
        }
        Ok(analysis)
    }

    /// The Turing conditions (3.2.25)–(3.2.26).
    pub fn conditions(&self) -> TuringConditions {
        let j = &self.jacobian;
        let [du, dv] = self.diffusivity;
        let trace = j[0][0] + j[1][1];
        let determinant = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let kappa = dv * j[0][0] + du * j[1][1];
        let discriminant = kappa * kappa - 4.0 * du * dv * determinant;
        TuringConditions {
            trace,
            determinant,
            kappa,
            discriminant,
            stable_without_diffusion: trace < 0.0 && determinant > 0.0,
            unstable_with_diffusion: kappa > 0.0 && discriminant > 0.0,
        }
    }

    /// `β(k²) = (d_u + d_v) k² − tr J`, the linear coefficient of the dispersion relation.
    pub fn beta(&self, k2: f64) -> f64 {
        let j = &self.jacobian;
        (self.diffusivity[0] + self.diffusivity[1]) * k2 - (j[0][0] + j[1][1])
    }

    /// `h(k²) = det(J − k² D)`, the constant coefficient of the dispersion relation (3.2.22).
    pub fn h(&self, k2: f64) -> f64 {
        let m = self.mode_matrix(k2);
        m[0][0] * m[1][1] - m[0][1] * m[1][0]
    }

    /// The mode matrix `J − k² D` whose eigenvalues are `λ(k²)`.
    pub fn mode_matrix(&self, k2: f64) -> [[f64; 2]; 2] {
        let j = &self.jacobian;
        let [du, dv] = self.diffusivity;
        [[j[0][0] - du * k2, j[0][1]], [j[1][0], j[1][1] - dv * k2]]
    }

    /// Both roots `λ(k²)` of the dispersion relation, the one with the larger real part first
    /// (for real roots: the larger root first).
    ///
    /// The roots are computed stably: for real roots the one of larger modulus from the
    /// quadratic formula, the other as `h/λ`.
    pub fn dispersion(&self, k2: f64) -> [Complex; 2] {
        quadratic_roots(self.beta(k2), self.h(k2))
    }

    /// `max Re λ(k²)`, the growth rate of the mode `k²`.
    pub fn growth_rate(&self, k2: f64) -> f64 {
        self.dispersion(k2)[0].re
    }

    /// The band `(k₁², k₂²)` of `k² ≥ 0` where `h(k²) < 0`: there one root `λ(k²)` is real and
    /// positive. `None` if `h ≥ 0` on `k² ≥ 0`.
    ///
    /// With `det J > 0` the band exists exactly when (3.2.26) holds. With `det J < 0` it always
    /// exists and `k₁² = 0` (even the homogeneous mode is unstable). When `tr J > 0`, modes
    /// outside the band can grow too, through complex roots: the band is where `h < 0`, not
    /// every growing mode ([`fastest_growing`](Self::fastest_growing) looks everywhere).
    /// Roots are computed stably (larger modulus by the formula, the other by Vieta).
    pub fn unstable_band(&self) -> Option<(f64, f64)> {
        let c = self.conditions();
        if c.discriminant.is_nan() || c.discriminant <= 0.0 {
            return None;
        }
        let p = self.diffusivity[0] * self.diffusivity[1];
        // h(q) = p q² − κ q + det: the larger root first, then Vieta.
        let q2 = (c.kappa + c.discriminant.sqrt()) / (2.0 * p);
        if q2.is_nan() || q2 <= 0.0 {
            return None;
        }
        let q1 = c.determinant / (p * q2);
        Some((q1.max(0.0), q2))
    }

    /// The fastest-growing `k² ≥ 0` and its rate `max Re λ`.
    ///
    /// For a Turing instability proper (stable without diffusion, so `Re λ < 0` outside the
    /// band) the analytic stationary point inside the band (module docs) is used; otherwise
    /// (`tr J ≥ 0` or `det J ≤ 0`, where low or oscillatory modes may grow faster, no band, or
    /// no analytic root when `d_u = d_v`) `Re λ` is maximised by a scan of `[0, k²_max]`
    /// followed by golden-section refinement, where `k²_max` is beyond the last root of `h` and
    /// the reaction scale, and compared with `k² = 0`.
    pub fn fastest_growing(&self) -> FastestMode {
        if self.conditions().stable_without_diffusion
            && let Some((q1, q2)) = self.unstable_band()
            && let Some(best) = self.analytic_fastest(q1, q2)
        {
            return best;
        }
        self.numeric_fastest()
    }

    fn analytic_fastest(&self, q1: f64, q2: f64) -> Option<FastestMode> {
        let c = self.conditions();
        // In the variable q̂ = d̄ q with D = d̄ D̂, d̄ = max(d_u, d_v), the quadratic keeps its
        // form with D̂ in place of D (divided through by d̄²), so its coefficients do not depend
        // on the scale of D (with d ~ 1e-100 the leading coefficient ~ d⁴ underflowed).
        let dbar = self.diffusivity[0].max(self.diffusivity[1]);
        let [du, dv] = self.diffusivity.map(|d| d / dbar);
        let (s, p) = (du + dv, du * dv);
        let kappa = c.kappa / dbar;
        let qa = p * (4.0 * p - s * s);
        let qb = 2.0 * p * (s * c.trace - 2.0 * kappa);
        let qc = kappa * kappa - s * kappa * c.trace + s * s * c.determinant;
        // Only the larger root can be the maximum. The quadratic is s²(λ² + βλ + h) at
        // λ = −h'/β' = (κ − 2pq)/s, and qa = −p(d̂_u − d̂_v)² < 0 (a Turing instability needs
        // d_u ≠ d_v; qa = 0 is left to the scan). At the band's start q₁ < κ/(2p), h = 0 while λ
        // and β are positive, so the quadratic is positive there: its smaller root lies below
        // q₁, and the larger one is the one stationary point of Re λ inside the band.
        let disc = qb * qb - 4.0 * qa * qc;
        if !(qa < 0.0 && disc >= 0.0) {
            return None;
        }
        // The larger root (−qb − √disc)/(2qa) = 2qc/(√disc − qb), the second form without
        // cancellation since qb = 2p(s tr J − 2κ) < 0 (tr J < 0 < κ).
        let k2 = 2.0 * qc / (disc.sqrt() - qb) / dbar;
        (k2 > q1 && k2 < q2).then(|| FastestMode {
            k2,
            rate: self.growth_rate(k2),
        })
    }

    fn numeric_fastest(&self) -> FastestMode {
        let upper = self.k2_scale();
        let n = 2000;
        let mut best = (0usize, f64::NEG_INFINITY);
        for i in 0..=n {
            let r = self.growth_rate(upper * i as f64 / n as f64);
            if r > best.1 {
                best = (i, r);
            }
        }
        let h = upper / n as f64;
        let (mut lo, mut hi) = (
            (best.0 as f64 - 1.0).max(0.0) * h,
            (best.0 as f64 + 1.0) * h,
        );
        let g = 0.5 * (5.0_f64.sqrt() - 1.0);
        for _ in 0..100 {
            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if self.growth_rate(x1) >= self.growth_rate(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        let k2 = 0.5 * (lo + hi);
        let at = FastestMode {
            k2,
            rate: self.growth_rate(k2),
        };
        let at0 = FastestMode {
            k2: 0.0,
            rate: self.growth_rate(0.0),
        };
        if at0.rate >= at.rate { at0 } else { at }
    }

    /// The companion matrix of 2-SBDF for the mode `k²` with step `tau` (module docs): it maps
    /// `(c^n, c^{n−1})` to `(c^{n+1}, c^n)`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] if `tau` is not positive and finite or `k2` is not
    /// finite; [`ModelError::NonFinite`] if an entry of the matrix is not finite (`τ·J`
    /// overflows).
    pub fn sbdf2_companion(&self, k2: f64, tau: f64) -> Result<Matrix4<f64>> {
        check_mode_step(k2, tau)?;
        let j = Matrix2::new(
            self.jacobian[0][0],
            self.jacobian[0][1],
            self.jacobian[1][0],
            self.jacobian[1][1],
        );
        let pinv = Matrix2::from_diagonal(&Vector2::new(
            1.0 / (3.0 + 2.0 * tau * k2 * self.diffusivity[0]),
            1.0 / (3.0 + 2.0 * tau * k2 * self.diffusivity[1]),
        ));
        let id = Matrix2::identity();
        let b1 = pinv * (id * 4.0 + j * (4.0 * tau));
        let b0 = -(pinv * (id + j * (2.0 * tau)));
        let mut g = Matrix4::zeros();
        g.fixed_view_mut::<2, 2>(0, 0).copy_from(&b1);
        g.fixed_view_mut::<2, 2>(0, 2).copy_from(&b0);
        g.fixed_view_mut::<2, 2>(2, 0).copy_from(&id);
        if !g.iter().all(|x| x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "2-SBDF companion matrix",
                step: None,
            });
        }
        Ok(g)
    }

    /// The four roots of the 2-SBDF characteristic polynomial for the mode `k²`, largest modulus
    /// first.
    ///
    /// # Errors
    /// As [`sbdf2_companion`](Self::sbdf2_companion); [`ModelError::NonFinite`] if a root is not
    /// finite.
    pub fn sbdf2_roots(&self, k2: f64, tau: f64) -> Result<[Complex; 4]> {
        let ev = self.sbdf2_companion(k2, tau)?.complex_eigenvalues();
        let mut roots = [Complex::default(); 4];
        for (r, e) in roots.iter_mut().zip(ev.iter()) {
            *r = Complex::new(e.re, e.im);
        }
        if !roots.iter().all(|r| r.re.is_finite() && r.im.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "2-SBDF roots",
                step: None,
            });
        }
        roots.sort_by(|a, b| b.abs().total_cmp(&a.abs()));
        Ok(roots)
    }

    /// The exact discrete growth rate of 2-SBDF for the mode `k²`: `ln|ρ_max|/τ`.
    ///
    /// # Errors
    /// As [`sbdf2_roots`](Self::sbdf2_roots).
    pub fn sbdf2_growth_rate(&self, k2: f64, tau: f64) -> Result<f64> {
        Ok(self.sbdf2_roots(k2, tau)?[0].abs().ln() / tau)
    }

    /// A `k²` beyond which nothing of interest happens: past the band's end and ten times the
    /// reaction scale `max|J_ij| / min d`.
    fn k2_scale(&self) -> f64 {
        let j = &self.jacobian;
        let jscale = j.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
        let dmin = self.diffusivity[0].min(self.diffusivity[1]);
        self.unstable_band()
            .map_or(0.0, |b| b.1)
            .max(10.0 * jscale / dmin)
            .max(1.0)
    }

    /// The leading term `−τ² λ² (2λ/3 + wᵀKv/wᵀv)` of the 2-SBDF rate error for the root
    /// `λ = dispersion(k2)[0]` (module docs), as a complex number (its real part is the error in
    /// the growth rate).
    ///
    /// Returns `Ok(None)` at a double root of the dispersion relation (no eigenvector basis).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] if `tau` is not positive and finite or `k2` is not
    /// finite.
    pub fn sbdf2_leading_error(&self, k2: f64, tau: f64) -> Result<Option<Complex>> {
        check_mode_step(k2, tau)?;
        let l = self.dispersion(k2)[0];
        let m = self.mode_matrix(k2);
        let [du, dv] = self.diffusivity;
        let norm = |x: &[Complex; 2]| x[0].abs() + x[1].abs();
        let pick = |a: [Complex; 2], b: [Complex; 2]| if norm(&a) >= norm(&b) { a } else { b };
        let re = |x: f64| Complex::real(x);
        // (J − K − λ) v = 0 from row 0 or row 1; wᵀ(J − K − λ) = 0 from column 0 or 1.
        let v = pick(
            [re(m[0][1]), l.add(re(-m[0][0]))],
            [l.add(re(-m[1][1])), re(m[1][0])],
        );
        let w = pick(
            [re(m[1][0]), l.add(re(-m[0][0]))],
            [l.add(re(-m[1][1])), re(m[0][1])],
        );
        let wv = w[0].mul(v[0]).add(w[1].mul(v[1]));
        if wv.abs() <= 1e-12 * norm(&v) * norm(&w) {
            return Ok(None);
        }
        let wkv = w[0]
            .mul(v[0])
            .scale(k2 * du)
            .add(w[1].mul(v[1]).scale(k2 * dv));
        let inner = l.scale(2.0 / 3.0).add(wkv.div(wv));
        Ok(Some(l.mul(l).mul(inner).scale(-tau * tau)))
    }
}

/// `k2` finite and `tau` positive and finite, for the 2-SBDF analysis of one mode.
fn check_mode_step(k2: f64, tau: f64) -> Result<()> {
    let ok = tau.is_finite() && tau > 0.0;
    if !ok {
        return Err(ModelError::InvalidParameter {
            name: "tau",
            value: tau,
            reason: "must be positive and finite",
        });
    }
    if !k2.is_finite() {
        return Err(ModelError::InvalidParameter {
            name: "k2",
            value: k2,
            reason: "must be finite",
        });
    }
    Ok(())
}

/// Roots of `λ² + bλ + c = 0`, larger real part first, computed without cancellation and
/// without overflow (scaled by `s = max(|b|, √|c|)`: the roots of `μ² + (b/s)μ + c/s²` times s).
fn quadratic_roots(b: f64, c: f64) -> [Complex; 2] {
    let s = b.abs().max(c.abs().sqrt());
    if s == 0.0 || !s.is_finite() {
        return unscaled_quadratic_roots(b, c);
    }
    unscaled_quadratic_roots(b / s, c / s / s).map(|r| r.scale(s))
}

fn unscaled_quadratic_roots(b: f64, c: f64) -> [Complex; 2] {
    let disc = b * b - 4.0 * c;
    if disc >= 0.0 {
        let sq = disc.sqrt();
        // q = −(b + sign(b)√disc)/2 has no cancellation; roots q and c/q.
        let q = -0.5 * (b + if b >= 0.0 { sq } else { -sq });
        let (r1, r2) = if q == 0.0 { (0.0, 0.0) } else { (q, c / q) };
        let (hi, lo) = if r1 >= r2 { (r1, r2) } else { (r2, r1) };
        [Complex::real(hi), Complex::real(lo)]
    } else {
        let im = 0.5 * (-disc).sqrt();
        [Complex::new(-0.5 * b, im), Complex::new(-0.5 * b, -im)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_roots_are_roots() {
        // Far beyond the square root of the largest double: b² overflowed before.
        let [hi, lo] = quadratic_roots(1e200, 1e200);
        assert!(
            (hi.re + 1.0).abs() <= 1e-14 && (lo.re + 1e200).abs() <= 1e186,
            "{hi:?} {lo:?}"
        );
        for (b, c) in [(3.0, 2.0), (-1e8, 1.0), (0.2, 5.0), (0.0, 0.0), (1.0, -6.0)] {
            for r in quadratic_roots(b, c) {
                let val = r.mul(r).add(r.scale(b)).add(Complex::real(c));
                assert!(
                    val.abs() <= 1e-12 * (1.0 + b * b + c.abs()),
                    "{b} {c} {r:?}"
                );
            }
        }
    }
}
