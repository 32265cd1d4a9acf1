//! The driver's contract with any model: the CSV header before the first step, non-finite
//! diagnostics stop the run before their row, zero-step runs, and what `resume` checks.

use std::path::Path;

use motile_models::ModelError;
use motile_models::config::{
    apply_override, first_difference, interpret_over, merge, parse_document,
};
use motile_models::driver::{RunOptions, RunReport, resume, run};
use motile_models::run::{check_resume, prepare};
use motile_models::schnakenberg::{SchnakenbergConfig, SchnakenbergModel};

fn model(sets: &[&str]) -> SchnakenbergModel {
    let mut doc = toml::Table::new();
    for s in ["mesh.refine=1"].iter().chain(sets) {
        apply_override(&mut doc, s).unwrap();
    }
    let cfg: SchnakenbergConfig =
        interpret_over(&SchnakenbergConfig::default(), doc, None).unwrap();
    SchnakenbergModel::new(&cfg).unwrap()
}

fn into(dir: &Path, t_end: f64) -> RunOptions {
    RunOptions {
        t_end,
        out_dir: Some(dir.to_path_buf()),
        ..RunOptions::default()
    }
}

const HEADER: &str = "step,time,rate_u_l2,rate_v_l2,relative_change,relative_change_v,u_min,\
                      u_max,v_min,v_max,rate_u_nodal,rate_v_nodal";

/// A step whose diagnostics overflow stops the run with an error naming the step, its time and
/// the diagnostic; its row is not written (γ = 10⁶, τ = 1: the rate overflows at step 4).
/// A run failing at its first step still leaves the CSV header.
#[test]
fn non_finite_diagnostics_stop_the_run_before_their_row() {
    let dir = tempfile::tempdir().unwrap();
    let mut m = model(&["params.gamma=1e6", "time.tau=1"]);
    let err = run(&mut m, &into(dir.path(), 20.0), &mut |_| {}).unwrap_err();
    match err {
        ModelError::NonFiniteDiagnostic {
            step, time, name, ..
        } => assert_eq!((step, time, name), (4, 4.0, "rate_u_l2")),
        other => panic!("{other}"),
    }
    let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(lines[3].starts_with("3,3,"));
    assert!(!csv.contains("inf") && !csv.contains("NaN"));

    let mut m = model(&["params.gamma=1e300", "time.tau=1"]);
    let err = run(&mut m, &into(dir.path(), 5.0), &mut |_| {}).unwrap_err();
    assert!(
        matches!(err, ModelError::NonFiniteDiagnostic { step: 1, .. }),
        "{err}"
    );
    let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
    assert_eq!(csv, format!("{HEADER}\n"));
}

/// `resume` refuses a checkpoint beyond the diagnostics or the end, a malformed CSV (naming
/// file and line), a checkpoint of another model, and a model with another time step.
#[test]
fn resume_checks_checkpoint_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(&mut model(&[]), &into(d, 0.02), &mut |_| {}).unwrap();
    let (ckpt, csv) = (d.join("checkpoint.json"), d.join("diagnostics.csv"));
    let (saved, table) = (
        std::fs::read_to_string(&ckpt).unwrap(),
        std::fs::read_to_string(&csv).unwrap(),
    );
    let reason =
        |t_end: f64, m: &mut SchnakenbergModel| match resume(m, &into(d, t_end), &mut |_| {}) {
            Err(ModelError::Checkpoint { reason }) => reason,
            other => panic!("{:?}", other.map(|r| r.steps)),
        };
    std::fs::write(&ckpt, saved.replace("\"step\":10,", "\"step\":15,")).unwrap();
    let r = reason(0.04, &mut model(&[]));
    assert!(r.ends_with("diagnostics.csv ends at step 10"), "{r}");
    assert!(r.contains("is at step 15"), "{r}");
    let r = reason(0.02, &mut model(&[]));
    assert!(
        r.contains("beyond the end of the run: t_end = 0.02 is 10 steps"),
        "{r}"
    );
    assert!(motile_models::driver::check_resumable(&model(&[]), &into(d, 0.02)).is_err());
    std::fs::write(&ckpt, &saved).unwrap();

    let bad_rows = [
        (3, "1,0.002,1,2", "line 3: 4 columns, the header has 12"),
        (3, "2,0.004,1,2,3,4,5,6,7,8,9,10,11", "line 3: 13 columns"),
        (
            3,
            "2,0.004,x,2,3,4,5,6,7,8,9,10",
            "line 3: not a diagnostics row",
        ),
        (
            4,
            "5,0.01,1,2,3,4,5,6,7,8,9,10",
            "line 4: step 5, expected 3",
        ),
    ];
    for (line, row, needle) in bad_rows {
        let mut lines: Vec<&str> = table.lines().collect();
        lines[line - 1] = row;
        std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
        let r = reason(0.04, &mut model(&[]));
        assert!(r.contains(&format!("diagnostics.csv {needle}")), "{r}");
    }
    std::fs::write(&csv, "").unwrap();
    assert!(reason(0.04, &mut model(&[])).contains("line 1: no header"));
    std::fs::write(&csv, table.replace("rate_u_l2", "rate")).unwrap();
    assert!(reason(0.04, &mut model(&[])).contains("line 1: header 'step,time,rate,"));
    // Another τ: the checkpoint's fingerprint says so, naming the file; an older checkpoint,
    // without a fingerprint, is refused by the times of the rows (not step · τ).
    std::fs::write(&csv, &table).unwrap();
    let r = reason(0.04, &mut model(&["time.tau=1e-3"]));
    assert!(
        r.contains("checkpoint.json: the checkpoint was saved with other parameters: time.tau = 0.002 there, 0.001 in this model"),
        "{r}"
    );
    let mut old: serde_json::Value = serde_json::from_str(&saved).unwrap();
    old.as_object_mut().unwrap().remove("fingerprint");
    std::fs::write(&ckpt, old.to_string()).unwrap();
    let r = reason(0.04, &mut model(&["time.tau=1e-3"]));
    assert!(
        r.contains("line 2: time 0.002 is not step 1 × τ = 0.001"),
        "{r}"
    );
    // A checkpoint of another model.
    std::fs::write(
        &ckpt,
        saved.replace("\"model\":\"schnakenberg\"", "\"model\":\"decay\""),
    )
    .unwrap();
    let r = reason(0.04, &mut model(&[]));
    assert!(
        r.contains("the checkpoint is of model 'decay', not 'schnakenberg'"),
        "{r}"
    );
    std::fs::write(&ckpt, &saved).unwrap();
    // Nothing was changed by the refusals: the run still resumes.
    std::fs::write(&csv, &table).unwrap();
    let check = motile_models::driver::check_resumable(&model(&[]), &into(d, 0.04));
    assert_eq!(check.unwrap(), 10);
    assert_eq!(
        resume(&mut model(&[]), &into(d, 0.04), &mut |_| {})
            .unwrap()
            .steps,
        20
    );
}

