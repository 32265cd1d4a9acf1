//! `motile run MODEL`: build a model from its defaults, a preset, a TOML file and overrides;
//! run it with a progress bar; write config, diagnostics, fields, plots and summary.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::Args;
use clap::builder::PossibleValuesParser;
use indicatif::{ProgressBar, ProgressStyle};
use motile::models::config::{self, apply_override, merge};
use motile::models::driver::{self, Progress, RunReport};
use motile::models::presets::{self, PRESETS, Preset};
use motile::models::run::{MODELS, Prepared, check_complete, check_resume, prepare_with_limit};
use serde_json::{Value, json};

use crate::plot::{Series, line_plot};
use crate::report::{CliResult, chain, print_json};

/// Arguments of `motile run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The model.
    #[arg(value_parser = PossibleValuesParser::new(MODELS))]
    model: String,
    /// A thesis scenario (see `motile presets`), applied before the config file and --set.
    #[arg(long, value_parser = PossibleValuesParser::new(presets::PRESETS.iter().map(|p| p.name)))]
    preset: Option<String>,
    /// A TOML configuration (e.g. the config.toml of an earlier run).
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Override one configuration value, e.g. --set params.gamma=100 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Use this mesh file (.vtu or .msh) instead of the configured mesh.
    #[arg(long, value_name = "FILE")]
    mesh: Option<PathBuf>,
    /// Read the initial fields from this .vtu (on the same mesh).
    #[arg(long, value_name = "FILE.vtu")]
    initial: Option<PathBuf>,
    /// Output directory (default `runs/<preset or model>`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the run in --out (or the default directory) from its last checkpoint; options
    /// given with it apply over its config.toml and may change only time.t_end, time.steps,
    /// output.checkpoint_every and output.plot.
    #[arg(long)]
    resume: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Runs `motile run`.
pub fn run(args: RunArgs) -> CliResult {
    let preset = match &args.preset {
        Some(name) => {
            // clap has checked the name against the presets.
            let p = presets::find(name)
                .ok_or_else(|| format!("unknown preset '{name}' (see `motile presets`)"))?;
            if p.model != args.model {
                return Err(format!(
                    "preset '{name}' is for model '{}', not '{}'",
                    p.model, args.model
                )
                .into());
            }
            Some(p)
        }
        None => None,
    };
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("runs").join(preset.map_or(args.model.as_str(), |p| p.name))
    });
    if let Some(p) = preset.filter(|p| !p.sweep.is_empty()) {
        if args.resume {
            return Err(format!(
                "--resume does not apply to the study preset '{}': resume one of its runs, \
                 e.g. `motile run {} --resume --out {}`",
                p.name,
                p.model,
                out.join("run_00").display()
            )
            .into());
        }
        return study(&args, p, &out);
    }
    let changes = document(&args, preset, &[])?;
    let (doc, saved) = if args.resume {
        // The saved run is the base; the preset, file and options given now go over it.
        let path = out.join("config.toml");
        let saved = config::read_document(&path)?;
        // An empty or truncated config.toml would take the defaults for what it lacks (and
        // pass the comparison below, which fills in the same defaults): refused first.
        check_complete(&args.model, &saved, &path)?;
        let mut doc = saved.clone();
        // A new end given either way (time.t_end or time.steps) replaces the saved end, which
        // config.toml records both ways when steps set it.
        let sets_end = |d: &toml::Table| {
            d.get("time")
                .and_then(toml::Value::as_table)
                .is_some_and(|t| t.contains_key("t_end") || t.contains_key("steps"))
        };
        if sets_end(&changes)
            && let Some(time) = doc.get_mut("time").and_then(toml::Value::as_table_mut)
        {
            time.remove("t_end");
            time.remove("steps");
        }
        merge(&mut doc, changes);
        (doc, Some((saved, path)))
    } else {
        (changes, None)
    };
    let mut failed = None;
    let report = match execute(&args.model, doc, &out, saved, args.quiet, &mut failed) {
        Ok(report) => report,
        Err(e) => {
            // A run that failed in its time loop has a summary (status "failed"), and so has a
            // completed run whose plot failed (status "ok"): `--json` prints it as for any
            // run, and the error follows on stderr. The error decides
            // the exit status, even if stdout is closed.
            if args.json
                && let Some(summary) = &failed
            {
                let _ = print_json(summary);
            }
            return Err(e);
        }
    };
    let summary = &report.summary;
    if args.json {
        print_json(summary)
    } else {
        print_summary(summary, &out)
    }
}

