//! The sparsity pattern of Q1 on a mesh and the scatter slots, built once from the topology.
//!
//! Column `j` of the scalar pattern holds, sorted, every node that shares a cell with node `j`
//! (so the pattern is structurally symmetric). The vector pattern expands each entry into a 2×2
//! block on the interleaved dofs `2·node + c`.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

use motile_mesh::QuadMesh;

use crate::assembly::Basis;
use crate::dofs::Space;

/// Columns per leaf task when filling row indices.
const COLUMNS_PER_TASK: usize = 4096;

/// The sorted, duplicate-free neighbours of `v` (including `v`) into `buf`.
fn neighbours(mesh: &QuadMesh, v: usize, buf: &mut Vec<usize>) {
    buf.clear();
    let cells = mesh.cells();
    for &c in mesh.vertex_cells(v) {
        buf.extend_from_slice(&cells[c]);
    }
    buf.sort_unstable();
    buf.dedup();
}

/// Column pointers and row indices of `space` on `mesh`.
pub(crate) fn build(mesh: &QuadMesh, space: Space) -> (Vec<usize>, Vec<usize>) {
    let n = mesh.num_vertices();
    // Scalar counts.
    let count = |v: usize, buf: &mut Vec<usize>| {
        neighbours(mesh, v, buf);
        buf.len()
    };
    #[cfg(feature = "parallel")]
    let counts: Vec<usize> = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map_init(Vec::new, |b, v| count(v, b))
        .collect();
    #[cfg(not(feature = "parallel"))]
    let counts: Vec<usize> = {
        let mut b = Vec::new();
        (0..n).map(|v| count(v, &mut b)).collect()
    };
    let nc = space.components();
    let mut col_ptr = Vec::with_capacity(n * nc + 1);
    col_ptr.push(0);
    let mut total = 0;
    for &k in &counts {
        for _ in 0..nc {
            total += k * nc;
            col_ptr.push(total);
        }
    }
    let mut row_idx = vec![0usize; total];
    let fill = |cols: std::ops::Range<usize>, out: &mut [usize]| {
        let mut buf = Vec::new();
        let base = col_ptr[cols.start];
        for col in cols {
            let (node, _) = (col / nc, col % nc);
            neighbours(mesh, node, &mut buf);
            let dst = &mut out[col_ptr[col] - base..col_ptr[col + 1] - base];
            if nc == 1 {
                dst.copy_from_slice(&buf);
            } else {
                for (d, &r) in dst.chunks_exact_mut(2).zip(&buf) {
                    d[0] = 2 * r;
                    d[1] = 2 * r + 1;
                }
            }
        }
    };
    split_columns(&col_ptr, &mut row_idx, 0..n * nc, &fill);
    (col_ptr, row_idx)
}

/// Calls `f(cols, data[cols])` on disjoint column ranges, recursively split in parallel.
pub(crate) fn split_columns<T: Send, F>(
    col_ptr: &[usize],
    data: &mut [T],
    cols: std::ops::Range<usize>,
    f: &F,
) where
    F: Fn(std::ops::Range<usize>, &mut [T]) + Sync,
{
    if cols.len() <= COLUMNS_PER_TASK {
        f(cols, data);
        return;
    }
    let mid = cols.start + cols.len() / 2;
    let (lo, hi) = data.split_at_mut(col_ptr[mid] - col_ptr[cols.start]);
    #[cfg(feature = "parallel")]
    rayon::join(
        || split_columns(col_ptr, lo, cols.start..mid, f),
        || split_columns(col_ptr, hi, mid..cols.end, f),
    );
    #[cfg(not(feature = "parallel"))]
    {
        split_columns(col_ptr, lo, cols.start..mid, f);
        split_columns(col_ptr, hi, mid..cols.end, f);
    }
}

/// Scatter slots: `slots[c·L² + j·L + i]` is the index in the value array of entry
/// (row dof i, column dof j) of cell `c`.
pub(crate) fn slots<const L: usize, S: Basis<L>>(
    mesh: &QuadMesh,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> Vec<u32> {
    let ll = L * L;
    let mut slots = vec![0u32; mesh.num_cells() * ll];
    let cells = mesh.cells();
    let fill = |c: usize, out: &mut [u32]| {
        let dofs = S::dofs(&cells[c]);
        for (j, &gj) in dofs.iter().enumerate() {
            let (start, end) = (col_ptr[gj], col_ptr[gj + 1]);
            let rows = &row_idx[start..end];
            for (i, &gi) in dofs.iter().enumerate() {
                // `gi` is in the column by construction; nnz ≤ u32::MAX is checked by the caller.
                out[j * L + i] = (start + rows.partition_point(|&r| r < gi)) as u32;
            }
        }
    };
    #[cfg(feature = "parallel")]
    slots
        .par_chunks_mut(ll)
        .enumerate()
        .with_min_len(1024)
        .for_each(|(c, o)| fill(c, o));
    #[cfg(not(feature = "parallel"))]
    slots
        .chunks_mut(ll)
        .enumerate()
        .for_each(|(c, o)| fill(c, o));
    slots
}
