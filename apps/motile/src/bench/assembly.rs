//! `motile bench assembly`: Q1 mass and stiffness matrices on the unit disk of refinement R
//! (default 9: 1,310,720 cells, about 11.8 million nonzeros each), 2×2 Gauss.
//!
//! - (a) `pattern_and_assembly_s`: a new [`Assembler`] (sparsity pattern and assembly plan),
//!   two matrices on its pattern and the first assembly of M and K;
//! - (b) `reassembly_s`: after moving the nodes (a rotation with a mild stretch, not timed),
//!   re-assembly of both M and K into the existing matrices.
//!
//! Both assemble M and K in one pass with the specialised element routine
//! ([`Assembler::mass_and_stiffness_into`], what a moving-mesh model does every step);
//! `reassembly_generic_s` times the same with the generic kernel interface
//! ([`Assembler::bilinear_many_into`]) and `reassembly_separate_s` two separate generic
//! `bilinear_into` calls.
//!
//! Each is repeated; the minimum is reported (and the median). The run checks that the three
//! ways give the same M and K (to 10⁻¹² of the largest entry) and that M sums to the area of
//! the (moved) disk.

use std::time::Instant;

use clap::Args;
use motile::fem::{Assembler, QPoint, ShapeFn, forms};
use motile::mesh::{self, Point2};
use motile::solvers::SparseMatrix;
use serde_json::json;

use crate::report::{CliResult, Secs, print_json};

