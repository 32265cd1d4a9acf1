//! One driver for every model: the time loop, output cadence, progress reporting, checkpoints,
//! restart, and a clean stop on error.
//!
//! # Files written into the output directory
//! - `diagnostics.csv`: a header `step,time,<diagnostics…>` (written when the run starts), then
//!   one row per step. Rows are written whole (buffered, flushed at every field output,
//!   checkpoint, error and at the end), so the file always ends with a complete row. A step
//!   whose fields or diagnostics are not finite stops the run before its row is written.
//! - `<model>_<step>.vtu` every `output_every` steps (and at step 0 and the last step), listed in
//!   `<model>.pvd` for ParaView.
//! - `checkpoint.json` every `checkpoint_every` steps and at the end (also at step 0 when the
//!   run takes no step): the model's full state, from which [`resume`] continues the run bit
//!   for bit, and the [`Fingerprint`](crate::model::Fingerprint) of its mesh and parameters,
//!   which [`resume`] (and [`check_resumable`]) compare with the model's before restoring.
//! - `summary.json`: the run's size, final diagnostics and wall time, with `"status": "ok"` or
//!   `"status": "failed"` and the error.
//!
//! Every file but the CSV is written to a temporary name and renamed, so whatever is on disk is
//! complete even when a run stops on an error or is killed.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use motile_mesh::IoAction;
use motile_mesh::io::{FieldData, PvdWriter, VtuFormat, VtuWriter};
use serde_json::{Value, json};

use crate::error::{ModelError, Num};
use crate::model::{Model, ModelState};

/// How to run a model.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Final time; the run takes `round(t_end / τ)` steps.
    pub t_end: f64,
    /// Steps between field outputs (`.vtu`); 0 writes none.
    pub output_every: usize,
    /// Steps between checkpoints; 0 writes one only at the end.
    pub checkpoint_every: usize,
    /// Encoding of the `.vtu` files.
    pub vtu_format: VtuFormat,
    /// Output directory; `None` writes nothing (benchmarks).
    pub out_dir: Option<PathBuf>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            t_end: 1.0,
            output_every: 0,
            checkpoint_every: 0,
            vtu_format: VtuFormat::Binary,
            out_dir: None,
        }
    }
}

/// Progress of a run, passed to the callback after every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Steps taken.
    pub step: usize,
    /// Steps the run will take in all.
    pub total_steps: usize,
    /// Model time.
    pub time: f64,
    /// Final time.
    pub t_end: f64,
    /// Wall-clock seconds since this (possibly resumed) run started.
    pub elapsed_s: f64,
    /// Steps taken by this process (fewer than `step` after a restart).
    pub steps_this_run: usize,
}

