//! Single-right-hand-side triangular solves with a simplicial Cholesky factor re-laid out by
//! **fundamental supernodes**: runs of consecutive columns `c₀ … c₁−1` whose structure below
//! the diagonal is nested (column `c+1` has exactly the rows of column `c` without `c` itself).
//!
//! Each supernode is stored as one dense column-major panel with rows `c₀ … c₁−1` (the lower
//! triangle of its diagonal block; the entries above the diagonal are zero) followed by its
//! off-diagonal rows `R`. A solve then works on dense blocks — a small triangular solve and a
//! dense product with the off-diagonal rows per supernode — instead of one indirect update per
//! entry: the rows of `R` are read once per supernode rather than once per column, and the
//! products run over contiguous columns, which the compiler vectorises. The factor's entries
//! are the same numbers as the simplicial factor's (no explicit zeros outside the diagonal
//! blocks), only the order of the additions differs.
//!
//! Within a supernode the columns are taken in blocks of four, and the remaining one to three
//! columns as one more block: after the block's triangle, one pass over the rows below it
//! applies all its columns (forward) or forms all its dot products (backward), so the dense
//! vector is read and written once per block, and the sums have independent partial sums
//! rather than one chain of additions per column. (Taking the remaining columns one by one, as
//! before, made each pass over the vector wait on the stores of the previous one; the thesis
//! system has 451 supernodes of width three and 86 of width seven.) A supernode of width one
//! (three quarters of them on the thesis system) is a single scatter (forward) or gathered dot
//! product (backward).
//!
//! The diagonal is also kept inverted, so the substitutions multiply rather than divide (one
//! rounding more per unknown; the solve still agrees with faer's to ~1e-14 relative).
//!
//! A factorisation's values are copied into the panels by [`Supernodal::refill`] (one pass over
//! `L`), so faer's numeric factorisation is kept and only the solve is ours.
//!
//! Measured alternatives on the thesis system (r = 5 disk, 178 534 factor entries; not kept):
//! faer's own supernodal factor and solve, forced, took 0.43–0.56 ms per solve against 0.22–0.32
//! ms for this one (its relaxed supernodes hold 245 645 values); relaxing the supernodes here
//! (CHOLMOD-style amalgamation, up to 10–30 % explicit zeros) executed 0.2–7.6 % more
//! instructions per solve (callgrind); solving both species in one pass over the shared pattern
//! (two lanes per entry) took 0.32–0.46 ms on one core, no faster than one species per core,
//! and a two-way split of the elimination tree keeps 76 % of the work on its critical path.
//! Timed too (one process, alternating, 4000 solves each): chain amalgamation of a supernode
//! into the next when at most 10 / 20 / 30 / 50 % of the merged panel is zeros (2300 / 1559 /
//! 1444 / 1277 supernodes instead of 2642) took 0.156–0.163 / 0.170–0.173 / 0.184–0.189 /
//! 0.223–0.240 ms per solve against 0.155–0.170 ms unmerged; and the runs of width-one
//! supernodes (mostly six in a row) taken in one loop without the per-supernode dispatch
//! differed by less than the host's noise (0.20–0.25 ms per solve both ways, a busy host).
//! Building this solve with `-C target-cpu=native` (AVX-512) changed nothing measurable
//! either (forward 0.093–0.147 against 0.101–0.132 ms, four alternating pairs on a busy host).
//!
//! Where the time goes: supernodes of width ≥ 7 hold 76 % of the entries and take about half
//! of a solve (~0.3 ns per entry read, bound by L2 bandwidth rather than vector width), those
//! of width one to six the other half (~0.85 ns per entry, indexed updates of `y`); a plain
//! sum over an array of the factor's size, from L2, runs at ~57 GB/s, 0.025 ms per pass.

use motile_sparse::Index;

/// One supernode: columns `first .. first + width`, off-diagonal rows
/// `rows[row_start .. row_start + off]`, panel `vals[val_start ..]` of `(width + off) × width`.
#[derive(Debug, Clone, Copy)]
struct Node {
    first: u32,
    width: u32,
    off: u32,
    row_start: u32,
    val_start: usize,
}

