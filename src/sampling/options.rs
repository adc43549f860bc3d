use super::SamplingError;
use crate::setters::chainable_setters;

/// Parameters of [`crate::sampling::SurfaceSampler`]. Defaults follow Witkin & Heckbert (1994)
/// §4–5 where the paper gives a value; the rest are this implementation's choices.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct SamplerOptions {
    /// Desired repulsion radius σ̂ (length). At equilibrium neighbours sit about 1.4σ̂–2σ̂
    /// apart, so it sets the target density. No default: [`SamplerOptions::new`].
    pub sigma_target: f64,
    /// Repulsion amplitude α (paper: 6).
    pub alpha: f64,
    /// Desired energy Ê as a fraction of α (paper: 0.8).
    pub desired_energy: f64,
    /// Feedback rate φ of the constraint drift correction, 1/time (paper: 15).
    pub feedback: f64,
    /// Rate ρ at which E_i is driven to Ê through σ_i, 1/time (paper: 15).
    pub sigma_rate: f64,
    /// β in σ̇ = −ρ(E − Ê)/(∂E/∂σ + β), bounding σ's speed (paper: 10).
    pub beta: f64,
    /// σ_max as a multiple of σ̂: a particle whose σ reaches it fissions (paper: 1.5).
    pub sigma_max: f64,
    /// ν: fission also needs E_i > ν·Ê, "adequately energised" (paper: 0.35).
    pub fission_energy: f64,
    /// γ: a particle is near equilibrium when |ṗ_i| < γ·σ_i (paper: 4).
    pub equilibrium_speed: f64,
    /// δ: a particle near equilibrium with σ_i < δ·σ̂ dies with probability 1 − σ_i/(δσ̂)
    /// (paper: 0.7).
    pub death_ratio: f64,
    /// Time step of the forward-Euler integration of ṗ and σ̇ (default 0.03: ρ·dt = φ·dt = 0.45,
    /// well inside the stability limit 2).
    pub dt: f64,
    /// Largest move per step as a multiple of σ_i (default 0.5), so overlapping particles
    /// separate without jumping across the surface.
    pub max_step: f64,
    /// Convergence: this many iterations without fission or death (default 100) …
    pub quiet_iterations: usize,
    /// … and every |ṗ_i| below this multiple of σ_i per unit time (default 1, a quarter of the
    /// paper's equilibrium threshold γ). The σ adaptation keeps a slow churn of about
    /// 0.1–0.5 σ per unit time that leaves the sample statistics unchanged, so values much
    /// below 1 are rarely reached.
    pub settle_speed: f64,
    /// Newton projection stops when |d|/|∇d| is below this (default 1e-12, in length units).
    pub projection_tolerance: f64,
    /// Newton projection step limit (default 50).
    pub projection_iterations: usize,
    /// |∇d| below this counts as vanishing (default 1e-10).
    pub min_gradient: f64,
    /// Particle limit (default 200 000).
    pub max_particles: usize,
    /// Seed of the random stream used by fission and death (default 0).
    pub seed: u64,
}

chainable_setters!(SamplerOptions {
    sigma_target: f64,
    alpha: f64,
    desired_energy: f64,
    feedback: f64,
    sigma_rate: f64,
    beta: f64,
    sigma_max: f64,
    fission_energy: f64,
    equilibrium_speed: f64,
    death_ratio: f64,
    dt: f64,
    max_step: f64,
    quiet_iterations: usize,
    settle_speed: f64,
    projection_tolerance: f64,
    projection_iterations: usize,
    min_gradient: f64,
    max_particles: usize,
    seed: u64
});

impl SamplerOptions {
    /// Defaults with desired repulsion radius `sigma_target`.
    pub fn new(sigma_target: f64) -> Self {
        Self {
            sigma_target,
            alpha: 6.0,
            desired_energy: 0.8,
            feedback: 15.0,
            sigma_rate: 15.0,
            beta: 10.0,
            sigma_max: 1.5,
            fission_energy: 0.35,
            equilibrium_speed: 4.0,
            death_ratio: 0.7,
            dt: 0.03,
            max_step: 0.5,
            quiet_iterations: 100,
            settle_speed: 1.0,
            projection_tolerance: 1e-12,
            projection_iterations: 50,
            min_gradient: 1e-10,
            max_particles: 200_000,
            seed: 0,
        }
    }

    /// Checks every option.
    pub fn validate(&self) -> Result<(), SamplingError> {
        let check = |option, value: f64, ok: bool, requirement| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(SamplingError::InvalidOption { option, value, requirement })
            }
        };
        check("sigma_target", self.sigma_target, self.sigma_target > 0.0, "> 0")?;
        check("alpha", self.alpha, self.alpha > 0.0, "> 0")?;
        check("desired_energy", self.desired_energy, self.desired_energy > 0.0, "> 0")?;
        check("feedback", self.feedback, self.feedback >= 0.0, ">= 0")?;
        check("sigma_rate", self.sigma_rate, self.sigma_rate >= 0.0, ">= 0")?;
        check("beta", self.beta, self.beta > 0.0, "> 0")?;
        check("sigma_max", self.sigma_max, self.sigma_max > 1.0, "> 1")?;
        check("fission_energy", self.fission_energy, self.fission_energy >= 0.0, ">= 0")?;
        check("equilibrium_speed", self.equilibrium_speed, self.equilibrium_speed > 0.0, "> 0")?;
        check("death_ratio", self.death_ratio, (0.0..1.0).contains(&self.death_ratio), "in [0, 1)")?;
        check("dt", self.dt, self.dt > 0.0, "> 0")?;
        check("max_step", self.max_step, self.max_step > 0.0, "> 0")?;
        check("settle_speed", self.settle_speed, self.settle_speed > 0.0, "> 0")?;
        check("projection_tolerance", self.projection_tolerance, self.projection_tolerance > 0.0, "> 0")?;
        check("min_gradient", self.min_gradient, self.min_gradient >= 0.0, ">= 0")?;
        check("max_particles", self.max_particles as f64, self.max_particles > 0, "> 0")?;
        Ok(())
    }
}
