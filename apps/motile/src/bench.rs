//! `motile bench …`: timings of the numerical kernels, as a table or one JSON object.

use clap::{Args, Subcommand};
use motile::mesh::{QuadMesh, Vector2};
use motile::models::config::{self, apply_override};

use crate::report::CliResult;

mod assembly;
mod biochemical;
mod mesh;
mod schnakenberg;
mod solvers;

/// Arguments of `motile bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    which: Which,
}

#[derive(Subcommand, Debug)]
enum Which {
    /// Q1 mass and stiffness assembly: pattern + first assembly, and re-assembly after a move.
    Assembly(assembly::AssemblyBench),
    /// The thesis biochemical run (r = 5, τ = 2·10⁻³, 3000 steps), output off.
    Biochemical(biochemical::BiochemicalBench),
    /// Disk generation and a Lagrangian move with the quality check.
    Mesh(mesh::MeshBench),
    /// The thesis Schnakenberg run (r = 5, τ = 2·10⁻³, 5000 steps), output off.
    Schnakenberg(schnakenberg::SchnakenbergBench),
    /// Linear solvers on the disk: CG (Jacobi, SSOR, IC(0)), Cholesky, GMRES/BiCGSTAB+ILU(0), LU.
    Solvers(solvers::SolversBench),
}

/// Parses a count of steps or repetitions: a benchmark of nothing is a user error, not a
/// table of zeros (nor is a negative count a digit error).
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) if s.parse::<i128>().is_ok() => Err("must be at least 1".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Parses a time step: positive and finite (a τ of 0 benchmarks the mass matrix alone).
fn positive_finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(_) => Err("must be positive and finite".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Parses a finite number (a NaN would only surface as an assembly error).
fn finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err("must be finite".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// The minimum and the median (the upper one of an even count) of a sample of times; NaN for
/// none.
fn min_median(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (
        t.first().copied().unwrap_or(f64::NAN),
        t.get(t.len() / 2).copied().unwrap_or(f64::NAN),
    )
}

/// The threads the parallel kernels run on: rayon's pool (`RAYON_NUM_THREADS`, else one per
/// core).
fn threads() -> usize {
    rayon::current_num_threads()
}

/// The velocity the mesh and assembly benchmarks move their disks by: a rotation with a mild
/// radial stretch, `w = Bx = (−y + 0.1x, x + 0.1y)` at the nodes (smooth; a step of 10⁻³
/// inverts no cell). The benchmarks keep these nodal values for every move, so `k` moves of
/// `τ` map the nodes to `(I + kτB)x`.
fn rotation_and_stretch(mesh: &QuadMesh) -> Vec<Vector2<f64>> {
    mesh.vertices()
        .iter()
        .map(|p| Vector2::new(-p.y + 0.1 * p.x, p.x + 0.1 * p.y))
        .collect()
}

/// The keys a model benchmark sets itself (or that do not apply to it), with why a `--set`
/// may not change them: the output would label another run than the one timed.
const SET_BY_BENCH: &[(&str, &str)] = &[
    (
        "mesh",
        "the benchmark runs on the unit disk refined --refine times (use --refine)",
    ),
    (
        "time.steps",
        "the benchmark takes --steps steps (use --steps)",
    ),
    (
        "time.t_end",
        "the benchmark takes --steps steps (use --steps)",
    ),
    ("output", "the benchmark writes no output"),
];

/// The configuration document of a model benchmark: the `--set` overrides, then
/// `mesh.refine = refine`. An override of a key in [`SET_BY_BENCH`] is an error naming it.
fn model_document(refine: u32, sets: &[String]) -> CliResult<toml::Table> {
    let mut doc = toml::Table::new();
    for s in sets {
        apply_override(&mut doc, s)?;
    }
    for (key, why) in SET_BY_BENCH {
        if let Some(value) = config::lookup(&doc, key) {
            return Err(format!("--set {} is not allowed: {why}", first_leaf(key, value)).into());
        }
    }
    apply_override(&mut doc, &format!("mesh.refine={refine}"))?;
    Ok(doc)
}

/// The first dotted key below `key` that holds a value (`mesh.kind` in `mesh = {kind = …}`),
/// or `key` itself.
fn first_leaf(key: &str, value: &toml::Value) -> String {
    match value.as_table().and_then(|t| t.iter().next()) {
        Some((k, v)) => first_leaf(&format!("{key}.{k}"), v),
        None => key.to_string(),
    }
}

/// Runs a benchmark.
pub fn run(args: BenchArgs) -> CliResult {
    match args.which {
        Which::Assembly(a) => assembly::run(a),
        Which::Biochemical(a) => biochemical::run(a),
        Which::Mesh(a) => mesh::run(a),
        Which::Schnakenberg(a) => schnakenberg::run(a),
        Which::Solvers(a) => solvers::run(a),
    }
}

#[cfg(test)]
mod tests {
    use super::{at_least_one, finite, min_median, positive_finite};

    /// Counts: zero and negative numbers are "at least 1" errors, other text keeps the parse
    /// error; times and speeds name their condition.
    #[test]
    fn option_parsers_say_what_is_wrong() {
        assert_eq!(at_least_one("7"), Ok(7));
        for s in ["0", "-3", "-99999999999999999999"] {
            assert_eq!(at_least_one(s), Err("must be at least 1".into()), "{s}");
        }
        assert_eq!(
            at_least_one("abc"),
            Err("invalid digit found in string".into())
        );
        assert_eq!(
            at_least_one("1.5"),
            Err("invalid digit found in string".into())
        );
        assert_eq!(positive_finite("2e-3"), Ok(2e-3));
        for s in ["0", "-1", "inf", "NaN"] {
            assert_eq!(
                positive_finite(s),
                Err("must be positive and finite".into()),
                "{s}"
            );
        }
        assert_eq!(positive_finite("x"), Err("invalid float literal".into()));
        assert_eq!(finite("-4.5"), Ok(-4.5));
        assert_eq!(finite("-inf"), Err("must be finite".into()));
        assert_eq!(finite("x"), Err("invalid float literal".into()));
    }

    #[test]
    fn minimum_and_median() {
        assert_eq!(min_median(vec![3.0, 1.0, 2.0]), (1.0, 2.0));
        assert_eq!(min_median(vec![4.0, 3.0, 1.0, 2.0]), (1.0, 3.0));
        assert_eq!(min_median(vec![0.5]), (0.5, 0.5));
        let (a, b) = min_median(vec![]);
        assert!(a.is_nan() && b.is_nan());
    }
}