/// `resume` continues the run's output cadence only: the `.pvd` lists the fields of the steps
/// before the checkpoint, and another `output_every` (or none) is refused, naming the `.pvd`,
/// the steps it lists and those the new cadence would have written; a `.pvd` that has gone is
/// an error naming it. Nothing is changed by a refusal: the run then resumes at its cadence.
#[test]
fn resume_refuses_another_output_cadence() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let every = |output_every: usize, t_end: f64| RunOptions {
        output_every,
        ..into(d, t_end)
    };
    run(&mut model(&[]), &every(5, 0.024), &mut |_| {}).unwrap();
    let pvd = d.join("schnakenberg.pvd");
    let listed = std::fs::read_to_string(&pvd).unwrap();
    let reason = |options: &RunOptions| match resume(&mut model(&[]), options, &mut |_| {}) {
        Err(ModelError::Checkpoint { reason }) => reason,
        other => panic!("{:?}", other.map(|r| r.steps)),
    };
    let r = reason(&every(2, 0.04));
    assert!(
        r.contains(
            "schnakenberg.pvd lists fields written before the checkpoint (step 12) at steps \
             0, 5, 10, but this configuration writes them every 2 steps (steps 0, 2, 4, 6, …): \
             another output cadence"
        ),
        "{r}"
    );
    assert!(
        r.ends_with("(entry 2 is step 5 in the file, step 2 by the configuration)"),
        "{r}"
    );
    let r = reason(&every(0, 0.04));
    assert!(
        r.contains("at steps 0, 5, 10, but this configuration writes none"),
        "{r}"
    );
    assert!(
        r.ends_with("(entry 1 is step 0 in the file, none by the configuration)"),
        "{r}"
    );
    assert!(motile_models::driver::check_resumable(&model(&[]), &every(10, 0.04)).is_err());
    std::fs::remove_file(&pvd).unwrap();
    match resume(&mut model(&[]), &every(5, 0.04), &mut |_| {}) {
        Err(ModelError::Mesh(e)) => assert!(e.to_string().contains("schnakenberg.pvd"), "{e}"),
        other => panic!("{:?}", other.map(|r| r.steps)),
    }
    std::fs::write(&pvd, &listed).unwrap();
    let report = resume(&mut model(&[]), &every(5, 0.04), &mut |_| {}).unwrap();
    assert_eq!(report.steps, 20);
    // A run without field output has no `.pvd`, and resumes without one.
    let quiet = tempfile::tempdir().unwrap();
    run(&mut model(&[]), &into(quiet.path(), 0.02), &mut |_| {}).unwrap();
    assert!(!quiet.path().join("schnakenberg.pvd").exists());
    let report = resume(&mut model(&[]), &into(quiet.path(), 0.04), &mut |_| {}).unwrap();
    assert_eq!(report.steps, 20);
}

/// `series` and `last` leave out rows without the column instead of indexing out of bounds.
#[test]
fn report_series_tolerates_short_rows() {
    let report = RunReport {
        steps: 2,
        wall_s: 0.0,
        names: vec!["a", "b"],
        history: vec![(1, 0.1, vec![1.0, 2.0]), (2, 0.2, vec![3.0])],
        summary: serde_json::Value::Null,
    };
    assert_eq!(report.series("b"), Some(vec![(0.1, 2.0)]));
    assert_eq!(report.series("a"), Some(vec![(0.1, 1.0), (0.2, 3.0)]));
    assert_eq!(report.last("b"), None);
    assert_eq!(report.last("c"), None);
}

