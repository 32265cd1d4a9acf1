//! The Schnakenberg model under the driver: settling to a Turing pattern, temporal order,
//! restart and reproducibility, configuration errors.

use std::path::Path;

use motile_fem::{Assembler, forms};
use motile_models::config::{apply_override, interpret_over};
use motile_models::driver::{RunOptions, resume, run};
use motile_models::schnakenberg::{SchnakenbergConfig, SchnakenbergModel};
use motile_models::{Model, ModelError};

/// A configuration from `key=value` overrides over the defaults.
fn config(sets: &[&str]) -> SchnakenbergConfig {
    let mut doc = toml::Table::new();
    for s in sets {
        apply_override(&mut doc, s).unwrap();
    }
    interpret_over(&SchnakenbergConfig::default(), doc, None).unwrap()
}

fn quiet(t_end: f64) -> RunOptions {
    RunOptions {
        t_end,
        ..RunOptions::default()
    }
}

/// From random data on the r = 4 disk (γ = 29, τ = 2·10⁻³) the pattern settles by t = 10:
/// ‖(u^{n+1} − uⁿ)/τ‖ < 10⁻², and its wave number lies in the unstable band.
#[test]
fn pattern_settles_in_the_unstable_band() {
    let cfg = config(&["mesh.refine=4"]);
    let mut model = SchnakenbergModel::new(&cfg).unwrap();
    let report = run(&mut model, &quiet(10.0), &mut |_| {}).unwrap();
    assert_eq!(report.steps, 5000);
    let rate = report.last("rate_u_l2").unwrap();
    assert!(rate < 1e-2, "rate {rate}");
    // A pattern, not the homogeneous state.
    let (umin, umax) = (report.last("u_min").unwrap(), report.last("u_max").unwrap());
    assert!(umax - umin > 0.5, "u in [{umin}, {umax}]");
    // Rayleigh quotient k² = δᵀAδ / δᵀMδ of the pattern δ = u − ū: a weighted mean of the
    // modal k² of the pattern, so it lies in the band only if the pattern's modes do.
    let mesh = model.mesh();
    let mut asm = Assembler::scalar(mesh).unwrap();
    let a = asm.bilinear(mesh, forms::laplace()).unwrap();
    let m = model.mass();
    let mean = {
        let ones = vec![1.0; model.u().len()];
        mat_dot(m, &ones, model.u()) / mat_dot(m, &ones, &ones)
    };
    let d: Vec<f64> = model.u().iter().map(|x| x - mean).collect();
    let k2 = mat_dot(&a, &d, &d) / mat_dot(m, &d, &d);
    let (k1, k2_hi) = (29.0 / 5.0, 29.0 / 2.0); // band of γ = 29 (see the turing tests)
    assert!(
        k1 < k2 && k2 < k2_hi,
        "pattern k² = {k2} outside ({k1}, {k2_hi})"
    );
}

/// Table 3.1 on the thesis mesh (r = 5, 5185 nodes) with the thesis' step counts: τ = 2·10⁻²
/// does not settle (relative change 0.157 in the thesis), τ = 1.82·10⁻², 1.33·10⁻² and 10⁻²
/// reach a steady pattern (relative change 2–9·10⁻⁷ in the thesis). The thesis' last column,
/// the nodal norm of (U^{n+1} − Uⁿ)/τ, is 1.4–1.7·10⁻³ for the settled rows there; here it is
/// checked to be of that size (the random data differ, so the patterns do too).
#[test]
fn table_3_1_large_tau_fails_to_settle_small_tau_settles() {
    let last = |tau: f64, steps: usize| {
        let tau_s = format!("time.tau={tau:e}");
        let cfg = config(&[&tau_s]);
        let mut model = SchnakenbergModel::new(&cfg).unwrap();
        let report = run(&mut model, &quiet(steps as f64 * tau), &mut |_| {}).unwrap();
        assert_eq!(report.steps, steps);
        let get = |k: &str| report.last(k).unwrap();
        (
            get("relative_change"),
            get("rate_u_nodal"),
            get("u_max") - get("u_min"),
        )
    };
    let (rel, nodal, _) = last(2e-2, 500);
    assert!(rel > 1e-2 && nodal > 10.0, "τ = 2e-2: {rel}, {nodal}");
    for (tau, steps) in [(1.82e-2, 550), (1.33e-2, 750), (1e-2, 1000)] {
        let (rel, nodal, spread) = last(tau, steps);
        assert!(rel < 1e-6, "τ = {tau}: relative change {rel}");
        assert!(
            1e-3 < nodal && nodal < 3e-3,
            "τ = {tau}: nodal rate {nodal}"
        );
        assert!(spread > 0.5, "τ = {tau}: no pattern (u spread {spread})");
    }
}

/// γ = 100 on the thesis mesh (Fig 3.6b): unlike γ = 29, the pattern is still changing at
/// t = 10 (rate 0.17 with the default seed; the README has the τ, mesh and seed checks).
#[test]
fn gamma_100_is_still_changing_at_t_10() {
    let cfg = config(&["params.gamma=100"]);
    let mut model = SchnakenbergModel::new(&cfg).unwrap();
    let report = run(&mut model, &quiet(10.0), &mut |_| {}).unwrap();
    let rate = report.last("rate_u_l2").unwrap();
    assert!(rate > 0.05, "rate {rate}");
    let (umin, umax) = (report.last("u_min").unwrap(), report.last("u_max").unwrap());
    assert!(umax - umin > 0.5, "u in [{umin}, {umax}]");
}

/// The diagnostics are what their names say, computed here independently from the fields
/// before and after a step: the L² norm √(dᵀMd)/τ, the relative change (3.2.46)
/// √(Σd²/ΣU²), the nodal norm √(Σd²)/τ, and the extrema, for both species.
#[test]
fn diagnostics_are_their_definitions() {
    let cfg = config(&["mesh.refine=2", "initial.amplitude=0.2"]);
    let tau = cfg.time.tau;
    let mut model = SchnakenbergModel::new(&cfg).unwrap();
    for _ in 0..3 {
        let before = [model.u().to_vec(), model.v().to_vec()];
        model.step().unwrap();
        let after = [model.u().to_vec(), model.v().to_vec()];
        for (k, w) in ["u", "v"].iter().enumerate() {
            let d: Vec<f64> = after[k]
                .iter()
                .zip(&before[k])
                .map(|(a, b)| a - b)
                .collect();
            let sq = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>();
            let l2 = mat_dot(model.mass(), &d, &d).sqrt() / tau;
            let rel = (sq(&d) / sq(&after[k])).sqrt();
            let nodal = sq(&d).sqrt() / tau;
            let lo = after[k].iter().copied().fold(f64::INFINITY, f64::min);
            let hi = after[k].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let rel_key = if k == 0 {
                "relative_change".to_string()
            } else {
                "relative_change_v".to_string()
            };
            let close = |name: &str, want: f64| {
                let got = model.diagnostic(name).unwrap();
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs(),
                    "{name}: {got} vs {want}"
                );
            };
            close(&format!("rate_{w}_l2"), l2);
            close(&rel_key, rel);
            close(&format!("rate_{w}_nodal"), nodal);
            close(&format!("{w}_min"), lo);
            close(&format!("{w}_max"), hi);
        }
    }
}

