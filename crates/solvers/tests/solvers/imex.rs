//! The IMEX stepper: temporal order on a linear system with a known solution (fixed and
//! time-dependent mass matrix), stiff stability, the fixed-matrix fast path, and restart.

use motile_solvers::{
    DirectSolver, ImexScheme, ImexState, ImexStepper, LinearSolver, Preconditioner, SolverConfig,
    SparseMatrix,
};

use crate::common::{Lcg, matvec, poisson2d, scaled_plus_identity, sparse};

fn full3(a: [[f64; 3]; 3]) -> SparseMatrix {
    let mut t = Vec::new();
    for (i, row) in a.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            t.push((i, j, v));
        }
    }
    sparse(3, &t)
}

const M0: [[f64; 3]; 3] = [[2.0, 0.5, 0.0], [0.5, 2.0, 0.5], [0.0, 0.5, 2.0]];
const M1: [[f64; 3]; 3] = [[0.5, 0.2, 0.0], [0.2, 0.5, 0.2], [0.0, 0.2, 0.5]];
const K0: [[f64; 3]; 3] = [[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 2.0]];
const B: [[f64; 3]; 3] = [[0.3, 0.1, 0.0], [0.0, 0.2, 0.1], [0.1, 0.0, 0.4]];

fn mv(a: &[[f64; 3]; 3], x: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|j| a[i][j] * x[j]).sum())
}
fn comb(a: &[[f64; 3]; 3], ca: f64, b: &[[f64; 3]; 3], cb: f64) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| ca * a[i][j] + cb * b[i][j]))
}

/// `d/dt(M(t)U) = −K(t)U − BU + g(t)` with `M = M0 + s·sin t·M1`, `K = (1 + s t/2) K0` and `g`
/// chosen so that `U = (cos t, 1 + sin 2t, e^{−t})`. `s = 0`: constant matrices.
struct Problem {
    s: f64,
}

impl Problem {
    fn m(&self, t: f64) -> [[f64; 3]; 3] {
        comb(&M0, 1.0, &M1, self.s * t.sin())
    }
    fn k(&self, t: f64) -> [[f64; 3]; 3] {
        comb(&K0, 1.0 + 0.5 * self.s * t, &K0, 0.0)
    }
    fn exact(t: f64) -> [f64; 3] {
        [t.cos(), 1.0 + (2.0 * t).sin(), (-t).exp()]
    }
    fn load(&self, u: &[f64], t: f64) -> Vec<f64> {
        let ue = Self::exact(t);
        let du = [-t.sin(), 2.0 * (2.0 * t).cos(), -(-t).exp()];
        let dm = comb(&M1, self.s * t.cos(), &M1, 0.0);
        let (a, b, c, d) = (
            mv(&dm, &ue),
            mv(&self.m(t), &du),
            mv(&self.k(t), &ue),
            mv(&B, &ue),
        );
        let bu = mv(&B, &[u[0], u[1], u[2]]);
        (0..3).map(|i| a[i] + b[i] + c[i] + d[i] - bu[i]).collect()
    }

    /// Max-norm error at T = 1 with `steps` steps.
    fn error(&self, scheme: ImexScheme, steps: usize) -> f64 {
        let tau = 1.0 / steps as f64;
        let mut u = Self::exact(0.0).to_vec();
        let mut st = ImexStepper::new(
            scheme,
            tau,
            &SolverConfig::lu(),
            &full3(self.m(0.0)),
            &full3(self.k(0.0)),
            &u,
        )
        .unwrap();
        for n in 0..steps {
            let t = n as f64 * tau;
            let f = self.load(&u, t);
            if self.s == 0.0 {
                st.step_fixed(&mut u, &f).unwrap();
            } else {
                let t1 = (n + 1) as f64 * tau;
                st.step(&full3(self.m(t1)), &full3(self.k(t1)), &mut u, &f)
                    .unwrap();
            }
        }
        approx::assert_relative_eq!(st.time(), 1.0, epsilon = 1e-14);
        let ue = Self::exact(1.0);
        (0..3).map(|i| (u[i] - ue[i]).abs()).fold(0.0, f64::max)
    }