/// A simplicial `LLᵀ` factor re-laid out by fundamental supernodes; see the module docs.
#[derive(Debug, Clone)]
pub(crate) struct Supernodal {
    nodes: Vec<Node>,
    rows: Vec<u32>,
    vals: Vec<f64>,
    /// `1 / L_jj`: the substitutions multiply instead of dividing (a division's latency
    /// sits on the critical path of every column).
    inv_diag: Vec<f64>,
    /// Scratch of the length of the longest panel column (`width + off`).
    tmp: Vec<f64>,
    n: usize,
}

impl Supernodal {
    /// The supernode structure of a simplicial factor in CSC form (`col_ptr`, `row_idx`), the
    /// diagonal first in each column and the rows sorted. Values are zero until
    /// [`refill`](Self::refill). `None` if the structure is not of that form.
    pub(crate) fn new(col_ptr: &[Index], row_idx: &[Index]) -> Option<Self> {
        let n = col_ptr.len().checked_sub(1)?;
        let col = |j: usize| &row_idx[col_ptr[j] as usize..col_ptr[j + 1] as usize];
        let mut nodes = Vec::new();
        let mut rows = Vec::new();
        let mut val_len = 0usize;
        let mut first = 0;
        while first < n {
            // Grow while the next column's structure is this one's without its diagonal.
            let mut last = first;
            while last + 1 < n {
                let (c, next) = (col(last), col(last + 1));
                if c.len() == next.len() + 1
                    && c.get(1).map(|&r| r as usize) == Some(last + 1)
                    && c[1..] == *next
                {
                    last += 1;
                } else {
                    break;
                }
            }
            let width = last + 1 - first;
            let head = col(first);
            // Rows of the first column: the diagonal block's rows, then the off-diagonal ones.
            if head.len() < width
                || head[..width]
                    .iter()
                    .enumerate()
                    .any(|(k, &r)| r as usize != first + k)
            {
                return None;
            }
            let off = &head[width..];
            nodes.push(Node {
                first: first as u32,
                width: width as u32,
                off: off.len() as u32,
                row_start: rows.len() as u32,
                val_start: val_len,
            });
            rows.extend_from_slice(off);
            val_len += (width + off.len()) * width;
            first = last + 1;
        }
        let max_ld = nodes
            .iter()
            .map(|s| (s.width + s.off) as usize)
            .max()
            .unwrap_or(0);
        Some(Self {
            nodes,
            rows,
            vals: vec![0.0; val_len],
            inv_diag: vec![0.0; n],
            tmp: vec![0.0; max_ld],
            n,
        })
    }

    /// Copies the values of the simplicial factor (same structure as in [`new`](Self::new))
    /// into the panels.
    pub(crate) fn refill(&mut self, col_ptr: &[Index], l: &[f64]) {
        for s in &self.nodes {
            let (first, width, off) = (s.first as usize, s.width as usize, s.off as usize);
            let ld = width + off;
            for j in 0..width {
                let src = &l[col_ptr[first + j] as usize..col_ptr[first + j + 1] as usize];
                let dst = &mut self.vals[s.val_start + j * ld..s.val_start + (j + 1) * ld];
                dst[..j].fill(0.0);
                dst[j..].copy_from_slice(src);
                self.inv_diag[first + j] = src.first().map_or(f64::NAN, |d| 1.0 / d);
            }
        }
    }

    /// Number of supernodes.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// `y ← L⁻ᵀ L⁻¹ y`.
    pub(crate) fn solve_in_place(&mut self, y: &mut [f64]) {
        debug_assert_eq!(y.len(), self.n);
        self.forward(y);
        self.backward(y);
    }

