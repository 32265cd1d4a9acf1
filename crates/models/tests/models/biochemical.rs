//! The biochemical F-actin / myosin II model (SPEC 5.3): conservation of myosin, the discrete
//! balance of F-actin, convergence of uniform data to the homogeneous state predicted by the scalar balance,
//! myosin's actin-dependent diffusivity against the disk's first Neumann mode, second order in τ,
//! restart, and the errors for bad parameters and initial data.

use motile_mesh::{Point2, QuadMesh};
use motile_models::biochemical::{
    BiochemicalConfig, BiochemicalInitial, BiochemicalModel, BiochemicalParams, MyosinCoefficient,
    attracting_state, homogeneous_steady_states,
};
use motile_models::config::{MeshConfig, interpret_over};
use motile_models::{Model, ModelError};

fn disk(refine: u32) -> QuadMesh {
    motile_mesh::disk(Point2::origin(), 1.0, refine).unwrap()
}

fn config(refine: u32, tau: f64) -> BiochemicalConfig {
    let mut cfg = BiochemicalConfig {
        mesh: MeshConfig::Disk {
            refine,
            radius: 1.0,
            center: [0.0, 0.0],
        },
        ..BiochemicalConfig::default()
    };
    cfg.time.tau = tau;
    cfg
}

fn uniform(rho_m: f64, rho_a: f64) -> BiochemicalInitial {
    noisy(1, rho_m, rho_a, 0.0)
}

fn noisy(seed: u64, rho_m: f64, rho_a: f64, amplitude: f64) -> BiochemicalInitial {
    BiochemicalInitial::Random {
        seed,
        rho_m,
        rho_a,
        amplitude,
    }
}

/// `√((x − y)ᵀ M (x − y))`.
fn l2_diff(model: &BiochemicalModel, x: &[f64], y: &[f64]) -> f64 {
    let m = model.mass();
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    let (sym, v) = (m.symbolic(), m.val());
    let ri = sym.row_idx();
    let mut s = 0.0f64;
    for j in 0..d.len() {
        for k in sym.col_range(j) {
            s += d[j] * v[k] * d[ri[k] as usize];
        }
    }
    s.max(0.0).sqrt()
}

#[test]
fn myosin_is_conserved_over_1000_steps() {
    for coefficient in [MyosinCoefficient::Updated, MyosinCoefficient::Lagged] {
        let mut cfg = config(3, 2e-3);
        cfg.numerics.myosin_coefficient = coefficient;
        let mut model = BiochemicalModel::new(&cfg).unwrap();
        let m0 = model.integral(model.rho_m());
        let rho_tot = cfg.params.rho_tot;
        let mut worst_m = 0.0f64;
        for _ in 0..1000 {
            model.step().unwrap();
            let m = model.diagnostic("myosin_total").unwrap();
            worst_m = worst_m.max((m - m0).abs() / m0);
        }
        eprintln!("{coefficient:?}: max relative drift of myosin {worst_m:e}");
        // Per step, the CG residual (rel_tol = 1e-13) and round-off leave about 1e-15 of
        // relative drift, accumulated over the 1000 steps: a bound of 10 ulps per step. The
        // exact figure depends on the order of the floating-point sums (the mesh numbering).
        let round_off = 1000.0 * 10.0 * f64::EPSILON;
        assert!(worst_m <= round_off, "myosin drift {worst_m:e}");
        assert!(model.diagnostic("myosin_iterations").unwrap() >= 1.0);
        // `total_actin` is ∫ρ_a + |Ω|ρ_cyt with ρ_cyt defined from ρ_tot: equal to ρ_tot by
        // construction (a bookkeeping check, not a conservation law; see the balance test).
        let total = model.diagnostic("total_actin").unwrap();
        assert!((total - rho_tot).abs() <= 1e-13 * rho_tot);
    }
}

/// The F-actin integral `a = 1ᵀMρ_a` obeys the scheme's summed equation: with zero flux
/// `1ᵀA = 0`, so 2-SBDF gives `(3 + 2τe)a^{n+1} − 4aⁿ + a^{n−1} = 2τ(2fⁿ − f^{n−1})` with
/// `fⁿ = ∫ (k3ρ²/(1 + ρ²) + k4)ρ_cyt` of the actin at step n (implicit decay; with explicit decay
/// the `2τe` moves into f as `−e·aⁿ`), after a 1-SBDF first step `(1 + τe)a¹ − a⁰ = τf⁰`. The
/// loads are recomputed here with the library's quadrature from the model's fields, so a wrong
/// reaction term, a lost decay or a leaking boundary would break the balance.
#[test]
fn actin_obeys_its_discrete_balance() {
    use motile_fem::{FieldLoad, QuadratureRule};
    use motile_models::biochemical::DecayTreatment;
    for decay in [DecayTreatment::Implicit, DecayTreatment::Explicit] {
        let mut cfg = config(2, 2e-3);
        cfg.numerics.decay = decay;
        let mut model = BiochemicalModel::new(&cfg).unwrap();
        let (p, tau) = (*model.params(), cfg.time.tau);
        let (e_imp, e_exp) = match decay {
            DecayTreatment::Implicit => (p.e, 0.0),
            DecayTreatment::Explicit => (0.0, p.e),
        };
        let mut load = FieldLoad::new(model.mesh(), &QuadratureRule::gauss(2).unwrap()).unwrap();
        let mut f_nodes = vec![0.0; model.rho_a().len()];
        let mut f_of = |model: &BiochemicalModel| -> f64 {
            let cyt = model.rho_cyt();
            let rho_a = model.rho_a().to_vec();
            load.assemble_into(model.mesh(), [&rho_a], [&mut f_nodes], |[r]| {
                [p.polymerisation(r) * cyt - e_exp * r]
            })
            .unwrap();
            f_nodes.iter().sum()
        };
        let (mut a, mut f) = (vec![model.integral(model.rho_a())], vec![f_of(&model)]);
        let (mut worst, mut smallest_step) = (0.0f64, f64::INFINITY);
        for n in 0..20 {
            model.step().unwrap();
            a.push(model.integral(model.rho_a()));
            let (lhs, rhs) = if n == 0 {
                ((1.0 + tau * e_imp) * a[1] - a[0], tau * f[0])
            } else {
                (
                    (3.0 + 2.0 * tau * e_imp) * a[n + 1] - 4.0 * a[n] + a[n - 1],
                    2.0 * tau * (2.0 * f[n] - f[n - 1]),
                )
            };
            worst = worst.max((lhs - rhs).abs() / a[n + 1]);
            smallest_step = smallest_step.min((a[n + 1] - a[n]).abs() / a[n + 1]);
            f.push(f_of(&model));
        }
        // Over these 20 steps (to t = 0.04; with e = 500 the actin settles soon after) the
        // integral changes by 4 % to 130 % of itself per step, so a missing or wrong term would
        // leave a residual of that size; what remains is the round-off of the Cholesky solve
        // and of the sums.
        eprintln!(
            "{decay:?}: actin balance residual {worst:e} of a; smallest step change {smallest_step:e}"
        );
        assert!(smallest_step > 1e-2, "{smallest_step:e}");
        assert!(worst <= 1e-13, "{decay:?}: balance residual {worst:e}");
    }
}

