//! Pointwise reaction kinetics `F(u)` of reaction–diffusion systems `u_t = D Δu + F(u)`.
//!
//! A kinetics is a map `F: ℝ^S → ℝ^S` evaluated at every quadrature point. Besides `F` itself
//! the [`Reaction`] trait gives its Jacobian `∂F_i/∂u_j` (used for linear stability, Newton and
//! semi-implicit schemes) and, where it is known in closed form, a homogeneous steady state
//! `F(u*) = 0`.
//!
//! The Jacobian convention is row = equation, column = species: `jacobian(u)[i][j] = ∂F_i/∂u_j`.
//! The factor γ of the thesis is *part of* `F`: for Schnakenberg the thesis writes `γ f`, `γ g`
//! and `γ J` (3.2.11); here `F = γ (f, g)` and `jacobian` returns `γ J`.

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};

/// Pointwise reaction kinetics of `S` species.
pub trait Reaction<const S: usize>: Sync {
    /// Names of the species, in the order of the state vector.
    const SPECIES: [&'static str; S];

    /// Evaluates `F(u)`.
    fn react(&self, u: [f64; S]) -> [f64; S];

    /// The Jacobian `∂F_i/∂u_j` at `u` (row `i` = equation, column `j` = species).
    ///
    /// The default is a central difference with step `h_j = ε^{1/3} max(|u_j|, 1)` (relative
    /// accuracy about `1e-10`); kinetics with a closed-form Jacobian should override it, as
    /// [`Schnakenberg`] does.
    fn jacobian(&self, u: [f64; S]) -> [[f64; S]; S] {
        let mut jac = [[0.0; S]; S];
        for j in 0..S {
            let h = f64::EPSILON.cbrt() * u[j].abs().max(1.0);
            let (mut up, mut um) = (u, u);
            up[j] += h;
            um[j] -= h;
            let (fp, fm) = (self.react(up), self.react(um));
            for (i, row) in jac.iter_mut().enumerate() {
                row[j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        jac
    }

    /// A homogeneous steady state `u*` with `F(u*) = 0`, if known in closed form.
    ///
    /// The default is `None`: [`crate::turing::steady_state`] then uses Newton's method.
    fn homogeneous_steady_state(&self) -> Option<[f64; S]> {
        None
    }
}

/// Schnakenberg kinetics (§3.2.2, (3.2.8)): `F(u, v) = γ (a − u + u²v, b − u²v)`, with
/// diffusivities `(1, d)`.
///
/// The homogeneous steady state is `(a + b, b/(a + b)²)` (3.2.9). The defaults are the thesis'
/// values (Table 3.2): `a = 0.1`, `b = 0.9`, `d = 10`, `γ = 29` (the thesis also uses `γ = 100`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Schnakenberg {
    /// Production rate of `u` (thesis `a`).
    pub a: f64,
    /// Production rate of `v` (thesis `b`).
    pub b: f64,
    /// Diffusivity of `v` relative to that of `u` (thesis `d`).
    pub d: f64,
    /// Reaction strength, equivalently the domain scale (thesis `γ`).
    pub gamma: f64,
}

impl Default for Schnakenberg {
    fn default() -> Self {
        Self {
            a: 0.1,
            b: 0.9,
            d: 10.0,
            gamma: 29.0,
        }
    }
}

impl Schnakenberg {
    /// The thesis parameters with reaction strength `gamma` (29 or 100 in the thesis).
    pub fn with_gamma(gamma: f64) -> Self {
        Self {
            gamma,
            ..Self::default()
        }
    }

    /// The diffusivities `(d_u, d_v) = (1, d)`.
    pub fn diffusivities(&self) -> [f64; 2] {
        [1.0, self.d]
    }

    /// Checks the parameters: all finite, `a ≥ 0`, `b > 0`, `d > 0`, `γ > 0`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming the first offending parameter.
    pub fn validate(&self) -> Result<()> {
        let check = |name: &'static str, value: f64, ok: bool, reason: &'static str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(ModelError::InvalidParameter {
                    name,
                    value,
                    reason: if value.is_finite() {
                        reason
                    } else {
                        "must be finite"
                    },
                })
            }
        };
        check("a", self.a, self.a >= 0.0, "must be non-negative")?;
        check("b", self.b, self.b > 0.0, "must be positive")?;
        check("d", self.d, self.d > 0.0, "diffusivity must be positive")?;
        check("gamma", self.gamma, self.gamma > 0.0, "must be positive")?;
        Ok(())
    }
}

impl Reaction<2> for Schnakenberg {
    const SPECIES: [&'static str; 2] = ["u", "v"];

    fn react(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        let u2v = u * u * v;
        [self.gamma * (self.a - u + u2v), self.gamma * (self.b - u2v)]
    }

    fn jacobian(&self, [u, v]: [f64; 2]) -> [[f64; 2]; 2] {
        let g = self.gamma;
        [
            [g * (-1.0 + 2.0 * u * v), g * u * u],
            [-g * 2.0 * u * v, -g * u * u],
        ]
    }

    fn homogeneous_steady_state(&self) -> Option<[f64; 2]> {
        let s = self.a + self.b;
        Some([s, self.b / (s * s)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_jacobian_matches_central_differences() {
        struct Fd(Schnakenberg);
        impl Reaction<2> for Fd {
            const SPECIES: [&'static str; 2] = ["u", "v"];
            fn react(&self, u: [f64; 2]) -> [f64; 2] {
                self.0.react(u)
            }
        }
        let s = Schnakenberg::default();
        // Including states far from 1, where the step must scale with |u_j| (a step of
        // ε^{1/3}/|u_j| drowns the difference in rounding).
        for p in [[1.0, 0.9], [0.3, 2.0], [1.7, 0.1], [1e3, 1e-3], [1e-3, 1e4]] {
            let (ja, jf) = (s.jacobian(p), Fd(s).jacobian(p));
            for i in 0..2 {
                for j in 0..2 {
                    assert!((ja[i][j] - jf[i][j]).abs() < 1e-8 * (1.0 + ja[i][j].abs()));
                }
            }
        }
    }

    #[test]
    fn validate_rejects_bad_values() {
        assert!(Schnakenberg::default().validate().is_ok());
        let bad = [
            Schnakenberg {
                d: -1.0,
                ..Default::default()
            },
            Schnakenberg {
                gamma: 0.0,
                ..Default::default()
            },
            Schnakenberg {
                b: f64::NAN,
                ..Default::default()
            },
            Schnakenberg {
                a: -0.1,
                ..Default::default()
            },
            // b and d must be positive (as γ above), not only non-negative.
            Schnakenberg {
                b: 0.0,
                ..Default::default()
            },
            Schnakenberg {
                d: 0.0,
                ..Default::default()
            },
        ];
        for p in bad {
            assert!(matches!(
                p.validate(),
                Err(ModelError::InvalidParameter { .. })
            ));
        }
    }
}
