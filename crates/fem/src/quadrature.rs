//! Gauss–Legendre quadrature: 1D rules on `[0, 1]` (used on edges), and tensor rules on the
//! reference square `[0, 1]²`.
//!
//! The `n`-point Gauss–Legendre rule integrates polynomials of degree `≤ 2n − 1` exactly. Its
//! nodes are the roots of the Legendre polynomial `P_n`, found by Newton's method on the
//! three-term recurrence `(k+1) P_{k+1} = (2k+1) x P_k − k P_{k−1}` from the asymptotic initial
//! guesses `cos(π(i + 3/4)/(n + 1/2))` (as in *Numerical Recipes*, §4.6); the weights are
//! `2 / ((1 − x²) P_n'(x)²)`. Only the non-negative half is computed; the other half is its mirror
//! image, so rules are exactly symmetric. Against 40-digit reference values the nodes are within
//! 3 ulps (most within one) for n ≤ 100. The weights nearest ±1 inherit the rounding of their
//! node, amplified by about `2|x|/(1 − x²)`: measured relative errors at most 6·10⁻¹⁵ for
//! n ≤ 10 (the models' range; 27 ulps for the outer weights at n = 10), 7.5·10⁻¹⁵ for n ≤ 20,
//! 3·10⁻¹⁴ for n ≤ 40, 1.4·10⁻¹³ at n = 100, ~10⁻¹² at n = 300.
//! At most [`MAX_ORDER`] points per direction.

use nalgebra::Point2;

use crate::error::{FemError, Result};

/// The largest number of points per direction of a Gauss rule (a tensor rule of this order has
/// a million points per cell).
pub const MAX_ORDER: usize = 1000;

/// Nodes and weights of the `n`-point Gauss–Legendre rule on `[−1, 1]`, nodes increasing.
///
/// # Errors
/// [`FemError::InvalidOrder`] if `n == 0` or `n > MAX_ORDER`.
///
/// # Examples
/// ```
/// let (x, w) = motile_fem::gauss_legendre(2)?;
/// assert!((x[1] - 1.0 / 3f64.sqrt()).abs() < 1e-15 && (w[0] - 1.0).abs() < 1e-15);
/// # Ok::<(), motile_fem::FemError>(())
/// ```
pub fn gauss_legendre(n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    if n == 0 || n > MAX_ORDER {
        return Err(FemError::InvalidOrder { order: n });
    }
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let nf = n as f64;
    // Roots in (0, 1), largest first, for i = 0..n/2; the middle root of odd n is 0.
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        if n % 2 == 1 && i == n / 2 {
            z = 0.0;
        }
        for _ in 0..100 {
            let (p, d, _) = legendre(n, z);
            let dz = p / d;
            z -= dz;
            if dz.abs() <= 1e-16 * z.abs().max(1e-300) || dz == 0.0 {
                break;
            }
        }
        // At a root, P_n' = n P_{n−1} / (1 − x²), so w = 2 (1 − x²) / (n P_{n−1})²; 1 − x² is
        // formed as (1 − x)(1 + x), which does not cancel near ±1.
        // Keeping the tiny residual P_n(x) of the rounded root, `P_{n−1} − x P_n`, is a
        // first-order correction for the rounding of the node (the weight is sensitive to it
        // near ±1).
        let (p, _, pm1) = legendre(n, z);
        let wi = 2.0 * ((1.0 - z) * (1.0 + z)) / (nf * (pm1 - z * p)).powi(2);
        x[n - 1 - i] = z;
        x[i] = -z;
        w[n - 1 - i] = wi;
        w[i] = wi;
    }
    Ok((x, w))
}

/// `(P_n(x), P_n'(x), P_{n−1}(x))` by the three-term recurrence (`n ≥ 1`).
fn legendre(n: usize, x: f64) -> (f64, f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 1..n {
        let kf = k as f64;
        let p2 = ((2.0 * kf + 1.0) * x * p1 - kf * p0) / (kf + 1.0);
        p0 = p1;
        p1 = p2;
    }
    let nf = n as f64;
    // P_n' = n (x P_n − P_{n−1}) / (x² − 1); fine away from ±1, where the roots are not.
    let d = nf * (p0 - x * p1) / ((1.0 - x) * (1.0 + x));
    (p1, d, p0)
}

/// A 1D quadrature rule on `[0, 1]`: points `t_q` and weights summing to 1. Used on edges, where
/// `t` runs from the edge's first vertex to its second.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeRule {
    points: Vec<f64>,
    weights: Vec<f64>,
}

impl EdgeRule {
    /// The `n`-point Gauss–Legendre rule on `[0, 1]` (exact to degree `2n − 1`).
    ///
    /// # Errors
    /// [`FemError::InvalidOrder`] if `n == 0` or `n > MAX_ORDER`.
    pub fn gauss(n: usize) -> Result<Self> {
        let (x, w) = gauss_legendre(n)?;
        Ok(Self {
            points: x.iter().map(|&x| 0.5 * (x + 1.0)).collect(),
            weights: w.iter().map(|&w| 0.5 * w).collect(),
        })
    }
    /// Points in `[0, 1]`.
    pub fn points(&self) -> &[f64] {
        &self.points
    }
    /// Weights (they sum to 1, the length of `[0, 1]`).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }
    /// Whether the rule has no points (never true for a rule made by [`EdgeRule::gauss`]).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// A quadrature rule on the reference square `[0, 1]²`: points and weights summing to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadratureRule {
    points: Vec<Point2<f64>>,
    weights: Vec<f64>,
}