/// The configuration document: preset, then file, then --set, --mesh and --initial.
fn document(args: &RunArgs, preset: Option<&Preset>, extra: &[&str]) -> CliResult<toml::Table> {
    let mut doc = toml::Table::new();
    if let Some(p) = preset {
        for o in p.overrides {
            apply_override(&mut doc, o)?;
        }
    }
    for o in extra {
        apply_override(&mut doc, o)?;
    }
    let mut with_file = None;
    if let Some(path) = &args.config {
        let file = config::read_document(path)?;
        let mut file = file;
        // Relative paths inside the file are relative to the file.
        if let Some(base) = path.parent().filter(|b| !b.as_os_str().is_empty()) {
            rebase_paths(&mut file, base);
        }
        merge(&mut doc, file);
        with_file = Some((doc.clone(), path));
    }
    for s in &args.sets {
        apply_override(&mut doc, s)?;
    }
    if let Some(mesh) = &args.mesh {
        let mut t = toml::Table::new();
        t.insert("kind".into(), "file".into());
        t.insert("path".into(), path_value(mesh)?);
        doc.insert("mesh".into(), toml::Value::Table(t));
    }
    if let Some(initial) = &args.initial {
        let mut t = toml::Table::new();
        t.insert("kind".into(), "file".into());
        t.insert("path".into(), path_value(initial)?);
        doc.insert("initial".into(), toml::Value::Table(t));
    }
    absolute_paths(&mut doc)?;
    // An error of the file names it (the merged document has no origin).
    if let Some((file, path)) = with_file {
        motile::models::run::check_config_file(&args.model, &file, &doc, path)?;
    }
    Ok(doc)
}

fn path_value(p: &Path) -> CliResult<toml::Value> {
    let s = p
        .to_str()
        .ok_or_else(|| format!("{} is not valid UTF-8", p.display()))?;
    Ok(toml::Value::String(s.into()))
}

/// Makes the mesh and initial-data paths absolute (canonical if the file exists), so the
/// written `config.toml` runs again from any directory.
fn absolute_paths(doc: &mut toml::Table) -> CliResult {
    for section in ["mesh", "initial"] {
        if let Some(toml::Value::Table(t)) = doc.get_mut(section)
            && let Some(toml::Value::String(p)) = t.get_mut("path")
        {
            let path = Path::new(p.as_str());
            let abs = std::fs::canonicalize(path)
                .or_else(|_| std::path::absolute(path))
                .map_err(|e| format!("{section}.path {}: {e}", path.display()))?;
            let abs = abs
                .to_str()
                .ok_or_else(|| format!("{} is not valid UTF-8", abs.display()))?
                .to_string();
            *p = abs;
        }
    }
    Ok(())
}

fn rebase_paths(doc: &mut toml::Table, base: &Path) {
    for section in ["mesh", "initial"] {
        if let Some(toml::Value::Table(t)) = doc.get_mut(section)
            && let Some(toml::Value::String(p)) = t.get_mut("path")
            && Path::new(p.as_str()).is_relative()
        {
            *p = base.join(p.as_str()).to_string_lossy().into_owned();
        }
    }
}

