//! The sparsity pattern of Q1 on a mesh and the scatter plan, built once from the topology.
//!
//! Column `j` of the scalar pattern holds, sorted, every node that shares a cell with node `j`
//! (so the pattern is structurally symmetric). The vector pattern expands each entry into a 2×2
//! block on the interleaved dofs `2·node + c`.
//!
//! The scatter plan is organised by columns, so that columns can be filled in parallel: for each
//! node and each cell around it (in increasing cell order, [`QuadMesh::vertex_cells`]), an
//! [`Incidence`] records the node's local index in the cell and where the cell's four nodes sit in
//! the node's column. Summing a column's contributions in increasing cell order is exactly what a
//! serial cell-by-cell scatter does, which makes the result independent of the thread count.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use motile_mesh::QuadMesh;

use crate::dofs::Space;
use crate::error::{FemError, Result};

/// Nodes per block of the pattern construction.
const NODES_PER_BLOCK: usize = 2048;

/// One cell around a node: the node's local index in the cell, and the positions of the cell's
/// four nodes in the node's sorted (scalar) neighbour list.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Incidence {
    /// `rows[b]`: position of the cell's local node `b` in the column of the node.
    pub(crate) rows: [u16; 4],
    /// Local index (0..4) of the node in the cell.
    pub(crate) local: u16,
}

/// Pattern and scatter plan of a space.
#[derive(Debug, Clone)]
pub(crate) struct Pattern {
    pub(crate) col_ptr: Vec<usize>,
    pub(crate) row_idx: Vec<usize>,
    /// Offsets of each node's incidences (CSR over nodes, the layout of `vertex_cells`).
    pub(crate) inc_ptr: Vec<usize>,
    pub(crate) incidences: Vec<Incidence>,
}

/// What one block of nodes contributes.
struct Block {
    /// Scalar column length of each node.
    counts: Vec<usize>,
    /// Row indices of the block's columns (already expanded for vector spaces).
    rows: Vec<usize>,
    incidences: Vec<Incidence>,
}

fn block(mesh: &QuadMesh, nodes: std::ops::Range<usize>, nc: usize) -> Result<Block> {
    let cells = mesh.cells();
    let mut out = Block {
        counts: Vec::with_capacity(nodes.len()),
        rows: Vec::new(),
        incidences: Vec::new(),
    };
    let mut buf: Vec<usize> = Vec::with_capacity(32);
    for v in nodes {
        buf.clear();
        let around = mesh.vertex_cells(v);
        for &c in around {
            buf.extend_from_slice(&cells[c]);
        }
        buf.sort_unstable();
        buf.dedup();
        if buf.len() * nc > usize::from(u16::MAX) {
            return Err(FemError::TooLarge {
                node: v,
                neighbours: buf.len(),
            });
        }
        out.counts.push(buf.len());
        for _ in 0..nc {
            if nc == 1 {
                out.rows.extend_from_slice(&buf);
            } else {
                out.rows
                    .extend(buf.iter().flat_map(|&r| [2 * r, 2 * r + 1]));
            }
        }
        for &c in around {
            let cell = &cells[c];
            let mut inc = Incidence::default();
            for (b, &w) in cell.iter().enumerate() {
                // Every node of the cell is in `buf` by construction.
                inc.rows[b] = buf.partition_point(|&r| r < w) as u16;
                if w == v {
                    inc.local = b as u16;
                }
            }
            out.incidences.push(inc);
        }
    }
    Ok(out)
}

/// Builds the pattern and scatter plan of `space` on `mesh`.
///
/// # Errors
/// [`FemError::TooLarge`] if a node has so many neighbours that its column cannot be addressed
/// by 16-bit offsets.
pub(crate) fn build(mesh: &QuadMesh, space: Space) -> Result<Pattern> {
    let n = mesh.num_vertices();
    let nc = space.components();
    let nblocks = n.div_ceil(NODES_PER_BLOCK);
    let range = |b: usize| b * NODES_PER_BLOCK..((b + 1) * NODES_PER_BLOCK).min(n);
    #[cfg(feature = "parallel")]
    let blocks: Vec<Block> = (0..nblocks)
        .into_par_iter()
        .map(|b| block(mesh, range(b), nc))
        .collect::<Result<_>>()?;
    #[cfg(not(feature = "parallel"))]
    let blocks: Vec<Block> = (0..nblocks)
        .map(|b| block(mesh, range(b), nc))
        .collect::<Result<_>>()?;

    let mut col_ptr = Vec::with_capacity(n * nc + 1);
    col_ptr.push(0);
    let mut inc_ptr = Vec::with_capacity(n + 1);
    inc_ptr.push(0);
    let (mut total, mut inc_total) = (0, 0);
    let (mut row_block_ptr, mut inc_block_ptr) = (vec![0], vec![0]);
    for (b, blk) in blocks.iter().enumerate() {
        for (k, &count) in blk.counts.iter().enumerate() {
            for _ in 0..nc {
                total += count * nc;
                col_ptr.push(total);
            }
            inc_total += mesh.vertex_cells(b * NODES_PER_BLOCK + k).len();
            inc_ptr.push(inc_total);
        }
        row_block_ptr.push(total);
        inc_block_ptr.push(inc_total);
    }
    let mut row_idx = vec![0usize; total];
    let mut incidences = vec![Incidence::default(); inc_total];
    split_ranges(&row_block_ptr, &mut row_idx, 0..nblocks, 1, &|bs, out| {
        let mut at = 0;
        for blk in &blocks[bs] {
            out[at..at + blk.rows.len()].copy_from_slice(&blk.rows);
            at += blk.rows.len();
        }
    });
    split_ranges(
        &inc_block_ptr,
        &mut incidences,
        0..nblocks,
        1,
        &|bs, out| {
            let mut at = 0;
            for blk in &blocks[bs] {
                out[at..at + blk.incidences.len()].copy_from_slice(&blk.incidences);
                at += blk.incidences.len();
            }
        },
    );
    Ok(Pattern {
        col_ptr,
        row_idx,
        inc_ptr,
        incidences,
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
