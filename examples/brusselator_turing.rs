//! Turing analysis of your own kinetics: the Brusselator, checked against the discrete scheme.
//!
//! The problem: `u_t = Δu + a − (b + 1)u + u²v`, `v_t = d Δv + bu − u²v` with `a = 3`, `b = 8`,
//! `d = 10`, zero-flux boundary, on the square `[0, 4]²`. Only `F` is written below: the
//! homogeneous steady state (`(a, b/a) = (3, 8/3)`) is found by Newton's method and the
//! Jacobian by central differences, the defaults of the `Reaction` trait.
//!
//! What it prints: the Turing conditions, the unstable band of `k²` and the fastest-growing
//! `k²` from the dispersion relation; then, for the 12 lowest Neumann modes of the Q1 mesh
//! (16×16 cells), the exact `k² = (π/4)²(i² + j²)`, the discrete `k_h²`, the theory's rate
//! `Re λ(k_h²)` and the rate measured by running the linearised 2-SBDF scheme (τ = 10⁻³) from
//! that mode. The run ends with checks, failing the example if one does not hold: the steady
//! state is `(3, 8/3)` to 1e-10, every measured rate equals the exact 2-SBDF rate of its
//! mode to 1e-8 relative and the theory's to 1e-3, and the growing modes are exactly those
//! with `k_h²` inside the band.
//!
//! Usage: `cargo run --release --example brusselator_turing`.

use motile::fem::{Assembler, forms};
use motile::mesh::rectangle;
use motile::models::kinetics::Reaction;
use motile::models::turing::TuringAnalysis;
use motile::models::turing::discrete::{LinearisedSbdf2, dispersion_table, neumann_eigenpairs};
use motile::models::turing::spectrum::rectangle_neumann;

/// Brusselator kinetics `F(u, v) = (a − (b + 1)u + u²v, bu − u²v)`.
struct Brusselator {
    a: f64,
    b: f64,
}

impl Reaction<2> for Brusselator {
    const SPECIES: [&'static str; 2] = ["u", "v"];

    fn react(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        let uuv = u * u * v;
        [self.a - (self.b + 1.0) * u + uuv, self.b * u - uuv]
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (a, b, d) = (3.0, 8.0, 10.0);
    let kinetics = Brusselator { a, b };
    let analysis = TuringAnalysis::of(&kinetics, [1.0, d], [2.5, 3.0])?;
    let [us, vs] = analysis.steady_state;
    let c = analysis.conditions();
    println!("Brusselator a = {a}, b = {b}, d = {d}: steady state ({us:.12}, {vs:.12})");
    println!(
        "  tr J = {:.6}, det J = {:.6}: stable without diffusion {}; Turing unstable {}",
        c.trace,
        c.determinant,
        c.stable_without_diffusion,
        c.is_turing_unstable()
    );
    let (k2_lo, k2_hi) = analysis.unstable_band().ok_or("no unstable band")?;
    let fastest = analysis.fastest_growing();
    println!(
        "  unstable band {k2_lo:.6} < k² < {k2_hi:.6}; fastest k² = {:.6} (rate {:.6})",
        fastest.k2, fastest.rate
    );

    // The discrete test on [0, 4]² with 16×16 Q1 cells.
    let side = 4.0;
    let mesh = rectangle([0.0, 0.0], [side, side], 16, 16)?;
    let mut asm = Assembler::scalar(&mesh)?;
    let m = asm.bilinear(&mesh, forms::mass())?;
    let stiff = asm.bilinear(&mesh, forms::laplace())?;
    let count = 12;
    let modes = neumann_eigenpairs(&m, &stiff, count)?;
    let exact: Vec<f64> = rectangle_neumann(side, side, count)?
        .iter()
        .map(|e| e.k2)
        .collect();
    let tau = 1e-3;
    let scheme = LinearisedSbdf2::new(&analysis, &m, &stiff, tau)?;
    let rows = dispersion_table(&scheme, &modes, Some(&exact), 400, 1e-6)?;
    println!(
        "{:>4} {:>10} {:>10} {:>12} {:>12} {:>10}",
        "mode", "k² exact", "k_h²", "Re λ(k_h²)", "measured", "rel. diff"
    );
    for r in &rows {
        println!(
            "{:>4} {:>10.5} {:>10.5} {:>12.6} {:>12.6} {:>10.2e}",
            r.index,
            r.k2_exact.unwrap_or(f64::NAN),
            r.k2_h,
            r.rate_theory,
            r.measured.rate,
            r.rel_diff_theory
        );
    }

    // The checks.
    let steady_ok = (us - a).abs() < 1e-10 && (vs - b / a).abs() < 1e-10;
    if !steady_ok {
        return Err(format!("steady state ({us}, {vs}), expected ({a}, {})", b / a).into());
    }
    for r in &rows {
        let agrees = r.rel_diff_sbdf2 < 1e-8 && r.rel_diff_theory < 1e-3;
        if !agrees {
            return Err(format!(
                "mode {}: measured {} against 2-SBDF {} and theory {}",
                r.index, r.measured.rate, r.rate_sbdf2, r.rate_theory
            )
            .into());
        }
        let in_band = k2_lo < r.k2_h && r.k2_h < k2_hi;
        let grows = r.measured.rate > 0.0;
        if grows != in_band {
            return Err(format!(
                "mode {} (k_h² = {}): grows {grows}, inside the band {in_band}",
                r.index, r.k2_h
            )
            .into());
        }
    }
    let growing = rows.iter().filter(|r| r.measured.rate > 0.0).count();
    println!(
        "checks passed: {growing} of {count} modes grow, exactly those inside the band; rates agree with 2-SBDF to 1e-8"
    );
    Ok(())
}
