use super::{Integrator, Scheme, StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// One fixed step of size `h`: the controller that always accepts. The attempt is accepted as
/// it is (with `state.t` advanced to t + h for [`Scheme::accept`]), or, when the scheme allows
/// it ([`Scheme::halving`]) and the attempt failed, retried as sub-steps: a failed sub-step is
/// retried at half its size, the remaining sub-steps keep the reduced size, and the last one
/// ends exactly at t + h. Every halving is counted in `step_halvings`; after the allowed number,
/// or once half a sub-step no longer advances t in floating point, the step fails with
/// [`StepError::HalvingLimit`] and the scheme's history is restored (a
/// non-finite force fails at once: a smaller step does not repair a NaN). On failure the caller
/// ([`crate::system::ParticleSystem::step`]) restores the state.
pub fn fixed_step<S: Scheme<D> + ?Sized, const D: usize>(
    scheme: &mut S,
    model: &mut Model<D>,
    state: &mut State<D>,
    h: f64,
) -> Result<StepStats, StepError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(StepError::InvalidStepSize { h });
    }
    let mut stats = StepStats { steps: 1, ..StepStats::default() };
    let t0 = state.t;
    let Some(max_halvings) = scheme.halving() else {
        if let Err(e) = scheme.attempt(model, state, h, None, &mut stats) {
            scheme.reject();
            return Err(e);
        }
        state.t = t0 + h;
        scheme.accept(state);
        return Ok(stats);
    };
    scheme.save_history();
    let t_end = t0 + h;
    let (mut t, mut sub, mut halvings) = (t0, h, 0);
    let mut last_failure = None;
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
        state.t = t;
        match scheme.attempt(model, state, h_try, None, &mut stats) {
            Ok(()) => {
                let next = if h_try == h || h_try == t_end - t { t_end } else { t + h_try };
                if next <= t {
                    // A sub-step below half an ulp of t does not advance it (t ≈ 1e13 s with
                    // h = 0.01 s looped forever): the halvings cannot reach t + h.
                    scheme.restore_history();
                    state.t = t0;
                    let last = last_failure.take().unwrap_or(StepError::InvalidStepSize { h: h_try });
                    return Err(StepError::HalvingLimit { t: t0, halvings, h: h_try, last: Box::new(last) });
                }
                t = next;
                state.t = t;
                scheme.accept(state);
            }
            Err(e) => {
                scheme.reject();
                let retry = !matches!(e, StepError::InvalidStepSize { .. } | StepError::NonFinite { .. });
                // Nor does halving on once the half step is lost in t's rounding (or underflows).
                let stuck = t + 0.5 * h_try <= t;
                if !retry || halvings == max_halvings || stuck {
                    scheme.restore_history();
                    state.t = t0;
                    return Err(if retry {
                        StepError::HalvingLimit { t: t0, halvings, h: h_try, last: Box::new(e) }
                    } else {
                        e
                    });
                }
                halvings += 1;
                stats.step_halvings += 1;
                sub = 0.5 * h_try;
                last_failure = Some(e);
            }
        }
    }
    Ok(stats)
}

/// Every scheme is a fixed-step [`Integrator`] through [`fixed_step`].
impl<const D: usize, S: Scheme<D>> Integrator<D> for S {
    fn name(&self) -> &'static str {
        self.info().name
    }

    fn step(&mut self, model: &mut Model<D>, state: &mut State<D>, h: f64) -> Result<StepStats, StepError> {
        fixed_step(self, model, state, h)
    }

    fn first_evaluation_at_start(&self) -> bool {
        Scheme::first_evaluation_at_start(self)
    }

    fn reset(&mut self) {
        Scheme::reset(self);
    }
}
