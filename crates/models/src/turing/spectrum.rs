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

/// `J_m(x)`, the Bessel function of the first kind of integer order `m`.
pub fn bessel_j(m: u32, x: f64) -> f64 {
    libm::jn(m as i32, x)
}

/// `J_m'(x)`.
pub fn bessel_j_prime(m: u32, x: f64) -> f64 {
    if m == 0 {
        -libm::j1(x)
    } else {
        0.5 * (libm::jn(m as i32 - 1, x) - libm::jn(m as i32 + 1, x))
    }
}

/// The first `count` positive zeros `j'_{m,1} < j'_{m,2} < …` of `J_m'`.
///
/// For `m = 0` these are the zeros of `J_1` (`3.8317…`); the trivial zero `x = 0` of `J_m'` for
/// `m ≥ 2` (and the constant mode for `m = 0`) is not included.
///
/// # Errors
/// [`ModelError::BesselZero`] if a zero cannot be bracketed or refined (not expected for
/// `m, n` up to a few hundred).
pub fn bessel_jp_zeros(m: u32, count: usize) -> Result<Vec<f64>> {
    scan_zeros(m, count, f64::INFINITY)
}

/// All positive zeros of `J_m'` below `x_max`, ascending (as [`bessel_jp_zeros`]).
///
/// # Errors
/// As [`bessel_jp_zeros`].
pub fn bessel_jp_zeros_below(m: u32, x_max: f64) -> Result<Vec<f64>> {
    scan_zeros(m, usize::MAX, x_max)
}

/// Scans `J_m'` for sign changes until `count` zeros are found or `x > x_max`.
fn scan_zeros(m: u32, count: usize, x_max: f64) -> Result<Vec<f64>> {
    let mut zeros = Vec::new();
    let step = 0.05;
    let mut a = if m == 0 { 1.0 } else { m as f64 * 0.999 + 0.05 };
    let mut fa = bessel_j_prime(m, a);
    // Zeros are asymptotically π apart; 4 units per zero is a generous cap on the scan.
    let bounded = x_max.is_finite();
    let cap = if bounded {
        x_max
    } else {
        a + 4.0 * (count as f64 + 2.0) + 50.0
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
/// # Panics
/// Panics if `lx` or `ly` is not positive.
pub fn rectangle_neumann(lx: f64, ly: f64, count: usize) -> Vec<ExactMode> {
    assert!(lx > 0.0 && ly > 0.0, "side lengths must be positive");
    let pi2 = std::f64::consts::PI * std::f64::consts::PI;
    // All (i, j) with i, j < count cover the first `count` eigenvalues.
    let n = count as u32 + 1;
    let mut all: Vec<ExactMode> = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| ExactMode {
            k2: pi2 * ((i * i) as f64 / (lx * lx) + (j * j) as f64 / (ly * ly)),
            first: i,
            second: j,
        })
        .collect();
    all.sort_by(|a, b| {
        a.k2.total_cmp(&b.k2)
            .then((a.first, a.second).cmp(&(b.first, b.second)))
    });
    all.truncate(count);
    all
}

/// The smallest `count` Neumann eigenvalues of the unit square, `π²(i² + j²)`, with
/// multiplicity.
pub fn unit_square_neumann(count: usize) -> Vec<ExactMode> {
    rectangle_neumann(1.0, 1.0, count)
}

/// The smallest `count` Neumann eigenvalues `(j'_{m,n}/R)²` of the disk of radius `radius`, with
/// multiplicity (each `m > 0` listed twice), ascending, starting with `k² = 0` (`(0, 0)`).
///
/// # Errors
/// [`ModelError::InvalidParameter`] if `radius` is not positive and finite; the errors of
/// [`bessel_jp_zeros`].
pub fn disk_neumann(radius: f64, count: usize) -> Result<Vec<ExactMode>> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(ModelError::InvalidParameter {
            name: "radius",
            value: radius,
            reason: "must be positive and finite",
        });
    }
    // Zeros of J_m' up to x_max; enlarge x_max until `count` eigenvalues lie below it.
    let mut x_max = 8.0_f64;
    loop {
        let mut all = vec![ExactMode {
            k2: 0.0,
            first: 0,
            second: 0,
        }];
        let mut m = 0u32;
        // j'_{m,1} > m, so orders m ≥ x_max contribute nothing below x_max.
        while (m as f64) < x_max {
            for (n, x) in bessel_jp_zeros_below(m, x_max)?.into_iter().enumerate() {
                let mode = ExactMode {
                    k2: (x / radius) * (x / radius),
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
        x_max *= 1.5;
    }
}