/// A resumed configuration may change only the end (and checkpoint cadence, plots); the first
/// other difference is named with both values.
#[test]
fn resume_compares_configurations() {
    let given = "model = \"schnakenberg\"\n[mesh]\nrefine = 1\n[time]\ntau = 2e-3\nt_end = 0.02\n";
    let given = parse_document(given, None).unwrap();
    let origin = Path::new("run/config.toml");
    // A run's config.toml is its resolved configuration; a document lacking keys is not one.
    let e = check_resume(
        "schnakenberg",
        given.clone(),
        origin,
        &prepare("schnakenberg", given.clone(), None)
            .unwrap()
            .resolved,
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "run/config.toml is not the complete configuration of a run: it has no mesh.kind (a \
         run's config.toml lists every key; was it truncated?)"
    );
    let saved = prepare("schnakenberg", given, None).unwrap().resolved;
    let saved = parse_document(&saved, None).unwrap();
    // The changes go over the saved run, as `motile run --resume` applies them.
    let resolved = |sets: &[&str]| {
        let mut changes = toml::Table::new();
        for s in sets {
            apply_override(&mut changes, s).unwrap();
        }
        let mut doc = saved.clone();
        merge(&mut doc, changes);
        prepare("schnakenberg", doc, None).unwrap().resolved
    };
    for ok in [
        &[][..],
        &["time.t_end=1"][..],
        &[
            "time.steps=7",
            "output.checkpoint_every=3",
            "output.plot=false",
        ][..],
    ] {
        check_resume("schnakenberg", saved.clone(), origin, &resolved(ok)).unwrap();
    }
    for (sets, message) in [
        (
            &["time.tau=1e-3"][..],
            "cannot resume with another time.tau: 0.002 in run/config.toml, 0.001 now \
             (a resumed run may change only time.t_end, time.steps, output.checkpoint_every, \
             output.plot)",
        ),
        (
            &["time.scheme=cnab"][..],
            "another time.scheme: \"sbdf2\" in",
        ),
        (
            &["mesh.kind=rectangle"][..],
            "another mesh.kind: \"disk\" in",
        ),
        (&["output.format=ascii"][..], "another output.format"),
        (
            &["initial.seed=2"][..],
            "another initial.seed: 1 in run/config.toml, 2 now",
        ),
    ] {
        let e = check_resume("schnakenberg", saved.clone(), origin, &resolved(sets)).unwrap_err();
        assert!(e.to_string().contains(message), "{e}");
    }
    // The differences themselves: kind first, keys only on one side, ignored sections.
    let a = parse_document("[m]\nkind = \"x\"\na = 1\n[n]\nb = 2\n", None).unwrap();
    let b = parse_document("[m]\nkind = \"y\"\nc = 1\n[n]\nb = 3\nz = 1\n", None).unwrap();
    let (key, old, new) = first_difference(&a, &b, &[]).unwrap();
    assert_eq!(key, "m.kind");
    assert_eq!(
        (old.unwrap().to_string(), new.unwrap().to_string()),
        ("\"x\"".into(), "\"y\"".into())
    );
    let (key, old, new) = first_difference(&a, &b, &["m"]).unwrap();
    assert_eq!(
        (key.as_str(), old.is_some(), new.is_some()),
        ("n.b", true, true)
    );
    let (key, old, _) = first_difference(&a, &b, &["m", "n.b"]).unwrap();
    assert_eq!((key.as_str(), old), ("n.z", None));
    assert!(first_difference(&a, &b, &["m", "n"]).is_none());
    // A kind on one side only comes first too.
    let c = parse_document("[m]\na = 1\n", None).unwrap();
    let d = parse_document("[m]\na = 2\nkind = \"y\"\n", None).unwrap();
    let (key, old, _) = first_difference(&c, &d, &[]).unwrap();
    assert_eq!((key.as_str(), old), ("m.kind", None));
    let (key, _, new) = first_difference(&d, &c, &[]).unwrap();
    assert_eq!((key.as_str(), new), ("m.kind", None));
}

/// A run of zero steps writes the header, the initial fields and a checkpoint that resumes.
#[test]
fn zero_steps_write_a_checkpoint_that_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let opts = |t_end| RunOptions {
        output_every: 1,
        ..into(dir.path(), t_end)
    };
    let report = run(&mut model(&[]), &opts(0.0), &mut |_| {}).unwrap();
    assert_eq!((report.steps, report.history.len()), (0, 0));
    assert_eq!(report.series("rate_u_l2"), Some(Vec::new()));
    assert!(dir.path().join("schnakenberg_000000.vtu").exists());
    assert!(dir.path().join("checkpoint.json").exists());
    let report = resume(&mut model(&[]), &opts(0.006), &mut |_| {}).unwrap();
    assert_eq!(report.steps, 3);
    let whole = tempfile::tempdir().unwrap();
    let opts2 = RunOptions {
        output_every: 1,
        ..into(whole.path(), 0.006)
    };
    run(&mut model(&[]), &opts2, &mut |_| {}).unwrap();
    for f in ["diagnostics.csv", "checkpoint.json", "schnakenberg.pvd"] {
        assert!(
            std::fs::read(dir.path().join(f)).unwrap()
                == std::fs::read(whole.path().join(f)).unwrap(),
            "{f} differs"
        );
    }
}