fn mat_dot(a: &motile_fem::SparseMatrix, x: &[f64], y: &[f64]) -> f64 {
    let s = a.symbolic();
    let mut sum = 0.0;
    for (j, yj) in y.iter().enumerate() {
        for k in s.col_range(j) {
            sum += x[s.row_idx()[k] as usize] * a.val()[k] * yj;
        }
    }
    sum
}

/// 2-SBDF is second order in τ on the full nonlinear problem (fixed mesh, so the time error
/// alone is measured against a run with τ/16).
#[test]
fn sbdf2_second_order_on_the_nonlinear_problem() {
    let t_end = 0.5;
    let solve = |tau: f64| {
        let tau_s = format!("time.tau={tau:e}");
        let cfg = config(&["mesh.refine=2", &tau_s, "initial.amplitude=0.2"]);
        let mut model = SchnakenbergModel::new(&cfg).unwrap();
        run(&mut model, &quiet(t_end), &mut |_| {}).unwrap();
        (model.u().to_vec(), model.v().to_vec())
    };
    let (ur, vr) = solve(0.05 / 64.0);
    let errs: Vec<f64> = [0.05, 0.025, 0.0125]
        .iter()
        .map(|&tau| {
            let (u, v) = solve(tau);
            let e: f64 = u
                .iter()
                .zip(&ur)
                .chain(v.iter().zip(&vr))
                .map(|(a, b)| (a - b).powi(2))
                .sum();
            e.sqrt()
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.9, "order {order} from errors {errs:?}");
    }
}

/// A run stopped at a checkpoint and resumed writes the same files, bit for bit, as an
/// uninterrupted run; the same seed gives identical files, another seed different ones.
#[test]
fn restart_and_seed_reproducibility() {
    let dir = tempfile::tempdir().unwrap();
    let opts = |d: &Path, t_end: f64| RunOptions {
        t_end,
        output_every: 50,
        checkpoint_every: 100,
        out_dir: Some(d.to_path_buf()),
        ..RunOptions::default()
    };
    let cfg = config(&["mesh.refine=2", "time.tau=0.01"]);
    let (a, b, c, other) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
        dir.path().join("o"),
    );
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    run(&mut m, &opts(&a, 2.0), &mut |_| {}).unwrap();
    // Interrupted after 100 steps, resumed by a fresh model from the checkpoint.
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    run(&mut m, &opts(&b, 1.0), &mut |_| {}).unwrap();
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    let report = resume(&mut m, &opts(&b, 2.0), &mut |_| {}).unwrap();
    assert_eq!(report.steps, 200);
    assert_eq!(report.history.len(), 200);
    for f in [
        "diagnostics.csv",
        "schnakenberg.pvd",
        "schnakenberg_000150.vtu",
        "schnakenberg_000200.vtu",
        "checkpoint.json",
    ] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs after restart");
    }
    // A finished run extended: its end (step 70) was written off the cadence of 50; the
    // extended run has exactly the files of the uninterrupted one, byte for byte (but for
    // summary.json's wall time).
    let ext = dir.path().join("ext");
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    run(&mut m, &opts(&ext, 0.7), &mut |_| {}).unwrap();
    assert!(ext.join("schnakenberg_000070.vtu").exists());
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    resume(&mut m, &opts(&ext, 2.0), &mut |_| {}).unwrap();
    let listing = |d: &Path| {
        let mut names: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n != "summary.json")
            .collect();
        names.sort();
        names
    };
    assert_eq!(listing(&ext), listing(&a));
    for f in listing(&a) {
        assert!(
            std::fs::read(a.join(&f)).unwrap() == std::fs::read(ext.join(&f)).unwrap(),
            "{f} differs after extending a finished run"
        );
    }
    // Resumed to the same end, nothing is taken away.
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    let same = dir.path().join("same");
    run(&mut m, &opts(&same, 0.7), &mut |_| {}).unwrap();
    let before = listing(&same);
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    resume(&mut m, &opts(&same, 0.7), &mut |_| {}).unwrap();
    assert_eq!(listing(&same), before);
    // Same seed, same files; another seed, other files.
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    run(&mut m, &opts(&c, 2.0), &mut |_| {}).unwrap();
    let cfg2 = config(&["mesh.refine=2", "time.tau=0.01", "initial.seed=2"]);
    let mut m = SchnakenbergModel::new(&cfg2).unwrap();
    run(&mut m, &opts(&other, 2.0), &mut |_| {}).unwrap();
    for f in [
        "diagnostics.csv",
        "schnakenberg_000000.vtu",
        "schnakenberg_000200.vtu",
    ] {
        let x = std::fs::read(a.join(f)).unwrap();
        assert!(
            x == std::fs::read(c.join(f)).unwrap(),
            "{f} differs for the same seed"
        );
        assert!(
            x != std::fs::read(other.join(f)).unwrap(),
            "{f} equal for another seed"
        );
    }
    // The summary records the run.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["steps"], 200);
    assert_eq!(summary["cells"], 80);
}

/// Initial data read back from a written `.vtu` reproduce the fields.
#[test]
fn initial_data_from_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(&["mesh.refine=2", "time.tau=0.01"]);
    let mut m = SchnakenbergModel::new(&cfg).unwrap();
    let opts = RunOptions {
        t_end: 0.1,
        output_every: 10,
        out_dir: Some(dir.path().to_path_buf()),
        ..RunOptions::default()
    };
    run(&mut m, &opts, &mut |_| {}).unwrap();
    let file = dir.path().join("schnakenberg_000010.vtu");
    let path_set = format!("initial.path=\"{}\"", file.display());
    let cfg2 = config(&["mesh.refine=2", "initial.kind=file", &path_set]);
    let m2 = SchnakenbergModel::new(&cfg2).unwrap();
    assert_eq!(m2.u(), m.u());
    assert_eq!(m2.v(), m.v());
    // On another mesh the nodes do not match: a clear error.
    let cfg3 = config(&["mesh.refine=3", "initial.kind=file", &path_set]);
    let err = SchnakenbergModel::new(&cfg3).err().unwrap();
    assert!(matches!(err, ModelError::InitialData { .. }), "{err}");
    let cfg4 = config(&[
        "mesh.refine=2",
        "initial.kind=file",
        "initial.path=\"/no/such/file.vtu\"",
    ]);
    assert!(matches!(
        SchnakenbergModel::new(&cfg4).err().unwrap(),
        ModelError::InitialData { .. }
    ));
}

