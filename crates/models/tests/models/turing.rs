//! The dispersion relation, Turing conditions, band, fastest mode and the 2-SBDF amplification.

use approx::assert_relative_eq;
use motile_models::turing::{Complex, FastestMode, TuringAnalysis};
use motile_models::{ModelError, Schnakenberg};

fn schnakenberg(gamma: f64) -> TuringAnalysis {
    let k = Schnakenberg::with_gamma(gamma);
    TuringAnalysis::of(&k, k.diffusivities(), [1.0, 1.0]).unwrap()
}

#[test]
fn turing_conditions_hold_for_the_thesis_parameters() {
    for gamma in [29.0, 100.0] {
        let c = schnakenberg(gamma).conditions();
        // tr γJ = −0.2γ, det γJ = γ², κ = d f_u + g_v = 7γ, κ² − 4d det = 9γ².
        assert_relative_eq!(c.trace, -0.2 * gamma, epsilon = 1e-12);
        assert_relative_eq!(c.determinant, gamma * gamma, max_relative = 1e-14);
        assert_relative_eq!(c.kappa, 7.0 * gamma, max_relative = 1e-14);
        assert_relative_eq!(c.discriminant, 9.0 * gamma * gamma, max_relative = 1e-13);
        assert!(c.stable_without_diffusion && c.unstable_with_diffusion && c.is_turing_unstable());
    }
    // Equal diffusivities never give a Turing instability.
    let k = Schnakenberg {
        d: 1.0,
        ..Default::default()
    };
    let an = TuringAnalysis::of(&k, k.diffusivities(), [1.0, 1.0]).unwrap();
    assert!(!an.conditions().is_turing_unstable());
    assert!(an.unstable_band().is_none());
}

#[test]
fn turing_conditions_are_strict_inequalities() {
    // Each condition at its boundary, with exactly representable entries: tr J = 0 (a centre
    // without diffusion), det J = 0, κ = 0 (with a negative or a positive discriminant) and
    // κ² = 4 d_u d_v det J (h touches zero without becoming negative) all fail (3.2.25) or
    // (3.2.26).
    let cases = [
        // (J, D, stable without diffusion, unstable with diffusion)
        ([[1.0, 1.0], [-2.0, -1.0]], [1.0, 1.0], false, false), // tr = 0, κ = 0
        ([[-1.0, 1.0], [1.0, -1.0]], [1.0, 1.0], false, false), // det = 0
        ([[1.0, 1.0], [1.0, -1.0]], [1.0, 1.0], false, false),  // κ = 0, κ² − 4 det = 8
        ([[1.0, 1.5], [-1.5, -2.0]], [1.0, 4.0], true, false),  // κ = 2, κ² = 4·4·0.25
        ([[1.0, 1.5], [-1.5, -2.0]], [1.0, 5.0], true, true),   // κ = 3, κ² > 4·5·0.25
    ];
    for (j, d, stable, unstable) in cases {
        let an = TuringAnalysis::new([1.0, 1.0], j, d).unwrap();
        let c = an.conditions();
        assert_eq!(
            (c.stable_without_diffusion, c.unstable_with_diffusion),
            (stable, unstable),
            "J = {j:?}, D = {d:?}: {c:?}"
        );
        // The band is where h < 0: none where h only touches zero (not a band of width 0).
        let band = an.unstable_band();
        assert_eq!(
            band.is_some(),
            unstable || c.determinant < 0.0,
            "J = {j:?}: {band:?}"
        );
    }
}

#[test]
fn band_is_gamma_over_5_to_gamma_over_2() {
    // h(k²) = 10k⁴ − 7γk² + γ² = (5k² − γ)(2k² − γ): the band is (γ/5, γ/2).
    for (gamma, lo, hi) in [(29.0, 5.8, 14.5), (100.0, 20.0, 50.0)] {
        let an = schnakenberg(gamma);
        let (k1, k2) = an.unstable_band().unwrap();
        assert_relative_eq!(k1, lo, max_relative = 1e-14);
        assert_relative_eq!(k2, hi, max_relative = 1e-14);
        assert!(an.h(k1).abs() < 1e-10 * gamma * gamma && an.h(k2).abs() < 1e-10 * gamma * gamma);
        // Re λ > 0 exactly inside the band.
        for i in 0..=600 {
            let q = 0.1 * f64::from(i) * gamma / 29.0;
            let r = an.growth_rate(q);
            if q > lo * (1.0 + 1e-9) && q < hi * (1.0 - 1e-9) {
                assert!(r > 0.0, "k² = {q}: {r}");
            } else if q < lo * (1.0 - 1e-9) || q > hi * (1.0 + 1e-9) {
                assert!(r < 0.0, "k² = {q}: {r}");
            }
        }
    }
}

