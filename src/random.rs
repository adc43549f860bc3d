//! Seeded random numbers for emitters, samplers and N-body clusters, so runs are reproducible.
//!
//! The generator is [`Rng`] = rand_xoshiro's xoshiro256** (Blackman & Vigna, "Scrambled linear
//! pseudorandom number generators", ACM TOMS 2021: period 2²⁵⁶ − 1, 4 words of state), seeded
//! with [`SeedableRng::seed_from_u64`], which expands the seed through SplitMix64 so nearby
//! seeds give unrelated streams. Not cryptographic. Any other `rand` generator works wherever a
//! function takes `R: rand::Rng`.
//!
//! [`Distributions`] adds, to every `rand::Rng`, the few distributions particle code needs and
//! `rand` itself does not have for a const-generic dimension D: the standard normal by
//! Box–Muller, uniform directions on the sphere S^(D−1) and uniform points in the unit ball.
//!
//! ```
//! use stiff::random::{Distributions, Rng, SeedableRng};
//!
//! let mut rng = Rng::seed_from_u64(7);
//! let u = rng.uniform_in(-1.0, 1.0);
//! let d: [f64; 3] = rng.unit_vector();
//! assert!((-1.0..1.0).contains(&u));
//! assert!((d.iter().map(|c| c * c).sum::<f64>() - 1.0).abs() < 1e-15);
//! ```

pub use rand::SeedableRng;

/// The crate's seeded generator: xoshiro256** from `rand_xoshiro`.
pub type Rng = rand_xoshiro::Xoshiro256StarStar;

/// Distributions on top of any `rand::Rng`.
pub trait Distributions: rand::Rng {
    /// Uniform in [0, 1): the top 53 bits of one `u64` scaled by 2⁻⁵³ (`rand`'s standard
    /// uniform `f64`).
    fn uniform(&mut self) -> f64 {
        self.random::<f64>()
    }

    /// Uniform in [a, b) (a when a = b): a + (b − a)·U.
    fn uniform_in(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Uniform integer in 0..n (`n` must be > 0).
    fn below(&mut self, n: usize) -> usize {
        self.random_range(0..n)
    }

    /// Standard normal deviate N(0, 1) by the Box–Muller transform.
    fn normal(&mut self) -> f64 {
        // 1 − u is in (0, 1], so the logarithm is finite.
        let r = (-2.0 * (1.0 - self.uniform()).ln()).sqrt();
        r * (std::f64::consts::TAU * self.uniform()).cos()
    }

    /// Uniform direction on the unit sphere S^(D−1) (normalised Gaussian vector).
    fn unit_vector<const D: usize>(&mut self) -> [f64; D] {
        loop {
            let g: [f64; D] = std::array::from_fn(|_| self.normal());
            let n = g.iter().map(|c| c * c).sum::<f64>().sqrt();
            // A Gaussian vector has norm below 1e-100 with probability ~1e-300: retry.
            if n > 1e-100 {
                return g.map(|c| c / n);
            }
        }
    }

    /// Uniform point in the unit ball of R^D: a direction times radius U^(1/D).
    fn in_unit_ball<const D: usize>(&mut self) -> [f64; D] {
        let r = self.uniform().powf(1.0 / D as f64);
        self.unit_vector::<D>().map(|c| r * c)
    }
}

impl<R: rand::Rng + ?Sized> Distributions for R {}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn xoshiro_matches_reference() {
        // Vigna's xoshiro256starstar.c from state (1, 2, 3, 4): the generator is the reference
        // one (the seed bytes are the state words, little-endian).
        let mut seed = [0u8; 32];
        for (k, w) in [1u64, 2, 3, 4].iter().enumerate() {
            seed[8 * k..8 * k + 8].copy_from_slice(&w.to_le_bytes());
        }
        let mut rng = Rng::from_seed(seed);
        for e in [11520u64, 0, 1509978240, 1215971899390074240] {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn uniform_moments() {
        let mut rng = Rng::seed_from_u64(7);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard error of the mean of U(0,1): √(1/12/n) ≈ 9.1e-4; 5 standard errors.
        assert!((mean - 0.5).abs() < 5.0 * 9.1e-4, "mean {mean}");
        // Var = 1/12; its standard error is √((1/80 − 1/144)/n) ≈ 2.4e-4; 5 standard errors.
        assert!((var - 1.0 / 12.0).abs() < 5.0 * 2.4e-4, "var {var}");
    }

    #[test]
    fn normal_moments() {
        let mut rng = Rng::seed_from_u64(11);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: mean 1/√n ≈ 3.2e-3, variance √(2/n) ≈ 4.5e-3; 5 standard errors.
        assert!(mean.abs() < 5.0 * 3.2e-3, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 4.5e-3, "var {var}");
    }

    #[test]
    fn unit_vectors_and_ball_points() {
        let mut rng = Rng::seed_from_u64(3);
        for _ in 0..1000 {
            let u: [f64; 3] = rng.unit_vector();
            // One normalisation: a few roundings.
            assert!((u.iter().map(|c| c * c).sum::<f64>() - 1.0).abs() < 1e-15);
            let b: [f64; 2] = rng.in_unit_ball();
            assert!(b.iter().map(|c| c * c).sum::<f64>() <= 1.0);
        }
    }

    #[test]
    fn same_seed_same_stream() {
        let (mut a, mut b) = (Rng::seed_from_u64(42), Rng::seed_from_u64(42));
        assert!((0..100).all(|_| a.next_u64() == b.next_u64()));
        let mut c = Rng::seed_from_u64(43);
        assert_ne!(Rng::seed_from_u64(42).next_u64(), c.next_u64());
    }
}
