//! Fast loads of pointwise functions of nodal fields: `b_s[i] = ∫ g_s(u_h(x), v_h(x), …) φ_i dx`
//! for `S` outputs at once, the reaction terms of every model (thesis 3.2.45).
//!
//! With Q1 elements and an isoparametric map, the values of a nodal field at a quadrature point
//! need only the reference shape values `φ_k(ξ_q)`, the same on every cell; the geometry enters
//! only through `JxW_{c,q} = w_q det J_c(ξ_q)`. A [`FieldLoad`] therefore stores `JxW` per cell
//! and point (refreshed by [`FieldLoad::update_geometry`] after the nodes move) and assembles in
//! one parallel pass that allocates nothing, by the owner-computes tasks of the assembler (see
//! `pattern`): the nodes are split into fixed ranges of [`NODES_PER_TASK`]; a task visits, in
//! increasing order, every cell with a node in its range, interpolates the fields at the
//! points, evaluates `g`, forms the cell's local load `Σ_q JxW_{c,q} g_s(x_q) φ_k(ξ_q)` and adds
//! it to the entries of its own nodes. Each entry is therefore summed over its cells in
//! increasing cell order whatever the number of threads: the result is bit-identical for any
//! number of threads and equal, up to the order of summation, to
//! [`crate::Assembler::linear_into`] with the same kernel.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use motile_mesh::QuadMesh;

use crate::element::{Q1Quad, Tabulation};
use crate::error::{FemError, Result, check_len, check_same_mesh};
use crate::failure::{self, Failure, Slot, first_non_finite, position_non_finite};
use crate::pattern::Tasks;
use crate::quadrature::QuadratureRule;
use crate::values::map_gradients;

#[cfg(feature = "parallel")]
const MIN_LEN: usize = 2048;

/// Nodes per task: small enough that the thesis mesh (5185 nodes) splits six ways for two
/// cores, large enough that few cells are computed by two tasks.
const NODES_PER_TASK: usize = 1024;

/// Loads of pointwise functions of nodal fields on a fixed topology; see the module docs.
#[derive(Debug, Clone)]
pub struct FieldLoad {
    tab: Tabulation<4>,
    num_vertices: usize,
    /// The mesh's [`QuadMesh::connectivity_key`].
    key: u64,
    /// `jxw[c·Q + q]`.
    jxw: Vec<f64>,
    /// The owner-computes tasks.
    tasks: Tasks,
}

impl FieldLoad {
    /// Prepares loads on `mesh` with the quadrature `rule`.
    ///
    /// # Errors
    /// [`FemError::DegenerateCell`] if `det J ≤ 0` at a quadrature point.
    pub fn new(mesh: &QuadMesh, rule: &QuadratureRule) -> Result<Self> {
        let tab = Tabulation::new(&Q1Quad, rule);
        let mut load = Self {
            jxw: vec![0.0; mesh.num_cells() * tab.len()],
            tab,
            num_vertices: mesh.num_vertices(),
            key: mesh.connectivity_key(),
            tasks: Tasks::new(mesh, NODES_PER_TASK),
        };
        load.update_geometry(mesh)?;
        Ok(load)
    }

    /// Recomputes `JxW` on the current coordinates of `mesh` (after the nodes moved).
    ///
    /// # Errors
    /// [`FemError::MeshMismatch`] for a mesh of another size, [`FemError::DegenerateCell`] naming
    /// the lowest cell with `det J ≤ 0` (the stored geometry is then partly updated; call again
    /// with a valid mesh).
    pub fn update_geometry(&mut self, mesh: &QuadMesh) -> Result<()> {
        self.check_mesh(mesh)?;
        let nq = self.tab.len();
        let tab = &self.tab;
        let fill = |(c, jxw): (usize, &mut [f64])| -> Option<(usize, usize, f64)> {
            let p = mesh.cell_points(c);
            for (q, out) in jxw.iter_mut().enumerate() {
                let (det, _) = map_gradients(&p, &tab.ref_grads[q]);
                if det.is_nan() || det <= 0.0 {
                    return Some((c, q, det));
                }
                *out = tab.weights[q] * det;
            }
            None
        };
        #[cfg(feature = "parallel")]
        let bad = self
            .jxw
            .par_chunks_mut(nq)
            .enumerate()
            .with_min_len(MIN_LEN / nq.max(1))
            .find_map_first(fill);
        #[cfg(not(feature = "parallel"))]
        let bad = self.jxw.chunks_mut(nq).enumerate().find_map(fill);
        match bad {
            Some((cell, point, jacobian)) => Err(FemError::DegenerateCell {
                cell,
                point,
                jacobian,
            }),
            None => Ok(()),
        }
    }

