//! `motile dispersion schnakenberg`: the Turing analysis of the Schnakenberg kinetics (steady
//! state, Jacobian, conditions (3.2.25)–(3.2.26), the band where h(k²) < 0, fastest mode) and the discrete
//! dispersion test on a Q1 mesh of the unit disk or the unit square: for each of the lowest
//! discrete Neumann modes, `k_h²`, the theory's `λ(k_h²)`, the exact 2-SBDF rate and the rate
//! measured from a run of the linearised scheme.

use clap::{Args, Subcommand, ValueEnum};
use motile::mesh::{self, Point2, QuadMesh};
use motile::models::Schnakenberg;
use motile::models::turing::discrete::{
    LinearisedSbdf2, ModeRow, disk_mode_content, dispersion_table, mass_and_stiffness, match_modes,
    neumann_eigenpairs, rectangle_mode_content,
};
use motile::models::turing::spectrum::{ExactMode, disk_neumann, unit_square_neumann};
use motile::models::turing::{Complex, TuringAnalysis};
use serde_json::{Value, json};

use crate::report::{CliResult, Fixed, Num, print_json};

/// Largest number of mesh nodes for the dense eigensolver (about 1 GB and a minute at 6000).
const MAX_NODES: usize = 6000;

/// Arguments of `motile dispersion`.
#[derive(Args, Debug)]
pub struct DispersionArgs {
    #[command(subcommand)]
    which: Which,
}