#[test]
fn dispersion_roots_are_the_eigenvalues_of_j_minus_k2_d() {
    let an = schnakenberg(29.0);
    for q in [0.0, 1.0, 2.846, 3.39, 9.33, 14.68, 50.0, 500.0] {
        let m = an.mode_matrix(q);
        let mat = nalgebra::Matrix2::new(m[0][0], m[0][1], m[1][0], m[1][1]);
        let mut ev: Vec<_> = mat.complex_eigenvalues().iter().copied().collect();
        ev.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
        let lam = an.dispersion(q);
        let scale = 1.0 + q * 11.0 + 29.0;
        for (l, e) in lam.iter().zip(&ev) {
            assert!(
                (l.re - e.re).abs() < 1e-12 * scale
                    && (l.im.abs() - e.im.abs()).abs() < 1e-6 * scale,
                "{q}: {lam:?} {ev:?}"
            );
        }
    }
    // Complex roots come as a conjugate pair.
    let [a, b] = an.dispersion(1.0);
    assert!(a.im != 0.0 && b.re == a.re && b.im == -a.im, "{a:?} {b:?}");
    // k² = 0: λ = −2.9 ± i√(29² − 2.9²).
    let l0 = an.dispersion(0.0);
    assert_relative_eq!(l0[0].re, -2.9, epsilon = 1e-13);
    assert_relative_eq!(
        l0[0].im.abs(),
        (29.0f64 * 29.0 - 2.9 * 2.9).sqrt(),
        epsilon = 1e-12
    );
}

#[test]
fn fastest_mode_is_the_maximum_of_the_growth_rate() {
    for gamma in [29.0, 100.0] {
        let an = schnakenberg(gamma);
        let f = an.fastest_growing();
        // Closed form: 810 q² + 324 γ q − 185.4 γ² = 0, q = γ(√(324² + 4·810·185.4) − 324)/1620.
        let q = gamma * ((324.0f64 * 324.0 + 4.0 * 810.0 * 185.4).sqrt() - 324.0) / 1620.0;
        assert_relative_eq!(f.k2, q, max_relative = 1e-12);
        // λ = −h'/β' = (7γ − 20q)/11 there.
        assert_relative_eq!(
            f.rate,
            (7.0 * gamma - 20.0 * q) / 11.0,
            max_relative = 1e-12
        );
        // A fine scan finds nothing larger.
        let (lo, hi) = an.unstable_band().unwrap();
        let best = (0..=100_000)
            .map(|i| an.growth_rate(lo + (hi - lo) * f64::from(i) / 1e5))
            .fold(f64::MIN, f64::max);
        assert!(best <= f.rate * (1.0 + 1e-12) && best >= f.rate * (1.0 - 1e-8));
    }
    // γ = 29: k² ≈ 9.2377 with rate ≈ 1.659 — next to j'_{2,1}² = 9.3284 on the unit disk.
    let f = schnakenberg(29.0).fastest_growing();
    assert!(
        (f.k2 - 9.2377).abs() < 1e-3 && (f.rate - 1.659).abs() < 1e-3,
        "{f:?}"
    );
}