    fn orders(&self, scheme: ImexScheme) -> Vec<f64> {
        let e: Vec<f64> = [10, 20, 40, 80, 160]
            .iter()
            .map(|&n| self.error(scheme, n))
            .collect();
        let p: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{scheme:?} s={}: errors {e:.3?} orders {p:.3?}", self.s);
        p
    }
}

fn check_orders(s: f64) {
    let p = Problem { s };
    let o1 = p.orders(ImexScheme::Sbdf1);
    let last = o1[o1.len() - 1];
    assert!((0.9..1.1).contains(&last), "sbdf1 order {o1:?}");
    for scheme in [ImexScheme::Sbdf2, ImexScheme::Cnab] {
        let o = p.orders(scheme);
        assert!(
            o[o.len() - 1] >= 1.9 && o[o.len() - 2] >= 1.9,
            "{scheme:?} order {o:?}"
        );
    }
}

#[test]
fn temporal_order_fixed_mass() {
    check_orders(0.0);
}

#[test]
fn temporal_order_time_dependent_mass() {
    check_orders(1.0);
}

/// 1D diffusion `U' = −KU`, `K = tridiag(−1, 2, −1)/h²`, h = 1/201: the explicit Euler limit is
/// `τ < 2/λ_max ≈ h²/2 ≈ 1.2e-5`; 2-SBDF with τ = 0.01 (about 800 times that) stays bounded,
/// damps the rough initial data and decays like the slowest mode.
#[test]
fn sbdf2_stable_on_stiff_diffusion() {
    let n = 200;
    let h = 1.0 / (n + 1) as f64;
    let mut t = Vec::new();
    for i in 0..n {
        t.push((i, i, 2.0 / (h * h)));
        if i > 0 {
            t.push((i, i - 1, -1.0 / (h * h)));
            t.push((i - 1, i, -1.0 / (h * h)));
        }
    }
    let k = sparse(n, &t);
    let m = sparse(
        n,
        &t.iter()
            .map(|&(i, j, _)| (i, j, if i == j { 1.0 } else { 0.0 }))
            .collect::<Vec<_>>(),
    );
    let lambda_max = 4.0 / (h * h);
    let tau = 0.01;
    assert!(tau / (2.0 / lambda_max) > 500.0);
    let mut u = Lcg(7).vec(n);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let n0 = norm(&u);
    let mut st = ImexStepper::new(
        ImexScheme::Sbdf2,
        tau,
        &SolverConfig::cholesky(),
        &m,
        &k,
        &u,
    )
    .unwrap();
    let f = vec![0.0; n];
    let mut max_ratio: f64 = 0.0;
    for _ in 0..100 {
        st.step_fixed(&mut u, &f).unwrap();
        max_ratio = max_ratio.max(norm(&u) / n0);
    }
    let lambda_min = 4.0 / (h * h) * (std::f64::consts::PI * h / 2.0).sin().powi(2);
    let slowest = (-lambda_min * 1.0).exp();
    eprintln!(
        "stiff sbdf2: max ‖U‖/‖U0‖ = {max_ratio:.3e}, final {:.3e}, exp(-λ_min) = {slowest:.3e}",
        norm(&u) / n0
    );
    assert!(max_ratio <= 1.0, "growth {max_ratio}");
    assert!(norm(&u) / n0 < 10.0 * slowest, "final {}", norm(&u) / n0);
    assert!(u.iter().all(|v| v.is_finite()));
}

/// With constant matrices, `step_fixed` factorises twice in a 2-SBDF run (start-up step and
/// then `3M + 2τK`), once for CNAB; `step` with unchanged values does not refactorise either.
#[test]
fn fixed_matrix_fast_path_factorises_once() {
    let k = poisson2d(8, |_, _| 1.0);
    // The identity mass matrix, stored on k's pattern.
    let mut mm = k.clone();
    let sym = k.symbolic();
    for j in 0..64 {
        for p in sym.col_range(j) {
            mm.val_mut()[p] = if sym.row_idx()[p] as usize == j {
                1.0
            } else {
                0.0
            };
        }
    }
    for (scheme, expected) in [
        (ImexScheme::Sbdf2, 2),
        (ImexScheme::Cnab, 1),
        (ImexScheme::Sbdf1, 1),
    ] {
        let tau = 0.01;
        // Built for the first system: M + τK (1-SBDF start) or M + τ/2 K (CNAB).
        let beta = if scheme == ImexScheme::Cnab { 0.5 } else { 1.0 };
        let mut sys = mm.clone();
        for (s, kv) in sys.val_mut().iter_mut().zip(k.val()) {
            *s += beta * tau * kv;
        }
        let solver = DirectSolver::cholesky(&sys).unwrap();
        let mut u = vec![1.0; 64];
        let mut st = ImexStepper::with_solver(scheme, tau, solver, &mm, &k, &u).unwrap();
        let f = vec![0.5; 64];
        for _ in 0..20 {
            st.step_fixed(&mut u, &f).unwrap();
        }
        for _ in 0..5 {
            st.step(&mm, &k, &mut u, &f).unwrap();
        }
        assert_eq!(st.solver().factorizations(), expected, "{scheme:?}");
        assert_eq!(st.steps(), 25);
    }
}

