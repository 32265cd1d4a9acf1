//! Sparse direct solvers: faer's supernodal/simplicial Cholesky `LLᵀ` and LU with partial
//! pivoting.
//!
//! The symbolic analysis (fill-reducing ordering — AMD for Cholesky, COLAMD for LU — elimination
//! tree, supernodes) is computed once in [`DirectSolver::cholesky`]/[`DirectSolver::lu`] and
//! reused for the lifetime of the solver, i.e. while the pattern is unchanged.
//!
//! **When is the numeric factorisation redone?** [`update`](LinearSolver::update) compares the
//! new values bit for bit with the values last factorised (one pass over `nnz` doubles, far
//! cheaper than a factorisation) and refactorises only if any differs. A fixed-domain model can
//! therefore call `update` every step and pay for one factorisation per run;
//! [`DirectSolver::factorizations`] counts them. A refused update (another pattern, a
//! non-finite value, a failed factorisation) makes every solve an error until an update
//! succeeds, as [`LinearSolver::update`] documents: the factor of the previous matrix is never
//! used in place of the refused one.
//!
//! Cholesky reads only the lower triangle (`Side::Lower`); a matrix that is not symmetric to
//! [`SYMMETRY_TOLERANCE`](crate::SYMMETRY_TOLERANCE) is [`SolverError::NotSymmetric`] and a
//! non-positive pivot [`SolverError::NotPositiveDefinite`]. LU reports a structurally
//! singular matrix, and one with an exactly zero pivot, as [`SolverError::Singular`].
//!
//! A matrix that is singular to rounding (a Neumann Laplacian, `[[1,2,3],[4,5,6],[7,8,9]]`)
//! factorises with a pivot of rounding size, and a solve would return huge numbers. That is
//! [`SolverError::NumericallySingular`], found **at factorisation** whether or not the residual
//! check is on:
//! - Cholesky (simplicial or supernodal factor): a pivot `L_jj²/a_jj` of the diagonally scaled
//!   matrix below `n·ε`, which means `κ(D^{-1/2} A D^{-1/2}) > 1/(n·ε)`. One pass over the
//!   diagonal of `L`.
//! - LU: faer 0.24 exposes neither `U` nor whether it chose a simplicial or a supernodal
//!   factor (forcing the simplicial one, whose `U` is readable, made factorisations ~10×
//!   slower at 20,000 unknowns), so the pivots cannot be read. Instead a condition estimate
//!   (the first step of Hager's estimator, as in LAPACK's dlacn2: one solve with `A` and one
//!   with `Aᵀ`) bounds the condition number `κ₁` of the column-scaled matrix `A C` (every
//!   column scaled to largest entry 1: partial pivoting does not depend on the column scaling)
//!   from below: a bound above `1/(n·ε)` is refused, much as LAPACK's dgesvx reports a matrix
//!   "singular to working precision" from its condition estimate. Two substitutions and one
//!   pass over the entries per factorisation. Partial pivoting does depend on the scaling of
//!   the rows, and so does this test: a matrix with rows of wildly different sizes (1e-20
//!   next to 1) may be refused though its rows could be scaled to a well-conditioned one;
//!   scale such rows before factorising.
//!
//! Both tests only refuse matrices whose condition number they prove too large (a badly scaled
//! but well-conditioned matrix passes); an ill-conditioned matrix they miss is still caught by
//! the residual check when it is on (relative residual above
//! [`RESIDUAL_LIMIT`](crate::RESIDUAL_LIMIT), or NaN: one that cannot be evaluated, the product
//! `A x` overflowing, is not taken as small; the norms are scaled, so a right-hand side of any
//! size is checked). Every solve, checked or not, scans its solution
//! (O(n)): a non-finite one (overflow, or a singularity the tests missed) is
//! [`SolverError::Singular`], never an `Ok`.
//!
//! A simplicial Cholesky factor (faer's choice for the thesis-size meshes) is applied by our own
//! single-right-hand-side substitution after re-laying it out by fundamental supernodes
//! (`supernodal`: dense diagonal blocks and dense off-diagonal panels, `u32` row indices read
//! once per supernode, four columns per pass, the diagonal kept inverted); other factors use
//! faer's solves. On the thesis system (5185 unknowns, 178,534 entries in `L`, 2642
//! supernodes) back-to-back runs measured 10–20 % less time per solve than the
//! column-by-column substitution for the first supernodal version, and the four-column passes
//! with the inverted diagonal another ~20 % (268 → 204 µs per substitution, 2.92 → 2.53
//! million instructions under callgrind).
//!
//! Each solve also computes the true residual `‖b − A x‖/‖b‖` (one sparse product, formed by
//! rows when `A` is exactly symmetric, see [`SparseMatrix::is_symmetric`]), reported in
//! [`SolveInfo::rel_residual`]; `iterations` is 0. A time loop that does not read it turns the
//! check off ([`DirectSolver::with_residual_check`], `SolverConfig::check_residual`): on the
//! thesis system the product is about a fifth of the substitution's instructions. A non-finite
//! solution is [`SolverError::Singular`] either way; for Cholesky, backward stability bounds
//! the residual by a modest multiple of machine precision once the factorisation succeeded,
//! and the pivot test has refused the matrices whose solution would have no correct digit.
//! Everything runs single-threaded (`Par::Seq`), so results are bitwise reproducible.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltError as DenseLltError;
use faer::sparse::linalg::LuError;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::linalg::lu::{NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::{Conj, MatMut, Par, Side};

use crate::csr::{check_finite, check_len, mul, norm2_robust};
use crate::supernodal::Supernodal;
use crate::{LinearSolver, Result, SolveInfo, SolverError, SparseMatrix};
use motile_sparse::Index;

#[derive(Debug)]
enum Factor {
    Llt {
        symbolic: SymbolicCholesky<Index>,
        l: Vec<f64>,
    },
    Lu {
        symbolic: SymbolicLu<Index>,
        numeric: NumericLu<Index, f64>,
    },
}

/// A sparse direct solver (Cholesky or LU) on a fixed pattern.
pub struct DirectSolver {
    /// Pattern and the values last factorised.
    a: SparseMatrix,
    /// Whether `a` is exactly symmetric: the residual check's product `A x` is then formed by
    /// rows (checked whenever the values change; one pass, cheap next to a factorisation).
    symmetric: bool,
    factor: Factor,
    factor_buf: MemBuffer,
    solve_buf: MemBuffer,
    factored: bool,
    factorizations: usize,
    /// Whether [`LinearSolver::solve`] computes the true residual.
    check_residual: bool,
    r: Vec<f64>,
    /// Scratch of the simplicial solve: the permuted right-hand side.
    y: Vec<f64>,
    /// Why the last [`update`](LinearSolver::update) failed, if it did: solves are refused
    /// until an update succeeds (the factor is of the previous matrix, or of none).
    failed_update: Option<SolverError>,
    /// For a simplicial `L`: its supernodal layout for the solves (structure found once in
    /// [`DirectSolver::cholesky`], values refilled after every factorisation).
    supernodal: Option<Supernodal>,
}

impl std::fmt::Debug for DirectSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DirectSolver")
            .field("method", &self.context())
            .field("n", &self.a.nrows())
            .field("nnz", &self.a.val().len())
            .field("factorizations", &self.factorizations)
            .finish_non_exhaustive()
    }
}