#[test]
fn the_analysis_does_not_depend_on_the_order_of_the_species() {
    // Swapping u and v (J → PJP, D → PDP) changes no eigenvalue of J − k²D: the same
    // conditions, band, fastest mode and 2-SBDF rates, now with the faster-diffusing species first
    // (d_u > d_v, which the analytic fastest mode normalises differently).
    for gamma in [29.0, 100.0] {
        let an = schnakenberg(gamma);
        let [[a, b], [c, d]] = an.jacobian;
        let [su, sv] = an.steady_state;
        let [du, dv] = an.diffusivity;
        let swapped = TuringAnalysis::new([sv, su], [[d, c], [b, a]], [dv, du]).unwrap();
        let (x, y) = (an.conditions(), swapped.conditions());
        assert_eq!((x.trace, x.determinant), (y.trace, y.determinant));
        assert_relative_eq!(x.kappa, y.kappa, max_relative = 1e-14);
        assert!(y.is_turing_unstable());
        let ((p1, p2), (q1, q2)) = (
            an.unstable_band().unwrap(),
            swapped.unstable_band().unwrap(),
        );
        assert_relative_eq!(p1, q1, max_relative = 1e-13);
        assert_relative_eq!(p2, q2, max_relative = 1e-13);
        let (f, g) = (an.fastest_growing(), swapped.fastest_growing());
        assert_relative_eq!(f.k2, g.k2, max_relative = 1e-12);
        assert_relative_eq!(f.rate, g.rate, max_relative = 1e-12);
        // So does the 2-SBDF amplification of each mode (its P = 3I + 2τk²D swaps too).
        for q in [1.0, f.k2, 40.0] {
            let (x, y) = (
                an.sbdf2_growth_rate(q, 2e-3).unwrap(),
                swapped.sbdf2_growth_rate(q, 2e-3).unwrap(),
            );
            assert_relative_eq!(x, y, max_relative = 1e-10);
            let (x, y) = (
                an.sbdf2_leading_error(q, 2e-3).unwrap().unwrap(),
                swapped.sbdf2_leading_error(q, 2e-3).unwrap().unwrap(),
            );
            assert_relative_eq!(x.re, y.re, max_relative = 1e-9);
            assert!(
                (x.im - y.im).abs() <= 1e-9 * x.abs(),
                "k² = {q}: {x:?} {y:?}"
            );
        }
    }
}

#[test]
fn fastest_mode_without_a_band_is_found_numerically() {
    let k = Schnakenberg {
        d: 1.0,
        ..Default::default()
    };
    let an = TuringAnalysis::of(&k, k.diffusivities(), [1.0, 1.0]).unwrap();
    let f = an.fastest_growing();
    // With D = I, λ(k²) = λ(0) − k², so the maximum is the homogeneous mode, Re λ = tr J / 2.
    assert_eq!(f.k2, 0.0);
    assert_relative_eq!(f.rate, -0.1 * 29.0, epsilon = 1e-12);
}

/// With `tr J > 0` the homogeneous mode can outgrow the band (complex roots at low k²): the
/// fastest mode is the maximum over all `k² ≥ 0`, not the stationary point inside the band.
#[test]
fn fastest_mode_looks_outside_the_band_when_tr_j_is_positive() {
    let an = TuringAnalysis::new([1.0, 1.0], [[1.0, 1.0], [-2.0, 0.5]], [1.0, 10.0]).unwrap();
    assert!(an.conditions().trace > 0.0 && an.unstable_band().is_some());
    let f = an.fastest_growing();
    let scan = (0..=100_000)
        .map(|i| an.growth_rate(f64::from(i) * 1e-4))
        .fold(f64::MIN, f64::max);
    // Re λ(0) = tr J / 2 = 0.75 (complex roots), more than anything in the band.
    assert_relative_eq!(an.growth_rate(0.0), 0.75, epsilon = 1e-15);
    assert!(f.rate >= scan * (1.0 - 1e-12), "{f:?} vs scan {scan}");
    assert_relative_eq!(f.rate, 0.75, epsilon = 1e-12);
}

