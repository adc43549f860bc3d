/// A force that cannot act on the system it was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ForceError {
    /// An interaction names a particle that does not exist.
    #[error("{force}: element {element} refers to particle {particle}, but the system has {n_particles} particles")]
    ParticleOutOfRange {
        /// Force name.
        force: String,
        /// Index of the spring / anchor / element inside the force.
        element: usize,
        /// The missing particle.
        particle: usize,
        /// Number of particles in the system.
        n_particles: usize,
    },
    /// An interaction connects a particle to itself.
    #[error("{force}: element {element} connects particle {particle} to itself")]
    SelfInteraction {
        /// Force name.
        force: String,
        /// Index of the element.
        element: usize,
        /// The particle.
        particle: usize,
    },
    /// A parameter is non-finite or out of its range.
    #[error("{force}: element {element}: {parameter} = {value} is invalid ({requirement})")]
    InvalidParameter {
        /// Force name.
        force: String,
        /// Index of the element (0 for a force-wide parameter).
        element: usize,
        /// Parameter name.
        parameter: &'static str,
        /// The offending value.
        value: f64,
        /// What the parameter must satisfy.
        requirement: &'static str,
    },
    /// A per-particle table (e.g. charges) does not have one entry per particle.
    #[error("{force}: {quantity} has {found} entries, but the system has {expected} particles")]
    CountMismatch {
        /// Force name.
        force: String,
        /// What was counted ("charges").
        quantity: &'static str,
        /// Number of particles in the system.
        expected: usize,
        /// Number of entries given.
        found: usize,
    },
    /// A particle is listed twice where each particle may appear once.
    #[error("{force}: element {element} lists particle {particle} again")]
    DuplicateParticle {
        /// Force name.
        force: String,
        /// Position of the repeated entry in the list.
        element: usize,
        /// The repeated particle.
        particle: usize,
    },
    /// A parameter family or index the force does not have.
    #[error("{force}: no parameter {index} in family {kind}")]
    UnknownParameter {
        /// Force name.
        force: String,
        /// Parameter family (position in [`crate::force::Force::parameters`]).
        kind: usize,
        /// Index inside the family.
        index: usize,
    },
    /// Declared properties contradict what the force provides.
    #[error("{force}: {reason}")]
    InconsistentProperties {
        /// Force name.
        force: String,
        /// What contradicts what.
        reason: &'static str,
    },
}

impl ForceError {
    pub(crate) fn check(
        force: &str,
        element: usize,
        parameter: &'static str,
        value: f64,
        ok: bool,
        requirement: &'static str,
    ) -> Result<(), ForceError> {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(ForceError::InvalidParameter { force: force.to_string(), element, parameter, value, requirement })
        }
    }

    pub(crate) fn check_particle(
        force: &str,
        element: usize,
        particle: usize,
        n_particles: usize,
    ) -> Result<(), ForceError> {
        if particle < n_particles {
            Ok(())
        } else {
            Err(ForceError::ParticleOutOfRange { force: force.to_string(), element, particle, n_particles })
        }
    }
}