fn oom(context: &'static str) -> SolverError {
    SolverError::OutOfMemory { context }
}

impl DirectSolver {
    /// Sets up a sparse Cholesky solver for the pattern of the symmetric matrix `a` (lower
    /// triangle read) and factorises it.
    ///
    /// # Errors
    /// [`SolverError::DimensionMismatch`] for a non-square matrix, [`SolverError::NonFinite`],
    /// [`SolverError::NotSymmetric`] (also from later updates),
    /// [`SolverError::NotPositiveDefinite`], [`SolverError::OutOfMemory`].
    pub fn cholesky(a: &SparseMatrix) -> Result<Self> {
        check_len("matrix columns", a.nrows(), a.ncols())?;
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(|_| oom("cholesky"))?;
        let factor_req =
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let solve_req = symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
        let l = vec![0.0; symbolic.len_val()];
        // The pattern of L never changes: its supernodes are found once.
        let supernodal = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => Supernodal::new(s.col_ptr(), s.row_idx()),
            SymbolicCholeskyRaw::Supernodal(_) => None,
        };
        Self::finish(
            a,
            Factor::Llt { symbolic, l },
            supernodal,
            factor_req,
            solve_req,
            "cholesky",
        )
    }

    /// Sets up a sparse LU solver for the pattern of the square matrix `a` and factorises it.
    ///
    /// # Errors
    /// [`SolverError::DimensionMismatch`] for a non-square matrix, [`SolverError::NonFinite`],
    /// [`SolverError::Singular`], [`SolverError::OutOfMemory`].
    pub fn lu(a: &SparseMatrix) -> Result<Self> {
        check_len("matrix columns", a.nrows(), a.ncols())?;
        let symbolic =
            factorize_symbolic_lu(a.symbolic(), Default::default()).map_err(|_| oom("lu"))?;
        let factor_req = symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default());
        // The condition estimate after each factorisation also solves with Aᵀ.
        let solve_req = symbolic
            .solve_in_place_scratch::<f64>(1, Par::Seq)
            .or(symbolic.solve_transpose_in_place_scratch::<f64>(1, Par::Seq));
        let numeric = NumericLu::new();
        Self::finish(
            a,
            Factor::Lu { symbolic, numeric },
            None,
            factor_req,
            solve_req,
            "lu",
        )
    }

    fn finish(
        a: &SparseMatrix,
        factor: Factor,
        supernodal: Option<Supernodal>,
        factor_req: faer::dyn_stack::StackReq,
        solve_req: faer::dyn_stack::StackReq,
        context: &'static str,
    ) -> Result<Self> {
        let mut s = Self {
            a: a.clone(),
            symmetric: a.is_symmetric(),
            factor,
            factor_buf: MemBuffer::try_new(factor_req).map_err(|_| oom(context))?,
            solve_buf: MemBuffer::try_new(solve_req).map_err(|_| oom(context))?,
            factored: false,
            factorizations: 0,
            check_residual: true,
            r: vec![0.0; a.nrows()],
            y: vec![0.0; a.nrows()],
            supernodal,
            failed_update: None,
        };
        check_finite("matrix", a.val())?;
        s.factorize()?;
        Ok(s)
    }

    /// The same solver with the residual check after every solve on (the default) or off;
    /// off, [`SolveInfo::rel_residual`] is NaN and a solve costs one sparse product less.
    pub fn with_residual_check(mut self, on: bool) -> Self {
        self.check_residual = on;
        self
    }

    /// How many numeric factorisations have been computed since construction.
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// The number of stored entries of the Cholesky factor `L` (its fill; a substitution
    /// reads each once forward and once backward); `None` for LU.
    pub fn factor_entries(&self) -> Option<usize> {
        match &self.factor {
            Factor::Llt { symbolic, .. } => Some(symbolic.len_val()),
            Factor::Lu { .. } => None,
        }
    }

    fn factorize(&mut self) -> Result<()> {
        self.factored = false;
        let stack = MemStack::new(&mut self.factor_buf);
        match &mut self.factor {
            Factor::Llt { symbolic, l } => {
                // faer reads only the lower triangle: without this, a non-symmetric matrix
                // would be solved as the symmetric one its lower triangle describes.
                crate::check_symmetric(&self.a, self.symmetric, "cholesky")?;
                symbolic
                    .factorize_numeric_llt::<f64>(
                        l,
                        self.a.as_ref(),
                        Side::Lower,
                        Default::default(),
                        Par::Seq,
                        stack,
                        Default::default(),
                    )
                    .map_err(|e| match e {
                        DenseLltError::NonPositivePivot { index } => {
                            // faer counts the pivot in its fill-reducing order, from 1 for the
                            // simplicial factor and from 0 for the supernodal one: name the
                            // row of the matrix given instead.
                            let k = match symbolic.raw() {
                                SymbolicCholeskyRaw::Simplicial(_) => index.saturating_sub(1),
                                SymbolicCholeskyRaw::Supernodal(_) => index,
                            };
                            let row = symbolic
                                .perm()
                                .and_then(|p| p.arrays().0.get(k).map(|&f| f as usize))
                                .unwrap_or(k);
                            SolverError::NotPositiveDefinite {
                                context: "cholesky",
                                index: row,
                            }
                        }
                    })?;
                // The diagonal of L, by column of the permuted matrix.
                let diag_l: Vec<f64> = match symbolic.raw() {
                    SymbolicCholeskyRaw::Simplicial(s) => {
                        if let Some(sn) = self.supernodal.as_mut() {
                            sn.refill(s.col_ptr(), l);
                        }
                        // The diagonal is the first entry of each column.
                        let cp = s.col_ptr();
                        (0..s.ncols())
                            .map(|j| l.get(cp[j] as usize).copied().unwrap_or(f64::NAN))
                            .collect()
                    }
                    SymbolicCholeskyRaw::Supernodal(s) => {
                        // Each supernode is a dense block whose leading square is the
                        // diagonal block.
                        let factor = SupernodalLltRef::new(s, l);
                        let mut d = Vec::with_capacity(s.ncols());
                        for k in 0..s.n_supernodes() {
                            let block = factor.supernode(k).val();
                            d.extend((0..block.ncols()).map(|c| block[(c, c)]));
                        }
                        d
                    }
                };
                // Pivots of the diagonally scaled matrix Â = D^{-1/2} A D^{-1/2} (Cholesky
                // commutes with the scaling): L_jj²/a_jj. Each is at least λ_min(Â), and
                // λ_max(Â) ≥ 1, so a pivot below n·ε means κ(Â) > 1/(n·ε): no digit of the
                // solution is right (a singular matrix such as a pure Neumann Laplacian ends
                // with a pivot of rounding size instead of failing). A badly scaled but
                // well-conditioned Â is not refused.
                let diag = diagonal(&self.a);
                let fwd = symbolic.perm().map(|p| p.arrays().0);
                let ratio = diag_l
                    .iter()
                    .enumerate()
                    .filter_map(|(j, &d)| {
                        let orig = fwd.map_or(j, |f| f[j] as usize);
                        let a = *diag.get(orig)?;
                        (a > 0.0).then(|| d * d / a)
                    })
                    .fold(f64::INFINITY, f64::min);
                let n = self.a.nrows() as f64;
                if ratio < n * f64::EPSILON {
                    return Err(SolverError::NumericallySingular {
                        context: "cholesky",
                        what: "smallest pivot L_jj²/a_jj",
                        value: ratio,
                    });
                }
            }
            Factor::Lu { symbolic, numeric } => {
                let lu = symbolic
                    .factorize_numeric_lu::<f64>(
                        numeric,
                        self.a.as_ref(),
                        Par::Seq,
                        stack,
                        Default::default(),
                    )
                    .map_err(|e| match e {
                        LuError::SymbolicSingular { .. } => SolverError::Singular { context: "lu" },
                        LuError::Generic(_) => oom("lu"),
                    })?;
                // faer exposes neither U nor which kind of factor it chose, so the pivots
                // cannot be read: a condition estimate from two substitutions is used instead
                // (the first step of Hager's estimator, LAPACK's dlacn2), for the column-scaled
                // matrix Â = A C (every column scaled to largest entry 1; partial pivoting is
                // invariant under column scaling, as Cholesky is under the symmetric one). For
                // B = Â⁻¹: y = Bβ with a generic β, ξ = sign(y), z = Bᵀξ; then ‖z‖∞ ≤ ‖B‖₁
                // (each |z_j| is at most a column sum of |B|), so κ₁(Â) ≥ ‖Â‖₁·‖z‖∞. A value
                // 1/(‖Â‖₁·‖z‖∞) below n·ε means κ₁(Â) > 1/(n·ε), as for the Cholesky pivot; a
                // (numerically) singular matrix gives a huge z. Only a proven large condition
                // number is refused: a matrix badly scaled by columns but well conditioned
                // passes.
                let Some(scales) = ColumnScales::of(&self.a) else {
                    // A zero column.
                    return Err(SolverError::Singular { context: "lu" });
                };
                let n = self.y.len();
                // x = A⁻¹β (y = C⁻¹x has the signs of x: the scales are positive).
                probe_rhs(&mut self.y);
                lu.solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut self.y, n, 1),
                    Par::Seq,
                    MemStack::new(&mut self.solve_buf),
                );
                // An exactly zero pivot gives infinities: singular, as a solve would say.
                if self.y.iter().any(|y| !y.is_finite()) {
                    return Err(SolverError::Singular { context: "lu" });
                }
                // z = Bᵀξ = A⁻ᵀ C⁻¹ sign(x).
                for (x, c) in self.y.iter_mut().zip(&scales.col_max) {
                    *x = c.copysign(*x);
                }
                lu.solve_transpose_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut self.y, n, 1),
                    Par::Seq,
                    MemStack::new(&mut self.solve_buf),
                );
                let z = self.y.iter().fold(0.0, |m: f64, v| {
                    if v.is_nan() {
                        f64::INFINITY
                    } else {
                        m.max(v.abs())
                    }
                });
                if !z.is_finite() {
                    return Err(SolverError::Singular { context: "lu" });
                }
                let value = 1.0 / (scales.norm1 * z);
                if value < n as f64 * f64::EPSILON {
                    return Err(SolverError::NumericallySingular {
                        context: "lu",
                        what: "reciprocal condition estimate 1/κ₁ of the column-scaled matrix",
                        value,
                    });
                }
            }
        }
        self.factored = true;
        self.factorizations += 1;
        Ok(())
    }

    fn context(&self) -> &'static str {
        match self.factor {
            Factor::Llt { .. } => "cholesky",
            Factor::Lu { .. } => "lu",
        }
    }
}