/// Allen–Cahn-like `d/dt(MU) = −KU + U − U³` on a 12×12 grid. 30 uninterrupted steps equal 15
/// steps, a JSON round trip of the state (and of U), a freshly built stepper and 15 more steps,
/// bit for bit — for 2-SBDF with CG+IC(0), CNAB with Cholesky, and 2-SBDF on "moving" matrices.
#[test]
fn save_restore_is_bit_for_bit() {
    let k = poisson2d(12, |x, y| 1.0 + x * y);
    let n = k.nrows();
    let mass = |t: f64| scaled_plus_identity(&k, 0.01 * (1.0 + 0.5 * t), 1.0 + 0.1 * t);
    let load = |u: &[f64]| -> Vec<f64> { u.iter().map(|v| v - v * v * v).collect() };
    let u0 = Lcg(3).vec(n);
    let cases = [
        (
            ImexScheme::Sbdf2,
            SolverConfig::cg(Preconditioner::Ic0),
            false,
        ),
        (ImexScheme::Cnab, SolverConfig::cholesky(), false),
        (
            ImexScheme::Sbdf2,
            SolverConfig::gmres(20, Preconditioner::Ilu0),
            true,
        ),
    ];
    for (scheme, cfg, moving) in cases {
        let tau = 0.05;
        let run = |st: &mut ImexStepper, u: &mut Vec<f64>, from: usize, to: usize| {
            for s in from..to {
                let f = load(u);
                if moving {
                    let t1 = (s + 1) as f64 * tau;
                    let mut kt = k.clone();
                    for v in kt.val_mut() {
                        *v *= 1.0 + t1;
                    }
                    st.step(&mass(t1), &kt, u, &f).unwrap();
                } else {
                    st.step_fixed(u, &f).unwrap();
                }
            }
        };
        let mut u_full = u0.clone();
        let mut a = ImexStepper::new(scheme, tau, &cfg, &mass(0.0), &k, &u_full).unwrap();
        run(&mut a, &mut u_full, 0, 30);

        let mut u_half = u0.clone();
        let mut b = ImexStepper::new(scheme, tau, &cfg, &mass(0.0), &k, &u_half).unwrap();
        run(&mut b, &mut u_half, 0, 15);
        let saved = serde_json::to_string(&(b.state(), &u_half)).unwrap();
        drop(b);
        let (state, mut u_rest): (ImexState, Vec<f64>) = serde_json::from_str(&saved).unwrap();
        let mut c = ImexStepper::new(scheme, tau, &cfg, &mass(0.0), &k, &u0).unwrap();
        c.restore(&state).unwrap();
        assert_eq!(c.steps(), 15);
        run(&mut c, &mut u_rest, 15, 30);

        let moved = u_full
            .iter()
            .zip(&u0)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(
            moved > 1e-3,
            "{scheme:?}: the run must do something ({moved})"
        );
        for (i, (p, q)) in u_full.iter().zip(&u_rest).enumerate() {
            assert_eq!(
                p.to_bits(),
                q.to_bits(),
                "{scheme:?} {cfg:?}: entry {i}: {p} vs {q}"
            );
        }
        assert_eq!(a.state(), c.state());
    }
}

