//! The dynamics of a particle system without its state: masses, particle kinds, forces, the
//! free-DOF numbering and the Jacobian pattern, the scene's properties, and the assembly of
//! f, K, D and A = M − α·h·D − β·h²·K into that pattern.
//!
//! It sits below the integrators (which step a [`Model`] and a [`crate::state::State`]) and
//! above forces and assembly; [`crate::system::ParticleSystem`] owns one of each.

mod assembly;
mod error;
#[allow(clippy::module_inception)]
mod model;
mod power;
mod topology;

pub use error::SystemError;
pub use model::{Model, SceneProperties};