/// An end that is not a whole number of steps is rounded, and `prepare` says so.
#[test]
fn rounded_ends_are_noted() {
    let warnings = |sets: &[&str]| {
        let mut doc = toml::Table::new();
        for s in ["mesh.refine=1"].iter().chain(sets) {
            apply_override(&mut doc, s).unwrap();
        }
        prepare("schnakenberg", doc, None).unwrap().warnings
    };
    assert_eq!(
        warnings(&["time.tau=0.3", "time.t_end=1"]),
        ["time.t_end = 1 is not a multiple of time.tau = 0.3: the run takes 3 steps, to t = 0.9"]
    );
    assert_eq!(
        warnings(&["time.tau=1", "time.t_end=0.6"]),
        ["time.t_end = 0.6 is not a multiple of time.tau = 1: the run takes 1 step, to t = 1"]
    );
    // A step longer than the run: none is taken (the tolerance is relative to the times, not
    // to τ, under which 10 would pass as a rounding of 0).
    assert_eq!(
        warnings(&["time.tau=1e10", "time.t_end=10"]),
        [
            "time.t_end = 10 is not a multiple of time.tau = 10000000000: the run takes 0 steps, to t = 0"
        ]
    );
    assert!(warnings(&["time.tau=2e-3", "time.t_end=10"]).is_empty());
    // The tolerance is relative: 10⁻¹⁰ of t = 1000 is rounding, not another end.
    assert!(warnings(&["time.tau=0.1", "time.t_end=1000.0000001"]).is_empty());
    assert!(warnings(&["time.tau=1.85e-2", "time.steps=540"]).is_empty());
    assert!(warnings(&["time.t_end=0"]).is_empty());
}

/// `time.steps` may be at most `MAX_STEPS` (10¹², inclusive), and its end must be finite.
#[test]
fn steps_are_bounded_and_end_at_a_finite_time() {
    let prepared = |sets: &[&str]| {
        let mut doc = toml::Table::new();
        for s in ["mesh.refine=1"].iter().chain(sets) {
            apply_override(&mut doc, s).unwrap();
        }
        prepare("schnakenberg", doc, None).map(|_| ())
    };
    let max = motile_models::driver::MAX_STEPS;
    assert!(prepared(&[&format!("time.steps={max}")]).is_ok());
    let key = |sets: &[&str]| match prepared(sets) {
        Err(ModelError::Config(motile_models::config::ConfigError::Invalid { key, .. })) => key,
        other => panic!("{other:?}"),
    };
    assert_eq!(key(&[&format!("time.steps={}", max + 1)]), "time.steps");
    assert_eq!(key(&["time.steps=1000000", "time.tau=1e305"]), "time.steps");
}

/// With `time.steps` given, the resolved `t_end` is `steps · τ`, and a `t_end` set to another
/// time is reported as ignored (it used to be dropped silently, e.g. on resume).
#[test]
fn steps_set_the_end_and_an_ignored_t_end_is_noted() {
    let prepared = |sets: &[&str]| {
        let mut doc = toml::Table::new();
        for s in ["mesh.refine=1", "time.tau=0.5"].iter().chain(sets) {
            apply_override(&mut doc, s).unwrap();
        }
        prepare("schnakenberg", doc, None).unwrap()
    };
    let p = prepared(&["time.steps=3"]);
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    assert_eq!(p.options.t_end, 1.5);
    let doc = parse_document(&p.resolved, None).unwrap();
    assert_eq!(doc["time"]["t_end"].as_float(), Some(1.5));
    assert_eq!(doc["time"]["steps"].as_integer(), Some(3));
    // The same end given both ways is no contradiction.
    assert!(
        prepared(&["time.steps=3", "time.t_end=1.5"])
            .warnings
            .is_empty()
    );
    // No step at all ends the run at 0, whatever τ.
    let p = prepared(&["time.steps=0", "time.t_end=4", "time.tau=1e10"]);
    assert_eq!(
        p.warnings,
        [
            "time.t_end = 4 is ignored: time.steps = 0 ends the run at t = 0 (change time.steps to end elsewhere)"
        ]
    );
    let p = prepared(&["time.steps=3", "time.t_end=4"]);
    assert_eq!(
        p.warnings,
        [
            "time.t_end = 4 is ignored: time.steps = 3 ends the run at t = 1.5 (change time.steps to end elsewhere)"
        ]
    );
    assert_eq!(p.options.t_end, 1.5);
}

/// Time left is never negative or wrapped, even for a step past the announced total.
#[test]
fn seconds_left_does_not_wrap() {
    let p = motile_models::driver::Progress {
        step: 5,
        total_steps: 3,
        time: 5.0,
        t_end: 3.0,
        elapsed_s: 1.0,
        steps_this_run: 5,
    };
    assert_eq!(p.seconds_left(), 0.0);
}

/// Output errors say what was attempted on which path: an output directory under a file
/// cannot be created (it said "cannot write"), a `diagnostics.csv` that is a directory cannot
/// be created as a file.
#[test]
fn output_errors_say_what_was_attempted() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("a_file");
    std::fs::write(&blocker, b"x").unwrap();
    let out = blocker.join("run");
    let err = run(&mut model(&[]), &into(&out, 0.02), &mut |_| {}).unwrap_err();
    assert!(
        matches!(&err, ModelError::Io { action: motile_mesh::IoAction::Create, path, .. } if *path == out),
        "{err:?}"
    );
    assert_eq!(err.to_string(), format!("cannot create {}", out.display()));

    let out = dir.path().join("csv_is_a_dir");
    std::fs::create_dir_all(out.join("diagnostics.csv")).unwrap();
    let err = run(&mut model(&[]), &into(&out, 0.02), &mut |_| {}).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!("cannot create {}", out.join("diagnostics.csv").display())
    );
}

/// A minimal model whose name and diagnostic names are given, for the driver's checks of them.
struct Named {
    mesh: motile_mesh::QuadMesh,
    steps: usize,
    u: Vec<f64>,
    name: &'static str,
    diagnostics: Vec<&'static str>,
}