/// Builds, writes config.toml, runs (or resumes), draws the plots.
///
/// To resume, `saved` is the run's `config.toml` (and its path): the configuration `doc` must
/// equal it but for the keys
/// [`RESUME_MAY_CHANGE`](motile::models::run::RESUME_MAY_CHANGE); `config.toml` is then
/// rewritten with `doc`, so that it reproduces the whole run.
///
/// A run that fails in its time loop leaves its summary (`"status": "failed"`) in `failed`; so
/// does a completed run (`"status": "ok"`) whose plots cannot be written.
fn execute(
    model: &str,
    doc: toml::Table,
    out: &Path,
    saved: Option<(toml::Table, PathBuf)>,
    quiet: bool,
    failed: &mut Option<Value>,
) -> CliResult<RunReport> {
    let name = model;
    let Prepared {
        mut model,
        mut options,
        resolved,
        plots,
        plot,
        warnings,
    } = prepare_with_limit(name, doc, None, crate::mesh_cmd::memory_limit())?;
    for w in &warnings {
        errln!("warning: {w}");
    }
    options.out_dir = Some(out.to_path_buf());
    let resume = saved.is_some();
    if let Some((saved, path)) = saved {
        // Everything is checked before config.toml is rewritten.
        check_resume(name, saved, &path, &resolved)?;
        driver::check_resumable(model.as_ref(), &options)?;
    }
    crate::files::create_dir(out)?;
    motile::mesh::io::write_atomic(&out.join("config.toml"), resolved.as_bytes())?;
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar =
            ProgressBar::new(driver::num_steps(options.t_end, model.tau()).unwrap_or(0) as u64);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} t = {msg} [{elapsed_precise} < {eta_precise}]")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    });
    let mut on_progress = |p: &Progress| {
        if let Some(bar) = &bar
            && (p.step.is_multiple_of(10) || p.step == p.total_steps)
        {
            bar.set_position(p.step as u64);
            bar.set_message(format!(
                "{:.4} / {} ({:.0} steps/s)",
                p.time,
                p.t_end,
                p.steps_per_second()
            ));
        }
    };
    let report = if resume {
        driver::resume_summarised(model.as_mut(), &options, &mut on_progress)
    } else {
        driver::run_summarised(model.as_mut(), &options, &mut on_progress)
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let report = report.map_err(|f| {
        *failed = f.summary.map(|s| *s);
        f.error
    })?;
    for spec in &plots {
        let file = out.join(spec.file);
        let drawn = (|| -> CliResult<()> {
            let drawn = plot && draw(spec, &report, &file, quiet)?;
            // A plot this run does not draw would show an earlier run's time series.
            if !drawn {
                crate::files::remove_stale(&file)?;
            }
            Ok(())
        })();
        // The run itself is complete and its files written: `--json` prints its summary
        // before the plot's error.
        if let Err(e) = drawn {
            *failed = Some(report.summary);
            return Err(e);
        }
    }
    Ok(report)
}

/// Draws the plot `spec` of `report` into `file`; whether it was drawn (not for a run of no
/// step, or without values to plot: a note says so unless `quiet`).
fn draw(
    spec: &motile::models::run::PlotSpec,
    report: &RunReport,
    file: &Path,
    quiet: bool,
) -> CliResult<bool> {
    if report.history.is_empty() {
        if !quiet {
            errln!("note: {} not drawn: the run took no step", file.display());
        }
        return Ok(false);
    }
    let data: Vec<(String, Vec<(f64, f64)>)> = spec
        .series
        .iter()
        .filter_map(|name| report.series(name).map(|s| ((*name).to_string(), s)))
        .collect();
    let series: Vec<Series<'_>> = data
        .iter()
        .map(|(label, points)| Series { label, points })
        .collect();
    let drawn = line_plot(file, spec.title, "t", spec.y_label, &series, spec.log_y)?;
    if !drawn && !quiet {
        errln!(
            "note: {} not drawn: no {}values to plot",
            file.display(),
            if spec.log_y { "positive " } else { "finite " }
        );
    }
    Ok(drawn)
}

