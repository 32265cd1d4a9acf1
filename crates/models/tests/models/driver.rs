//! The driver's contract with any model: the CSV header before the first step, non-finite
//! diagnostics stop the run before their row, zero-step runs, and what `resume` checks.

use std::path::Path;

use motile_models::ModelError;
use motile_models::config::{apply_override, interpret_over};
use motile_models::driver::{RunOptions, run};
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

const HEADER: &str =
    "step,time,rate_u_l2,rate_v_l2,relative_change,relative_change_v,u_min,u_max,v_min,v_max";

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
