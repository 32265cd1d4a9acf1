//! Reference elements and their tabulation at quadrature points.
//!
//! The reference square is `[0, 1]²` with local vertices `0: (0,0)`, `1: (1,0)`, `2: (1,1)`,
//! `3: (0,1)` — counter-clockwise, the order of a mesh cell (VTK `VTK_QUAD`). The Q1 shape
//! functions are `φ₀ = (1−ξ)(1−η)`, `φ₁ = ξ(1−η)`, `φ₂ = ξη`, `φ₃ = (1−ξ)η`; `φ_k` is 1 at local
//! vertex `k` and 0 at the others.

use nalgebra::{Point2, Vector2};

use crate::quadrature::QuadratureRule;

/// A finite element on the reference square with `N` shape functions.
pub trait ReferenceElement<const N: usize>: Sync {
    /// The `N` shape-function values at the reference point `xi`.
    fn values(&self, xi: &Point2<f64>) -> [f64; N];
    /// The `N` reference gradients `∇_ξ φ_k` at `xi`.
    fn gradients(&self, xi: &Point2<f64>) -> [Vector2<f64>; N];
}

/// The bilinear Lagrange element on `[0, 1]²`, nodes at the four corners (counter-clockwise).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Q1Quad;

impl ReferenceElement<4> for Q1Quad {
    #[inline]
    fn values(&self, xi: &Point2<f64>) -> [f64; 4] {
        let (s, t) = (xi.x, xi.y);
        [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t]
    }
    #[inline]
    fn gradients(&self, xi: &Point2<f64>) -> [Vector2<f64>; 4] {
        let (s, t) = (xi.x, xi.y);
        [
            Vector2::new(-(1.0 - t), -(1.0 - s)),
            Vector2::new(1.0 - t, -s),
            Vector2::new(t, s),
            Vector2::new(-t, 1.0 - s),
        ]
    }
}

/// Shape-function values and reference gradients of an element at the points of a rule, with
/// the rule's weights: computed once per (element, rule) pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Tabulation<const N: usize> {
    /// Reference points.
    pub points: Vec<Point2<f64>>,
    /// Quadrature weights on the reference square.
    pub weights: Vec<f64>,
    /// `values[q][k] = φ_k(ξ_q)`.
    pub values: Vec<[f64; N]>,
    /// `ref_grads[q][k] = ∇_ξ φ_k(ξ_q)`.
    pub ref_grads: Vec<[Vector2<f64>; N]>,
}

impl<const N: usize> Tabulation<N> {
    /// Tabulates `element` at the points of `rule`.
    pub fn new<E: ReferenceElement<N>>(element: &E, rule: &QuadratureRule) -> Self {
        Self {
            points: rule.points().to_vec(),
            weights: rule.weights().to_vec(),
            values: rule.points().iter().map(|p| element.values(p)).collect(),
            ref_grads: rule.points().iter().map(|p| element.gradients(p)).collect(),
        }
    }
    /// Number of quadrature points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }
    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodal_and_partition_of_unity() {
        let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        for (k, &(x, y)) in corners.iter().enumerate() {
            let v = Q1Quad.values(&Point2::new(x, y));
            for (l, &vl) in v.iter().enumerate() {
                assert_eq!(vl, if k == l { 1.0 } else { 0.0 });
            }
        }
        let p = Point2::new(0.3, 0.8);
        let s: f64 = Q1Quad.values(&p).iter().sum();
        let g: Vector2<f64> = Q1Quad.gradients(&p).iter().sum();
        assert!((s - 1.0).abs() < 1e-15 && g.norm() < 1e-15);
    }

    /// A tabulation has one entry per point of its rule; only one built by hand can be empty.
    #[test]
    fn a_tabulation_has_the_rules_points() {
        for n in 1..=3 {
            let rule = QuadratureRule::gauss(n).unwrap();
            let t = Tabulation::new(&Q1Quad, &rule);
            assert_eq!((t.len(), t.is_empty()), (n * n, false));
            assert_eq!(
                t.values[n * n - 1],
                Q1Quad.values(&rule.points()[n * n - 1])
            );
        }
        let empty = Tabulation::<4> {
            points: vec![],
            weights: vec![],
            values: vec![],
            ref_grads: vec![],
        };
        assert_eq!((empty.len(), empty.is_empty()), (0, true));
    }
}
