//! Exact Neumann eigenvalues `−Δw = k² w`, `∂_n w = 0`, of the rectangle and the disk.
//!
//! - Rectangle `[0, L_x] × [0, L_y]`: `w = cos(iπx/L_x) cos(jπy/L_y)`,
//!   `k² = π²(i²/L_x² + j²/L_y²)`, `i, j ≥ 0`; on the unit square `k² = π²(i² + j²)`.
//! - Disk of radius `R`: `w = J_m(j'_{m,n} r/R) {cos mθ, sin mθ}`, `k² = (j'_{m,n}/R)²` with
//!   `j'_{m,n}` the `n`-th positive zero of `J_m'`; each `m > 0` gives two eigenfunctions
//!   (multiplicity 2), `m = 0` one; the constant (`k² = 0`) is listed as `(m, n) = (0, 0)`.
//!
//! The Bessel functions are those of the `libm` crate (the Rust port of musl's `jn`, from
//! FreeBSD's msun; about 1 ulp). `J_m' = (J_{m−1} − J_{m+1})/2` (`J_0' = −J_1`); the zeros of one
//! order ([`bessel_jp_zeros`]) are bracketed by a scan with step 0.05 (consecutive zeros are at
//! least ~π apart, except the first ones, whose gaps are still > 1) starting at `x = m`
//! (for `m ≥ 1` all zeros satisfy `j'_{m,1} ≥ √(m(m+2)) > m`; for `m = 0` at `x = 1`), then
//! refined by safeguarded Newton with `J_m'' = −J_m'/x − (1 − m²/x²) J_m` (the Bessel equation),
//! falling back to bisection.
//! Each evaluation costs `O(m)`; the disk list, which needs the zeros of every order, scans
//! all orders at once instead, with `O(1)` per order and point (see [`disk_neumann`]).

use serde::Serialize;

use crate::error::{ModelError, Result};

/// Orders up to this are passed to `libm::jn` (an `i32` order; `m + 1` must fit too).
const MAX_JN_ORDER: u32 = i32::MAX as u32 - 1;

/// `J_m(x)`, the Bessel function of the first kind of integer order `m`.
///
/// Orders above `i32::MAX − 1` (beyond `libm::jn`) are handled only where `J_m(x)`
/// underflows, `|x| < m/3` (there `|J_m(x)| ≤ (|x|/2)^m/m! < (e/6)^m`, far below the smallest
/// double): the result is `0`. For such orders and `|x| ≥ m/3`, and for `x` NaN, it is NaN.
pub fn bessel_j(m: u32, x: f64) -> f64 {
    match i32::try_from(m) {
        Ok(order) if m <= MAX_JN_ORDER => libm::jn(order, x),
        _ => huge_order_j(m, x),
    }
}

/// `J_m(x)` for an order beyond `libm::jn`: zero where it underflows, else NaN.
fn huge_order_j(m: u32, x: f64) -> f64 {
    let underflows = x.abs() < f64::from(m) / 3.0;
    if underflows { 0.0 } else { f64::NAN }
}

/// `J_m'(x)` (same range of orders as [`bessel_j`]).
pub fn bessel_j_prime(m: u32, x: f64) -> f64 {
    if m == 0 {
        return -libm::j1(x);
    }
    match i32::try_from(m) {
        Ok(order) if m <= MAX_JN_ORDER => 0.5 * (libm::jn(order - 1, x) - libm::jn(order + 1, x)),
        _ => huge_order_j(m, x),
    }
}

/// The longest stretch of `x` the zero scans cover: `10⁶` (about 2·10⁷ evaluations of `J_m'`,
/// some 3·10⁵ zeros).
pub const MAX_ZERO_SCAN: f64 = 1e6;

/// The first `count` positive zeros `j'_{m,1} < j'_{m,2} < …` of `J_m'`.
///
/// For `m = 0` these are the zeros of `J_1` (`3.8317…`); the trivial zero `x = 0` of `J_m'` for
/// `m ≥ 2` (and the constant mode for `m = 0`) is not included.
///
/// # Errors
/// [`ModelError::BesselZero`] if the refinement of a zero does not converge (not expected);
/// [`ModelError::InvalidParameter`] if `m` exceeds
/// `i32::MAX − 1`, or naming `count` if the scan for `count` zeros would be longer than
/// [`MAX_ZERO_SCAN`]: at once if `(count − 2)π` exceeds it (`count` above about `3.2·10⁵`; the
/// zeros of `J_m` are at least `π` apart for `m ≥ 1/2`, and those of `J_m'` interlace with them,
/// so `j'_{m,count} > m + (count − 2)π`), otherwise when the scan reaches `m + MAX_ZERO_SCAN`.
/// Each evaluation of `J_m'` costs `O(m)`, so high orders scan slowly (`m = 30 000`: 0.05 s for
/// the first zero).
pub fn bessel_jp_zeros(m: u32, count: usize) -> Result<Vec<f64>> {
    scan_zeros(m, count, f64::INFINITY)
}

