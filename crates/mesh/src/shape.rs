//! Boundary shapes: how refinement places new boundary points, and the exact normals used to
//! measure the boundary-normal error (thesis Table 3.4).

use nalgebra::{Point2, Vector2};

/// A description of the curved boundary a mesh approximates, like a deal.II manifold attached to
/// the boundary.
///
/// Refinement puts the midpoint of every boundary edge through [`BoundaryShape::project`].
pub trait BoundaryShape: Sync {
    /// The point of the boundary closest to (or associated with) `p`.
    fn project(&self, p: Point2<f64>) -> Point2<f64>;
    /// The exact outward unit normal at (the projection of) `p`, if the shape knows it.
    fn normal(&self, p: Point2<f64>) -> Option<Vector2<f64>>;
}

/// Straight edges: new boundary points are chord midpoints, no exact normal is known.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Polygonal;

impl BoundaryShape for Polygonal {
    fn project(&self, p: Point2<f64>) -> Point2<f64> {
        p
    }
    fn normal(&self, _p: Point2<f64>) -> Option<Vector2<f64>> {
        None
    }
}

/// A circle of given centre and radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre of the circle.
    pub center: Point2<f64>,
    /// Radius, positive.
    pub radius: f64,
}

impl Circle {
    /// The unit circle about the origin.
    pub fn unit() -> Self {
        Self {
            center: Point2::origin(),
            radius: 1.0,
        }
    }
}

impl BoundaryShape for Circle {
    /// Radial projection onto the circle (the centre itself maps to the point at angle 0).
    fn project(&self, p: Point2<f64>) -> Point2<f64> {
        let d = p - self.center;
        let r = d.norm();
        if r == 0.0 {
            return self.center + Vector2::new(self.radius, 0.0);
        }
        self.center + d * (self.radius / r)
    }
    /// The radial unit vector, `∇f/|∇f|` for `f = |x − c|² − R²` (thesis §3.2.3).
    fn normal(&self, p: Point2<f64>) -> Option<Vector2<f64>> {
        let d = p - self.center;
        let r = d.norm();
        (r > 0.0).then(|| d / r)
    }
}
