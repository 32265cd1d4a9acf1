//! Building any model by name from a configuration document: what `motile run` uses.

use std::path::{Path, PathBuf};

use crate::biochemical::{BiochemicalConfig, BiochemicalInitial, BiochemicalModel};
use crate::config::{self, VtuEncoding};
use crate::driver::RunOptions;
use crate::error::ModelError;
use crate::model::Model;
use crate::schnakenberg::{SchnakenbergConfig, SchnakenbergModel};

/// The models that `motile run` knows.
pub const MODELS: &[&str] = &["schnakenberg", "biochemical"];

/// A plot drawn after a run from the diagnostics history.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// File name in the output directory.
    pub file: &'static str,
    /// Title.
    pub title: &'static str,
    /// Label of the y axis.
    pub y_label: &'static str,
    /// Diagnostics drawn against time.
    pub series: &'static [&'static str],
    /// Logarithmic y axis.
    pub log_y: bool,
}

/// A model built from a configuration, with everything the driver and the CLI need.
pub struct Prepared {
    /// The model at its initial data.
    pub model: Box<dyn Model + Send>,
    /// Driver options (without an output directory).
    pub options: RunOptions,
    /// The fully resolved configuration as TOML (re-runnable).
    pub resolved: String,
    /// Plots of the time series that matter for this model.
    pub plots: Vec<PlotSpec>,
    /// Whether plots are wanted.
    pub plot: bool,
    /// Notes from building (for example reoriented cells of a mesh file).
    pub warnings: Vec<String>,
}

/// A configuration interpreted and validated, before anything is built.
enum Config {
    Schnakenberg(SchnakenbergConfig),
    Biochemical(BiochemicalConfig),
}

impl Config {
    fn time(&self) -> &config::TimeConfig {
        match self {
            Self::Schnakenberg(c) => &c.time,
            Self::Biochemical(c) => &c.time,
        }
    }
    fn time_mut(&mut self) -> &mut config::TimeConfig {
        match self {
            Self::Schnakenberg(c) => &mut c.time,
            Self::Biochemical(c) => &mut c.time,
        }
    }
    fn to_toml(&self) -> Result<String, ModelError> {
        Ok(match self {
            Self::Schnakenberg(c) => config::to_toml(c)?,
            Self::Biochemical(c) => config::to_toml(c)?,
        })
    }
}

/// Interprets and validates a document of model `name` (relative paths rebased on `base`).
fn interpret(name: &str, doc: toml::Table, base: Option<&Path>) -> Result<Config, ModelError> {
    let cfg = read_config(name, doc, base)?;
    match &cfg {
        Config::Schnakenberg(c) => c.validate()?,
        Config::Biochemical(c) => c.validate()?,
    }
    Ok(cfg)
}

/// Interprets a document of model `name` (relative paths rebased on `base`): keys and types
/// checked, values not validated.
fn read_config(
    name: &str,
    mut doc: toml::Table,
    base: Option<&Path>,
) -> Result<Config, ModelError> {
    match doc.get("model") {
        Some(toml::Value::String(m)) if m != name => {
            return Err(ModelError::invalid(
                "model",
                format!("the configuration is for '{m}', not '{name}'"),
            ));
        }
        Some(toml::Value::String(_)) | None => {}
        // Replaced below by the name: a value of another type was ignored.
        Some(other) => {
            return Err(config::ConfigError::Toml {
                origin: None,
                message: format!(
                    "invalid type: {}, expected the model's name (a string: \"{name}\") in \
                     `model`",
                    config::unexpected(other)
                ),
            }
            .into());
        }
    }
    doc.insert("model".into(), toml::Value::String(name.into()));
    match name {
        "schnakenberg" => {
            let mut cfg = config::interpret_over(&SchnakenbergConfig::default(), doc, None)?;
            if let Some(base) = base {
                resolve_paths(&mut cfg.mesh, base);
                if let crate::schnakenberg::SchnakenbergInitial::File { path, .. } =
                    &mut cfg.initial
                {
                    *path = rebase(path, base);
                }
            }
            Ok(Config::Schnakenberg(cfg))
        }
        "biochemical" => {
            let mut cfg = config::interpret_over(&BiochemicalConfig::default(), doc, None)?;
            if let Some(base) = base {
                resolve_paths(&mut cfg.mesh, base);
                if let BiochemicalInitial::File { path, .. } = &mut cfg.initial {
                    *path = rebase(path, base);
                }
            }
            Ok(Config::Biochemical(cfg))
        }
        other => Err(ModelError::invalid(
            "model",
            format!("unknown model '{other}' (known: {})", MODELS.join(", ")),
        )),
    }
}