impl QuadratureRule {
    /// The `n × n` tensor Gauss–Legendre rule, exact for polynomials of degree `≤ 2n − 1` in each
    /// variable. Point `q = j·n + i` is `(t_i, t_j)` (x runs fastest). `gauss(2)` is deal.II's
    /// `QGauss<2>(2)`, the default for Q1.
    ///
    /// # Errors
    /// [`FemError::InvalidOrder`] if `n == 0` or `n > MAX_ORDER`.
    ///
    /// # Examples
    /// ```
    /// let rule = motile_fem::QuadratureRule::gauss(3)?;
    /// assert_eq!(rule.len(), 9);
    /// // ∫₀¹∫₀¹ x⁵ y⁴ = 1/30, exactly (degree 5 = 2·3 − 1 per variable).
    /// let s: f64 = rule.points().iter().zip(rule.weights()).map(|(p, w)| w * p.x.powi(5) * p.y.powi(4)).sum();
    /// assert!((s - 1.0 / 30.0).abs() < 1e-15);
    /// # Ok::<(), motile_fem::FemError>(())
    /// ```
    pub fn gauss(n: usize) -> Result<Self> {
        let e = EdgeRule::gauss(n)?;
        let mut points = Vec::with_capacity(n * n);
        let mut weights = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                points.push(Point2::new(e.points[i], e.points[j]));
                weights.push(e.weights[i] * e.weights[j]);
            }
        }
        Ok(Self { points, weights })
    }
    /// A rule from explicit points in `[0, 1]²` and weights.
    ///
    /// Weights may be negative (some rules have such), but must be finite; the points must lie
    /// in the closed reference square, where the Q1 map and shape functions are defined.
    ///
    /// # Errors
    /// [`FemError::LengthMismatch`] if the lengths differ, [`FemError::InvalidOrder`] if there
    /// are no points, [`FemError::InvalidRule`] for a point outside `[0, 1]²` or a non-finite
    /// coordinate or weight.
    pub fn from_points(points: Vec<Point2<f64>>, weights: Vec<f64>) -> Result<Self> {
        if weights.len() != points.len() {
            return Err(FemError::LengthMismatch {
                what: "quadrature weights",
                found: weights.len(),
                expected: points.len(),
            });
        }
        if points.is_empty() {
            return Err(FemError::InvalidOrder { order: 0 });
        }
        for (index, (p, &w)) in points.iter().zip(&weights).enumerate() {
            let inside = (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y);
            let reason = if !w.is_finite() {
                format!("weight {w} is not finite")
            } else if !inside {
                format!("({}, {}) is not in the reference square [0, 1]²", p.x, p.y)
            } else {
                continue;
            };
            return Err(FemError::InvalidRule { index, reason });
        }
        Ok(Self { points, weights })
    }
    /// Points in the reference square.
    pub fn points(&self) -> &[Point2<f64>] {
        &self.points
    }
    /// Weights (for [`QuadratureRule::gauss`] they sum to 1, the area of the reference square;
    /// [`QuadratureRule::from_points`] takes them as given).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }
    /// Whether the rule has no points (never true for a constructed rule).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_rules() {
        let (x, w) = gauss_legendre(1).unwrap();
        assert_eq!((x[0], w[0]), (0.0, 2.0));
        let (x, w) = gauss_legendre(3).unwrap();
        let a = (0.6f64).sqrt();
        assert!((x[2] - a).abs() < 1e-16 && x[1] == 0.0 && (x[0] + a).abs() < 1e-16);
        assert!(
            (w[0] - 5.0 / 9.0).abs() < 1e-15 && (w[1] - 8.0 / 9.0).abs() < 1e-15,
            "{w:?}"
        );
        assert!(gauss_legendre(0).is_err());
        assert!(gauss_legendre(MAX_ORDER).is_ok());
        assert!(matches!(
            QuadratureRule::gauss(MAX_ORDER + 1),
            Err(FemError::InvalidOrder { order: 1001 })
        ));
        // n = 5 in closed form: nodes 0, ±⅓√(5 ∓ 2√(10/7)), weights 128/225, (322 ± 13√70)/900.
        let (x, w) = gauss_legendre(5).unwrap();
        let r = (10.0f64 / 7.0).sqrt();
        let exact_x = [(5.0 - 2.0 * r).sqrt() / 3.0, (5.0 + 2.0 * r).sqrt() / 3.0];
        let s70 = 70f64.sqrt();
        let exact_w = [(322.0 + 13.0 * s70) / 900.0, (322.0 - 13.0 * s70) / 900.0];
        assert_eq!(x[2], 0.0);
        assert!((w[2] - 128.0 / 225.0).abs() <= 2.0 * f64::EPSILON * w[2]);
        for k in 0..2 {
            let (xi, wi) = (x[3 + k], w[3 + k]);
            assert!((xi - exact_x[k]).abs() <= 2.0 * f64::EPSILON * xi, "{xi}");
            assert!((wi - exact_w[k]).abs() <= 4.0 * f64::EPSILON * wi, "{wi}");
        }
    }

    #[test]
    fn high_order_weights_sum_to_two() {
        for n in [10, 50, 200] {
            let (x, w) = gauss_legendre(n).unwrap();
            let s: f64 = w.iter().sum();
            assert!((s - 2.0).abs() < 1e-13, "n = {n}: {s}");
            assert!(x.windows(2).all(|p| p[0] < p[1]));
        }
    }
}