/// Uniform data at a root of the balance stay there: without nucleation (k4 = 0) ρ_a = 0 is a
/// root, and a stable one (g'(0) = −e), with the whole pool free.
#[test]
fn a_root_as_initial_state_is_its_own_limit() {
    let params = BiochemicalParams {
        k4: 0.0,
        ..BiochemicalParams::default()
    };
    let area = 2.0;
    let s = attracting_state(&params, area, 0.0).unwrap();
    assert_eq!(
        (s.rho_a, s.rho_cyt, s.stable),
        (0.0, params.rho_tot / area, true)
    );
    let states = homogeneous_steady_states(&params, area).unwrap();
    assert_eq!((states[0].rho_a, states[0].stable), (0.0, true));
    // Linear kinetics (k3 = 0, k4 = e): g(ρ) = e(c − 2ρ), whose root c/2 = 2 (c = 8/2) is
    // exact, with half the pool free.
    let linear = BiochemicalParams {
        k3: 0.0,
        k4: BiochemicalParams::default().e,
        ..BiochemicalParams::default()
    };
    let s = attracting_state(&linear, area, 2.0).unwrap();
    assert_eq!((s.rho_a, s.rho_cyt, s.stable), (2.0, 2.0, true));
    // A root where g increases is unstable: the roots alternate, stable, unstable, stable.
    let bistable = BiochemicalParams {
        rho_tot: 16.0,
        ..BiochemicalParams::default()
    };
    let stable: Vec<bool> = homogeneous_steady_states(&bistable, std::f64::consts::PI)
        .unwrap()
        .iter()
        .map(|s| s.stable)
        .collect();
    assert_eq!(stable, [true, false, true]);
}

/// Random initial data are the given densities plus the seeded noise stream: myosin takes the
/// first sample of every node, then actin the next (the half-disk's actin is a step, no noise).
#[test]
fn random_initial_data_are_the_densities_plus_the_seeded_stream() {
    use motile_models::random::UniformNoise;
    let mut cfg = config(1, 1e-3);
    cfg.initial = noisy(11, 1.0, 0.5, 0.2);
    let model = BiochemicalModel::new(&cfg).unwrap();
    let n = model.mesh().num_vertices();
    assert_eq!(model.num_dofs(), 2 * n);
    let mut noise = UniformNoise::new(11, 0.2);
    let m: Vec<f64> = (0..n).map(|_| 1.0 + noise.sample()).collect();
    let a: Vec<f64> = (0..n).map(|_| 0.5 + noise.sample()).collect();
    assert_eq!((model.rho_m(), model.rho_a()), (&m[..], &a[..]));
    // The output fields are the two densities, per node.
    let fields: Vec<(&str, &[f64])> = model
        .fields()
        .iter()
        .map(|f| match f.data {
            motile_mesh::io::FieldData::PointScalar(v) => (f.name, v),
            _ => panic!("{} is not a nodal scalar", f.name),
        })
        .collect();
    assert_eq!(fields, [("rho_m", &m[..]), ("rho_a", &a[..])]);

    cfg.initial = BiochemicalInitial::HalfDisk {
        seed: 11,
        rho_m: 1.0,
        rho_a: 0.5,
        amplitude: 0.2,
        split_x: 0.25,
    };
    let model = BiochemicalModel::new(&cfg).unwrap();
    let a: Vec<f64> = model
        .mesh()
        .vertices()
        .iter()
        .map(|p| if p.x > 0.25 { 0.5 } else { 0.0 })
        .collect();
    assert_eq!((model.rho_m(), model.rho_a()), (&m[..], &a[..]));
}

