use super::{AdaptiveOptions, ErrorNorm};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// A one-step scheme with a local error estimate, as driven by [`super::AdaptiveStepper`].
///
/// Vectors are in the layout of [`State::y`]: all positions, then all velocities (`2·D·n`).
pub trait EmbeddedScheme<const D: usize> {
    /// The scheme's name (e.g. `"dopri5"`).
    fn name(&self) -> &'static str;

    /// The scheme taking the steps now: [`EmbeddedScheme::name`] except for a composite such as
    /// [`super::Auto`], which names its current partner.
    fn active_scheme(&self) -> &'static str {
        self.name()
    }

    /// Order p of the solution it propagates.
    fn order(&self) -> usize;

    /// Order k of its error estimate: err ∝ h^k for small h (the controller's exponent 1/k).
    fn estimate_order(&self) -> usize;

    /// Attempts a step from `state` (at `state.t`) of size `h`: writes the candidate end state
    /// into `state` (not `state.t`) and its local error estimate into `error`. Work is added to
    /// `stats` even when the attempt fails. On failure the caller restores `state`.
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: &mut [f64],
        stats: &mut StepStats,
    ) -> Result<(), StepError>;

    /// The error norm of the last attempt, from `error` as written by it and the step's start
    /// `y0` and candidate end `y1` (default: [`ErrorNorm::rms`]).
    fn error_norm(&self, norm: &ErrorNorm, error: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        norm.rms(error, y0, y1)
    }

    /// The last attempt was accepted and `state` (kinematic particles snapped, t advanced) is
    /// the new state: commit any history (first-same-as-last stages, multistep values).
    fn accept(&mut self, state: &State<D>) {
        let _ = state;
    }

    /// The last attempt was rejected: its stages must not be used again.
    fn reject(&mut self) {}

    /// Forgets all history (topology change, or a state edited from outside).
    fn reset(&mut self) {}

    /// The scheme's own choice of the next step size after an attempt of size `h` with error
    /// norm `error_norm` was accepted (`accepted`) or rejected by the error test, given the
    /// driver controller's proposal `proposal`; the default keeps it. Variable-order schemes
    /// choose their order and step together here. The driver still caps the result at
    /// [`EmbeddedScheme::max_step_ratio`] and at the options' step bounds.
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

    /// The run's tolerances, before the first attempt: implicit schemes tie their Newton
    /// tolerances to them.
    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        let _ = options;
    }
}
