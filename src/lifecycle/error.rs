use crate::integrator::StepError;
use crate::model::SystemError;

/// An emitter that cannot be built as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EmitterError {
    /// The emission rate must be finite and ≥ 0 particles per second.
    #[error("emission rate {rate} particles/s must be finite and >= 0")]
    InvalidRate {
        /// The rate given.
        rate: f64,
    },
    /// Emitted particles need a positive, finite mass.
    #[error("emitted particle mass {mass} must be positive and finite")]
    InvalidMass {
        /// The mass given.
        mass: f64,
    },
    /// A parameter of a position, velocity or lifetime distribution is out of range.
    #[error("{distribution}: {parameter} = {value} is invalid ({requirement})")]
    InvalidParameter {
        /// Which distribution ("box", "sphere surface", "cone", "lifetime", …).
        distribution: &'static str,
        /// Parameter name.
        parameter: &'static str,
        /// The offending value (the first bad component for a vector).
        value: f64,
        /// What the parameter must satisfy.
        requirement: &'static str,
    },
}

impl EmitterError {
    pub(crate) fn check(
        distribution: &'static str,
        parameter: &'static str,
        value: f64,
        ok: bool,
        requirement: &'static str,
    ) -> Result<(), Self> {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(Self::InvalidParameter { distribution, parameter, value, requirement })
        }
    }

    pub(crate) fn check_vector<const D: usize>(
        distribution: &'static str,
        parameter: &'static str,
        v: &[f64; D],
    ) -> Result<(), Self> {
        v.iter().try_for_each(|&c| Self::check(distribution, parameter, c, true, "finite"))
    }
}

/// A lifecycle update that could not be applied. The particle system is left as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LifecycleError {
    /// The time interval to emit over is negative or not finite.
    #[error("lifecycle interval dt = {dt} must be finite and >= 0")]
    InvalidInterval {
        /// The interval given.
        dt: f64,
    },
    /// A lifetime given to a particle is not positive and finite.
    #[error("lifetime {lifetime} of particle {particle} must be positive and finite")]
    InvalidLifetime {
        /// Particle index.
        particle: usize,
        /// The lifetime given.
        lifetime: f64,
    },
    /// The particle system refused a change.
    #[error(transparent)]
    System(#[from] SystemError),
    /// The time step between lifecycle updates failed.
    #[error(transparent)]
    Step(#[from] StepError),
}