/// The state diagnostics: the monomer pool is the model's `ρ_cyt`, and F-actin plus the pool
/// is ρ_tot; the steady states are those of the balance on the mesh's area; a solver that
/// fails names the step and the time it was reaching.
#[test]
fn diagnostics_steady_states_and_the_step_of_a_failure() {
    let mut cfg = config(2, 1e-3);
    cfg.initial = noisy(3, 1.0, 1.0, 0.1);
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    // ‖(x_new − x_old)/τ‖ in the mass-matrix norm.
    let rate = |model: &BiochemicalModel, new: &[f64], old: &[f64]| {
        let d: Vec<f64> = new.iter().zip(old).map(|(a, b)| a - b).collect();
        let md = model.mass().mul_vec(&d).unwrap();
        d.iter().zip(&md).map(|(a, b)| a * b).sum::<f64>().sqrt() / 1e-3
    };
    for _ in 0..3 {
        assert_eq!(model.diagnostic("rho_cyt"), Some(model.rho_cyt()));
        let total = model.diagnostic("total_actin").unwrap();
        assert!((total - cfg.params.rho_tot).abs() < 1e-12, "{total}");
        let (m0, a0) = (model.rho_m().to_vec(), model.rho_a().to_vec());
        model.step().unwrap();
        for (name, new, old) in [
            ("rate_m_l2", model.rho_m(), &m0),
            ("rate_a_l2", model.rho_a(), &a0),
        ] {
            let (got, want) = (model.diagnostic(name).unwrap(), rate(&model, new, old));
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "{name}: {got} vs {want}"
            );
            assert!(want > 0.0);
        }
    }
    let listed = model.diagnostics();
    assert_eq!(listed.len(), motile_models::biochemical::DIAGNOSTICS.len());
    for ((name, value), expected) in listed.iter().zip(motile_models::biochemical::DIAGNOSTICS) {
        assert_eq!(*name, expected);
        assert_eq!(Some(*value), model.diagnostic(name), "{name}");
    }
    assert_eq!(
        model.steady_states().unwrap(),
        homogeneous_steady_states(&cfg.params, model.area()).unwrap()
    );
    assert!(!model.steady_states().unwrap().is_empty());

    cfg.numerics.myosin_solver.params.max_iters = 1;
    cfg.numerics.myosin_solver.params.rel_tol = 1e-14;
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    match model.step() {
        Err(ModelError::Solver { step, time, .. }) => assert_eq!((step, time), (1, 1e-3)),
        other => panic!("expected a solver error, got {other:?}"),
    }
}

/// The summary's well-mixed limit starts from the mean of the initial F-actin, ∫ρ_a/|Ω|; the
/// model keeps the parameters it was given and times its steps.
#[test]
fn the_summary_names_the_initial_actin_mean() {
    let mut cfg = config(2, 1e-3);
    cfg.initial = uniform(1.0, 1.5);
    cfg.params.k4 = 0.25;
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    assert_eq!(model.params(), &cfg.params);
    let fingerprint = model.fingerprint().unwrap();
    assert_eq!(
        (fingerprint.vertices, fingerprint.cells),
        (model.mesh().num_vertices(), model.mesh().num_cells())
    );
    assert_eq!(model.timing(), Default::default());
    model.step().unwrap();
    let t = model.timing();
    assert!(
        t.reaction_s > 0.0 && t.myosin_solve_s > 0.0 && t.actin_solve_s > 0.0,
        "{t:?}"
    );
    let summary = model.summary();
    let mean = summary["initial_actin_mean"].as_f64().unwrap();
    assert!((mean - 1.5).abs() < 1e-14, "{mean}");
    let limit = attracting_state(&cfg.params, model.area(), mean).unwrap();
    assert_eq!(
        summary["well_mixed_limit"],
        serde_json::to_value(limit).unwrap()
    );
}

#[test]
fn uniform_data_converge_to_the_state_the_balance_predicts() {
    for (rho_tot, expect_high) in [(5.0, false), (8.0, false), (16.0, true)] {
        let mut cfg = config(2, 1e-3);
        cfg.params.rho_tot = rho_tot;
        cfg.initial = uniform(1.0, 1.0);
        let mut model = BiochemicalModel::new(&cfg).unwrap();
        let target = attracting_state(&cfg.params, model.area(), 1.0).unwrap();
        let states = homogeneous_steady_states(&cfg.params, model.area()).unwrap();
        assert!(target.stable);
        assert_eq!(target.rho_a > 1.0, expect_high, "{rho_tot}: {target:?}");
        assert!(states.iter().any(|s| s.rho_a == target.rho_a));
        for _ in 0..500 {
            model.step().unwrap();
        }
        let (lo, hi) = (
            model.diagnostic("rho_a_min").unwrap(),
            model.diagnostic("rho_a_max").unwrap(),
        );
        let err = (lo - target.rho_a).abs().max((hi - target.rho_a).abs());
        let err_cyt = (model.rho_cyt() - target.rho_cyt).abs();
        eprintln!(
            "rho_tot = {rho_tot}: rho_a -> {hi:.12} (root {:.12}), error {err:e}, rho_cyt error {err_cyt:e}",
            target.rho_a
        );
        assert!(err <= 1e-6, "rho_tot = {rho_tot}: error {err:e}");
        assert!(err_cyt <= 1e-6);
        assert!(model.diagnostic("rate_a_l2").unwrap() < 1e-6);
        // Myosin stays uniform at 1.
        let m = model.rho_m();
        assert!(m.iter().all(|x| (x - 1.0).abs() < 1e-12));
        // Area fraction above θ = 1: all of it for the high state, none for the low one.
        let frac = model.diagnostic("actin_area_fraction").unwrap();
        assert_eq!(frac, if expect_high { 1.0 } else { 0.0 });
    }
}

/// Runs `steps` steps to `t_end` on the r = 2 disk and returns the final fields.
fn run_to(t_end: f64, steps: usize, coefficient: MyosinCoefficient) -> BiochemicalModel {
    let mut cfg = config(2, t_end / steps as f64);
    cfg.numerics.myosin_coefficient = coefficient;
    cfg.initial = noisy(3, 1.0, 1.0, 0.3);
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    for _ in 0..steps {
        model.step().unwrap();
    }
    model
}

#[test]
fn second_order_in_tau() {
    let t_end = 0.02;
    let reference = run_to(t_end, 2560, MyosinCoefficient::Updated);
    let levels = [40usize, 80, 160];
    let mut orders = Vec::new();
    for coefficient in [MyosinCoefficient::Updated, MyosinCoefficient::Lagged] {
        let errs: Vec<[f64; 2]> = levels
            .iter()
            .map(|&n| {
                let m = run_to(t_end, n, coefficient);
                [
                    l2_diff(&m, m.rho_m(), reference.rho_m()),
                    l2_diff(&m, m.rho_a(), reference.rho_a()),
                ]
            })
            .collect();
        let order = |k: usize, s: usize| (errs[k][s] / errs[k + 1][s]).log2();
        let o = [order(levels.len() - 2, 0), order(levels.len() - 2, 1)];
        eprintln!("{coefficient:?}: errors {errs:?}, observed orders (rho_m, rho_a) {o:?}");
        orders.push(o);
    }
    assert!(orders[0][0] >= 1.8, "myosin order {}", orders[0][0]);
    assert!(orders[0][1] >= 1.8, "actin order {}", orders[0][1]);
    // The thesis' lagged coefficient S(ρ_a^n): actin is unaffected, myosin drops to order 1.
    assert!(orders[1][1] >= 1.8, "actin order (lagged) {}", orders[1][1]);
    assert!(orders[1][0] < 1.3, "lagged myosin order {}", orders[1][0]);
}

