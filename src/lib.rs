//! `stiff`: time-stepping of stiff particle systems in R^D (D = 2 or 3) — mass-spring
//! networks, cloth, chains, jelly — at step sizes where explicit schemes blow up.
//!
//! # The workflow
//!
//! Build a scene, pick a scheme, step, read the statistics and the energy:
//!
//! ```
//! use stiff::prelude::*;
//!
//! // A 16×16 cloth, 1 m square and 1 kg, hanging from two corners; springs of k = 10⁶ N/m.
//! let mut cloth = Cloth::new(16).stiffness(1e6).build()?;
//! let start = cloth.positions().to_vec();
//!
//! // Backward Euler, solved by Newton on A = M − h·D − h²·K (sparse Cholesky).
//! let mut scheme = BackwardEuler::new(NewtonOptions::default());
//! let e0 = cloth.energy();
//! let mut total = StepStats::default();
//! for _frame in 0..10 {
//!     let stats = cloth.step(&mut scheme, 1.0 / 30.0)?; // h = 1/30 s, far above the explicit limit
//!     total.accumulate(&stats);
//! }
//! let e1 = cloth.energy();
//!
//! println!("{total}"); // steps, Newton iterations, factorizations, …
//! let (_, moved) = cloth.max_displacement(&start).unwrap();
//! assert!(moved > 0.1, "the cloth fell and swung");
//! // Backward Euler only removes energy: kinetic + potential fell by at least the work done
//! // by drag, which the ledger books as dissipated.
//! assert!(e1.mechanical() < e0.mechanical());
//! assert!(e1.dissipated > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # What is where
//!
//! - Scenes: the builders [`Cloth`](scene::library::Cloth), [`Chain`](scene::library::Chain),
//!   [`Jelly`](scene::library::Jelly), [`Bank`](scene::library::Bank) (all in the [`prelude`]),
//!   or any [`ParticleSystem`](system::ParticleSystem) built particle by particle with
//!   [`force`]s; JSON scene files in [`scene`].
//! - Schemes: one type each, implementing the core trait [`Scheme`](integrator::Scheme)
//!   (attempt, accept or reject), hence [`Integrator`](integrator::Integrator) — explicit baselines
//!   ([`integrator::explicit`]), implicit schemes solved by Newton on M − a·h·D − b·h²·K
//!   ([`integrator::implicit`], options in [`NewtonOptions`](integrator::implicit::NewtonOptions)),
//!   error-controlled stepping ([`driver::AdaptiveStepper`], [`integrator::adaptive`]); by name through
//!   [`IntegratorKind`](integrator::IntegratorKind).
//! - Underneath: particles and states ([`state`]), forces with Jacobians K = ∂f/∂x and
//!   D = ∂f/∂v written into a sparse [`assembly::JacobianPattern`] built once per scene, the
//!   [`model`] that assembles them, linear solves ([`linsolve`]).
//! - Tools: the benchmark suite ([`bench`](mod@bench)), amplification factors and energy regression tests
//!   ([`analysis`]), static equilibria ([`minimize`]), and the particle toolbox ([`motion`],
//!   [`lifecycle`], [`advection`], [`sampling`], [`nbody`], [`ode`]).
//!
//! The exact results the tests assert are collected in `docs/oracles.md` in the repository.
//! The intended public surface (what is API, what is public only for the workspace's own
//! members) is `docs/public-api.md`. Options structs are `#[non_exhaustive]`: build them from
//! `Default::default()` (or their constructor) with the chainable setters of the same name as
//! each field, e.g. `NewtonOptions::default().max_iterations(20)`.
//!
//! # Cargo features
//!
//! - `rayon` (default): parallel all-pairs forces, advection and stability searches on
//!   rayon's pool (results bitwise identical to the sequential ones). Without it, everything
//!   runs sequentially and rayon is not compiled.
//!
//! `serde` and `serde_json` are not optional: scene files, the energy-regression golden files
//! and the benchmark suite's results are the library's own formats. The command line (clap,
//! progress bars, plots) is the separate package `stiff-cli` (binary `stiff`); a program that
//! depends on `stiff` compiles none of it.
#![warn(missing_docs)]

pub mod advection;
pub mod analysis;
pub mod assembly;
pub mod bench;
pub mod driver;
pub mod fit;
pub mod force;
pub mod frames;
pub mod gradient;
pub mod integrator;
pub mod lifecycle;
pub mod linsolve;
pub mod minimize;
pub mod model;
pub mod motion;
pub mod nbody;
pub mod nonlinear;
pub mod ode;
pub mod parallelism;
pub mod random;
pub mod sampling;
pub mod scene;
mod setters;
pub mod small_dense;
pub mod state;
pub mod system;

/// What most programs need: the system and the standard scenes, the common forces, the
/// schemes of the README's table that programs pick most, and the step's statistics and errors.
/// Everything else is one path away (`stiff::force::…`, `stiff::integrator::…`).
pub mod prelude {
    pub use crate::driver::AdaptiveStepper;
    pub use crate::force::{AnchorSpring, AnchorSprings, Drag, Force, Gravity, HookeanSpring, HookeanSprings};
    pub use crate::integrator::adaptive::AdaptiveOptions;
    pub use crate::integrator::explicit::{ForwardEuler, Rk4, SymplecticEuler, VelocityVerlet};
    pub use crate::integrator::implicit::{
        BackwardEuler, Bdf2, ImplicitMidpoint, LinearizedBackwardEuler, NewtonOptions, NonlinearSolverKind,
    };
    pub use crate::integrator::{Integrator, IntegratorKind, StepError, StepStats};
    pub use crate::scene::library::{Bank, Chain, Cloth, Jelly};
    pub use crate::system::{EnergyReport, ParticleSystem};
}

#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
