//! `motile bench mesh`: disk generation at refinement R (default 9: 1,310,720 cells) and a
//! Lagrangian move with the quality check at refinement M (default 8).

use std::time::Instant;

use clap::Args;
use motile::mesh::{self, Point2};
use serde_json::json;

use crate::report::{CliResult, Secs, print_json};

/// Arguments of `motile bench mesh`.
#[derive(Args, Debug)]
pub struct MeshBench {
    /// Refinement of the generated disk.
    #[arg(long, default_value_t = 9)]
    refine: u32,
    /// Refinement of the disk that is moved.
    #[arg(long, default_value_t = 8)]
    move_refine: u32,
    /// Repetitions; the minimum and median are reported.
    #[arg(long, default_value_t = 5, value_parser = super::at_least_one)]
    repeats: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the mesh benchmark.
pub fn run(args: MeshBench) -> CliResult {
    let repeats = args.repeats;
    let limit = crate::mesh_cmd::memory_limit();
    let mut gen_times = Vec::with_capacity(repeats);
    let mut cells = 0;
    for _ in 0..repeats {
        let t = Instant::now();
        let m = mesh::disk_with_limit(Point2::origin(), 1.0, args.refine, limit)?;
        gen_times.push(t.elapsed().as_secs_f64());
        cells = m.num_cells();
    }
    let mut moving = mesh::disk_with_limit(Point2::origin(), 1.0, args.move_refine, limit)?;
    let w = super::rotation_and_stretch(&moving);
    let tau = 1e-3;
    let mut move_times = Vec::with_capacity(repeats);
    let mut quality_times = Vec::with_capacity(repeats);
    let mut min_jacobian = f64::NAN;
    for _ in 0..repeats {
        let t = Instant::now();
        moving.advance(&w, tau)?;
        move_times.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        min_jacobian = moving.quality().min_jacobian;
        quality_times.push(t.elapsed().as_secs_f64());
    }
    let (gen_min, gen_med) = super::min_median(gen_times);
    let (mv_min, mv_med) = super::min_median(move_times);
    let (q_min, q_med) = super::min_median(quality_times);
    let threads = super::threads();
    let v = json!({
        "refine": args.refine,
        "cells": cells,
        "disk_generation_s": gen_min,
        "disk_generation_median_s": gen_med,
        "move_refine": args.move_refine,
        "move_cells": moving.num_cells(),
        "lagrangian_move_s": mv_min,
        "lagrangian_move_median_s": mv_med,
        "quality_s": q_min,
        "quality_median_s": q_med,
        "min_jacobian_after_moves": min_jacobian,
        "repeats": repeats,
        "threads": threads,
    });
    if args.json {
        print_json(&v)
    } else {
        outln!(
            "disk r = {} ({cells} cells): {} s (median {} s)",
            args.refine,
            Secs(gen_min),
            Secs(gen_med)
        )?;
        outln!(
            "move r = {} ({} cells), advance with inversion check: {} s (median {} s)",
            args.move_refine,
            moving.num_cells(),
            Secs(mv_min),
            Secs(mv_med)
        )?;
        outln!(
            "quality r = {}: {} s (median {} s)",
            args.move_refine,
            Secs(q_min),
            Secs(q_med)
        )?;
        outln!("threads: {threads}, repeats: {repeats}")?;
        Ok(())
    }
}
