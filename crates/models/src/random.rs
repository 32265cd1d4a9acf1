//! Seeded random initial data: reproducible on every platform (ChaCha8 stream, explicit
//! conversion to `f64`), so the same seed gives bit-identical initial fields and output files.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// Uniform noise in `[−amplitude, amplitude]`.
#[derive(Debug, Clone)]
pub struct UniformNoise {
    rng: ChaCha8Rng,
    amplitude: f64,
}

impl UniformNoise {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64, amplitude: f64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            amplitude,
        }
    }

    /// The next sample.
    pub fn sample(&mut self) -> f64 {
        // 53 random bits → uniform in [0, 1), then to [−a, a).
        let unit = (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        self.amplitude * (2.0 * unit - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_range() {
        let (mut a, mut b) = (UniformNoise::new(7, 0.01), UniformNoise::new(7, 0.01));
        let mut c = UniformNoise::new(8, 0.01);
        let xs: Vec<f64> = (0..1000).map(|_| a.sample()).collect();
        let ys: Vec<f64> = (0..1000).map(|_| b.sample()).collect();
        let zs: Vec<f64> = (0..1000).map(|_| c.sample()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
        assert!(xs.iter().all(|x| x.abs() <= 0.01));
        let mean = xs.iter().sum::<f64>() / 1000.0;
        assert!(mean.abs() < 0.01 * 0.1, "mean {mean}");
    }
}
