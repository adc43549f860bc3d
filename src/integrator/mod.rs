//! Time integrators.
//!
//! Every scheme is one type implementing the core trait [`Scheme`] — attempt a step, then
//! accept or reject it — with its order, error estimate, implicitness and stability as data on
//! the type ([`SchemeType::INFO`], a [`SchemeInfo`]). A fixed step is the controller that always
//! accepts ([`fixed_step`]), so every scheme is an [`Integrator`], the trait
//! [`crate::system::ParticleSystem::step`] takes; error control is
//! [`crate::driver::AdaptiveStepper`] with the tools of [`adaptive`]. The registry
//! [`IntegratorKind`] (names for the CLI, scene files and the benchmark suite) is derived from
//! the types: adding a scheme is one file and one registry line.
//!
//! - [`explicit`]: forward Euler, symplectic Euler, explicit midpoint, RK4, velocity Verlet,
//!   Dormand–Prince 5(4) and 8(5,3);
//! - [`implicit`]: backward Euler (and its one-iteration linearization), implicit midpoint,
//!   BDF2, TR-BDF2, ESDIRK3, the variable-order NDF/BDF 1–5, solved by Newton on the
//!   end-of-step velocities, and the Rosenbrock methods Rodas5P and ROS34PW2 (no Newton);
//! - [`Auto`]: the automatic choice between an explicit pair and the implicit schemes.

pub mod adaptive;
mod auto;
mod error;
pub mod explicit;
mod fixed_step;
pub mod implicit;
mod info;
mod registry;
mod scheme;
mod stats;

pub use auto::{Auto, AutoMode};
pub use error::StepError;
pub use fixed_step::fixed_step;
pub use info::{Implicitness, SchemeInfo, Stability, StabilityModel, StepMatrixFn};
pub use registry::IntegratorKind;
pub use scheme::{Scheme, SchemeType};
pub use stats::{NewtonJacobian, ResidualHistory, StepStats};

use crate::model::Model;
use crate::state::State;

/// A time-stepping scheme for particle systems, as [`crate::system::ParticleSystem::step`]
/// drives it: one step of a given size. Every [`Scheme`] is one (a fixed step that always
/// accepts, see [`fixed_step`]); implement it directly for a stepping rule of your own.
///
/// `step` writes the state at `t + h` into `state` (positions and velocities; the caller,
/// usually [`crate::system::ParticleSystem::step`], sets `state.t` to t + h, snaps kinematic
/// particles and restores the state when an error is returned).
///
/// ```
/// use stiff::model::Model;
/// use stiff::prelude::*;
/// use stiff::state::State;
/// // A user integrator: a drift with the current velocity (forces ignored).
/// struct Drift;
/// impl<const D: usize> Integrator<D> for Drift {
///     fn name(&self) -> &'static str {
///         "drift"
///     }
///     fn step(&mut self, _: &mut Model<D>, state: &mut State<D>, h: f64) -> Result<StepStats, StepError> {
///         let (x, v) = state.split_mut();
///         x.iter_mut().zip(v.iter()).for_each(|(x, v)| *x += h * v);
///         Ok(StepStats { steps: 1, ..StepStats::default() })
///     }
/// }
/// let mut sys = ParticleSystem::<2>::new();
/// sys.add_particle([0.0; 2], [1.0, 0.0], 1.0).unwrap();
/// sys.step(&mut Drift, 0.5).unwrap();
/// assert_eq!(sys.positions()[0], [0.5, 0.0]);
/// ```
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
