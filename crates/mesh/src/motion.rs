//! Node motion `x^{n+1} = x^n + τ w` (SPEC §2).
//!
//! - **Lagrangian** ([`QuadMesh::advance`]): every node moves with the given velocity (the material
//!   velocity in the thesis).
//! - **ALE** ([`AleMover`]): boundary nodes move with the velocity, interior nodes with a discrete
//!   harmonic extension of the boundary displacement (Laplacian smoothing on the edge graph:
//!   each interior displacement becomes the mean of its neighbours', by successive
//!   over-relaxation sweeps started from zero interior displacement; the sweeps run from the
//!   boundary inwards, by graph distance, with a factor ω chosen from that depth, so their
//!   convergence does not depend on how the vertices are numbered). The models then carry the
//!   relative advection term with the mesh velocity [`AleMover::mesh_velocity_into`].
//!
//! Both are all-or-nothing: a move that would invert or degenerate any cell is refused with
//! [`MeshError::InvertedByMotion`] naming the cell, and the coordinates are left bit-for-bit as
//! they were.

use nalgebra::Vector2;

use crate::error::{MeshError, Result};
use crate::mesh::{QuadMesh, first_degenerate_cell};
use crate::overlap::find_overlap;

impl QuadMesh {
    /// Moves every node: `x ← x + τ w`. All or nothing.
    ///
    /// # Errors
    /// [`MeshError::LengthMismatch`] if `velocity` does not have one entry per vertex,
    /// [`MeshError::NonFiniteMotion`] for a non-finite velocity or time step, and
    /// [`MeshError::InvertedByMotion`] naming the first cell (lowest index) the move would invert
    /// or degenerate, and [`MeshError::OverlapByMotion`] if the moved mesh would overlap itself
    /// (see [`QuadMesh::check_overlap`]). On error the mesh is unchanged.
    ///
    /// # Examples
    /// ```
    /// use motile_mesh::{rectangle, Vector2};
    /// let mut mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2)?;
    /// let w = vec![Vector2::new(1.0, 0.0); mesh.num_vertices()];
    /// mesh.advance(&w, 0.5)?;
    /// assert_eq!(mesh.vertices()[0].x, 0.5);
    /// // Collapsing the mesh onto a line is refused and changes nothing.
    /// let squash: Vec<_> = mesh.vertices().iter().map(|p| Vector2::new(0.0, -p.y)).collect();
    /// assert!(mesh.advance(&squash, 1.0).is_err());
    /// assert_eq!(mesh.vertices()[0].x, 0.5);
    /// # Ok::<(), motile_mesh::MeshError>(())
    /// ```
    pub fn advance(&mut self, velocity: &[Vector2<f64>], tau: f64) -> Result<()> {
        if velocity.len() != self.num_vertices() {
            return Err(MeshError::LengthMismatch {
                what: "velocity",
                found: velocity.len(),
                expected: self.num_vertices(),
            });
        }
        if !tau.is_finite() {
            return Err(MeshError::NonFiniteMotion {
                what: "time step",
                vertex: 0,
            });
        }
        if let Some(v) = velocity
            .iter()
            .position(|w| !(w.x.is_finite() && w.y.is_finite()))
        {
            return Err(MeshError::NonFiniteMotion {
                what: "velocity",
                vertex: v,
            });
        }
        self.check_displacement(|v| velocity[v] * tau)?;
        self.check_moved_overlap(velocity, tau)?;
        for (x, w) in self.vertices.iter_mut().zip(velocity) {
            *x += w * tau;
        }
        Ok(())
    }

    /// Moves every node by a displacement `d`: `x ← x + d`. All or nothing, as
    /// [`QuadMesh::advance`].
    ///
    /// # Errors
    /// As [`QuadMesh::advance`].
    pub fn displace(&mut self, displacement: &[Vector2<f64>]) -> Result<()> {
        self.advance(displacement, 1.0)
    }

    /// Checks that the mesh moved by `τ·velocity` does not overlap itself.
    fn check_moved_overlap(&self, velocity: &[Vector2<f64>], tau: f64) -> Result<()> {
        match find_overlap(&self.topology.boundary, &self.cells, |v| {
            self.vertices[v] + velocity[v] * tau
        }) {
            Some(e) => Err(MeshError::OverlapByMotion(Box::new(e))),
            None => Ok(()),
        }
    }

    /// Checks that `x + d(v)` inverts no cell, returning the lowest failing cell.
    fn check_displacement(&self, d: impl Fn(usize) -> Vector2<f64> + Sync) -> Result<()> {
        match first_degenerate_cell(&self.cells, |v| self.vertices[v] + d(v)) {
            Some((cell, corner, jacobian)) => Err(MeshError::InvertedByMotion {
                cell,
                corner,
                jacobian,
            }),
            None => Ok(()),
        }
    }
}

