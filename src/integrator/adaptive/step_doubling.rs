use super::AdaptiveOptions;
use crate::integrator::{fixed_step, Scheme, SchemeInfo, StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// A local error estimate for any one-step scheme of order p by step doubling (Richardson):
/// from the same start, one step of h gives y_h and two steps of h/2 give y_{h/2}; since
/// y_{h/2} − y(t + h) ≈ C·h^(p+1)/2^p and y_h − y(t + h) ≈ C·h^(p+1),
///
/// e = (y_{h/2} − y_h)/(2^p − 1)
///
/// estimates the error of y_{h/2}, which is the value propagated (no extrapolation, so the
/// scheme's qualitative properties — symplecticity, energy behaviour — are kept). The estimate
/// is O(h^(p+1)): the controller's order is k = p + 1. Cost: three steps per step advanced, in
/// pairs of half steps (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4). Each of them is a
/// fixed step of the inner scheme ([`fixed_step`]).
///
/// For one-step schemes only: a multistep scheme's history would see the trial steps.
///
/// ```
/// use stiff::integrator::adaptive::StepDoubling;
/// use stiff::integrator::{Scheme, StepStats};
/// use stiff::prelude::*;
/// // x'' = −x with implicit midpoint (order 2): the estimate of one attempt is of order h³.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let mut scheme = StepDoubling::new(ImplicitMidpoint::default());
/// assert_eq!(scheme.info().estimate_order, Some(3));
/// let (model, state) = sys.parts_mut();
/// let mut error = vec![0.0; state.y().len()];
/// scheme.attempt(model, state, 0.1, Some(&mut error), &mut StepStats::default()).unwrap();
/// let estimate = error.iter().map(|e| e * e).sum::<f64>().sqrt();
/// assert!(estimate > 1e-5 && estimate < 1e-3);
/// ```
pub struct StepDoubling<S, const D: usize> {
    inner: S,
    full: State<D>,
}

impl<S: Scheme<D>, const D: usize> StepDoubling<S, D> {
    /// Wraps `inner`, a one-step scheme (its order is read from its [`SchemeInfo`]).
    pub fn new(inner: S) -> Self {
        Self { inner, full: State::default() }
    }

    /// The wrapped scheme.
    pub fn inner(&self) -> &S {
        &self.inner
    }

    /// The full step on the copy, then the two half steps on `state`.
    fn three_steps(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        work: &mut StepStats,
    ) -> Result<(), StepError> {
        let t0 = state.t;
        work.accumulate(&fixed_step(&mut self.inner, model, &mut self.full, h)?);
        let half = 0.5 * h;
        work.accumulate(&fixed_step(&mut self.inner, model, state, half)?);
        state.t = t0 + half;
        work.accumulate(&fixed_step(&mut self.inner, model, state, half)?);
        Ok(())
    }
}

impl<S: Scheme<D>, const D: usize> Scheme<D> for StepDoubling<S, D> {
    fn info(&self) -> SchemeInfo {
        let inner = self.inner.info();
        SchemeInfo { estimate_order: Some(inner.order.max(1) + 1), ..inner }
    }

    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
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
        if let Some(error) = error {
            let denom = 2f64.powi(self.inner.info().order.max(1) as i32) - 1.0;
            for ((e, a), b) in error.iter_mut().zip(state.y()).zip(self.full.y()) {
                *e = (a - b) / denom;
            }
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        self.inner.set_tolerances(options);
    }
}