/// Builds model `name` from a configuration document (defaults fill what it leaves out).
///
/// Relative paths in the document (mesh and initial-data files) are taken relative to `base`.
/// When `t_end` is not a whole number of steps, the warnings say how many steps the run takes
/// and where it ends (see [`config::TimeConfig::rounding_note`]). With `time.steps` given,
/// `t_end` is set to `steps · τ`, and a `t_end` the document sets to another time is named in
/// the warnings as ignored (see [`config::TimeConfig::settle_end`]).
///
/// # Errors
/// [`ModelError::Config`] for an unknown model, unknown keys or values out of range, and the
/// model's set-up errors.
pub fn prepare(name: &str, doc: toml::Table, base: Option<&Path>) -> Result<Prepared, ModelError> {
    prepare_with_limit(name, doc, base, motile_mesh::DEFAULT_MEMORY_LIMIT)
}

/// [`prepare`], refusing a run that would need more than `bytes_limit` bytes (see
/// [`config::check_run_size`]) before its mesh is built (for a mesh file, once it is read).
///
/// # Errors
/// As [`prepare`].
pub fn prepare_with_limit(
    name: &str,
    doc: toml::Table,
    base: Option<&Path>,
    bytes_limit: u128,
) -> Result<Prepared, ModelError> {
    let t_end_given = doc
        .get("time")
        .and_then(|t| t.as_table())
        .is_some_and(|t| t.contains_key("t_end"));
    let mut cfg = interpret(name, doc, base)?;
    let ignored = cfg.time_mut().settle_end(t_end_given);
    let resolved = cfg.to_toml()?;
    let rounding = cfg.time().rounding_note();
    let mut prepared = match cfg {
        Config::Schnakenberg(cfg) => {
            cfg.check_memory(None, bytes_limit)?;
            let (mesh, warnings) = cfg.mesh.build()?;
            cfg.check_memory(Some(mesh.num_cells()), bytes_limit)?;
            let model = SchnakenbergModel::on_mesh(&cfg, mesh)?;
            Prepared {
                model: Box::new(model),
                options: options(cfg.time.end(), &cfg.output),
                resolved,
                plots: vec![PlotSpec {
                    file: "rate.png",
                    title: "Schnakenberg: rate of change ||(w^{n+1} - w^n)/tau||_L2",
                    y_label: "L2 norm of the rate",
                    series: &["rate_u_l2", "rate_v_l2"],
                    log_y: true,
                }],
                plot: cfg.output.plot,
                warnings,
            }
        }
        Config::Biochemical(cfg) => {
            cfg.check_memory(None, bytes_limit)?;
            let (mesh, warnings) = cfg.mesh.build()?;
            cfg.check_memory(Some(mesh.num_cells()), bytes_limit)?;
            let model = BiochemicalModel::on_mesh(&cfg, mesh)?;
            Prepared {
                model: Box::new(model),
                options: options(cfg.time.end(), &cfg.output),
                resolved,
                plots: vec![PlotSpec {
                    file: "mass.png",
                    title: "Biochemical: total myosin, F-actin and the monomer pool",
                    y_label: "integral / concentration",
                    series: &["myosin_total", "actin_total", "rho_cyt"],
                    log_y: false,
                }],
                plot: cfg.output.plot,
                warnings,
            }
        }
    };
    prepared
        .warnings
        .extend(ignored.into_iter().chain(rounding));
    Ok(prepared)
}

/// The keys of a configuration that a resumed run may change: the end of the run, and what
/// only decides when checkpoints are taken and whether plots are drawn. Anything else (τ, the
/// scheme, the mesh, the parameters, the `.vtu` cadence and format, …) would make the
/// continued run differ from a run of its own `config.toml` from the start.
pub const RESUME_MAY_CHANGE: &[&str] = &[
    "time.t_end",
    "time.steps",
    "output.checkpoint_every",
    "output.plot",
];

