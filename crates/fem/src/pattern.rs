//! The sparsity pattern of Q1 on a mesh and the assembly plan, built once from the topology.
//!
//! Column `j` of the scalar pattern holds, sorted, every node that shares a cell with node `j`
//! (so the pattern is structurally symmetric). The vector pattern expands each entry into a 2×2
//! block on the interleaved dofs `2·node + c`.
//!
//! # The plan: owner-computes tasks
//! Assembly adds every cell's element matrix into the columns of the cell's nodes. To do that in
//! parallel without locks, and with a result independent of the number of threads, the nodes are
//! split into fixed ranges ([`NODES_PER_TASK`], independent of the machine); a task owns the
//! columns of its nodes, which are contiguous in the value array, and visits, in increasing
//! order, every cell with at least one of its nodes, writing only its own columns. So each
//! column sums the contributions of the cells around its node in increasing cell order —
//! exactly what a serial cell-by-cell scatter does — and the values are bit-identical for any
//! number of threads, with or without the `parallel` feature. A cell with nodes in several tasks
//! is computed by each of them; with the locality-preserving numbering of refined meshes
//! (`QuadMesh::refined_times`) that is a few per cent of the cells.
//!
//! Per cell, [`Pattern::cell_pos`] stores where the cell's four nodes sit in the column of each
//! of its nodes, so the scatter is direct: `values[col_ptr[col] + pos]`.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use motile_mesh::QuadMesh;
use motile_sparse::Index;

use crate::dofs::Space;
use crate::error::{FemError, Result};

/// Nodes per assembly task (and per block of the pattern construction). Fixed, so that the plan
/// — and with it every result — does not depend on the machine.
pub(crate) const NODES_PER_TASK: usize = 4096;

/// Pattern of a space and where each cell's entries go (the tasks are built separately, by
/// [`Tasks::new`], concurrently with faer's check of the pattern).
#[derive(Debug, Clone)]
pub(crate) struct Pattern {
    pub(crate) col_ptr: Vec<Index>,
    pub(crate) row_idx: Vec<Index>,
    /// `cell_pos[c][a][b]`: offset of the row of the cell's local node `b` (its first component
    /// for vector spaces) in the column of local node `a` (its first component).
    pub(crate) cell_pos: Vec<[[u16; 4]; 4]>,
}

/// The owner-computes tasks: node ranges and the cells each one visits.
#[derive(Debug, Clone)]
pub(crate) struct Tasks {
    pub(crate) num_nodes: usize,
    /// Nodes per task (the last task may have fewer).
    pub(crate) size: usize,
    /// `cells[cell_ptr[t]..cell_ptr[t + 1]]`: increasing cells with a node in task `t`.
    pub(crate) cell_ptr: Vec<usize>,
    pub(crate) cells: Vec<u32>,
}

impl Tasks {
    /// Builds the tasks of `mesh` with `size` nodes each (a constant of the caller, so that
    /// the plan does not depend on the machine).
    /// `size` is rounded up to a power of two (so a node's task is a shift, not a division).
    pub(crate) fn new(mesh: &QuadMesh, size: usize) -> Self {
        let size = size.max(1).next_power_of_two();
        let shift = size.trailing_zeros();
        let n = mesh.num_vertices();
        let nt = n.div_ceil(size).max(1);
        // Count, then fill: cells are visited in increasing order, so every list is sorted.
        let mut counts = vec![0usize; nt + 1];
        let tasks_of = |cell: &[usize; 4]| {
            let mut t = cell.map(|v| v >> shift);
            t.sort_unstable();
            t
        };
        for cell in mesh.cells() {
            let t = tasks_of(cell);
            for k in 0..4 {
                if k == 0 || t[k] != t[k - 1] {
                    counts[t[k] + 1] += 1;
                }
            }
        }
        for t in 0..nt {
            counts[t + 1] += counts[t];
        }
        let cell_ptr = counts;
        let mut fill = cell_ptr.clone();
        let mut cells = vec![0u32; cell_ptr[nt]];
        for (c, cell) in mesh.cells().iter().enumerate() {
            let t = tasks_of(cell);
            for k in 0..4 {
                if k == 0 || t[k] != t[k - 1] {
                    // Cell counts are checked against `u32` by the pattern builder.
                    cells[fill[t[k]]] = c as u32;
                    fill[t[k]] += 1;
                }
            }
        }
        Self {
            num_nodes: n,
            size,
            cell_ptr,
            cells,
        }
    }

    /// Number of tasks.
    pub(crate) fn len(&self) -> usize {
        self.cell_ptr.len() - 1
    }

