//! Trajectory losses L = Σ_n ℓ_n(x_n, v_n): one term per state of the run.

use crate::random::{Distributions, Rng};

/// A loss that sums one term per state of a run, L = Σ_{n=0}^{N} ℓ_n(x_n, v_n), where state n is
/// the one after step n (n = 0: the initial state) at time t_n.
pub trait TrajectoryLoss<const D: usize> {
    /// ℓ_n at (x, v), all particles. When `grad` is given, adds ∂ℓ_n/∂x and ∂ℓ_n/∂v into it
    /// (entries of particles that are not free are ignored). A frame without a term returns 0.
    fn term(&self, n: usize, t: f64, x: &[[f64; D]], v: &[[f64; D]], grad: Option<Gradients<'_, D>>) -> f64;
}

/// Where a [`TrajectoryLoss`] adds ∂ℓ_n/∂x and ∂ℓ_n/∂v.
pub struct Gradients<'a, const D: usize> {
    /// ∂ℓ_n/∂x, one entry per particle.
    pub x: &'a mut [[f64; D]],
    /// ∂ℓ_n/∂v, one entry per particle.
    pub v: &'a mut [[f64; D]],
}

/// Observed positions (and optionally velocities) of every particle at one state of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetFrame<const D: usize> {
    /// Index of the state it observes (n steps after the start).
    pub step: usize,
    /// One position per particle.
    pub positions: Vec<[f64; D]>,
    /// One velocity per particle, when velocities were observed.
    pub velocities: Option<Vec<[f64; D]>>,
}

/// A least-squares fit to observed frames:
/// L = 1/(2·F·P) · Σ_frames Σ_{p observed} (|x_p − x̂_p|² + w_v·|v_p − v̂_p|²),
/// F frames and P observed particles, so L is half the mean squared distance (m²) and does not
/// grow with the length of the record.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryTargets<const D: usize> {
    frames: Vec<TargetFrame<D>>,
    /// Observed particles (every particle by default).
    particles: Vec<usize>,
    velocity_weight: f64,
    scale: f64,
}

impl<const D: usize> TrajectoryTargets<D> {
    /// Targets from frames (sorted by their step here); every particle is observed.
    pub fn new(mut frames: Vec<TargetFrame<D>>) -> Self {
        frames.sort_by_key(|f| f.step);
        let n = frames.first().map_or(0, |f| f.positions.len());
        let mut t = Self { frames, particles: (0..n).collect(), velocity_weight: 0.0, scale: 0.0 };
        t.rescale();
        t
    }

    /// Observes only `particles`.
    pub fn observing(mut self, particles: Vec<usize>) -> Self {
        self.particles = particles;
        self.rescale();
        self
    }

    /// Weighs the velocity misfit by `w` (s², default 0: positions only).
    pub fn with_velocity_weight(mut self, w: f64) -> Self {
        self.velocity_weight = w;
        self
    }

    fn rescale(&mut self) {
        let count = (self.frames.len() * self.particles.len()).max(1);
        self.scale = 1.0 / (2.0 * count as f64);
    }

    /// The frames.
    pub fn frames(&self) -> &[TargetFrame<D>] {
        &self.frames
    }

    /// The observed particles.
    pub fn particles(&self) -> &[usize] {
        &self.particles
    }

    /// Adds independent Gaussian noise of standard deviation `sigma` to every observed
    /// coordinate (positions, and velocities when present), from a seeded generator.
    pub fn with_noise(mut self, sigma: f64, seed: u64) -> Self {
        let mut rng = <Rng as rand::SeedableRng>::seed_from_u64(seed);
        for f in &mut self.frames {
            for &p in &self.particles {
                for c in &mut f.positions[p] {
                    *c += sigma * rng.normal();
                }
                if let Some(v) = &mut f.velocities {
                    for c in &mut v[p] {
                        *c += sigma * rng.normal();
                    }
                }
            }
        }
        self
    }

    /// The frame observing state `step`, if any.
    pub fn frame(&self, step: usize) -> Option<&TargetFrame<D>> {
        self.frames.binary_search_by_key(&step, |f| f.step).ok().map(|i| &self.frames[i])
    }

    /// The velocity weight w_v.
    pub fn velocity_weight(&self) -> f64 {
        self.velocity_weight
    }
}

impl<const D: usize> TrajectoryLoss<D> for TrajectoryTargets<D> {
    fn term(&self, n: usize, _t: f64, x: &[[f64; D]], v: &[[f64; D]], grad: Option<Gradients<'_, D>>) -> f64 {
        let Some(f) = self.frame(n) else { return 0.0 };
        let (s, wv) = (self.scale, self.velocity_weight);
        let mut sum = 0.0;
        let mut grad = grad;
        for &p in &self.particles {
            let (Some(xp), Some(tp)) = (x.get(p), f.positions.get(p)) else { continue };
            let dx: [f64; D] = std::array::from_fn(|r| xp[r] - tp[r]);
            sum += dx.iter().map(|c| c * c).sum::<f64>();
            if let Some(g) = grad.as_mut() {
                for (gr, d) in g.x[p].iter_mut().zip(&dx) {
                    *gr += 2.0 * s * d;
                }
            }
            if let (Some(tv), true) = (&f.velocities, wv != 0.0) {
                let dv: [f64; D] = std::array::from_fn(|r| v[p][r] - tv[p][r]);
                sum += wv * dv.iter().map(|c| c * c).sum::<f64>();
                if let Some(g) = grad.as_mut() {
                    for (gr, d) in g.v[p].iter_mut().zip(&dv) {
                        *gr += 2.0 * s * wv * d;
                    }
                }
            }
        }
        s * sum
    }
}