/// All positive zeros of `J_m'` below `x_max`, ascending (as [`bessel_jp_zeros`]).
///
/// # Errors
/// [`ModelError::InvalidParameter`] if `x_max` is negative, not finite or above
/// [`MAX_ZERO_SCAN`] (a scan to it would not end, or take hours); otherwise as
/// [`bessel_jp_zeros`].
pub fn bessel_jp_zeros_below(m: u32, x_max: f64) -> Result<Vec<f64>> {
    let ok = x_max.is_finite() && (0.0..=MAX_ZERO_SCAN).contains(&x_max);
    if !ok {
        return Err(ModelError::InvalidParameter {
            name: "x_max",
            value: x_max,
            reason: "must be finite, non-negative and at most 1e6",
        });
    }
    scan_zeros(m, usize::MAX, x_max)
}

/// Scans `J_m'` for sign changes until `count` zeros are found or `x > x_max`.
fn scan_zeros(m: u32, count: usize, x_max: f64) -> Result<Vec<f64>> {
    if m > MAX_JN_ORDER {
        return Err(ModelError::InvalidParameter {
            name: "m",
            value: f64::from(m),
            reason: "Bessel order must be at most i32::MAX - 1",
        });
    }
    let mut zeros = Vec::new();
    let step = 0.05;
    // J_m' > 0 on (0, j'_{m,1}) for m ≥ 1 (J_m rises to its first maximum) and j'_{m,1} > m;
    // J_0' = −J_1 < 0 on (0, j_{1,1}).
    let mut a = if m == 0 { 1.0 } else { f64::from(m) };
    let bounded = x_max.is_finite();
    if bounded && a > x_max {
        // No zero below x_max; J_m' is not evaluated (O(m) for a high order).
        return Ok(zeros);
    }
    let mut fa = bessel_j_prime(m, a);
    // The zeros of J_m' interlace with those of J_m, which are at least π apart: the count-th
    // lies beyond a + (count − 2)π. (It was capped at a + 4(count + 2) + 50 as if the zeros
    // were about π apart from m on, but the first ones of a high order lie ~m^{1/3} above m:
    // `bessel_jp_zeros(1000, 10)` failed.)
    if !bounded && (count as f64 - 2.0) * std::f64::consts::PI > MAX_ZERO_SCAN {
        return Err(too_many_zeros(count));
    }
    let cap = if bounded { x_max } else { a + MAX_ZERO_SCAN };
    while zeros.len() < count {
        let b = a + step;
        if b > cap + step {
            if bounded {
                break;
            }
            return Err(too_many_zeros(count));
        }
        let fb = bessel_j_prime(m, b);
        if fa == 0.0 {
            zeros.push(a);
        } else if fa * fb < 0.0 {
            zeros.push(refine(m, a, b, zeros.len() as u32 + 1)?);
        }
        (a, fa) = (b, fb);
    }
    zeros.retain(|&z| z <= x_max);
    Ok(zeros)
}

fn too_many_zeros(count: usize) -> ModelError {
    ModelError::InvalidParameter {
        name: "count",
        value: count as f64,
        reason: "too many zeros: the scan would be longer than 1e6",
    }
}

/// The `n`-th (1-based) positive zero `j'_{m,n}` of `J_m'`.
///
/// # Errors
/// As [`bessel_jp_zeros`].
pub fn bessel_jp_zero(m: u32, n: u32) -> Result<f64> {
    let zeros = bessel_jp_zeros(m, n as usize)?;
    zeros
        .last()
        .copied()
        .ok_or(ModelError::BesselZero { order: m, index: n })
}