    /// The nodes of task `t`.
    pub(crate) fn nodes(&self, t: usize) -> std::ops::Range<usize> {
        t * self.size..((t + 1) * self.size).min(self.num_nodes)
    }

    /// The cells task `t` visits, increasing.
    pub(crate) fn cells(&self, t: usize) -> &[u32] {
        &self.cells[self.cell_ptr[t]..self.cell_ptr[t + 1]]
    }

    /// Runs `f(t, nodes, data)` for every task `t` on its slice of each of the `P` arrays, in
    /// parallel with the `parallel` feature; `at(v)` is where node `v`'s data starts in every
    /// array (`col_ptr[nc·v]` for matrix values, `nc·v` for vectors), `at(num_nodes)` the end.
    pub(crate) fn run<const P: usize, T, A, F>(&self, at: &A, data: [&mut [T]; P], f: &F)
    where
        T: Send,
        A: Fn(usize) -> usize + Sync,
        F: Fn(usize, std::ops::Range<usize>, &mut [&mut [T]; P]) + Sync,
    {
        let start = |t: usize| at((t * self.size).min(self.num_nodes));
        split_tasks(self, &start, data, 0..self.len(), f);
    }
}

/// Recursively splits `data` at task boundaries and runs the tasks (in parallel with rayon).
fn split_tasks<const P: usize, T, A, F>(
    tasks: &Tasks,
    at: &A,
    mut data: [&mut [T]; P],
    range: std::ops::Range<usize>,
    f: &F,
) where
    T: Send,
    A: Fn(usize) -> usize + Sync,
    F: Fn(usize, std::ops::Range<usize>, &mut [&mut [T]; P]) + Sync,
{
    if range.len() <= 1 {
        for t in range {
            f(t, tasks.nodes(t), &mut data);
        }
        return;
    }
    let mid = range.start + range.len() / 2;
    let split = at(mid) - at(range.start);
    let mut lo: [&mut [T]; P] = std::array::from_fn(|_| <&mut [T]>::default());
    let mut hi: [&mut [T]; P] = std::array::from_fn(|_| <&mut [T]>::default());
    for (k, d) in data.into_iter().enumerate() {
        let (a, b) = d.split_at_mut(split);
        lo[k] = a;
        hi[k] = b;
    }
    #[cfg(feature = "parallel")]
    rayon::join(
        || split_tasks(tasks, at, lo, range.start..mid, f),
        || split_tasks(tasks, at, hi, mid..range.end, f),
    );
    #[cfg(not(feature = "parallel"))]
    {
        split_tasks(tasks, at, lo, range.start..mid, f);
        split_tasks(tasks, at, hi, mid..range.end, f);
    }
}

/// What one block of nodes contributes to the pattern.
struct Block {
    /// Scalar column length of each node.
    counts: Vec<usize>,
    /// Row indices of the block's columns (already expanded for vector spaces), in the
    /// pattern's 32-bit index type (`build` checks that the dofs fit).
    rows: Vec<Index>,
}

fn block(mesh: &QuadMesh, nodes: std::ops::Range<usize>, nc: usize) -> Result<Block> {
    let cells = mesh.cells();
    let mut out = Block {
        counts: Vec::with_capacity(nodes.len()),
        rows: Vec::with_capacity(nodes.len() * 9 * nc * nc),
    };
    let mut buf: Vec<usize> = Vec::with_capacity(32);
    for v in nodes {
        // Distinct nodes first (a node is shared by up to four of the ~16 candidates), then
        // sort the ~9 that remain.
        buf.clear();
        for &c in mesh.vertex_cells(v) {
            for &w in &cells[c] {
                if !buf.contains(&w) {
                    buf.push(w);
                }
            }
        }
        buf.sort_unstable();
        if buf.len() * nc > usize::from(u16::MAX) {
            return Err(FemError::TooLarge {
                node: v,
                neighbours: buf.len(),
            });
        }
        out.counts.push(buf.len());
        for _ in 0..nc {
            if nc == 1 {
                out.rows.extend(buf.iter().map(|&r| r as u32));
            } else {
                out.rows
                    .extend(buf.iter().flat_map(|&r| [2 * r as u32, 2 * r as u32 + 1]));
            }
        }
    }
    Ok(out)
}