/// The stepper solves what it claims: one 2-SBDF step equals the formula with a dense solve.
#[test]
fn sbdf2_step_matches_formula() {
    let (m, k) = (full3(M0), full3(K0));
    let tau = 0.1;
    let u0 = vec![1.0, 2.0, 3.0];
    let (f0, f1) = (vec![0.1, 0.2, 0.3], vec![0.3, -0.1, 0.2]);
    let mut st =
        ImexStepper::new(ImexScheme::Sbdf2, tau, &SolverConfig::lu(), &m, &k, &u0).unwrap();
    let mut u = u0.clone();
    st.step_fixed(&mut u, &f0).unwrap();
    let u1 = u.clone();
    // (M + τK) U¹ = M U⁰ + τ F⁰
    let lhs1 = full3(comb(&M0, 1.0, &K0, tau));
    let r1: Vec<f64> = matvec(&m, &u0)
        .iter()
        .zip(&f0)
        .map(|(a, b)| a + tau * b)
        .collect();
    let e1 = crate::common::dense_solve(&lhs1, &r1);
    assert!(crate::common::rel_err_inf(&u1, &e1) < 1e-14);
    st.step_fixed(&mut u, &f1).unwrap();
    let lhs2 = full3(comb(&M0, 3.0, &K0, 2.0 * tau));
    let (mu1, mu0) = (matvec(&m, &u1), matvec(&m, &u0));
    let r2: Vec<f64> = (0..3)
        .map(|i| 4.0 * mu1[i] - mu0[i] + 2.0 * tau * (2.0 * f1[i] - f0[i]))
        .collect();
    let e2 = crate::common::dense_solve(&lhs2, &r2);
    assert!(crate::common::rel_err_inf(&u, &e2) < 1e-14);
    let _ = st.solver().dim();
}

/// `map_history` changes the kept history in place: doubling the state and its history gives a
/// continued run of exactly twice the values (the scheme is linear, and doubling is exact), for
/// every scheme; the same as going through `state` / `restore`.
#[test]
fn map_history_scales_the_run() {
    let (m, k) = (full3(M0), full3(K0));
    let f = [
        vec![0.1, 0.2, 0.3],
        vec![0.3, -0.1, 0.2],
        vec![0.0, 0.5, -0.2],
    ];
    for scheme in [ImexScheme::Sbdf1, ImexScheme::Sbdf2, ImexScheme::Cnab] {
        let u0 = vec![1.0, 2.0, 3.0];
        let mut a = ImexStepper::new(scheme, 0.1, &SolverConfig::lu(), &m, &k, &u0).unwrap();
        let (mut ua, mut ub) = (u0.clone(), u0.clone());
        a.step_fixed(&mut ua, &f[0]).unwrap();
        a.step_fixed(&mut ua, &f[1]).unwrap();
        let mut b = ImexStepper::new(scheme, 0.1, &SolverConfig::lu(), &m, &k, &u0).unwrap();
        b.step_fixed(&mut ub, &f[0]).unwrap();
        b.step_fixed(&mut ub, &f[1]).unwrap();
        // b: doubled in place; a: doubled through state/restore.
        b.map_history(|v| v.iter_mut().for_each(|w| *w *= 2.0));
        let mut s = a.state();
        for v in [&mut s.mu, &mut s.mu_old, &mut s.ku, &mut s.f_old] {
            v.iter_mut().for_each(|w| *w *= 2.0);
        }
        a.restore(&s).unwrap();
        let f2: Vec<f64> = f[2].iter().map(|x| 2.0 * x).collect();
        let (mut va, mut vb): (Vec<f64>, Vec<f64>) = (
            ua.iter().map(|x| 2.0 * x).collect(),
            ub.iter().map(|x| 2.0 * x).collect(),
        );
        let mut plain = ImexStepper::new(scheme, 0.1, &SolverConfig::lu(), &m, &k, &u0).unwrap();
        let mut up = u0.clone();
        plain.step_fixed(&mut up, &f[0]).unwrap();
        plain.step_fixed(&mut up, &f[1]).unwrap();
        // The old load in the history is F¹, so the doubled run continues with 2F².
        a.step_fixed(&mut va, &f2).unwrap();
        b.step_fixed(&mut vb, &f2).unwrap();
        plain.step_fixed(&mut up, &f[2]).unwrap();
        assert_eq!(va, vb, "{scheme:?}");
        for (x, y) in vb.iter().zip(&up) {
            assert!(
                (x - 2.0 * y).abs() <= 1e-14 * y.abs().max(1.0),
                "{scheme:?}: {x} vs {y}"
            );
        }
    }
}