    /// `y ← L⁻¹ y`.
    fn forward(&mut self, y: &mut [f64]) {
        for s in &self.nodes {
            let (first, width, off) = (s.first as usize, s.width as usize, s.off as usize);
            let ld = width + off;
            let panel = &self.vals[s.val_start..s.val_start + ld * width];
            let rows = &self.rows[s.row_start as usize..s.row_start as usize + off];
            if width == 1 {
                let yj = y[first] * self.inv_diag[first];
                y[first] = yj;
                for (&r, &l) in rows.iter().zip(&panel[1..]) {
                    y[r as usize] -= l * yj;
                }
                continue;
            }
            // w = [y_s; 0], then column by column: w_j ← w_j / L_jj, w_{>j} −= L_{>j,j} w_j, in
            // blocks of four columns and one block of the remaining one to three.
            let w = &mut self.tmp[..ld];
            w[..width].copy_from_slice(&y[first..first + width]);
            w[width..].fill(0.0);
            let inv = &self.inv_diag[first..first + width];
            let mut j = 0;
            while j + 4 <= width {
                forward_block::<4>(panel, ld, j, w, inv);
                j += 4;
            }
            match width - j {
                1 => forward_block::<1>(panel, ld, j, w, inv),
                2 => forward_block::<2>(panel, ld, j, w, inv),
                3 => forward_block::<3>(panel, ld, j, w, inv),
                _ => {}
            }
            y[first..first + width].copy_from_slice(&w[..width]);
            for (&r, &t) in rows.iter().zip(&w[width..]) {
                y[r as usize] += t;
            }
        }
    }

    /// `y ← L⁻ᵀ y`.
    fn backward(&mut self, y: &mut [f64]) {
        for s in self.nodes.iter().rev() {
            let (first, width, off) = (s.first as usize, s.width as usize, s.off as usize);
            let ld = width + off;
            let panel = &self.vals[s.val_start..s.val_start + ld * width];
            let rows = &self.rows[s.row_start as usize..s.row_start as usize + off];
            if width == 1 {
                let d = dot4_gather(&panel[1..], rows, y);
                y[first] = (y[first] - d) * self.inv_diag[first];
                continue;
            }
            // w = [y_s; y[R]], then from the last column: w_j ← (w_j − L_{>j,j}ᵀ w_{>j}) / L_jj.
            let w = &mut self.tmp[..ld];
            w[..width].copy_from_slice(&y[first..first + width]);
            for (g, &r) in w[width..].iter_mut().zip(rows) {
                *g = y[r as usize];
            }
            let inv = &self.inv_diag[first..first + width];
            // The block of the last width % 4 columns, then blocks of four from the end.
            let blocked = width - width % 4;
            match width - blocked {
                1 => backward_block::<1>(panel, ld, blocked, w, inv),
                2 => backward_block::<2>(panel, ld, blocked, w, inv),
                3 => backward_block::<3>(panel, ld, blocked, w, inv),
                _ => {}
            }
            let mut j = blocked;
            while j >= 4 {
                j -= 4;
                backward_block::<4>(panel, ld, j, w, inv);
            }
            y[first..first + width].copy_from_slice(&w[..width]);
        }
    }
}

/// `Σ_k p_k` for `B ≤ 4` products, summed pairwise: `(p₀ + p₁) + (p₂ + p₃)`.
#[inline(always)]
fn pair_sum<const B: usize>(p: [f64; B]) -> f64 {
    match B {
        1 => p[0],
        2 => p[0] + p[1],
        3 => (p[0] + p[1]) + p[2],
        _ => (p[0] + p[1]) + (p[2] + p[3]),
    }
}

/// Forward substitution with columns `j .. j + B` of a panel (`B ≤ 4`): their `B×B` triangle,
/// then one pass over the rows below it applying all `B` columns.
#[inline(always)]
fn forward_block<const B: usize>(panel: &[f64], ld: usize, j: usize, w: &mut [f64], inv: &[f64]) {
    for jj in 0..B {
        let xj = w[j + jj] * inv[j + jj];
        w[j + jj] = xj;
        for ii in jj + 1..B {
            w[j + ii] -= panel[(j + jj) * ld + j + ii] * xj;
        }
    }
    let x: [f64; B] = std::array::from_fn(|k| w[j + k]);
    let below = &mut w[j + B..];
    let m = below.len();
    let cols: [&[f64]; B] = std::array::from_fn(|k| &panel[(j + k) * ld + j + B..][..m]);
    for (i, wi) in below.iter_mut().enumerate() {
        *wi -= pair_sum::<B>(std::array::from_fn(|k| cols[k][i] * x[k]));
    }
}