#[test]
fn restart_reproduces_the_run_bit_for_bit() {
    let cfg = config(2, 2e-3);
    let mut a = BiochemicalModel::new(&cfg).unwrap();
    for _ in 0..7 {
        a.step().unwrap();
    }
    let saved = a.save_state();
    for _ in 0..5 {
        a.step().unwrap();
    }
    let mut b = BiochemicalModel::new(&cfg).unwrap();
    b.restore_state(&saved).unwrap();
    for _ in 0..5 {
        b.step().unwrap();
    }
    assert_eq!(a.rho_m(), b.rho_m());
    assert_eq!(a.rho_a(), b.rho_a());
    assert_eq!(a.steps_taken(), 12);
    assert_eq!(b.steps_taken(), 12);
}

#[test]
fn half_disk_start_keeps_a_high_actin_patch_and_conserves() {
    let mut cfg = config(3, 2e-3);
    cfg.initial = BiochemicalInitial::HalfDisk {
        seed: 1,
        rho_m: 1.0,
        rho_a: 1.0,
        amplitude: 0.01,
        split_x: 0.0,
    };
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    let frac0 = model.diagnostic("actin_area_fraction").unwrap();
    assert!(frac0 == 0.0, "ρ_a = 1 is not above θ = 1: {frac0}");
    let mesh = model.mesh().clone();
    let a0 = model.rho_a().to_vec();
    for (p, r) in mesh.vertices().iter().zip(&a0) {
        assert_eq!(*r, if p.x > 0.0 { 1.0 } else { 0.0 });
    }
    let m0 = model.integral(model.rho_m());
    for _ in 0..100 {
        model.step().unwrap();
    }
    let m = model.diagnostic("myosin_total").unwrap();
    assert!((m - m0).abs() <= 1e-12 * m0);
    let max = model.diagnostic("rho_a_max").unwrap();
    let min = model.diagnostic("rho_a_min").unwrap();
    eprintln!("half disk at t = 0.2: rho_a in [{min}, {max}]");
    assert!(max > min + 0.1, "the actin stays non-uniform for a while");
}

fn invalid_key(cfg: &BiochemicalConfig) -> String {
    match BiochemicalModel::on_mesh(cfg, disk(1)) {
        Err(ModelError::Config(motile_models::config::ConfigError::Invalid { key, .. })) => key,
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("accepted"),
    }
}

fn initial_data_error(cfg: &BiochemicalConfig) -> String {
    match BiochemicalModel::on_mesh(cfg, disk(1)) {
        Err(ModelError::InitialData { reason }) => reason,
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("accepted"),
    }
}

/// An unstable time step (explicit decay with τe = 5) makes the F-actin integral oscillate
/// below 0 and past ρ_tot within a few steps: an error naming the step, not a run of
/// meaningless numbers.
#[test]
fn a_negative_monomer_pool_stops_the_run() {
    use motile_models::biochemical::DecayTreatment;
    let mut cfg = config(2, 0.01);
    cfg.numerics.decay = DecayTreatment::Explicit;
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    let err = (0..10).find_map(|_| model.step().err());
    match err {
        Some(ModelError::Unphysical { step, reason, .. }) => {
            // Step 4 is the first with a negative integral (−0.84 on this mesh).
            assert_eq!(step, 4, "{reason}");
            assert!(reason.contains("F-actin integral"), "{reason}");
            assert!(reason.contains("explicit decay"), "{reason}");
        }
        other => panic!("expected Unphysical, got {other:?}"),
    }
    // Implicit decay (the default) at the thesis' τ = 2·10⁻³ runs to the same time. (At
    // τ = 10⁻² it too fails, at step 7: the explicit polymerisation term overshoots.)
    cfg.numerics.decay = DecayTreatment::Implicit;
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    assert!(matches!(
        (0..10).find_map(|_| model.step().err()),
        Some(ModelError::Unphysical { step: 7, .. })
    ));
    cfg.time.tau = 2e-3;
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    for _ in 0..50 {
        model.step().unwrap();
    }
    assert!(model.rho_cyt() > 0.0 && model.integral(model.rho_a()) > 0.0);
    // The other way: nucleation so fast (k4 = 5000, τk4 = 500) that the explicit load takes
    // more monomers than the pool holds in the first step.
    let mut cfg = config(2, 0.1);
    cfg.params.k4 = 5000.0;
    cfg.initial = uniform(1.0, 0.1);
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    match model.step() {
        Err(ModelError::Unphysical { step, time, reason }) => {
            assert_eq!((step, time), (1, 0.1));
            assert!(
                reason.starts_with("the monomer pool rho_cyt = -2.2")
                    && reason.contains("is negative"),
                "{reason}"
            );
        }
        other => panic!("expected Unphysical, got {other:?}"),
    }
}

