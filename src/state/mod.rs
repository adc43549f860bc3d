//! Particle state: flat positions and velocities, per-particle kinds, and the map from
//! particles to the free degrees of freedom that enter implicit solves.

mod dof;
mod kind;
mod new_particle;
mod particle_state;
mod trajectory;

pub use dof::DofMap;
pub use kind::ParticleKind;
pub use new_particle::NewParticle;
pub use particle_state::State;
pub use trajectory::{LinearPath, OscillatingPath, Trajectory, TrajectoryFn};

/// Views a flat `[f64]` of length `D·n` as `n` points, without copying.
///
/// # Panics
/// Never for slices built by this crate; a length that is not a multiple of `D` is a bug.
pub fn as_points<const D: usize>(flat: &[f64]) -> &[[f64; D]] {
    let (points, rest) = flat.as_chunks::<D>();
    debug_assert!(rest.is_empty(), "flat length {} is not a multiple of {D}", flat.len());
    points
}

/// Mutable counterpart of [`as_points`].
pub fn as_points_mut<const D: usize>(flat: &mut [f64]) -> &mut [[f64; D]] {
    let (points, rest) = flat.as_chunks_mut::<D>();
    debug_assert!(rest.is_empty());
    points
}
