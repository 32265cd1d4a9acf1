//! Exact Neumann spectra: zeros of J_m' against tabulated values, square and disk lists.

use motile_models::ModelError;
use motile_models::turing::spectrum::{
    bessel_j, bessel_j_prime, bessel_jp_zero, bessel_jp_zeros, bessel_jp_zeros_below, disk_neumann,
    rectangle_neumann, unit_square_neumann,
};

/// j'_{m,n} from Abramowitz & Stegun, Table 9.5 (10 significant digits).
const TABLE: [(u32, u32, f64); 14] = [
    (0, 1, 3.831705970),
    (0, 2, 7.015586670),
    (0, 3, 10.173468135),
    (1, 1, 1.841183781),
    (1, 2, 5.331442774),
    (1, 3, 8.536316366),
    (2, 1, 3.054236928),
    (2, 2, 6.706133194),
    (3, 1, 4.201188941),
    (3, 2, 8.015236598),
    (4, 1, 5.317553126),
    (5, 1, 6.415616376),
    (6, 1, 7.501266145),
    (10, 1, 11.770876674),
];

#[test]
fn bessel_prime_zeros_match_the_tables() {
    for (m, n, x) in TABLE {
        let z = bessel_jp_zero(m, n).unwrap();
        assert!((z - x).abs() < 2e-9, "j'_({m},{n}) = {z}, table {x}");
        assert!(
            bessel_j_prime(m, z).abs() < 1e-14,
            "J'_{m}({z}) = {}",
            bessel_j_prime(m, z)
        );
    }
    // McMahon's asymptotics for large n: j'_{m,n} ≈ (n + m/2 − 3/4)π − (μ + 3)/(8β), μ = 4m².
    let zs = bessel_jp_zeros(1, 40).unwrap();
    let beta = (40.0 + 0.5 - 0.75) * std::f64::consts::PI;
    assert!(
        (zs[39] - (beta - 7.0 / (8.0 * beta))).abs() < 1e-4,
        "{}",
        zs[39]
    );
    assert!(zs.windows(2).all(|w| w[1] - w[0] > 3.0));
}

#[test]
fn square_and_disk_lists() {
    let pi2 = std::f64::consts::PI.powi(2);
    let sq: Vec<_> = unit_square_neumann(6).iter().map(|m| m.k2 / pi2).collect();
    assert_eq!(sq, [0.0, 1.0, 1.0, 2.0, 4.0, 4.0]);
    let d = disk_neumann(1.0, 8).unwrap();
    let labels: Vec<_> = d.iter().map(|m| (m.first, m.second)).collect();
    assert_eq!(
        labels,
        [
            (0, 0),
            (1, 1),
            (1, 1),
            (2, 1),
            (2, 1),
            (0, 1),
            (3, 1),
            (3, 1)
        ]
    );
    let expect = [
        0.0,
        1.841183781,
        1.841183781,
        3.054236928,
        3.054236928,
        3.831705970,
        4.201188941,
    ];
    for (m, x) in d.iter().zip(expect) {
        assert!((m.k2 - x * x).abs() < 1e-8);
    }
    // Radius 2 divides every k² by 4.
    let d2 = disk_neumann(2.0, 8).unwrap();
    assert!(
        d2.iter()
            .zip(&d)
            .all(|(a, b)| (4.0 * a.k2 - b.k2).abs() < 1e-12 * (1.0 + b.k2))
    );
    assert!(disk_neumann(-1.0, 3).is_err());
}

#[test]
fn disk_unstable_modes_at_gamma_29_are_exactly_the_m2_pair() {
    // Band (5.8, 14.5): j'_{1,1}² = 3.39 below it, j'_{2,1}² = 9.33 inside, j'_{0,1}² = 14.68
    // (just) above it.
    let modes = disk_neumann(1.0, 40).unwrap();
    let inside: Vec<_> = modes
        .iter()
        .filter(|m| m.k2 > 5.8 && m.k2 < 14.5)
        .map(|m| (m.first, m.second))
        .collect();
    assert_eq!(inside, [(2, 1), (2, 1)]);
    // γ = 100, band (20, 50): the pairs m = 4, (1,2), 5, (2,2) and the radial (0,2).
    let inside: Vec<_> = modes
        .iter()
        .filter(|m| m.k2 > 20.0 && m.k2 < 50.0)
        .map(|m| (m.first, m.second))
        .collect();
    assert_eq!(
        inside,
        [
            (4, 1),
            (4, 1),
            (1, 2),
            (1, 2),
            (5, 1),
            (5, 1),
            (2, 2),
            (2, 2),
            (0, 2)
        ]
    );
}

