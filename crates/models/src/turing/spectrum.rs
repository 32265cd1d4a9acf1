//! Exact Neumann eigenvalues `−Δw = k² w`, `∂_n w = 0`, of the rectangle and the disk.
//!
//! - Rectangle `[0, L_x] × [0, L_y]`: `w = cos(iπx/L_x) cos(jπy/L_y)`,
//!   `k² = π²(i²/L_x² + j²/L_y²)`, `i, j ≥ 0`; on the unit square `k² = π²(i² + j²)`.
//! - Disk of radius `R`: `w = J_m(j'_{m,n} r/R) {cos mθ, sin mθ}`, `k² = (j'_{m,n}/R)²` with
//!   `j'_{m,n}` the `n`-th positive zero of `J_m'`; each `m > 0` gives two eigenfunctions
//!   (multiplicity 2), `m = 0` one; the constant (`k² = 0`) is listed as `(m, n) = (0, 0)`.
//!
//! The Bessel functions are those of the `libm` crate (the Rust port of musl's `jn`, from
//! FreeBSD's msun; about 1 ulp). `J_m' = (J_{m−1} − J_{m+1})/2` (`J_0' = −J_1`); its zeros are
//! bracketed by a scan with step 0.05 (consecutive zeros are at least ~π apart, except the first
//! ones, whose gaps are still > 1) starting just above `x = m` (for `m ≥ 1` all zeros satisfy
//! `j'_{m,1} ≥ √(m(m+2))`), then refined by safeguarded Newton with
//! `J_m'' = −J_m'/x − (1 − m²/x²) J_m` (the Bessel equation), falling back to bisection.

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
/// [`ModelError::BesselZero`] if a zero cannot be bracketed or refined (not expected for
/// `m, n` up to a few hundred); [`ModelError::InvalidParameter`] if `m` exceeds
/// `i32::MAX − 1` or the scan for `count` zeros would be longer than [`MAX_ZERO_SCAN`]
/// (`count` above about `2.5·10⁵`).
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
    let mut a = if m == 0 { 1.0 } else { m as f64 * 0.999 + 0.05 };
    let mut fa = bessel_j_prime(m, a);
    // Zeros are asymptotically π apart; 4 units per zero is a generous cap on the scan.
    let bounded = x_max.is_finite();
    let cap = if bounded {
        x_max
    } else {
        let length = 4.0 * (count as f64 + 2.0) + 50.0;
        if length > MAX_ZERO_SCAN {
            return Err(ModelError::InvalidParameter {
                name: "count",
                value: count as f64,
                reason: "too many zeros: the scan would be longer than 1e6",
            });
        }
        a + length
    };
    while zeros.len() < count {
        let b = a + step;
        if b > cap + step {
            if bounded {
                break;
            }
            return Err(ModelError::BesselZero {
                order: m,
                index: zeros.len() as u32 + 1,
            });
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

fn refine(m: u32, mut lo: f64, mut hi: f64, index: u32) -> Result<f64> {
    let flo = bessel_j_prime(m, lo);
    let mut x = 0.5 * (lo + hi);
    let mf = m as f64;
    for _ in 0..100 {
        let f = bessel_j_prime(m, x);
        if f == 0.0 {
            return Ok(x);
        }
        if (f < 0.0) == (flo < 0.0) {
            lo = x;
        } else {
            hi = x;
        }
        let fpp = -f / x - (1.0 - mf * mf / (x * x)) * bessel_j(m, x);
        let newton = x - f / fpp;
        let next = if newton.is_finite() && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - x).abs() <= 4.0 * f64::EPSILON * x || hi - lo <= 4.0 * f64::EPSILON * x {
            return Ok(next);
        }
        x = next;
    }
    Err(ModelError::BesselZero { order: m, index })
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

/// The largest `x` to which [`disk_neumann`] scans: the scans of the orders `m < x`, each from
/// `m` to `x`, cover `Σ (x − m) ≈ x²/2` in all, which must stay within [`MAX_ZERO_SCAN`]:
/// `x ≤ √(2·MAX_ZERO_SCAN) ≈ 1414`, where about `5·10⁵` modes lie.
fn disk_scan_limit() -> f64 {
    (2.0 * MAX_ZERO_SCAN).sqrt()
}

/// The smallest `count` Neumann eigenvalues `(j'_{m,n}/R)²` of the disk of radius `radius`, with
/// multiplicity (each `m > 0` listed twice), ascending, starting with `k² = 0` (`(0, 0)`).
///
/// The zeros of every order are scanned once, up to the `x` where Weyl's law
/// (`N(x) ≈ x²/4 + x/2` modes with `j' ≤ x`) puts `count` modes plus a margin of a few zero
/// spacings, so about `count` modes are collected (before, the bound grew by factors of 1.5
/// from 8 and every order was rescanned each time, collecting up to 2.25 times too many).
/// Should the remainder of Weyl's law leave fewer than `count` below it, the scan is repeated
/// to a bound 5 % higher.
///
/// # Errors
/// [`ModelError::InvalidParameter`] if `radius` is not positive and finite, or so small or
/// large that an eigenvalue `(j'_{m,n}/R)²` of the list overflows or underflows;
/// [`ModelError::InvalidParameter`] naming `count`, before anything is computed, if the modes
/// asked for reach beyond `x = √(2·MAX_ZERO_SCAN) ≈ 1414` (by Weyl's law, `count` above about
/// `5·10⁵`): the scans of all orders below `x` would cover more than [`MAX_ZERO_SCAN`] (before,
/// `usize::MAX` ran until killed and `4·10⁵` took minutes); the errors of
/// [`bessel_jp_zeros_below`].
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
        let mut m = 0u32;
        // j'_{m,1} > m, so orders m ≥ x_max contribute nothing below x_max.
        while (m as f64) < x_max {
            for (n, x) in bessel_jp_zeros_below(m, x_max)?.into_iter().enumerate() {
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
            m += 1;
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