/// The parser's Rust names in a message become TOML words for any configuration type, not only
/// motile's (whose enums say what they expect themselves): a struct variant `E::V` (the whole
/// path, `::` included), an internally tagged enum, a struct.
#[test]
fn rust_type_names_in_messages_become_toml_words() {
    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    enum E {
        V { x: u32 },
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(tag = "kind")]
    #[allow(dead_code)]
    enum Tagged {
        A { x: u32 },
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        x: u32,
    }
    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Outer {
        e: Option<E>,
        t: Option<Tagged>,
        s: Option<Inner>,
    }
    let msg = |text: &str| {
        let doc = motile_models::config::parse_document(text, None).unwrap();
        motile_models::config::interpret::<Outer>(doc, None)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        msg("e = { V = 3 }"),
        "invalid configuration: invalid type: integer `3`, expected a table in `e`"
    );
    assert_eq!(
        msg("t = 3"),
        "invalid configuration: invalid type: integer `3`, expected a table with a `kind` in `t`"
    );
    assert_eq!(
        msg("s = 3"),
        "invalid configuration: invalid type: integer `3`, expected a table in `s`"
    );
    // An unknown key that is a struct's only key is reported at the struct, even when its
    // value is a table holding a key of the same name (that is no enum's variant).
    assert_eq!(
        msg("s = { junk = { junk = 1 } }"),
        "invalid configuration: unknown field `junk`, expected `x` in `s`"
    );
}

/// A mesh section gives what it leaves out its defaults: the thesis disk (5 refinements of the
/// unit disk at the origin) and the 16 × 16 unit square. A radius whose square underflows to 0
/// or overflows is refused.
#[test]
fn mesh_sections_default_and_refuse_radii_whose_square_is_not_finite() {
    use motile_models::config::{MeshConfig, interpret, parse_document};
    let mesh = |text: &str| interpret::<MeshConfig>(parse_document(text, None).unwrap(), None);
    assert_eq!(
        mesh("kind = \"disk\"").unwrap(),
        MeshConfig::Disk {
            refine: 5,
            radius: 1.0,
            center: [0.0, 0.0]
        }
    );
    assert_eq!(mesh("kind = \"disk\"").unwrap(), MeshConfig::default());
    assert_eq!(
        mesh("kind = \"rectangle\"").unwrap(),
        MeshConfig::Rectangle {
            lower: [0.0, 0.0],
            upper: [1.0, 1.0],
            cells: [16, 16],
            refine: 0
        }
    );
    for radius in [1e200, 1e-200, 0.0, -1.0] {
        let disk = MeshConfig::Disk {
            refine: 1,
            radius,
            center: [0.0, 0.0],
        };
        let err = disk.validate().unwrap_err().to_string();
        assert!(
            err.starts_with("invalid value for mesh.radius: must be positive and finite"),
            "{radius}: {err}"
        );
    }
    // A rectangle needs upper > lower in x and in y.
    for upper in [[0.0, 1.0], [1.0, 0.0], [-1.0, 1.0]] {
        let rect = MeshConfig::Rectangle {
            lower: [0.0, 0.0],
            upper,
            cells: [2, 2],
            refine: 0,
        };
        let err = rect.validate().unwrap_err().to_string();
        assert!(err.starts_with("invalid value for mesh.upper"), "{err}");
    }
    for radius in [1e150, 1e-150] {
        MeshConfig::Disk {
            refine: 1,
            radius,
            center: [0.0, 0.0],
        }
        .validate()
        .unwrap();
    }
}

/// The output and numerics sections give what they leave out their documented defaults: a
/// `.vtu` every 500 steps, a checkpoint every 1000, binary, plots on; 2×2 Gauss points.
#[test]
fn output_and_numerics_sections_default() {
    use motile_models::config::{
        NumericsConfig, OutputConfig, VtuEncoding, interpret, parse_document,
    };
    let doc = |text: &str| parse_document(text, None).unwrap();
    let output: OutputConfig = interpret(doc(""), None).unwrap();
    assert_eq!(
        output,
        OutputConfig {
            every: 500,
            checkpoint_every: 1000,
            format: VtuEncoding::Binary,
            plot: true
        }
    );
    assert_eq!(output, OutputConfig::default());
    let numerics: NumericsConfig =
        interpret(doc("solver = { method = \"cholesky\" }"), None).unwrap();
    assert_eq!(numerics.quadrature, 2);
    assert_eq!(numerics.solver.method, motile_solvers::Method::Cholesky);
}

/// A seed read by a deserializer other than TOML's (JSON gives a non-negative integer as a
/// `u64`, not an `i64`) is the same seed, and one beyond 2^63 - 1 is refused with the range.
#[test]
fn seeds_from_json_are_read_and_range_checked() {
    use motile_models::schnakenberg::SchnakenbergInitial;
    use serde_json::json;
    for seed in [0u64, 7, motile_models::config::MAX_SEED] {
        let initial: SchnakenbergInitial =
            serde_json::from_value(json!({"kind": "random", "seed": seed})).unwrap();
        assert!(
            matches!(initial, SchnakenbergInitial::Random { seed: s, .. } if s == seed),
            "{initial:?}"
        );
    }
    let err = serde_json::from_value::<SchnakenbergInitial>(
        json!({"kind": "random", "seed": motile_models::config::MAX_SEED + 1}),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "seed 9223372036854775808 is too large: a seed is an integer from 0 to \
         9223372036854775807 (2^63 - 1, the largest TOML integer)"
    );
}