/// The zero of `J_m'` in `[lo, hi]`, where it changes sign, by [`safeguarded_newton`] from the
/// midpoint with `J_m'' = −J_m'/x − (1 − m²/x²) J_m`, to `4ε·lo`.
fn refine(m: u32, lo: f64, hi: f64, index: u32) -> Result<f64> {
    let negative_at_lo = bessel_j_prime(m, lo) < 0.0;
    let mf = f64::from(m);
    let f = |x: f64| {
        let f = bessel_j_prime(m, x);
        (f, -f / x - (1.0 - mf * mf / (x * x)) * bessel_j(m, x))
    };
    let tol = 4.0 * f64::EPSILON * lo;
    safeguarded_newton(f, [lo, hi], 0.5 * (lo + hi), negative_at_lo, tol, 100)
        .ok_or(ModelError::BesselZero { order: m, index })
}

/// A zero of `f` (which returns `(f(x), f'(x))`) in `bracket = [lo, hi]`, where `f` changes
/// sign (`negative_at_lo`: the sign at `lo`), from `start`: Newton's step where it stays
/// strictly inside the bracket, else bisection; the bracket shrinks to the side of each
/// iterate that keeps the sign change. Returns the iterate at which `f` is exactly 0, or the
/// next one once the step or the bracket is at most `tol`; `None` after `max_iter` iterations.
fn safeguarded_newton(
    mut f: impl FnMut(f64) -> (f64, f64),
    bracket: [f64; 2],
    start: f64,
    negative_at_lo: bool,
    tol: f64,
    max_iter: usize,
) -> Option<f64> {
    let [mut lo, mut hi] = bracket;
    let mut x = start;
    for _ in 0..max_iter {
        let (fx, dfx) = f(x);
        if fx == 0.0 {
            return Some(x);
        }
        if (fx < 0.0) == negative_at_lo {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - fx / dfx;
        let next = if newton.is_finite() && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - x).abs() <= tol || hi - lo <= tol {
            return Some(next);
        }
        x = next;
    }
    None
}

/// One exact Neumann eigenvalue, with its labels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExactMode {
    /// The eigenvalue `k²`.
    pub k2: f64,
    /// First label: `i` (rectangle, x-direction) or `m` (disk, angular order).
    pub first: u32,
    /// Second label: `j` (rectangle, y-direction) or `n` (disk, radial index; 0 for `k² = 0`).
    pub second: u32,
}

/// The smallest `count` Neumann eigenvalues of `[0, lx] × [0, ly]`, with multiplicity,
/// ascending (ties by `(i, j)`), starting with `k² = 0`.
///
/// The modes are merged in order from the rows `i = 0, 1, …` (each ascending in `j`), so the
/// cost is `O(count log count)` whatever the aspect ratio.
///
/// # Errors
/// [`ModelError::InvalidParameter`] naming `lx` or `ly` if it is not positive and finite, or if
/// an eigenvalue `π²(i²/l_x² + j²/l_y²)` of the list is not a finite normal number (a side so
/// small that `k²` overflows, or so large that `π²/l²` underflows).
pub fn rectangle_neumann(lx: f64, ly: f64, count: usize) -> Result<Vec<ExactMode>> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    for (name, l) in [("lx", lx), ("ly", ly)] {
        let ok = l.is_finite() && l > 0.0;
        if !ok {
            return Err(ModelError::InvalidParameter {
                name,
                value: l,
                reason: "side length must be positive and finite",
            });
        }
    }
    let pi2 = std::f64::consts::PI * std::f64::consts::PI;
    // (i/l)², not i²/l², which is 0/0 for the constant mode when l² underflows.
    let term = |i: u32, l: f64| (f64::from(i) / l).powi(2);
    let mode = |i: u32, j: u32| -> Result<Key> {
        let (tx, ty) = (term(i, lx), term(j, ly));
        for (name, l, t, idx) in [("lx", lx, tx, i), ("ly", ly, ty, j)] {
            let ok = idx == 0 || (pi2 * t).is_finite() && pi2 * t >= f64::MIN_POSITIVE;
            if !ok {
                return Err(ModelError::InvalidParameter {
                    name,
                    value: l,
                    reason: "side length so extreme that an eigenvalue under- or overflows",
                });
            }
        }
        let k2 = pi2 * (tx + ty);
        if !k2.is_finite() {
            return Err(ModelError::InvalidParameter {
                name: "lx",
                value: lx,
                reason: "side lengths so small that an eigenvalue overflows",
            });
        }
        Ok(Key { k2, i, j })
    };
    // Each (i, j) enters the heap after its predecessor — (i, j − 1), or (i − 1, 0) for j = 0 —
    // whose k² is strictly smaller, so it is present whenever it is the least remaining.
    let mut heap = BinaryHeap::new();
    heap.push(Reverse(mode(0, 0)?));
    let mut out = Vec::with_capacity(count.min(1 << 20));
    while out.len() < count {
        let Some(Reverse(key)) = heap.pop() else {
            break;
        };
        out.push(ExactMode {
            k2: key.k2,
            first: key.i,
            second: key.j,
        });
        if out.len() == count {
            break;
        }
        if let Some(j) = key.j.checked_add(1) {
            heap.push(Reverse(mode(key.i, j)?));
        }
        if key.j == 0
            && let Some(i) = key.i.checked_add(1)
        {
            heap.push(Reverse(mode(i, 0)?));
        }
    }
    Ok(out)
}