/// With `tr J > 0` but a band whose modes outgrow the homogeneous one, the scan and its
/// golden-section refinement must find the stationary point inside the band.
#[test]
fn fastest_mode_found_numerically_inside_the_band_is_the_stationary_point() {
    // tr J = 0.1 > 0 (Re λ(0) = 0.05, complex roots), det J = 1.1, κ = 9.1: band (0.144, 0.766).
    for (j, d) in [
        ([[1.0, 1.0], [-2.0, -0.9]], [1.0, 10.0]),
        ([[1.0, 1.0], [-2.0, -0.9]], [0.1, 1.0]),
        // The faster species first.
        ([[-0.9, -2.0], [1.0, 1.0]], [10.0, 1.0]),
    ] {
        let an = TuringAnalysis::new([1.0, 1.0], j, d).unwrap();
        assert!(an.conditions().trace > 0.0);
        let (q1, q2) = an.unstable_band().unwrap();
        let f = an.fastest_growing();
        assert!(f.k2 > q1 && f.k2 < q2, "{f:?} outside ({q1}, {q2})");
        assert_eq!(f.rate, an.growth_rate(f.k2));
        assert_stationary_maximum(&an, f, 2.0 * q2);
    }
}

/// `f` is an interior maximum of `Re λ(k²)`: there ∂λ/∂k² = 0, i.e. λ = −h'/β' =
/// (κ − 2 d_u d_v k²)/(d_u + d_v), to 10⁻⁶ (the scan's grid spacing is 1/2000 of its range: the
/// golden-section refinement must do much better), and nothing on a 200 000-point scan of
/// `[0, end]` grows faster.
fn assert_stationary_maximum(an: &TuringAnalysis, f: FastestMode, end: f64) {
    let [du, dv] = an.diffusivity;
    let stationary = (an.conditions().kappa - 2.0 * du * dv * f.k2) / (du + dv);
    assert_relative_eq!(f.rate, stationary, max_relative = 1e-6);
    let best = (0..=200_000)
        .map(|i| an.growth_rate(end * f64::from(i) / 2e5))
        .fold(f64::MIN, f64::max);
    let scale = f.rate.abs();
    assert!(
        best <= f.rate + 1e-13 * scale && best >= f.rate - 1e-6 * scale,
        "{f:?} vs scan {best}"
    );
}

/// Without a band (here κ² < 4 d_u d_v det J), the fastest mode can still lie far out, at the
/// reaction scale `|J|/d`: the scan must reach it.
#[test]
fn fastest_mode_without_a_band_can_lie_at_the_reaction_scale() {
    let (j, d) = ([[-18.0, 17.5], [-12.4, 7.9]], [1.3e-3, 0.165e-3]);
    let an = TuringAnalysis::new([1.0, 1.0], j, d).unwrap();
    assert!(an.unstable_band().is_none() && an.conditions().stable_without_diffusion);
    let f = an.fastest_growing();
    // Re λ(0) = tr J / 2 = −5.05; the maximum is −0.357 near k² = 18 235.
    assert!((f.k2 - 18_235.0).abs() < 10.0 && f.rate > -0.36, "{f:?}");
    assert_stationary_maximum(&an, f, 1e5);
}

/// With `det J < 0`, `h(0) < 0`: the band starts at 0 whatever κ is (here κ < 0, where
/// (3.2.26) fails).
#[test]
fn band_with_a_negative_determinant_starts_at_zero() {
    let an = TuringAnalysis::new([1.0, 1.0], [[-1.0, 1.0], [1.0, 0.0]], [1.0, 10.0]).unwrap();
    let c = an.conditions();
    assert!(c.determinant < 0.0 && c.kappa < 0.0 && !c.unstable_with_diffusion);
    let (q1, q2) = an.unstable_band().expect("h(0) = det J < 0");
    assert_eq!(q1, 0.0);
    assert!(an.h(q2).abs() <= 1e-14 && an.h(0.5 * q2) < 0.0 && an.h(1.01 * q2) > 0.0);
    assert!(an.growth_rate(0.01) > 0.0);
    // det J > 0 and κ < 0: no band.
    let stable = TuringAnalysis::new([1.0, 1.0], [[-1.0, 1.0], [-1.0, -1.0]], [1.0, 10.0]).unwrap();
    assert_eq!(stable.unstable_band(), None);
}