/// Bad configurations give errors that name the key.
#[test]
fn bad_configurations() {
    let build = |sets: &[&str]| -> Result<SchnakenbergConfig, ModelError> {
        let mut doc = toml::Table::new();
        for s in sets {
            apply_override(&mut doc, s)?;
        }
        let cfg = interpret_over(&SchnakenbergConfig::default(), doc, None)?;
        cfg.validate()?;
        Ok(cfg)
    };
    let msg = |sets: &[&str]| {
        build(sets)
            .err()
            .map(|e| motile_models::chain(&e))
            .unwrap_or_default()
    };
    assert_eq!(
        msg(&["params.d=-1"]),
        "invalid value for params.d: diffusivity must be positive, got -1"
    );
    assert!(msg(&["time.tau=0"]).contains("time.tau"));
    assert!(msg(&["time.tau=-1e-3"]).contains("time.tau"));
    assert!(msg(&["time.t_end=-1"]).contains("time.t_end"));
    assert!(
        msg(&["params.gamma=nan"]).contains("gamma"),
        "{}",
        msg(&["params.gamma=nan"])
    );
    assert!(msg(&["params.colour=3"]).contains("colour"));
    assert!(
        msg(&["time.scheme=rk4"]).contains("rk4") || msg(&["time.scheme=rk4"]).contains("scheme")
    );
    assert!(msg(&["numerics.quadrature=0"]).contains("numerics.quadrature"));
    assert_eq!(
        msg(&["numerics.quadrature=1"]),
        "invalid value for numerics.quadrature: must be between 2 and 10 points, got 1 (one \
         point under-integrates the Q1 mass and stiffness matrices: their hourglass mode makes \
         the systems singular)"
    );
    assert!(msg(&["numerics.quadrature=11"]).ends_with("got 11"));
    assert!(msg(&["initial.amplitude=-1"]).contains("initial.amplitude"));
    assert!(msg(&["mesh.kind=torus"]).contains("torus"));
    assert!(msg(&["mesh.bogus=1"]).contains("bogus"));
    assert!(msg(&["noequals"]).contains("key=value"));
    for set in ["a..b=1", ".a=1", "a.=1", "=1", "a. .b=1"] {
        assert_eq!(msg(&[set]), format!("invalid override '{set}': empty key"));
    }
    // A value that starts like an array, inline table or quoted string must parse; a bare word
    // that is no TOML literal is a string.
    for (set, expected) in [
        (
            "params.d=[1,",
            "invalid override 'params.d=[1,': not a TOML value: unclosed array, expected `]`",
        ),
        (
            "params.d={a=",
            "invalid override 'params.d={a=': not a TOML value: unclosed inline table, expected \
             `}`",
        ),
        (
            "params.d=\"abc",
            "invalid override 'params.d=\"abc': not a TOML value: invalid basic string, expected \
             `\"`",
        ),
        (
            "params.d='abc",
            "invalid override 'params.d='abc': not a TOML value: invalid literal string, \
             expected `'`",
        ),
        (
            "params.d=abc",
            "invalid configuration: invalid type: string \"abc\", expected a number in `params.d`",
        ),
    ] {
        assert_eq!(msg(&[set]), expected);
    }
    // The tagged sections ([mesh], [initial]) name the key, not only the section.
    for (sets, expected) in [
        (
            &["mesh.refine=-1"][..],
            "invalid configuration: invalid value: integer `-1`, expected a whole number from 0 to 4294967295 in `mesh.refine`",
        ),
        // Seeds are TOML integers (i64): one in 2^63..2^64 given with --set was taken for a
        // string ("invalid type: string, expected u64"); the message says the range.
        (
            &["initial.seed=-1"],
            "invalid configuration: seed -1 is negative: a seed is an integer from 0 to \
             9223372036854775807 (2^63 - 1, the largest TOML integer) in `initial.seed`",
        ),
        (
            &["initial.seed=18446744073709551615"],
            "invalid configuration: seed 18446744073709551615 is too large: a seed is an integer \
             from 0 to 9223372036854775807 (2^63 - 1, the largest TOML integer) in `initial.seed`",
        ),
        (
            &["initial.seed=abc"],
            "invalid configuration: invalid type: string \"abc\", expected an integer seed from 0 \
             to 9223372036854775807 (2^63 - 1) in `initial.seed`",
        ),
        (
            &["initial.seed=\"\""],
            "invalid configuration: invalid type: string \"\", expected an integer seed from 0 \
             to 9223372036854775807 (2^63 - 1) in `initial.seed`",
        ),
        (
            &["initial.seed=\"12\""],
            "invalid configuration: invalid type: string \"12\", expected an integer seed from 0 \
             to 9223372036854775807 (2^63 - 1) in `initial.seed`",
        ),
        (
            &["mesh.center=[1]"],
            "invalid configuration: invalid length 1, expected an array of length 2 in \
             `mesh.center`",
        ),
        (
            &["mesh.radius=0.5", "mesh.center=[1, \"a\"]"],
            "invalid configuration: invalid type: string \"a\", expected a number in `mesh.center`",
        ),
        (
            &[
                "initial.kind=file",
                "initial.path=u.vtu",
                "initial.tolerance=\"a\"",
            ],
            "invalid configuration: invalid type: string \"a\", expected a number in \
             `initial.tolerance`",
        ),
        // Values the generators would refuse are configuration errors of their keys.
        (
            &["mesh.radius=-1"],
            "invalid value for mesh.radius: must be positive and finite (and so its square), \
             got -1",
        ),
        (
            &["mesh.kind=rectangle", "mesh.upper=[0, 1]"],
            "invalid value for mesh.upper: must exceed mesh.lower = [0, 0] in x and y, got [0, 1]",
        ),
        (
            &["mesh.kind=rectangle", "mesh.cells=[0, 4]"],
            "invalid value for mesh.cells: need at least one cell in each direction, got [0, 4]",
        ),
        // Solver parameters name their key, and are checked whatever the method (the default
        // is Cholesky, which ignores them).
        (
            &[
                "numerics.solver.method=cg",
                "numerics.solver.params.rel_tol=-1",
            ],
            "invalid value for numerics.solver.params.rel_tol: must be finite and non-negative, \
             got -1",
        ),
        (
            &["numerics.solver.params.rel_tol=-1"],
            "invalid value for numerics.solver.params.rel_tol: must be finite and non-negative, \
             got -1",
        ),
        (
            &["numerics.solver.params.abs_tol=-1"],
            "invalid value for numerics.solver.params.abs_tol: must be finite and non-negative, \
             got -1",
        ),
        (
            &["numerics.solver.precond={ ssor = { omega = 3 } }"],
            "invalid value for numerics.solver.precond.ssor.omega: must lie in (0, 2), got 3",
        ),
        // A type error inside the enum's table names the variant too (the parser's path
        // leaves it out).
        (
            &["numerics.solver.precond={ ssor = { omega = \"x\" } }"],
            "invalid configuration: invalid type: string \"x\", expected a number in \
             `numerics.solver.precond.ssor.omega`",
        ),
        // So does a misspelt key inside it (serde reported the missing `omega` without
        // `deny_unknown_fields` on the enum), and in GMRES's table.
        (
            &["numerics.solver.precond={ ssor = { omga = 1.2 } }"],
            "invalid configuration: unknown field `omga`, expected `omega` in \
             `numerics.solver.precond.ssor`",
        ),
        (
            &["numerics.solver.method={ gmres = { restart = 3, rstart = 2 } }"],
            "invalid configuration: unknown field `rstart`, expected `restart` in \
             `numerics.solver.method.gmres`",
        ),
        // An unknown key of the enum's own table is not put inside a variant.
        (
            &["numerics.solver={ x = { x = 1 } }"],
            "invalid configuration: unknown field `x`, expected one of `method`, `precond`, \
             `params`, `check_residual` in `numerics.solver`",
        ),
        (
            &[
                "numerics.solver.method=cg",
                "numerics.solver.params.max_iters=0",
            ],
            "invalid value for numerics.solver.params.max_iters: must be at least 1, got 0",
        ),
    ] {
        assert_eq!(msg(sets), expected, "{sets:?}");
    }
    // The largest seed is accepted, and written back as it was read; a larger one set in code
    // is refused by validation (config.toml could not hold it).
    let cfg = build(&["initial.seed=9223372036854775807"]).unwrap();
    let text = motile_models::config::to_toml(&cfg).unwrap();
    assert!(text.contains("seed = 9223372036854775807\n"), "{text}");
    let mut cfg = cfg;
    cfg.initial = motile_models::schnakenberg::SchnakenbergInitial::Random {
        seed: u64::MAX,
        amplitude: 0.01,
    };
    assert_eq!(
        motile_models::chain(&cfg.validate().unwrap_err()),
        "invalid value for initial.seed: 18446744073709551615 is too large: a seed is an integer \
         from 0 to 9223372036854775807 (2^63 - 1, the largest TOML integer)"
    );
    assert!(
        build(&[
            "params.gamma=100",
            "mesh.kind=rectangle",
            "mesh.cells=[4, 4]"
        ])
        .is_ok()
    );
    // A mesh too large is refused before allocating: for the run it would carry (2 KiB a cell
    // and 1 KiB per Cholesky factor), naming the key, before the mesh's own check.
    let cfg = build(&["mesh.refine=14"]).unwrap();
    let e = SchnakenbergModel::new(&cfg).err().unwrap();
    assert!(matches!(e, ModelError::Config(_)), "{e:?}");
    assert!(
        e.to_string().starts_with(
            "invalid value for mesh.refine: a run on a mesh of 1342177280 cells needs about \
             5497558138880 bytes (4096 a cell)"
        ),
        "{e}"
    );
    // r = 11 passes the mesh's check (~8 GB) but not the run's (~86 GB).
    let cfg = build(&["mesh.refine=11"]).unwrap();
    assert!(matches!(
        SchnakenbergModel::new(&cfg).err().unwrap(),
        ModelError::Config(_)
    ));
}