/// A rectangle mode ordered by `k²`, then `(i, j)`.
#[derive(Debug, Clone, Copy)]
struct Key {
    k2: f64,
    i: u32,
    j: u32,
}

impl PartialEq for Key {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Key {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.k2
            .total_cmp(&o.k2)
            .then((self.i, self.j).cmp(&(o.i, o.j)))
    }
}

/// The smallest `count` Neumann eigenvalues of the unit square, `π²(i² + j²)`, with
/// multiplicity.
pub fn unit_square_neumann(count: usize) -> Vec<ExactMode> {
    // Cannot fail: the sides are 1 and k² ≤ 2π²·u32::MAX² is finite.
    rectangle_neumann(1.0, 1.0, count).unwrap_or_default()
}

/// The number of disk Neumann modes (with multiplicity, the constant included) with
/// `j'_{m,n} ≤ x`, by Weyl's law with the Neumann boundary term: `N(x) ≈ x²/4 + x/2` (the area
/// `π` times `x²/4π`, plus the perimeter `2π` times `x/4π`); the remainder is `O(x^{2/3})`.
/// This is its inverse: the `x` below which about `count` modes lie.
fn weyl_disk_inverse(count: usize) -> f64 {
    (1.0 + 4.0 * count as f64).sqrt() - 1.0
}

/// The largest `x` to which [`disk_neumann`] scans, `√(2·MAX_ZERO_SCAN) ≈ 1414`, where about
/// `5·10⁵` modes lie. It was set by the per-order scans (those of the orders `m < x`, each from
/// `m` to `x`, cover `Σ (x − m) ≈ x²/2`, which had to stay within [`MAX_ZERO_SCAN`]); the
/// all-orders scan of [`disk_zeros_below`] reaches it in about 0.2 s, and keeps it so that the
/// lists accepted stay those tested.
fn disk_scan_limit() -> f64 {
    (2.0 * MAX_ZERO_SCAN).sqrt()
}

