//! Ready-made kernels for [`Assembler`](crate::Assembler).
//!
//! Each function returns a closure with the argument order of the assembler: `(q, u, v)` — trial
//! `u`, then test `v` — for bilinear forms, `(q, v)` for linear forms, and an
//! [`EdgePoint`] instead of a [`QPoint`] on boundary edges. The assembler supplies `JxW`.
//!
//! | function | form | space |
//! |---|---|---|
//! | [`mass`] | `∫ u v` | scalar |
//! | [`laplace`] | `∫ ∇u·∇v` (stiffness) | scalar |
//! | [`weighted_laplace`] | `∫ d(x) ∇u·∇v` | scalar |
//! | [`weighted_laplace_field`] | `∫ D(ρ_h) ∇u·∇v`, e.g. `D(ρ) = 1/(1 + aρ)` | scalar |
//! | [`advection`] | `∫ (w·∇u) v` for a nodal velocity `w` | scalar |
//! | [`lumped_mass`] | `m_i = ∫ φ_i` (row sums of `M`), linear | scalar or vector |
//! | [`load`] | `∫ f(x) v`, linear | scalar |
//! | [`load_field`] | `∫ f_h v` for a nodal field, linear | scalar |
//! | [`neumann`] | `∮ g v ds`, boundary linear | scalar |
//! | [`viscous_stress`] | `∫ (∇β + ∇βᵀ):∇ψ + ζ ∫ β·ψ` | vector |
//! | [`vector_mass`] | `∫ β·ψ` | vector |
//! | [`divergence_load`] | `∫ f_h ∇·ψ` for a nodal scalar `f_h`, linear | vector |

use nalgebra::{Point2, Vector2};

use crate::values::{EdgePoint, QPoint, ShapeFn, VecShapeFn};

/// The mass form `∫ u v`.
pub fn mass() -> impl Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync + Copy {
    |_, u, v| u.value * v.value
}

/// The stiffness form `∫ ∇u·∇v` (the Laplacian with natural boundary conditions).
pub fn laplace() -> impl Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync + Copy {
    |_, u, v| u.grad.dot(&v.grad)
}

/// The weighted stiffness form `∫ d(x) ∇u·∇v` for a coefficient evaluated at each quadrature
/// point.
pub fn weighted_laplace<D>(d: D) -> impl Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync
where
    D: Fn(&QPoint<'_>) -> f64 + Sync,
{
    move |q, u, v| d(q) * u.grad.dot(&v.grad)
}

/// The weighted stiffness form `∫ D(ρ_h) ∇u·∇v` with `ρ_h` a nodal field interpolated at the
/// quadrature points, e.g. the myosin diffusivity `D(ρ_a) = 1/(1 + aρ_a)` (thesis 3.2.49).
///
/// # Panics
/// During assembly, if `field` has fewer entries than the mesh has nodes.
pub fn weighted_laplace_field<'a, D>(
    field: &'a [f64],
    d: D,
) -> impl Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync + 'a
where
    D: Fn(f64) -> f64 + Sync + 'a,
{
    move |q, u, v| d(q.value_of(field)) * u.grad.dot(&v.grad)
}

/// The advection form `∫ (w·∇u) v` for a nodal velocity field `w` (one `Vector2` per node).
///
/// # Panics
/// During assembly, if `w` has fewer entries than the mesh has nodes.
pub fn advection(w: &[Vector2<f64>]) -> impl Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync + '_ {
    move |q, u, v| q.point_value_of(w).dot(&u.grad) * v.value
}

/// The row sums of the mass matrix as a linear form, `m_i = ∫ φ_i` (since `Σ_j φ_j = 1`): the
/// lumped mass, assembled with [`Assembler::linear_into`](crate::Assembler::linear_into).
pub fn lumped_mass() -> impl Fn(&QPoint<'_>, ShapeFn) -> f64 + Sync + Copy {
    |_, v| v.value
}

/// The vector lumped mass `∫ ψ·1` for each vector dof (both components of a node get `∫ φ_a`).
pub fn vector_lumped_mass() -> impl Fn(&QPoint<'_>, VecShapeFn) -> f64 + Sync + Copy {
    |_, v| v.value.x + v.value.y
}

/// The load `∫ f(x) v` for a function of the physical point.
pub fn load<F>(f: F) -> impl Fn(&QPoint<'_>, ShapeFn) -> f64 + Sync
where
    F: Fn(Point2<f64>) -> f64 + Sync,
{
    move |q, v| f(q.x()) * v.value
}

/// The load `∫ f_h v` for a nodal field `f_h` (interpolated at the quadrature points).
///
/// # Panics
/// During assembly, if `field` has fewer entries than the mesh has nodes.
pub fn load_field(field: &[f64]) -> impl Fn(&QPoint<'_>, ShapeFn) -> f64 + Sync + '_ {
    move |q, v| q.value_of(field) * v.value
}

/// Neumann data `∮ g v ds` on the boundary edges.
pub fn neumann<G>(g: G) -> impl Fn(&EdgePoint<'_>, ShapeFn) -> f64 + Sync
where
    G: Fn(&EdgePoint<'_>) -> f64 + Sync,
{
    move |e, v| g(e) * v.value
}

/// The viscous operator of the force balance, `∫ (∇β + ∇βᵀ):∇ψ + ζ ∫ β·ψ` (thesis 3.2.92 with the
/// substrate friction of SPEC §5.4). With `zeta = 0` its null space is the three rigid motions;
/// with `zeta > 0` it is symmetric positive definite.
pub fn viscous_stress(
    zeta: f64,
) -> impl Fn(&QPoint<'_>, VecShapeFn, VecShapeFn) -> f64 + Sync + Copy {
    move |_, u, v| {
        let s = u.grad + u.grad.transpose();
        s.component_mul(&v.grad).sum() + zeta * u.value.dot(&v.value)
    }
}

/// The vector mass form `∫ β·ψ`.
pub fn vector_mass() -> impl Fn(&QPoint<'_>, VecShapeFn, VecShapeFn) -> f64 + Sync + Copy {
    |_, u, v| u.value.dot(&v.value)
}

/// The linear form `∫ f_h ∇·ψ` of an isotropic stress `f_h I` given as a nodal scalar field
/// (the active stress of the force balance).
///
/// # Panics
/// During assembly, if `field` has fewer entries than the mesh has nodes.
pub fn divergence_load(field: &[f64]) -> impl Fn(&QPoint<'_>, VecShapeFn) -> f64 + Sync + '_ {
    move |q, v| q.value_of(field) * v.div()
}