#[test]
fn bad_parameters_are_rejected_by_name() {
    let base = BiochemicalConfig::default();
    type Case = (&'static str, fn(&mut BiochemicalParams));
    let cases: [Case; 10] = [
        ("a", |p| p.a = -1.0),
        // e must be positive, not just non-negative as a, k3 and k4.
        ("e", |p| p.e = 0.0),
        ("k3", |p| p.k3 = -0.5),
        ("k4", |p| p.k4 = f64::NAN),
        ("d", |p| p.d = 0.0),
        ("e", |p| p.e = -500.0),
        ("rho_tot", |p| p.rho_tot = 0.0),
        ("rho_tot", |p| p.rho_tot = f64::INFINITY),
        ("actin_threshold", |p| p.actin_threshold = f64::NAN),
        ("d", |p| p.d = f64::NEG_INFINITY),
    ];
    for (name, set) in cases {
        let mut cfg = base.clone();
        set(&mut cfg.params);
        // The configuration names the key; the parameters' own check names the parameter.
        assert_eq!(invalid_key(&cfg), format!("params.{name}"));
        assert!(matches!(
            cfg.params.validate(),
            Err(ModelError::InvalidParameter { name: n, .. }) if n == name
        ));
    }
    assert!(BiochemicalParams::default().validate().is_ok());
    assert!(matches!(
        homogeneous_steady_states(&BiochemicalParams::default(), 0.0),
        Err(ModelError::InvalidParameter { name: "area", .. })
    ));
    assert!(matches!(
        attracting_state(&BiochemicalParams::default(), 1.0, 9.0),
        Err(ModelError::InvalidParameter { name: "rho0", .. })
    ));
    // The range is [0, ρ_tot/|Ω|] (8/π on the unit disk).
    let c = BiochemicalParams::default().rho_tot / std::f64::consts::PI;
    for (rho0, ok) in [(c, true), (c * (1.0 + 1e-12), false), (-1e-300, false)] {
        let r = attracting_state(&BiochemicalParams::default(), std::f64::consts::PI, rho0);
        assert_eq!(r.is_ok(), ok, "{rho0}: {r:?}");
    }
    let mut cfg = base.clone();
    cfg.time.tau = 0.0;
    assert_eq!(invalid_key(&cfg), "time.tau");
    let mut cfg = base.clone();
    cfg.numerics.quadrature = 0;
    assert_eq!(invalid_key(&cfg), "numerics.quadrature");
    cfg.numerics.quadrature = 1;
    assert_eq!(invalid_key(&cfg), "numerics.quadrature");
    let mut cfg = base.clone();
    cfg.numerics.myosin_solver.params.rel_tol = -1.0;
    assert_eq!(invalid_key(&cfg), "numerics.myosin_solver.params.rel_tol");
    let mut cfg = base;
    cfg.model = "schnakenberg".into();
    assert_eq!(invalid_key(&cfg), "model");
}

/// A run's memory estimate counts one factor per Cholesky system and two per LU system, for
/// the myosin and the actin solver together: 2048 bytes a cell plus 1024 per factor.
#[test]
fn memory_estimate_counts_both_solvers_factors() {
    use motile_solvers::SolverConfig;
    let mut cfg = BiochemicalConfig::default();
    cfg.numerics.myosin_solver = SolverConfig::cholesky();
    cfg.numerics.actin_solver = SolverConfig::lu();
    // (2048 + 3 · 1024) bytes a cell, 1000 cells.
    cfg.check_memory(Some(1000), 5_120_000).unwrap();
    let err = cfg.check_memory(Some(1000), 5_119_999).unwrap_err();
    assert!(
        motile_models::chain(&err).contains("needs about 5120000 bytes (5120 a cell)"),
        "{}",
        motile_models::chain(&err)
    );
    cfg.numerics.actin_solver = SolverConfig::cg(motile_solvers::Preconditioner::Jacobi);
    cfg.check_memory(Some(1000), 3_072_000).unwrap();
    assert!(cfg.check_memory(Some(1000), 3_071_999).is_err());
    // Without a cell count, the mesh configuration's: the default disk, refined 4 times.
    assert!(cfg.check_memory(None, 1).is_err());
    cfg.check_memory(None, u128::MAX).unwrap();
}

#[test]
fn bad_initial_data_are_rejected_with_reasons() {
    let with = |initial| BiochemicalConfig {
        initial,
        ..BiochemicalConfig::default()
    };
    let random = |rho_m, rho_a, amplitude| noisy(1, rho_m, rho_a, amplitude);
    assert_eq!(
        invalid_key(&with(random(1.0, 1.0, -0.1))),
        "initial.amplitude"
    );
    assert_eq!(invalid_key(&with(random(-1.0, 1.0, 0.0))), "initial.rho_m");
    assert_eq!(
        invalid_key(&with(random(1.0, f64::NAN, 0.0))),
        "initial.rho_a"
    );
    assert_eq!(
        invalid_key(&with(random(0.5, 1.0, 0.6))),
        "initial.amplitude"
    );
    assert_eq!(
        invalid_key(&with(random(1.0, 0.5, 0.6))),
        "initial.amplitude"
    );
    // Noise as large as a density keeps it non-negative: allowed.
    for initial in [
        random(0.5, 1.0, 0.5),
        random(1.0, 0.5, 0.5),
        random(0.5, 0.5, 0.5),
    ] {
        with(initial).validate().unwrap();
    }
    let half = BiochemicalInitial::HalfDisk {
        seed: 1,
        rho_m: 1.0,
        rho_a: 1.0,
        amplitude: 0.01,
        split_x: f64::NAN,
    };
    assert_eq!(invalid_key(&with(half)), "initial.split_x");
    let file = |tolerance| BiochemicalInitial::File {
        path: "/nonexistent/initial.vtu".into(),
        tolerance,
    };
    assert_eq!(invalid_key(&with(file(0.0))), "initial.tolerance");
    let reason = initial_data_error(&with(file(1e-8)));
    assert!(reason.contains("/nonexistent/initial.vtu"), "{reason}");
    // ∫ρ_a = 3·|Ω| ≈ 9.4 > ρ_tot = 8: the pool would be negative.
    let reason = initial_data_error(&with(random(1.0, 3.0, 0.0)));
    assert!(reason.contains("exceeds rho_tot"), "{reason}");
}

#[test]
fn file_initial_data_round_trip_and_missing_field() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = disk(1);
    let n = mesh.num_vertices();
    let rho_m: Vec<f64> = (0..n).map(|i| 1.0 + 0.01 * i as f64).collect();
    let rho_a: Vec<f64> = (0..n).map(|i| 0.5 + 0.001 * i as f64).collect();
    let good = dir.path().join("good.vtu");
    let fields = [
        motile_mesh::io::Field::point_scalar("rho_m", &rho_m),
        motile_mesh::io::Field::point_scalar("rho_a", &rho_a),
    ];
    motile_mesh::io::write_vtu(&good, &mesh, &fields, motile_mesh::io::VtuFormat::Ascii).unwrap();
    let cfg = BiochemicalConfig {
        initial: BiochemicalInitial::File {
            path: good,
            tolerance: 1e-8,
        },
        ..BiochemicalConfig::default()
    };
    let model = BiochemicalModel::on_mesh(&cfg, mesh.clone()).unwrap();
    assert_eq!(model.rho_m(), &rho_m[..]);
    assert_eq!(model.rho_a(), &rho_a[..]);

    let bad = dir.path().join("bad.vtu");
    let neg: Vec<f64> = rho_a.iter().map(|x| -x).collect();
    let fields = [
        motile_mesh::io::Field::point_scalar("rho_m", &rho_m),
        motile_mesh::io::Field::point_scalar("rho_a", &neg),
    ];
    motile_mesh::io::write_vtu(&bad, &mesh, &fields, motile_mesh::io::VtuFormat::Ascii).unwrap();
    let cfg = BiochemicalConfig {
        initial: BiochemicalInitial::File {
            path: bad,
            tolerance: 1e-8,
        },
        ..BiochemicalConfig::default()
    };
    let reason = initial_data_error(&cfg);
    assert!(
        reason.contains("rho_a") && reason.contains("non-negative"),
        "{reason}"
    );

    let missing = dir.path().join("missing.vtu");
    let fields = [motile_mesh::io::Field::point_scalar("rho_m", &rho_m)];
    motile_mesh::io::write_vtu(&missing, &mesh, &fields, motile_mesh::io::VtuFormat::Ascii)
        .unwrap();
    let cfg = BiochemicalConfig {
        initial: BiochemicalInitial::File {
            path: missing,
            tolerance: 1e-8,
        },
        ..BiochemicalConfig::default()
    };
    let reason = initial_data_error(&cfg);
    assert!(reason.contains("rho_a"), "{reason}");
}

