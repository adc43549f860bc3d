//! Drivers that step a [`crate::system::ParticleSystem`] with a scheme: above the schemes and
//! the system, so that neither imports the other's driver. Fixed steps are
//! [`crate::system::ParticleSystem::step`] and [`crate::system::ParticleSystem::run_until`];
//! error control is [`AdaptiveStepper`].

mod adaptive_stepper;

pub use adaptive_stepper::{AdaptiveStepper, Frame};
