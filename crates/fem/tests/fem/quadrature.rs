//! Gauss–Legendre rules: exactness to degree 2n − 1, tensor and edge rules.

use approx::assert_relative_eq;
use motile_fem::{EdgeRule, QuadratureRule, gauss_legendre};
use proptest::prelude::*;

proptest! {
    /// `∫₀¹ x^d = 1/(d+1)` exactly for every d ≤ 2n − 1, and the rule is symmetric.
    #[test]
    fn gauss_exact_to_degree_2n_minus_1(n in 1usize..40, frac in 0.0f64..1.0) {
        let rule = EdgeRule::gauss(n).unwrap();
        let d = ((2 * n - 1) as f64 * frac).round() as i32;
        let s: f64 = rule.points().iter().zip(rule.weights()).map(|(t, w)| w * t.powi(d)).sum();
        prop_assert!((s - 1.0 / f64::from(d + 1)).abs() < 1e-14, "n {} d {}: {}", n, d, s);
        for (t, u) in rule.points().iter().zip(rule.points().iter().rev()) {
            prop_assert!((t + u - 1.0).abs() < 1e-15);
        }
    }

    /// The tensor rule integrates `x^a y^b` exactly for a, b ≤ 2n − 1.
    #[test]
    fn tensor_rule_exact(n in 1usize..8, fa in 0.0f64..1.0, fb in 0.0f64..1.0) {
        let rule = QuadratureRule::gauss(n).unwrap();
        let (a, b) = (((2 * n - 1) as f64 * fa) as i32, ((2 * n - 1) as f64 * fb) as i32);
        let s: f64 = rule.points().iter().zip(rule.weights())
            .map(|(p, w)| w * p.x.powi(a) * p.y.powi(b)).sum();
        prop_assert!((s - 1.0 / f64::from((a + 1) * (b + 1))).abs() < 1e-14);
    }
}

#[test]
fn degree_2n_error_is_the_gauss_remainder() {
    // The n-point rule misses x^{2n} by exactly ∫₀¹ ω_n² = (n!)⁴ / ((2n+1) ((2n)!)²): the
    // exactness degree 2n − 1 is sharp.
    let mut fact = vec![1.0f64];
    for k in 1..=24 {
        fact.push(fact[k - 1] * k as f64);
    }
    for n in 1..=12 {
        let rule = EdgeRule::gauss(n).unwrap();
        let d = 2 * n as i32;
        let s: f64 = rule
            .points()
            .iter()
            .zip(rule.weights())
            .map(|(t, w)| w * t.powi(d))
            .sum();
        let remainder = fact[n].powi(4) / ((2 * n + 1) as f64 * fact[2 * n].powi(2));
        let miss = 1.0 / f64::from(d + 1) - s;
        assert!(
            (miss - remainder).abs() < 1e-14 + 1e-6 * remainder,
            "n = {n}: {miss} vs {remainder}"
        );
    }
}

#[test]
fn nodes_are_roots_to_round_off() {
    // 20-point rule: the largest node is 0.9931285991850949 (Abramowitz & Stegun, Table 25.4).
    let (x, w) = gauss_legendre(20).unwrap();
    assert_relative_eq!(x[19], 0.993_128_599_185_094_9, epsilon = 4e-16);
    // The outer weight is 5·10⁻¹⁵ off, relatively: the rounding of its node, amplified by
    // 2|x|/(1 − x²) ≈ 144 (module docs). (With the default absolute epsilon this check used to
    // pass at any relative error up to 1.3·10⁻¹⁴.)
    assert_relative_eq!(
        w[19],
        0.017_614_007_139_152_12,
        epsilon = 0.0,
        max_relative = 6e-15
    );
    assert_relative_eq!(w.iter().sum::<f64>(), 2.0, epsilon = 1e-14);
    // High order: the weights still sum to 2 and ∫ x² is exact.
    let (x, w) = gauss_legendre(150).unwrap();
    let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x * x).sum();
    assert_relative_eq!(s, 2.0 / 3.0, epsilon = 1e-13);
}

#[test]
fn order_zero_is_refused() {
    assert!(matches!(
        QuadratureRule::gauss(0),
        Err(motile_fem::FemError::InvalidOrder { order: 0 })
    ));
    assert!(EdgeRule::gauss(0).is_err());
    assert_eq!(QuadratureRule::gauss(3).unwrap().len(), 9);
    // Every constructed rule has points (order 0 and empty point lists are refused).
    for n in [1, 3] {
        assert!(!EdgeRule::gauss(n).unwrap().is_empty());
        assert!(!QuadratureRule::gauss(n).unwrap().is_empty());
    }
    let centre = vec![motile_mesh::Point2::new(0.5, 0.5)];
    assert!(
        !QuadratureRule::from_points(centre, vec![1.0])
            .unwrap()
            .is_empty()
    );
}

/// The rules are exactly symmetric, as the module promises (the non-negative half is computed
/// and mirrored): `x_i = −x_{n−1−i}` and `w_i = w_{n−1−i}` bit for bit, and the middle node of
/// an odd rule is exactly 0, the root of the odd polynomial `P_n` — not the subnormal that
/// Newton's method leaves from the asymptotic guess `cos(π/2) ≈ 6·10⁻¹⁷` for some odd n (87,
/// 89, 93, …), which would also break the mirror symmetry of that node.
#[test]
fn rules_are_exactly_symmetric() {
    for n in 1..=121 {
        let (x, w) = gauss_legendre(n).unwrap();
        for (i, (xi, wi)) in x.iter().zip(&w).enumerate() {
            assert_eq!(*xi, -x[n - 1 - i], "n = {n}, node {i}");
            assert_eq!(wi.to_bits(), w[n - 1 - i].to_bits(), "n = {n}, weight {i}");
        }
        if n % 2 == 1 {
            assert_eq!(x[n / 2], 0.0, "n = {n}");
        }
    }
}

/// An explicit rule is validated: a NaN weight used to give a mass matrix of NaN entries
/// without an error, and points outside the reference square were accepted.
#[test]
fn explicit_rules_are_validated() {
    use motile_fem::FemError;
    use motile_mesh::Point2;
    let centre = || vec![Point2::new(0.5, 0.5)];
    assert!(QuadratureRule::from_points(centre(), vec![1.0]).is_ok());
    // A negative weight is allowed (some rules have them).
    assert!(
        QuadratureRule::from_points(
            vec![Point2::new(0.5, 0.5), Point2::new(0.0, 1.0)],
            vec![2.0, -1.0]
        )
        .is_ok()
    );
    for (points, weights, index, needle) in [
        (centre(), vec![f64::NAN], 0, "weight NaN is not finite"),
        (
            vec![Point2::new(0.5, 0.5), Point2::new(1.5, 0.5)],
            vec![0.5, 0.5],
            1,
            "(1.5, 0.5) is not in the reference square",
        ),
        (vec![Point2::new(f64::NAN, 0.5)], vec![1.0], 0, "(NaN, 0.5)"),
    ] {
        match QuadratureRule::from_points(points, weights) {
            Err(FemError::InvalidRule { index: i, reason }) => {
                assert_eq!(i, index);
                assert!(reason.contains(needle), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }
}