impl LinearSolver for DirectSolver {
    fn dim(&self) -> usize {
        self.a.nrows()
    }

    fn update(&mut self, a: &SparseMatrix) -> Result<()> {
        // A refused matrix leaves the factor of the previous one, which must not be used: the
        // caller asked to solve with `a` (the Krylov solvers refuse likewise).
        let refused = SolverError::InvalidConfig {
            reason: "the last update failed; update with a valid matrix before solving",
        };
        if !self.a.same_pattern(a) {
            self.failed_update = Some(refused);
            return Err(SolverError::PatternChanged { what: "system" });
        }
        if let Err(e) = check_finite("matrix", a.val()) {
            self.failed_update = Some(refused);
            return Err(e);
        }
        let same = self
            .a
            .val()
            .iter()
            .zip(a.val())
            .all(|(x, y)| x.to_bits() == y.to_bits());
        if same && self.factored {
            self.failed_update = None;
            return Ok(());
        }
        self.a.val_mut().copy_from_slice(a.val());
        self.symmetric = self.a.is_symmetric();
        // A failed factorisation is refused again by every solve, with its own error.
        let res = self.factorize();
        self.failed_update = res.as_ref().err().cloned();
        res
    }

    fn solve(&mut self, b: &[f64], x: &mut [f64]) -> Result<SolveInfo> {
        if let Some(e) = &self.failed_update {
            return Err(e.clone());
        }
        let n = self.a.nrows();
        check_len("rhs", n, b.len())?;
        check_len("solution", n, x.len())?;
        check_finite("rhs", b)?;
        if !self.factored {
            self.factorize()?;
        }
        x.copy_from_slice(b);
        let stack = MemStack::new(&mut self.solve_buf);
        let rhs = MatMut::from_column_major_slice_mut(x, n, 1);
        match &self.factor {
            Factor::Llt { symbolic, l } => match self.supernodal.as_mut() {
                Some(sn) => {
                    // y = P b, y ← L⁻ᵀ L⁻¹ y, x = Pᵀ y.
                    match symbolic.perm() {
                        Some(perm) => {
                            let fwd = perm.arrays().0;
                            for (y, &f) in self.y.iter_mut().zip(fwd) {
                                *y = b[f as usize];
                            }
                            sn.solve_in_place(&mut self.y);
                            for (&y, &f) in self.y.iter().zip(fwd) {
                                x[f as usize] = y;
                            }
                        }
                        None => sn.solve_in_place(x),
                    }
                }
                None => {
                    LltRef::new(symbolic, l).solve_in_place_with_conj(
                        Conj::No,
                        rhs,
                        Par::Seq,
                        stack,
                    );
                }
            },
            Factor::Lu { symbolic, numeric } => {
                faer::sparse::linalg::lu::LuRef::new_unchecked(symbolic, numeric)
                    .solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
            }
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(SolverError::Singular {
                context: self.context(),
            });
        }
        if !self.check_residual {
            return Ok(SolveInfo {
                iterations: 0,
                rel_residual: f64::NAN,
            });
        }
        // True residual r = b − A x.
        mul(&self.a, self.symmetric, x, &mut self.r);
        for (ri, bi) in self.r.iter_mut().zip(b) {
            *ri = bi - *ri;
        }
        // Norms that neither overflow (b·1e160 gave ∞/∞ = NaN) nor underflow (b·1e-170 gave
        // 0, taken for a zero right-hand side).
        let bn = norm2_robust(b);
        let rn = norm2_robust(&self.r);
        let rel_residual = if bn == 0.0 { rn } else { rn / bn };
        // Written so that a NaN residual (an overflowing product A x) fails too.
        let ok = rel_residual <= crate::RESIDUAL_LIMIT;
        if !ok {
            return Err(SolverError::NumericallySingular {
                context: self.context(),
                what: "relative residual",
                value: rel_residual,
            });
        }
        Ok(SolveInfo {
            iterations: 0,
            rel_residual,
        })
    }
}

