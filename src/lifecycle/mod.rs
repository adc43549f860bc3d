//! Particle lifecycle: emitters that add particles at a rate, lifetimes, and removal of expired
//! particles, applied to a [`crate::system::ParticleSystem`] between steps.
//!
//! An [`Emitter`] draws positions ([`PositionDistribution`]), velocities
//! ([`VelocityDistribution`]) and lifetimes ([`Lifetime`]) from a seeded [`crate::random::Rng`] (rand_xoshiro's xoshiro256**),
//! so a run is reproducible. A [`Lifecycle`] owns emitters and the particles' death times and
//! applies both after each step.
//!
//! Cost of topology changes: emitted particles are attached to no Jacobian-declaring force, so
//! they live in the diagonal tail of the Jacobian pattern; emitting and expiring them re-lays
//! the tail but never rebuilds the coupled prefix or invalidates its symbolic factorization
//! (see [`crate::model::Model::jacobian_topology_version`]). Attaching a spring to an emitted
//! particle moves it into the coupled prefix: one rebuild.
//!
//! Not covered: emission from moving emitters along a path within a step (the emitter is
//! where it is at the end of the interval), and collisions.

mod distribution;
mod emitter;
mod error;
mod manager;

pub use distribution::{Lifetime, PositionDistribution, VelocityDistribution};
pub use emitter::{Emitter, Spawn};
pub use error::{EmitterError, LifecycleError};
pub use manager::{Lifecycle, LifecycleReport};
