use super::NBodyError;
use crate::force::Force;
use crate::random::{Distributions, Rng, SeedableRng};
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

/// Options of a seeded random cluster of n bodies ([`ClusterOptions::bodies`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ClusterOptions {
    /// Number of bodies (default 256; at least 1).
    pub n: usize,
    /// Radius of the ball the bodies start in (default 1).
    pub radius: f64,
    /// Total mass (default 1); each body gets (total/n)·U[0.5, 1.5).
    pub total_mass: f64,
    /// Standard deviation of every velocity component (default 0.5; 0 starts at rest).
    pub speed: f64,
    /// Seed of the [`Rng`] stream (default 1).
    pub seed: u64,
}

chainable_setters!(ClusterOptions { n: usize, radius: f64, total_mass: f64, speed: f64, seed: u64 });

impl Default for ClusterOptions {
    fn default() -> Self {
        Self { n: 256, radius: 1.0, total_mass: 1.0, speed: 0.5, seed: 1 }
    }
}

/// Initial positions, velocities and masses of n bodies.
#[derive(Clone, Debug, PartialEq)]
pub struct Bodies<const D: usize> {
    /// Positions.
    pub positions: Vec<[f64; D]>,
    /// Velocities.
    pub velocities: Vec<[f64; D]>,
    /// Masses.
    pub masses: Vec<f64>,
}

impl ClusterOptions {
    /// n bodies uniform in the ball of the given radius about the origin, with Gaussian
    /// velocities; the same seed gives the same bodies. Errors on n = 0 or a non-positive
    /// radius or mass, or a negative speed.
    pub fn bodies<const D: usize>(&self) -> Result<Bodies<D>, NBodyError> {
        NBodyError::check("n", self.n as f64, self.n >= 1, "at least 1")?;
        NBodyError::check("radius", self.radius, self.radius > 0.0, "positive and finite")?;
        NBodyError::check("total_mass", self.total_mass, self.total_mass > 0.0, "positive and finite")?;
        NBodyError::check("speed", self.speed, self.speed >= 0.0, "non-negative and finite")?;
        let mut rng = Rng::seed_from_u64(self.seed);
        let mean = self.total_mass / self.n as f64;
        let mut b = Bodies { positions: Vec::new(), velocities: Vec::new(), masses: Vec::new() };
        for _ in 0..self.n {
            b.positions.push(rng.in_unit_ball::<D>().map(|c| self.radius * c));
            b.velocities.push(std::array::from_fn(|_| self.speed * rng.normal()));
            b.masses.push(mean * rng.uniform_in(0.5, 1.5));
        }
        Ok(b)
    }
}

impl<const D: usize> Bodies<D> {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.masses.len()
    }

    /// True when there is no body.
    pub fn is_empty(&self) -> bool {
        self.masses.is_empty()
    }

    /// A particle system of these bodies (free particles 0..n) with `forces`.
    pub fn system(&self, forces: Vec<Box<dyn Force<D>>>) -> Result<ParticleSystem<D>, NBodyError> {
        let mut sys = ParticleSystem::new();
        sys.add_particles(
            self.positions.iter().zip(&self.velocities).zip(&self.masses).map(|((&x, &v), &m)| (x, v, m)),
        )?;
        for f in forces {
            sys.add_force(f)?;
        }
        Ok(sys)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clusters_are_seeded_and_inside_their_ball() {
        let o = ClusterOptions { n: 50, radius: 2.0, seed: 7, ..ClusterOptions::default() };
        let (a, b) = (o.bodies::<3>().unwrap(), o.bodies::<3>().unwrap());
        assert_eq!(a, b, "same seed, same bodies");
        assert_ne!(a, ClusterOptions { seed: 8, ..o }.bodies::<3>().unwrap());
        assert!(a.positions.iter().all(|x| x.iter().map(|c| c * c).sum::<f64>() <= 4.0));
        let total: f64 = a.masses.iter().sum();
        // 50 masses of (1/50)·U[0.5, 1.5): the total is within ±0.5 of 1 for any draw.
        assert!((total - 1.0).abs() < 0.5, "{total}");
    }

    #[test]
    fn bad_options_are_errors() {
        let d = ClusterOptions::default();
        for (o, name) in [
            (ClusterOptions { n: 0, ..d }, "n"),
            (ClusterOptions { radius: 0.0, ..d }, "radius"),
            (ClusterOptions { total_mass: f64::NAN, ..d }, "total_mass"),
            (ClusterOptions { speed: -1.0, ..d }, "speed"),
        ] {
            match o.bodies::<2>() {
                Err(NBodyError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }
}
