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

/// Builds model `name` from a configuration document (defaults fill what it leaves out).
///
/// Relative paths in the document (mesh and initial-data files) are taken relative to `base`.
///
/// # Errors
/// [`ModelError::Config`] for an unknown model, unknown keys or values out of range, and the
/// model's set-up errors.
pub fn prepare(
    name: &str,
    mut doc: toml::Table,
    base: Option<&Path>,
) -> Result<Prepared, ModelError> {
    if let Some(toml::Value::String(m)) = doc.get("model")
        && m != name
    {
        return Err(ModelError::invalid(
            "model",
            format!("the configuration is for '{m}', not '{name}'"),
        ));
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
            cfg.validate()?;
            let (mesh, warnings) = cfg.mesh.build()?;
            let model = SchnakenbergModel::on_mesh(&cfg, mesh)?;
            Ok(Prepared {
                model: Box::new(model),
                options: options(cfg.time.end(), &cfg.output),
                resolved: config::to_toml(&cfg)?,
                plots: vec![PlotSpec {
                    file: "rate.png",
                    title: "Schnakenberg: rate of change ||(w^{n+1} - w^n)/tau||_L2",
                    y_label: "L2 norm of the rate",
                    series: &["rate_u_l2", "rate_v_l2"],
                    log_y: true,
                }],
                plot: cfg.output.plot,
                warnings,
            })
        }
        "biochemical" => {
            let mut cfg = config::interpret_over(&BiochemicalConfig::default(), doc, None)?;
            if let Some(base) = base {
                resolve_paths(&mut cfg.mesh, base);
                if let BiochemicalInitial::File { path, .. } = &mut cfg.initial {
                    *path = rebase(path, base);
                }
            }
            cfg.validate()?;
            let (mesh, warnings) = cfg.mesh.build()?;
            let model = BiochemicalModel::on_mesh(&cfg, mesh)?;
            Ok(Prepared {
                model: Box::new(model),
                options: options(cfg.time.end(), &cfg.output),
                resolved: config::to_toml(&cfg)?,
                plots: vec![PlotSpec {
                    file: "mass.png",
                    title: "Biochemical: total myosin, F-actin and the monomer pool",
                    y_label: "integral / concentration",
                    series: &["myosin_total", "actin_total", "rho_cyt"],
                    log_y: false,
                }],
                plot: cfg.output.plot,
                warnings,
            })
        }
        other => Err(ModelError::invalid(
            "model",
            format!("unknown model '{other}' (known: {})", MODELS.join(", ")),
        )),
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