/// Parameters of the ALE smoothing, checked by [`AleParams::validate`] when an [`AleMover`] is
/// built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AleParams {
    /// Maximum number of relaxation sweeps, at least 1.
    pub max_sweeps: usize,
    /// Stop when the largest change of a sweep is below `tolerance` times the largest boundary
    /// displacement; finite and non-negative (0 runs all `max_sweeps`).
    pub tolerance: f64,
}

impl AleParams {
    /// Checks that `max_sweeps` is at least 1 (with none, the interior would not move at all,
    /// and the move would report a relative change of 0, as if converged) and that `tolerance`
    /// is finite and non-negative (a NaN one silently ran every sweep).
    ///
    /// # Errors
    /// [`MeshError::InvalidParameter`] naming `max_sweeps` or `tolerance`.
    pub fn validate(&self) -> Result<()> {
        if self.max_sweeps == 0 {
            return Err(MeshError::InvalidParameter {
                name: "max_sweeps",
                reason: "must be at least 1, got 0".into(),
            });
        }
        let ok = self.tolerance.is_finite() && self.tolerance >= 0.0;
        if !ok {
            return Err(MeshError::InvalidParameter {
                name: "tolerance",
                reason: format!("must be finite and non-negative, got {}", self.tolerance),
            });
        }
        Ok(())
    }
}

/// 1000 sweeps, to a change of 1e-6: the r = 5 disk (the thesis mesh) takes 318 to that
/// tolerance, r = 4 167 and r = 3 84 (a quadratic boundary motion); the sweeps stop at the
/// tolerance, so the bound costs nothing when it is not reached.
impl Default for AleParams {
    fn default() -> Self {
        Self {
            max_sweeps: 1000,
            tolerance: 1e-6,
        }
    }
}

/// What an ALE move did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AleInfo {
    /// Relaxation sweeps performed: at least 1, except 0 when the boundary does not move
    /// (its extension, zero, is then exact and `relative_change` is 0).
    pub sweeps: usize,
    /// Largest change of the last sweep relative to the largest boundary displacement.
    pub relative_change: f64,
}

/// ALE node mover: boundary nodes follow the velocity, interior nodes are relaxed by Laplacian
/// smoothing of the displacement. Holds the vertex graph (built once from the topology) and the
/// displacement scratch, so a move allocates nothing.
#[derive(Debug, Clone)]
pub struct AleMover {
    params: AleParams,
    offsets: Vec<usize>,
    neighbours: Vec<usize>,
    /// Interior vertices in sweep order: by graph distance to the boundary, so that one sweep
    /// carries the boundary motion to the innermost vertex whatever the vertex numbering.
    order: Vec<usize>,
    /// Over-relaxation factor of the sweeps.
    omega: f64,
    /// Displacement of the last successful move.
    displacement: Vec<Vector2<f64>>,
    /// The displacement being computed (swapped with `displacement` on success).
    trial: Vec<Vector2<f64>>,
    /// Time step of the last successful move.
    tau: f64,
    /// The mesh's [`QuadMesh::connectivity_key`].
    key: u64,
}