/// Why `numerics.quadrature = 1` is refused: with one Gauss point the Q1 mass and stiffness
/// matrices of the thesis disk have the checkerboard vector (±1 alternately around every cell)
/// in their kernel, so `3M + 2τK` is singular; with 2×2 points they do not.
#[test]
fn one_point_matrices_have_the_hourglass_mode() {
    let mesh = motile_mesh::disk(motile_mesh::Point2::origin(), 1.0, 3).unwrap();
    // Signs alternating around every cell, spread from vertex 0 cell by cell.
    let cells = mesh.cells();
    let mut sign = vec![0.0f64; mesh.num_vertices()];
    sign[0] = 1.0;
    for _ in 0..cells.len() {
        for c in cells {
            if let Some(k) = (0..4).find(|&k| sign[c[k]] != 0.0) {
                for m in 0..4 {
                    let want = if m % 2 == 0 { sign[c[k]] } else { -sign[c[k]] };
                    let v = c[(k + m) % 4];
                    assert!(sign[v] == 0.0 || sign[v] == want, "not bipartite at {v}");
                    sign[v] = want;
                }
            }
        }
    }
    assert!(sign.iter().all(|&s| s != 0.0));
    let edge = motile_fem::EdgeRule::gauss(2).unwrap();
    let dofs = motile_fem::DofMap::scalar(&mesh);
    for (points, singular) in [(1, true), (2, false)] {
        let rule = motile_fem::QuadratureRule::gauss(points).unwrap();
        let mut asm = Assembler::new(&mesh, &dofs, &rule, &edge).unwrap();
        for form in [0, 1] {
            let a = if form == 0 {
                asm.bilinear(&mesh, forms::mass()).unwrap()
            } else {
                asm.bilinear(&mesh, forms::laplace()).unwrap()
            };
            let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
            let scale = a.val().iter().fold(0.0f64, |m, v| m.max(v.abs())) * norm(&sign);
            let ratio = norm(&a.mul_vec(&sign).unwrap()) / scale;
            assert_eq!(
                ratio < 1e-14,
                singular,
                "{points} points, form {form}: {ratio:e}"
            );
        }
    }
}

/// Type errors name what the key takes in the configuration's words, not the Rust types
/// serde knows (`internally tagged enum MeshConfig`, `struct variant Method::Gmres`, `struct
/// TimeConfig`, and the parser's `unit variant, expected string only` for `scheme = 3`).
#[test]
fn type_errors_use_the_configuration_words() {
    let msg = |set: &str| {
        let mut doc = toml::Table::new();
        apply_override(&mut doc, set).unwrap();
        let e = interpret_over(&SchnakenbergConfig::default(), doc, None).unwrap_err();
        motile_models::chain(&e)
    };
    for (set, expected) in [
        (
            "mesh=3",
            "invalid type: integer `3`, expected a mesh: a table with kind = \"disk\", \
             \"rectangle\" or \"file\" in `mesh`",
        ),
        (
            "mesh.kind=3",
            "invalid type: integer `3`, expected one of `disk`, `rectangle`, `file` in \
             `mesh.kind`",
        ),
        (
            "initial=3",
            "invalid type: integer `3`, expected initial data: a table with kind = \"random\" \
             or \"file\" in `initial`",
        ),
        (
            "numerics.solver.method={gmres=30}",
            "invalid type: integer `30`, expected a method: \"cg\", \"bicgstab\", \"cholesky\", \
             \"lu\" or { gmres = { restart = M } } in `numerics.solver.method`",
        ),
        (
            "numerics.solver.precond={ssor=3}",
            "invalid type: integer `3`, expected a preconditioner: \"none\", \"jacobi\", \
             \"ilu0\", \"ic0\" or { ssor = { omega = W } } in `numerics.solver.precond`",
        ),
        (
            "numerics.solver.method=3",
            "invalid type: integer `3`, expected one of `cg`, `gmres`, `bicgstab`, `cholesky`, \
             `lu` in `numerics.solver.method`",
        ),
        (
            "numerics.solver.method=gmres",
            "`gmres` takes parameters: give it as a table, { gmres = { … } } in \
             `numerics.solver.method`",
        ),
        (
            "numerics.solver.precond=ssor",
            "`ssor` takes parameters: give it as a table, { ssor = { … } } in \
             `numerics.solver.precond`",
        ),
        (
            "time.scheme=[1]",
            "invalid type: an array, expected one of `sbdf1`, `sbdf2`, `cnab` in `time.scheme`",
        ),
        (
            "output.format=true",
            "invalid type: boolean `true`, expected `binary` or `ascii` in `output.format`",
        ),
        (
            "time=3",
            "invalid type: integer `3`, expected a table in `time`",
        ),
        (
            "numerics.solver=3",
            "invalid type: integer `3`, expected a table in `numerics.solver`",
        ),
    ] {
        assert_eq!(
            msg(set),
            format!("invalid configuration: {expected}"),
            "{set}"
        );
    }
    for set in [
        "params=3",
        "numerics=3",
        "output=3",
        "numerics.solver.params=3",
        "initial.kind=3",
        "output.format=3",
    ] {
        let m = msg(set);
        for rust in ["struct", "enum", "::", "variant identifier", "unit variant"] {
            assert!(!m.contains(rust), "{set}: {m}");
        }
    }
}

