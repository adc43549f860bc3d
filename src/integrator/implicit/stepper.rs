use super::NewtonSolver;
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// One implicit scheme: how a step from (t, state) of size h becomes a [`super::NewtonProblem`].
pub(crate) trait ImplicitScheme {
    /// Attempts a step from time `t` (the state's positions and velocities) to `t + h`. On
    /// success it writes the new free positions and velocities into `state` (not `state.t`) and
    /// advances its own history; on failure it changes neither.
    fn attempt<const D: usize>(
        &mut self,
        newton: &mut NewtonSolver,
        model: &mut Model<D>,
        state: &mut State<D>,
        t: f64,
        h: f64,
        stats: &mut StepStats,
    ) -> Result<(), StepError>;

    /// Saves the history so that [`ImplicitScheme::rollback`] can undo the sub-steps of a
    /// failed adaptive step.
    fn checkpoint(&mut self) {}

    /// Restores the history saved by [`ImplicitScheme::checkpoint`].
    fn rollback(&mut self) {}

    /// Forgets the history.
    fn reset(&mut self) {}
}

/// One step of size `h`, or, with [`super::NewtonOptions::adaptive_halving`], as many sub-steps
/// as needed: a failed sub-step is retried at half the size, and the remaining sub-steps keep
/// the reduced size, until the step ends exactly at `t + h`. Every halving is counted in
/// `step_halvings`; after `max_halvings` of them the step fails with
/// [`StepError::HalvingLimit`] and the scheme's history is rolled back (a non-finite force fails
/// at once: a smaller step does not repair a NaN) (the state is restored by
/// [`crate::system::ParticleSystem::step`]).
pub(crate) fn take_step<S: ImplicitScheme, const D: usize>(
    scheme: &mut S,
    newton: &mut NewtonSolver,
    model: &mut Model<D>,
    state: &mut State<D>,
    h: f64,
) -> Result<StepStats, StepError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(StepError::InvalidStepSize { h });
    }
    let mut stats = StepStats { steps: 1, ..StepStats::default() };
    let t0 = state.t;
    let options = *newton.options();
    if !options.adaptive_halving {
        scheme.attempt(newton, model, state, t0, h, &mut stats)?;
        return Ok(stats);
    }
    scheme.checkpoint();
    let t_end = t0 + h;
    let (mut t, mut sub, mut halvings) = (t0, h, 0);
    // A remainder below this is rounding: the last sub-step absorbs it.
    let slack = 1e-12 * h;
    while t < t_end {
        // The whole step is tried with h itself (t_end − t₀ may differ from h in the last bit,
        // which would defeat factorizations cached for h).
        let h_try = if t == t0 && sub == h {
            h
        } else if t + sub >= t_end - slack {
            t_end - t
        } else {
            sub
        };
        match scheme.attempt(newton, model, state, t, h_try, &mut stats) {
            Ok(()) => {
                t = if h_try == h || h_try == t_end - t { t_end } else { t + h_try };
            }
            Err(e @ (StepError::InvalidStepSize { .. } | StepError::NonFinite { .. })) => {
                scheme.rollback();
                return Err(e);
            }
            Err(last) => {
                if halvings == options.max_halvings {
                    scheme.rollback();
                    return Err(StepError::HalvingLimit { t: t0, halvings, h: h_try, last: Box::new(last) });
                }
                halvings += 1;
                stats.step_halvings += 1;
                sub = 0.5 * h_try;
            }
        }
    }
    Ok(stats)
}