/// Backward substitution with columns `j .. j + B` of a panel (`B ≤ 4`), whose rows below the
/// block are final: the `B` dot products with them in one pass, then the `B×B` triangle.
#[inline(always)]
fn backward_block<const B: usize>(panel: &[f64], ld: usize, j: usize, w: &mut [f64], inv: &[f64]) {
    let (head, below) = w.split_at_mut(j + B);
    let m = below.len();
    let cols: [&[f64]; B] = std::array::from_fn(|k| &panel[(j + k) * ld + j + B..][..m]);
    let d = dot_columns::<B>(cols, below);
    for jj in (0..B).rev() {
        let mut acc = head[j + jj] - d[jj];
        for ii in jj + 1..B {
            acc -= panel[(j + jj) * ld + j + ii] * head[j + ii];
        }
        head[j + jj] = acc * inv[j + jj];
    }
}

/// The `B` dot products `c_k · w` (each `c_k` as long as `w`) in one pass over `w`, two rows
/// per iteration (two partial sums each), combined in a fixed order.
#[inline(always)]
fn dot_columns<const B: usize>(c: [&[f64]; B], w: &[f64]) -> [f64; B] {
    let mut even = [0.0; B];
    let mut odd = [0.0; B];
    let pairs = w.len() / 2;
    for p in 0..pairs {
        let (i0, i1) = (2 * p, 2 * p + 1);
        for k in 0..B {
            even[k] += c[k][i0] * w[i0];
            odd[k] += c[k][i1] * w[i1];
        }
    }
    if w.len() % 2 == 1 {
        let i = w.len() - 1;
        for k in 0..B {
            even[k] += c[k][i] * w[i];
        }
    }
    std::array::from_fn(|k| even[k] + odd[k])
}