/// Weyl's law, which `disk_neumann` uses to choose how far to scan: the number of modes with
/// `j' ≤ x` (with multiplicity, the constant included) is `x²/4 + x/2` to within `x^{2/3}`
/// (measured up to x = 400: within 0.4·x^{2/3}), far inside the margin of
/// `0.01x + 8` in `x` (`x/2·(0.01x + 8)` modes) the scan adds.
#[test]
fn disk_mode_counts_follow_weyls_law() {
    for x in [10.0f64, 20.0, 50.0, 100.0, 200.0] {
        let mut n = 1usize;
        let mut m = 0u32;
        while f64::from(m) < x {
            let zeros = bessel_jp_zeros_below(m, x).unwrap().len();
            n += if m == 0 { zeros } else { 2 * zeros };
            m += 1;
        }
        let weyl = x * x / 4.0 + x / 2.0;
        assert!(
            (n as f64 - weyl).abs() <= x.powf(2.0 / 3.0),
            "x = {x}: {n} vs {weyl}"
        );
    }
    // How far the scan went does not show in the list: a short one is a prefix of a longer.
    let short = disk_neumann(1.0, 300).unwrap();
    let long = disk_neumann(1.0, 3000).unwrap();
    assert_eq!((short.len(), long.len()), (300, 3000));
    assert_eq!(short[..], long[..300]);
}

/// A count whose modes lie beyond what the zero scans may cover (`x ≈ 1414`, about 5·10⁵
/// modes, where the scans of all orders add up to `MAX_ZERO_SCAN`) is refused at once:
/// `usize::MAX` used to run until killed (the bound grew by 1.5 and every mode below it was
/// collected, ~10¹¹ modes before any limit was met), and 6·10⁵ to take minutes.
#[test]
fn disk_lists_too_long_to_compute_are_refused_at_once() {
    for count in [usize::MAX, u32::MAX as usize, 600_000] {
        let t = std::time::Instant::now();
        let e = disk_neumann(1.0, count);
        assert!(
            matches!(e, Err(ModelError::InvalidParameter { name: "count", .. })),
            "{count}: {e:?}"
        );
        assert!(t.elapsed().as_secs_f64() < 1.0, "{count}");
    }
}

#[test]
fn zero_scans_refuse_unbounded_or_negative_limits() {
    // A NaN or infinite bound was taken as "no bound": the scan never ended.
    for x_max in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, 1e300] {
        let e = bessel_jp_zeros_below(0, x_max);
        assert!(
            matches!(e, Err(ModelError::InvalidParameter { name: "x_max", .. })),
            "{x_max}: {e:?}"
        );
    }
    assert_eq!(bessel_jp_zeros_below(0, 0.0).unwrap(), Vec::<f64>::new());
    assert_eq!(bessel_jp_zeros_below(1, 2.0).unwrap().len(), 1);
    for count in [usize::MAX, 1 << 40] {
        let e = bessel_jp_zeros(0, count);
        assert!(
            matches!(e, Err(ModelError::InvalidParameter { name: "count", .. })),
            "{e:?}"
        );
    }
    assert!(bessel_jp_zero(0, u32::MAX).is_err());
    let e = bessel_jp_zeros(u32::MAX, 1);
    assert!(
        matches!(e, Err(ModelError::InvalidParameter { name: "m", .. })),
        "{e:?}"
    );
}