/// Builds the pattern and assembly plan of `space` on `mesh`.
///
/// # Errors
/// [`FemError::TooLarge`] if a node has so many neighbours that its column cannot be addressed
/// by 16-bit offsets, [`FemError::MeshTooLarge`] for more than `u32::MAX` cells, dofs or
/// nonzeros.
pub(crate) fn build(mesh: &QuadMesh, space: Space) -> Result<Pattern> {
    let n = mesh.num_vertices();
    let nc = space.components();
    let limit = u32::MAX as usize;
    for (what, count) in [("cells", mesh.num_cells()), ("dofs", nc * n)] {
        if count > limit {
            return Err(FemError::MeshTooLarge { what, count, limit });
        }
    }
    let nblocks = n.div_ceil(NODES_PER_TASK);
    let range = |b: usize| b * NODES_PER_TASK..((b + 1) * NODES_PER_TASK).min(n);
    #[cfg(feature = "parallel")]
    let blocks: Vec<Block> = (0..nblocks)
        .into_par_iter()
        .map(|b| block(mesh, range(b), nc))
        .collect::<Result<_>>()?;
    #[cfg(not(feature = "parallel"))]
    let blocks: Vec<Block> = (0..nblocks)
        .map(|b| block(mesh, range(b), nc))
        .collect::<Result<_>>()?;

    let mut total = 0usize;
    let mut row_block_ptr = vec![0];
    for blk in &blocks {
        total += blk.rows.len();
        row_block_ptr.push(total);
    }
    if total > limit {
        return Err(FemError::MeshTooLarge {
            what: "nonzeros",
            count: total,
            limit,
        });
    }
    // Every partial sum is at most `total`, which fits the index type.
    let mut col_ptr: Vec<Index> = Vec::with_capacity(n * nc + 1);
    col_ptr.push(0);
    let mut at: Index = 0;
    for blk in &blocks {
        for &count in &blk.counts {
            for _ in 0..nc {
                at += (count * nc) as Index;
                col_ptr.push(at);
            }
        }
    }
    let mut row_idx: Vec<Index> = vec![0; total];
    split_ranges(&row_block_ptr, &mut row_idx, 0..nblocks, 1, &|bs, out| {
        let mut at = 0;
        for blk in &blocks[bs] {
            out[at..at + blk.rows.len()].copy_from_slice(&blk.rows);
            at += blk.rows.len();
        }
    });
    drop(blocks);

    // Where each cell's nodes sit in the columns of its nodes.
    let cells = mesh.cells();
    let positions = |c: usize| -> [[u16; 4]; 4] {
        let cell = &cells[c];
        cell.map(|a| {
            let col = &row_idx[col_ptr[nc * a] as usize..col_ptr[nc * a + 1] as usize];
            // Every node of the cell is in the column by construction; the offset fits in u16
            // by the check above. One pass over the short sorted column counts, for the four
            // nodes at once, the rows below each (four-lane compares on u32 indices).
            // (Dofs fit in u32 by the check above.)
            let keys = cell.map(|b| (nc * b) as u32);
            let mut below = [0u32; 4];
            for &r in col {
                for (n, &k) in below.iter_mut().zip(&keys) {
                    *n += u32::from(r < k);
                }
            }
            below.map(|x| x as u16)
        })
    };
    let mut cell_pos = vec![[[0u16; 4]; 4]; mesh.num_cells()];
    #[cfg(feature = "parallel")]
    cell_pos
        .par_iter_mut()
        .enumerate()
        .with_min_len(4096)
        .for_each(|(c, p)| *p = positions(c));
    #[cfg(not(feature = "parallel"))]
    cell_pos
        .iter_mut()
        .enumerate()
        .for_each(|(c, p)| *p = positions(c));
    Ok(Pattern {
        col_ptr,
        row_idx,
        cell_pos,
    })
}

/// Calls `f(parts, data[ptr[parts.start]..ptr[parts.end]])` on disjoint ranges of parts of at
/// most `grain` parts, recursively split in parallel (no allocation).
pub(crate) fn split_ranges<T: Send, F>(
    ptr: &[usize],
    data: &mut [T],
    parts: std::ops::Range<usize>,
    grain: usize,
    f: &F,
) where
    F: Fn(std::ops::Range<usize>, &mut [T]) + Sync,
{
    if parts.len() <= grain.max(1) {
        f(parts, data);
        return;
    }
    let mid = parts.start + parts.len() / 2;
    let (lo, hi) = data.split_at_mut(ptr[mid] - ptr[parts.start]);
    #[cfg(feature = "parallel")]
    rayon::join(
        || split_ranges(ptr, lo, parts.start..mid, grain, f),
        || split_ranges(ptr, hi, mid..parts.end, grain, f),
    );
    #[cfg(not(feature = "parallel"))]
    {
        split_ranges(ptr, lo, parts.start..mid, grain, f);
        split_ranges(ptr, hi, mid..parts.end, grain, f);
    }
}