#[test]
fn sbdf2_rate_converges_at_second_order_with_the_predicted_constant() {
    let an = schnakenberg(29.0);
    // Unstable real, stable real, stable complex (k² = 0, and k² = 1 where the diffusion term
    // wᵀKv/wᵀv of the leading error is a complex quotient) modes.
    for q in [9.8696, 3.39, 40.0, 0.0, 1.0] {
        check_leading_error(&an, q);
    }
    // Triangular J − K, where one of the two candidate eigenvectors from the rows (right
    // eigenvector of the upper, left of the lower triangular one) vanishes at λ = m₁₁ and the
    // other (its second entry the larger) must be taken. With v or w ∝ e₂ the term wᵀKv/wᵀv
    // is d_v k², exactly.
    let upper = TuringAnalysis::new([1.0, 1.0], [[-2.0, 0.1], [0.0, -1.0]], [1.0, 10.0]).unwrap();
    let lower = TuringAnalysis::new([1.0, 1.0], [[-2.0, 0.0], [0.1, -1.0]], [1.0, 10.0]).unwrap();
    for an in [upper, lower] {
        // k² = 0.05: m₀₀ = −2.05 < m₁₁ = −1.5 = λ.
        let (q, tau, lam) = (0.05, 1e-3, -1.5);
        assert_eq!(an.dispersion(q)[0].re, lam);
        let lead = an.sbdf2_leading_error(q, tau).unwrap().unwrap();
        let exact = -tau * tau * lam * lam * (2.0 * lam / 3.0 + 10.0 * q);
        assert_relative_eq!(lead.re, exact, max_relative = 1e-12);
    }
}

/// The 2-SBDF rate error of the mode `q` converges at second order to the predicted leading
/// term, for τ = 2e-3 / 2^i, i < 5.
fn check_leading_error(an: &TuringAnalysis, q: f64) {
    let lam = an.dispersion(q)[0].re;
    let mut prev: Option<(f64, f64)> = None;
    for i in 0..5 {
        let tau = 2e-3 / f64::from(1 << i);
        let err = an.sbdf2_growth_rate(q, tau).unwrap() - lam;
        let lead = an.sbdf2_leading_error(q, tau).unwrap().unwrap().re;
        // The leading term predicts the error up to a relative O(|λ|τ): the mismatch halves
        // with τ (or is already below 0.1 %) and is below 3 % at τ = 1.25e-4 (at k² = 0,
        // λ = −2.9 ± 28.85i, the real part of λ³ is suppressed by cos(3 arg λ) = 0.29, so the
        // next term shows more there).
        let mismatch = (err - lead).abs() / lead.abs();
        if i == 4 {
            assert!(mismatch < 0.03, "k² = {q}: mismatch {mismatch}");
        }
        if let Some((p, pm)) = prev {
            let order = (p / err).abs().log2();
            assert!((1.8..2.2).contains(&order), "k² = {q}: order {order}");
            assert!(
                mismatch < 0.6 * pm || mismatch < 1e-3,
                "k² = {q}: mismatch {pm} -> {mismatch}"
            );
        }
        prev = Some((err, mismatch));
    }
}

#[test]
fn complex_leading_error_predicts_the_frequency_error_too() {
    // For complex λ the root ρ ≈ e^{λ_h τ} of 2-SBDF is complex: ln ρ / τ − λ, real part and
    // imaginary part (the error in the frequency), is the complex leading error up to O(τ³).
    let an = schnakenberg(29.0);
    for q in [0.0, 1.0, 2.0] {
        let lam = an.dispersion(q)[0];
        assert!(lam.im != 0.0);
        let tau = 1.25e-4;
        let rho = an
            .sbdf2_roots(q, tau)
            .unwrap()
            .into_iter()
            .find(|r| r.im * lam.im > 0.0)
            .unwrap();
        let l = rho.ln();
        let err = Complex::new(l.re / tau - lam.re, l.im / tau - lam.im);
        let lead = an.sbdf2_leading_error(q, tau).unwrap().unwrap();
        let miss = Complex::new(err.re - lead.re, err.im - lead.im).abs() / lead.abs();
        assert!(miss < 0.02, "k² = {q}: error {err:?}, predicted {lead:?}");
    }
}