/// Checks that `saved` (a run's `config.toml`, read from `origin`) is a complete resolved
/// configuration of model `name`: setting every key that its resolved form (the defaults
/// filled in, as [`Prepared::resolved`] writes it) has. An empty, truncated or hand-trimmed
/// file would otherwise take the defaults for what it lacks. Values are not validated here
/// (a truncated number may still be one).
///
/// # Errors
/// [`config::ConfigError::Incomplete`] naming `origin` and the first missing key;
/// [`config::ConfigError::Toml`] naming `origin` for unknown keys or wrong types.
pub fn check_complete(name: &str, saved: &toml::Table, origin: &Path) -> Result<(), ModelError> {
    let named = |e: ModelError| match e {
        ModelError::Config(config::ConfigError::Toml {
            origin: None,
            message,
        }) => config::ConfigError::Toml {
            origin: Some(origin.to_path_buf()),
            message,
        }
        .into(),
        other => other,
    };
    let resolved = read_config(name, saved.clone(), None)
        .and_then(|c| c.to_toml())
        .map_err(named)?;
    match config::first_missing(&resolved, saved)? {
        None => Ok(()),
        Some(key) => Err(config::ConfigError::Incomplete {
            key,
            origin: origin.to_path_buf(),
        }
        .into()),
    }
}

/// Checks that `resolved` (the resolved configuration of a continued run, as in
/// [`Prepared::resolved`]) is the configuration `saved` of the run being continued (its
/// `config.toml`, read from `origin`) but for [`RESUME_MAY_CHANGE`].
///
/// # Errors
/// [`config::ConfigError::Resume`] naming the first key that differs and both values;
/// those of [`check_complete`] if `saved` is not a complete configuration of model `name`.
pub fn check_resume(
    name: &str,
    saved: toml::Table,
    origin: &Path,
    resolved: &str,
) -> Result<(), ModelError> {
    check_complete(name, &saved, origin)?;
    let saved = interpret(name, saved, None)
        .and_then(|c| c.to_toml())
        .and_then(|text| Ok(config::parse_document(&text, Some(origin))?))?;
    let now = config::parse_document(resolved, None)?;
    match config::first_difference(&saved, &now, RESUME_MAY_CHANGE) {
        None => Ok(()),
        Some((key, before, after)) => {
            let show = |v: Option<toml::Value>| v.map_or("not set".to_string(), |v| v.to_string());
            Err(config::ConfigError::Resume {
                key,
                saved: show(before),
                now: show(after),
                origin: origin.to_path_buf(),
            }
            .into())
        }
    }
}

fn options(t_end: f64, out: &config::OutputConfig) -> RunOptions {
    RunOptions {
        t_end,
        output_every: out.every,
        checkpoint_every: out.checkpoint_every,
        vtu_format: match out.format {
            VtuEncoding::Binary => motile_mesh::io::VtuFormat::Binary,
            VtuEncoding::Ascii => motile_mesh::io::VtuFormat::Ascii,
        },
        out_dir: None,
    }
}

fn rebase(path: &Path, base: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        base.join(path)
    }
}

fn resolve_paths(mesh: &mut config::MeshConfig, base: &Path) {
    if let config::MeshConfig::File { path } = mesh {
        *path = rebase(path, base);
    }
}

/// Checks a configuration document of model `name` that includes the configuration file
/// `origin`: `file` is the document up to and including the file (a preset and the file), `doc`
/// the whole one (with the command line's overrides). When `doc` is invalid and `file` alone
/// gives the same error, the error is the file's and names it; otherwise (a valid document, or
/// an error of the overrides) nothing is reported here, and [`prepare`] reports it as before.
///
/// # Errors
/// The error of `doc`, naming `origin` (see [`config::ConfigError::in_file`]).
pub fn check_config_file(
    name: &str,
    file: &toml::Table,
    doc: &toml::Table,
    origin: &Path,
) -> Result<(), ModelError> {
    let Err(whole) = interpret(name, doc.clone(), None) else {
        return Ok(());
    };
    match interpret(name, file.clone(), None) {
        Err(ModelError::Config(e)) if e.to_string() == whole.to_string() => {
            Err(e.in_file(origin).into())
        }
        _ => Ok(()),
    }
}