#[test]
fn huge_bessel_orders_do_not_wrap() {
    // `m as i32` wrapped u32::MAX to -1: J_{-1}(1) = -J_1(1) = -0.44.
    for m in [u32::MAX, u32::MAX - 1, i32::MAX as u32, i32::MAX as u32 + 1] {
        assert_eq!(bessel_j(m, 1.0), 0.0, "J_{m}(1)");
        assert_eq!(bessel_j_prime(m, 1.0), 0.0, "J'_{m}(1)");
        assert!(
            bessel_j(m, 4e9).is_nan(),
            "J_{m}(4e9) is not computable here"
        );
    }
    assert!((bessel_j(1, 1.0) - 0.440_050_585_744_933_5).abs() < 1e-15);
}

#[test]
fn degenerate_rectangles_and_disks_are_errors() {
    const SIDE: &str = "side length must be positive and finite";
    const EXTREME: &str = "side length so extreme that an eigenvalue under- or overflows";
    // A side whose first mode has π²/l² ≈ 10³⁰⁸, and one 1 % shorter: each mode alone is
    // finite, their sum (1, 1) is not.
    let near = std::f64::consts::PI * 1e-154;
    for (lx, ly, name, reason) in [
        (0.0, 1.0, "lx", SIDE),
        (f64::NAN, 1.0, "lx", SIDE),
        (1.0, -1.0, "ly", SIDE),
        (1.0, 0.0, "ly", SIDE),
        (1.0, f64::INFINITY, "ly", SIDE),
        // k² overflows (and the constant mode was 0/0 = NaN)
        (1e-200, 1.0, "lx", EXTREME),
        (1.0, 1e-200, "ly", EXTREME),
        // π²/l² underflows to zero
        (1.0, 1e200, "ly", EXTREME),
        (
            near,
            0.99 * near,
            "lx",
            "side lengths so small that an eigenvalue overflows",
        ),
    ] {
        let e = rectangle_neumann(lx, ly, 3);
        assert!(
            matches!(e, Err(ModelError::InvalidParameter { name: n, reason: r, .. })
                if n == name && r == reason),
            "{lx} {ly}: {e:?}"
        );
    }
    assert_eq!(rectangle_neumann(2.0, 3.0, 0).unwrap(), Vec::new());
    assert_eq!(unit_square_neumann(0), Vec::new());
    // A tiny side is fine as long as the modes asked for stay finite.
    let one = rectangle_neumann(1e-200, 1.0, 1).unwrap();
    assert_eq!(one[0].k2, 0.0);
    for radius in [1e-170, 1e170, 0.0, f64::NAN] {
        let e = disk_neumann(radius, 3);
        assert!(
            matches!(e, Err(ModelError::InvalidParameter { name: "radius", .. })),
            "{radius}: {e:?}"
        );
    }
}