/// A value of the wrong type says what the key takes in the configuration's words, not the
/// Rust type serde names (`expected u32`, `expected usize`, `expected f64`, `expected a
/// boolean`, `expected path string`), nor serde's names of the value given (`sequence`,
/// `map`, `floating point`): each kind once, then every key of both models' configurations
/// with values of every TOML type.
#[test]
fn primitive_type_errors_use_the_configuration_words() {
    fn message<T: serde::Serialize + serde::de::DeserializeOwned>(
        defaults: &T,
        sets: &[&str],
    ) -> Option<String> {
        let mut doc = toml::Table::new();
        for s in sets {
            apply_override(&mut doc, s).unwrap();
        }
        interpret_over(defaults, doc, None)
            .err()
            .map(|e| motile_models::chain(&e))
    }
    let schnakenberg = SchnakenbergConfig::default();
    let msg = |sets: &[&str]| message(&schnakenberg, sets).unwrap();
    let whole_u32 = "a whole number from 0 to 4294967295";
    let whole_usize = "a whole number from 0 to 9223372036854775807";
    for (sets, expected) in [
        // u32
        (
            &["mesh.refine=true"][..],
            format!("invalid type: boolean `true`, expected {whole_u32} in `mesh.refine`"),
        ),
        (
            &["mesh.refine=-1"],
            format!("invalid value: integer `-1`, expected {whole_u32} in `mesh.refine`"),
        ),
        (
            &["mesh.refine=\"x\""],
            format!("invalid type: string \"x\", expected {whole_u32} in `mesh.refine`"),
        ),
        // usize, and a float given for it
        (
            &["time.steps=true"],
            format!("invalid type: boolean `true`, expected {whole_usize} in `time.steps`"),
        ),
        (
            &["output.every=1.5"],
            format!("invalid type: float `1.5`, expected {whole_usize} in `output.every`"),
        ),
        (
            &["numerics.solver.params.max_iters=-2"],
            format!(
                "invalid value: integer `-2`, expected {whole_usize} in \
                 `numerics.solver.params.max_iters`"
            ),
        ),
        (
            &["numerics.solver.method={ gmres = { restart = 2.5 } }"],
            format!(
                "invalid type: float `2.5`, expected {whole_usize} in \
                 `numerics.solver.method.gmres.restart`"
            ),
        ),
        (
            &["mesh.kind=rectangle", "mesh.cells=[4, 1.5]"],
            format!("invalid type: float `1.5`, expected {whole_usize} in `mesh.cells`"),
        ),
        // f64, and an array and a table given for it
        (
            &["params.gamma=true"],
            "invalid type: boolean `true`, expected a number in `params.gamma`".into(),
        ),
        (
            &["time.tau=[1, 2]"],
            "invalid type: an array, expected a number in `time.tau`".into(),
        ),
        (
            &["numerics.solver.params.rel_tol={ a = 1 }"],
            "invalid type: a table, expected a number in `numerics.solver.params.rel_tol`".into(),
        ),
        // bool
        (
            &["output.plot=1"],
            "invalid type: integer `1`, expected true or false in `output.plot`".into(),
        ),
        (
            &["numerics.solver.check_residual=\"yes\""],
            "invalid type: string \"yes\", expected true or false in \
             `numerics.solver.check_residual`"
                .into(),
        ),
        // a path
        (
            &["mesh.kind=file", "mesh.path=3"],
            "invalid type: integer `3`, expected a file path (a string) in `mesh.path`".into(),
        ),
        (
            &["initial.kind=file", "initial.path=[1]"],
            "invalid type: an array, expected a file path (a string) in `initial.path`".into(),
        ),
    ] {
        assert_eq!(
            msg(sets),
            format!("invalid configuration: {expected}"),
            "{sets:?}"
        );
    }
    // Every key, every TOML type: no Rust name is left.
    let rust_words = [
        "u8",
        "u16",
        "u32",
        "u64",
        "usize",
        "i8",
        "i16",
        "i32",
        "i64",
        "f32",
        "f64",
        "a boolean",
        "path string",
        "sequence",
        "map",
        "floating point",
        "struct",
        "enum",
        "::",
    ];
    let values = [
        "true",
        "1.5",
        "-1",
        "\"x\"",
        "[1, 2]",
        "{ a = 1 }",
        "1979-05-27",
    ];
    let biochemical = motile_models::biochemical::BiochemicalConfig::default();
    let keys: &[(&[&str], &[&str])] = &[
        (
            &[],
            &[
                "mesh.refine",
                "mesh.radius",
                "mesh.center",
                "time.tau",
                "time.t_end",
                "time.steps",
                "numerics.quadrature",
                "output.every",
                "output.checkpoint_every",
                "output.plot",
                "initial.seed",
                "initial.amplitude",
            ],
        ),
        (
            &["mesh.kind=rectangle"],
            &["mesh.lower", "mesh.upper", "mesh.cells", "mesh.refine"],
        ),
        (&["mesh.kind=file"], &["mesh.path"]),
        (
            &["initial.kind=file"],
            &["initial.path", "initial.tolerance"],
        ),
        (
            &["numerics.solver.method={ gmres = { restart = 3 } }"],
            &["numerics.solver.method.gmres.restart"],
        ),
        (
            &["numerics.solver.precond={ ssor = { omega = 1 } }"],
            &["numerics.solver.precond.ssor.omega"],
        ),
        (
            &[],
            &[
                "numerics.solver.check_residual",
                "numerics.solver.params.rel_tol",
                "numerics.solver.params.abs_tol",
                "numerics.solver.params.max_iters",
            ],
        ),
    ];
    let biochemical_keys: &[(&[&str], &[&str])] = &[
        (
            &[],
            &[
                "params.k3",
                "params.rho_tot",
                "initial.rho_m",
                "numerics.myosin_solver.params.max_iters",
                "numerics.actin_solver.check_residual",
            ],
        ),
        (
            &["initial.kind=half_disk"],
            &["initial.seed", "initial.split_x"],
        ),
    ];
    let mut checked = 0;
    let mut check = |m: Option<String>, sets: &[&str]| {
        if let Some(m) = m {
            for w in rust_words {
                assert!(!m.contains(w), "{sets:?}: {m}");
            }
            checked += 1;
        }
    };
    for (base, keys) in keys {
        for key in *keys {
            for v in values {
                let set = format!("{key}={v}");
                let sets: Vec<&str> = base.iter().copied().chain([set.as_str()]).collect();
                check(message(&schnakenberg, &sets), &sets);
                check(message(&biochemical, &sets), &sets);
            }
        }
    }
    for (base, keys) in biochemical_keys {
        for key in *keys {
            for v in values {
                let set = format!("{key}={v}");
                let sets: Vec<&str> = base.iter().copied().chain([set.as_str()]).collect();
                check(message(&biochemical, &sets), &sets);
            }
        }
    }
    assert!(checked > 200, "{checked}");
}

