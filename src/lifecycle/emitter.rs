use super::{EmitterError, Lifetime, PositionDistribution, VelocityDistribution};
use crate::random::{Rng, SeedableRng};

/// A particle an emitter asks to add.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spawn<const D: usize> {
    /// Position at the end of the emission interval.
    pub position: [f64; D],
    /// Velocity.
    pub velocity: [f64; D],
    /// Mass in kg.
    pub mass: f64,
    /// Time the particle was born (inside the emission interval).
    pub birth_time: f64,
    /// Time it expires (infinite when it lives forever).
    pub death_time: f64,
}

/// Emits particles at a steady rate with random initial positions, velocities and lifetimes.
///
/// Counting: over an interval dt the emitter owes `rate·dt` more particles; the fractional
/// part is carried to the next interval, so after any sequence of intervals of total length t
/// (at constant rate) it has emitted ⌊rate·t⌋ particles, give or take one at an exact integer.
/// The k-th particle of an interval is born at the moment the owed count crosses k, and is
/// moved ballistically (x₀ + v·age) to the end of the interval, so a jet is evenly spaced
/// instead of puffing once per step (forces act on it only from the next step: an error of
/// O(|a|·age²) ≤ O(|a|·dt²)).
///
/// ```
/// use stiff::lifecycle::{Emitter, PositionDistribution, VelocityDistribution};
/// let mut e = Emitter::<3>::new(
///     100.0,
///     PositionDistribution::Point([0.0; 3]),
///     VelocityDistribution::Fixed([0.0, 0.0, 1.0]),
///     0.01,
/// )
/// .unwrap()
/// .with_seed(7);
/// let mut out = Vec::new();
/// e.emit(0.25, 0.25, &mut out);
/// assert_eq!(out.len(), 25);
/// assert!(Emitter::<3>::new(-1.0, PositionDistribution::Point([0.0; 3]),
///     VelocityDistribution::Fixed([0.0; 3]), 1.0).is_err());
/// ```
#[derive(Clone, Debug)]
pub struct Emitter<const D: usize> {
    rate: f64,
    position: PositionDistribution<D>,
    velocity: VelocityDistribution<D>,
    mass: f64,
    lifetime: Lifetime,
    rng: Rng,
    /// Particles owed but not yet emitted (in [0, 1) between calls, up to round-off).
    owed: f64,
    emitted: u64,
}

/// Slack on the owed count, so that t = n/rate reached by summing steps (which rounds a hair
/// below n) emits the n-th particle on time.
const COUNT_SLACK: f64 = 1e-9;

impl<const D: usize> Emitter<D> {
    /// An emitter of `rate` particles per second of mass `mass`, living forever, seeded with 0.
    ///
    /// # Errors
    /// A rate that is negative or not finite, a mass that is not positive and finite, or a
    /// distribution parameter out of range.
    pub fn new(
        rate: f64,
        position: PositionDistribution<D>,
        velocity: VelocityDistribution<D>,
        mass: f64,
    ) -> Result<Self, EmitterError> {
        check_rate(rate)?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(EmitterError::InvalidMass { mass });
        }
        position.validate()?;
        velocity.validate()?;
        Ok(Self {
            rate,
            position,
            velocity,
            mass,
            lifetime: Lifetime::Forever,
            rng: Rng::seed_from_u64(0),
            owed: 0.0,
            emitted: 0,
        })
    }

    /// Sets how long emitted particles live.
    pub fn with_lifetime(mut self, lifetime: Lifetime) -> Result<Self, EmitterError> {
        lifetime.validate()?;
        self.lifetime = lifetime;
        Ok(self)
    }

    /// Restarts the random stream from `seed` (the same seed gives the same particles).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.rng = Rng::seed_from_u64(seed);
        self
    }

    /// Changes the rate (0 stops the emitter); the fraction already owed is kept.
    pub fn set_rate(&mut self, rate: f64) -> Result<(), EmitterError> {
        check_rate(rate)?;
        self.rate = rate;
        Ok(())
    }

    /// Particles per second.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Mass of every emitted particle.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The lifetime distribution.
    pub fn lifetime(&self) -> Lifetime {
        self.lifetime
    }

    /// Particles emitted so far (including any that expired within their birth interval).
    pub fn emitted(&self) -> u64 {
        self.emitted
    }

    /// Appends to `out` the particles born during the interval `(t_end − dt, t_end]`, placed at
    /// `t_end`. Particles whose lifetime ends before `t_end` are counted but not returned.
    /// Returns how many were born. `dt` must be finite and ≥ 0 (a bad `dt` emits nothing).
    pub fn emit(&mut self, t_end: f64, dt: f64, out: &mut Vec<Spawn<D>>) -> usize {
        if !(dt.is_finite() && dt >= 0.0) || self.rate == 0.0 {
            return 0;
        }
        let before = self.owed;
        self.owed += self.rate * dt;
        let n = (self.owed + COUNT_SLACK).floor().max(0.0) as usize;
        self.owed -= n as f64;
        for k in 1..=n {
            // The owed count reaches k at (k − before)/rate into the interval.
            let age = (dt - (k as f64 - before) / self.rate).clamp(0.0, dt);
            let x0 = self.position.sample(&mut self.rng);
            let v = self.velocity.sample(&mut self.rng);
            let life = self.lifetime.sample(&mut self.rng);
            let birth_time = t_end - age;
            if life <= age {
                continue;
            }
            out.push(Spawn {
                position: std::array::from_fn(|r| x0[r] + v[r] * age),
                velocity: v,
                mass: self.mass,
                birth_time,
                death_time: birth_time + life,
            });
        }
        self.emitted += n as u64;
        n
    }
}

fn check_rate(rate: f64) -> Result<(), EmitterError> {
    if rate.is_finite() && rate >= 0.0 {
        Ok(())
    } else {
        Err(EmitterError::InvalidRate { rate })
    }
}