#[test]
fn rectangle_modes_are_merged_in_order() {
    // Against the brute-force sort of all (i, j) < count.
    let pi2 = std::f64::consts::PI.powi(2);
    for (lx, ly) in [(1.0, 1.0), (2.0, 0.5), (0.3, 7.0), (1.0, 3.0)] {
        let count = 40;
        let mut all: Vec<(f64, u32, u32)> = (0..count as u32)
            .flat_map(|i| (0..count as u32).map(move |j| (i, j)))
            .map(|(i, j)| {
                let k2 = pi2 * ((f64::from(i) / lx).powi(2) + (f64::from(j) / ly).powi(2));
                (k2, i, j)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        let got = rectangle_neumann(lx, ly, count).unwrap();
        assert_eq!(got.len(), count);
        for (g, w) in got.iter().zip(&all) {
            assert_eq!((g.first, g.second), (w.1, w.2), "{lx} {ly}");
            assert!((g.k2 - w.0).abs() <= 1e-12 * w.0, "{lx} {ly}");
        }
    }
    // Long lists no longer cost count² memory.
    assert_eq!(unit_square_neumann(200_000).len(), 200_000);
}

/// The disk list of the old implementation, rebuilt from the order-by-order scans of
/// `bessel_jp_zeros_below` (step 0.05, `O(m)` per evaluation): every order `m < x` scanned to
/// `x`, each `m > 0` twice, sorted by `(k², m, n)` and cut to `count`.
fn disk_by_order_scans(radius: f64, count: usize) -> Vec<(f64, u32, u32)> {
    let x = ((1.0 + 4.0 * count as f64).sqrt() - 1.0) * 1.01 + 8.0;
    let mut all = vec![(0.0, 0, 0)];
    let mut m = 0u32;
    while f64::from(m) < x {
        for (n, z) in (1u32..).zip(bessel_jp_zeros_below(m, x).unwrap()) {
            let k2 = (z / radius) * (z / radius);
            all.extend(std::iter::repeat_n((k2, m, n), if m == 0 { 1 } else { 2 }));
        }
        m += 1;
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    assert!(all.len() >= count, "{} < {count}", all.len());
    all.truncate(count);
    all
}

/// `disk_neumann` scans all orders at once on a grid (Miller rows, Taylor refinement); it
/// gives the same list as the per-order scans: the same labels in the same order (so no zero
/// missed or duplicated, the multiplicities unchanged) and `k²` to 10⁻¹² relative.
#[test]
fn disk_list_matches_the_per_order_scans() {
    for (radius, count) in [(1.0, 5000), (0.37, 700), (3.5, 1)] {
        let want = disk_by_order_scans(radius, count);
        let got = disk_neumann(radius, count).unwrap();
        assert_eq!(got.len(), count);
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!((g.first, g.second), (w.1, w.2), "R = {radius}, mode {i}");
            assert!(
                (g.k2 - w.0).abs() <= 1e-12 * w.0,
                "R = {radius}, mode {i} ({}, {}): {} vs {}",
                w.1,
                w.2,
                g.k2,
                w.0
            );
        }
    }
}

/// j'_{m,n} to 11 digits (Abramowitz & Stegun, Table 9.5; the first zero of `J_0'` after 0
/// is j_{1,1}).
#[test]
fn disk_list_has_the_tabulated_zeros() {
    let modes = disk_neumann(1.0, 200).unwrap();
    let find = |m: u32, n: u32| {
        let k2 = modes
            .iter()
            .find(|d| (d.first, d.second) == (m, n))
            .unwrap_or_else(|| panic!("({m}, {n}) missing"))
            .k2;
        k2.sqrt()
    };
    for (m, n, x) in [
        (1, 1, 1.841_183_781_3),
        (0, 1, 3.831_705_970_2),
        (2, 1, 3.054_236_928_2),
    ] {
        assert!((find(m, n) - x).abs() < 1e-10, "({m}, {n}): {}", find(m, n));
    }
    for (m, n, x) in TABLE {
        assert!((find(m, n) - x).abs() < 2e-9, "({m}, {n}): {}", find(m, n));
    }
}

/// The longest list accepted (5·10⁵ modes, j' up to ~1413) is consistent with the theory of
/// the zeros: every value a zero of `J_m'` (by `libm`), `m = 0` once and `m ≥ 1` twice, the
/// radial indices of each order `1, 2, …` without gaps, the interlacing
/// `j'_{m,s} < j'_{m+1,s} < j'_{m,s+1}` (in the numbering of A&S 9.5, where `j'_{0,1} = 0`
/// is the constant mode and the list's `(0, n)` is `j'_{0,n+1}`), the list closed under it
/// (with `(m, s)` it holds `(m, s − 1)`, `(m − 1, s)` and `(m + 1, s − 1)`), and Weyl's law
/// for the count below `x`.
#[test]
fn longest_disk_list_interlaces_and_follows_weyls_law() {
    use std::collections::HashMap;
    let count = 500_000;
    let modes = disk_neumann(1.0, count).unwrap();
    assert_eq!(modes.len(), count);
    assert_eq!((modes[0].k2, modes[0].first, modes[0].second), (0.0, 0, 0));
    assert!(modes.windows(2).all(|w| w[0].k2 <= w[1].k2));
    // (m, s) in A&S numbering → (copies, j').
    let mut zeros: HashMap<(u32, u32), (usize, f64)> = HashMap::new();
    for d in &modes {
        let s = if d.first == 0 { d.second + 1 } else { d.second };
        let e = zeros.entry((d.first, s)).or_insert((0, d.k2.sqrt()));
        e.0 += 1;
        assert_eq!(e.1, d.k2.sqrt());
    }
    let last = modes[count - 1];
    for (&(m, s), &(copies, z)) in &zeros {
        let want = if m == 0 { 1 } else { 2 };
        // The cut at `count` may split the last pair.
        let cut = (m, s) == (last.first, last.second) && copies == 1;
        assert!(
            copies == want || cut,
            "(m, s) = ({m}, {s}) listed {copies} times"
        );
        let jp = bessel_j_prime(m, z);
        assert!(jp.abs() < 1e-13, "J'_{m}({z}) = {jp}");
        let j = |m: u32, s: u32| {
            zeros
                .get(&(m, s))
                .unwrap_or_else(|| panic!("j'_({m},{s}) missing, j'_({m},{}) listed", s + 1))
                .1
        };
        if s > 1 {
            // Consecutive zeros are more than 3 apart (the scan's cells are 0.25 wide).
            let gap_ok = (m, s) == (0, 2) || z - j(m, s - 1) > 3.0;
            assert!(gap_ok, "j'_({m},{s}) − j'_({m},{}) ≤ 3", s - 1);
            assert!(j(m, s - 1) < z, "j'_({m},{}) ≥ j'_({m},{s})", s - 1);
            let right = j(m + 1, s - 1);
            assert!(
                right < z,
                "j'_({},{}) = {right} ≥ j'_({m},{s}) = {z}",
                m + 1,
                s - 1
            );
        }
        if m > 0 {
            let left = j(m - 1, s);
            assert!(left < z, "j'_({},{s}) = {left} ≥ j'_({m},{s}) = {z}", m - 1);
        }
    }
    // High orders, whose first zeros lie ~m^{1/3} above m and closer together than π, agree
    // with the per-order scan (which failed from m = 1000, n = 10 before it was fixed).
    for m in [700u32, 1000, 1300] {
        let listed: Vec<f64> = (1u32..)
            .map_while(|s| zeros.get(&(m, s)).map(|e| e.1))
            .collect();
        assert!(
            listed.len() >= 10 || m == 1300,
            "order {m}: {}",
            listed.len()
        );
        let scanned = bessel_jp_zeros(m, listed.len()).unwrap();
        for (s, (a, b)) in listed.iter().zip(&scanned).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * b,
                "j'_({m},{}) = {a} vs {b}",
                s + 1
            );
        }
    }
    // Weyl: N(x) = x²/4 + x/2 + O(x^{2/3}), for x up to the end of the list (measured: within
    // 0.37·x^{2/3}).
    let top = last.k2.sqrt();
    for x in [50.0f64, 100.0, 200.0, 400.0, 700.0, 1000.0, 1200.0, 1400.0] {
        assert!(x < top);
        let n = modes.partition_point(|d| d.k2 <= x * x);
        let weyl = x * x / 4.0 + x / 2.0;
        assert!(
            (n as f64 - weyl).abs() <= x.powf(2.0 / 3.0),
            "x = {x}: {n} vs {weyl}"
        );
    }
}