/// The smallest `count` Neumann eigenvalues `(j'_{m,n}/R)²` of the disk of radius `radius`, with
/// multiplicity (each `m > 0` listed twice), ascending, starting with `k² = 0` (`(0, 0)`).
///
/// The zeros of all orders are found in one scan (`J_0, J_1, …` on a grid of step 0.25 by
/// Miller's recurrence, `O(1)` per order and point, sign changes refined on a Taylor polynomial
/// from the same values), up to the `x` where Weyl's law (`N(x) ≈ x²/4 + x/2`
/// modes with `j' ≤ x`) puts `count` modes plus a margin of a few zero spacings, so about
/// `count` modes are collected. Should the remainder of Weyl's law leave fewer than `count`
/// below it, the scan is repeated to a bound 5 % higher. The zeros are those of
/// [`bessel_jp_zeros_below`], order by order, to about 10⁻¹⁵ relative (tested against it); the
/// per-order scans took `O(m)` per evaluation of `J_m'` (`libm::jn`), 8 s for 10⁵ modes and
/// 80 s for 5·10⁵, against 0.06 s and 0.2 s now.
///
/// # Errors
/// [`ModelError::InvalidParameter`] if `radius` is not positive and finite, or so small or
/// large that an eigenvalue `(j'_{m,n}/R)²` of the list overflows or underflows;
/// [`ModelError::InvalidParameter`] naming `count`, before anything is computed, if the modes
/// asked for reach beyond `x = √(2·MAX_ZERO_SCAN) ≈ 1414` (by Weyl's law, `count` above about
/// `5·10⁵`; before this limit `usize::MAX` ran until killed); [`ModelError::BesselZero`] if the
/// refinement of a zero does not converge (not expected).
pub fn disk_neumann(radius: f64, count: usize) -> Result<Vec<ExactMode>> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(ModelError::InvalidParameter {
            name: "radius",
            value: radius,
            reason: "must be positive and finite",
        });
    }
    let limit = disk_scan_limit();
    // A margin of a few zero spacings (π) covers the O(x^{2/3}) remainder of Weyl's law.
    let estimate = weyl_disk_inverse(count);
    if estimate > limit {
        return Err(ModelError::InvalidParameter {
            name: "count",
            value: count as f64,
            reason: "too many disk modes: the zeros would have to be scanned beyond \
                     sqrt(2 * MAX_ZERO_SCAN) ~ 1414 (about 5e5 modes)",
        });
    }
    let mut x_max = (estimate * 1.01 + 8.0).min(limit);
    loop {
        let mut all = Vec::with_capacity(count.saturating_add(64).min(1 << 24));
        all.push(ExactMode {
            k2: 0.0,
            first: 0,
            second: 0,
        });
        for (m, zeros) in (0u32..).zip(disk_zeros_below(x_max)?) {
            for (n, x) in zeros.into_iter().enumerate() {
                let k2 = (x / radius) * (x / radius);
                let ok = k2.is_finite() && k2 >= f64::MIN_POSITIVE;
                if !ok {
                    return Err(ModelError::InvalidParameter {
                        name: "radius",
                        value: radius,
                        reason: "so extreme that an eigenvalue (j'/R)^2 under- or overflows",
                    });
                }
                let mode = ExactMode {
                    k2,
                    first: m,
                    second: n as u32 + 1,
                };
                all.push(mode);
                if m > 0 {
                    all.push(mode);
                }
            }
        }
        if all.len() >= count {
            all.sort_by(|a, b| {
                a.k2.total_cmp(&b.k2)
                    .then((a.first, a.second).cmp(&(b.first, b.second)))
            });
            all.truncate(count);
            return Ok(all);
        }
        if x_max >= limit {
            return Err(ModelError::InvalidParameter {
                name: "count",
                value: count as f64,
                reason: "too many disk modes: the zeros would have to be scanned beyond \
                         sqrt(2 * MAX_ZERO_SCAN) ~ 1414 (about 5e5 modes)",
            });
        }
        x_max = (x_max * 1.05).min(limit);
    }
}

/// Step of the grid on which [`disk_zeros_below`] looks for sign changes of every `J_m'` at
/// once. A power of two, so the grid points `k·h` are exact and order `m` starts exactly at
/// `x = m`; far below the gaps between consecutive zeros of `J_m'`, which decrease towards `π`
/// from above (for `m = 0` those of `J_1`; all above 3 in the longest list, tested), so a cell
/// holds at most one zero, which the sign change shows.
const GRID_STEP: f64 = 0.25;

/// Degree of the Taylor polynomial of `J_m'` about a grid point on which the zero in the cell
/// after it is refined: the remainder is at most `h^{P+1}/(P+1)! ≈ 1.6·10⁻²⁵` (`|J_m^{(p)}| ≤ 1`).
const TAYLOR_DEGREE: usize = 16;

/// `J_0(x), …, J_top(x)` into `row`, by Miller's backward recurrence
/// `J_{k−1} = (2k/x) J_k − J_{k+1}`, normalised by `J_0² + 2 Σ_{k≥1} J_k² = 1`.
///
/// The recurrence starts at `N = top + 30 + 10·x^{1/3}`: there `J_N/Y_N` is below
/// `e^{−2(N−x)^{3/2}·√2/(3√x)} < 10⁻³⁰` (Debye), so the values are accurate to a few ulps of
/// the row's largest for every order, also those above `x` where forward recurrence fails.
/// `J_N(x) > 0` (`x < N < j_{N,1}`), and the normalisation by squares, which has no
/// cancellation, keeps that sign. Intermediate values are rescaled before they overflow.
fn bessel_row(x: f64, top: usize, row: &mut Vec<f64>) {
    // Truncation is fine: any start beyond the bound works.
    let start = top + 30 + (10.0 * x.cbrt()) as usize;
    row.clear();
    row.resize(start + 2, 0.0);
    row[start] = 1.0;
    let two_over_x = 2.0 / x;
    for k in (1..=start).rev() {
        let next = (k as f64 * two_over_x) * row[k] - row[k + 1];
        row[k - 1] = next;
        if next.abs() > 1e150 {
            for v in &mut row[k - 1..=start] {
                *v *= 1e-150;
            }
        }
    }
    let squares: f64 = row[1..=start].iter().map(|v| v * v).sum::<f64>() * 2.0 + row[0] * row[0];
    let scale = squares.sqrt().recip();
    row.truncate(top + 1);
    for v in row.iter_mut() {
        *v *= scale;
    }
}