/// With no node above the threshold the area fraction is +0, not the -0 of an empty f64 sum
/// (diagnostics.csv printed `-0`); no diagnostic is written as `-0`.
#[test]
fn an_empty_actin_area_fraction_is_a_positive_zero() {
    let mut cfg = config(1, 2e-3);
    cfg.params.actin_threshold = 10.0;
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    let positive_zero = |m: &BiochemicalModel| {
        let f = m.diagnostic("actin_area_fraction").unwrap();
        f == 0.0 && f.is_sign_positive()
    };
    assert!(positive_zero(&model));
    model.step().unwrap();
    assert!(positive_zero(&model));
    let dir = tempfile::tempdir().unwrap();
    let options = motile_models::driver::RunOptions {
        t_end: 6e-3,
        out_dir: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    motile_models::driver::run(&mut model, &options, &mut |_| {}).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    for row in rows {
        assert!(row.split(',').all(|v| v != "-0"), "{row}");
    }
}

/// The defaults of each kind of `[initial]` section given by its kind alone: seed 1, densities
/// 1, noise 0.01, the split at x = 0, nodes matched within 1e-8.
#[test]
fn initial_sections_have_their_serde_defaults() {
    let read = |text: &str| {
        let doc: toml::Table = text.parse().unwrap();
        interpret_over(&BiochemicalConfig::default(), doc, None)
            .unwrap()
            .initial
    };
    assert_eq!(
        read("[initial]\nkind = \"random\"\n"),
        noisy(1, 1.0, 1.0, 0.01)
    );
    assert_eq!(
        read("[initial]\nkind = \"half_disk\"\n"),
        BiochemicalInitial::HalfDisk {
            seed: 1,
            rho_m: 1.0,
            rho_a: 1.0,
            amplitude: 0.01,
            split_x: 0.0,
        }
    );
    assert_eq!(
        read("[initial]\nkind = \"file\"\npath = \"start.vtu\"\n"),
        BiochemicalInitial::File {
            path: "start.vtu".into(),
            tolerance: 1e-8,
        }
    );
    assert_eq!(
        BiochemicalConfig::default().initial,
        noisy(1, 1.0, 1.0, 0.01)
    );
}

#[test]
fn configuration_documents_and_the_registry() {
    let doc: toml::Table =
        "[params]\nrho_tot = 16\n[initial]\nkind = \"half_disk\"\nsplit_x = 0.25\n"
            .parse()
            .unwrap();
    let cfg = interpret_over(&BiochemicalConfig::default(), doc, None).unwrap();
    assert_eq!(cfg.params.rho_tot, 16.0);
    assert_eq!(cfg.params.k3, 500.0);
    assert_eq!(cfg.time.tau, 2e-3);
    assert_eq!(cfg.time.t_end, 6.0);
    assert!(matches!(
        cfg.initial,
        BiochemicalInitial::HalfDisk { split_x, rho_a, .. } if split_x == 0.25 && rho_a == 1.0
    ));
    // Nothing reads a solve's residual: both solvers' defaults skip the residual product.
    let resolved = motile_models::config::to_toml(&BiochemicalConfig::default()).unwrap();
    let resolved: toml::Table = resolved.parse().unwrap();
    for solver in ["myosin_solver", "actin_solver"] {
        assert_eq!(
            resolved["numerics"][solver]["check_residual"].as_bool(),
            Some(false),
            "{solver}"
        );
    }
    let doc: toml::Table = "[params]\nk5 = 1\n".parse().unwrap();
    let err = interpret_over(&BiochemicalConfig::default(), doc, None).unwrap_err();
    assert!(err.to_string().contains("k5"), "{err}");
    // Errors name the full key: in a tagged section, and in either solver whatever its method.
    let doc: toml::Table = "[initial]\nkind = \"half_disk\"\nsplit_x = true\n"
        .parse()
        .unwrap();
    let err = interpret_over(&BiochemicalConfig::default(), doc, None).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid configuration: invalid type: boolean `true`, expected a number in `initial.split_x`"
    );
    for (text, expected) in [
        (
            "[numerics.actin_solver.params]\nrel_tol = -5\n",
            "invalid value for numerics.actin_solver.params.rel_tol: must be finite and \
             non-negative, got -5",
        ),
        (
            "[numerics.myosin_solver.params]\nmax_iters = 0\n",
            "invalid value for numerics.myosin_solver.params.max_iters: must be at least 1, got 0",
        ),
    ] {
        let doc: toml::Table = text.parse().unwrap();
        let cfg = interpret_over(&BiochemicalConfig::default(), doc, None).unwrap();
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.to_string(), expected);
    }

    assert!(motile_models::run::MODELS.contains(&"biochemical"));
    let doc: toml::Table = "[mesh]\nrefine = 1\n".parse().unwrap();
    let prepared = motile_models::run::prepare("biochemical", doc, None).unwrap();
    assert_eq!(prepared.model.name(), "biochemical");
    assert_eq!(prepared.plots[0].file, "mass.png");
    assert!((prepared.options.t_end - 6.0).abs() < 1e-15);
    let summary = prepared.model.summary();
    let states = summary["steady_states"].as_array().unwrap();
    let area = summary["area"].as_f64().unwrap();
    let expected = homogeneous_steady_states(&BiochemicalParams::default(), area).unwrap();
    assert!(!expected.is_empty());
    assert_eq!(states.len(), expected.len());
    let first = states[0]["rho_a"].as_f64().unwrap();
    assert_eq!(first, expected[0].rho_a);
    for name in ["biochemical-random", "biochemical-half-disk"] {
        let p = motile_models::presets::find(name).unwrap();
        assert_eq!(p.model, "biochemical");
        let mut doc = toml::Table::new();
        for o in p.overrides {
            motile_models::config::apply_override(&mut doc, o).unwrap();
        }
        motile_models::config::apply_override(&mut doc, "mesh.refine=1").unwrap();
        let prepared = motile_models::run::prepare("biochemical", doc, None).unwrap();
        assert_eq!(prepared.model.name(), "biochemical");
    }
}