/// `J_m'` itself, not only its zeros (whose places do not show its sign): `J_0' = −J_1` and
/// `J_m' = (J_{m−1} − J_{m+1})/2`, against tabulated values at `x = 1`.
#[test]
fn bessel_derivatives_have_their_sign_and_value() {
    // J_0(1), J_1(1), J_2(1), J_3(1) (Abramowitz & Stegun, Table 9.1).
    let j = [
        0.765_197_686_557_966_6,
        0.440_050_585_744_933_5,
        0.114_903_484_931_900_5,
        0.019_563_353_982_668_4,
    ];
    for (m, want) in [
        (0, -j[1]),
        (1, 0.5 * (j[0] - j[2])),
        (2, 0.5 * (j[1] - j[3])),
    ] {
        let got = bessel_j_prime(m, 1.0);
        assert!((got - want).abs() < 1e-15, "J'_{m}(1) = {got}, want {want}");
    }
}

/// Orders beyond `libm::jn` are zero only where `J_m` underflows, `|x| < m/3`; from `m/3` on
/// they are NaN, for `J_m` and `J_m'` alike: `jn` with such an order would wrap `m ± 1` (and
/// take minutes at large `x`).
#[test]
fn huge_orders_are_nan_from_a_third_of_the_order() {
    for m in [i32::MAX as u32, i32::MAX as u32 + 1, u32::MAX] {
        let third = f64::from(m) / 3.0;
        assert_eq!(bessel_j(m, third.next_down()), 0.0, "J_{m} below m/3");
        assert!(bessel_j(m, third).is_nan(), "J_{m}(m/3)");
        assert!(bessel_j(m, -third).is_nan(), "J_{m}(-m/3)");
        assert_eq!(
            bessel_j_prime(m, -third.next_down()),
            0.0,
            "J'_{m} below m/3"
        );
        assert!(bessel_j_prime(m, third).is_nan(), "J'_{m}(m/3)");
        assert!(bessel_j_prime(m, 4e9).is_nan(), "J'_{m}(4e9)");
    }
}

