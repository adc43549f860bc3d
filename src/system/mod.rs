//! The particle system: a [`crate::model::Model`] and its [`crate::state::State`], with energy
//! accounting, the step wrapper that leaves the state untouched when a step fails, and the
//! measures users read between steps (bounding box, displacement, kinetic energy per particle).

mod energy;
mod measures;
mod particle_system;

pub use energy::{EnergyLedger, EnergyReport};
pub use particle_system::ParticleSystem;