/// Arguments of `motile bench assembly`.
#[derive(Args, Debug)]
pub struct AssemblyBench {
    /// Refinement of the unit disk (5: 5120 cells, 9: 1,310,720).
    #[arg(long, default_value_t = 9)]
    refine: u32,
    /// Repetitions of each timed operation; the minimum and median are reported.
    #[arg(long, default_value_t = 5, value_parser = super::at_least_one)]
    repeats: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// The integrands of M and K together, for one-pass assembly.
fn mass_and_stiffness(_: &QPoint<'_>, u: ShapeFn, v: ShapeFn) -> [f64; 2] {
    [u.value * v.value, u.grad.dot(&v.grad)]
}

/// A sanity check of the benchmark: `M` and `K` assembled by `how` (`got`) agree with the
/// specialised kernel's (`want`) to 10⁻¹² of each matrix's largest entry (the kernels add the
/// same terms in other orders).
fn same_matrices(how: &str, want: [&SparseMatrix; 2], got: [&SparseMatrix; 2]) -> CliResult {
    for ((name, a), b) in ["M", "K"].into_iter().zip(want).zip(got) {
        let scale = a.val().iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let diff = a
            .val()
            .iter()
            .zip(b.val())
            .map(|(x, y)| (x - y).abs())
            // The largest difference, NaN if any is (`f64::max` would drop it).
            .fold(0.0f64, |d, e| if e > d || e.is_nan() { e } else { d });
        if diff.is_nan() || diff > 1e-12 * scale {
            return Err(format!(
                "sanity check failed: {name} by {how} differs from mass_and_stiffness_into by {diff:e} (largest entry {scale:e})"
            )
            .into());
        }
    }
    Ok(())
}

/// A sanity check of the benchmark: the entries of `M` sum to `∫ 1 = area`, to 10⁻¹⁰
/// relative.
fn mass_sums_to_area(m: &SparseMatrix, area: f64) -> CliResult {
    let total: f64 = m.val().iter().sum();
    if (total - area).abs() > 1e-10 * area || total.is_nan() {
        return Err(format!("sanity check failed: M sums to {total}, the area is {area}").into());
    }
    Ok(())
}

/// Runs the assembly benchmark.
pub fn run(args: AssemblyBench) -> CliResult {
    let repeats = args.repeats;
    let mut mesh = mesh::disk(Point2::origin(), 1.0, args.refine)?;
    // (a) pattern + first assembly of M and K.
    let mut first = Vec::with_capacity(repeats);
    let mut pattern = Vec::with_capacity(repeats);
    let mut kept = None;
    for _ in 0..repeats {
        drop(kept.take());
        let t = Instant::now();
        let mut asm = Assembler::scalar(&mesh)?;
        pattern.push(t.elapsed().as_secs_f64());
        let (mut m, mut k) = (asm.zero_matrix(), asm.zero_matrix());
        asm.mass_and_stiffness_into(&mesh, &mut m, &mut k)?;
        first.push(t.elapsed().as_secs_f64());
        kept = Some((asm, m, k));
    }
    let Some((mut asm, mut m, mut k)) = kept else {
        return Err("no repetition ran".into());
    };
    // (b) move the nodes (untimed), then re-assemble both into the existing pattern.
    let w = super::rotation_and_stretch(&mesh);
    let mut again = Vec::with_capacity(repeats);
    let mut generic = Vec::with_capacity(repeats);
    let mut separate = Vec::with_capacity(repeats);
    // The other two ways assemble into a second pair, checked against the first (untimed).
    let (mut m2, mut k2) = (asm.zero_matrix(), asm.zero_matrix());
    for _ in 0..repeats {
        mesh.advance(&w, 1e-3)?;
        let t = Instant::now();
        asm.mass_and_stiffness_into(&mesh, &mut m, &mut k)?;
        again.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        asm.bilinear_many_into(&mesh, [&mut m2, &mut k2], mass_and_stiffness)?;
        generic.push(t.elapsed().as_secs_f64());
        same_matrices("bilinear_many_into", [&m, &k], [&m2, &k2])?;
        let t = Instant::now();
        asm.bilinear_into(&mesh, &mut m2, forms::mass())?;
        asm.bilinear_into(&mesh, &mut k2, forms::laplace())?;
        separate.push(t.elapsed().as_secs_f64());
        same_matrices("bilinear_into", [&m, &k], [&m2, &k2])?;
    }
    mass_sums_to_area(&m, mesh.area())?;
    let (a_min, a_med) = super::min_median(first);
    let (p_min, _) = super::min_median(pattern);
    let (b_min, b_med) = super::min_median(again);
    let (g_min, g_med) = super::min_median(generic);
    let (s_min, s_med) = super::min_median(separate);
    let threads = super::threads();
    let v = json!({
        "refine": args.refine,
        "cells": mesh.num_cells(),
        "nodes": mesh.num_vertices(),
        "nonzeros": asm.num_nonzeros(),
        "pattern_and_assembly_s": a_min,
        "pattern_and_assembly_median_s": a_med,
        "pattern_s": p_min,
        "reassembly_s": b_min,
        "reassembly_median_s": b_med,
        "reassembly_generic_s": g_min,
        "reassembly_generic_median_s": g_med,
        "reassembly_separate_s": s_min,
        "reassembly_separate_median_s": s_med,
        "repeats": repeats,
        "threads": threads,
    });
    if args.json {
        return print_json(&v);
    }
    outln!(
        "disk r = {}: {} cells, {} nodes, {} nonzeros per matrix (M and K)",
        args.refine,
        mesh.num_cells(),
        mesh.num_vertices(),
        asm.num_nonzeros()
    )?;
    let (a_min, a_med, p_min) = (Secs(a_min), Secs(a_med), Secs(p_min));
    let (b_min, b_med, g_min) = (Secs(b_min), Secs(b_med), Secs(g_min));
    let (g_med, s_min, s_med) = (Secs(g_med), Secs(s_min), Secs(s_med));
    outln!("(a) pattern + first assembly of M and K: {a_min} s (median {a_med} s)")?;
    outln!("    (of which the pattern and plan:      {p_min} s)")?;
    outln!("(b) re-assembly of M and K after a move:  {b_min} s (median {b_med} s)")?;
    outln!("    (generic kernel, bilinear_many_into: {g_min} s (median {g_med} s))")?;
    outln!("    (two separate bilinear_into calls:   {s_min} s (median {s_med} s))")?;
    outln!("threads: {threads}, repeats: {repeats} (times are minima)")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{mass_sums_to_area, same_matrices};
    use motile::fem::{Assembler, forms};
    use motile::mesh::rectangle;

    /// The sanity checks pass the right matrices and name what is wrong otherwise: an entry
    /// 2·10⁻¹² of the largest entry off (M's is 1/9 on the unit square) is refused, 0.5·10⁻¹²
    /// is not; a NaN is refused.
    #[test]
    fn sanity_checks_refuse_wrong_matrices() {
        let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
        let mut asm = Assembler::scalar(&mesh).unwrap();
        let m = asm.bilinear(&mesh, forms::mass()).unwrap();
        let k = asm.bilinear(&mesh, forms::laplace()).unwrap();
        let scale = m.val().iter().fold(0.0f64, |s, v| s.max(v.abs()));
        assert!((scale - 1.0 / 9.0).abs() < 1e-15);
        assert!(same_matrices("x", [&m, &k], [&m, &k]).is_ok());
        let nudged = |d: f64| {
            let mut m2 = m.clone();
            m2.val_mut()[0] += d;
            m2
        };
        assert!(same_matrices("x", [&m, &k], [&nudged(0.5e-12 * scale), &k]).is_ok());
        let err = same_matrices("the way", [&m, &k], [&nudged(2e-12 * scale), &k])
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with(
                "sanity check failed: M by the way differs from mass_and_stiffness_into by 2.2"
            ),
            "{err}"
        );
        let mut k2 = k.clone();
        k2.val_mut()[3] = f64::NAN;
        let err = same_matrices("x", [&m, &k], [&m, &k2])
            .unwrap_err()
            .to_string();
        assert!(err.contains("K by x differs"), "{err}");

        // Relative to the area: on a 2 × 1 rectangle M sums to 2.
        let wide = rectangle([0.0, 0.0], [2.0, 1.0], 2, 1).unwrap();
        let mut asm = Assembler::scalar(&wide).unwrap();
        let m = asm.bilinear(&wide, forms::mass()).unwrap();
        assert!(mass_sums_to_area(&m, 2.0).is_ok());
        assert!(mass_sums_to_area(&m, 2.0 * (1.0 + 0.5e-10)).is_ok());
        let err = mass_sums_to_area(&m, 2.0 * (1.0 + 2e-10))
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("sanity check failed: M sums to 2"), "{err}");
        assert!(mass_sums_to_area(&m, 2.0 * (1.0 - 2e-10)).is_err());
        let mut nan = m.clone();
        nan.val_mut()[0] = f64::NAN;
        assert!(mass_sums_to_area(&nan, 2.0).is_err());
    }
}