/// `Σ aᵢ y[idxᵢ]` with four interleaved partial sums, combined in a fixed order.
#[inline]
fn dot4_gather(a: &[f64], idx: &[u32], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ac, ic) = (a.chunks_exact(4), idx.chunks_exact(4));
    let (ar, ir) = (ac.remainder(), ic.remainder());
    for (x, i) in ac.zip(ic) {
        for k in 0..4 {
            acc[k] += x[k] * y[i[k] as usize];
        }
    }
    let mut tail = 0.0;
    for (x, &i) in ar.iter().zip(ir) {
        tail += x * y[i as usize];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSC structure of a full lower triangle of order `n` (diagonal first).
    fn full_lower(n: u32) -> (Vec<u32>, Vec<u32>) {
        let mut col_ptr = vec![0];
        let mut rows = Vec::new();
        for j in 0..n {
            rows.extend(j..n);
            col_ptr.push(rows.len() as u32);
        }
        (col_ptr, rows)
    }

    #[test]
    fn finds_fundamental_supernodes() {
        let (cp, ri) = full_lower(5);
        assert_eq!(Supernodal::new(&cp, &ri).unwrap().len(), 1);
        let diag: Vec<u32> = (0..=4).collect();
        let rows: Vec<u32> = (0..4).collect();
        assert_eq!(Supernodal::new(&diag, &rows).unwrap().len(), 4);
        // Column 0 = {0, 1, 2}, column 1 = {1, 2}, column 2 = {2}: nested, one supernode.
        let cp = vec![0, 3, 5, 6];
        let ri = vec![0, 1, 2, 1, 2, 2];
        assert_eq!(Supernodal::new(&cp, &ri).unwrap().len(), 1);
        // Column 0 = {0, 2}, column 1 = {1, 2}, column 2 = {2}: {0}, then {1, 2}.
        let cp = vec![0, 2, 4, 5];
        let ri = vec![0, 2, 1, 2, 2];
        assert_eq!(Supernodal::new(&cp, &ri).unwrap().len(), 2);
        // A column whose diagonal is not first is refused.
        assert!(Supernodal::new(&[0, 2, 3], &[1, 0, 1]).is_none());
    }

    /// Solves `L Lᵀ x = b` with the factor whose columns have the rows `cols` (diagonal first)
    /// and checks the supernode count and the solution against `x_true`.
    fn check_solve(cols: &[Vec<usize>], supernodes: usize) {
        let n = cols.len();
        let mut cp = vec![0];
        let mut ri = Vec::new();
        let mut l = Vec::new();
        let mut dense = vec![vec![0.0f64; n]; n];
        for (j, c) in cols.iter().enumerate() {
            for (k, &i) in c.iter().enumerate() {
                let v = if k == 0 {
                    2.0 + j as f64
                } else {
                    0.3 * ((i + 2 * j) % 7) as f64 - 1.0
                };
                ri.push(i as u32);
                l.push(v);
                dense[i][j] = v;
            }
            cp.push(ri.len() as u32);
        }
        let mut sn = Supernodal::new(&cp, &ri).unwrap();
        assert_eq!(sn.len(), supernodes);
        sn.refill(&cp, &l);
        let x_true: Vec<f64> = (0..n)
            .map(|i| 1.0 + 0.5 * i as f64 - (i % 3) as f64)
            .collect();
        // b = L Lᵀ x.
        let mut t = vec![0.0; n];
        for i in 0..n {
            for k in 0..n {
                t[i] += dense[k][i] * x_true[k];
            }
        }
        let mut b = vec![0.0; n];
        for i in 0..n {
            for k in 0..n {
                b[i] += dense[i][k] * t[k];
            }
        }
        sn.solve_in_place(&mut b);
        for i in 0..n {
            assert!(
                (b[i] - x_true[i]).abs() < 1e-11,
                "{i}: {} vs {}",
                b[i],
                x_true[i]
            );
        }
    }

    /// `L Lᵀ x = b` for a factor mixing a dense block and narrow columns.
    #[test]
    fn solves_with_the_factor() {
        // n = 6: columns 0..3 a dense 3×3 block with off-diagonal rows {4, 5}; column 3 alone
        // with row 5; columns 4, 5 a dense 2×2 block.
        let cols: Vec<Vec<usize>> = vec![
            vec![0, 1, 2, 4, 5],
            vec![1, 2, 4, 5],
            vec![2, 4, 5],
            vec![3, 5],
            vec![4, 5],
            vec![5],
        ];
        check_solve(&cols, 3);
    }

    /// Supernodes wide enough for the four-column blocks (with and without a remainder, with
    /// and without off-diagonal rows) next to width-one supernodes with off-diagonal rows.
    #[test]
    fn solves_with_four_column_blocks() {
        // Columns 0..10: dense 10×10 block (two blocks of four and two single columns) with
        // off-diagonal rows {11, 12}; column 10 alone with row 12; columns 11..13 dense.
        let mut cols: Vec<Vec<usize>> =
            (0..10).map(|j| (j..10).chain([11, 12]).collect()).collect();
        cols.push(vec![10, 12]);
        cols.push(vec![11, 12]);
        cols.push(vec![12]);
        check_solve(&cols, 3);
        // One dense supernode of width 8 (blocks only, no remainder, no off-diagonal rows).
        let dense: Vec<Vec<usize>> = (0..8).map(|j| (j..8).collect()).collect();
        check_solve(&dense, 1);
        // Widths 5, 6 and 7 (a block of four and a remainder of one, two and three columns)
        // with the off-diagonal rows {w + 1, w + 2}; column w alone with row w + 2; columns
        // w + 1, w + 2 dense.
        for w in [5, 6, 7] {
            let mut cols: Vec<Vec<usize>> = (0..w)
                .map(|j| (j..w).chain([w + 1, w + 2]).collect())
                .collect();
            cols.push(vec![w, w + 2]);
            cols.push(vec![w + 1, w + 2]);
            cols.push(vec![w + 2]);
            check_solve(&cols, 3);
        }
        // Width-one supernodes only, each with off-diagonal rows: 0 → {2, 4}, 1 → {3}, …
        let chain: Vec<Vec<usize>> =
            vec![vec![0, 2, 4], vec![1, 3], vec![2, 4], vec![3, 4], vec![4]];
        check_solve(&chain, 4);
    }
}