/// A study preset: one run per sweep entry, then the table. The options may not set the
/// swept keys; a run that fails is named (its directory and swept values) in the error.
///
/// `study.json` (and with `--json` standard output) holds the preset, `"status": "ok"` or
/// `"failed"`, the rows of the runs completed and, for a study that failed, the failed run
/// (`dir`, `swept` values, `error`). A failed study writes it too, with the rows done before
/// the failure, and prints it with `--json` before the error.
fn study(args: &RunArgs, preset: &Preset, out: &Path) -> CliResult {
    preset.check_swept(&document(args, None, &[])?)?;
    let mut rows = Vec::new();
    let mut failure = None;
    for (i, extra) in preset.sweep.iter().enumerate() {
        let doc = document(args, Some(preset), extra)?;
        let dir = out.join(format!("run_{i:02}"));
        let report = match execute(&args.model, doc, &dir, None, args.quiet, &mut None) {
            Ok(report) => report,
            Err(e) => {
                failure = Some((dir, *extra, e));
                break;
            }
        };
        let s = &report.summary;
        rows.push(json!({
            "tau": s["tau"],
            "steps": s["steps"],
            "time": s["time"],
            "relative_change": s["relative_change"],
            "rate_u_l2": s["rate_u_l2"],
            "rate_u_nodal": s["rate_u_nodal"],
            "dir": dir.display().to_string(),
        }));
    }
    let mut table = json!({
        "preset": preset.name,
        "status": if failure.is_some() { "failed" } else { "ok" },
        "runs": rows.clone(),
    });
    if let Some((dir, extra, e)) = failure {
        let swept = swept_json(preset, extra)?;
        table["failed"] = json!({
            "dir": dir.display().to_string(),
            "swept": swept,
            "error": chain(e.as_ref()),
        });
        let mut message = format!(
            "run {} of the study {} ({}) failed: {}",
            dir.display(),
            preset.name,
            preset.swept_values(extra).join(", "),
            chain(e.as_ref())
        );
        // The rows done are kept in study.json, unless no run could make the study's
        // directory (the error says why).
        if out.is_dir()
            && let Err(w) = write_study(out, &table)
        {
            message.push_str(&format!(" (and {})", chain(w.as_ref())));
        }
        // The error decides the exit status, even if stdout is closed.
        if args.json {
            let _ = print_json(&table);
        }
        return Err(message.into());
    }
    write_study(out, &table)?;
    if args.json {
        return print_json(&table);
    }
    outln!("{}", preset.description)?;
    // The thesis' last column is the nodal (Euclidean) norm; the L² norm is shown next to it.
    outln!(
        "{:>10}  {:>8}  {:>9}  {:>15}  {:>24}  {:>24}",
        "tau",
        "steps",
        "t",
        "relative change",
        "||(u^{n+1}-u^n)/tau||_L2",
        "|(U^{n+1}-U^n)/tau| nodal"
    )?;
    for r in &rows {
        // `serde_json::Value`'s `Display` ignores the width: format the number itself.
        let steps = r["steps"]
            .as_u64()
            .map_or_else(|| "-".to_string(), |n| n.to_string());
        let num = |key: &str| r[key].as_f64().unwrap_or(f64::NAN);
        outln!(
            "{:>10.3e}  {:>8}  {:>9.4}  {:>15.6e}  {:>24.6e}  {:>24.6e}",
            num("tau"),
            steps,
            num("time"),
            num("relative_change"),
            num("rate_u_l2"),
            num("rate_u_nodal")
        )?;
    }
    outln!("written: {}", out.join("study.json").display())
}

/// Writes the study's table to `out/study.json`.
fn write_study(out: &Path, table: &Value) -> CliResult {
    motile::mesh::io::write_atomic(
        &out.join("study.json"),
        serde_json::to_string_pretty(table)?.as_bytes(),
    )?;
    Ok(())
}

/// The swept values of a sweep entry as a JSON object (`{"time.tau": 0.02}`).
fn swept_json(preset: &Preset, entry: &[&'static str]) -> CliResult<Value> {
    let mut values = serde_json::Map::new();
    for o in preset.swept_values(entry) {
        let mut doc = toml::Table::new();
        apply_override(&mut doc, o)?;
        let key = o.split_once('=').map_or(o, |(k, _)| k).trim();
        if let Some(v) = config::lookup(&doc, key) {
            values.insert(key.to_string(), serde_json::to_value(v)?);
        }
    }
    Ok(Value::Object(values))
}

fn print_summary(summary: &Value, out: &Path) -> CliResult {
    if let Some(obj) = summary.as_object() {
        let width = obj.keys().map(String::len).max().unwrap_or(0);
        for (k, v) in obj {
            let shown = match v {
                Value::Number(n) if n.is_f64() => format!("{:.6e}", n.as_f64().unwrap_or(f64::NAN)),
                Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            outln!("{k:<width$}  {shown}")?;
        }
    }
    outln!("results in {}", out.display())
}

/// `motile presets`: the thesis scenarios.
pub fn list_presets(json_out: bool) -> CliResult {
    if json_out {
        let v: Vec<Value> = PRESETS
            .iter()
            .map(|p| json!({ "name": p.name, "model": p.model, "description": p.description, "overrides": p.overrides, "runs": p.sweep.len().max(1) }))
            .collect();
        return print_json(&Value::Array(v));
    }
    let width = PRESETS.iter().map(|p| p.name.len()).max().unwrap_or(0);
    for p in PRESETS {
        outln!("{:<width$}  {:<13} {}", p.name, p.model, p.description)?;
    }
    Ok(())
}
