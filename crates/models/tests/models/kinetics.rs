//! Schnakenberg kinetics, steady states by closed form and by Newton.

use approx::assert_relative_eq;
use motile_models::turing::{newton_steady_state, steady_state};
use motile_models::{ModelError, Reaction, Schnakenberg};

/// Schnakenberg without its closed-form steady state, so that Newton has to find it.
struct NoClosedForm(Schnakenberg);

impl Reaction<2> for NoClosedForm {
    const SPECIES: [&'static str; 2] = ["u", "v"];
    fn react(&self, u: [f64; 2]) -> [f64; 2] {
        self.0.react(u)
    }
}

#[test]
fn schnakenberg_steady_state_is_thesis_3_2_9() {
    for gamma in [29.0, 100.0] {
        let k = Schnakenberg::with_gamma(gamma);
        let [u, v] = k.homogeneous_steady_state().unwrap();
        assert_relative_eq!(u, 1.0, epsilon = 1e-15);
        assert_relative_eq!(v, 0.9, epsilon = 1e-15);
        let f = k.react([u, v]);
        assert!(f[0].abs() < 1e-13 && f[1].abs() < 1e-13);
        // (a + b, b/(a + b)²) is a zero of F for any a, b, not only the thesis' a + b = 1.
        for (a, b) in [(0.2, 1.3), (0.05, 0.4), (1.0, 2.0)] {
            let k = Schnakenberg { a, b, ..k };
            let [u, v] = k.homogeneous_steady_state().unwrap();
            assert_relative_eq!(u, a + b, max_relative = 1e-15);
            let f = k.react([u, v]);
            assert!(f[0].abs() < 1e-12 && f[1].abs() < 1e-12, "{a} {b}: {f:?}");
        }
        // γ J with J = (f_u f_v; g_u g_v) = (−1 + 2uv, u²; −2uv, −u²) = (0.8, 1; −1.8, −1).
        let j = k.jacobian([u, v]);
        let expect = [[0.8, 1.0], [-1.8, -1.0]];
        for r in 0..2 {
            for c in 0..2 {
                assert_relative_eq!(j[r][c], gamma * expect[r][c], epsilon = 1e-13);
            }
        }
    }
}

#[test]
fn newton_finds_the_closed_form_state() {
    let k = Schnakenberg::with_gamma(29.0);
    for guess in [[0.5, 0.5], [2.0, 0.2], [1.1, 1.5]] {
        let [u, v] = newton_steady_state(&NoClosedForm(k), guess).unwrap();
        assert_relative_eq!(u, 1.0, epsilon = 1e-12);
        assert_relative_eq!(v, 0.9, epsilon = 1e-12);
    }
    // The closed form takes precedence when present.
    assert_eq!(steady_state(&k, [7.0, 7.0]).unwrap(), [1.0, 0.9]);
}

/// `F(u, v) = (u² + 1, v)` has no real zero.
struct NoRoot;

impl Reaction<2> for NoRoot {
    const SPECIES: [&'static str; 2] = ["u", "v"];
    fn react(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        [u * u + 1.0, v]
    }
}

#[test]
fn newton_without_a_root_is_a_clear_error() {
    let err = steady_state(&NoRoot, [0.3, 0.0]).unwrap_err();
    assert!(
        matches!(
            err,
            ModelError::SteadyStateNotFound { .. } | ModelError::SingularJacobian { .. }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("steady state") || err.to_string().contains("jacobian"));
}

/// `F(u, v) = (ln u, v − 1)`: the root is `(1, 1)`; for `u < 0` the first component is NaN.
struct Log;

impl Reaction<2> for Log {
    const SPECIES: [&'static str; 2] = ["u", "v"];
    fn react(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        [u.ln(), v - 1.0]
    }
}

#[test]
fn newton_does_not_take_a_nan_residual_for_convergence() {
    // At (−1, 1) F = (NaN, 0): the max-norm of F must be NaN, not 0 (f64::max drops NaN), so
    // that Newton does not return (−1, 1) as a steady state.
    for guess in [[-1.0, 1.0], [f64::NAN, 1.0], [f64::NAN, f64::NAN]] {
        let res = newton_steady_state(&Log, guess);
        assert!(
            matches!(res, Err(ModelError::SteadyStateNotFound { iterations: 0, residual }) if residual.is_nan()),
            "guess {guess:?}: {res:?}"
        );
        let res = steady_state(&Log, guess);
        assert!(res.is_err(), "guess {guess:?}: {res:?}");
    }
    // From a good guess it converges, and a trial point where F is NaN is never accepted.
    let [u, v] = newton_steady_state(&Log, [3.0, 5.0]).unwrap();
    assert_relative_eq!(u, 1.0, epsilon = 1e-12);
    assert_relative_eq!(v, 1.0, epsilon = 1e-12);
}

#[test]
fn bad_parameters_are_rejected() {
    let e = Schnakenberg {
        d: -10.0,
        ..Default::default()
    }
    .validate()
    .unwrap_err();
    assert!(e.to_string().contains("d = -10"), "{e}");
    assert!(
        Schnakenberg {
            gamma: f64::INFINITY,
            ..Default::default()
        }
        .validate()
        .is_err()
    );
}

/// `F(u, v) = (1, 1)` with the Jacobian claimed to be the identity: every Newton step leaves
/// `‖F‖` where it was.
struct Flat;

impl Reaction<2> for Flat {
    const SPECIES: [&'static str; 2] = ["u", "v"];
    fn react(&self, _: [f64; 2]) -> [f64; 2] {
        [1.0, 1.0]
    }
    fn jacobian(&self, _: [f64; 2]) -> [[f64; 2]; 2] {
        [[1.0, 0.0], [0.0, 1.0]]
    }
}

#[test]
fn newton_accepts_only_a_step_that_decreases_the_residual() {
    // No halving of the first step decreases ‖F‖ = 1, so Newton stops in its first iteration
    // (a step that merely keeps ‖F‖ would run all 100 iterations without progress).
    let res = newton_steady_state(&Flat, [0.0, 0.0]);
    assert!(
        matches!(res, Err(ModelError::SteadyStateNotFound { iterations: 1, residual }) if residual == 1.0),
        "{res:?}"
    );
}

/// `F(u, v) = (2·10⁸ − u², 3·10⁸ − u v) + 10⁻⁸`: the root is about `(√2, 3/√2)·10⁴`, where
/// `F` is a difference of numbers near 10⁸ (exact, a multiple of their spacing 2.98e-8) plus
/// 10⁻⁸, so no double makes `|F|` smaller than 10⁻⁸.
struct Stiff;

impl Reaction<2> for Stiff {
    const SPECIES: [&'static str; 2] = ["u", "v"];
    fn react(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        [(2e8 - u * u) + 1e-8, (3e8 - u * v) + 1e-8]
    }
    fn jacobian(&self, [u, v]: [f64; 2]) -> [[f64; 2]; 2] {
        [[-2.0 * u, 0.0], [-v, -u]]
    }
}

#[test]
fn newton_tolerance_scales_with_the_jacobian_and_the_state() {
    // The stopping test is ‖F‖ ≤ 1e-13 (1 + ‖J‖ ‖u‖) ≈ 1e-13 · 7e8: the residual left at the
    // root (≥ 1e-8) passes it, and Newton converges. An absolute 1e-13, or one scaled by
    // ‖J‖ + ‖u‖ (5.6e-9) or ‖J‖/‖u‖, is below what F can reach.
    let [u, v] = newton_steady_state(&Stiff, [1e4, 1e4]).unwrap();
    assert_relative_eq!(u, 2.0_f64.sqrt() * 1e4, max_relative = 1e-14);
    assert_relative_eq!(v, 1.5 * 2.0_f64.sqrt() * 1e4, max_relative = 1e-14);
}