impl motile_models::Model for Named {
    fn name(&self) -> &'static str {
        self.name
    }
    fn mesh(&self) -> &motile_mesh::QuadMesh {
        &self.mesh
    }
    fn tau(&self) -> f64 {
        0.1
    }
    fn steps_taken(&self) -> usize {
        self.steps
    }
    fn num_dofs(&self) -> usize {
        self.u.len()
    }
    fn step(&mut self) -> Result<(), ModelError> {
        self.steps += 1;
        Ok(())
    }
    fn fields(&self) -> Vec<motile_mesh::io::Field<'_>> {
        vec![motile_mesh::io::Field::point_scalar("u", &self.u)]
    }
    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        self.diagnostics.iter().map(|&n| (n, 1.0)).collect()
    }
    fn save_state(&self) -> motile_models::ModelState {
        motile_models::ModelState {
            model: self.name.into(),
            step: self.steps,
            fingerprint: None,
            vectors: [("u".to_string(), self.u.clone())].into_iter().collect(),
        }
    }
    fn restore_state(&mut self, state: &motile_models::ModelState) -> Result<(), ModelError> {
        self.steps = state.step;
        Ok(())
    }
}

/// A model name that is not a file name, or diagnostic names that would not make a CSV header
/// its own resume can read back (a comma or line break inside a name, an empty or repeated
/// name, `step` or `time`), are refused before anything is written, naming the name; before,
/// such a run wrote a diagnostics.csv that its resume then refused ("3 columns, the header
/// has 4"), or files outside the output directory's top level.
#[test]
fn model_and_diagnostic_names_are_checked_before_a_run() {
    let named = |name, diagnostics: &[&'static str]| Named {
        mesh: motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap(),
        steps: 0,
        u: vec![0.0; 4],
        name,
        diagnostics: diagnostics.to_vec(),
    };
    let dir = tempfile::tempdir().unwrap();
    let options = RunOptions {
        t_end: 0.3,
        output_every: 1,
        ..into(dir.path(), 0.3)
    };
    for (case, (name, diagnostics, needle)) in [
        ("", &["a"][..], "model name"),
        ("sub/dir", &["a"], "\"sub/dir\""),
        ("back\\slash", &["a"], "\"back\\\\slash\""),
        ("ok", &["a,b"], "\"a,b\""),
        ("ok", &["a\nb"], "\"a\\nb\""),
        ("ok", &["quote\"d"], "\"quote\\\"d\""),
        ("ok", &[""], "empty"),
        ("ok", &["a", "a"], "\"a\", is there twice"),
        ("ok", &["time"], "\"time\""),
        ("ok", &["step"], "\"step\""),
    ]
    .into_iter()
    .enumerate()
    {
        let sub = dir.path().join(format!("case{case}"));
        let o = RunOptions {
            out_dir: Some(sub.clone()),
            ..options.clone()
        };
        let e = run(&mut named(name, diagnostics), &o, &mut |_| {})
            .err()
            .unwrap_or_else(|| panic!("{name:?} {diagnostics:?} ran"));
        assert!(
            matches!(e, ModelError::InvalidModel { .. }) && e.to_string().contains(needle),
            "{name:?} {diagnostics:?}: {e}"
        );
        assert!(
            !sub.exists(),
            "{name:?} {diagnostics:?}: wrote {}",
            sub.display()
        );
    }
    // Names that make a valid file and header run and resume.
    let mut m = named("gray-scott", &["u_max", "mass (total)"]);
    run(&mut m, &options, &mut |_| {}).unwrap();
    let report = resume(
        &mut named("gray-scott", &["u_max", "mass (total)"]),
        &RunOptions {
            t_end: 0.5,
            ..options.clone()
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(report.steps, 5);
}

/// A model whose `step` does not advance `steps_taken` by one (a forgotten `self.steps += 1`)
/// made the driver loop forever, writing rows of the same step; one whose diagnostics change
/// their names or number after the header misaligned the CSV. Both are refused at the step.
#[test]
fn a_step_that_does_not_advance_or_changes_the_diagnostics_is_refused() {
    struct Stuck {
        inner: Named,
        advance: usize,
        extra_after: usize,
    }
    impl motile_models::Model for Stuck {
        fn name(&self) -> &'static str {
            self.inner.name()
        }
        fn mesh(&self) -> &motile_mesh::QuadMesh {
            self.inner.mesh()
        }
        fn tau(&self) -> f64 {
            self.inner.tau()
        }
        fn steps_taken(&self) -> usize {
            self.inner.steps
        }
        fn num_dofs(&self) -> usize {
            self.inner.num_dofs()
        }
        fn step(&mut self) -> Result<(), ModelError> {
            self.inner.steps += self.advance;
            Ok(())
        }
        fn fields(&self) -> Vec<motile_mesh::io::Field<'_>> {
            self.inner.fields()
        }
        fn diagnostics(&self) -> Vec<(&'static str, f64)> {
            let mut d = self.inner.diagnostics();
            if self.inner.steps >= self.extra_after {
                d.push(("late", 0.0));
            }
            d
        }
        fn save_state(&self) -> motile_models::ModelState {
            self.inner.save_state()
        }
        fn restore_state(&mut self, s: &motile_models::ModelState) -> Result<(), ModelError> {
            self.inner.restore_state(s)
        }
    }
    let stuck = |advance, extra_after| Stuck {
        inner: Named {
            mesh: motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap(),
            steps: 0,
            u: vec![0.0; 4],
            name: "stuck",
            diagnostics: vec!["a"],
        },
        advance,
        extra_after,
    };
    for (advance, extra_after, needle) in [
        (0, usize::MAX, "from 0 to 0"),
        (2, usize::MAX, "from 0 to 2"),
        (1, 3, "step 3"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let options = into(dir.path(), 1.0);
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let r = run(&mut stuck(advance, extra_after), &options, &mut |_| {});
            let _ = tx.send(r.map(|r| r.steps).map_err(|e| e.to_string()));
        });
        let r = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .unwrap_or_else(|_| panic!("advance {advance}: the run did not end"));
        let e = r.expect_err("the run succeeded");
        assert!(
            e.contains(needle),
            "advance {advance}, extra {extra_after}: {e}"
        );
        let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
        assert!(csv.lines().all(|l| l.split(',').count() == 3), "{csv}");
    }
}

