use crate::force::ForceError;

/// A particle system that cannot be built or changed as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SystemError {
    /// A free particle must have a positive, finite mass.
    #[error("particle {particle}: mass {mass} must be positive and finite for a free particle")]
    InvalidMass {
        /// Particle index.
        particle: usize,
        /// The mass given.
        mass: f64,
    },
    /// A position or velocity component is NaN or infinite.
    #[error("particle {particle}: {quantity} has a non-finite component ({value})")]
    NonFinite {
        /// Particle index.
        particle: usize,
        /// "position" or "velocity".
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A particle index that does not exist.
    #[error("particle {particle} does not exist (the system has {n_particles})")]
    NoSuchParticle {
        /// The index.
        particle: usize,
        /// Number of particles.
        n_particles: usize,
    },
    /// A force does not fit the system.
    #[error("force {index}: {source}")]
    Force {
        /// Index of the force in the system.
        index: usize,
        /// What is wrong.
        #[source]
        source: ForceError,
    },
}
