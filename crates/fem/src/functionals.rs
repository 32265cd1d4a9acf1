//! Integrals, norms and errors of finite-element fields.
//!
//! All of them are quadrature sums `Σ_cells Σ_q JxW_q g(x_q)` with the given rule on the current
//! coordinates. Cells are summed in fixed blocks whose partial sums are added in order, so the
//! result does not depend on the number of threads. Errors against exact solutions use the exact
//! function at the mapped quadrature points: pick a rule of higher order than the one used to
//! assemble (e.g. `gauss(4)` for Q1) so that the quadrature error is negligible. An exact
//! function that returns a NaN or infinite value at a quadrature point is
//! [`FemError::NonFiniteExact`] naming the point and its cell, not a NaN error.
//!
//! Vector fields are interleaved as the vector dofs, `u[2·node + c]` for component `c`; their
//! gradients follow the convention of the vector forms, `(∇u)_{rd} = ∂u_r/∂x_d` (row `r` is the
//! gradient of component `r`), and their norms are those of the whole vector, e.g.
//! `‖u‖²_{L²} = ‖u_0‖²_{L²} + ‖u_1‖²_{L²}`.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use motile_mesh::QuadMesh;
use nalgebra::{Matrix2, Point2, Vector2};

use crate::element::{Q1Quad, Tabulation};
use crate::error::{FemError, Result, check_len};
use crate::quadrature::{EdgeRule, QuadratureRule};
use crate::values::{EdgePoint, EdgeTabulation, QPoint, for_cell_points, map_gradients, positive};

/// Cells per block of the deterministic sum.
const BLOCK: usize = 1024;