/// A model whose restore_state does not set its step count to the state's continued the run
/// from step 0 after the kept rows (duplicate steps in diagnostics.csv); it is refused.
#[test]
fn resume_refuses_a_restore_that_does_not_restore_the_step() {
    struct Forgetful(Named);
    impl motile_models::Model for Forgetful {
        fn name(&self) -> &'static str {
            self.0.name()
        }
        fn mesh(&self) -> &motile_mesh::QuadMesh {
            self.0.mesh()
        }
        fn tau(&self) -> f64 {
            self.0.tau()
        }
        fn steps_taken(&self) -> usize {
            self.0.steps_taken()
        }
        fn num_dofs(&self) -> usize {
            self.0.num_dofs()
        }
        fn step(&mut self) -> Result<(), ModelError> {
            self.0.step()
        }
        fn fields(&self) -> Vec<motile_mesh::io::Field<'_>> {
            self.0.fields()
        }
        fn diagnostics(&self) -> Vec<(&'static str, f64)> {
            self.0.diagnostics()
        }
        fn save_state(&self) -> motile_models::ModelState {
            self.0.save_state()
        }
        fn restore_state(&mut self, _: &motile_models::ModelState) -> Result<(), ModelError> {
            Ok(())
        }
    }
    let forgetful = || {
        Forgetful(Named {
            mesh: motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap(),
            steps: 0,
            u: vec![0.0; 4],
            name: "forgetful",
            diagnostics: vec!["a"],
        })
    };
    let dir = tempfile::tempdir().unwrap();
    run(&mut forgetful(), &into(dir.path(), 0.3), &mut |_| {}).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
    let e = resume(&mut forgetful(), &into(dir.path(), 0.5), &mut |_| {}).expect_err("resumed");
    assert!(
        matches!(e, ModelError::InvalidModel { .. }) && e.to_string().contains("step 3"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap(),
        csv
    );
}

/// The progress arithmetic: the rate is this process's steps over its wall time, the time left
/// is the steps still to take at that rate; before any time has passed the rate is 0 and the
/// time left infinite (not NaN, also at the end).
#[test]
fn progress_rate_and_time_left() {
    use motile_models::driver::Progress;
    let p = Progress {
        step: 30,
        total_steps: 100,
        time: 0.3,
        t_end: 1.0,
        elapsed_s: 2.0,
        steps_this_run: 10,
    };
    assert_eq!(p.steps_per_second(), 5.0);
    assert_eq!(p.seconds_left(), 14.0);
    assert_eq!(Progress { step: 100, ..p }.seconds_left(), 0.0);
    let start = Progress {
        elapsed_s: 0.0,
        ..p
    };
    assert_eq!(start.steps_per_second(), 0.0);
    assert_eq!(start.seconds_left(), f64::INFINITY);
    assert_eq!(
        Progress { step: 100, ..start }.seconds_left(),
        f64::INFINITY
    );
}

/// `num_steps` rounds `t_end / τ`, accepts up to `MAX_STEPS` steps inclusive, and refuses a
/// non-positive or non-finite τ and a negative or non-finite `t_end`, naming the key.
#[test]
fn num_steps_rounds_and_refuses_by_key() {
    use motile_models::driver::{MAX_STEPS, num_steps};
    assert_eq!(num_steps(1.0, 0.25).unwrap(), 4);
    assert_eq!(num_steps(1.0, 0.3).unwrap(), 3);
    assert_eq!(num_steps(0.0, 0.3).unwrap(), 0);
    assert_eq!(num_steps(MAX_STEPS as f64, 1.0).unwrap(), MAX_STEPS);
    let key = |t_end: f64, tau: f64| match num_steps(t_end, tau) {
        Err(ModelError::Config(motile_models::config::ConfigError::Invalid { key, .. })) => key,
        other => panic!("{t_end} {tau}: {other:?}"),
    };
    assert_eq!(key(MAX_STEPS as f64 + 1.0, 1.0), "time.t_end");
    for tau in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert_eq!(key(1.0, tau), "time.tau", "τ = {tau}");
    }
    for t_end in [-1.0, f64::INFINITY, f64::NAN] {
        assert_eq!(key(t_end, 0.1), "time.t_end", "t_end = {t_end}");
    }
}

