//! End-to-end tests of the `motile` binary: output formats, files written, and one-line errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::{Command, Output};

fn motile(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_motile"))
        .args(args)
        .output()
        .unwrap()
}

/// The command succeeds; its standard output as text.
fn text_of(args: &[&str]) -> String {
    let out = motile(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The command succeeds; its standard output parsed as JSON.
fn json_of(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&text_of(args)).unwrap()
}

/// The command fails with status 1 or 2 and exactly one line on stderr, no panic.
fn fails_with_one_line(args: &[&str], needle: &str) {
    let out = motile(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(
        matches!(out.status.code(), Some(1 | 2)),
        "{args:?}: {:?}",
        out.status
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: '{err}' lacks '{needle}'");
}

/// Without `--json`, `motile mesh` prints aligned `key  value` lines: floating-point values as
/// `{:.6e}`, integers and strings as they are.
#[test]
fn mesh_table_shows_numbers_by_kind() {
    let out = motile(&["mesh", "rectangle", "--cells", "2,2"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    for want in [
        "area                 1.000000e0",
        "boundary_edges       8",
        "cells                4",
        "h_max                7.071068e-1",
        "kind                 rectangle",
        "min_jacobian         2.500000e-1",
        "nodes                9",
        "refine               0",
    ] {
        assert!(lines.contains(&want), "{want:?} in\n{text}");
    }
}

#[test]
fn mesh_disk_json_has_the_documented_fields() {
    let v = json_of(&["mesh", "disk", "--refine", "5", "--json"]);
    assert_eq!(v["cells"], 5120);
    assert_eq!(v["nodes"], 5185);
    assert_eq!(v["boundary_edges"], 128);
    for key in [
        "area",
        "perimeter",
        "h_max",
        "h_min",
        "min_jacobian",
        "boundary_normal_rms_error",
    ] {
        assert!(v[key].is_f64(), "{key}");
    }
    assert!((v["h_max"].as_f64().unwrap() - 0.055126).abs() < 5e-7);
    assert!((v["boundary_normal_rms_error"].as_f64().unwrap() - 0.014172).abs() < 5e-7);
}

#[test]
fn mesh_written_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("disk.vtu");
    let f = file.to_str().unwrap();
    assert!(
        motile(&[
            "mesh", "disk", "--refine", "3", "--radius", "2", "--center", "-1,0.5", "--out", f
        ])
        .status
        .success()
    );
    let v = json_of(&["mesh", "info", f, "--json"]);
    assert_eq!(v["cells"], 320);
    assert!((v["centroid"][0].as_f64().unwrap() + 1.0).abs() < 1e-12);
    assert!(v.get("written").is_none());
    // The JSON names the file written, as the table does.
    let args = ["mesh", "disk", "--refine", "1", "--out", f];
    let v = json_of(&[&args[..], &["--json"]].concat());
    assert_eq!(v["written"], f);
    let table = motile(&args);
    let text = String::from_utf8_lossy(&table.stdout);
    let last = text.lines().last().unwrap();
    assert!(
        last.starts_with("written ") && last.ends_with(&format!("  {f}")),
        "{text}"
    );
}

/// When writing to standard error fails (here `/dev/full`: every write is ENOSPC), warnings
/// and errors are dropped rather than panicking: a failing command exits with status 1 (the
/// panic of `eprintln!` was status 101), and a warning does not fail a run. (A closed stderr,
/// `2>&-`, never failed: the standard library ignores EBADF there.)
#[cfg(target_os = "linux")]
#[test]
fn a_failing_stderr_does_not_panic() {
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let with_full_stderr = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_motile"))
            .args(args)
            .stderr(full())
            .output()
            .unwrap()
    };
    let out = with_full_stderr(&["mesh", "disk", "--refine", "40"]);
    assert_eq!(out.status.code(), Some(1));
    let out = with_full_stderr(&["mesh", "disk", "--refine", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let out = with_full_stderr(&[
        "run",
        "schnakenberg",
        "--set",
        "mesh.refine=1",
        "--set",
        "time.tau=0.3",
        "--set",
        "time.t_end=1",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["steps"], 3);
}

/// `motile` without a command prints the whole help on standard error, as a usage error
/// (status 2), not a one-line error.
#[test]
fn no_command_prints_the_help_as_a_usage_error() {
    let out = motile(&[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let help = String::from_utf8_lossy(&out.stderr);
    assert!(
        help.contains("Usage: motile <COMMAND>") && help.contains("Commands:"),
        "{help}"
    );
    for command in ["mesh", "run", "presets", "bench", "dispersion"] {
        assert!(
            help.contains(&format!("\n  {command} ")),
            "{command}: {help}"
        );
    }
}

/// A standard output that fails other than by a closed pipe (here `/dev/full`: ENOSPC) is an
/// error naming it, status 1; only a closed pipe (`motile … | head`) ends quietly.
#[cfg(target_os = "linux")]
#[test]
fn a_failing_stdout_is_an_error() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_motile"))
        .args(["presets"])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "error: cannot write to standard output: No space left on device (os error 28)"
    );
}

/// A rectangle too large for memory is refused before anything is allocated, with the limit:
/// the machine's available memory (`MemAvailable`, in KiB in `/proc/meminfo`), at most 16 GiB.
/// (This assumes at least 1 GiB available where the tests run.)
#[test]
fn huge_rectangles_are_refused_with_the_memory_limit() {
    let out = motile(&[
        "mesh",
        "rectangle",
        "--cells",
        "100000,100000",
        "--refine",
        "3",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    let prefix = "error: a 100000x100000 rectangle refined 3 times needs about \
                  256000000000000 bytes, more than the limit of ";
    let limit: u128 = err
        .trim_end()
        .strip_prefix(prefix)
        .and_then(|r| r.strip_suffix(" bytes"))
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    assert!((1 << 30..=16 << 30).contains(&limit), "{limit}");
}

#[test]
fn bad_arguments_give_one_line() {
    fails_with_one_line(&["mesh", "disk", "--refine", "-1"], "must not be negative");
    fails_with_one_line(&["mesh", "disk", "--refine", "40"], "bytes");
    fails_with_one_line(&["mesh", "disk", "--radius", "-1"], "radius");
    fails_with_one_line(&["mesh", "rectangle", "--cells", "0,4"], "cell");
    // The refusal names the limit, as the disk's does (a fixed estimate, not what is free).
    fails_with_one_line(
        &["mesh", "rectangle", "--cells", "100000,100000"],
        "error: a 100000x100000 rectangle refined 0 times needs about 4000000000000 bytes, more \
         than the limit of ",
    );
    fails_with_one_line(&["mesh", "info", "/no/such/file.vtu"], "file.vtu");
    fails_with_one_line(&["mesh", "disk", "--bogus"], "bogus");
    // An unwritable output is named as given, not by the temporary name written first.
    fails_with_one_line(
        &[
            "mesh",
            "disk",
            "--refine",
            "0",
            "--out",
            "/no/such/dir/x.vtu",
        ],
        "error: cannot create /no/such/dir/x.vtu: No such file or directory",
    );
    fails_with_one_line(
        &["run", "nosuchmodel"],
        "error: invalid value 'nosuchmodel' for '<MODEL>' [possible values: schnakenberg, \
         biochemical]",
    );
    fails_with_one_line(
        &["run", "schnakenberg", "--set", "params.d=-1", "--quiet"],
        "error: invalid value for params.d: diffusivity must be positive, got -1",
    );
    fails_with_one_line(
        &["run", "schnakenberg", "--set", "params.nope=1", "--quiet"],
        "nope",
    );
    // A malformed literal is an error naming the --set, not a string.
    fails_with_one_line(
        &["run", "schnakenberg", "--set", "params.d=[1,", "--quiet"],
        "error: invalid override 'params.d=[1,': not a TOML value: unclosed array, expected `]`",
    );
    // Keys of the tagged [mesh] section and solver parameters are named in full.
    fails_with_one_line(
        &["run", "schnakenberg", "--set", "mesh.refine=-1", "--quiet"],
        "error: invalid configuration: invalid value: integer `-1`, expected a whole number from 0 to 4294967295 in `mesh.refine`",
    );
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--set",
            "numerics.solver.params.rel_tol=-1",
            "--quiet",
        ],
        "error: invalid value for numerics.solver.params.rel_tol: must be finite and \
         non-negative, got -1",
    );
    // An unknown preset is a usage error (status 2) listing the presets.
    let args = ["run", "schnakenberg", "--preset", "nosuch"];
    fails_with_one_line(
        &args,
        "error: invalid value 'nosuch' for '--preset <PRESET>' [possible values: ",
    );
    assert_eq!(motile(&args).status.code(), Some(2));
    // A seed beyond TOML's integers says the range (not "invalid type: string, expected u64").
    fails_with_one_line(
        &[
            "run",
            "biochemical",
            "--set",
            "initial.kind=half_disk",
            "--set",
            "initial.seed=18446744073709551615",
            "--quiet",
        ],
        "error: invalid configuration: seed 18446744073709551615 is too large: a seed is an \
         integer from 0 to 9223372036854775807 (2^63 - 1, the largest TOML integer) in \
         `initial.seed`",
    );
    // A missing initial-data file is named once.
    let args = [
        "run",
        "schnakenberg",
        "--initial",
        "/no/such/u.vtu",
        "--quiet",
    ];
    fails_with_one_line(&args, "u.vtu");
    let err = String::from_utf8_lossy(&motile(&args).stderr).into_owned();
    assert_eq!(err.matches("u.vtu").count(), 1, "{err}");
    fails_with_one_line(&["bench", "schnakenberg", "--steps", "0"], "at least 1");
    fails_with_one_line(&["bench", "assembly", "--repeats", "0"], "at least 1");
    // A solver filter that selects nothing lists the solvers.
    fails_with_one_line(
        &["bench", "solvers", "--only", "nosuch"],
        "matches no solver (solvers: cg+jacobi,",
    );
}

/// `motile mesh info` lists a Gmsh file's physical groups: their names, the cell fields of the
/// quadrangles' groups, and the boundary edges per boundary id (a disk meshed by Gmsh, whose
/// circle "membrane" is group 2).
#[test]
fn mesh_info_lists_the_physical_groups() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("disk.msh");
    std::fs::write(
        &file,
        include_str!("../../../crates/mesh/tests/mesh/data/gmsh_disk_41.msh.txt"),
    )
    .unwrap();
    let v = json_of(&["mesh", "info", file.to_str().unwrap(), "--json"]);
    assert_eq!(v["boundary_edges"], 24);
    assert_eq!(v["boundary_ids"], serde_json::json!({"2": 24}));
    assert_eq!(
        v["physical_names"],
        serde_json::json!([
            {"dim": 1, "tag": 2, "name": "membrane"},
            {"dim": 2, "tag": 1, "name": "cell"}
        ])
    );
    assert_eq!(
        v["cell_fields"],
        serde_json::json!(["gmsh:physical", "gmsh:geometrical"])
    );
    // `--out` writes the groups with the quality fields, and reading that file back keeps
    // them once (the quality fields are not doubled).
    let vtu = dir.path().join("disk.vtu");
    let w = vtu.to_str().unwrap();
    let v = json_of(&["mesh", "info", file.to_str().unwrap(), "--out", w, "--json"]);
    assert_eq!(v["written"], w);
    let again = dir.path().join("again.vtu");
    let a = again.to_str().unwrap();
    assert!(motile(&["mesh", "info", w, "--out", a]).status.success());
    let v = json_of(&["mesh", "info", a, "--json"]);
    assert_eq!(
        v["cell_fields"],
        serde_json::json!([
            "area",
            "diameter",
            "min_jacobian",
            "gmsh:physical",
            "gmsh:geometrical"
        ])
    );
    assert_eq!(v["cells"], 52);
}

/// The warnings of reading a mesh file name the file, in `motile run --mesh` as in
/// `motile mesh info`.
#[test]
fn mesh_file_warnings_name_the_file() {
    // A Gmsh 2.2 file with an unused node and a clockwise quadrangle: two warnings.
    const MSH: &str = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n7\n10 0 0 0\n11 1 0 0\n\
                       12 2 0 0\n13 0 1 0\n14 1 1 0\n15 2 1 0\n99 7 7 0\n$EndNodes\n\
                       $Elements\n4\n1 15 2 0 1 99\n2 1 2 0 1 10 11\n3 3 2 1 1 10 11 14 13\n\
                       4 3 2 1 1 11 14 15 12\n$EndElements\n";
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("two.msh");
    std::fs::write(&file, MSH).unwrap();
    let f = file.to_str().unwrap();
    let info = motile(&["mesh", "info", f]);
    assert!(info.status.success());
    // Its quadrangles are of physical group 1 (no line is of a group, no group is named).
    let v = json_of(&["mesh", "info", f, "--json"]);
    assert_eq!(
        v["cell_fields"],
        serde_json::json!(["gmsh:physical", "gmsh:geometrical"])
    );
    assert_eq!(v["physical_names"], serde_json::json!([]));
    assert_eq!(v["boundary_ids"], serde_json::json!({}));
    let out = dir.path().join("run");
    let run = motile(&[
        "run",
        "schnakenberg",
        "--mesh",
        f,
        "--set",
        "time.steps=0",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(run.status.success(), "{run:?}");
    let canonical = std::fs::canonicalize(&file).unwrap();
    for (err, name) in [(&info.stderr, file), (&run.stderr, canonical)] {
        let err = String::from_utf8_lossy(err);
        let warnings: Vec<&str> = err.lines().collect();
        assert_eq!(
            warnings,
            [
                format!(
                    "warning: {}: 1 node(s) used by no quadrangle dropped",
                    name.display()
                ),
                format!(
                    "warning: {}: 1 clockwise cell(s) reoriented to counter-clockwise: element 4 \
                     (line 19)",
                    name.display()
                ),
            ],
            "{err}"
        );
    }
}

/// Usage errors (clap's) are one line naming what is wrong, with status 2; help and version
/// print normally with status 0.
#[test]
fn usage_errors_name_the_argument() {
    let out = motile(&["run"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "error: the following required arguments were not provided: <MODEL>"
    );
    for (args, needle) in [
        (&["mesh", "disk", "--bogus"][..], "'--bogus'"),
        (&["mesh", "disk", "--refine", "x"][..], "'x'"),
        (&["nosuch"][..], "'nosuch'"),
    ] {
        let out = motile(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        fails_with_one_line(args, needle);
    }
    // An unknown model is a usage error too (clap's, status 2), listing the models, which
    // `run --help` lists as well.
    let out = motile(&["run", "viscous", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "error: invalid value 'viscous' for '<MODEL>' [possible values: schnakenberg, biochemical]"
    );
    let help = String::from_utf8_lossy(&motile(&["run", "--help"]).stdout).into_owned();
    assert!(
        help.contains("[possible values: schnakenberg, biochemical]"),
        "{help}"
    );
    for args in [&["--help"][..], &["run", "--help"][..], &["--version"][..]] {
        let out = motile(args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert!(!out.stdout.is_empty(), "{args:?}");
        assert!(out.stderr.is_empty(), "{args:?}");
    }
    // `motile mesh` has no convert subcommand, and its help does not promise one.
    let help = String::from_utf8_lossy(&motile(&["mesh", "--help"]).stdout).into_owned();
    assert!(
        help.starts_with("Generate meshes (written as .vtu with --out) and inspect mesh files\n"),
        "{help}"
    );
    assert!(!help.contains("convert"), "{help}");
}

/// Output into a closed pipe (`motile presets | head -0`) ends quietly with status 0: no
/// panic, no backtrace.
#[test]
fn closed_stdout_is_not_a_panic() {
    for args in [
        &["presets"][..],
        &["presets", "--json"][..],
        &["mesh", "disk", "--refine", "1"][..],
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = Command::new(env!("CARGO_BIN_EXE_motile"))
            .args(args)
            .stdout(writer)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

#[test]
fn run_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("run");
    let o = out_dir.to_str().unwrap();
    let v = json_of(&[
        "run",
        "schnakenberg",
        "--set",
        "mesh.refine=2",
        "--set",
        "time.t_end=0.2",
        "--set",
        "output.every=50",
        "--out",
        o,
        "--json",
        "--quiet",
    ]);
    for key in [
        "cells",
        "dofs",
        "steps",
        "t_end",
        "tau",
        "u_min",
        "u_max",
        "v_min",
        "v_max",
        "rate_u_l2",
        "relative_change",
        "wall_s",
    ] {
        assert!(!v[key].is_null(), "{key} missing");
    }
    assert_eq!(v["steps"], 100);
    for f in [
        "config.toml",
        "diagnostics.csv",
        "schnakenberg.pvd",
        "schnakenberg_000000.vtu",
        "schnakenberg_000100.vtu",
        "summary.json",
        "rate.png",
        "checkpoint.json",
    ] {
        assert!(out_dir.join(f).exists(), "{f} not written");
    }
    // The written config re-runs to the same result.
    let again = dir.path().join("again");
    let cfg = out_dir.join("config.toml");
    let out2 = motile(&[
        "run",
        "schnakenberg",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(out2.status.success());
    assert_eq!(
        std::fs::read(out_dir.join("diagnostics.csv")).unwrap(),
        std::fs::read(again.join("diagnostics.csv")).unwrap()
    );
    let presets = motile(&["presets"]);
    assert!(String::from_utf8_lossy(&presets.stdout).contains("schnakenberg-table3.1"));
}

/// `bench schnakenberg --json` reports the documented fields; the factor of the r = 3 system
/// holds at least the matrix's lower triangle: 337 diagonal entries, one per edge (656, from
/// Euler's V − E + F = 1 with 320 cells) and two per cell for its diagonals (640).
#[test]
fn bench_schnakenberg_json_has_the_documented_fields() {
    let v = json_of(&[
        "bench",
        "schnakenberg",
        "--refine",
        "3",
        "--steps",
        "20",
        "--json",
    ]);
    assert_eq!(v["steps"], 20);
    assert_eq!(v["dofs"], 674);
    for key in [
        "per_step_s",
        "reaction_s",
        "solve_s",
        "diagnostics_s",
        "factor_stream_s",
        "cholesky_solves_s",
    ] {
        let x = v[key].as_f64().unwrap_or(f64::NAN);
        assert!(x.is_finite() && x > 0.0, "{key}: {x}");
    }
    let entries = v["factor_entries"].as_u64().unwrap();
    assert!(
        (337 + 656 + 640..337 * 338 / 2).contains(&entries),
        "{entries}"
    );
    // One run by default: its time per step is the median.
    assert_eq!(v["repeats"], 1);
    assert_eq!(v["per_step_median_s"], v["per_step_s"]);
    assert!(v["threads"].as_u64().unwrap() >= 1);
}

/// `bench schnakenberg --repeats 3` reports the fastest of three runs, whose final state is the
/// same as a single run's, and a median no faster than it; `--repeats 0` is refused.
#[test]
fn bench_schnakenberg_repeats_report_the_fastest_run() {
    let args = |repeats: &'static str| {
        [
            "bench",
            "schnakenberg",
            "--refine",
            "2",
            "--steps",
            "10",
            "--repeats",
            repeats,
            "--json",
        ]
    };
    let one = json_of(&args("1"));
    let three = json_of(&args("3"));
    assert_eq!(three["repeats"], 3);
    assert_eq!(three["rate_u_l2"], one["rate_u_l2"]);
    let (fast, median) = (
        three["per_step_s"].as_f64().unwrap(),
        three["per_step_median_s"].as_f64().unwrap(),
    );
    assert!(fast > 0.0 && fast <= median, "{fast} {median}");
    // The table says so on its second line.
    let text = text_of(&args("3")[..8]);
    let second = text.lines().nth(1).unwrap_or_default();
    assert!(
        second.starts_with("  fastest of 3 runs; median ") && second.ends_with(" ms per step"),
        "{text}"
    );
    let out = motile(&args("0"));
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("invalid value '0' for '--repeats <REPEATS>': must be at least 1"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Without `--json`, `bench schnakenberg` prints the run, its parts and both references, one
/// line each.
#[test]
fn bench_schnakenberg_table_names_its_parts() {
    let text = text_of(&["bench", "schnakenberg", "--refine", "2", "--steps", "5"]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert!(
        lines[0].starts_with("schnakenberg r = 2 (178 dofs), 5 steps: ")
            && lines[0].ends_with(" ms per step"),
        "{text}"
    );
    assert!(lines[1].starts_with("  per step: reaction "), "{text}");
    assert!(
        lines[2].starts_with("  reference: reading both factors (")
            && lines[2].contains(" entries each) forward and back, one per core: "),
        "{text}"
    );
    assert!(
        lines[3].starts_with("  reference: the two species' Cholesky solves alone, one per core: ")
            && lines[3].ends_with(" ms"),
        "{text}"
    );
}

/// The model benchmarks refuse a `--set` of what they set themselves (the mesh, the steps)
/// or do not use (output), naming the key and the option to use: the output labelled r and
/// the steps by the options, not by what ran. Other keys still apply.
#[test]
fn bench_refuses_the_keys_it_sets() {
    for bench in ["schnakenberg", "biochemical"] {
        for (set, needle) in [
            (
                "mesh.refine=4",
                "error: --set mesh.refine is not allowed: the benchmark runs on the unit disk \
                 refined --refine times (use --refine)",
            ),
            ("mesh.kind=rectangle", "--set mesh.kind is not allowed"),
            (
                "mesh={kind=\"rectangle\"}",
                "--set mesh.kind is not allowed",
            ),
            (
                "time.steps=3",
                "--set time.steps is not allowed: the benchmark takes --steps steps (use --steps)",
            ),
            ("time={t_end=1}", "--set time.t_end is not allowed"),
            (
                "output.every=1",
                "--set output.every is not allowed: the benchmark writes no output",
            ),
        ] {
            fails_with_one_line(
                &[
                    "bench", bench, "--refine", "1", "--steps", "2", "--set", set,
                ],
                needle,
            );
        }
    }
    let v = json_of(&[
        "bench",
        "schnakenberg",
        "--refine",
        "1",
        "--steps",
        "2",
        "--set",
        "numerics.solver.method=lu",
        "--set",
        "time.tau=1e-3",
        "--json",
    ]);
    assert_eq!(
        (v["refine"].as_u64(), v["cells"].as_u64()),
        (Some(1), Some(20))
    );
    assert_eq!(v["steps"], 2);
    assert_eq!(v["solver"], "Lu");
}

/// A blow-up stops at the step whose diagnostics are not finite, before writing its row.
#[test]
fn blow_up_names_the_diagnostic() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let args = [
        "run",
        "schnakenberg",
        "--set",
        "mesh.refine=1",
        "--set",
        "params.gamma=1e6",
        "--set",
        "time.tau=1",
        "--set",
        "time.t_end=20",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ];
    fails_with_one_line(
        &args,
        "non-finite diagnostic rate_u_l2 = inf at step 4 (t = 4)",
    );
    let csv = std::fs::read_to_string(run.join("diagnostics.csv")).unwrap();
    assert!(csv.lines().last().unwrap().starts_with("3,3,"), "{csv}");
    assert!(!csv.contains("inf") && !csv.contains("NaN"), "{csv}");
    // The summary counts the steps completed, as the CSV does, and names the failed one.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert_eq!(summary["steps"], 3);
    assert_eq!(summary["time"], 3.0);
    let error = summary["error"].as_str().unwrap();
    assert!(error.contains("at step 4 (t = 4)"), "{error}");
}

/// With `--json`, a run that fails prints its summary (`"status": "failed"`, the steps
/// completed, the error) on stdout, as `summary.json` holds it, and the one error line on
/// stderr; the exit status is 1. A run resumed with `--json` that fails does the same.
#[test]
fn failed_run_prints_its_summary_with_json() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    let blow_up = [
        "--set",
        "mesh.refine=1",
        "--set",
        "params.gamma=1e6",
        "--set",
        "time.tau=1",
        "--quiet",
        "--json",
        "--out",
        r,
    ];
    let check = |out: &Output, steps: u64| {
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("error: non-finite diagnostic rate_u_l2 = inf at step 4 (t = 4)"),
            "{err}"
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|e| panic!("{e}: '{}'", String::from_utf8_lossy(&out.stdout)));
        assert_eq!(v["status"], "failed");
        assert_eq!(v["steps"], steps);
        assert!(v["error"].as_str().unwrap().contains("at step 4 (t = 4)"));
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap())
                .unwrap();
        let without_wall = |mut v: serde_json::Value| {
            v.as_object_mut().unwrap().remove("wall_s");
            v
        };
        assert_eq!(without_wall(v), without_wall(file));
    };
    let mut args = vec!["run", "schnakenberg", "--set", "time.t_end=20"];
    args.extend_from_slice(&blow_up);
    check(&motile(&args), 3);
    // Resumed from a good checkpoint at step 2, the continued run fails at the same step.
    let mut args = vec!["run", "schnakenberg", "--set", "time.t_end=2"];
    args.extend_from_slice(&blow_up);
    assert!(motile(&args).status.success());
    let out = motile(&[
        "run",
        "schnakenberg",
        "--resume",
        "--set",
        "time.t_end=20",
        "--out",
        r,
        "--quiet",
        "--json",
    ]);
    check(&out, 3);
    // A run refused before it starts has no summary: nothing on stdout.
    let out = motile(&[
        "run",
        "schnakenberg",
        "--set",
        "time.tau=-1",
        "--out",
        r,
        "--quiet",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
}

/// The arguments resuming the run in `dir` (a [`small_run`]) to twice its end, t = 0.04.
fn resume_to_double(dir: &str) -> [&str; 8] {
    [
        "run",
        "schnakenberg",
        "--resume",
        "--out",
        dir,
        "--quiet",
        "--set",
        "time.t_end=0.04",
    ]
}

/// A small Schnakenberg run into `dir`: r = 1 disk, τ = 2·10⁻³, 10 steps, `.vtu` every 5.
fn small_run(dir: &std::path::Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "schnakenberg",
        "--set",
        "mesh.refine=1",
        "--set",
        "time.t_end=0.02",
        "--set",
        "output.every=5",
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    motile(&args)
}

/// Without `--json` a run prints its summary as aligned `key  value` lines (floating-point
/// values as `{:.6e}`, integers and strings as they are) and where its results are; a run whose
/// plot is drawn says nothing on standard error.
#[test]
fn text_summary_and_a_quiet_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    let out = motile(&[
        "run",
        "schnakenberg",
        "--set",
        "mesh.refine=1",
        "--set",
        "time.tau=0.3",
        "--set",
        "time.t_end=0.9",
        "--out",
        r,
    ]);
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(run.join("rate.png").is_file());
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    for want in [
        "cells              20",
        "model              schnakenberg",
        "status             ok",
        "steady_state       {\"u\":1.0,\"v\":0.9}",
        "steps              3",
        "t_end              9.000000e-1",
        "tau                3.000000e-1",
    ] {
        assert!(lines.contains(&want), "{want:?} in\n{text}");
    }
    assert_eq!(lines.last(), Some(&format!("results in {r}").as_str()));
}

/// The checkpoint must match the diagnostics, and a corrupt diagnostics.csv is an error
/// naming the file and line, not a panic.
#[test]
fn resume_checks_the_checkpoint_and_the_diagnostics() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    assert!(small_run(&run, &[]).status.success());
    let r = run.to_str().unwrap();
    let resume = ["run", "schnakenberg", "--resume", "--out", r, "--quiet"];
    let ckpt = run.join("checkpoint.json");
    let saved = std::fs::read_to_string(&ckpt).unwrap();
    assert!(saved.contains("\"step\":10,"));
    std::fs::write(&ckpt, saved.replace("\"step\":10,", "\"step\":15,")).unwrap();
    let mut longer = resume.to_vec();
    longer.extend(["--set", "time.t_end=0.04"]);
    fails_with_one_line(&longer, "is at step 15, but");
    // A refused resume leaves config.toml as it was.
    let cfg = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(cfg.contains("t_end = 0.02"), "{cfg}");
    std::fs::write(&ckpt, saved.replace("\"step\":10,", "\"step\":1000000000,")).unwrap();
    fails_with_one_line(&resume, "beyond the end of the run");
    std::fs::write(&ckpt, &saved).unwrap();
    // A row with a column missing.
    let csv_path = run.join("diagnostics.csv");
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let cut = lines[3].rfind(',').unwrap();
    lines[3].truncate(cut);
    std::fs::write(&csv_path, lines.join("\n") + "\n").unwrap();
    fails_with_one_line(
        &resume,
        "diagnostics.csv line 4: 11 columns, the header has 12",
    );
    // The intact files resume (to the same end: nothing to do, status ok).
    std::fs::write(&csv_path, &csv).unwrap();
    let out = motile(&resume);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read_to_string(&csv_path).unwrap(), csv);
}

/// A resumed run's config.toml must be a complete resolved configuration: an empty or
/// truncated file (which would take the defaults for what it lacks, here the `.vtu` cadence)
/// is refused, naming the file and the first missing key, before anything is written. A file
/// changed since the run but still complete (a number cut short, an edited cadence) passes
/// the comparison with itself; what the run recorded refuses it: the checkpoint's fingerprint
/// a parameter (γ = 29.0 cut to 2), the `.pvd` the output cadence. The original file resumes.
#[test]
fn resume_refuses_an_incomplete_or_edited_config() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    assert!(small_run(&run, &[]).status.success());
    let config = run.join("config.toml");
    let saved = std::fs::read_to_string(&config).unwrap();
    let csv = std::fs::read_to_string(run.join("diagnostics.csv")).unwrap();
    let without_every: String = saved
        .lines()
        .filter(|l| !l.starts_with("every = "))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(without_every, saved);
    let cut = &saved[..saved.find("[params]").unwrap()];
    let resume = resume_to_double(r);
    for (text, key) in [
        ("", "model"),
        (without_every.as_str(), "output.every"),
        (cut, "params.a"),
    ] {
        std::fs::write(&config, text).unwrap();
        fails_with_one_line(
            &resume,
            &format!(
                "error: {} is not the complete configuration of a run: it has no {key} ",
                config.display()
            ),
        );
        assert_eq!(std::fs::read_to_string(&config).unwrap(), text);
        assert_eq!(
            std::fs::read_to_string(run.join("diagnostics.csv")).unwrap(),
            csv
        );
    }
    for (from, to, needle) in [
        (
            "gamma = 29.0\n",
            "gamma = 2\n",
            "the checkpoint was saved with other parameters: params.gamma = 29.0 there, 2.0 in \
             this model",
        ),
        (
            "every = 5\n",
            "every = 1\n",
            "schnakenberg.pvd lists fields written before the checkpoint (step 10) at steps 0, \
             5, but this configuration writes them every 1 steps",
        ),
    ] {
        assert!(saved.contains(from), "{saved}");
        let edited = saved.replace(from, to);
        std::fs::write(&config, &edited).unwrap();
        fails_with_one_line(&resume, needle);
        assert_eq!(std::fs::read_to_string(&config).unwrap(), edited);
        assert_eq!(
            std::fs::read_to_string(run.join("diagnostics.csv")).unwrap(),
            csv
        );
    }
    std::fs::write(&config, &saved).unwrap();
    let out = motile(&resume);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The configuration names a mesh file, not its content: a mesh file changed after the run
/// (here the same cells on a disk of radius 2) gives the same configuration, and the
/// checkpoint's fingerprint refuses it, naming the coordinates; the original file resumes.
#[test]
fn resume_refuses_a_changed_mesh_file() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("disk.vtu");
    let m = mesh.to_str().unwrap();
    let write_disk = |radius: &str| {
        let out = motile(&[
            "mesh", "disk", "--refine", "1", "--radius", radius, "--out", m,
        ]);
        assert!(out.status.success());
    };
    write_disk("1");
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    assert!(small_run(&run, &["--mesh", m]).status.success());
    write_disk("2");
    let resume = resume_to_double(r);
    fails_with_one_line(&resume, "other vertex coordinates");
    // Refused before config.toml is rewritten.
    let cfg = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(cfg.contains("t_end = 0.02"), "{cfg}");
    write_disk("1");
    let out = motile(&resume);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(run.join("diagnostics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 21);
}

/// `--resume` continues only the same configuration: another τ, scheme, mesh, preset or
/// config file is an error naming the key and both values; a new end is accepted, and
/// config.toml is rewritten so that it repeats the whole run.
#[test]
fn resume_refuses_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    assert!(small_run(&run, &[]).status.success());
    let mesh = dir.path().join("disk.vtu");
    assert!(
        motile(&[
            "mesh",
            "disk",
            "--refine",
            "1",
            "--out",
            mesh.to_str().unwrap()
        ])
        .status
        .success()
    );
    let other = dir.path().join("other.toml");
    std::fs::write(&other, "[params]\ngamma = 30\n").unwrap();
    let resume = |extra: &[&str]| {
        let mut args = vec!["run", "schnakenberg", "--resume", "--out", r, "--quiet"];
        args.extend_from_slice(extra);
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    for (extra, needle) in [
        (
            &["--set", "time.tau=1e-3"][..],
            "another time.tau: 0.002 in ",
        ),
        (&["--set", "time.scheme=cnab"][..], "another time.scheme"),
        (&["--set", "output.every=2"][..], "another output.every"),
        (&["--mesh", mesh.to_str().unwrap()][..], "another mesh.kind"),
        (
            &["--preset", "schnakenberg-gamma100"][..],
            "another params.gamma: 29.0 in",
        ),
        (&["--config", other.to_str().unwrap()][..], "30.0 now"),
    ] {
        let args = resume(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with_one_line(&args, needle);
    }
    // Nothing was touched by the refused attempts.
    let csv = std::fs::read_to_string(run.join("diagnostics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 11);
    let cfg = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(cfg.contains("t_end = 0.02"), "{cfg}");
    // A new end (and checkpoint cadence) is fine; config.toml then says so.
    let args = resume(&[
        "--set",
        "time.t_end=0.04",
        "--set",
        "output.checkpoint_every=3",
    ]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = motile(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cfg = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(cfg.contains("t_end = 0.04"), "{cfg}");
    let csv = std::fs::read_to_string(run.join("diagnostics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 21);
    assert!(csv.lines().last().unwrap().starts_with("20,0.04,"));
    // The rewritten config.toml repeats the whole run.
    let again = dir.path().join("again");
    let out = motile(&[
        "run",
        "schnakenberg",
        "--config",
        run.join("config.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "diagnostics.csv",
        "checkpoint.json",
        "schnakenberg_000020.vtu",
    ] {
        assert!(
            std::fs::read(run.join(f)).unwrap() == std::fs::read(again.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // A run whose end is set by time.steps: a new end given either way replaces it, with no
    // warning; t_end and steps given together and disagreeing get one.
    let counted = dir.path().join("counted");
    let c = counted.to_str().unwrap();
    assert!(
        small_run(&counted, &["--set", "time.steps=10"])
            .status
            .success()
    );
    let cfg = std::fs::read_to_string(counted.join("config.toml")).unwrap();
    assert!(
        cfg.contains("t_end = 0.02") && cfg.contains("steps = 10"),
        "{cfg}"
    );
    let resume_counted = |extra: &[&str]| {
        let mut args = vec!["run", "schnakenberg", "--resume", "--out", c, "--quiet"];
        args.extend_from_slice(extra);
        motile(&args)
    };
    let last_row = || {
        let csv = std::fs::read_to_string(counted.join("diagnostics.csv")).unwrap();
        csv.lines().last().unwrap().to_string()
    };
    for (extra, row) in [
        (&["--set", "time.t_end=0.04"][..], "20,0.04,"),
        (&["--set", "time.steps=30"][..], "30,0.06,"),
    ] {
        let out = resume_counted(extra);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        assert!(!err.contains("warning"), "{err}");
        assert!(last_row().starts_with(row), "{}", last_row());
    }
    let out = resume_counted(&["--set", "time.t_end=1", "--set", "time.steps=40"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(
            "warning: time.t_end = 1 is ignored: time.steps = 40 ends the run at t = 0.08"
        ),
        "{err}"
    );
    assert!(last_row().starts_with("40,0.08,"), "{}", last_row());
    // A study preset is not resumed as a whole.
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--preset",
            "schnakenberg-table3.1",
            "--resume",
            "--out",
            r,
        ],
        "--resume does not apply to the study preset",
    );
}

/// A run of zero steps succeeds: initial fields, checkpoint and summary written, the plot
/// skipped with a note; an end that is not a whole number of steps is rounded with a warning.
#[test]
fn zero_steps_and_rounded_ends() {
    let dir = tempfile::tempdir().unwrap();
    for (i, sets) in [
        &["time.tau=1", "time.t_end=0.01"][..],
        &["time.steps=0"][..],
        &["time.t_end=0"][..],
    ]
    .iter()
    .enumerate()
    {
        let run = dir.path().join(format!("z{i}"));
        let mut args = vec![
            "run",
            "schnakenberg",
            "--set",
            "mesh.refine=1",
            "--out",
            run.to_str().unwrap(),
            "--json",
        ];
        for s in *sets {
            args.extend(["--set", s]);
        }
        let out = motile(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{sets:?}: {err}");
        assert!(
            err.contains("rate.png not drawn: the run took no step"),
            "{err}"
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["status"], "ok");
        assert_eq!(v["steps"], 0);
        for f in ["checkpoint.json", "schnakenberg_000000.vtu", "summary.json"] {
            assert!(run.join(f).exists(), "{sets:?}: {f} not written");
        }
        assert!(!run.join("rate.png").exists());
        let csv = std::fs::read_to_string(run.join("diagnostics.csv")).unwrap();
        assert!(csv.starts_with("step,time,rate_u_l2,") && csv.lines().count() == 1);
        // --quiet drops the note (the rounding warning stays).
        args.push("--quiet");
        let err = String::from_utf8_lossy(&motile(&args).stderr).into_owned();
        assert!(!err.contains("note:"), "{err}");
    }
    // The zero-step checkpoint (diagnostics still NaN) resumes.
    let z1 = dir.path().join("z1");
    let out = motile(&[
        "run",
        "schnakenberg",
        "--resume",
        "--out",
        z1.to_str().unwrap(),
        "--set",
        "time.steps=2",
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Rounding: 1 / 0.3 → 3 steps to t = 0.9; 0.6 / 1 → 1 step to t = 1; 0.01 / 1 → none.
    for (tau, t_end, warning) in [
        (
            "0.3",
            "1",
            "time.t_end = 1 is not a multiple of time.tau = 0.3: the run takes 3 steps, to t = 0.9",
        ),
        ("1", "0.6", "the run takes 1 step, to t = 1"),
        ("1", "0.01", "the run takes 0 steps, to t = 0"),
    ] {
        let run = dir.path().join("w");
        let out = motile(&[
            "run",
            "schnakenberg",
            "--set",
            "mesh.refine=1",
            "--set",
            &format!("time.tau={tau}"),
            "--set",
            &format!("time.t_end={t_end}"),
            "--out",
            run.to_str().unwrap(),
            "--quiet",
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("warning: ") && err.contains(warning),
            "{err}"
        );
    }
    // A whole number of steps, or time.steps, warns of nothing.
    let out = small_run(&dir.path().join("exact"), &[]);
    assert!(out.status.success() && out.stderr.is_empty());
}

/// Too many steps are refused naming the key that set the end: `time.steps` when it is
/// given, `time.t_end` otherwise; before anything is written.
#[test]
fn too_many_steps_name_the_key_given() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    for (set, needle) in [
        (
            "time.steps=10000000000000",
            "error: invalid value for time.steps: 10000000000000 steps is too many",
        ),
        (
            "time.t_end=1e13",
            "error: invalid value for time.t_end: t_end / tau = 5000000000000000 steps is too many",
        ),
        // A huge count in scientific notation, not 300 digits.
        (
            "time.t_end=1e300",
            "error: invalid value for time.t_end: t_end / tau = 5e302 steps is too many (at most \
             1000000000000)",
        ),
    ] {
        fails_with_one_line(
            &[
                "run",
                "schnakenberg",
                "--set",
                set,
                "--set",
                "mesh.refine=1",
                "--out",
                r,
                "--quiet",
            ],
            needle,
        );
        assert!(!run.exists(), "{set}: the output directory was created");
    }
    // A τ so large that steps · τ overflows: named as time.steps too.
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--set",
            "time.steps=1000000",
            "--set",
            "time.tau=1e305",
            "--set",
            "mesh.refine=1",
            "--out",
            r,
            "--quiet",
        ],
        "error: invalid value for time.steps: 1000000 steps of time.tau = 1e305 end at t = inf",
    );
}

/// A run's config.toml names its mesh and initial-data files by absolute paths, so
/// `motile run MODEL --config DIR/config.toml` repeats the run (from the same directory or
/// any other).
#[test]
fn config_with_relative_files_repeats_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let run_in = |cwd: &std::path::Path, args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_motile"))
            .current_dir(cwd)
            .args(args)
            .output()
            .unwrap()
    };
    std::fs::create_dir(cwd.join("rel1")).unwrap();
    assert!(
        run_in(
            cwd,
            &["mesh", "disk", "--refine", "1", "--out", "rel1/d1.vtu"]
        )
        .status
        .success()
    );
    let common = [
        "run",
        "schnakenberg",
        "--mesh",
        "rel1/d1.vtu",
        "--set",
        "time.t_end=0.01",
        "--set",
        "output.every=5",
        "--quiet",
    ];
    let mut first = common.to_vec();
    first.extend(["--out", "a"]);
    assert!(run_in(cwd, &first).status.success());
    let mut second = common.to_vec();
    second.extend(["--initial", "a/schnakenberg_000005.vtu", "--out", "b"]);
    let out = run_in(cwd, &second);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cfg = std::fs::read_to_string(cwd.join("b/config.toml")).unwrap();
    let canon = std::fs::canonicalize(cwd).unwrap();
    for f in ["rel1/d1.vtu", "a/schnakenberg_000005.vtu"] {
        let abs = canon.join(f);
        assert!(
            cfg.contains(&format!("path = \"{}\"", abs.display())),
            "{cfg}"
        );
    }
    let elsewhere = tempfile::tempdir().unwrap();
    let config = cwd.join("b/config.toml");
    for (from, out_dir) in [(cwd, cwd.join("c")), (elsewhere.path(), cwd.join("d"))] {
        let out = run_in(
            from,
            &[
                "run",
                "schnakenberg",
                "--config",
                config.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
                "--quiet",
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            std::fs::read(cwd.join("b/diagnostics.csv")).unwrap(),
            std::fs::read(out_dir.join("diagnostics.csv")).unwrap()
        );
    }
}

/// A plot that cannot be written names its file.
#[test]
fn plot_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    std::fs::create_dir_all(run.join("rate.png")).unwrap();
    let out = small_run(&run, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let png = run.join("rate.png");
    // The system's message, not plotters' Debug dump (`ImageError(IoError(Os { code: 21, …`).
    assert_eq!(
        err.trim_end(),
        format!(
            "error: cannot rename the written file to {}: Is a directory (os error 21)",
            png.display()
        )
    );
    // The plot is written to a temporary name first: none is left behind.
    let left: Vec<_> = std::fs::read_dir(&run)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // The run itself completed: with `--json` its summary is printed before the error.
    let out = small_run(&run, &["--json"]);
    assert_eq!(out.status.code(), Some(1));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["status"], "ok");
    assert_eq!(summary["steps"], 10);
    // A drawn plot is a PNG.
    std::fs::remove_dir(&png).unwrap();
    assert!(small_run(&run, &[]).status.success());
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
}

/// The text report of `motile dispersion` on the coarsest square (25 nodes) at γ = 29: the
/// analysis (the numbers of the thesis' §3.2 example), then one row per mode with its label,
/// exact and discrete k², the complex pair or the real root, and the rates, and the growing
/// modes. (The relative differences, at round-off for 2-SBDF, are not compared.)
#[test]
fn dispersion_text_report() {
    let out = motile(&[
        "dispersion",
        "schnakenberg",
        "--domain",
        "square",
        "--refine",
        "1",
        "--modes",
        "6",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    let head = [
        "Schnakenberg a = 0.1, b = 0.9, d = 10, gamma = 29; diffusivities (1, 10)",
        "steady state       (u*, v*) = (1, 0.9)",
        "jacobian           J = [[23.200000, 29.000000], [-52.200000, -29.000000]]",
        "no diffusion       tr J = -5.800000 < 0, det J = 841.000000 > 0: stable yes",
        "with diffusion     d_v J11 + d_u J22 = 203.000000 > 0, (.)² − 4 d_u d_v det J = \
         7569.000000 > 0: unstable yes",
        "turing unstable    yes",
        "band h(k²) < 0     5.800000 < k² < 14.500000",
        "fastest mode       k² = 9.237804, Re λ = 1.658538",
        "mesh               square, refine 1, 16 cells, 25 nodes; tau = 0.002",
        "",
    ];
    assert_eq!(lines[..head.len()], head, "{text}");
    assert!(lines[head.len()].starts_with("mode      label     k² exact         k_h²"));
    let rows = [
        "   0    i=0,j=0     0.000000     0.000000       -2.9000 ± 28.8546i   -2.90000000   \
         -2.91534377   -2.91534377",
        "   1    i=0,j=1     9.869604    10.386642                 1.551464    1.55146368    \
         1.55143612    1.55143612",
        "   2    i=1,j=0     9.869604    10.386642                 1.551464    1.55146368    \
         1.55143612    1.55143612",
        "   3    i=1,j=1    19.739209    20.773284                -4.079974   -4.07997367   \
         -4.08082470   -4.08082470",
        "   4    i=0,j=2    39.478418    48.000000               -27.946846  -27.94684560  \
         -28.03475631  -28.03475631",
        "   5    i=2,j=0    39.478418    48.000000               -27.946846  -27.94684560  \
         -28.03475631  -28.03475631",
    ];
    for (line, want) in lines[head.len() + 1..].iter().zip(rows) {
        let got: String = line.chars().take(want.chars().count()).collect();
        assert_eq!(got, want, "{text}");
        // Two relative differences follow, and no "not settled" mark.
        let rest: Vec<&str> = line[got.len()..].split_whitespace().collect();
        assert_eq!(rest.len(), 2, "{line}");
        assert!(rest.iter().all(|r| r.parse::<f64>().is_ok()), "{line}");
    }
    assert_eq!(
        lines[head.len() + 1 + rows.len()..],
        ["", "growing modes (measured): 1 (i=0,j=1), 2 (i=1,j=0)"],
        "{text}"
    );
}

/// More modes than the mesh has nodes: a warning says how many were computed.
#[test]
fn dispersion_says_how_many_modes() {
    let out = motile(&[
        "dispersion",
        "schnakenberg",
        "--refine",
        "1",
        "--modes",
        "100000",
        "--steps",
        "10",
        "--json",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert_eq!(
        err.trim_end(),
        "warning: --modes 100000: the mesh has 25 nodes, so 25 modes are computed"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["modes"].as_array().unwrap().len(), 25);
}

/// The Table 3.1 study prints aligned columns (tiny runs: r = 1, two steps each).
#[test]
fn study_table_is_aligned() {
    let dir = tempfile::tempdir().unwrap();
    let out = motile(&[
        "run",
        "schnakenberg",
        "--preset",
        "schnakenberg-table3.1",
        "--set",
        "mesh.refine=1",
        "--set",
        "time.steps=2",
        "--out",
        dir.path().to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The thesis' step counts set each run's end: no t_end to ignore, nothing to warn about.
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("warning"), "{err}");
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[1].starts_with("       tau     steps  "), "{text}");
    let rows = &lines[2..9];
    for r in rows {
        assert_eq!(&r[10..20], "         2", "{text}");
    }
    assert!(lines[9].starts_with("written: "), "{text}");
}

/// The Table 3.1 study's swept key, τ, cannot be set (by --set or --config): every run would
/// have the same τ. Nothing is run then.
#[test]
fn study_refuses_its_swept_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let o = out.to_str().unwrap();
    let file = dir.path().join("tau.toml");
    std::fs::write(&file, "[time]\ntau = 0.5\n").unwrap();
    let f = file.to_str().unwrap();
    let study = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "schnakenberg",
            "--preset",
            "schnakenberg-table3.1",
            "--set",
            "mesh.refine=1",
            "--set",
            "time.steps=2",
            "--out",
            o,
            "--quiet",
        ];
        args.extend_from_slice(extra);
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    for extra in [
        &["--set", "time.tau=1e-3"][..],
        &["--set", "time={tau=1e-3}"][..],
        &["--config", f][..],
    ] {
        let args = study(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with_one_line(
            &args,
            "error: time.tau is swept by the study preset 'schnakenberg-table3.1'",
        );
        assert!(!out.exists(), "{extra:?}: a run was made");
    }
}

/// A run of a study that fails is named in the error: its directory and its τ.
#[test]
fn study_names_the_run_that_failed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    // γ = 10⁶ blows up the first run (τ = 2·10⁻²) at its fifth step.
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--preset",
            "schnakenberg-table3.1",
            "--set",
            "mesh.refine=1",
            "--set",
            "params.gamma=1e6",
            "--set",
            "time.steps=20",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        &format!(
            "error: run {} of the study schnakenberg-table3.1 (time.tau=2e-2) failed: assembly \
             failed at step 5 (t = 0.1): ",
            out.join("run_00").display()
        ),
    );
}

/// A study that fails keeps what it did, as a failed run does: `study.json` has the rows of
/// the runs completed, `"status": "failed"` and the failed run (directory, swept values,
/// error), and `--json` prints that object before the error. Here the second run cannot make
/// its directory (a file is in the way); a study that fails in its first run's time loop has
/// no rows; a study that completes has `"status": "ok"`.
#[test]
fn a_failed_study_keeps_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let study = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "run".to_string(),
            "schnakenberg".into(),
            "--preset".into(),
            "schnakenberg-table3.1".into(),
            "--set".into(),
            "mesh.refine=1".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
            "--quiet".into(),
            "--json".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        motile(&args)
    };
    let read = |out: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap()
    };
    let out = dir.path().join("second");
    std::fs::create_dir(&out).unwrap();
    let blocker = out.join("run_01");
    std::fs::write(&blocker, "in the way").unwrap();
    let o = study(&out, &["--set", "time.steps=2"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    let error = format!(
        "cannot create directory {}: it exists and is not a directory",
        blocker.display()
    );
    assert_eq!(
        err.trim_end(),
        format!(
            "error: run {} of the study schnakenberg-table3.1 (time.tau=1.85e-2) failed: {error}",
            blocker.display()
        )
    );
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let saved = read(&out);
    assert_eq!(printed, saved);
    assert_eq!(saved["preset"], "schnakenberg-table3.1");
    assert_eq!(saved["status"], "failed");
    let rows = saved["runs"].as_array().unwrap();
    assert_eq!(rows.len(), 1, "{saved}");
    assert_eq!(rows[0]["dir"], out.join("run_00").to_str().unwrap());
    assert_eq!(rows[0]["tau"], 0.02);
    assert_eq!(rows[0]["steps"], 2);
    assert_eq!(
        saved["failed"],
        serde_json::json!({
            "dir": blocker.to_str().unwrap(),
            "swept": { "time.tau": 0.0185 },
            "error": error,
        })
    );
    // γ = 10⁶ blows up the first run at its fifth step: no row, the run's error.
    let out = dir.path().join("first");
    let o = study(
        &out,
        &["--set", "params.gamma=1e6", "--set", "time.steps=20"],
    );
    assert_eq!(o.status.code(), Some(1));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let saved = read(&out);
    assert_eq!(printed, saved);
    assert_eq!(saved["status"], "failed");
    assert_eq!(saved["runs"], serde_json::json!([]));
    assert_eq!(saved["failed"]["dir"], out.join("run_00").to_str().unwrap());
    assert_eq!(
        saved["failed"]["swept"],
        serde_json::json!({ "time.tau": 0.02 })
    );
    let error = saved["failed"]["error"].as_str().unwrap();
    assert!(
        error.starts_with("assembly failed at step 5 (t = 0.1): "),
        "{error}"
    );
    // Its own summary says the same.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("run_00").join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["status"], "failed");
    assert_eq!(summary["error"], error);
    // A study that completes says so, with every row and no failed run.
    let out = dir.path().join("ok");
    let o = study(&out, &["--set", "time.steps=1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed, read(&out));
    assert_eq!(printed["status"], "ok");
    assert_eq!(printed["runs"].as_array().unwrap().len(), 7);
    assert!(printed.get("failed").is_none());
}

/// `motile dispersion --json` on the r = 3 disk at γ = 29: the documented fields, every mode
/// matched with its exact label, measured at the 2-SBDF rate to round-off, and the growing
/// modes exactly the m = 2 pair.
#[test]
fn dispersion_json_on_the_disk() {
    let v = json_of(&[
        "dispersion",
        "schnakenberg",
        "--refine",
        "3",
        "--modes",
        "8",
        "--json",
    ]);
    for key in [
        "kinetics",
        "steady_state",
        "jacobian",
        "conditions",
        "turing_unstable",
        "band",
        "fastest",
        "domain",
        "nodes",
        "tau",
        "modes",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["turing_unstable"], true);
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 8);
    let labels: Vec<&str> = modes.iter().map(|m| m["label"].as_str().unwrap()).collect();
    assert_eq!(
        labels,
        [
            "m=0,n=0", "m=1,n=1", "m=1,n=1", "m=2,n=1", "m=2,n=1", "m=0,n=1", "m=3,n=1", "m=3,n=1"
        ]
    );
    let mut growing = Vec::new();
    for (i, m) in modes.iter().enumerate() {
        assert_eq!(m["measured"]["settled"], true, "mode {i}");
        let rel = m["rel_diff_sbdf2"].as_f64().unwrap();
        assert!(rel < 1e-8, "mode {i}: {rel}");
        if m["measured"]["rate"].as_f64().unwrap() > 0.0 {
            growing.push(i);
        }
    }
    assert_eq!(growing, [3, 4]);
}

/// Bad dispersion arguments: one line each, no panic, no allocation of a huge trajectory.
#[test]
fn dispersion_bad_arguments() {
    let base = [
        "dispersion",
        "schnakenberg",
        "--refine",
        "1",
        "--modes",
        "2",
    ];
    for (extra, needle) in [
        (&["--tau", "0"][..], "tau"),
        (&["--tau", "1e-300"][..], "too small"),
        (&["--gamma", "-1"][..], "gamma"),
        (&["--d", "nan"][..], "d"),
        (
            &["--steps", "20000000"][..],
            "error: invalid parameter steps = 20000000: must be at most 10^7 (fewer than 40 are \
             taken as 40)",
        ),
        (&["--refine", "7"][..], "refine"),
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        fails_with_one_line(&args, needle);
    }
    // A γ whose Jacobian overflows: the quantity named, without a time step (there is none).
    let args: Vec<&str> = base.iter().chain(&["--gamma", "1e308"]).copied().collect();
    let out = motile(&args);
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "error: non-finite value in steady state or jacobian"
    );
    assert_eq!(out.status.code(), Some(1));
    fails_with_one_line(&["dispersion", "schnakenberg", "--modes", "0"], "--modes");
    // One message for the eigensolver's limit, whatever the refinement (--refine 6 and 7 had
    // two), naming the nodes, the limit and the finest refinement within it.
    for (domain, refine, nodes) in [
        ("disk", "6", "20609"),
        ("disk", "7", "82177"),
        ("square", "6", "16641"),
        ("disk", "200", "more than 10^38"),
    ] {
        fails_with_one_line(
            &[
                "dispersion",
                "schnakenberg",
                "--domain",
                domain,
                "--refine",
                refine,
            ],
            &format!(
                "error: --refine {refine} is too fine for the dense eigensolver: the {domain} \
                 would have {nodes} nodes, its limit is 6000 (use --refine 5 or less)"
            ),
        );
    }
}

/// A τ for which 2-SBDF makes damped modes grow says so on stderr.
#[test]
fn dispersion_warns_when_the_scheme_grows_damped_modes() {
    let out = motile(&[
        "dispersion",
        "schnakenberg",
        "--refine",
        "2",
        "--modes",
        "3",
        "--tau",
        "0.05",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: 2-SBDF grows modes the theory damps (0, 1, 2)"),
        "{err}"
    );
}

/// A NaN or infinite value in `--initial` data is refused when the file is read, naming the
/// file, the field, the value and the line, as a value that is not a number is (it was found
/// only by the first linear solve, as "non-finite value in initial data at index 0").
#[test]
fn initial_data_must_be_finite() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let out = small_run(
        &run,
        &["--set", "output.format=ascii", "--set", "time.t_end=0"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(run.join("schnakenberg_000000.vtu")).unwrap();
    let start = text.find("Name=\"u\"").unwrap();
    let first = start + text[start..].find('\n').unwrap() + 1;
    let line = text[..start].lines().count();
    for bad in ["nan", "inf", "-inf", "abc"] {
        let mut edited = text.clone();
        let value = first + edited[first..].find(|c: char| !c.is_whitespace()).unwrap();
        let end = value + edited[value..].find(char::is_whitespace).unwrap();
        edited.replace_range(value..end, bad);
        let file = dir.path().join(format!("{bad}.vtu"));
        std::fs::write(&file, edited).unwrap();
        let f = file.to_str().unwrap();
        let what = if bad == "abc" {
            "(\"abc\") is not a number".to_string()
        } else {
            "is not finite".to_string()
        };
        fails_with_one_line(
            &[
                "run",
                "schnakenberg",
                "--quiet",
                "--set",
                "mesh.refine=1",
                "--set",
                "time.t_end=0.004",
                "--initial",
                f,
                "--out",
                dir.path().join("e").to_str().unwrap(),
            ],
            &format!(
                "error: invalid initial data: {f}: line {line}: DataArray \"u\": value 0 {what}"
            ),
        );
    }
}

/// `bench solvers` checks its numbers up front, as usage errors naming the option: τ > 0 and
/// finite (τ = 0 benchmarked the mass matrix alone), a finite speed (NaN gave an assembly
/// error that named no option); finite options whose systems overflow are refused by name.
#[test]
fn bench_solvers_checks_its_numbers() {
    let base = ["bench", "solvers", "--refine", "1", "--repeats", "1"];
    for (extra, needle) in [
        (
            &["--tau", "0"][..],
            "error: invalid value '0' for '--tau <TAU>': must be positive and finite",
        ),
        (&["--tau", "-1"][..], "invalid value '-1' for '--tau <TAU>'"),
        (
            &["--tau", "nan"][..],
            "invalid value 'nan' for '--tau <TAU>'",
        ),
        (
            &["--tau", "inf"][..],
            "invalid value 'inf' for '--tau <TAU>'",
        ),
        (
            &["--speed", "nan"][..],
            "error: invalid value 'nan' for '--speed <SPEED>': must be finite",
        ),
        (
            &["--speed", "-inf"][..],
            "invalid value '-inf' for '--speed <SPEED>'",
        ),
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        assert_eq!(motile(&args).status.code(), Some(2), "{args:?}");
        fails_with_one_line(&args, needle);
    }
    let mut args = base.to_vec();
    args.extend(["--tau", "1e308", "--json"]);
    fails_with_one_line(
        &args,
        "error: the system 3M+2tauA is not finite with --tau ",
    );
    // A negative speed turns the other way: a valid benchmark.
    let mut args = base.to_vec();
    args.extend(["--speed", "-100", "--only", "lu", "--json"]);
    let v = json_of(&args);
    assert_eq!(v["speed"], -100.0);
    // A solver's full name selects it alone (`lu` is also in `ilu(0)`); other text, every
    // solver whose name contains it.
    let solvers = |v: &serde_json::Value| -> Vec<String> {
        v["results"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["solver"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(solvers(&v), ["lu"]);
    let mut args = base.to_vec();
    args.extend(["--only", "ilu", "--json"]);
    assert_eq!(
        solvers(&json_of(&args)),
        ["gmres(30)+ilu(0)", "bicgstab+ilu(0)"]
    );
}

/// Each timing `NAME` of a benchmark's JSON: `NAME_s`, a minimum over repeats, is positive and
/// at most `NAME_median_s`.
fn assert_min_at_most_median(v: &serde_json::Value, names: &[&str]) {
    for t in names {
        let (min, med) = (
            v[format!("{t}_s")].as_f64().unwrap(),
            v[format!("{t}_median_s")].as_f64().unwrap(),
        );
        assert!(min > 0.0 && min <= med, "{t}: {v}");
    }
}

/// Relative paths of the mesh and the initial data in a `--config` file are relative to that
/// file, not to the working directory, and `config.toml` records them as absolute paths.
#[test]
fn config_file_paths_are_relative_to_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("cfg");
    std::fs::create_dir(&cfg).unwrap();
    let in_dir = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_motile"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}: {out:?}");
    };
    in_dir(&["mesh", "disk", "--refine", "1", "--out", "cfg/disk.vtu"]);
    in_dir(&[
        "run",
        "schnakenberg",
        "--mesh",
        "cfg/disk.vtu",
        "--set",
        "time.steps=0",
        "--out",
        "first",
        "--quiet",
    ]);
    std::fs::copy(
        dir.path().join("first/schnakenberg_000000.vtu"),
        cfg.join("init.vtu"),
    )
    .unwrap();
    std::fs::write(
        cfg.join("run.toml"),
        "[mesh]\nkind = \"file\"\npath = \"disk.vtu\"\n\
         [initial]\nkind = \"file\"\npath = \"init.vtu\"\n\
         [time]\ntau = 0.1\nsteps = 2\n",
    )
    .unwrap();
    in_dir(&[
        "run",
        "schnakenberg",
        "--config",
        "cfg/run.toml",
        "--out",
        "out",
        "--quiet",
    ]);
    let resolved: toml::Table = std::fs::read_to_string(dir.path().join("out/config.toml"))
        .unwrap()
        .parse()
        .unwrap();
    for (section, file) in [("mesh", "disk.vtu"), ("initial", "init.vtu")] {
        let path = resolved[section]["path"].as_str().unwrap();
        assert!(std::path::Path::new(path).is_absolute(), "{path}");
        assert_eq!(
            std::fs::canonicalize(path).unwrap(),
            std::fs::canonicalize(cfg.join(file)).unwrap()
        );
    }
}

/// `bench biochemical` times the run that `run biochemical` makes with the same refinement and
/// steps: its last diagnostics are that run's, its mean CG iterations the mean of the CSV's
/// column, and the myosin it conserves drifts by round-off only, relative to its total.
#[test]
fn bench_biochemical_reports_the_run_it_times() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let out = motile(&[
        "run",
        "biochemical",
        "--set",
        "mesh.refine=2",
        "--set",
        "time.steps=6",
        "--out",
        run.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(out.status.success(), "{out:?}");
    let csv = std::fs::read_to_string(run.join("diagnostics.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 6);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let v = json_of(&[
        "bench",
        "biochemical",
        "--refine",
        "2",
        "--steps",
        "6",
        "--json",
    ]);
    for key in ["rho_a_min", "rho_a_max", "rate_a_l2"] {
        assert_eq!(v[key].as_f64().unwrap(), rows[5][col(key)], "{key}");
    }
    let it = col("myosin_iterations");
    let mean = rows.iter().map(|r| r[it]).sum::<f64>() / 6.0;
    assert!(mean >= 1.0);
    assert_eq!(v["myosin_cg_iterations_mean"].as_f64().unwrap(), mean);
    let drift = v["myosin_relative_drift"].as_f64().unwrap();
    assert!((0.0..1e-12).contains(&drift), "{drift}");
    // Relative: a million times the myosin drifts by the same fraction (its absolute drift is
    // ~10⁻⁷ there).
    let v = json_of(&[
        "bench",
        "biochemical",
        "--refine",
        "2",
        "--steps",
        "6",
        "--set",
        "initial.rho_m=1e6",
        "--json",
    ]);
    let drift = v["myosin_relative_drift"].as_f64().unwrap();
    assert!((0.0..1e-12).contains(&drift), "{drift}");
}

/// `bench mesh` moves the disk `repeats` times by the nodal velocity `w = Bx₀` of its start,
/// `B = [[0.1, −1], [1, 0.1]]`, so after `k` moves `x = (I + kτB)x₀`: a linear map, which
/// multiplies every cell's Jacobian by `det(I + kτB) = (1 + 0.1kτ)² + (kτ)²`, and the smallest
/// is the fresh disk's (from `mesh disk`) times that. The threads are rayon's
/// (`RAYON_NUM_THREADS`); minima are at most medians.
#[test]
fn bench_mesh_moves_the_disk_it_reports() {
    let fresh = json_of(&["mesh", "disk", "--refine", "2", "--json"]);
    let out = Command::new(env!("CARGO_BIN_EXE_motile"))
        .args([
            "bench",
            "mesh",
            "--refine",
            "3",
            "--move-refine",
            "2",
            "--repeats",
            "3",
            "--json",
        ])
        .env("RAYON_NUM_THREADS", "3")
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (v["cells"].as_u64(), v["move_cells"].as_u64()),
        (Some(320), Some(80))
    );
    assert_eq!(v["threads"], 3);
    let kt: f64 = 3.0 * 1e-3;
    let det = (1.0 + 0.1 * kt) * (1.0 + 0.1 * kt) + kt * kt;
    let want = fresh["min_jacobian"].as_f64().unwrap() * det;
    let got = v["min_jacobian_after_moves"].as_f64().unwrap();
    assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
    assert_min_at_most_median(&v, &["disk_generation", "lagrangian_move", "quality"]);
}

/// `bench assembly` reports its disk and pattern (the r = 2 disk's 89 nodes; nonzeros: one
/// per node, two per edge (168), four per cell for its diagonals (80)), and its three ways of
/// re-assembling M and K agree (or it fails its sanity check).
#[test]
fn bench_assembly_reports_its_pattern() {
    let v = json_of(&[
        "bench",
        "assembly",
        "--refine",
        "2",
        "--repeats",
        "2",
        "--json",
    ]);
    assert_eq!(
        (v["cells"].as_u64(), v["nodes"].as_u64()),
        (Some(80), Some(89))
    );
    assert_eq!(v["nonzeros"], 89 + 2 * 168 + 4 * 80);
    assert_eq!(v["repeats"], 2);
    assert_min_at_most_median(
        &v,
        &[
            "pattern_and_assembly",
            "reassembly",
            "reassembly_generic",
            "reassembly_separate",
        ],
    );
    let p = v["pattern_s"].as_f64().unwrap();
    assert!(
        p > 0.0 && p < v["pattern_and_assembly_s"].as_f64().unwrap(),
        "{v}"
    );
}

/// Every solver of `bench solvers` meets the tolerance it reports (`rel_tol` for the iterative
/// ones, round-off for the direct ones) on both right-hand sides; the warm start from `x(b₀)`
/// for `b₁ = b₀ + O(τ)` takes fewer iterations than the cold one; minima are at most medians.
#[test]
fn bench_solvers_rows_meet_their_tolerance() {
    let v = json_of(&[
        "bench",
        "solvers",
        "--refine",
        "2",
        "--repeats",
        "3",
        "--json",
    ]);
    let tol = v["rel_tol"].as_f64().unwrap();
    assert_eq!(tol, 1e-10);
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 9);
    for r in results {
        assert_eq!(r["status"], "ok", "{r}");
        let direct = ["cholesky", "lu"].contains(&r["solver"].as_str().unwrap());
        let bound = if direct { 1e-14 } else { tol };
        for key in ["rel_residual", "warm_rel_residual"] {
            let res = r[key].as_f64().unwrap();
            assert!(res >= 0.0 && res <= bound, "{key}: {r}");
        }
        let (cold, warm) = (
            r["iterations"].as_u64().unwrap(),
            r["warm_iterations"].as_u64().unwrap(),
        );
        if direct {
            assert_eq!((cold, warm), (0, 0), "{r}");
        } else {
            assert!(warm >= 1 && warm < cold, "{r}");
        }
        assert_min_at_most_median(r, &["update", "solve", "warm_solve"]);
    }
}

/// A solver that fails on its system is a result of `bench solvers`, shown in its row, and the
/// table goes on: at `--speed 1e300` the advection swamps `M + τA` in `M + τ(A + C)` (finite,
/// but numerically the skew part alone), so ILU(0) meets a zero pivot and LU a numerically
/// singular matrix, while the symmetric system's solvers are timed as usual.
#[test]
fn bench_solvers_shows_a_failed_solver_in_its_row() {
    let args = [
        "bench",
        "solvers",
        "--refine",
        "1",
        "--repeats",
        "1",
        "--speed",
        "1e300",
    ];
    let v = json_of(&[&args[..], &["--json"]].concat());
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 9, "{v}");
    for r in results {
        if r["system"] == "3M+2tauA" {
            assert_eq!(r["status"], "ok", "{r}");
            assert!(r["solve_s"].is_f64(), "{r}");
        } else {
            assert_eq!(r["status"], "failed", "{r}");
            assert_eq!(r["stage"], "setup", "{r}");
            assert!(r.get("solve_s").is_none(), "{r}");
        }
    }
    let error = |name: &str| {
        results.iter().find(|r| r["solver"] == name).unwrap()["error"]
            .as_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(
        error("gmres(30)+ilu(0)"),
        "zero or missing pivot in row 1 (ilu(0))"
    );
    let lu = error("lu");
    assert!(
        lu.starts_with("matrix is numerically singular (lu): "),
        "{lu}"
    );
    let out = motile(&args);
    assert!(out.status.success(), "{out:?}");
    assert!(out.stderr.is_empty(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 12, "{text}");
    assert_eq!(
        lines[8],
        "gmres(30)+ilu(0)   M+tau(A+C)  failed (setup): zero or missing pivot in row 1 (ilu(0))"
    );
    assert_eq!(
        lines[10],
        format!("lu                 M+tau(A+C)  failed (setup): {lu}")
    );
    assert!(lines[11].starts_with("threads: "), "{text}");
}

/// I/O errors say what was attempted: a missing diagnostics.csv of a resumed run cannot be
/// *read* (it said "cannot write"), an --out that is a file is not a directory (it said
/// "cannot create x.txt: File exists"), and a mesh file cannot be renamed or written.
#[test]
fn io_errors_say_what_was_attempted() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    assert!(small_run(&run, &[]).status.success());
    let csv = run.join("diagnostics.csv");
    std::fs::remove_file(&csv).unwrap();
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--resume",
            "--out",
            run.to_str().unwrap(),
            "--quiet",
            "--set",
            "time.t_end=0.04",
        ],
        &format!(
            "error: cannot read {}: No such file or directory",
            csv.display()
        ),
    );
    let file = dir.path().join("x.txt");
    std::fs::write(&file, "text").unwrap();
    let out = small_run(&file, &[]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.trim_end(),
        format!(
            "error: cannot create directory {}: it exists and is not a directory",
            file.display()
        )
    );
    // A study's runs go below --out, here below a file.
    let study = [
        "run",
        "schnakenberg",
        "--preset",
        "schnakenberg-table3.1",
        "--set",
        "mesh.refine=1",
        "--set",
        "time.steps=1",
        "--out",
        file.to_str().unwrap(),
        "--quiet",
    ];
    fails_with_one_line(
        &study,
        &format!(
            "error: run {run} of the study schnakenberg-table3.1 (time.tau=2e-2) failed: cannot \
             create directory {run}: {} exists and is not a directory",
            file.display(),
            run = file.join("run_00").display(),
        ),
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "text");
    // The mesh crate's files say it too (they all said "cannot access"): a mesh written over a
    // directory cannot be renamed there, and a write that fails (here over a file size limit,
    // as on a full disk; SIGXFSZ ignored, so the write returns EFBIG) cannot write the file.
    let taken = dir.path().join("taken.vtu");
    std::fs::create_dir(&taken).unwrap();
    std::fs::write(taken.join("inside"), "x").unwrap();
    let args = [
        "mesh",
        "disk",
        "--refine",
        "0",
        "--out",
        taken.to_str().unwrap(),
    ];
    fails_with_one_line(
        &args,
        &format!(
            "error: cannot rename the written file to {}: Is a directory",
            taken.display()
        ),
    );
    #[cfg(target_os = "linux")]
    {
        let big = dir.path().join("big.vtu");
        let out = Command::new("sh")
            .args([
                "-c",
                "ulimit -f 1 && trap '' XFSZ && exec \"$0\" \"$@\"",
                env!("CARGO_BIN_EXE_motile"),
                "mesh",
                "disk",
                "--refine",
                "4",
                "--out",
                big.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{out:?}");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr).trim_end(),
            format!(
                "error: cannot write {}: File too large (os error 27)",
                big.display()
            )
        );
        assert!(!big.exists());
    }
    // No temporary file is left by the failed writes.
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["run", "taken.vtu", "x.txt"]);
}

/// `mesh … --out` must name a .vtu (any case), checked before the mesh is built: a mesh
/// written as x.txt was refused by `mesh info x.txt`. A directory given as a mesh file is
/// named as one (it was "unknown extension").
#[test]
fn mesh_files_are_checked_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let txt = dir.path().join("x.txt");
    let t = txt.to_str().unwrap();
    for args in [
        &["mesh", "disk", "--refine", "1", "--out", t][..],
        &["mesh", "rectangle", "--out", t][..],
        &[
            "mesh",
            "disk",
            "--refine",
            "1",
            "--out",
            dir.path().to_str().unwrap(),
        ][..],
    ] {
        assert_eq!(motile(args).status.code(), Some(2), "{args:?}");
        fails_with_one_line(
            args,
            "for '--out <FILE.vtu>': the file name must end in .vtu (meshes are written as VTK XML)",
        );
    }
    assert!(!txt.exists());
    // Read: any extension but .vtu and .msh is refused, naming the file.
    fails_with_one_line(
        &["mesh", "info", t],
        &format!("error: {t}: unknown extension (expected .vtu or .msh)"),
    );
    let upper = dir.path().join("X.VTU");
    let u = upper.to_str().unwrap();
    assert!(
        motile(&["mesh", "disk", "--refine", "1", "--out", u])
            .status
            .success()
    );
    assert_eq!(json_of(&["mesh", "info", u, "--json"])["cells"], 20);
    let d = dir.path().to_str().unwrap();
    let is_dir = format!("error: {d}: a directory, not a mesh file");
    fails_with_one_line(&["mesh", "info", d], &is_dir);
    let out = dir.path().join("run");
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--mesh",
            d,
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        &is_dir,
    );
}

/// Type and value errors of a --config file name the file, as its parse errors do; an error
/// of a --set over a valid file does not, and a --set may mend a value of the file.
#[test]
fn config_file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = out.to_str().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let run = |file: &str, sets: &[&str]| {
        let mut args = vec![
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o,
            "--config",
            file,
        ];
        for s in sets {
            args.extend(["--set", s]);
        }
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    for (name, text, message) in [
        (
            "value.toml",
            "[params]\nd = -1\n",
            "invalid value for params.d: diffusivity must be positive, got -1",
        ),
        (
            "type.toml",
            "[params]\nd = \"x\"\n",
            "invalid type: string \"x\", expected a number in `params.d`",
        ),
        (
            "kind.toml",
            "[mesh]\nkind = 3\n",
            "invalid type: integer `3`, expected one of `disk`, `rectangle`, `file` in `mesh.kind`",
        ),
        (
            "model.toml",
            "model = \"biochemical\"\n",
            "invalid value for model: the configuration is for 'biochemical', not 'schnakenberg'",
        ),
        // A model that is not a name was ignored (the run went on as schnakenberg).
        (
            "model3.toml",
            "model = 3\n[mesh]\nrefine = 0\n[time]\nsteps = 0\n",
            "invalid type: integer `3`, expected the model's name (a string: \"schnakenberg\") \
             in `model`",
        ),
    ] {
        let f = write(name, text);
        let args = run(&f, &[]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with_one_line(
            &args,
            &format!("error: invalid configuration {f}: {message}"),
        );
    }
    let ok = write("ok.toml", "[mesh]\nrefine = 1\n[time]\nt_end = 0\n");
    let args = run(&ok, &["model=true"]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    fails_with_one_line(
        &args,
        "error: invalid configuration: invalid type: boolean `true`, expected the model's name \
         (a string: \"schnakenberg\") in `model`",
    );
    let args = run(&ok, &["params.d=-1"]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    fails_with_one_line(
        &args,
        "error: invalid value for params.d: diffusivity must be positive, got -1",
    );
    let bad = dir.path().join("value.toml");
    let args = run(
        bad.to_str().unwrap(),
        &["params.d=10", "mesh.refine=1", "time.t_end=0"],
    );
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = motile(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Huge and tiny numbers are shown in scientific notation in messages and table headers
/// (`1e300`, not 301 digits; `1e-300`, not 300 zeros); JSON prints them as they are.
#[test]
fn huge_and_tiny_numbers_are_short() {
    for (radius, shown) in [
        ("1e300", "1e300"),
        ("1e-300", "1e-300"),
        ("-2.5e20", "-2.5e20"),
    ] {
        fails_with_one_line(
            &["mesh", "disk", "--refine", "1", "--radius", radius],
            &format!(
                "error: invalid parameter radius: must be positive and finite (and so its \
                 square), got {shown}"
            ),
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("run");
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o.to_str().unwrap(),
            "--set",
            "params.d=-1e300",
        ],
        "error: invalid value for params.d: diffusivity must be positive, got -1e300",
    );
    let bench = [
        "bench",
        "solvers",
        "--refine",
        "1",
        "--repeats",
        "1",
        "--only",
        "cholesky",
        "--tau",
        "1e-7",
        "--speed",
        "1e20",
    ];
    let text = text_of(&bench);
    assert!(
        text.starts_with(
            "disk r = 1 (20 cells, 25 dofs, 193 nonzeros), tau = 1e-7, speed = 1e20, rel_tol = 1e-10\n"
        ),
        "{text}"
    );
    let v = json_of(&[&bench[..], &["--json"]].concat());
    assert_eq!(v["speed"], 1e20);
    let text = text_of(&[
        "dispersion",
        "schnakenberg",
        "--refine",
        "1",
        "--modes",
        "2",
        "--steps",
        "40",
        "--a",
        "1e-300",
    ]);
    assert!(
        text.starts_with("Schnakenberg a = 1e-300, b = 0.9, d = 10, gamma = 29;"),
        "{text}"
    );
}

/// A negative number given to a numeric option reaches its value parser, which says what is
/// wrong (clap said `unexpected argument '-1' found`), and every such error is a usage error
/// with status 2 (`mesh disk --refine -1` was 1, `--refine abc` 2).
#[test]
fn negative_numbers_reach_the_value_parser() {
    for (args, message) in [
        (
            &["mesh", "rectangle", "--cells", "-1,1"][..],
            "error: invalid value '-1,1' for '--cells <NX,NY>': '-1' is negative: a cell count \
             must be at least 1",
        ),
        (
            &["mesh", "disk", "--refine", "-1"][..],
            "error: invalid value '-1' for '--refine <REFINE>': must not be negative",
        ),
        (
            &["mesh", "rectangle", "-r", "-2"][..],
            "error: invalid value '-2' for '--refine <REFINE>': must not be negative",
        ),
        (
            &["dispersion", "schnakenberg", "--modes", "-1"][..],
            "error: invalid value '-1' for '--modes <MODES>': must not be negative",
        ),
        (
            &["dispersion", "schnakenberg", "--steps", "-5"][..],
            "error: invalid value '-5' for '--steps <STEPS>': must not be negative",
        ),
        (
            &["bench", "solvers", "--tau", "-1"][..],
            "error: invalid value '-1' for '--tau <TAU>': must be positive and finite",
        ),
        (
            &["bench", "solvers", "--repeats", "-3"][..],
            "error: invalid value '-3' for '--repeats <REPEATS>': must be at least 1",
        ),
        (
            &["bench", "schnakenberg", "--refine", "-1"][..],
            "error: invalid value '-1' for '--refine <REFINE>': must not be negative",
        ),
        (
            &["bench", "biochemical", "--steps", "-1"][..],
            "error: invalid value '-1' for '--steps <STEPS>': must be at least 1",
        ),
        (
            &["mesh", "disk", "--refine", "abc"][..],
            "error: invalid value 'abc' for '--refine <REFINE>': invalid digit found in string",
        ),
        // A minus sign before something that is not all digits is not a negative count.
        (
            &["mesh", "disk", "--refine=-1a"][..],
            "error: invalid value '-1a' for '--refine <REFINE>': invalid digit found in string",
        ),
        (
            &["mesh", "rectangle", "--cells=-0,1"][..],
            "error: invalid value '-0,1' for '--cells <NX,NY>': '-0' is not a cell count",
        ),
        // Either coordinate not finite.
        (
            &["mesh", "disk", "--center", "1,inf"][..],
            "error: invalid value '1,inf' for '--center <X,Y>': '1,inf' is not finite",
        ),
        (
            &["mesh", "disk", "--center=nan,0"][..],
            "error: invalid value 'nan,0' for '--center <X,Y>': 'nan,0' is not finite",
        ),
    ] {
        let out = motile(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr).trim_end(),
            message,
            "{args:?}"
        );
    }
    // Negative values that are valid still are (a centre, a corner, a speed).
    let v = json_of(&[
        "mesh", "disk", "--refine", "0", "--center", "-1,-2", "--json",
    ]);
    assert_eq!(v["center"], serde_json::json!([-1.0, -2.0]));
    let v = json_of(&[
        "mesh",
        "rectangle",
        "--lower",
        "-2,-1",
        "--upper",
        "-1,0",
        "--cells",
        "1,1",
        "--json",
    ]);
    assert_eq!(v["area"], 1.0);
}

/// A section or table given as an array is refused, naming the key: serde would take an array
/// for a table by position (`params = [1, 2, 3, 4]` set a, b, d and gamma; `mesh =
/// ["rectangle"]` made the default rectangle), a silent misreading.
#[test]
fn an_array_is_not_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("run");
    for (model, set, key) in [
        ("schnakenberg", "params=[1, 2, 3, 4]", "params"),
        ("schnakenberg", "params=[1]", "params"),
        ("schnakenberg", "output=[1]", "output"),
        ("schnakenberg", "time=[0.001]", "time"),
        (
            "schnakenberg",
            "numerics.solver.params=[1e-3, 0, 7]",
            "numerics.solver.params",
        ),
        (
            "schnakenberg",
            "numerics.solver.method={gmres=[5]}",
            "numerics.solver.method.gmres",
        ),
        ("schnakenberg", "initial=[\"random\"]", "initial"),
        ("biochemical", "initial=[\"half_disk\"]", "initial"),
        ("biochemical", "mesh=[\"rectangle\"]", "mesh"),
    ] {
        fails_with_one_line(
            &[
                "run",
                model,
                "--quiet",
                "--out",
                o.to_str().unwrap(),
                "--set",
                "time.t_end=0",
                "--set",
                set,
            ],
            &format!(
                "error: invalid configuration: invalid type: an array, expected a table in `{key}`"
            ),
        );
        assert!(!o.exists(), "{set}");
    }
    // In a file, the error names the file.
    let file = dir.path().join("run.toml");
    std::fs::write(&file, "params = [1, 2]\n").unwrap();
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o.to_str().unwrap(),
            "--config",
            file.to_str().unwrap(),
        ],
        &format!(
            "error: invalid configuration {}: invalid type: an array, expected a table in `params`",
            file.display()
        ),
    );
}

/// A new run in the directory of an earlier one that writes no `.pvd` (`output.every = 0`) or
/// draws no plot (`output.plot = false`, or no step) removes the earlier run's: they showed the
/// earlier run's fields and time series next to the new run's config.toml and summary.
#[test]
fn a_new_run_leaves_no_stale_pvd_or_plot() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let (pvd, png) = (run.join("schnakenberg.pvd"), run.join("rate.png"));
    assert!(small_run(&run, &[]).status.success());
    assert!(pvd.is_file() && png.is_file());
    let out = small_run(
        &run,
        &["--set", "output.every=0", "--set", "output.plot=false"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!pvd.exists() && !png.exists());
    // The earlier run's .vtu files stay (documented), and a run of no step draws nothing.
    assert!(run.join("schnakenberg_000005.vtu").is_file());
    assert!(small_run(&run, &[]).status.success());
    assert!(png.is_file());
    let out = small_run(&run, &["--set", "time.t_end=0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!png.exists());
    assert!(pvd.is_file());
    // A stale plot that cannot be removed (here a directory of that name) is an error naming
    // it, after the run's own files are written.
    std::fs::create_dir(&png).unwrap();
    let out = small_run(&run, &["--set", "output.plot=false"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.trim_end()
            .starts_with(&format!("error: cannot remove {}: ", png.display())),
        "{err}"
    );
    assert!(run.join("summary.json").is_file());
}

/// Times, tolerances and coordinates in warnings and errors are in scientific notation below
/// 1e-4, as the README says of every message: `t = 0.0000000001` and a tolerance of 1e-300
/// with 300 zeros were printed.
#[test]
fn small_numbers_in_messages_are_short() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("run");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o.to_str().unwrap(),
            "--set",
            "mesh.refine=1",
            "--set",
            "time.tau=1e-10",
        ];
        args.extend_from_slice(extra);
        motile(&args)
    };
    let out = run(&["--set", "time.t_end=2.5e-10"]);
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "warning: time.t_end = 2.5e-10 is not a multiple of time.tau = 1e-10: the run takes 3 \
         steps, to t = 3e-10"
    );
    let out = run(&["--set", "time.t_end=2.5e-10", "--set", "time.steps=5"]);
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "warning: time.t_end = 2.5e-10 is ignored: time.steps = 5 ends the run at t = 5e-10 \
         (change time.steps to end elsewhere)"
    );
    // A resumed run cannot end before its checkpoint (at step 5).
    let out = run(&["--resume", "--set", "time.steps=2"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        err.contains(
            "is at step 5 (t = 5e-10), beyond the end of the run: t_end = 2e-10 is 2 steps"
        ),
        "{err}"
    );
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o.to_str().unwrap(),
            "--set",
            "mesh.refine=1",
            "--set",
            "time.tau=1e-10",
            "--set",
            "initial.amplitude=1e308",
        ],
        "error: assembly failed at step 1 (t = 1e-10): ",
    );
    // Initial data on another disk (radius 2): no point within the tolerance.
    let disk = dir.path().join("disk.vtu");
    assert!(
        motile(&[
            "mesh",
            "disk",
            "--refine",
            "1",
            "--out",
            disk.to_str().unwrap()
        ])
        .status
        .success()
    );
    let points = dir.path().join("fields");
    assert!(
        motile(&[
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            points.to_str().unwrap(),
            "--mesh",
            disk.to_str().unwrap(),
            "--set",
            "time.t_end=0",
        ])
        .status
        .success()
    );
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o.to_str().unwrap(),
            "--set",
            "mesh.refine=1",
            "--set",
            "mesh.radius=2",
            "--set",
            "initial.kind=file",
            "--set",
            &format!(
                "initial.path={}",
                points.join("schnakenberg_000000.vtu").display()
            ),
            "--set",
            "initial.tolerance=1e-300",
        ],
        "has no matching point within 1e-300",
    );
}

/// A run whose mesh is accepted by the mesh's own limit (400 bytes a cell: r = 11 on the disk
/// is ~8 GB) but whose matrices, factors and fields would not fit (some 2–4 KiB a cell: ~80 GB
/// at r = 11) is refused at once, naming the key, instead of building the mesh and running out
/// of memory.
#[test]
fn a_run_too_large_for_memory_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("run");
    let out = o.to_str().unwrap();
    for (model, sets, key) in [
        ("schnakenberg", &["mesh.refine=11"][..], "mesh.refine"),
        ("biochemical", &["mesh.refine=11"][..], "mesh.refine"),
        (
            "schnakenberg",
            &["mesh.kind=\"rectangle\"", "mesh.cells=[6000, 6000]"][..],
            "mesh.cells",
        ),
    ] {
        let mut args = vec!["run", model, "--quiet", "--out", out];
        for s in sets {
            args.extend(["--set", s]);
        }
        let start = std::time::Instant::now();
        fails_with_one_line(
            &args,
            &format!("error: invalid value for {key}: a run on a mesh of "),
        );
        assert!(start.elapsed().as_secs() < 10, "{sets:?}");
        assert!(!o.exists());
    }
    fails_with_one_line(
        &["bench", "schnakenberg", "--refine", "11", "--steps", "1"],
        "error: invalid value for mesh.refine: a run on a mesh of 20971520 cells needs about ",
    );
}

/// A number that TOML does not take (`1e400` overflows, `.5` and `1.` lack a digit) is an error
/// of the override saying so, not the string `"1e400"` refused as `invalid type: string`.
#[test]
fn a_malformed_number_is_not_a_string() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("run");
    for value in ["1e400", "-1e400", ".5", "1."] {
        let set = format!("params.gamma={value}");
        fails_with_one_line(
            &[
                "run",
                "schnakenberg",
                "--quiet",
                "--out",
                o.to_str().unwrap(),
                "--set",
                &set,
            ],
            &format!("error: invalid override '{set}': not a TOML value: "),
        );
    }
    // Whole numbers too large for TOML stay words (a seed says why it is refused), and so do
    // words that are no number.
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o.to_str().unwrap(),
            "--set",
            "initial.seed=99999999999999999999",
        ],
        "seed 99999999999999999999 is too large",
    );
    fails_with_one_line(
        &[
            "run",
            "schnakenberg",
            "--quiet",
            "--out",
            o.to_str().unwrap(),
            "--set",
            "params.gamma=abc",
        ],
        "invalid type: string \"abc\", expected a number in `params.gamma`",
    );
}
