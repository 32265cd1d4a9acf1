//! Times `disk_neumann(1.0, count)` in a release build (no timed tests in the suite):
//!
//! ```text
//! cargo run --release -p motile-models --example disk_spectrum_timing -- 100000
//! ```
//!
//! Prints the wall time of each of `repeats` calls (default 3) and a checksum of the list
//! (its length, the sum of `k²` and of the labels) to compare implementations by; a third
//! argument names a file to write the list to, one `k² m n` a line (`k²` to 17 digits).

use std::time::Instant;

use motile_models::turing::spectrum::disk_neumann;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let count: usize = args.next().map_or(Ok(100_000), |s| s.parse())?;
    let repeats: usize = args.next().map_or(Ok(3), |s| s.parse())?;
    let dump = args.next();
    for _ in 0..repeats {
        let t = Instant::now();
        let modes = disk_neumann(1.0, count)?;
        let secs = t.elapsed().as_secs_f64();
        let k2_sum: f64 = modes.iter().map(|m| m.k2).sum();
        let labels: u64 = modes
            .iter()
            .map(|m| u64::from(m.first) * 100_003 + u64::from(m.second))
            .sum();
        println!(
            "disk_neumann(1.0, {count}): {secs:.3} s; len {}, sum k2 {k2_sum:.12e}, labels {labels}",
            modes.len()
        );
        if let Some(path) = &dump {
            let text: String = modes
                .iter()
                .map(|m| format!("{:.17e} {} {}\n", m.k2, m.first, m.second))
                .collect();
            std::fs::write(path, text)?;
        }
    }
    Ok(())
}