/// The thesis run (Figs 3.10–3.13: r = 5 disk, τ = 2·10⁻³, t = 6, both fields random about 1):
/// ignored because it takes ~10 s in release (run with `--ignored`). Prints the time per step
/// and its parts (for information only; speed is measured by `motile bench biochemical`).
#[test]
#[ignore = "thesis-size run, ~10 s in release"]
fn thesis_run_relaxes_to_the_homogeneous_state() {
    let cfg = BiochemicalConfig::default();
    let mut model = BiochemicalModel::new(&cfg).unwrap();
    let m0 = model.integral(model.rho_m());
    let start = std::time::Instant::now();
    let steps = 3000;
    for _ in 0..steps {
        model.step().unwrap();
    }
    let wall = start.elapsed().as_secs_f64();
    let t = model.timing();
    let n = steps as f64;
    eprintln!(
        "r = 5, {steps} steps: {:.4} ms/step (reaction {:.4}, S assembly {:.4}, myosin solve {:.4}, \
         actin solve {:.4}, diagnostics {:.4}), last CG iterations {}",
        1e3 * wall / n,
        1e3 * t.reaction_s / n,
        1e3 * t.assembly_s / n,
        1e3 * t.myosin_solve_s / n,
        1e3 * t.actin_solve_s / n,
        1e3 * t.diagnostics_s / n,
        model.diagnostic("myosin_iterations").unwrap()
    );
    let drift = (model.diagnostic("myosin_total").unwrap() - m0).abs() / m0;
    let target = attracting_state(&cfg.params, model.area(), 1.0).unwrap();
    let (lo, hi) = (
        model.diagnostic("rho_a_min").unwrap(),
        model.diagnostic("rho_a_max").unwrap(),
    );
    eprintln!(
        "myosin drift {drift:e}; rho_a in [{lo:.10}, {hi:.10}], root {:.10}; rho_m in [{}, {}]",
        target.rho_a,
        model.diagnostic("rho_m_min").unwrap(),
        model.diagnostic("rho_m_max").unwrap()
    );
    assert!(drift <= 1e-11, "myosin drift {drift:e}");
    assert!((lo - target.rho_a).abs() < 1e-6 && (hi - target.rho_a).abs() < 1e-6);
}

/// As for Schnakenberg: a step count no run reaches or a NaN in the second stepper's history
/// is a checkpoint error (it was `ModelError::Solver`, with the bogus step and time, or after
/// the first stepper had been restored) and leaves the model unchanged.
#[test]
fn a_stepper_history_that_is_refused_is_a_checkpoint_error() {
    let cfg = config(1, 2e-3);
    let mut a = BiochemicalModel::on_mesh(&cfg, disk(1)).unwrap();
    a.step().unwrap();
    let saved = a.save_state();
    let mut b = BiochemicalModel::on_mesh(&cfg, disk(1)).unwrap();
    let mut huge = saved.clone();
    huge.step = usize::MAX;
    let mut nan = saved.clone();
    nan.vectors.get_mut("stepper_a.f_old").unwrap()[1] = f64::NAN;
    for (state, says) in [
        (&huge, "impossible step count"),
        (&nan, "'stepper_a.f_old' has the non-finite entry NaN at 1"),
    ] {
        let before = format!("{:?}", b.save_state());
        match b.restore_state(state) {
            Err(ModelError::Checkpoint { reason }) => assert!(reason.contains(says), "{reason}"),
            other => panic!("expected a checkpoint error, got {other:?}"),
        }
        assert_eq!(format!("{:?}", b.save_state()), before);
    }
    b.restore_state(&saved).unwrap();
}

