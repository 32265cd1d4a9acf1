//! The dispersion relation, Turing conditions, band, fastest mode and the 2-SBDF amplification.

use approx::assert_relative_eq;
use motile_models::turing::TuringAnalysis;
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
    // Unstable real, stable real, stable complex (k² = 0) modes.
    for q in [9.8696, 3.39, 40.0, 0.0] {
        let lam = an.dispersion(q)[0].re;
        let mut prev: Option<(f64, f64)> = None;
        for i in 0..5 {
            let tau = 2e-3 / f64::from(1 << i);
            let err = an.sbdf2_growth_rate(q, tau).unwrap() - lam;
            let lead = an.sbdf2_leading_error(q, tau).unwrap().unwrap().re;
            // The leading term predicts the error up to a relative O(|λ|τ): the mismatch halves
            // with τ (or is already below 0.1 %) and is below 3 % at τ = 1.25e-4 (at k² = 0, λ = −2.9 ± 28.85i, the real part
            // of λ³ is suppressed by cos(3 arg λ) = 0.29, so the next term shows more there).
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
