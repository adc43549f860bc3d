use std::sync::Arc;

use super::{ParticleKind, Trajectory};

/// A particle to add with [`crate::system::ParticleSystem::add_batch`]: its kind, initial
/// state and mass.
///
/// A pinned particle's velocity is zero and a kinematic particle's position and velocity come
/// from its path at the system's current time, whatever the fields say; the mass counts only
/// for free particles (the others get 1 kg, as with the single `add_*` methods).
#[derive(Clone, Debug)]
pub struct NewParticle<const D: usize> {
    /// Position at the current time in m.
    pub position: [f64; D],
    /// Velocity in m/s.
    pub velocity: [f64; D],
    /// Mass in kg (positive and finite for a free particle).
    pub mass: f64,
    /// How it moves.
    pub kind: ParticleKind<D>,
}

impl<const D: usize> NewParticle<D> {
    /// A free particle at `position` with `velocity` and `mass`.
    pub fn free(position: [f64; D], velocity: [f64; D], mass: f64) -> Self {
        Self { position, velocity, mass, kind: ParticleKind::Free }
    }

    /// A particle held fixed at `position`.
    pub fn pinned(position: [f64; D]) -> Self {
        Self { position, velocity: [0.0; D], mass: 1.0, kind: ParticleKind::Pinned }
    }

    /// A particle that follows `path`.
    pub fn kinematic(path: Arc<dyn Trajectory<D>>) -> Self {
        Self { position: [0.0; D], velocity: [0.0; D], mass: 1.0, kind: ParticleKind::Kinematic(path) }
    }
}
