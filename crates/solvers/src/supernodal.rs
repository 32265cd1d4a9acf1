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
//! A factorisation's values are copied into the panels by [`Supernodal::refill`] (one pass over
//! `L`), so faer's numeric factorisation is kept and only the solve is ours.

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
    /// Scratch of length of the largest `off`.
    tmp: Vec<f64>,
    n: usize,
}

impl Supernodal {
    /// The supernode structure of a simplicial factor in CSC form (`col_ptr`, `row_idx`), the
    /// diagonal first in each column and the rows sorted. Values are zero until
    /// [`refill`](Self::refill). `None` if a dimension exceeds `u32`.
    pub(crate) fn new(col_ptr: &[usize], row_idx: &[usize]) -> Option<Self> {
        let n = col_ptr.len().checked_sub(1)?;
        u32::try_from(n).ok()?;
        u32::try_from(row_idx.len()).ok()?;
        let col = |j: usize| &row_idx[col_ptr[j]..col_ptr[j + 1]];
        let mut nodes = Vec::new();
        let mut rows = Vec::new();
        let mut val_len = 0usize;
        let mut first = 0;
        while first < n {
            // Grow while the next column's structure is this one's without its diagonal.
            let mut last = first;
            while last + 1 < n {
                let (c, next) = (col(last), col(last + 1));
                if c.len() == next.len() + 1 && c.get(1) == Some(&(last + 1)) && c[1..] == *next {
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
                    .any(|(k, &r)| r != first + k)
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
            rows.extend(off.iter().map(|&r| r as u32));
            val_len += (width + off.len()) * width;
            first = last + 1;
        }
        let max_off = nodes.iter().map(|s| s.off as usize).max().unwrap_or(0);
        Some(Self {
            nodes,
            rows,
            vals: vec![0.0; val_len],
            tmp: vec![0.0; max_off],
            n,
        })
    }

    /// Copies the values of the simplicial factor (same structure as in [`new`](Self::new))
    /// into the panels.
    pub(crate) fn refill(&mut self, col_ptr: &[usize], l: &[f64]) {
        for s in &self.nodes {
            let (first, width, off) = (s.first as usize, s.width as usize, s.off as usize);
            let ld = width + off;
            for j in 0..width {
                let src = &l[col_ptr[first + j]..col_ptr[first + j + 1]];
                let dst = &mut self.vals[s.val_start + j * ld..s.val_start + (j + 1) * ld];
                dst[..j].fill(0.0);
                dst[j..].copy_from_slice(src);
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
            let ys = &mut y[first..first + width];
            // Dense lower-triangular solve on the diagonal block.
            for j in 0..width {
                let colj = &panel[j * ld..j * ld + width];
                let yj = ys[j] / colj[j];
                ys[j] = yj;
                for (yi, &l) in ys[j + 1..].iter_mut().zip(&colj[j + 1..]) {
                    *yi -= l * yj;
                }
            }
            if off == 0 {
                continue;
            }
            if width == 1 {
                let yj = ys[0];
                for (&r, &l) in rows.iter().zip(&panel[1..]) {
                    y[r as usize] -= l * yj;
                }
                continue;
            }
            // tmp = L_off · y_s, then y[R] −= tmp.
            let tmp = &mut self.tmp[..off];
            tmp.fill(0.0);
            for j in 0..width {
                let yj = ys[j];
                for (t, &l) in tmp.iter_mut().zip(&panel[j * ld + width..(j + 1) * ld]) {
                    *t += l * yj;
                }
            }
            for (&r, &t) in rows.iter().zip(tmp.iter()) {
                y[r as usize] -= t;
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
            if off > 0 {
                // y_s −= L_offᵀ y[R], gathering y[R] once.
                let g = &mut self.tmp[..off];
                for (g, &r) in g.iter_mut().zip(rows) {
                    *g = y[r as usize];
                }
                for j in 0..width {
                    y[first + j] -= dot4(&panel[j * ld + width..(j + 1) * ld], g);
                }
            }
            // Dense upper-triangular solve with the diagonal block's transpose.
            let ys = &mut y[first..first + width];
            for j in (0..width).rev() {
                let colj = &panel[j * ld..j * ld + width];
                let mut acc = ys[j];
                for (&yi, &l) in ys[j + 1..].iter().zip(&colj[j + 1..]) {
                    acc -= l * yi;
                }
                ys[j] = acc / colj[j];
            }
        }
    }
}

/// `Σ aᵢbᵢ` with four interleaved partial sums (so it vectorises), combined in a fixed order.
#[inline]
fn dot4(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSC structure of a full lower triangle of order `n` (diagonal first).
    fn full_lower(n: usize) -> (Vec<usize>, Vec<usize>) {
        let mut col_ptr = vec![0];
        let mut rows = Vec::new();
        for j in 0..n {
            rows.extend(j..n);
            col_ptr.push(rows.len());
        }
        (col_ptr, rows)
    }

    #[test]
    fn finds_fundamental_supernodes() {
        let (cp, ri) = full_lower(5);
        assert_eq!(Supernodal::new(&cp, &ri).unwrap().len(), 1);
        let diag: Vec<usize> = (0..=4).collect();
        let rows: Vec<usize> = (0..4).collect();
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
        let mut cp = vec![0];
        let mut ri = Vec::new();
        let mut l = Vec::new();
        let mut dense = [[0.0f64; 6]; 6];
        for (j, c) in cols.iter().enumerate() {
            for (k, &i) in c.iter().enumerate() {
                let v = if k == 0 {
                    2.0 + j as f64
                } else {
                    0.3 * (i + 2 * j) as f64 - 1.0
                };
                ri.push(i);
                l.push(v);
                dense[i][j] = v;
            }
            cp.push(ri.len());
        }
        let mut sn = Supernodal::new(&cp, &ri).unwrap();
        assert_eq!(sn.len(), 3);
        sn.refill(&cp, &l);
        let x_true = [1.0, -2.0, 0.5, 3.0, -1.5, 2.5];
        // b = L Lᵀ x.
        let mut t = [0.0; 6];
        for i in 0..6 {
            for k in 0..6 {
                t[i] += dense[k][i] * x_true[k];
            }
        }
        let mut b = vec![0.0; 6];
        for i in 0..6 {
            for k in 0..6 {
                b[i] += dense[i][k] * t[k];
            }
        }
        sn.solve_in_place(&mut b);
        for i in 0..6 {
            assert!((b[i] - x_true[i]).abs() < 1e-12, "{i}: {}", b[i]);
        }
    }
}