/// A refused state leaves the model as it was (before, `u`, `v`, the diagnostics and the first
/// stepper were overwritten before a missing vector of the second was noticed), and a state
/// with a non-finite field is refused at restore rather than at the next step.
#[test]
fn a_refused_state_changes_nothing() {
    let cfg = config(&["mesh.refine=1"]);
    let mut model = SchnakenbergModel::new(&cfg).unwrap();
    model.step().unwrap();
    let saved = model.save_state();
    let mut other = SchnakenbergModel::new(&config(&["mesh.refine=1", "initial.seed=9"])).unwrap();
    let before = other.save_state();
    let mut missing = saved.clone();
    missing.vectors.remove("stepper_v.mu");
    assert!(matches!(
        other.restore_state(&missing),
        Err(ModelError::Checkpoint { .. })
    ));
    let mut nan = saved.clone();
    nan.vectors.get_mut("u").unwrap()[3] = f64::NAN;
    match other.restore_state(&nan) {
        Err(ModelError::Checkpoint { reason }) => {
            assert!(
                reason.contains("'u' has the non-finite entry NaN at 3"),
                "{reason}"
            )
        }
        r => panic!("{r:?}"),
    }
    // (Compared as text: the diagnostics before the first step are NaN.)
    assert_eq!(format!("{:?}", other.save_state()), format!("{before:?}"));
    // The intact state restores, and the runs continue alike.
    other.restore_state(&saved).unwrap();
    other.step().unwrap();
    model.step().unwrap();
    assert_eq!(other.u(), model.u());
}

/// The reason of a refused restore.
fn refusal(model: &mut SchnakenbergModel, state: &motile_models::ModelState) -> String {
    let before = format!("{:?}", model.save_state());
    let reason = match model.restore_state(state) {
        Err(ModelError::Checkpoint { reason }) => reason,
        other => panic!("expected a checkpoint error, got {other:?}"),
    };
    // Compared as text: the diagnostics before the first step are NaN.
    assert_eq!(format!("{:?}", model.save_state()), before, "{reason}");
    reason
}

/// A stepper history the stepper refuses is a checkpoint error and changes nothing: a step
/// count no run reaches (`usize::MAX`) used to be `ModelError::Solver` with that bogus step and
/// its time (3.69e16), and a NaN in the second stepper's history was noticed only after the
/// first stepper had been restored (and was `ModelError::Solver` too).
#[test]
fn a_stepper_history_that_is_refused_is_a_checkpoint_error() {
    let cfg = config(&["mesh.refine=1"]);
    let mut model = SchnakenbergModel::new(&cfg).unwrap();
    model.step().unwrap();
    let saved = model.save_state();
    let mut other = SchnakenbergModel::new(&cfg).unwrap();
    let mut huge = saved.clone();
    huge.step = usize::MAX;
    let reason = refusal(&mut other, &huge);
    assert!(
        reason.contains("'stepper_u' saved at step 18446744073709551615")
            && reason.contains("impossible step count"),
        "{reason}"
    );
    let mut nan = saved.clone();
    nan.vectors.get_mut("stepper_v.mu").unwrap()[2] = f64::NAN;
    let reason = refusal(&mut other, &nan);
    assert!(
        reason.contains("'stepper_v.mu' has the non-finite entry NaN at 2"),
        "{reason}"
    );
    other.restore_state(&saved).unwrap();
}

/// A checkpoint belongs to its mesh and parameters: restored into a model on a mesh with as
/// many vertices but other cells, on the same cells with moved vertices, or with another γ, τ
/// or quadrature, it is refused naming what differs (before, all of these were accepted, the
/// first three silently continuing a run that never was), and the model is unchanged. A model
/// of the same configuration restores it and continues bit for bit.
#[test]
fn a_checkpoint_of_another_mesh_or_parameters_is_refused() {
    let rect = |upper: [f64; 2], nx, ny| motile_mesh::rectangle([0.0, 0.0], upper, nx, ny).unwrap();
    let cfg = config(&[]);
    let mut model = SchnakenbergModel::on_mesh(&cfg, rect([1.0, 1.0], 4, 5)).unwrap();
    for _ in 0..3 {
        model.step().unwrap();
    }
    let saved = model.save_state();
    let fp = saved.fingerprint.as_ref().unwrap();
    assert_eq!((fp.vertices, fp.cells), (30, 20));
    assert_eq!(fp.parameters["params"]["gamma"], 29.0);
    assert_eq!(fp.parameters["time"]["tau"], 2e-3);
    // 5 × 4 cells: 30 vertices and 20 cells too, numbered otherwise.
    let mut other = SchnakenbergModel::on_mesh(&cfg, rect([1.0, 1.0], 5, 4)).unwrap();
    let reason = refusal(&mut other, &saved);
    assert!(reason.contains("other cells"), "{reason}");
    // The same cells on [0, 2] × [0, 1].
    let mut moved = SchnakenbergModel::on_mesh(&cfg, rect([2.0, 1.0], 4, 5)).unwrap();
    let reason = refusal(&mut moved, &saved);
    assert!(reason.contains("other vertex coordinates"), "{reason}");
    // One vertex moved by one unit in the last place.
    let mesh = rect([1.0, 1.0], 4, 5);
    let mut v = mesh.vertices().to_vec();
    v[7].x = f64::from_bits(v[7].x.to_bits() + 1);
    let nudged = motile_mesh::QuadMesh::new(v, mesh.cells().to_vec()).unwrap();
    let mut nudged = SchnakenbergModel::on_mesh(&cfg, nudged).unwrap();
    assert!(refusal(&mut nudged, &saved).contains("coordinates"));
    // Other parameters, each named with both values.
    for (set, says) in [
        (
            "params.gamma=30",
            "params.gamma = 29.0 there, 30.0 in this model",
        ),
        (
            "time.tau=0.001",
            "time.tau = 0.002 there, 0.001 in this model",
        ),
        (
            "numerics.quadrature=3",
            "numerics.quadrature = 2 there, 3 in this model",
        ),
        (
            "time.scheme=\"cnab\"",
            "time.scheme = \"sbdf2\" there, \"cnab\" in this model",
        ),
    ] {
        let mut m = SchnakenbergModel::on_mesh(&config(&[set]), rect([1.0, 1.0], 4, 5)).unwrap();
        let reason = refusal(&mut m, &saved);
        assert!(reason.contains(says), "{set}: {reason}");
    }
    // The same configuration (other initial data, which the state replaces): bit for bit.
    let mut same =
        SchnakenbergModel::on_mesh(&config(&["initial.seed=5"]), rect([1.0, 1.0], 4, 5)).unwrap();
    same.restore_state(&saved).unwrap();
    for _ in 0..4 {
        model.step().unwrap();
        same.step().unwrap();
    }
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(same.u()), bits(model.u()));
    assert_eq!(bits(same.v()), bits(model.v()));
}