/// A saved state with a non-finite start time or an impossible step count is refused (the
/// count used to wrap to 0 at the next step, restarting 2-SBDF with a 1-SBDF step).
#[test]
fn restore_refuses_impossible_states() {
    let k = poisson2d(4, |_, _| 1.0);
    let m = scaled_plus_identity(&k, 0.01, 1.0);
    let u = vec![1.0; k.nrows()];
    let mut s = ImexStepper::new(
        ImexScheme::Sbdf2,
        0.1,
        &SolverConfig::cholesky(),
        &m,
        &k,
        &u,
    )
    .unwrap();
    let good = s.state();
    for bad in [
        ImexState {
            t0: f64::NAN,
            ..good.clone()
        },
        ImexState {
            steps: usize::MAX,
            ..good.clone()
        },
    ] {
        assert!(s.restore(&bad).is_err());
    }
    s.restore(&good).unwrap();
}

/// A non-finite initial time is refused when it is set, as `restore` refuses it (it used to be
/// accepted, and `time()` was NaN from then on); a finite one is kept.
#[test]
fn a_non_finite_initial_time_is_refused() {
    let k = poisson2d(4, |_, _| 1.0);
    let m = scaled_plus_identity(&k, 0.01, 1.0);
    let u = vec![1.0; k.nrows()];
    let stepper = || {
        ImexStepper::new(
            ImexScheme::Sbdf2,
            0.1,
            &SolverConfig::cholesky(),
            &m,
            &k,
            &u,
        )
        .unwrap()
    };
    for t0 in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(
            matches!(
                stepper().with_initial_time(t0),
                Err(motile_solvers::SolverError::InvalidConfig { .. })
            ),
            "{t0}"
        );
    }
    let s = stepper().with_initial_time(-2.5).unwrap();
    assert_eq!(s.time(), -2.5);
    assert_eq!(s.state().t0, -2.5);
}

/// The accessors report the run: `scheme` and `tau` as given (bit for bit), and
/// `mass_products` the products `(MⁿUⁿ, M^{n−1}U^{n−1})` of the last two states (the second
/// zero before the first step), for every scheme; so with the fixed mass matrix the discrete
/// rate `(Uⁿ − U^{n−1})ᵀ M (Uⁿ − U^{n−1})` is the dot product of `Uⁿ − U^{n−1}` with their
/// difference, as documented.
#[test]
fn accessors_report_the_step_and_the_mass_products() {
    let (m, k) = (full3(M0), full3(K0));
    let tau = 0.037;
    let u0 = vec![1.0, -2.0, 0.5];
    let close = |a: &[f64], b: &[f64]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= 1e-14 * (1.0 + y.abs()))
    };
    for scheme in [ImexScheme::Sbdf1, ImexScheme::Sbdf2, ImexScheme::Cnab] {
        let mut st = ImexStepper::new(scheme, tau, &SolverConfig::lu(), &m, &k, &u0).unwrap();
        assert_eq!(st.scheme(), scheme);
        assert_eq!(st.tau().to_bits(), tau.to_bits());
        let (now, old) = st.mass_products();
        assert!(close(now, &matvec(&m, &u0)), "{scheme:?}: {now:?}");
        assert_eq!(old, [0.0; 3]);
        let mut u = u0.clone();
        for n in 1..=4 {
            let before = u.clone();
            let f: Vec<f64> = u.iter().map(|v| 0.3 * v - 0.1 * v * v).collect();
            st.step_fixed(&mut u, &f).unwrap();
            let (now, old) = st.mass_products();
            assert!(close(now, &matvec(&m, &u)), "{scheme:?} step {n}");
            assert!(close(old, &matvec(&m, &before)), "{scheme:?} step {n}");
            let du: Vec<f64> = u.iter().zip(&before).map(|(a, b)| a - b).collect();
            let rate: f64 = du.iter().zip(matvec(&m, &du)).map(|(a, b)| a * b).sum();
            let via: f64 = du
                .iter()
                .zip(now.iter().zip(old))
                .map(|(d, (p, q))| d * (p - q))
                .sum();
            assert!(
                (rate - via).abs() <= 1e-13 * rate,
                "{scheme:?} step {n}: {rate} vs {via}"
            );
            assert!(rate > 0.0);
        }
    }
}