/// The column scales of a matrix: `C = diag(1/col_max)` makes the largest entry of every
/// column of `A C` 1.
struct ColumnScales {
    /// `max_i |a_ij|`.
    col_max: Vec<f64>,
    /// `‖A C‖₁` (at least 1).
    norm1: f64,
}

impl ColumnScales {
    /// One pass over the entries of `a`; `None` if a column is zero.
    fn of(a: &SparseMatrix) -> Option<Self> {
        let s = a.symbolic();
        let vals = a.val();
        let mut col_max = Vec::with_capacity(a.ncols());
        let mut norm1 = 0.0f64;
        for j in 0..a.ncols() {
            let (mut max, mut sum) = (0.0f64, 0.0);
            for v in &vals[s.col_range(j)] {
                max = max.max(v.abs());
                sum += v.abs();
            }
            // The values are finite (checked before every factorisation).
            if max == 0.0 {
                return None;
            }
            col_max.push(max);
            norm1 = norm1.max(sum / max);
        }
        Some(Self { col_max, norm1 })
    }
}

/// The right-hand side `β` of the LU condition estimate: fixed pseudo-random values in `[1, 2)`
/// (splitmix64 of the index), so that it is in no particular subspace — a smooth or constant
/// vector can lie in the range of a singular matrix (`[1, 1, 1]` does for
/// `[[1,2,3],[4,5,6],[7,8,9]]`) and then show no growth.
fn probe_rhs(b: &mut [f64]) {
    for (i, b) in b.iter_mut().enumerate() {
        let mut z = (i as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        *b = 1.0 + (z >> 11) as f64 / (1u64 << 53) as f64;
    }
}

/// The diagonal of `a` (0 where none is stored).
fn diagonal(a: &SparseMatrix) -> Vec<f64> {
    let s = a.symbolic();
    (0..a.ncols())
        .map(|j| {
            s.col_range(j)
                .find(|&k| s.row_idx()[k] as usize == j)
                .map_or(0.0, |k| a.val()[k])
        })
        .collect()
}
