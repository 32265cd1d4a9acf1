//! Finite elements for motile: Q1 on quadrilaterals, Gauss–Legendre quadrature, dof maps,
//! parallel assembly into a sparsity pattern built once, ready-made forms and norms.
//!
//! A model only writes its weak form: a kernel closure evaluated at a quadrature point, given
//! the trial and test functions. The [`Assembler`] owns everything derived from the topology
//! (pattern, scatter slots, scratch) and re-assembles into existing matrices, without
//! allocating, whenever the nodes or a coefficient field change.
//!
//! - [`gauss_legendre`], [`QuadratureRule`] (tensor rules on `[0,1]²`), [`EdgeRule`] (on edges);
//! - [`Q1Quad`] and [`Tabulation`]; [`CellValues`] and [`EdgeValues`], the per-cell and
//!   per-edge evaluation contexts (deal.II's `FEValues`);
//! - [`DofMap`] for [`Space::Scalar`] and [`Space::Vector`];
//! - [`Assembler`]: cell and boundary, bilinear and linear, scalar and vector forms, several
//!   matrices in one pass ([`Assembler::bilinear_many_into`], e.g. M and K after every motion);
//!   [`linear_combination_into`] for `3M + 2τK` on the shared pattern;
//! - [`apply_dirichlet`]: Dirichlet values imposed on an assembled system, keeping its
//!   pattern and symmetry;
//! - [`forms`]: mass, lumped mass, stiffness, weighted stiffness, loads, advection, the viscous
//!   operator of the force balance;
//! - [`integrate`], [`l2_norm`], [`h1_seminorm`], [`l2_error`], [`h1_error`], …, and for
//!   interleaved vector fields [`l2_error_vector`], [`h1_error_vector`], [`l2_norm_vector`],
//!   [`h1_seminorm_vector`];
//! - point evaluation of nodal fields: [`evaluate_at`], [`evaluate_vector_at`],
//!   [`evaluate_gradient_at`], and [`PointLocator`] for many points.
//!
//! # Conventions
//! - **Reference square** `[0, 1]²`, local vertices `0: (0,0)`, `1: (1,0)`, `2: (1,1)`,
//!   `3: (0,1)` (counter-clockwise, the mesh's VTK order); Q1 shape functions
//!   `[(1−ξ)(1−η), ξ(1−η), ξη, (1−ξ)η]`; local edge `k` runs from local vertex `k` to `k + 1 mod 4`.
//! - **Isoparametric map** with the Jacobian at every quadrature point; `det J ≤ 0` at any point
//!   is [`FemError::DegenerateCell`] naming the cell.
//! - **Finite results**: a NaN or infinite value in an assembled matrix or vector (a kernel
//!   that returned one, a cell too small or too large for `f64`) is [`FemError::NonFinite`]
//!   naming the lowest cell that contributes one, or [`FemError::NonFiniteSum`] naming the entry
//!   where finite contributions overflow.
//! - **Dofs**: scalar `dof = node`; vector **interleaved node-major** `dof = 2·node + c`, and
//!   locally `2a + c` for component `c` at local vertex `a`.
//! - **Kernels** take `(q, u, v)`: the quadrature point, the **trial** function, the **test**
//!   function, so `A[i][j] = a(φ_j, φ_i)`; linear kernels take `(q, v)`. The assembler multiplies
//!   by `JxW`. Coefficients come in through `q` (`q.value_of(&rho)`, `q.grad_of(&rho)`, `q.x()`,
//!   `q.x_ref()`). For vectors, `(∇β)_{rd} = ∂β_r/∂x_d`.
//! - **Determinism**: element matrices are computed in parallel; each matrix column then sums
//!   its cells' contributions in increasing cell order (columns in parallel), the order of a
//!   serial cell-by-cell scatter, so results are bit-identical for any number of threads.
//! - **No allocation on re-assembly**: the pattern and scatter plan are built by
//!   [`Assembler::new`]; the per-cell scratch by the first assembly that needs it.
//! - Matrices are faer's [`SparseMatrix`] (CSC, sorted row indices).
//!
//! # Example
//! Solve `−Δu + u = f` with natural boundary conditions on the unit square, `u = cos πx cos πy`:
//! ```
//! use motile_fem::{Assembler, QuadratureRule, faer, forms, l2_error, linear_combination_into};
//! use std::f64::consts::PI;
//! let mesh = motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 16, 16)?;
//! let mut asm = Assembler::scalar(&mesh)?;
//! let (mut m, mut k, mut a) = (asm.zero_matrix(), asm.zero_matrix(), asm.zero_matrix());
//! asm.bilinear_into(&mesh, &mut m, forms::mass())?;
//! asm.bilinear_into(&mesh, &mut k, forms::laplace())?;
//! linear_combination_into(&mut a, &[(1.0, &m), (1.0, &k)])?;
//! let exact = |p: motile_mesh::Point2<f64>| (PI * p.x).cos() * (PI * p.y).cos();
//! let b = asm.linear(&mesh, forms::load(|p| (1.0 + 2.0 * PI * PI) * exact(p)))?;
//! let lu = a.as_ref().sp_lu()?;
//! let mut u = b.clone();
//! faer::linalg::solvers::SolveCore::solve_in_place_with_conj(
//!     &lu, faer::Conj::No, faer::MatMut::from_column_major_slice_mut(&mut u, b.len(), 1));
//! let err = l2_error(&mesh, &QuadratureRule::gauss(4)?, &u, exact)?;
//! assert!(err < 5e-3, "{err}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod assembly;
mod dirichlet;
mod dofs;
mod element;
mod error;
mod failure;
mod field_load;
pub mod forms;
mod functionals;
mod locate;
mod pattern;
mod quadrature;
mod values;

pub use assembly::{Assembler, linear_combination_into};
pub use dirichlet::apply_dirichlet;
pub use dofs::{DofMap, Space};
pub use element::{Q1Quad, ReferenceElement, Tabulation};
pub use error::{FemError, Result};
pub use field_load::FieldLoad;
pub use functionals::{
    h1_error, h1_error_vector, h1_seminorm, h1_seminorm_vector, integral_of_field, integral_of_fn,
    integrate, integrate_boundary, l2_error, l2_error_vector, l2_norm, l2_norm_vector,
};
pub use locate::{PointLocator, evaluate_at, evaluate_gradient_at, evaluate_vector_at};
pub use quadrature::{EdgeRule, MAX_ORDER, QuadratureRule, gauss_legendre};
pub use values::{CellValues, EdgePoint, EdgeValues, QPoint, ShapeFn, VecShapeFn};

pub use motile_sparse::SparseMatrix;
/// The faer crate of [`SparseMatrix`] (re-exported from `motile-sparse`), for its sparse and
/// dense solvers on assembled matrices, as in the crate example.
pub use motile_sparse::faer;