    /// Overwrites `out[s][i] = ∫ g(f(x))[s] φ_i dx`, where `f(x)` are the values at `x` of the
    /// `F` nodal `fields`.
    ///
    /// # Errors
    /// [`FemError::MeshMismatch`] and [`FemError::LengthMismatch`] for fields or outputs that do
    /// not have one entry per vertex; [`FemError::NonFinite`] (`what: "field load"`) naming the
    /// lowest cell whose local load is NaN or infinite (`g` returned such a value, or a field
    /// has one), and [`FemError::NonFiniteSum`] if finite local loads sum to ±inf at a node
    /// (`row`; `col` is the output index `s`). The outputs are then unspecified.
    pub fn assemble_into<const F: usize, const S: usize, G>(
        &mut self,
        mesh: &QuadMesh,
        fields: [&[f64]; F],
        out: [&mut [f64]; S],
        g: G,
    ) -> Result<()>
    where
        G: Fn([f64; F]) -> [f64; S] + Sync,
    {
        self.check_mesh(mesh)?;
        let n = self.num_vertices;
        for f in &fields {
            check_len("field", f.len(), n)?;
        }
        for o in &out {
            check_len("load", o.len(), n)?;
        }
        let nq = self.tab.len();
        let (tab, jxw, cells) = (&self.tab, &self.jxw, mesh.cells());
        // The local load of cell `c` with nodes `cell`: `acc[k][s] = Σ_q JxW_{c,q} g_s(x_q) φ_k(ξ_q)`.
        let local = |c: usize, cell: [usize; 4]| -> [[f64; S]; 4] {
            let local: [[f64; 4]; F] = std::array::from_fn(|f| {
                let field = fields[f];
                [
                    field[cell[0]],
                    field[cell[1]],
                    field[cell[2]],
                    field[cell[3]],
                ]
            });
            let mut acc = [[0.0; S]; 4];
            let jxw_c = &jxw[c * nq..(c + 1) * nq];
            for (phi, &wq) in tab.values.iter().zip(jxw_c) {
                let at: [f64; F] = std::array::from_fn(|f| {
                    let l = &local[f];
                    l[0] * phi[0] + l[1] * phi[1] + l[2] * phi[2] + l[3] * phi[3]
                });
                let gq = g(at);
                for (k, a) in acc.iter_mut().enumerate() {
                    let wk = wq * phi[k];
                    for s in 0..S {
                        a[s] += wk * gq[s];
                    }
                }
            }
            acc
        };
        let bad = Slot::new(None);
        let task = |t: usize, nodes: std::ops::Range<usize>, out: &mut [&mut [f64]; S]| {
            for o in out.iter_mut() {
                o.fill(0.0);
            }
            for &c in self.tasks.cells(t) {
                let c = c as usize;
                let cell = cells[c];
                let acc = local(c, cell);
                for (k, &v) in cell.iter().enumerate() {
                    if nodes.contains(&v) {
                        for (o, &a) in out.iter_mut().zip(&acc[k]) {
                            o[v - nodes.start] += a;
                        }
                    }
                }
            }
            // The check of the assembler (see `failure`): this task's entries, then, on the
            // error path only, its cells' local loads again.
            for (s, o) in out.iter().enumerate() {
                if let Some((k, value)) = position_non_finite(o) {
                    let f = failure::first_in_cells(self.tasks.cells(t), usize::MAX, |c| {
                        Ok(first_non_finite(local(c, cells[c]).as_flattened()))
                    })
                    .unwrap_or(Failure::sum(nodes.start + k, s, value));
                    failure::record(&bad, f);
                    return;
                }
            }
        };
        self.tasks.run(&|v: usize| v, out, &task);
        match failure::take(bad) {
            Some(f) => Err(f.cell_error("field load")),
            None => Ok(()),
        }
    }

