//! The particle system: a [`crate::model::Model`] and its [`crate::state::State`], with energy
//! accounting and the step wrapper that leaves the state untouched when a step fails.

mod energy;
mod particle_system;

pub use energy::{EnergyLedger, EnergyReport};
pub use particle_system::ParticleSystem;