impl Progress {
    /// Steps per wall-clock second so far.
    pub fn steps_per_second(&self) -> f64 {
        if self.elapsed_s > 0.0 {
            self.steps_this_run as f64 / self.elapsed_s
        } else {
            0.0
        }
    }
    /// Estimated wall-clock seconds left.
    pub fn seconds_left(&self) -> f64 {
        let rate = self.steps_per_second();
        if rate > 0.0 {
            self.total_steps.saturating_sub(self.step) as f64 / rate
        } else {
            f64::INFINITY
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Steps taken in all.
    pub steps: usize,
    /// Wall-clock seconds of this process's part of the run.
    pub wall_s: f64,
    /// Names of the diagnostics columns.
    pub names: Vec<&'static str>,
    /// `(step, time, values)` of every step (including steps before a restart).
    pub history: Vec<(usize, f64, Vec<f64>)>,
    /// The summary written to `summary.json`.
    pub summary: Value,
}

impl RunReport {
    /// The time series of one diagnostic, as `(time, value)` pairs (rows without that column
    /// are left out).
    pub fn series(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let col = self.names.iter().position(|n| *n == name)?;
        Some(
            self.history
                .iter()
                .filter_map(|(_, t, v)| v.get(col).map(|x| (*t, *x)))
                .collect(),
        )
    }
    /// The final value of one diagnostic.
    pub fn last(&self, name: &str) -> Option<f64> {
        let col = self.names.iter().position(|n| *n == name)?;
        self.history
            .last()
            .and_then(|(_, _, v)| v.get(col).copied())
    }
}

/// The most steps a run may take (10¹²: far beyond any run that ends, and exact as an `f64`).
pub const MAX_STEPS: usize = 1_000_000_000_000;

/// Number of steps to reach `t_end` with steps of `tau`.
///
/// # Errors
/// [`ModelError::Config`] naming `time.tau` if τ is not positive, `time.t_end` if `t_end` is
/// negative or not finite, or the steps would be more than [`MAX_STEPS`].
pub fn num_steps(t_end: f64, tau: f64) -> Result<usize, ModelError> {
    if !(tau > 0.0 && tau.is_finite()) {
        return Err(ModelError::invalid(
            "time.tau",
            format!("must be positive, got {}", Num(tau)),
        ));
    }
    if !(t_end >= 0.0 && t_end.is_finite()) {
        return Err(ModelError::invalid(
            "time.t_end",
            format!("must not be negative, got {}", Num(t_end)),
        ));
    }
    let n = (t_end / tau).round();
    if n > MAX_STEPS as f64 {
        return Err(ModelError::invalid(
            "time.t_end",
            format!(
                "t_end / tau = {} steps is too many (at most {MAX_STEPS})",
                Num(n)
            ),
        ));
    }
    Ok(n as usize)
}

/// Runs `model` from its current state to `options.t_end`.
///
/// The model's [`Model::name`] names its files (`<name>.pvd`, `<name>_NNNNNN.vtu`) and its
/// [`Model::diagnostics`] the columns of `diagnostics.csv` after `step,time`, so they are
/// checked first: the name must not be empty or contain `/`, `\` or a control character; a
/// diagnostic name must not be empty, `step` or `time`, repeated, or contain `,`, `"` or a
/// control character (line break, tab).
///
/// # Errors
/// [`ModelError::InvalidModel`] naming the first name that fails those checks (nothing is
/// written then), or a step after which [`Model::steps_taken`] did not grow by exactly one or
/// the diagnostics' names are not those of the CSV header; the model's errors (with step and
/// time), non-finite fields
/// ([`ModelError::NonFiniteField`]) or diagnostics ([`ModelError::NonFiniteDiagnostic`]), and
/// output errors. On error, `summary.json` records the failure; all files written before stay
/// valid. [`run_summarised`] returns that summary with the error.
pub fn run(
    model: &mut dyn Model,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunReport, ModelError> {
    run_summarised(model, options, progress).map_err(|f| f.error)
}

/// [`run`], returning with an error the summary of the failed run.
///
/// # Errors
/// Those of [`run`], as a [`RunFailure`].
pub fn run_summarised(
    model: &mut dyn Model,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunReport, RunFailure> {
    check_names(model)?;
    let mut out = Output::create(model, options)?;
    drive(model, options, &mut out, Vec::new(), true, progress)
}

/// The checks of [`run`] on the model's name and diagnostic names.
fn check_names(model: &dyn Model) -> Result<(), ModelError> {
    let refuse = |reason: String| Err(ModelError::InvalidModel { reason });
    let name = model.name();
    if name.is_empty() {
        return refuse("the model name is empty (it names the output files)".into());
    }
    if name
        .chars()
        .any(|c| c == '/' || c == '\\' || c.is_control())
    {
        return refuse(format!(
            "the model name {name:?} is not a file name (it names the output files: no /, \\ \
             or control characters)"
        ));
    }
    let diagnostics = model.diagnostics();
    for (k, &(d, _)) in diagnostics.iter().enumerate() {
        let reason = if d.is_empty() {
            Some("is empty".to_string())
        } else if d == "step" || d == "time" {
            Some("is a column the driver writes itself".into())
        } else if d.chars().any(|c| c == ',' || c == '"' || c.is_control()) {
            Some("has a comma, a quote or a control character".into())
        } else if diagnostics[..k].iter().any(|&(e, _)| e == d) {
            Some("is there twice".into())
        } else {
            None
        };
        if let Some(reason) = reason {
            let shown = if d.is_empty() {
                "(empty)".to_string()
            } else {
                format!("{d:?}")
            };
            return refuse(format!(
                "diagnostic {k} of model {name:?}, {shown}, {reason}: diagnostics are the \
                 columns of diagnostics.csv after step,time"
            ));
        }
    }
    Ok(())
}

/// Continues a run from `checkpoint.json` in `options.out_dir`: restores the model, trims
/// `diagnostics.csv` and the `.pvd` to the checkpoint, and runs on to `options.t_end`. The
/// files then equal those of an uninterrupted run.
///
/// The model must be built from the run's configuration: the CSV's header must be this model's
/// diagnostics, its rows the steps `1, 2, …` at times `step · τ`, and the checkpoint's step
/// must be one of them (or 0) and not beyond `options.t_end`. The `.pvd` must list the fields
/// of the steps before the checkpoint at `options.output_every` (the run's cadence cannot
/// change on resuming: the files would differ from those of any uninterrupted run).
///
/// # Errors
/// [`ModelError::InvalidModel`] if the model's [`Model::restore_state`] does not set
/// [`Model::steps_taken`] to the checkpoint's step (no file is changed then);
/// [`ModelError::Checkpoint`] if there is no output directory, no valid checkpoint, a
/// checkpoint of another model, mesh or parameters (naming what differs), a malformed
/// `diagnostics.csv` (naming the file and line), or a checkpoint that does not match the
/// diagnostics or lies beyond the end, or a `.pvd` of another output cadence (or missing
/// while `output_every > 0`); and those of [`run`]. [`resume_summarised`] returns
/// the summary of a continued run that failed with the error.
pub fn resume(
    model: &mut dyn Model,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunReport, ModelError> {
    resume_summarised(model, options, progress).map_err(|f| f.error)
}

/// [`resume`], returning with an error the summary of the failed run.
///
/// # Errors
/// Those of [`resume`], as a [`RunFailure`].
pub fn resume_summarised(
    model: &mut dyn Model,
    options: &RunOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunReport, RunFailure> {
    check_names(model)?;
    let Resumable {
        state,
        kept,
        history,
    } = resumable(model, options)?;
    model.restore_state(&state)?;
    if model.steps_taken() != state.step {
        // The run would go on from the wrong step, after the kept rows.
        return Err(ModelError::InvalidModel {
            reason: format!(
                "restore_state() of model {:?} left steps_taken() at {}, but the checkpoint is \
                 at step {}: it must restore the step count",
                model.name(),
                model.steps_taken(),
                state.step
            ),
        }
        .into());
    }
    let mut out = Output::reopen(model, options, state.step, &kept)?;
    drive(model, options, &mut out, history, false, progress)
}

/// The error of a run that failed and, if it failed in its time loop, its summary.
///
/// Displays as the error (its `source` is the error's), so it can be reported like one.
#[derive(Debug)]
pub struct RunFailure {
    /// What went wrong.
    pub error: ModelError,
    /// The summary of the failed run (`"status": "failed"`, the steps completed, the error),
    /// as written to `summary.json` (kept here even if writing it failed too); `None` when
    /// the run failed before its time loop (no summary is written then) or only in writing
    /// its files at the end.
    pub summary: Option<Box<Value>>,
}

impl From<ModelError> for RunFailure {
    fn from(error: ModelError) -> Self {
        Self {
            error,
            summary: None,
        }
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(&self.error, f)
    }
}

impl std::error::Error for RunFailure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.error.source()
    }
}

/// Checks what [`resume`] checks before it changes anything: that the run in
/// `options.out_dir` has a checkpoint of `model`'s kind, mesh and parameters (its
/// [`Model::fingerprint`], when the model and the checkpoint have one) not beyond
/// `options.t_end`, and diagnostics that match it and `model` (header, rows, times). Returns
/// the checkpoint's step. Only reads files.
///
/// # Errors
/// Those of [`resume`] before it restores the model.
pub fn check_resumable(model: &dyn Model, options: &RunOptions) -> Result<usize, ModelError> {
    Ok(resumable(model, options)?.state.step)
}

/// A run that can be resumed: its checkpoint, and its CSV and history up to it.
struct Resumable {
    state: ModelState,
    kept: String,
    history: History,
}

fn resumable(model: &dyn Model, options: &RunOptions) -> Result<Resumable, ModelError> {
    let dir = options
        .out_dir
        .as_deref()
        .ok_or_else(|| ModelError::Checkpoint {
            reason: "resuming needs the output directory of the run".into(),
        })?;
    let state = read_checkpoint(dir)?;
    // What restore_state checks first, checked here too: check_resumable then refuses a
    // checkpoint of another model, mesh or parameters before the caller changes anything.
    let at = |e: ModelError| match e {
        ModelError::Checkpoint { reason } => ModelError::Checkpoint {
            reason: format!("{}: {reason}", dir.join("checkpoint.json").display()),
        },
        other => other,
    };
    state.expect_model(model.name()).map_err(at)?;
    if let Some(fingerprint) = model.fingerprint() {
        state.expect_fingerprint(fingerprint).map_err(at)?;
    }
    let total = num_steps(options.t_end, model.tau())?;
    if state.step > total {
        return Err(ModelError::Checkpoint {
            reason: format!(
                "{} is at step {} (t = {}), beyond the end of the run: t_end = {} is {total} steps",
                dir.join("checkpoint.json").display(),
                state.step,
                Num(state.step as f64 * model.tau()),
                Num(options.t_end)
            ),
        });
    }
    let (kept, history) = read_history(model, dir, state.step)?;
    check_cadence(model, options, dir, state.step)?;
    Ok(Resumable {
        state,
        kept,
        history,
    })
}

/// Checks that the fields the run in `dir` wrote before checkpoint `step` are those of
/// `options.output_every`: the `.pvd` lists exactly the steps `0, every, 2·every, … < step`
/// (its entry at `step` itself, if any, is the end of the earlier run), or, with `every = 0`,
/// there is no `.pvd` or it lists nothing before `step`. A cadence changed since (a
/// `config.toml` edited or damaged between the runs) would otherwise go on writing files that
/// no uninterrupted run writes.
fn check_cadence(
    model: &dyn Model,
    options: &RunOptions,
    dir: &Path,
    step: usize,
) -> Result<(), ModelError> {
    let path = dir.join(format!("{}.pvd", model.name()));
    let tau = model.tau();
    let every = options.output_every;
    let entries = match motile_mesh::io::read_pvd(&path) {
        Ok(entries) => entries,
        // No collection: a run without field output, or none written yet.
        Err(motile_mesh::MeshError::Io { source, .. })
            if every == 0 && source.kind() == std::io::ErrorKind::NotFound =>
        {
            Vec::new()
        }
        Err(e) => return Err(e.into()),
    };
    // Steps, not times: a model's time() need not be exactly step · τ.
    let written: Vec<f64> = entries
        .iter()
        .map(|e| (e.time / tau).round())
        .filter(|&k| k < step as f64)
        .collect();
    let expected: Vec<f64> = if every == 0 {
        Vec::new()
    } else {
        (0..step).step_by(every).map(|k| k as f64).collect()
    };
    if written == expected {
        return Ok(());
    }
    let list = |steps: &[f64]| {
        let shown: Vec<String> = steps.iter().take(4).map(|&k| k.to_string()).collect();
        let more = if steps.len() > 4 { ", …" } else { "" };
        if shown.is_empty() {
            "no step".to_string()
        } else {
            format!("steps {}{more}", shown.join(", "))
        }
    };
    let now = if every == 0 {
        "writes none".to_string()
    } else {
        format!("writes them every {every} steps ({})", list(&expected))
    };
    // Where they part (the lists can share their first entries).
    let at = written
        .iter()
        .zip(&expected)
        .take_while(|(a, b)| a == b)
        .count();
    let entry = |steps: &[f64]| {
        steps
            .get(at)
            .map_or("none".to_string(), |k| format!("step {k}"))
    };
    Err(ModelError::Checkpoint {
        reason: format!(
            "{} lists fields written before the checkpoint (step {step}) at {}, but this \
             configuration {now}: another output cadence than the run's (entry {} is {} in \
             the file, {} by the configuration)",
            path.display(),
            list(&written),
            at + 1,
            entry(&written),
            entry(&expected)
        ),
    })
}

/// Reads `diagnostics.csv` of the run in `dir` up to checkpoint `step`: the text to keep and
/// the history. The CSV must have `model`'s header, every row its number of columns, and its
/// rows must be the steps `1, 2, …` at times `step · τ` up to at least `step`.
fn read_history(
    model: &dyn Model,
    dir: &Path,
    step: usize,
) -> Result<(String, History), ModelError> {
    let csv_path = dir.join("diagnostics.csv");
    let text = std::fs::read_to_string(&csv_path).map_err(|e| ModelError::Read {
        path: csv_path.clone(),
        source: e,
    })?;
    let bad = |line: usize, what: String| ModelError::Checkpoint {
        reason: format!("{} line {line}: {what}", csv_path.display()),
    };
    let header = csv_header(model);
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h == header => {}
        Some(h) => {
            return Err(bad(
                1,
                format!("header '{h}' is not that of {} ('{header}')", model.name()),
            ));
        }
        None => return Err(bad(1, "no header (empty file)".into())),
    }
    let columns = header.split(',').count();
    let mut kept = header + "\n";
    let mut history = Vec::new();
    for (i, line) in lines.enumerate() {
        let number = i + 2;
        let cols: Vec<&str> = line.split(',').collect();
        if cols.len() != columns {
            return Err(bad(
                number,
                format!("{} columns, the header has {columns}", cols.len()),
            ));
        }
        let parsed: Option<(usize, f64, Vec<f64>)> = (|| {
            let s: usize = cols.first()?.parse().ok()?;
            let t: f64 = cols.get(1)?.parse().ok()?;
            let v: Option<Vec<f64>> = cols.get(2..)?.iter().map(|c| c.parse().ok()).collect();
            Some((s, t, v?))
        })();
        let Some(row) = parsed else {
            return Err(bad(number, "not a diagnostics row".into()));
        };
        if row.0 != i + 1 {
            return Err(bad(number, format!("step {}, expected {}", row.0, i + 1)));
        }
        let t = row.0 as f64 * model.tau();
        if row.1 != t {
            return Err(bad(
                number,
                format!(
                    "time {} is not step {} × τ = {t} (another time step?)",
                    row.1, row.0
                ),
            ));
        }
        if row.0 > step {
            break;
        }
        kept.push_str(line);
        kept.push('\n');
        history.push(row);
    }
    if history.len() != step {
        return Err(ModelError::Checkpoint {
            reason: format!(
                "{} is at step {step}, but {} ends at step {}",
                dir.join("checkpoint.json").display(),
                csv_path.display(),
                history.len()
            ),
        });
    }
    Ok((kept, history))
}

/// Reads `checkpoint.json` from a run directory.
///
/// # Errors
/// [`ModelError::Checkpoint`] if it is missing or malformed.
pub fn read_checkpoint(dir: &Path) -> Result<ModelState, ModelError> {
    let path = dir.join("checkpoint.json");
    let text = std::fs::read_to_string(&path).map_err(|e| ModelError::Checkpoint {
        reason: format!("cannot read {}: {e}", path.display()),
    })?;
    serde_json::from_str(&text).map_err(|e| ModelError::Checkpoint {
        reason: format!("{} is not a valid checkpoint: {e}", path.display()),
    })
}

fn drive(
    model: &mut dyn Model,
    options: &RunOptions,
    out: &mut Output,
    mut history: Vec<(usize, f64, Vec<f64>)>,
    fresh: bool,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunReport, RunFailure> {
    let total = num_steps(options.t_end, model.tau())?;
    let start = Instant::now();
    let first = model.steps_taken();
    let t_first = model.time();
    let names: Vec<&'static str> = model.diagnostics().iter().map(|d| d.0).collect();
    let result = (|| -> Result<(), ModelError> {
        // The initial fields, once: a run resumed from a step-0 checkpoint has them already.
        if fresh && first == 0 && options.output_every > 0 {
            out.fields(model)?;
        }
        while model.steps_taken() < total {
            let before = model.steps_taken();
            model.step()?;
            let step = model.steps_taken();
            if step != before + 1 {
                // A step that does not count itself would loop forever.
                return Err(ModelError::InvalidModel {
                    reason: format!(
                        "step() of model {:?} took steps_taken() from {before} to {step}: it \
                         must advance it by one",
                        model.name()
                    ),
                });
            }
            let time = model.time();
            check_finite(model, step, time)?;
            let diag = model.diagnostics();
            if diag.len() != names.len() || diag.iter().zip(&names).any(|(d, n)| d.0 != *n) {
                return Err(ModelError::InvalidModel {
                    reason: format!(
                        "the diagnostics of model {:?} at step {step} ({}) are not those of the \
                         CSV header ({})",
                        model.name(),
                        diag.iter().map(|d| d.0).collect::<Vec<_>>().join(","),
                        names.join(",")
                    ),
                });
            }
            if let Some(&(name, value)) = diag.iter().find(|d| !d.1.is_finite()) {
                return Err(ModelError::NonFiniteDiagnostic {
                    step,
                    time,
                    name,
                    value,
                });
            }
            let values: Vec<f64> = diag.iter().map(|d| d.1).collect();
            out.row(step, time, &values)?;
            history.push((step, time, values));
            let last = step == total;
            if options.output_every > 0 && (step.is_multiple_of(options.output_every) || last) {
                out.fields(model)?;
            }
            if last
                || (options.checkpoint_every > 0 && step.is_multiple_of(options.checkpoint_every))
            {
                out.checkpoint(model)?;
            }
            progress(&Progress {
                step,
                total_steps: total,
                time,
                t_end: options.t_end,
                elapsed_s: start.elapsed().as_secs_f64(),
                steps_this_run: step - first,
            });
        }
        // No step taken (t_end of zero steps, or a resumed run that had already ended): the
        // loop wrote no checkpoint, but the run has one at its end all the same.
        if model.steps_taken() == first {
            out.checkpoint(model)?;
        }
        Ok(())
    })();
    let wall_s = start.elapsed().as_secs_f64();
    // The last step completed: its row is the CSV's last. A step that failed after the model
    // advanced (non-finite fields or diagnostics) is not counted; the error names it.
    let (steps, time) = match (&result, history.last()) {
        (Err(_), Some(&(s, t, _))) => (s, t),
        (Err(_), None) => (first, t_first),
        (Ok(()), _) => (model.steps_taken(), model.time()),
    };
    let mut summary = json!({
        "model": model.name(),
        "status": if result.is_ok() { "ok" } else { "failed" },
        "cells": model.mesh().num_cells(),
        "nodes": model.mesh().num_vertices(),
        "dofs": model.num_dofs(),
        "steps": steps,
        "t_end": options.t_end,
        "time": time,
        "tau": model.tau(),
        "wall_s": wall_s,
    });
    if let Some(obj) = summary.as_object_mut() {
        if let Some((_, _, v)) = history.last() {
            for (n, x) in names.iter().zip(v) {
                obj.insert((*n).to_string(), json_number(*x));
            }
        }
        for (k, v) in model.summary() {
            obj.insert(k, v);
        }
        if let Err(e) = &result {
            obj.insert("error".into(), Value::String(crate::error::chain(e)));
        }
    }
    let written = out.finish(&summary);
    if let Err(error) = result {
        return Err(RunFailure {
            error,
            summary: Some(Box::new(summary)),
        });
    }
    written?;
    Ok(RunReport {
        steps: model.steps_taken(),
        wall_s,
        names,
        history,
        summary,
    })
}

/// A JSON number, or `null` for NaN and infinities (JSON has none).
fn json_number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

fn check_finite(model: &dyn Model, step: usize, time: f64) -> Result<(), ModelError> {
    for f in model.fields() {
        let finite = match f.data {
            FieldData::PointScalar(v) | FieldData::CellScalar(v) => v.iter().all(|x| x.is_finite()),
            FieldData::PointVector(v) | FieldData::CellVector(v) => {
                v.iter().all(|x| x.x.is_finite() && x.y.is_finite())
            }
        };
        if !finite {
            return Err(ModelError::NonFiniteField {
                step,
                time,
                field: f.name.to_string(),
            });
        }
    }
    Ok(())
}

/// `(step, time, values)` of the steps of a run.
type History = Vec<(usize, f64, Vec<f64>)>;

/// The output side of a run: nothing if there is no directory.
struct Output {
    dir: Option<PathBuf>,
    csv: Option<File>,
    csv_buffer: String,
    pvd: Option<PvdWriter>,
    vtu: VtuWriter,
}

/// The CSV header of `model`'s diagnostics: `step,time,<names…>`.
fn csv_header(model: &dyn Model) -> String {
    let mut h = String::from("step,time");
    for (n, _) in model.diagnostics() {
        h.push(',');
        h.push_str(n);
    }
    h
}

impl Output {
    fn io(action: IoAction, path: &Path, source: std::io::Error) -> ModelError {
        ModelError::Io {
            action,
            path: path.to_path_buf(),
            source,
        }
    }

    /// Creates the files of a new run; the CSV gets its header at once, so a run that fails
    /// at its first step still leaves a valid (empty) table.
    fn create(model: &dyn Model, options: &RunOptions) -> Result<Self, ModelError> {
        let Some(dir) = options.out_dir.clone() else {
            return Ok(Self::none(options));
        };
        std::fs::create_dir_all(&dir).map_err(|e| Self::io(IoAction::Create, &dir, e))?;
        let csv_path = dir.join("diagnostics.csv");
        let csv = File::create(&csv_path).map_err(|e| Self::io(IoAction::Create, &csv_path, e))?;
        let pvd_path = dir.join(format!("{}.pvd", model.name()));
        let pvd = if options.output_every > 0 {
            Some(PvdWriter::create(pvd_path)?)
        } else {
            // A run without fields has no collection: an earlier run's would list that run's
            // fields as this one's.
            match std::fs::remove_file(&pvd_path) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(Self::io(IoAction::Remove, &pvd_path, e)),
            }
            None
        };
        let mut out = Self {
            dir: Some(dir),
            csv: Some(csv),
            csv_buffer: csv_header(model) + "\n",
            pvd,
            vtu: VtuWriter::new(options.vtu_format),
        };
        out.flush()?;
        Ok(out)
    }

    fn none(options: &RunOptions) -> Self {
        Self {
            dir: None,
            csv: None,
            csv_buffer: String::new(),
            pvd: None,
            vtu: VtuWriter::new(options.vtu_format),
        }
    }

    /// Reopens the files of a run at checkpoint `step`: `kept` (the CSV up to it, from
    /// [`read_history`]) replaces the CSV, and the `.pvd` keeps its entries up to it, but for
    /// an off-cadence data set at `step` itself (the end of the earlier run) when the run goes
    /// on past it: that entry and its file are removed, as an uninterrupted run has neither.
    fn reopen(
        model: &dyn Model,
        options: &RunOptions,
        step: usize,
        kept: &str,
    ) -> Result<Self, ModelError> {
        let Some(dir) = options.out_dir.clone() else {
            return Ok(Self::none(options));
        };
        let csv_path = dir.join("diagnostics.csv");
        motile_mesh::io::write_atomic(&csv_path, kept.as_bytes())?;
        let csv = std::fs::OpenOptions::new()
            .append(true)
            .open(&csv_path)
            .map_err(|e| Self::io(IoAction::Write, &csv_path, e))?;
        let pvd = if options.output_every > 0 {
            let t = step as f64 * model.tau();
            let path = dir.join(format!("{}.pvd", model.name()));
            // The fields of the checkpoint's step were written off the cadence if that step
            // ended the earlier run; an uninterrupted run continuing past it has no such data
            // set, so it goes (entry and file) unless this run ends there too.
            let total = num_steps(options.t_end, model.tau())?;
            let keep_at_t = step == 0 || step == total || step.is_multiple_of(options.output_every);
            let mut entries = motile_mesh::io::read_pvd(&path)?;
            let dropped: Vec<String> = entries
                .iter()
                .filter(|e| e.time == t && !keep_at_t)
                .map(|e| e.file.clone())
                .collect();
            entries.retain(|e| e.time < t || (e.time == t && keep_at_t));
            let pvd = PvdWriter::with_entries(&path, entries)?;
            for file in dropped {
                let f = dir.join(&file);
                match std::fs::remove_file(&f) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => return Err(Self::io(IoAction::Remove, &f, e)),
                }
            }
            Some(pvd)
        } else {
            None
        };
        Ok(Self {
            dir: Some(dir),
            csv: Some(csv),
            csv_buffer: String::new(),
            pvd,
            vtu: VtuWriter::new(options.vtu_format),
        })
    }

    fn row(&mut self, step: usize, time: f64, values: &[f64]) -> Result<(), ModelError> {
        use std::fmt::Write as _;
        if self.csv.is_none() {
            return Ok(());
        }
        // `{}` prints the shortest representation that reads back to the same f64.
        let _ = write!(self.csv_buffer, "{step},{time}");
        for v in values {
            let _ = write!(self.csv_buffer, ",{v}");
        }
        self.csv_buffer.push('\n');
        if self.csv_buffer.len() > 1 << 16 {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), ModelError> {
        if let (Some(csv), Some(dir)) = (self.csv.as_mut(), self.dir.as_ref()) {
            csv.write_all(self.csv_buffer.as_bytes())
                .and_then(|()| csv.flush())
                .map_err(|e| Self::io(IoAction::Write, &dir.join("diagnostics.csv"), e))?;
        }
        self.csv_buffer.clear();
        Ok(())
    }

    fn fields(&mut self, model: &dyn Model) -> Result<(), ModelError> {
        self.flush()?;
        let (Some(dir), Some(pvd)) = (self.dir.as_ref(), self.pvd.as_mut()) else {
            return Ok(());
        };
        let name = format!("{}_{:06}.vtu", model.name(), model.steps_taken());
        self.vtu
            .write(dir.join(&name), model.mesh(), &model.fields())?;
        pvd.add(model.time(), &name)?;
        Ok(())
    }

    fn checkpoint(&mut self, model: &dyn Model) -> Result<(), ModelError> {
        self.flush()?;
        let Some(dir) = self.dir.as_ref() else {
            return Ok(());
        };
        let state = model.save_state();
        let text = serde_json::to_string(&state).map_err(|e| ModelError::Checkpoint {
            reason: format!("cannot encode the state: {e}"),
        })?;
        motile_mesh::io::write_atomic(&dir.join("checkpoint.json"), text.as_bytes())?;
        Ok(())
    }

    fn finish(&mut self, summary: &Value) -> Result<(), ModelError> {
        self.flush()?;
        let Some(dir) = self.dir.as_ref() else {
            return Ok(());
        };
        let text = serde_json::to_string_pretty(summary).map_err(|e| ModelError::Checkpoint {
            reason: format!("cannot encode the summary: {e}"),
        })?;
        motile_mesh::io::write_atomic(&dir.join("summary.json"), text.as_bytes())?;
        Ok(())
    }
}