/// `∫_Ω g dx`, with `g` evaluated at every quadrature point of every cell.
///
/// # Errors
/// [`FemError::DegenerateCell`] naming the lowest cell with `det J ≤ 0` at a point.
///
/// # Examples
/// ```
/// use motile_fem::{QuadratureRule, integrate};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 3, 3)?;
/// let m = integrate(&mesh, &QuadratureRule::gauss(2)?, |q| q.x().x)?;
/// assert!((m - 2.0).abs() < 1e-14); // ∫ x over [0,2]×[0,1]
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn integrate<G>(mesh: &QuadMesh, rule: &QuadratureRule, g: G) -> Result<f64>
where
    G: Fn(&QPoint<'_>) -> f64 + Sync,
{
    try_integrate(mesh, rule, |q| Ok(g(q)))
}

/// [`integrate`] of a fallible integrand: the first error in cell order (and, within the cell,
/// in point order) is returned, as is a degenerate cell met before it.
fn try_integrate<G>(mesh: &QuadMesh, rule: &QuadratureRule, g: G) -> Result<f64>
where
    G: Fn(&QPoint<'_>) -> Result<f64> + Sync,
{
    let tab = Tabulation::new(&Q1Quad, rule);
    let (x, reference, cells) = (mesh.vertices(), mesh.reference_vertices(), mesh.cells());
    let block = |b: usize| -> Result<f64> {
        let mut s = 0.0;
        for c in (b * BLOCK..(b + 1) * BLOCK).take_while(|&c| c < cells.len()) {
            let mut failed = None;
            let degenerate = for_cell_points((x, reference, cells), &tab, c, |qp| {
                if failed.is_none() {
                    match g(qp) {
                        Ok(v) => s += qp.jxw * v,
                        Err(e) => failed = Some(e),
                    }
                }
            });
            if let Some(e) = failed {
                return Err(e);
            }
            if let Some((point, jacobian)) = degenerate {
                return Err(FemError::DegenerateCell {
                    cell: c,
                    point,
                    jacobian,
                });
            }
        }
        Ok(s)
    };
    let nb = cells.len().div_ceil(BLOCK);
    #[cfg(feature = "parallel")]
    let parts: Vec<Result<f64>> = (0..nb).into_par_iter().map(block).collect();
    #[cfg(not(feature = "parallel"))]
    let parts: Vec<Result<f64>> = (0..nb).map(block).collect();
    // The first error in cell order is the lowest failing cell.
    let mut s = 0.0;
    for p in parts {
        s += p?;
    }
    Ok(s)
}

/// `∮_∂Ω g ds` over the boundary edges, with `g` evaluated at every point of `rule`.
///
/// # Errors
/// [`FemError::DegenerateEdge`] for an edge of zero length, [`FemError::DegenerateCell`] for a
/// degenerate owning cell.
pub fn integrate_boundary<G>(mesh: &QuadMesh, rule: &EdgeRule, g: G) -> Result<f64>
where
    G: Fn(&EdgePoint<'_>) -> f64,
{
    let tab = EdgeTabulation::new(rule);
    let x = mesh.vertices();
    let mut s = 0.0;
    for (e, be) in mesh.boundary_edges().iter().enumerate() {
        let len = mesh.boundary_edge_length(e);
        if !positive(len) {
            return Err(FemError::DegenerateEdge {
                edge: e,
                cell: be.cell,
            });
        }
        let normal = mesh.boundary_edge_normal(e);
        let nodes = &mesh.cells()[be.cell];
        let corners: [Point2<f64>; 4] = nodes.map(|v| x[v]);
        let et = &tab.edges[be.local];
        for q in 0..et.len() {
            let (det, grads) = map_gradients(&corners, &et.ref_grads[q]);
            if !positive(det) {
                return Err(FemError::DegenerateCell {
                    cell: be.cell,
                    point: q,
                    jacobian: det,
                });
            }
            let ep = EdgePoint {
                edge: e,
                cell: be.cell,
                local: be.local,
                index: q,
                t: tab.t[q],
                xi: et.points[q],
                jxw: tab.weights[q] * len,
                normal,
                values: &et.values[q],
                grads: &grads,
                corners: &corners,
                nodes,
                reference: mesh.reference_vertices(),
            };
            s += ep.jxw * g(&ep);
        }
    }
    Ok(s)
}

/// [`FemError::LengthMismatch`] unless `u` has one entry per node.
pub(crate) fn check_field(mesh: &QuadMesh, u: &[f64]) -> Result<()> {
    check_len("nodal field", u.len(), mesh.num_vertices())
}

/// `∫_Ω u_h dx` of a nodal field.
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `u` has one entry per node; [`FemError::DegenerateCell`].
pub fn integral_of_field(mesh: &QuadMesh, rule: &QuadratureRule, u: &[f64]) -> Result<f64> {
    check_field(mesh, u)?;
    integrate(mesh, rule, |q| q.value_of(u))
}

/// `∫_Ω f(x) dx` of a function of the physical point.
///
/// # Errors
/// [`FemError::DegenerateCell`].
pub fn integral_of_fn<F>(mesh: &QuadMesh, rule: &QuadratureRule, f: F) -> Result<f64>
where
    F: Fn(Point2<f64>) -> f64 + Sync,
{
    integrate(mesh, rule, |q| f(q.x()))
}

/// `‖u_h‖_{L²}`.
///
/// # Errors
/// As [`integral_of_field`].
pub fn l2_norm(mesh: &QuadMesh, rule: &QuadratureRule, u: &[f64]) -> Result<f64> {
    check_field(mesh, u)?;
    Ok(integrate(mesh, rule, |q| q.value_of(u).powi(2))?.sqrt())
}

/// `|u_h|_{H¹} = ‖∇u_h‖_{L²}`.
///
/// # Errors
/// As [`integral_of_field`].
pub fn h1_seminorm(mesh: &QuadMesh, rule: &QuadratureRule, u: &[f64]) -> Result<f64> {
    check_field(mesh, u)?;
    Ok(integrate(mesh, rule, |q| q.grad_of(u).norm_squared())?.sqrt())
}

/// `exact`'s value at the quadrature point `q`, or [`FemError::NonFiniteExact`] if a component
/// is NaN or infinite.
fn finite_exact<const N: usize>(
    q: &QPoint<'_>,
    what: &'static str,
    values: [f64; N],
) -> Result<[f64; N]> {
    match values.iter().find(|v| !v.is_finite()) {
        None => Ok(values),
        Some(&value) => {
            let x = q.x();
            Err(FemError::NonFiniteExact {
                what,
                cell: q.cell,
                x: [x.x, x.y],
                value,
            })
        }
    }
}

/// `‖u_h − u‖_{L²}` against an exact solution `u(x)`.
///
/// # Errors
/// [`FemError::NonFiniteExact`] naming the lowest cell (and the point) where `exact` returns a
/// NaN or infinite value; otherwise as [`integral_of_field`].
pub fn l2_error<F>(mesh: &QuadMesh, rule: &QuadratureRule, u: &[f64], exact: F) -> Result<f64>
where
    F: Fn(Point2<f64>) -> f64 + Sync,
{
    check_field(mesh, u)?;
    Ok(try_integrate(mesh, rule, |q| {
        let [e] = finite_exact(q, "exact solution", [exact(q.x())])?;
        Ok((q.value_of(u) - e).powi(2))
    })?
    .sqrt())
}

/// `|u_h − u|_{H¹} = ‖∇u_h − ∇u‖_{L²}` against the exact gradient `∇u(x)`.
///
/// # Errors
/// [`FemError::NonFiniteExact`] naming the lowest cell (and the point) where `exact_grad`
/// returns a NaN or infinite component; otherwise as [`integral_of_field`].
pub fn h1_error<F>(mesh: &QuadMesh, rule: &QuadratureRule, u: &[f64], exact_grad: F) -> Result<f64>
where
    F: Fn(Point2<f64>) -> Vector2<f64> + Sync,
{
    check_field(mesh, u)?;
    Ok(try_integrate(mesh, rule, |q| {
        let g = exact_grad(q.x());
        let [gx, gy] = finite_exact(q, "exact gradient", [g.x, g.y])?;
        Ok((q.grad_of(u) - Vector2::new(gx, gy)).norm_squared())
    })?
    .sqrt())
}

/// [`FemError::LengthMismatch`] unless `u` has two entries per node.
pub(crate) fn check_vector_field(mesh: &QuadMesh, u: &[f64]) -> Result<()> {
    check_len("nodal vector field", u.len(), 2 * mesh.num_vertices())
}

/// `‖u_h‖_{L²} = (∫_Ω |u_h|² dx)^{1/2}` of an interleaved vector field (`u[2·node + c]`).
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `u` has two entries per node; [`FemError::DegenerateCell`].
pub fn l2_norm_vector(mesh: &QuadMesh, rule: &QuadratureRule, u: &[f64]) -> Result<f64> {
    check_vector_field(mesh, u)?;
    Ok(integrate(mesh, rule, |q| q.vector_value_of(u).norm_squared())?.sqrt())
}

/// `|u_h|_{H¹} = ‖∇u_h‖_{L²}` (Frobenius norm of the gradient) of an interleaved vector field.
///
/// # Errors
/// As [`l2_norm_vector`].
pub fn h1_seminorm_vector(mesh: &QuadMesh, rule: &QuadratureRule, u: &[f64]) -> Result<f64> {
    check_vector_field(mesh, u)?;
    Ok(integrate(mesh, rule, |q| q.vector_grad_of(u).norm_squared())?.sqrt())
}

/// `‖u_h − u‖_{L²} = (∫_Ω |u_h − u|² dx)^{1/2}` of an interleaved vector field
/// (`u[2·node + c]`) against an exact vector solution `u(x)`: the square root of the sum of the
/// squared [`l2_error`]s of the two components.
///
/// # Errors
/// [`FemError::LengthMismatch`] unless `u` has two entries per node;
/// [`FemError::NonFiniteExact`] naming the lowest cell (and the point) where `exact` returns a
/// NaN or infinite component; [`FemError::DegenerateCell`].
///
/// # Examples
/// ```
/// use motile_fem::{QuadratureRule, l2_error_vector};
/// use motile_mesh::{Point2, Vector2};
/// let mesh = motile_mesh::rectangle([0.0, 0.0], [2.0, 1.0], 4, 2)?;
/// // The bilinear field (xy, 1 − x) interpolated at the nodes, dof 2·node + c.
/// let f = |p: Point2<f64>| Vector2::new(p.x * p.y, 1.0 - p.x);
/// let u: Vec<f64> = mesh.vertices().iter().flat_map(|&p| [f(p).x, f(p).y]).collect();
/// let err = l2_error_vector(&mesh, &QuadratureRule::gauss(3)?, &u, f)?;
/// assert!(err < 1e-14); // Q1 represents it exactly
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn l2_error_vector<F>(
    mesh: &QuadMesh,
    rule: &QuadratureRule,
    u: &[f64],
    exact: F,
) -> Result<f64>
where
    F: Fn(Point2<f64>) -> Vector2<f64> + Sync,
{
    check_vector_field(mesh, u)?;
    Ok(try_integrate(mesh, rule, |q| {
        let e = exact(q.x());
        let [ex, ey] = finite_exact(q, "exact solution", [e.x, e.y])?;
        Ok((q.vector_value_of(u) - Vector2::new(ex, ey)).norm_squared())
    })?
    .sqrt())
}

/// `|u_h − u|_{H¹} = ‖∇u_h − ∇u‖_{L²}` (Frobenius norm) of an interleaved vector field against
/// the exact gradient `∇u(x)`, with **rows = components**: `exact_grad(x)[(r, d)] = ∂u_r/∂x_d`
/// (the convention of the vector forms). The square root of the sum of the squared
/// [`h1_error`]s of the two components, component `r` against row `r`.
///
/// # Errors
/// As [`l2_error_vector`], for `exact_grad`.
pub fn h1_error_vector<F>(
    mesh: &QuadMesh,
    rule: &QuadratureRule,
    u: &[f64],
    exact_grad: F,
) -> Result<f64>
where
    F: Fn(Point2<f64>) -> Matrix2<f64> + Sync,
{
    check_vector_field(mesh, u)?;
    Ok(try_integrate(mesh, rule, |q| {
        let g = exact_grad(q.x());
        let [g00, g01, g10, g11] = finite_exact(
            q,
            "exact gradient",
            [g[(0, 0)], g[(0, 1)], g[(1, 0)], g[(1, 1)]],
        )?;
        let exact = Matrix2::new(g00, g01, g10, g11);
        Ok((q.vector_grad_of(u) - exact).norm_squared())
    })?
    .sqrt())
}
