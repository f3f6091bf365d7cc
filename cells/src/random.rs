//! Seeded random numbers for the simulations: no OS entropy, one independent stream per purpose.
//!
//! Every stochastic element of a cell (cube arrivals, sensor noise, human durations, operator
//! tremor) draws from its own [`SimRng`] stream, derived from the run's seed and a stream name.
//! Adding a new consumer therefore never changes what the others draw, and the same seed always
//! gives the same run.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded ChaCha8 stream with the few distributions the cells need.
#[derive(Clone, Debug)]
pub struct SimRng {
    rng: ChaCha8Rng,
}

impl SimRng {
    /// The stream `stream` of the run seeded with `seed`.
    pub fn new(seed: u64, stream: &str) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(umbra_engine::hash::fnv1a(stream.as_bytes()));
        Self { rng }
    }

    /// A uniform sample in `[low, high)` (`low` if the range is empty).
    pub fn uniform(&mut self, low: f64, high: f64) -> f64 {
        if high <= low { low } else { low + (high - low) * self.rng.random::<f64>() }
    }

    /// A uniform sample in the closed range `[range[0], range[1]]`.
    pub fn in_range(&mut self, range: [f64; 2]) -> f64 {
        self.uniform(range[0], range[1])
    }

    /// A standard-normal sample (the node library's Box–Muller sampler).
    pub fn standard_normal(&mut self) -> f64 {
        umbra_library::synthetic::standard_normal(&mut self.rng)
    }

    /// A normal sample with the given mean and standard deviation.
    pub fn normal(&mut self, mean: f64, std_dev: f64) -> f64 {
        mean + std_dev * self.standard_normal()
    }

    /// An exponential sample with the given mean (the inter-arrival time of a Poisson process).
    pub fn exponential(&mut self, mean: f64) -> f64 {
        let u: f64 = self.rng.random::<f64>().max(f64::MIN_POSITIVE);
        -mean * u.ln()
    }

    /// `true` with probability `p` (clamped to `[0, 1]`).
    pub fn chance(&mut self, p: f64) -> bool {
        self.rng.random_bool(p.clamp(0.0, 1.0))
    }

    /// A uniform index in `0..len` (`0` for `len == 0`).
    pub fn index(&mut self, len: usize) -> usize {
        if len == 0 { 0 } else { self.rng.random_range(0..len) }
    }

    /// A uniform integer in the closed range `[low, high]`.
    pub fn integer(&mut self, low: u32, high: u32) -> u32 {
        if high <= low { low } else { self.rng.random_range(low..=high) }
    }

    /// The next raw 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_independent() {
        let draw = |seed, stream| {
            let mut rng = SimRng::new(seed, stream);
            (0..8).map(|_| rng.next_u64()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7, "cubes"), draw(7, "cubes"));
        assert_ne!(draw(7, "cubes"), draw(8, "cubes"));
        assert_ne!(draw(7, "cubes"), draw(7, "noise"));
    }

    #[test]
    fn distributions_have_the_expected_moments() {
        let mut rng = SimRng::new(1, "moments");
        let n = 20_000;
        let normals: Vec<f64> = (0..n).map(|_| rng.normal(2.0, 0.5)).collect();
        let mean = normals.iter().sum::<f64>() / f64::from(n);
        let var = normals.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(n);
        assert!((mean - 2.0).abs() < 0.02, "{mean}");
        assert!((var.sqrt() - 0.5).abs() < 0.02, "{var}");
        let exp_mean = (0..n).map(|_| rng.exponential(3.0)).sum::<f64>() / f64::from(n);
        assert!((exp_mean - 3.0).abs() < 0.1, "{exp_mean}");
        assert!((0..1000).all(|_| (1.0..2.0).contains(&rng.uniform(1.0, 2.0))));
    }
}
