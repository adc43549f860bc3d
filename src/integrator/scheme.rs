use super::adaptive::{AdaptiveOptions, ErrorNorm};
use super::implicit::NewtonOptions;
use super::{SchemeInfo, StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// The core trait of every time-stepping scheme: **attempt** a step, then the driver
/// **accepts** or **rejects** it.
///
/// A fixed step is the controller that always accepts (every `Scheme` is an
/// [`super::Integrator`] that way, see [`super::fixed_step`]); error control
/// ([`crate::driver::AdaptiveStepper`]) accepts when the local error estimate meets the
/// tolerance. The facts about the scheme — order, error estimate, implicitness, stability —
/// are its [`SchemeInfo`].
///
/// Vectors are in the layout of [`State::y`]: all positions, then all velocities (`2·D·n`).
///
/// ```
/// use stiff::integrator::{Scheme, SchemeType, StepStats};
/// use stiff::prelude::*;
/// let mut sys = ParticleSystem::<2>::new();
/// sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// sys.add_force(Box::new(Gravity::new([0.0, -9.81]))).unwrap();
/// let mut scheme = Rk4::default();
/// assert_eq!(Rk4::INFO.order, 4);
/// let (model, state) = sys.parts_mut();
/// let mut stats = StepStats::default();
/// scheme.attempt(model, state, 0.1, None, &mut stats).unwrap();
/// scheme.accept(state);
/// assert_eq!(stats.force_evaluations, 4);
/// assert!((state.velocities()[0][1] + 0.981).abs() < 1e-12);
/// ```
pub trait Scheme<const D: usize> {
    /// Name, order, estimate order, implicitness and stability.
    fn info(&self) -> SchemeInfo;

    /// Attempts a step from `state` (at `state.t`) of size `h`: writes the candidate end state
    /// into `state` (positions and velocities, not `state.t`) and, when `error` is given, the
    /// local error estimate into it (schemes without an estimate leave it untouched). Work is
    /// added to `stats` even when the attempt fails. Nothing the scheme remembers between steps
    /// changes until [`Scheme::accept`]; on failure the caller restores `state`.
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError>;

    /// The error norm of the last attempt, from `error` as written by it and the step's start
    /// `y0` and candidate end `y1` (default: [`ErrorNorm::rms`]).
    fn error_norm(&self, norm: &ErrorNorm, error: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        norm.rms(error, y0, y1)
    }

    /// The last attempt was accepted and `state` (time advanced; kinematic particles may have
    /// been snapped onto their paths) is the new state: commit any history (first-same-as-last
    /// stages, multistep values, cached accelerations).
    fn accept(&mut self, state: &State<D>) {
        let _ = state;
    }

    /// The last attempt was rejected: its stages must not be used again.
    fn reject(&mut self) {}

    /// Forgets all history (topology change, or a state edited from outside). A symbolic
    /// factorization of the Jacobian pattern may survive it (see
    /// [`crate::model::Model::jacobian_topology_version`]).
    fn reset(&mut self) {}

    /// The scheme taking the steps now: [`SchemeInfo::name`] except for a composite such as
    /// [`super::Auto`], which names its current partner.
    fn active_scheme(&self) -> &'static str {
        self.info().name
    }

    /// The scheme's own choice of the next step size after an attempt of size `h` with error
    /// norm `error_norm` was accepted (`accepted`) or rejected by the error test, given the
    /// driver controller's proposal `proposal`; the default keeps it. Variable-order schemes
    /// choose their order and step together here. The driver still caps the result at
    /// [`Scheme::max_step_ratio`] and at the options' step bounds.
    fn propose_step(&mut self, h: f64, error_norm: f64, accepted: bool, proposal: f64) -> f64 {
        let _ = (h, error_norm, accepted);
        proposal
    }

    /// Largest ratio h_{n+1}/h_n the scheme tolerates (multistep zero-stability; default ∞).
    fn max_step_ratio(&self) -> f64 {
        f64::INFINITY
    }

    /// dy/dt at the end of the last accepted step, when the scheme has it for free.
    fn end_derivative(&self) -> Option<&[f64]> {
        None
    }

    /// The tolerances of an error-controlled run, before its first attempt: implicit schemes
    /// tie their Newton tolerances to them.
    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        let _ = options;
    }

    /// True when the first force evaluation of [`Scheme::attempt`] is a(t₀, x₀, v₀) on `state`
    /// as handed in, read in place before any change (Runge–Kutta schemes, symplectic Euler,
    /// velocity Verlet), so that a driver that already has that acceleration may hand it to the
    /// model beforehand; see [`super::Integrator::first_evaluation_at_start`], which a fixed
    /// step answers with this. Default `false`.
    fn first_evaluation_at_start(&self) -> bool {
        false
    }

    /// How many times a failed fixed step may be retried as sub-steps of half the size
    /// (`None`: never; see [`super::fixed_step`]). Implicit schemes take it from
    /// [`NewtonOptions::adaptive_halving`] and [`NewtonOptions::max_halvings`]. A scheme that
    /// allows halving must leave `state` unchanged when an attempt fails (the sub-steps retry
    /// from it).
    fn halving(&self) -> Option<usize> {
        None
    }

    /// Saves the history (multistep values), so that a fixed step that accepted some of its
    /// half-size sub-steps and then failed can undo them with [`Scheme::restore_history`].
    fn save_history(&mut self) {}

    /// Restores the history saved by [`Scheme::save_history`].
    fn restore_history(&mut self) {}
}

/// A scheme type the registry ([`super::IntegratorKind`]) is derived from: its
/// [`SchemeInfo`] as a constant and its construction from the shared options.
///
/// Adding a scheme is one file with a type implementing [`Scheme`] and this trait, and one
/// line in the registry.
pub trait SchemeType {
    /// The facts about the scheme (returned by [`Scheme::info`] too).
    const INFO: SchemeInfo;

    /// The scheme with `newton` as its Newton options (explicit schemes ignore them).
    fn with_options(newton: NewtonOptions) -> Self;
}

impl<const D: usize, S: Scheme<D> + ?Sized> Scheme<D> for Box<S> {
    fn info(&self) -> SchemeInfo {
        (**self).info()
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        (**self).attempt(model, state, h, error, stats)
    }
    fn error_norm(&self, norm: &ErrorNorm, error: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        (**self).error_norm(norm, error, y0, y1)
    }
    fn accept(&mut self, state: &State<D>) {
        (**self).accept(state)
    }
    fn reject(&mut self) {
        (**self).reject()
    }
    fn reset(&mut self) {
        Scheme::reset(&mut **self)
    }
    fn active_scheme(&self) -> &'static str {
        (**self).active_scheme()
    }
    fn propose_step(&mut self, h: f64, error_norm: f64, accepted: bool, proposal: f64) -> f64 {
        (**self).propose_step(h, error_norm, accepted, proposal)
    }
    fn max_step_ratio(&self) -> f64 {
        (**self).max_step_ratio()
    }
    fn end_derivative(&self) -> Option<&[f64]> {
        (**self).end_derivative()
    }
    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        (**self).set_tolerances(options)
    }
    fn first_evaluation_at_start(&self) -> bool {
        (**self).first_evaluation_at_start()
    }
    fn halving(&self) -> Option<usize> {
        (**self).halving()
    }
    fn save_history(&mut self) {
        (**self).save_history()
    }
    fn restore_history(&mut self) {
        (**self).restore_history()
    }
}
