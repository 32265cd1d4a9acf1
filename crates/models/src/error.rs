//! The error type of `motile-models`.

/// Result alias of this crate.
pub type Result<T, E = ModelError> = std::result::Result<T, E>;

/// Everything that can go wrong in a model, its parameters or its analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A parameter is out of its admissible range or not finite.
    #[error("invalid parameter {name} = {}: {reason}", Num(*value))]
    InvalidParameter {
        /// Name of the parameter, as in the parameter struct.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// Newton's method for a homogeneous steady state `F(u) = 0` did not converge.
    #[error(
        "newton iteration for the homogeneous steady state did not converge after {iterations} \
         iterations (residual {residual:e})"
    )]
    SteadyStateNotFound {
        /// Iterations done.
        iterations: usize,
        /// Max-norm of `F` at the last iterate.
        residual: f64,
    },
    /// The Jacobian of the kinetics is singular (or not finite) at a Newton iterate.
    #[error("singular jacobian of the kinetics at newton iteration {iteration}")]
    SingularJacobian {
        /// The Newton iteration at which the linear solve failed.
        iteration: usize,
    },
    /// Two matrices or vectors that must match in size do not.
    #[error("{what}: expected size {expected}, found {found}")]
    DimensionMismatch {
        /// What was being compared.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        found: usize,
    },
    /// A sparse or dense factorisation failed (the matrix is not symmetric positive definite).
    #[error("factorisation of {matrix} failed (not symmetric positive definite?)")]
    Factorisation {
        /// Which matrix.
        matrix: &'static str,
    },
    /// The dense symmetric eigensolver failed to converge.
    #[error("eigensolver failed on the {size}x{size} transformed problem")]
    Eigensolver {
        /// Order of the dense problem.
        size: usize,
    },
    /// More eigenpairs were requested than the problem has.
    #[error("requested {requested} modes but only {available} are available")]
    TooManyModes {
        /// Number requested.
        requested: usize,
        /// Number available.
        available: usize,
    },
    /// A computed quantity became NaN or infinite.
    #[error("non-finite value in {what}{}", AtStep(*step))]
    NonFinite {
        /// What became non-finite.
        what: &'static str,
        /// The step of a time-stepped quantity (0: the initial data), `None` for the others
        /// (a steady state, an eigenvector).
        step: Option<usize>,
    },
    /// A root of a special function could not be bracketed or refined.
    #[error("could not locate zero {index} of J'_{order}")]
    BesselZero {
        /// Order m of the Bessel function.
        order: u32,
        /// Index n of the zero (1-based).
        index: u32,
    },
    /// A configuration error (malformed TOML, unknown key, value out of range).
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// Building, reading or writing a mesh failed.
    #[error(transparent)]
    Mesh(#[from] motile_mesh::MeshError),
    /// Assembly failed (for example a degenerate cell) at a step (0 during set-up).
    #[error("assembly failed at step {step} (t = {})", Num(*time))]
    Fem {
        /// The step being computed.
        step: usize,
        /// Its time.
        time: f64,
        /// The cause.
        #[source]
        source: motile_fem::FemError,
    },
    /// A linear solve or factorisation failed at a step (0 during set-up).
    #[error("linear solve failed at step {step} (t = {})", Num(*time))]
    Solver {
        /// The step being computed.
        step: usize,
        /// Its time.
        time: f64,
        /// The cause.
        #[source]
        source: motile_solvers::SolverError,
    },
    /// A field became NaN or infinite.
    #[error("non-finite value in field {field} at step {step} (t = {})", Num(*time))]
    NonFiniteField {
        /// The step.
        step: usize,
        /// Its time.
        time: f64,
        /// The field.
        field: String,
    },
    /// The state left the range in which the model means anything (a negative monomer pool):
    /// the time step is too large for the kinetics.
    #[error("unphysical state at step {step} (t = {}): {reason}", Num(*time))]
    Unphysical {
        /// The step.
        step: usize,
        /// Its time.
        time: f64,
        /// What is wrong.
        reason: String,
    },
    /// A diagnostic became NaN or infinite (the fields may still be finite, e.g. a rate that
    /// overflows); the step's CSV row is not written.
    #[error("non-finite diagnostic {name} = {value} at step {step} (t = {})", Num(*time))]
    NonFiniteDiagnostic {
        /// The step.
        step: usize,
        /// Its time.
        time: f64,
        /// The diagnostic (its CSV column).
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A model cannot be run by the driver as it describes itself: its name is not a file
    /// name, its diagnostic names would not make a CSV header, or a step did not advance
    /// `steps_taken` by one or changed the diagnostics' names (see [`crate::driver::run`]).
    #[error("the model cannot be run: {reason}")]
    InvalidModel {
        /// What is wrong, naming the name.
        reason: String,
    },
    /// Initial data cannot be used.
    #[error("invalid initial data: {reason}")]
    InitialData {
        /// What is wrong.
        reason: String,
    },
    /// A checkpoint cannot be written, read or applied.
    #[error("checkpoint: {reason}")]
    Checkpoint {
        /// What is wrong.
        reason: String,
    },
    /// A file of an earlier run (to resume it) cannot be read.
    #[error("cannot read {path}")]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// An output file or directory cannot be created, written or removed: `cannot create
    /// DIR`, `cannot write FILE`, `cannot remove FILE`.
    #[error("cannot {action} {}", path.display())]
    Io {
        /// What was attempted.
        action: motile_mesh::IoAction,
        /// The file or directory.
        path: std::path::PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

impl ModelError {
    /// A configuration value out of range.
    pub fn invalid(key: &str, reason: impl Into<String>) -> Self {
        Self::Config(crate::config::ConfigError::Invalid {
            key: key.into(),
            reason: reason.into(),
        })
    }
}

/// An error and its `source()` chain on one line: `outer: cause: root cause`.
pub fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}

/// Numbers in messages: scientific notation where `{}` would be long (see
/// [`motile_mesh::Num`]).
pub(crate) use motile_mesh::Num;

/// `" at step N"` for a time-stepped quantity, nothing for the others.
struct AtStep(Option<usize>);

impl std::fmt::Display for AtStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(step) => write!(f, " at step {step}"),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ModelError;

    /// A non-finite value names its step only for a time-stepped quantity (step 0 is the
    /// initial data, which is one).
    #[test]
    fn non_finite_names_a_step_only_when_there_is_one() {
        let e = |step| ModelError::NonFinite {
            what: "mode amplitude",
            step,
        };
        assert_eq!(e(None).to_string(), "non-finite value in mode amplitude");
        assert_eq!(
            e(Some(0)).to_string(),
            "non-finite value in mode amplitude at step 0"
        );
        assert_eq!(
            e(Some(12)).to_string(),
            "non-finite value in mode amplitude at step 12"
        );
    }
}