/// A run's report and summary give the last row's diagnostics: `RunReport::last` is the final
/// value of `series`, and `summary.json` holds the same numbers.
#[test]
fn report_and_summary_give_the_last_diagnostics() {
    let dir = tempfile::tempdir().unwrap();
    let report = run(&mut model(&[]), &into(dir.path(), 0.01), &mut |_| {}).unwrap();
    let series = report.series("rate_u_l2").unwrap();
    assert_eq!(series.len(), 5);
    let last = report.last("rate_u_l2").unwrap();
    assert_eq!(Some(last), series.last().map(|p| p.1));
    assert!(last > 0.0);
    assert_eq!(report.summary["rate_u_l2"].as_f64(), Some(last));
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(written["rate_u_l2"].as_f64(), Some(last));
    assert_eq!(report.last("no_such_column"), None);
}

/// A `RunFailure` shows and chains its error as the error itself does.
#[test]
fn run_failure_displays_and_chains_its_error() {
    use motile_models::driver::RunFailure;
    let error = || ModelError::Io {
        action: motile_mesh::IoAction::Write,
        path: "out/diagnostics.csv".into(),
        source: std::io::Error::other("disk full"),
    };
    let failure = RunFailure::from(error());
    assert_eq!(failure.to_string(), error().to_string());
    let source = std::error::Error::source(&failure).map(|s| s.to_string());
    assert_eq!(source.as_deref(), Some("disk full"));
}

/// Without field output (`output.every = 0`) a run writes no `.vtu` and no `.pvd`, also when it
/// fails; with `checkpoint_every = 2` a run failing at step 4 leaves the checkpoint of step 2
/// (not of every step, not none), and that checkpoint resumes to the same failure.
#[test]
fn cadences_of_fields_and_checkpoints() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let options = RunOptions {
        output_every: 0,
        checkpoint_every: 2,
        ..into(d, 20.0)
    };
    // γ = 10⁶, τ = 1: the rate overflows at step 4 (see the first test).
    let failing = || model(&["params.gamma=1e6", "time.tau=1"]);
    let err = run(&mut failing(), &options, &mut |_| {}).unwrap_err();
    assert!(
        matches!(err, ModelError::NonFiniteDiagnostic { step: 4, .. }),
        "{err}"
    );
    let names = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        names(d),
        ["checkpoint.json", "diagnostics.csv", "summary.json"]
    );
    let step = |d: &Path| {
        let text = std::fs::read_to_string(d.join("checkpoint.json")).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap()["step"].as_u64()
    };
    assert_eq!(step(d), Some(2));
    // A run that ends, without fields: still none written.
    let whole = tempfile::tempdir().unwrap();
    let options = RunOptions {
        output_every: 0,
        ..into(whole.path(), 0.01)
    };
    run(&mut model(&[]), &options, &mut |_| {}).unwrap();
    assert_eq!(
        names(whole.path()),
        ["checkpoint.json", "diagnostics.csv", "summary.json"]
    );
    assert_eq!(step(whole.path()), Some(5));
}

/// A resumed run reports the steps of this process (`steps_this_run`), not of the whole run,
/// and a checkpoint at the end resumes to the same end with nothing to do.
#[test]
fn resume_counts_the_steps_of_this_process() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(&mut model(&[]), &into(d, 0.02), &mut |_| {}).unwrap();
    let mut seen = Vec::new();
    let report = resume(&mut model(&[]), &into(d, 0.04), &mut |p| {
        seen.push((p.step, p.steps_this_run, p.total_steps))
    })
    .unwrap();
    assert_eq!(report.steps, 20);
    assert_eq!(seen.first(), Some(&(11, 1, 20)));
    assert_eq!(seen.last(), Some(&(20, 10, 20)));
    // At its end already: resumed to the same end, no step.
    let report = resume(&mut model(&[]), &into(d, 0.04), &mut |_| panic!("no step")).unwrap();
    assert_eq!(report.steps, 20);
}

/// A model whose nodal fields become non-finite at a given step, in one component of a vector
/// field or in a scalar field.
struct Poisoned {
    named: Named,
    w: Vec<motile_mesh::Vector2<f64>>,
    at: usize,
    vector: bool,
}

impl motile_models::Model for Poisoned {
    fn name(&self) -> &'static str {
        self.named.name()
    }
    fn mesh(&self) -> &motile_mesh::QuadMesh {
        self.named.mesh()
    }
    fn tau(&self) -> f64 {
        self.named.tau()
    }
    fn steps_taken(&self) -> usize {
        self.named.steps_taken()
    }
    fn num_dofs(&self) -> usize {
        self.named.num_dofs()
    }
    fn step(&mut self) -> Result<(), ModelError> {
        self.named.step()?;
        if self.named.steps == self.at {
            if self.vector {
                self.w[2].y = f64::NAN;
            } else {
                self.named.u[1] = f64::INFINITY;
            }
        }
        Ok(())
    }
    fn fields(&self) -> Vec<motile_mesh::io::Field<'_>> {
        let mut f = self.named.fields();
        f.push(motile_mesh::io::Field::point_vector("w", &self.w));
        f
    }
    fn diagnostics(&self) -> Vec<(&'static str, f64)> {
        self.named.diagnostics()
    }
    fn save_state(&self) -> motile_models::ModelState {
        self.named.save_state()
    }
    fn restore_state(&mut self, state: &motile_models::ModelState) -> Result<(), ModelError> {
        self.named.restore_state(state)
    }
}

