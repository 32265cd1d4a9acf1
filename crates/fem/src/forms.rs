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
//!
//! The forms of a nodal field ([`weighted_laplace_field`], [`advection`], [`load_field`],
//! [`divergence_load`]) take the mesh and return [`FemError::LengthMismatch`] unless the field has
//! one entry per mesh node. If the kernel is then assembled on a mesh with another number of
//! nodes (not the one it was checked against), the field's value at every point is NaN instead
//! of an out-of-bounds read or the wrong entries, and the assembly returns
//! [`FemError::NonFinite`] (for [`weighted_laplace_field`], provided `d(NaN)` is NaN, as for
//! any arithmetic expression of its argument). The guard is a comparison and selects at each
//! kernel call, not a branch (about 1 % more instructions for the assembly of
//! `weighted_laplace_field`; an early `return` cost 7 %).

use motile_mesh::QuadMesh;
use nalgebra::{Point2, Vector2};

use crate::error::{FemError, Result};
use crate::values::{EdgePoint, QPoint, ShapeFn, VecShapeFn};

/// `Ok` if `field` has one entry per node of `mesh`, else [`FemError::LengthMismatch`].
fn check_nodal<T>(what: &'static str, field: &[T], mesh: &QuadMesh) -> Result<()> {
    if field.len() == mesh.num_vertices() {
        Ok(())
    } else {
        Err(FemError::LengthMismatch {
            what,
            found: field.len(),
            expected: mesh.num_vertices(),
        })
    }
}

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

/// The weighted stiffness form `∫ D(ρ_h) ∇u·∇v` with `ρ_h` a nodal field of `mesh` interpolated
/// at the quadrature points, e.g. the myosin diffusivity `D(ρ_a) = 1/(1 + aρ_a)` (thesis 3.2.49).
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `field` has one entry per node of `mesh`. (On a mesh with
/// another number of nodes the field's value is NaN, and so is the kernel if `d(NaN)` is; see
/// the module docs.)
///
/// # Examples
/// ```
/// use motile_fem::{Assembler, FemError, forms};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 2, 2)?;
/// let mut asm = Assembler::scalar(&mesh)?;
/// let rho = vec![1.0; mesh.num_vertices()];
/// let s = asm.bilinear(&mesh, forms::weighted_laplace_field(&mesh, &rho, |r| 1.0 / (1.0 + r))?)?;
/// assert_eq!(s.nrows(), 9);
/// let short = forms::weighted_laplace_field(&mesh, &rho[1..], |r| r);
/// assert!(matches!(short, Err(FemError::LengthMismatch { found: 8, expected: 9, .. })));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn weighted_laplace_field<'a, D>(
    mesh: &QuadMesh,
    field: &'a [f64],
    d: D,
) -> Result<impl Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync + use<'a, D>>
where
    D: Fn(f64) -> f64 + Sync + 'a,
{
    check_nodal("field", field, mesh)?;
    Ok(move |q: &QPoint<'_>, u: ShapeFn, v: ShapeFn| d(q.value_of(field)) * u.grad.dot(&v.grad))
}

/// The advection form `∫ (w·∇u) v` for a nodal velocity field `w` of `mesh` (one `Vector2` per
/// node).
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `w` has one entry per node of `mesh`. (On a mesh with
/// another number of nodes the kernel is NaN; see the module docs.)
pub fn advection<'a>(
    mesh: &QuadMesh,
    w: &'a [Vector2<f64>],
) -> Result<impl Fn(&QPoint<'_>, ShapeFn, ShapeFn) -> f64 + Sync + use<'a>> {
    check_nodal("velocity field", w, mesh)?;
    Ok(move |q: &QPoint<'_>, u: ShapeFn, v: ShapeFn| q.point_value_of(w).dot(&u.grad) * v.value)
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

/// The load `∫ f_h v` for a nodal field `f_h` of `mesh` (interpolated at the quadrature points).
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `field` has one entry per node of `mesh`. (On a mesh with
/// another number of nodes the kernel is NaN; see the module docs.)
pub fn load_field<'a>(
    mesh: &QuadMesh,
    field: &'a [f64],
) -> Result<impl Fn(&QPoint<'_>, ShapeFn) -> f64 + Sync + use<'a>> {
    check_nodal("field", field, mesh)?;
    Ok(move |q: &QPoint<'_>, v: ShapeFn| q.value_of(field) * v.value)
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

/// The linear form `∫ f_h ∇·ψ` of an isotropic stress `f_h I` given as a nodal scalar field of
/// `mesh` (the active stress of the force balance; one entry per node, not per vector dof).
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `field` has one entry per node of `mesh`. (On a mesh with
/// another number of nodes the kernel is NaN; see the module docs.)
pub fn divergence_load<'a>(
    mesh: &QuadMesh,
    field: &'a [f64],
) -> Result<impl Fn(&QPoint<'_>, VecShapeFn) -> f64 + Sync + use<'a>> {
    check_nodal("field", field, mesh)?;
    Ok(move |q: &QPoint<'_>, v: VecShapeFn| q.value_of(field) * v.div())
}