/// The largest order `libm::jn` takes, `i32::MAX − 1`, is scanned (its zeros lie above
/// `2·10⁹`, so none below 10, and no `J_m'` is evaluated: each costs `O(m)`); one more is
/// refused.
#[test]
fn the_largest_jn_order_is_scanned_and_the_next_refused() {
    let top = i32::MAX as u32 - 1;
    assert_eq!(bessel_jp_zeros_below(top, 10.0).unwrap(), Vec::<f64>::new());
    for m in [top + 1, u32::MAX] {
        let e = bessel_jp_zeros_below(m, 10.0);
        assert!(
            matches!(e, Err(ModelError::InvalidParameter { name: "m", .. })),
            "{m}: {e:?}"
        );
    }
}

/// The first zeros of a high order lie only `~0.81 m^{1/3}` above `m`, so the scan must start
/// below them, and they are closer together than the `π` of large `n`, so the scan may not be
/// cut at `4` per zero: at `m = 30 000`, `j'_{m,1} ≈ 30 025.1` (5 below `m/0.999`) and
/// `j'_{m,2} ≈ 30 080.2` (the old cut, `0.999m + 0.05 + 4·4 + 50`, was at 30 036). The
/// asymptotic expansion (DLMF 10.21.42) `j'_{ν,1} = ν + |a'_1| (ν/2)^{1/3} + 0.0724901 ν^{−1/3}
/// − 0.0509831 ν^{−1} + O(ν^{−5/3})`, `a'_1 = −1.0187929716474711` the first zero of `Ai'`, is
/// good to ~10⁻¹¹ here, and `j'_{ν,2}` has `|a'_2| = 3.2481975821798366` in place of `|a'_1|`.
#[test]
fn first_zeros_of_a_high_order_are_found() {
    let nu = 30_000.0f64;
    let zeros = bessel_jp_zeros(30_000, 2).unwrap();
    let first =
        nu + 1.018_792_971_647_471 * (nu / 2.0).cbrt() + 0.072_490_1 / nu.cbrt() - 0.050_983_1 / nu;
    assert!((zeros[0] - first).abs() < 1e-6, "{} vs {first}", zeros[0]);
    // The second zero's expansion has a larger ν^{−1/3} term: compare its leading terms only.
    let second = nu + 3.248_197_582_179_836_6 * (nu / 2.0).cbrt();
    assert!((zeros[1] - second).abs() < 0.1, "{} vs {second}", zeros[1]);
}

/// A count whose last zero is certainly beyond the longest scan (`(count − 2)π >
/// MAX_ZERO_SCAN`) is refused at once; the largest count that is not (318 311: its zero lies at
/// about `10⁶ + 3.9`, past `1 + 10⁶`) is refused when the scan reaches its end, with the same
/// error rather than "zero not found".
#[test]
fn zero_counts_beyond_the_longest_scan_are_refused() {
    let t = std::time::Instant::now();
    let e = bessel_jp_zeros(0, 318_312);
    assert!(t.elapsed().as_secs_f64() < 0.5);
    let refused = |e: &Result<Vec<f64>, ModelError>, count: f64| {
        matches!(e, Err(ModelError::InvalidParameter { name: "count", value, reason })
            if *value == count && reason.contains("longer than 1e6"))
    };
    assert!(refused(&e, 318_312.0), "{e:?}");
    let e = bessel_jp_zeros(0, 318_311);
    assert!(refused(&e, 318_311.0), "{e:?}");
}