/// `J_k(x)` from a row of [`bessel_row`], with `J_{−k} = (−1)^k J_k`.
fn row_j(row: &[f64], k: i64) -> f64 {
    let v = row[k.unsigned_abs() as usize];
    if k < 0 && k % 2 != 0 { -v } else { v }
}

/// `J_m'(x)` from a row: `(J_{m−1} − J_{m+1})/2` (for `m = 0`, `−J_1` exactly).
fn row_jp(row: &[f64], m: usize) -> f64 {
    let m = m as i64;
    0.5 * (row_j(row, m - 1) - row_j(row, m + 1))
}

/// All positive zeros of `J_m'` up to `x_max`, for every order `m < x_max` (index `m`), each
/// list ascending: the same zeros as [`bessel_jp_zeros_below`] order by order, in `O(1)` per
/// evaluation instead of `O(m)`.
///
/// The sign of every `J_m'` is followed on the grid `x = k·h` ([`GRID_STEP`]), all orders at
/// once from one [`bessel_row`] per grid point; order `m ≥ 1` starts at `x = m`, where
/// `J_m' > 0` (`j'_{m,1} ≥ √(m(m+2)) > m`), order 0 at `x = h` (`J_0' = −J_1 < 0` below
/// `j_{1,1}`). A sign change in a cell (at most one zero per cell, see [`GRID_STEP`]) is refined
/// on the Taylor polynomial of `J_m'` about the cell's left end, whose coefficients
/// `J_m^{(p+1)}(x)/p!` come from the same row by `J_m^{(q)} = 2^{−q} Σ_j (−1)^j C(q, j)
/// J_{m−q+2j}` (weights of absolute sum 1, so no loss of accuracy).
///
/// # Errors
/// [`ModelError::BesselZero`] if a refinement does not converge (not expected).
fn disk_zeros_below(x_max: f64) -> Result<Vec<Vec<f64>>> {
    let h = GRID_STEP;
    // Orders m < x_max; j'_{m,1} > m, so higher orders have no zero below x_max.
    let orders = if x_max > 0.0 {
        x_max.ceil() as usize
    } else {
        0
    };
    let mut zeros: Vec<Vec<f64>> = vec![Vec::new(); orders];
    if orders == 0 {
        return Ok(zeros);
    }
    let taylor = TaylorWeights::new();
    // J_m' at the previous grid point, for the orders started there.
    let mut prev_f = vec![0.0; orders];
    let (mut prev_row, mut row) = (Vec::new(), Vec::new());
    let mut prev_x = 0.0;
    let mut started = 0usize;
    let mut k = 1u64;
    while prev_x <= x_max {
        let x = k as f64 * h;
        let active = (x.floor() as usize + 1).min(orders);
        bessel_row(x, active + TAYLOR_DEGREE + 2, &mut row);
        for (m, prev) in prev_f.iter_mut().enumerate().take(active) {
            let f = row_jp(&row, m);
            if m < started {
                if *prev == 0.0 {
                    zeros[m].push(prev_x);
                } else if *prev * f < 0.0 {
                    let index = zeros[m].len() as u32 + 1;
                    let t = refine_in_cell(&taylor, &prev_row, prev_x, m, f, index)?;
                    zeros[m].push(prev_x + t);
                }
            }
            *prev = f;
        }
        started = active;
        std::mem::swap(&mut prev_row, &mut row);
        prev_x = x;
        k += 1;
    }
    for list in &mut zeros {
        list.retain(|&z| z <= x_max);
    }
    Ok(zeros)
}

/// The weights `(−1)^j C(q, j) / (2^q (q−1)!)` that turn a row into the Taylor coefficients
/// `J_m^{(q)}(x)/(q−1)!` of `J_m'`, `q = 1, …, P + 1`.
struct TaylorWeights {
    w: Vec<Vec<f64>>,
}

impl TaylorWeights {
    fn new() -> Self {
        let mut w = Vec::with_capacity(TAYLOR_DEGREE + 2);
        // Pascal's triangle row q, scaled by 1/(2^q (q−1)!), with alternating signs.
        let mut binom = vec![1.0f64];
        let mut scale = 1.0f64; // 1/(2^q (q−1)!) at q = 0 unused
        w.push(Vec::new());
        for q in 1..=TAYLOR_DEGREE + 1 {
            let mut next = vec![1.0; q + 1];
            for j in 1..q {
                next[j] = binom[j - 1] + binom[j];
            }
            binom = next;
            scale *= if q == 1 { 0.5 } else { 0.5 / (q - 1) as f64 };
            let row = binom
                .iter()
                .enumerate()
                .map(|(j, c)| if j % 2 == 0 { c * scale } else { -c * scale })
                .collect();
            w.push(row);
        }
        TaylorWeights { w }
    }

