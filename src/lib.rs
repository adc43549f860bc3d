//! `stiff`: time-stepping of stiff particle systems in R^D (D = 2 or 3).
//!
//! A [`system::ParticleSystem`] holds particles (free, pinned or kinematic) and
//! [`force::Force`]s that evaluate f(x, v, t) and write their Jacobians K = ∂f/∂x and
//! D = ∂f/∂v into a sparse [`assembly::JacobianPattern`] built once per scene.
//! [`integrator`]s advance it: explicit baselines and implicit schemes solved by Newton on
//! M − a·h·D − b·h²·K.
#![warn(missing_docs)]

pub mod advection;
pub mod analysis;
pub mod assembly;
pub mod bench;
pub mod force;
pub mod frames;
pub mod integrator;
pub mod lifecycle;
pub mod linsolve;
pub mod minimize;
pub mod model;
pub mod motion;
pub mod nbody;
pub mod ode;
pub mod random;
pub mod sampling;
pub mod scene;
pub mod state;
pub mod system;

/// The types most programs need.
pub mod prelude {
    pub use crate::force::{
        AnchorSpring, AnchorSprings, Coulomb, DampingJacobian, Drag, Force, ForceProperties, Gravitation, Gravity,
        HookeanSpring, HookeanSprings, UserForce, ZeroLengthSpring, ZeroLengthSprings,
    };
    pub use crate::integrator::explicit::{
        ExplicitMidpoint, ForwardEuler, Rk4, SymplecticEuler, SymplecticEulerAdjoint, VelocityVerlet,
    };
    pub use crate::integrator::implicit::{
        BackwardEuler, Bdf2, ImplicitMidpoint, LinearSolverChoice, LinearizedBackwardEuler, NewtonOptions,
    };
    pub use crate::integrator::{Integrator, IntegratorKind, StepError, StepStats};
    pub use crate::model::SystemError;
    pub use crate::scene::{DynScene, RunSettings, SceneError, SceneFile};
    pub use crate::state::{ParticleKind, State};
    pub use crate::system::{EnergyReport, ParticleSystem};
}

#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