/// A checkpoint written before fingerprints were recorded (no `fingerprint` key) still reads
/// and is resumed as before, bit for bit: existing run directories stay resumable.
#[test]
fn a_checkpoint_without_a_fingerprint_still_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let opts = |d: &Path, t_end: f64| RunOptions {
        t_end,
        output_every: 5,
        checkpoint_every: 10,
        out_dir: Some(d.to_path_buf()),
        ..RunOptions::default()
    };
    let cfg = config(&["mesh.refine=1", "time.tau=0.01"]);
    let (whole, part) = (dir.path().join("whole"), dir.path().join("part"));
    run(
        &mut SchnakenbergModel::new(&cfg).unwrap(),
        &opts(&whole, 0.3),
        &mut |_| {},
    )
    .unwrap();
    run(
        &mut SchnakenbergModel::new(&cfg).unwrap(),
        &opts(&part, 0.2),
        &mut |_| {},
    )
    .unwrap();
    // The checkpoint as an older motile wrote it.
    let path = part.join("checkpoint.json");
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(json["fingerprint"]["parameters"]["params"].is_object());
    json.as_object_mut().unwrap().remove("fingerprint");
    std::fs::write(&path, serde_json::to_string(&json).unwrap()).unwrap();
    let old = motile_models::driver::read_checkpoint(&part).unwrap();
    assert!(old.fingerprint.is_none());
    resume(
        &mut SchnakenbergModel::new(&cfg).unwrap(),
        &opts(&part, 0.3),
        &mut |_| {},
    )
    .unwrap();
    for f in [
        "diagnostics.csv",
        "schnakenberg_000030.vtu",
        "checkpoint.json",
    ] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(part.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

/// The homogeneous steady state is a zero of the kinetics for parameters with `a + b ≠ 1`
/// (with the thesis' `a + b = 1`, `b/(a + b)²` equals `b·(a + b)²`, `b/(a+b)` and `b`), and
/// the initial data with zero noise is that state at every node.
#[test]
fn the_steady_state_is_a_zero_of_the_kinetics() {
    use motile_models::Reaction;
    use motile_models::kinetics::Schnakenberg;
    use motile_models::schnakenberg::steady_state;
    for (a, b) in [(0.3, 1.2), (0.05, 0.4), (0.1, 0.9)] {
        let k = Schnakenberg {
            a,
            b,
            ..Schnakenberg::default()
        };
        let [u, v] = steady_state(&k);
        let [f, g] = k.react([u, v]);
        assert!(f.abs() < 1e-13 && g.abs() < 1e-13, "({a}, {b}): {f} {g}");
        assert_eq!(Some([u, v]), k.homogeneous_steady_state());
        let cfg = config(&[
            "mesh.refine=1",
            "initial.amplitude=0.0",
            &format!("params.a={a}"),
            &format!("params.b={b}"),
        ]);
        let model = SchnakenbergModel::new(&cfg).unwrap();
        assert!(model.u().iter().all(|&x| x == u), "({a}, {b})");
        assert!(model.v().iter().all(|&x| x == v), "({a}, {b})");
    }
}

/// Before the first step the extrema diagnostics are those of the initial data.
#[test]
fn initial_extrema_are_those_of_the_initial_data() {
    let cfg = config(&["mesh.refine=2", "initial.amplitude=0.2"]);
    let model = SchnakenbergModel::new(&cfg).unwrap();
    for (w, x) in [("u", model.u()), ("v", model.v())] {
        let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(lo < hi);
        assert_eq!(model.diagnostic(&format!("{w}_min")), Some(lo), "{w}");
        assert_eq!(model.diagnostic(&format!("{w}_max")), Some(hi), "{w}");
    }
}

/// What the model reports about itself: the documented defaults of the initial data (noise of
/// half-width 0.01 about the steady state; a file matched within 1e-8), the kinetics it was
/// configured with, `2·nodes` unknowns, the steady state in the summary, and a fingerprint of
/// its mesh.
#[test]
fn the_model_reports_its_configuration() {
    use motile_models::schnakenberg::SchnakenbergInitial;
    let SchnakenbergInitial::Random { amplitude, .. } = SchnakenbergConfig::default().initial
    else {
        panic!("the default initial data is random");
    };
    assert_eq!(amplitude, 0.01);
    let file = config(&["initial.kind=\"file\"", "initial.path=\"x.vtu\""]);
    assert!(
        matches!(file.initial, SchnakenbergInitial::File { tolerance, .. } if tolerance == 1e-8),
        "{:?}",
        file.initial
    );
    let cfg = config(&["mesh.refine=2", "params.gamma=100", "params.a=0.2"]);
    let model = SchnakenbergModel::new(&cfg).unwrap();
    let [us, vs] = [1.1, 0.9 / (1.1f64 * 1.1)];
    for (x, s) in [(model.u(), us), (model.v(), vs)] {
        assert!(x.iter().all(|&y| (y - s).abs() <= 0.01 + 1e-15));
    }
    assert_eq!(model.kinetics().gamma, 100.0);
    assert_eq!(model.kinetics().a, 0.2);
    let nodes = model.mesh().num_vertices();
    assert_eq!(model.num_dofs(), 2 * nodes);
    let summary = model.summary();
    assert_eq!(summary["steady_state"]["u"], serde_json::json!(us));
    assert_eq!(summary["steady_state"]["v"], serde_json::json!(vs));
    let fingerprint = model.fingerprint().unwrap();
    assert_eq!(
        (fingerprint.vertices, fingerprint.cells),
        (nodes, model.mesh().num_cells())
    );
}