    /// The coefficients `c_p = J_m^{(p+1)}(x)/p!`, `p = 0, …, P`, from a row at `x`.
    fn coefficients(&self, row: &[f64], m: usize) -> [f64; TAYLOR_DEGREE + 1] {
        let mut c = [0.0; TAYLOR_DEGREE + 1];
        let m = m as i64;
        for (p, cp) in c.iter_mut().enumerate() {
            let q = p + 1;
            let lowest = m - q as i64;
            *cp = self.w[q]
                .iter()
                .enumerate()
                .map(|(j, wj)| wj * row_j(row, lowest + 2 * j as i64))
                .sum();
        }
        c
    }
}

/// The zero `t ∈ [0, h]` of the Taylor polynomial of `J_m'` about the left end `x0` of a cell
/// (`row` is at `x0`), where `J_m'` changes sign from `c_0` to `f_right`: [`safeguarded_newton`]
/// from the secant point, to a step below `ε·x0`.
fn refine_in_cell(
    taylor: &TaylorWeights,
    row: &[f64],
    x0: f64,
    m: usize,
    f_right: f64,
    index: u32,
) -> Result<f64> {
    let h = GRID_STEP;
    let c = taylor.coefficients(row, m);
    let eval = |t: f64| {
        let (mut f, mut df) = (0.0, 0.0);
        for cp in c.iter().rev() {
            df = df * t + f;
            f = f * t + cp;
        }
        (f, df)
    };
    let negative_at_lo = c[0] < 0.0;
    // The polynomial may disagree with the row at the right end within rounding when the zero
    // is that close to it: the zero is then the end itself.
    let (f_hi, _) = eval(h);
    if f_hi == 0.0 || (f_hi < 0.0) == negative_at_lo {
        return Ok(h);
    }
    // Start from the secant point (inside the cell, as c_0 and f_right differ in sign).
    let secant = h * c[0] / (c[0] - f_right);
    let start = if secant > 0.0 && secant < h {
        secant
    } else {
        0.5 * h
    };
    safeguarded_newton(
        eval,
        [0.0, h],
        start,
        negative_at_lo,
        f64::EPSILON * x0,
        200,
    )
    .ok_or(ModelError::BesselZero {
        order: m as u32,
        index,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const POINTS: [f64; 11] = [
        0.25, 0.5, 1.0, 2.75, 10.0, 37.25, 100.0, 333.5, 640.25, 1000.0, 1414.25,
    ];

    /// Newton converges where it may (`x² − 2`: √2 in a few steps, exact to the rounding of its
    /// last step); where its steps leave the bracket (`atan`, from far out) or go the wrong way
    /// (a derivative of the wrong sign), bisection still finds the zero; an exact zero is
    /// returned as it is; too few iterations give `None`.
    #[test]
    fn safeguarded_newton_finds_the_zero_whatever_newton_does() {
        let mut calls = 0;
        let square = |x: f64| {
            calls += 1;
            (x * x - 2.0, 2.0 * x)
        };
        let r = safeguarded_newton(square, [1.0, 2.0], 1.5, true, 1e-15, 100).unwrap();
        assert!((r - 2f64.sqrt()).abs() <= 2.0 * f64::EPSILON, "{r}");
        assert!(calls <= 6, "{calls} evaluations");
        // Newton from 5 jumps to −21 (outside [0, 10]): bisection takes over.
        let atan = |x: f64| ((x - 0.7).atan(), 1.0 / (1.0 + (x - 0.7).powi(2)));
        let r = safeguarded_newton(atan, [0.0, 10.0], 5.0, true, 1e-14, 200).unwrap();
        assert!((r - 0.7).abs() < 1e-13, "{r}");
        // The derivative's sign flipped: every Newton step leaves the bracket.
        let wrong = |x: f64| (x - 0.3, -1.0);
        let r = safeguarded_newton(wrong, [0.0, 1.0], 0.5, true, 1e-12, 200).unwrap();
        assert!((r - 0.3).abs() < 2e-12, "{r}");
        // Pure bisection (no derivative) of x − 0.3 on [0, 1] to 2⁻¹⁰: the midpoints
        // 0.5, 0.25, 0.375, …; after the 9th the next step, 2⁻¹⁰, is small enough.
        let (mut seen, mut lo, mut hi) = (Vec::new(), 0.0, 1.0);
        let no_derivative = |x: f64| {
            seen.push(x);
            (x - 0.3, f64::NAN)
        };
        let r = safeguarded_newton(no_derivative, [0.0, 1.0], 0.5, true, 2f64.powi(-10), 60);
        for &x in &seen {
            assert_eq!(x, 0.5 * (lo + hi));
            if x < 0.3 { lo = x } else { hi = x }
        }
        assert_eq!(seen.len(), 9);
        let r = r.unwrap();
        assert_eq!(r, 0.5 * (lo + hi));
        assert!((r - 0.3).abs() <= 2f64.powi(-10), "{r}");
        // A sign change the other way: f > 0 at lo.
        let down = |x: f64| (0.3 - x, -1.0);
        let r = safeguarded_newton(down, [0.0, 1.0], 0.9, false, 1e-15, 100).unwrap();
        assert!((r - 0.3).abs() < 1e-15, "{r}");
        let exact = |x: f64| (x - 0.5, 1.0);
        assert_eq!(
            safeguarded_newton(exact, [0.0, 1.0], 0.5, true, 0.0, 1),
            Some(0.5)
        );
        let slow = |x: f64| (x - 0.3, f64::NAN);
        assert_eq!(
            safeguarded_newton(slow, [0.0, 1.0], 0.5, true, 1e-15, 5),
            None
        );
    }

    /// The inverse of Weyl's count `N(x) = x²/4 + x/2`, exact at even `x` (`1 + 4N = (x + 1)²`).
    #[test]
    fn weyl_inverse_inverts_the_count() {
        for x in [0usize, 2, 10, 100, 1414] {
            assert_eq!(weyl_disk_inverse(x * x / 4 + x / 2), x as f64, "x = {x}");
        }
    }

    /// Miller's rows agree with `libm::jn` (backward recurrence above `x`, forward below) for
    /// every order up to the top the scan uses, to a few ulps of the row's largest value.
    /// Below the scan's first grid point (`x < h`) the backward recurrence grows past 10¹⁵⁰
    /// (`J_0/J_N ≈ N! (2/x)^N`), so these points also check its rescaling.
    #[test]
    fn bessel_rows_match_libm() {
        let mut row = Vec::new();
        for x in [1e-3, 0.01, 0.1].into_iter().chain(POINTS) {
            let top = x.floor() as usize + TAYLOR_DEGREE + 3;
            bessel_row(x, top, &mut row);
            assert_eq!(row.len(), top + 1);
            let mut worst = 0.0f64;
            for (k, v) in row.iter().enumerate() {
                let exact = libm::jn(k as i32, x);
                worst = worst.max((v - exact).abs());
            }
            let largest = row.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(
                worst <= 1e-13 * largest,
                "x = {x}: {worst:e} vs {largest:e}"
            );
        }
    }

    /// The Taylor coefficients satisfy Bessel's equation (`J_m'' = −J_m'/x − (1 − m²/x²) J_m`)
    /// and the polynomial reproduces `J_m'` one cell further on, from the next grid point's row.
    #[test]
    fn taylor_coefficients_follow_bessels_equation() {
        let weights = TaylorWeights::new();
        let (mut row, mut next) = (Vec::new(), Vec::new());
        for x in POINTS {
            let top = x.floor() as usize + TAYLOR_DEGREE + 3;
            bessel_row(x, top, &mut row);
            bessel_row(x + GRID_STEP, top + 1, &mut next);
            for m in 0..=(x.floor() as usize) {
                let c = weights.coefficients(&row, m);
                assert_eq!(c[0], row_jp(&row, m));
                let mf = m as f64;
                let jpp = -c[0] / x - (1.0 - mf * mf / (x * x)) * row[m];
                assert!(
                    (c[1] - jpp).abs() < 1e-14,
                    "x = {x}, m = {m}: {} vs {jpp}",
                    c[1]
                );
                let at_h = c.iter().rev().fold(0.0, |f, cp| f * GRID_STEP + cp);
                let want = row_jp(&next, m);
                assert!(
                    (at_h - want).abs() < 1e-14,
                    "x = {x}, m = {m}: {at_h} vs {want}"
                );
            }
        }
    }
}