/// A biochemical checkpoint is refused by a model on a moved mesh (same cells: the disk of
/// radius 1.5) or with another parameter (k3, the decay treatment, the myosin solver's
/// tolerance), naming what differs, and leaves the model unchanged; the same configuration
/// restores it bit for bit.
#[test]
fn a_checkpoint_of_another_mesh_or_parameters_is_refused() {
    let cfg = config(1, 2e-3);
    let mut a = BiochemicalModel::on_mesh(&cfg, disk(1)).unwrap();
    for _ in 0..3 {
        a.step().unwrap();
    }
    let saved = a.save_state();
    let refused = |m: &mut BiochemicalModel| {
        let before = format!("{:?}", m.save_state());
        let reason = match m.restore_state(&saved) {
            Err(ModelError::Checkpoint { reason }) => reason,
            other => panic!("expected a checkpoint error, got {other:?}"),
        };
        assert_eq!(format!("{:?}", m.save_state()), before);
        reason
    };
    let wide = motile_mesh::disk(Point2::origin(), 1.5, 1).unwrap();
    let reason = refused(&mut BiochemicalModel::on_mesh(&cfg, wide).unwrap());
    assert!(reason.contains("other vertex coordinates"), "{reason}");
    let mut k3 = cfg.clone();
    k3.params.k3 = 400.0;
    let reason = refused(&mut BiochemicalModel::on_mesh(&k3, disk(1)).unwrap());
    assert!(
        reason.contains("params.k3 = 500.0 there, 400.0 in this model"),
        "{reason}"
    );
    let mut decay = cfg.clone();
    decay.numerics.decay = motile_models::biochemical::DecayTreatment::Explicit;
    let reason = refused(&mut BiochemicalModel::on_mesh(&decay, disk(1)).unwrap());
    assert!(
        reason.contains("numerics.decay = \"implicit\" there, \"explicit\" in this model"),
        "{reason}"
    );
    let mut tol = cfg.clone();
    tol.numerics.myosin_solver.params.rel_tol = 1e-10;
    let reason = refused(&mut BiochemicalModel::on_mesh(&tol, disk(1)).unwrap());
    assert!(
        reason.contains("numerics.myosin_solver.params.rel_tol"),
        "{reason}"
    );
    let mut b = BiochemicalModel::on_mesh(&cfg, disk(1)).unwrap();
    b.restore_state(&saved).unwrap();
    for _ in 0..3 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert_eq!(a.rho_m(), b.rho_m());
    assert_eq!(a.rho_a(), b.rho_a());
}

/// The myosin diffusivity is `D(ρ_a) = 1/(1 + aρ_a)`: with the F-actin held uniform at its
/// steady state `c` (k3 = 0, so `c = k4 ρ_tot / ((k4 + e)|Ω|)`), myosin obeys
/// `ρ_m,t = D(c) Δρ_m`, and a perturbation `∝ x` decays like the first Neumann mode of the
/// disk, at the rate `D(c) j′²₁₁` (`j′₁₁ = 1.8411837813…`, the first zero of `J₁′`). The rate is
/// measured between t = 1 and t = 2, when the next mode in x, `k² = j′²₁₂ ≈ 28.4`, has decayed
/// by a further e⁻⁶ relative to it. The 1 % tolerance covers the mesh's O(h²) error in the
/// eigenvalue on r = 4 (0.21 % measured) and 2-SBDF's O((τλ)²); `D = 1/(1 + a + c)` would be
/// 11 % off, `D = 1 + ac` 16×.
#[test]
fn myosin_diffuses_with_the_actin_dependent_coefficient() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = disk(4);
    let mut cfg = config(4, 4e-3);
    cfg.params = BiochemicalParams {
        a: 2.0,
        k3: 0.0,
        k4: 1.0,
        e: 1.0,
        rho_tot: 3.0 * std::f64::consts::PI,
        ..cfg.params
    };
    cfg.initial = uniform(1.0, 1.0);
    let area = BiochemicalModel::on_mesh(&cfg, mesh.clone())
        .unwrap()
        .area();
    let p = &cfg.params;
    let c = p.k4 * p.rho_tot / ((p.k4 + p.e) * area);
    let xs: Vec<f64> = mesh.vertices().iter().map(|v| v.x).collect();
    let rho_m: Vec<f64> = xs.iter().map(|x| 1.0 + 0.1 * x).collect();
    let rho_a = vec![c; xs.len()];
    let path = dir.path().join("initial.vtu");
    let fields = [
        motile_mesh::io::Field::point_scalar("rho_m", &rho_m),
        motile_mesh::io::Field::point_scalar("rho_a", &rho_a),
    ];
    motile_mesh::io::write_vtu(&path, &mesh, &fields, motile_mesh::io::VtuFormat::Binary).unwrap();
    cfg.initial = BiochemicalInitial::File {
        path,
        tolerance: 1e-8,
    };
    let mut model = BiochemicalModel::on_mesh(&cfg, mesh).unwrap();
    // ∫ ρ_m x = xᵀ M ρ_m.
    let moment = |model: &BiochemicalModel| {
        let (m, rho) = (model.mass(), model.rho_m());
        let (sym, v) = (m.symbolic(), m.val());
        let mut s = 0.0;
        for (j, r) in rho.iter().enumerate() {
            for k in sym.col_range(j) {
                s += xs[sym.row_idx()[k] as usize] * v[k] * r;
            }
        }
        s
    };
    let mut at = [0.0; 2];
    for (k, steps) in [250, 500].into_iter().enumerate() {
        while model.steps_taken() < steps {
            model.step().unwrap();
        }
        at[k] = moment(&model);
    }
    let rate = (at[0] / at[1]).ln();
    let expect = 1.8411837813406593f64.powi(2) / (1.0 + 2.0 * c);
    assert!(
        (rate - expect).abs() < 0.01 * expect,
        "decay rate {rate}, D(c) j'11² = {expect} (c = {c})"
    );
    // The actin stayed at its steady state.
    let drift = model
        .rho_a()
        .iter()
        .map(|r| (r - c).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-12 * c, "actin drifted by {drift}");
}