#[test]
fn leading_error_is_none_only_at_a_double_root() {
    // J = (1 1; −1 −1) at k² = 0 is a Jordan block: λ = 0 twice, and wᵀv = 0.
    let jordan = TuringAnalysis::new([1.0, 1.0], [[1.0, 1.0], [-1.0, -1.0]], [1.0, 10.0]).unwrap();
    assert_eq!(jordan.sbdf2_leading_error(0.0, 1e-3).unwrap(), None);
    // Split by J₁₀ = −1 + 2⁻⁴⁰ (det = −2⁻⁴⁰): λ = ±2⁻²⁰, |wᵀv| ≈ 2⁻²⁰ |v||w|, far above the
    // 1e-12 cut.
    let j10 = -1.0 + 2.0_f64.powi(-40);
    let split = TuringAnalysis::new([1.0, 1.0], [[1.0, 1.0], [j10, -1.0]], [1.0, 10.0]);
    let lead = split.unwrap().sbdf2_leading_error(0.0, 1e-3).unwrap();
    assert!(lead.is_some_and(|z| z.re.is_finite()), "{lead:?}");
}

#[test]
fn sbdf2_analysis_refuses_a_bad_step_or_wavenumber() {
    // tau = 0 or NaN hit an assert; tau = -1 gave a leading error for a step that cannot exist.
    let an = schnakenberg(29.0);
    for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let named_tau = |e: motile_models::ModelError| {
            matches!(e, ModelError::InvalidParameter { name: "tau", .. })
        };
        assert!(
            named_tau(an.sbdf2_companion(1.0, tau).unwrap_err()),
            "{tau}"
        );
        assert!(named_tau(an.sbdf2_roots(1.0, tau).unwrap_err()), "{tau}");
        assert!(
            named_tau(an.sbdf2_growth_rate(1.0, tau).unwrap_err()),
            "{tau}"
        );
        assert!(
            named_tau(an.sbdf2_leading_error(1.0, tau).unwrap_err()),
            "{tau}"
        );
    }
    for k2 in [f64::NAN, f64::INFINITY] {
        let e = an.sbdf2_growth_rate(k2, 1e-3).unwrap_err();
        assert!(
            matches!(e, ModelError::InvalidParameter { name: "k2", .. }),
            "{e:?}"
        );
        assert!(an.sbdf2_leading_error(k2, 1e-3).is_err());
    }
    // tau·J overflows.
    assert!(matches!(
        an.sbdf2_growth_rate(1.0, 1e308).unwrap_err(),
        ModelError::NonFinite { .. }
    ));
    assert!(an.sbdf2_growth_rate(1.0, 1e-3).unwrap().is_finite());
}

#[test]
fn diffusivities_whose_products_under_or_overflow_are_refused() {
    let j = [[0.8 * 29.0, 29.0], [-1.8 * 29.0, -29.0]];
    let u = [1.0, 0.9];
    // [5e-324, 1] gave the band (0, inf) and a NaN fastest mode.
    for (d, name) in [
        ([5e-324, 1.0], "d_u"),
        ([1.0, 1e-310], "d_v"),
        ([1e-170, 1e-170], "d_u"),
        ([1e200, 1.0], "d_u"),
        ([1.0, 1e120], "d_v"),
    ] {
        let e = TuringAnalysis::new(u, j, d).unwrap_err();
        assert!(
            matches!(e, ModelError::InvalidParameter { name: n, .. } if n == name),
            "{d:?}: {e:?}"
        );
    }
    // Extreme but representable: results finite, and the band scales as 1/d.
    for scale in [1e-100, 1e-20, 1e20, 1e60] {
        let an = TuringAnalysis::new(u, j, [scale, 10.0 * scale]).unwrap();
        let (q1, q2) = an.unstable_band().unwrap();
        assert_relative_eq!(q1 * scale, 29.0 / 5.0, max_relative = 1e-12);
        assert_relative_eq!(q2 * scale, 29.0 / 2.0, max_relative = 1e-12);
        let f = an.fastest_growing();
        assert!(f.k2.is_finite() && f.rate.is_finite(), "{scale}: {f:?}");
        assert_relative_eq!(f.k2 * scale, 0.31854 * 29.0, max_relative = 1e-4);
    }
    // A jacobian so large that the band overflows.
    let big = [[0.8e300, 1e300], [-1.8e300, -1e300]];
    let e = TuringAnalysis::new(u, big, [1e-10, 1e-9]).unwrap_err();
    assert!(matches!(e, ModelError::NonFinite { .. }), "{e:?}");
}
