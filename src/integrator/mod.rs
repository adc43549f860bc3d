//! Time integrators. Explicit schemes step any [`crate::ode::OdeSystem`] (or
//! [`crate::ode::SecondOrderSystem`]); every scheme steps a particle system through
//! [`Integrator`].

pub mod adaptive;
mod error;
pub mod explicit;
pub mod implicit;
mod registry;
mod stats;

pub use error::StepError;
pub use registry::IntegratorKind;
pub use stats::{ResidualHistory, StepStats};

use crate::model::Model;
use crate::state::State;

/// A time-stepping scheme for particle systems.
///
/// `step` writes the state at `t + h` into `state` (positions and velocities; the caller, usually
/// [`crate::system::ParticleSystem::step`], advances `state.t`, snaps kinematic particles and
/// restores the state when an error is returned).
pub trait Integrator<const D: usize> {
    /// The scheme's name as used on the command line (e.g. `"rk4"`).
    fn name(&self) -> &'static str;

    /// Advances `state` from `state.t` to `state.t + h`.
    fn step(&mut self, model: &mut Model<D>, state: &mut State<D>, h: f64) -> Result<StepStats, StepError>;

    /// True when the first force evaluation of `step` is a(t₀, x₀, v₀) on `state` as handed in
    /// (through [`Model::eval_accelerations`], positions and velocities read in place before any
    /// change): Runge–Kutta schemes, symplectic Euler, velocity Verlet. The caller may then hand
    /// the model that acceleration beforehand when it has it —
    /// [`crate::system::ParticleSystem::step`] does when its energy ledger evaluated the end of
    /// the previous step — and that evaluation becomes a copy. The hand-over is keyed on t₀ and
    /// the addresses of the state's positions and velocities, and any other evaluation first
    /// drops it; a scheme that changes x or v in place before evaluating at t₀ must answer
    /// `false`. Default `false`.
    fn first_evaluation_at_start(&self) -> bool {
        false
    }

    /// Forgets any history (multistep schemes, cached factorizations).
    ///
    /// [`crate::system::ParticleSystem::step`] calls it whenever
    /// [`crate::model::Model::topology_version`] moves (every emission or removal). A symbolic
    /// factorization of the Jacobian pattern's coupled prefix may survive it when keyed on
    /// [`crate::model::Model::jacobian_topology_version`] instead.
    fn reset(&mut self) {}
}