    fn check_mesh(&self, mesh: &QuadMesh) -> Result<()> {
        let nq = self.tab.len().max(1);
        // `jxw` has one entry per cell and point; a mesh whose cells × points match is checked
        // by its key.
        let cells = self.jxw.len() / nq;
        let same = mesh.num_cells() * nq == self.jxw.len();
        check_same_mesh(mesh, self.num_vertices, cells, same, self.key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Assembler;
    use motile_mesh::{Point2, disk};

    /// The generic scalar assembler with the cell rule `rule`, the reference of these tests.
    fn scalar_assembler(mesh: &motile_mesh::QuadMesh, rule: &QuadratureRule) -> Assembler {
        Assembler::new(
            mesh,
            &crate::DofMap::scalar(mesh),
            rule,
            &crate::EdgeRule::gauss(2).unwrap(),
        )
        .unwrap()
    }

    #[test]
    fn equals_generic_linear_form() {
        let mesh = disk(Point2::origin(), 1.0, 3).unwrap();
        let u: Vec<f64> = mesh.vertices().iter().map(|p| 1.0 + p.x * p.y).collect();
        let v: Vec<f64> = mesh
            .vertices()
            .iter()
            .map(|p| 0.5 - p.x + p.y * p.y)
            .collect();
        let g = |[a, b]: [f64; 2]| [0.1 - a + a * a * b, 0.9 - a * a * b];
        for n in [1, 2, 3] {
            let rule = QuadratureRule::gauss(n).unwrap();
            let mut load = FieldLoad::new(&mesh, &rule).unwrap();
            let (mut fu, mut fv) = (vec![0.0; u.len()], vec![0.0; u.len()]);
            load.assemble_into(&mesh, [&u, &v], [&mut fu, &mut fv], g)
                .unwrap();
            let mut asm = scalar_assembler(&mesh, &rule);
            let ref_u = asm
                .linear(&mesh, |q, phi| {
                    g([q.value_of(&u), q.value_of(&v)])[0] * phi.value
                })
                .unwrap();
            let ref_v = asm
                .linear(&mesh, |q, phi| {
                    g([q.value_of(&u), q.value_of(&v)])[1] * phi.value
                })
                .unwrap();
            for i in 0..u.len() {
                assert!(
                    (fu[i] - ref_u[i]).abs() <= 1e-14 * (1.0 + ref_u[i].abs()),
                    "{n} {i}"
                );
                assert!(
                    (fv[i] - ref_v[i]).abs() <= 1e-14 * (1.0 + ref_v[i].abs()),
                    "{n} {i}"
                );
            }
        }
    }

    /// On a mesh of several owner-computes tasks (r = 5: 5185 nodes, six tasks of 1024), every
    /// node's entry — those of the later tasks, offset by the task's first node, included —
    /// equals the generic assembler's.
    #[test]
    fn equals_generic_linear_form_across_tasks() {
        let mesh = disk(Point2::origin(), 1.0, 5).unwrap();
        assert!(mesh.num_vertices() > 4 * NODES_PER_TASK);
        let u: Vec<f64> = mesh.vertices().iter().map(|p| 1.0 + p.x * p.y).collect();
        let g = |[a]: [f64; 1]| [a * a - 0.5 * a];
        let rule = QuadratureRule::gauss(2).unwrap();
        let mut load = FieldLoad::new(&mesh, &rule).unwrap();
        let mut fu = vec![0.0; u.len()];
        load.assemble_into(&mesh, [&u], [&mut fu], g).unwrap();
        let mut asm = scalar_assembler(&mesh, &rule);
        let want = asm
            .linear(&mesh, |q, phi| g([q.value_of(&u)])[0] * phi.value)
            .unwrap();
        for (i, (a, b)) in fu.iter().zip(&want).enumerate() {
            assert!(
                (a - b).abs() <= 1e-14 * (1.0 + b.abs()),
                "node {i}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn errors() {
        let mesh = disk(Point2::origin(), 1.0, 1).unwrap();
        let mut load = FieldLoad::new(&mesh, &QuadratureRule::gauss(2).unwrap()).unwrap();
        let short = vec![0.0; 3];
        let mut out = vec![0.0; mesh.num_vertices()];
        assert!(matches!(
            load.assemble_into(&mesh, [&short], [&mut out], |[a]| [a]),
            Err(FemError::LengthMismatch { .. })
        ));
        let other = disk(Point2::origin(), 1.0, 2).unwrap();
        assert!(matches!(
            load.update_geometry(&other),
            Err(FemError::MeshMismatch { .. })
        ));
    }
}
