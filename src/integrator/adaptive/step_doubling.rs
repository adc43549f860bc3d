use super::EmbeddedScheme;
use crate::integrator::{Integrator, StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// A local error estimate for any one-step fixed-step [`Integrator`] of order p by step
/// doubling (Richardson): from the same start, one step of h gives y_h and two steps of h/2 give
/// y_{h/2}; since y_{h/2} − y(t + h) ≈ C·h^(p+1)/2^p and y_h − y(t + h) ≈ C·h^(p+1),
///
/// e = (y_{h/2} − y_h)/(2^p − 1)
///
/// estimates the error of y_{h/2}, which is the value propagated (no extrapolation, so the
/// scheme's qualitative properties — symplecticity, energy behaviour — are kept). The estimate
/// is O(h^(p+1)): the controller's order is k = p + 1. Cost: three steps per step advanced, in
/// pairs of half steps (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4).
///
/// For one-step schemes only: a multistep scheme's history would see the trial steps.
pub struct StepDoubling<const D: usize> {
    inner: Box<dyn Integrator<D>>,
    order: usize,
    full: State<D>,
}

impl<const D: usize> StepDoubling<D> {
    /// Wraps `inner`, a one-step scheme of global order `order`.
    pub fn new(inner: Box<dyn Integrator<D>>, order: usize) -> Self {
        Self { inner, order: order.max(1), full: State::default() }
    }

    /// The wrapped integrator.
    pub fn inner(&self) -> &dyn Integrator<D> {
        self.inner.as_ref()
    }
}

impl<const D: usize> StepDoubling<D> {
    /// The full step on the copy, then the two half steps on `state`.
    fn three_steps(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        work: &mut StepStats,
    ) -> Result<(), StepError> {
        let t0 = state.t;
        work.accumulate(&self.inner.step(model, &mut self.full, h)?);
        let half = 0.5 * h;
        work.accumulate(&self.inner.step(model, state, half)?);
        state.t = t0 + half;
        work.accumulate(&self.inner.step(model, state, half)?);
        Ok(())
    }
}

impl<const D: usize> EmbeddedScheme<D> for StepDoubling<D> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn order(&self) -> usize {
        self.order
    }

    fn estimate_order(&self) -> usize {
        self.order + 1
    }

    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: &mut [f64],
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t0 = state.t;
        self.full.copy_from(state);
        let mut work = StepStats::default();
        let result = self.three_steps(model, state, h, &mut work);
        state.t = t0;
        // The inner steps are one attempt; the driver counts attempts.
        work.steps = 0;
        stats.accumulate(&work);
        result?;
        let denom = 2f64.powi(self.order as i32) - 1.0;
        for ((e, a), b) in error.iter_mut().zip(state.y()).zip(self.full.y()) {
            *e = (a - b) / denom;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}