#[derive(Subcommand, Debug)]
enum Which {
    /// Schnakenberg kinetics γ(a − u + u²v, b − u²v) with diffusivities (1, d) (thesis §3.2.2).
    Schnakenberg(SchnakenbergArgs),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Domain {
    /// The unit disk (deal.II hyper_ball), exact k² = j'_{m,n}².
    Disk,
    /// The unit square, exact k² = π²(i² + j²).
    Square,
}

#[derive(Args, Debug)]
struct SchnakenbergArgs {
    /// The domain.
    #[arg(long, value_enum, default_value_t = Domain::Disk)]
    domain: Domain,
    /// Refinement: the disk has 5·4^R cells, the square 2^(R+1) × 2^(R+1).
    #[arg(long, short, default_value_t = 4)]
    refine: u32,
    /// Number of discrete modes, from the lowest k_h² (the constant mode) up (at most the
    /// number of mesh nodes; more is cut to that with a warning).
    #[arg(long, default_value_t = 12)]
    modes: usize,
    /// Reaction strength γ (the thesis uses 29 and 100).
    #[arg(long, default_value_t = 29.0, allow_negative_numbers = true)]
    gamma: f64,
    /// Parameter a.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    a: f64,
    /// Parameter b.
    #[arg(long, default_value_t = 0.9, allow_negative_numbers = true)]
    b: f64,
    /// Diffusivity ratio d.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    d: f64,
    /// Time step of the 2-SBDF runs (the thesis uses 2e-3).
    #[arg(long, default_value_t = 2e-3, allow_negative_numbers = true)]
    tau: f64,
    /// Minimum number of steps per run, at most 10^7 (below 40 taken as 40; doubled, up to 16×,
    /// until the measured rate settles).
    #[arg(long, default_value_t = 400)]
    steps: usize,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
}

/// Runs `motile dispersion`.
pub fn run(args: DispersionArgs) -> CliResult {
    match args.which {
        Which::Schnakenberg(a) => schnakenberg(&a),
    }
}

/// The number of nodes of the mesh of refinement `refine` (`None` beyond `u128`): the disk has
/// 5·4^R cells and 2^(R+1) boundary nodes, so 5·4^R + 2^(R+1) + 1 nodes; the square has
/// (2^(R+1) + 1)² nodes.
fn node_count(domain: Domain, refine: u32) -> Option<u128> {
    let side = 2u128.checked_pow(refine.checked_add(1)?)?;
    match domain {
        Domain::Disk => 5u128
            .checked_mul(4u128.checked_pow(refine)?)?
            .checked_add(side + 1),
        Domain::Square => (side + 1).checked_mul(side + 1),
    }
}

/// The refusal of a mesh too fine for the dense eigensolver, the same whatever the refinement:
/// the node count (if known), the limit and the finest refinement within it.
fn too_fine(domain: Domain, refine: u32, nodes: Option<u128>) -> crate::report::CliError {
    let finest = (0..refine)
        .rev()
        .find(|&r| node_count(domain, r).is_some_and(|n| n <= MAX_NODES as u128))
        .unwrap_or(0);
    let nodes = nodes.map_or_else(|| "more than 10^38".to_string(), |n| n.to_string());
    let domain = match domain {
        Domain::Disk => "disk",
        Domain::Square => "square",
    };
    format!(
        "--refine {refine} is too fine for the dense eigensolver: the {domain} would have {nodes} \
         nodes, its limit is {MAX_NODES} (use --refine {finest} or less)"
    )
    .into()
}

fn build_mesh(domain: Domain, refine: u32) -> CliResult<QuadMesh> {
    let nodes = node_count(domain, refine);
    if nodes.is_none_or(|n| n > MAX_NODES as u128) {
        return Err(too_fine(domain, refine, nodes));
    }
    Ok(match domain {
        Domain::Disk => mesh::disk(Point2::origin(), 1.0, refine)?,
        Domain::Square => {
            let n = 1usize << (refine + 1);
            mesh::rectangle([0.0, 0.0], [1.0, 1.0], n, n)?
        }
    })
}

fn exact_modes(domain: Domain, count: usize) -> CliResult<Vec<ExactMode>> {
    Ok(match domain {
        Domain::Disk => disk_neumann(1.0, count)?,
        Domain::Square => unit_square_neumann(count),
    })
}

fn schnakenberg(args: &SchnakenbergArgs) -> CliResult {
    let kin = Schnakenberg {
        a: args.a,
        b: args.b,
        d: args.d,
        gamma: args.gamma,
    };
    kin.validate()?;
    if args.modes == 0 {
        return Err("--modes must be at least 1".into());
    }
    let an = TuringAnalysis::of(&kin, kin.diffusivities(), [args.a + args.b, 1.0])?;
    let cond = an.conditions();
    let band = an.unstable_band();
    let fastest = an.fastest_growing();

    let mesh = build_mesh(args.domain, args.refine)?;
    let nodes = mesh.num_vertices();
    if nodes > MAX_NODES {
        return Err(too_fine(args.domain, args.refine, Some(nodes as u128)));
    }
    let count = args.modes.min(nodes);
    if count < args.modes {
        errln!(
            "warning: --modes {}: the mesh has {nodes} nodes, so {count} modes are computed",
            args.modes
        );
    }
    let (m, a) = mass_and_stiffness(&mesh)?;
    let modes = neumann_eigenpairs(&m, &a, count)?;
    // Exact modes matched by content (angular order, or {i, j}), not by position: the mesh
    // can order close eigenvalues differently from the exact ones. Three times as many exact
    // modes as discrete ones leave every family room for its members.
    let exact_all = exact_modes(args.domain, 3 * count + 8)?;
    let points: Vec<[f64; 2]> = mesh.vertices().iter().map(|p| [p.x, p.y]).collect();
    let weights = m.row_sums();
    let top = exact_all
        .iter()
        .map(|e| e.first.max(e.second))
        .max()
        .unwrap_or(0)
        + 2;
    let content = match args.domain {
        Domain::Disk => disk_mode_content(&points, &weights, [0.0, 0.0], &modes, top)?,
        Domain::Square => {
            rectangle_mode_content(&points, &weights, [0.0, 0.0], [1.0, 1.0], &modes, top)?
        }
    };
    let exact = match_modes(&content, &exact_all, args.domain == Domain::Disk);
    let scheme = LinearisedSbdf2::new(&an, &m, &a, args.tau)?;
    let mut rows = dispersion_table(&scheme, &modes, None, args.steps, 1e-6)?;
    for (r, e) in rows.iter_mut().zip(&exact) {
        r.k2_exact = e.map(|e| e.k2);
    }
    let spurious: Vec<String> = rows
        .iter()
        .filter(|r| r.rate_sbdf2 > 0.0 && r.rate_theory < 0.0)
        .map(|r| r.index.to_string())
        .collect();
    if !spurious.is_empty() {
        errln!(
            "warning: 2-SBDF grows modes the theory damps ({}): tau = {} is too large for these \
             kinetics",
            spurious.join(", "),
            args.tau
        );
    }

    let domain = match args.domain {
        Domain::Disk => "disk",
        Domain::Square => "square",
    };
    let label = |e: &Option<ExactMode>| match (e, args.domain) {
        (Some(e), Domain::Disk) => format!("m={},n={}", e.first, e.second),
        (Some(e), Domain::Square) => format!("i={},j={}", e.first, e.second),
        (None, _) => "?".to_string(),
    };
    if args.json {
        let table: Vec<Value> = rows
            .iter()
            .zip(&exact)
            .map(|(r, e)| {
                let mut v = serde_json::to_value(r).unwrap_or(Value::Null);
                if let Value::Object(o) = &mut v {
                    o.insert("label".into(), json!(label(e)));
                }
                v
            })
            .collect();
        return print_json(&json!({
            "kinetics": kin,
            "diffusivity": an.diffusivity,
            "steady_state": an.steady_state,
            "jacobian": an.jacobian,
            "conditions": cond,
            "turing_unstable": cond.is_turing_unstable(),
            "band": band,
            "fastest": fastest,
            "domain": domain,
            "refine": args.refine,
            "cells": mesh.num_cells(),
            "nodes": nodes,
            "tau": args.tau,
            "modes": table,
        }));
    }

    let yes = |b: bool| if b { "yes" } else { "no" };
    let [u, v] = an.steady_state;
    let j = an.jacobian;
    outln!(
        "Schnakenberg a = {}, b = {}, d = {}, gamma = {}; diffusivities (1, {})",
        Num(kin.a),
        Num(kin.b),
        Num(kin.d),
        Num(kin.gamma),
        Num(kin.d)
    )?;
    outln!("steady state       (u*, v*) = ({}, {})", Num(u), Num(v))?;
    outln!(
        "jacobian           J = [[{}, {}], [{}, {}]]",
        Fixed(j[0][0], 6),
        Fixed(j[0][1], 6),
        Fixed(j[1][0], 6),
        Fixed(j[1][1], 6)
    )?;
    outln!(
        "no diffusion       tr J = {} < 0, det J = {} > 0: stable {}",
        Fixed(cond.trace, 6),
        Fixed(cond.determinant, 6),
        yes(cond.stable_without_diffusion)
    )?;
    outln!(
        "with diffusion     d_v J11 + d_u J22 = {} > 0, (.)² − 4 d_u d_v det J = {} > 0: unstable {}",
        Fixed(cond.kappa, 6),
        Fixed(cond.discriminant, 6),
        yes(cond.unstable_with_diffusion)
    )?;
    outln!("turing unstable    {}", yes(cond.is_turing_unstable()))?;
    match band {
        Some((k1, k2)) => outln!(
            "band h(k²) < 0     {} < k² < {}",
            Fixed(k1, 6),
            Fixed(k2, 6)
        )?,
        None => outln!("band h(k²) < 0     none")?,
    }
    outln!(
        "fastest mode       k² = {}, Re λ = {}",
        Fixed(fastest.k2, 6),
        Fixed(fastest.rate, 6)
    )?;
    outln!(
        "mesh               {domain}, refine {}, {} cells, {nodes} nodes; tau = {}",
        args.refine,
        mesh.num_cells(),
        Num(args.tau)
    )?;
    outln!()?;
    outln!(
        "{:>4} {:>10} {:>12} {:>12} {:>24} {:>13} {:>13} {:>13} {:>10} {:>10}",
        "mode",
        "label",
        "k² exact",
        "k_h²",
        "λ(k_h²) (larger root)",
        "λ theory",
        "λ 2-SBDF",
        "λ measured",
        "rel/theory",
        "rel/SBDF2"
    )?;
    for (r, e) in rows.iter().zip(&exact) {
        print_row(r, &label(e))?;
    }
    if rows.iter().any(|r| !r.measured.settled) {
        outln!(
            "* not settled: the measured rate moved by more than 1e-10 (1 + |rate|) between \
             the last two windows of the longest run"
        )?;
    }
    let unstable: Vec<String> = rows
        .iter()
        .zip(&exact)
        .filter(|(r, _)| r.measured.rate > 0.0)
        .map(|(r, e)| format!("{} ({})", r.index, label(e)))
        .collect();
    outln!()?;
    outln!(
        "growing modes (measured): {}",
        if unstable.is_empty() {
            "none".to_string()
        } else {
            unstable.join(", ")
        }
    )?;
    Ok(())
}

fn fmt_complex(z: Complex) -> String {
    if z.im == 0.0 {
        Fixed(z.re, 6).to_string()
    } else {
        format!("{} ± {}i", Fixed(z.re, 4), Fixed(z.im.abs(), 4))
    }
}

fn print_row(r: &ModeRow, label: &str) -> CliResult {
    outln!(
        "{:>4} {:>10} {:>12} {:>12} {:>24} {:>13} {:>13} {:>13} {:>10.2e} {:>10.2e}{}",
        r.index,
        label,
        Fixed(r.k2_exact.unwrap_or(f64::NAN), 6),
        Fixed(r.k2_h, 6),
        fmt_complex(r.lambda[0]),
        Fixed(r.rate_theory, 8),
        Fixed(r.rate_sbdf2, 8),
        Fixed(r.measured.rate, 8),
        r.rel_diff_theory,
        r.rel_diff_sbdf2,
        if r.measured.settled { "" } else { " *" }
    )
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The node counts the limit is checked with are those of the meshes.
    #[test]
    fn node_count_is_that_of_the_mesh() {
        for domain in [Domain::Disk, Domain::Square] {
            for r in 0..=5 {
                let nodes = build_mesh(domain, r).unwrap().num_vertices() as u128;
                assert_eq!(node_count(domain, r), Some(nodes), "{domain:?} r = {r}");
            }
        }
        assert_eq!(node_count(Domain::Disk, 200), None);
    }
}