impl AleMover {
    /// Builds the mover for `mesh`'s topology.
    ///
    /// # Errors
    /// [`MeshError::InvalidParameter`] for invalid `params` ([`AleParams::validate`]).
    pub fn new(mesh: &QuadMesh, params: AleParams) -> Result<Self> {
        params.validate()?;
        let n = mesh.num_vertices();
        let mut offsets = vec![0usize; n + 1];
        for &[a, b] in mesh.edges() {
            offsets[a + 1] += 1;
            offsets[b + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut neighbours = vec![0usize; offsets[n]];
        for &[a, b] in mesh.edges() {
            neighbours[fill[a]] = b;
            fill[a] += 1;
            neighbours[fill[b]] = a;
            fill[b] += 1;
        }
        // Interior vertices by graph distance to the boundary (breadth-first from it).
        let on_boundary = mesh.boundary_vertex_flags();
        let mut seen = on_boundary.to_vec();
        let mut frontier: Vec<usize> = (0..n).filter(|&i| on_boundary[i]).collect();
        let mut order = Vec::with_capacity(n - frontier.len());
        let mut layers = 0usize;
        while !frontier.is_empty() {
            layers += 1;
            let start = order.len();
            for &i in &frontier {
                for &j in &neighbours[offsets[i]..offsets[i + 1]] {
                    if !seen[j] {
                        seen[j] = true;
                        order.push(j);
                    }
                }
            }
            frontier = order[start..].to_vec();
        }
        // Over-relaxation `2 / (1 + c/L)` for an interior `L` layers deep. The optimal SOR
        // factor has `c = π/2` on a square grid (`L = N/2` layers, Jacobi spectral radius
        // `cos(π/N)`), and about 1.26 on the graded disk of `disk` (measured: r = 5, 49 layers,
        // optimum near ω = 1.95); `c = 1.6` stays on the safe side of both (a too small ω
        // slows the sweeps down gently, a too large one sharply; any 0 < ω < 2 converges).
        // The earlier `c = 2` took 643 sweeps to a change of 1e-8 on the r = 5 disk, this one
        // 470 (see the test `ale_sweeps_reach_the_whole_interior_and_converge_in_order_depth`).
        let omega = 2.0 / (1.0 + 1.6 / layers.max(1) as f64);
        Ok(Self {
            params,
            offsets,
            neighbours,
            order,
            omega,
            displacement: vec![Vector2::zeros(); n],
            trial: vec![Vector2::zeros(); n],
            tau: 0.0,
            key: mesh.connectivity_key(),
        })
    }

    /// Moves the mesh: boundary nodes by `τ w`, interior nodes by the discrete harmonic
    /// extension of the boundary displacement (the velocity of interior nodes is not used).
    /// All or nothing. `τ = 0` is a move by nothing.
    ///
    /// The relaxation stops when a sweep changes no displacement by more than
    /// `tolerance` times the largest boundary displacement, or after `max_sweeps`; the returned
    /// [`AleInfo`] says which. An unconverged extension is still a valid mesh motion (the models
    /// use the mesh velocity it gives), only a less smooth one.
    ///
    /// # Errors
    /// As [`QuadMesh::advance`]; additionally [`MeshError::LengthMismatch`] if the mesh is not
    /// the one (in size) this mover was built for, [`MeshError::ConnectivityMismatch`] if it has
    /// that size but other cells. On error the mesh, the displacement and the
    /// mesh velocity of the last successful move are unchanged.
    pub fn advance(
        &mut self,
        mesh: &mut QuadMesh,
        velocity: &[Vector2<f64>],
        tau: f64,
    ) -> Result<AleInfo> {
        let n = mesh.num_vertices();
        if self.displacement.len() != n {
            return Err(MeshError::LengthMismatch {
                what: "ALE mover graph",
                found: self.displacement.len(),
                expected: n,
            });
        }
        if mesh.connectivity_key() != self.key {
            return Err(MeshError::ConnectivityMismatch {
                found: mesh.connectivity_key(),
                expected: self.key,
            });
        }
        if velocity.len() != n {
            return Err(MeshError::LengthMismatch {
                what: "velocity",
                found: velocity.len(),
                expected: n,
            });
        }
        if !tau.is_finite() {
            return Err(MeshError::NonFiniteMotion {
                what: "time step",
                vertex: 0,
            });
        }
        if let Some(v) = velocity
            .iter()
            .position(|w| !(w.x.is_finite() && w.y.is_finite()))
        {
            return Err(MeshError::NonFiniteMotion {
                what: "velocity",
                vertex: v,
            });
        }
        // The trial displacement: boundary nodes by τw, interior nodes from zero.
        let on_boundary = mesh.boundary_vertex_flags();
        let trial = &mut self.trial;
        let mut scale: f64 = 0.0;
        for (i, d) in trial.iter_mut().enumerate() {
            *d = if on_boundary[i] {
                velocity[i] * tau
            } else {
                Vector2::zeros()
            };
            scale = scale.max(d.norm());
        }
        let mut info = AleInfo {
            sweeps: 0,
            relative_change: 0.0,
        };
        // A still boundary has the zero extension, which the trial already is.
        if scale > 0.0 {
            for sweep in 1..=self.params.max_sweeps {
                let mut change: f64 = 0.0;
                for &i in &self.order {
                    let nb = &self.neighbours[self.offsets[i]..self.offsets[i + 1]];
                    let mut s = Vector2::zeros();
                    for &j in nb {
                        s += trial[j];
                    }
                    let old = trial[i];
                    let new = old + (s / nb.len() as f64 - old) * self.omega;
                    change = change.max((new - old).norm());
                    trial[i] = new;
                }
                info = AleInfo {
                    sweeps: sweep,
                    relative_change: change / scale,
                };
                if info.relative_change < self.params.tolerance {
                    break;
                }
            }
        }
        mesh.displace(&self.trial)?;
        std::mem::swap(&mut self.displacement, &mut self.trial);
        self.tau = tau;
        Ok(info)
    }

    /// Displacement of the last successful move.
    pub fn displacement(&self) -> &[Vector2<f64>] {
        &self.displacement
    }

    /// Mesh velocity of the last successful move, `d / τ`, into `out` (overwritten); zero
    /// before any move and after a move with `τ = 0`.
    ///
    /// # Errors
    /// [`MeshError::LengthMismatch`] if `out` does not have one entry per vertex.
    pub fn mesh_velocity_into(&self, out: &mut [Vector2<f64>]) -> Result<()> {
        if out.len() != self.displacement.len() {
            return Err(MeshError::LengthMismatch {
                what: "mesh velocity",
                found: out.len(),
                expected: self.displacement.len(),
            });
        }
        let inv = if self.tau != 0.0 { 1.0 / self.tau } else { 0.0 };
        for (o, d) in out.iter_mut().zip(&self.displacement) {
            *o = d * inv;
        }
        Ok(())
    }
}
