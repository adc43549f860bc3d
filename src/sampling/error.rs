/// Surface sampling that cannot go on. The sampler's particles are left as they were before
/// the failing call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SamplingError {
    /// ∇d vanishes (or nearly) at a particle: the surface has no tangent plane there, so the
    /// particle can be neither constrained nor projected.
    #[error(
        "the surface gradient vanishes at particle {particle} (|∇d| = {gradient_norm:e} at {position:?}): no tangent plane"
    )]
    VanishingGradient {
        /// Particle index.
        particle: usize,
        /// Where.
        position: Vec<f64>,
        /// |∇d| there.
        gradient_norm: f64,
    },
    /// d or ∇d is NaN or infinite at a particle.
    #[error("the surface's {quantity} is not finite at particle {particle} ({position:?})")]
    NonFinite {
        /// Particle index.
        particle: usize,
        /// "value" or "gradient".
        quantity: &'static str,
        /// Where.
        position: Vec<f64>,
    },
    /// Newton projection onto the surface did not reach its tolerance.
    #[error(
        "projecting particle {particle} onto the surface: |d|/|∇d| = {residual:e} after {iterations} Newton steps"
    )]
    ProjectionNotConverged {
        /// Particle index.
        particle: usize,
        /// Newton steps taken.
        iterations: usize,
        /// First-order distance |d|/|∇d| reached.
        residual: f64,
    },
    /// A seed or option is unusable.
    #[error("{option} = {value} is invalid ({requirement})")]
    InvalidOption {
        /// Option name.
        option: &'static str,
        /// The value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// Sampling needs at least one seed particle.
    #[error("no seed particles")]
    NoSeeds,
    /// Fission would exceed the particle limit (the surface is much larger than σ̂ suggests,
    /// or open and unbounded).
    #[error("population limit of {limit} particles reached")]
    PopulationLimit {
        /// The limit ([`crate::sampling::SamplerOptions::max_particles`]).
        limit: usize,
    },
}