/// A field that becomes NaN or infinite stops the run with an error naming the step, its time
/// and the field — one NaN component of a vector field is enough — before that step's row.
#[test]
fn non_finite_fields_stop_the_run() {
    for (vector, field) in [(false, "u"), (true, "w")] {
        let mut m = Poisoned {
            named: Named {
                mesh: motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap(),
                steps: 0,
                u: vec![0.0; 4],
                name: "poisoned",
                diagnostics: vec!["a"],
            },
            w: vec![motile_mesh::Vector2::new(1.0, 2.0); 4],
            at: 3,
            vector,
        };
        let dir = tempfile::tempdir().unwrap();
        let err = run(&mut m, &into(dir.path(), 1.0), &mut |_| {}).unwrap_err();
        match err {
            ModelError::NonFiniteField {
                step,
                time,
                field: f,
            } => assert_eq!((step, f.as_str()), (3, field), "t = {time}"),
            other => panic!("{other}"),
        }
        let csv = std::fs::read_to_string(dir.path().join("diagnostics.csv")).unwrap();
        assert_eq!(csv.lines().count(), 3, "{csv}");
    }
}

/// Removing files of an earlier run that the new run must not show: a missing file is no
/// error (it is already gone), any other failure to remove is one, naming the file. A run
/// without field output removes an earlier `.pvd`; a resumed run removes the off-cadence
/// `.vtu` at the checkpoint of a run that ended there.
#[test]
fn stale_outputs_are_removed_and_failures_to_remove_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let no_fields = RunOptions {
        output_every: 0,
        ..into(d, 0.01)
    };
    // A directory where the collection would be cannot be removed as a file.
    std::fs::create_dir(d.join("schnakenberg.pvd")).unwrap();
    let err = run(&mut model(&[]), &no_fields, &mut |_| {}).unwrap_err();
    assert!(
        err.to_string().starts_with("cannot remove ") && err.to_string().contains(".pvd"),
        "{err}"
    );
    std::fs::remove_dir(d.join("schnakenberg.pvd")).unwrap();
    // Every 4 steps to step 10: fields at 0, 4, 8 and 10 (the end, off the cadence).
    let every4 = |t_end| RunOptions {
        output_every: 4,
        ..into(d, t_end)
    };
    run(&mut model(&[]), &every4(0.02), &mut |_| {}).unwrap();
    let off = d.join("schnakenberg_000010.vtu");
    assert!(off.exists());
    // Already gone: resuming past step 10 still works.
    std::fs::remove_file(&off).unwrap();
    resume(&mut model(&[]), &every4(0.03), &mut |_| {}).unwrap();
    assert!(!off.exists());
    // Not removable (a directory of that name): an error naming it.
    run(&mut model(&[]), &every4(0.02), &mut |_| {}).unwrap();
    std::fs::remove_file(&off).unwrap();
    std::fs::create_dir(&off).unwrap();
    let err = resume(&mut model(&[]), &every4(0.03), &mut |_| {}).unwrap_err();
    assert!(
        err.to_string().starts_with("cannot remove ")
            && err.to_string().contains("schnakenberg_000010.vtu"),
        "{err}"
    );
}

/// A relative mesh path in a configuration file is relative to that file (`base`), and the
/// resolved configuration records it as the joined path.
#[test]
fn a_relative_mesh_path_is_relative_to_the_configuration_file() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = motile_mesh::disk(motile_mesh::Point2::origin(), 1.0, 1).unwrap();
    let file = dir.path().join("coarse.vtu");
    motile_mesh::io::write_vtu(&file, &mesh, &[], motile_mesh::io::VtuFormat::Ascii).unwrap();
    let mut doc = toml::Table::new();
    for s in ["mesh.kind=\"file\"", "mesh.path=\"coarse.vtu\""] {
        apply_override(&mut doc, s).unwrap();
    }
    let p = match prepare("schnakenberg", doc.clone(), Some(dir.path())) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(p.model.mesh().num_cells(), mesh.num_cells());
    let resolved = parse_document(&p.resolved, None).unwrap();
    assert_eq!(
        resolved["mesh"]["path"].as_str().map(Path::new),
        Some(file.as_path())
    );
    // Without the base it is relative to the working directory, where there is no such file.
    assert!(prepare("schnakenberg", doc, None).is_err());
}

/// `check_config_file` names the file only for an error that the file alone makes: when the
/// overrides fix the file's error and make another, that one is left to `prepare`.
#[test]
fn a_configuration_file_is_blamed_only_for_its_own_error() {
    use motile_models::run::check_config_file;
    let table = |sets: &[&str]| {
        let mut doc = toml::Table::new();
        for s in ["mesh.refine=1"].iter().chain(sets) {
            apply_override(&mut doc, s).unwrap();
        }
        doc
    };
    let origin = Path::new("run.toml");
    let file = table(&["params.d=-1"]);
    // The file's own error, unchanged by the overrides: named with the file.
    let err = check_config_file("schnakenberg", &file, &table(&["params.d=-1"]), origin)
        .map_err(|e| motile_models::chain(&e))
        .unwrap_err();
    assert!(
        err.contains("run.toml") && err.contains("params.d"),
        "{err}"
    );
    // The overrides fix d and break γ: not the file's error.
    let doc = table(&["params.d=5", "params.gamma=-1"]);
    assert!(check_config_file("schnakenberg", &file, &doc, origin).is_ok());
    let err = prepare("schnakenberg", doc, None)
        .err()
        .map(|e| motile_models::chain(&e));
    assert!(
        err.as_deref().is_some_and(|e| e.contains("params.gamma")),
        "{err:?}"
    );
}
