use super::stepping::{classify, clip_to_end, min_step_at, reached, Failure};
use super::{starting_step, AdaptiveError, AdaptiveOptions, AdaptiveStats, ErrorNorm, PiController};
use crate::integrator::explicit::{Dop853, Dopri5};
use crate::integrator::StepError;
use crate::ode::OdeSystem;

/// An explicit embedded pair on a plain [`OdeSystem`] (see [`AdaptiveOde`]).
pub trait EmbeddedRk {
    /// Order k of the error estimate.
    fn estimate_order(&self) -> usize;
    /// Attempts a step from (t, y) of size h: the result into `y`, an estimate into `error`;
    /// returns the evaluations of F.
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        error: &mut [f64],
    ) -> usize;
    /// Error norm of the last attempt.
    fn error_norm(&self, norm: &ErrorNorm, error: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        norm.rms(error, y0, y1)
    }
    /// The last attempt is accepted and ends at (t, y).
    fn commit(&mut self, t: f64, y: &[f64]);
}

impl EmbeddedRk for Dopri5 {
    fn estimate_order(&self) -> usize {
        5
    }
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        error: &mut [f64],
    ) -> usize {
        self.attempt_ode(sys, t, y, h, Some(error))
    }
    fn commit(&mut self, t: f64, y: &[f64]) {
        Dopri5::commit(self, t, y);
    }
}

impl EmbeddedRk for Dop853 {
    fn estimate_order(&self) -> usize {
        8
    }
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        error: &mut [f64],
    ) -> usize {
        self.attempt_ode(sys, t, y, h, Some(error))
    }
    fn error_norm(&self, norm: &ErrorNorm, _error: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        self.error_norm_with(norm, y0, y1)
    }
    fn commit(&mut self, t: f64, y: &[f64]) {
        Dop853::commit(self, t, y);
    }
}

/// Error-controlled integration of a plain [`OdeSystem`] with an explicit pair, with the same
/// controller, minimum step and statistics as [`crate::driver::AdaptiveStepper`]. The tolerance layout
/// is an [`ErrorNorm`] (e.g. [`ErrorNorm::second_order`] for y = (x, v)); `options.atol` and
/// `atol_velocity` are not used.
pub struct AdaptiveOde<R> {
    scheme: R,
    options: AdaptiveOptions,
    norm: ErrorNorm,
    controller: PiController,
    y0: Vec<f64>,
    error: Vec<f64>,
    work: (Vec<f64>, Vec<f64>),
    h_next: Option<f64>,
    stats: AdaptiveStats,
}

impl<R: EmbeddedRk> AdaptiveOde<R> {
    /// The driver for `scheme` with `options` (checked) and tolerances `norm`.
    pub fn new(scheme: R, options: AdaptiveOptions, norm: ErrorNorm) -> Result<Self, AdaptiveError> {
        options.validate()?;
        Ok(Self {
            scheme,
            controller: PiController::new(&options),
            options,
            norm,
            y0: Vec::new(),
            error: Vec::new(),
            work: (Vec::new(), Vec::new()),
            h_next: None,
            stats: AdaptiveStats::new(),
        })
    }

    /// Statistics so far.
    pub fn stats(&self) -> &AdaptiveStats {
        &self.stats
    }

    /// The scheme.
    pub fn scheme(&self) -> &R {
        &self.scheme
    }

    /// Integrates `sys` from (t, y) to `t_end`, calling `observe(t, y)` after every accepted
    /// step. On error `y` (and the returned time in the error) is the last accepted state.
    /// Returns the time reached (t_end) and the statistics.
    pub fn run<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        mut t: f64,
        y: &mut [f64],
        t_end: f64,
        mut observe: impl FnMut(f64, &[f64]),
    ) -> Result<AdaptiveStats, AdaptiveError> {
        if t_end.is_nan() || t_end < t {
            return Err(AdaptiveError::InvalidEndTime { t, t_end });
        }
        let n = y.len();
        for b in [&mut self.y0, &mut self.error, &mut self.work.0, &mut self.work.1] {
            b.resize(n, 0.0);
        }
        let k = self.scheme.estimate_order();
        let mut h = match (self.h_next, self.options.initial_step) {
            (Some(h), _) | (None, Some(h)) => h,
            (None, None) => {
                let f0 = &mut self.error;
                sys.rhs(t, y, f0);
                let (w0, w1) = (&mut self.work.0, &mut self.work.1);
                let h = starting_step(&self.norm, k, t, y, f0, (w0, w1), |t, y, f| sys.rhs(t, y, f));
                self.stats.extra_force_evaluations += 2;
                self.stats.initial_step = h;
                h
            }
        };
        while !reached(t, t_end) {
            if self.stats.accepted >= self.options.max_steps {
                return Err(AdaptiveError::TooManySteps { steps: self.stats.accepted, t, h });
            }
            let h_min = min_step_at(&self.options, t);
            h = clip_to_end(t, t_end, h.clamp(h_min, self.options.max_step));
            self.y0.copy_from_slice(y);
            self.stats.work.force_evaluations += self.scheme.attempt(sys, t, y, h, &mut self.error);
            self.stats.work.steps += 1;
            let estimate = self.scheme.error_norm(&self.norm, &self.error, &self.y0, y);
            let floor = self.norm.roundoff_floor(&self.y0, y);
            let err = if estimate.is_nan() { estimate } else { estimate.max(floor) };
            if err <= 1.0 {
                t = if h == t_end - t { t_end } else { t + h };
                self.scheme.commit(t, y);
                self.stats.record_accepted(h);
                h = self.controller.accept(h, err, k);
                self.h_next = Some(h);
                observe(t, y);
                continue;
            }
            y.copy_from_slice(&self.y0);
            let e = StepError::LocalErrorTooLarge { t, h, error_norm: err };
            let h_new = match classify(&e) {
                Some(Failure::ErrorTest(err)) => {
                    self.stats.rejected += 1;
                    self.controller.reject(h, err, k)
                }
                _ => {
                    self.stats.non_finite_failures += 1;
                    self.controller.failure(h)
                }
            };
            if h <= h_min * (1.0 + 1e-9) {
                return Err(AdaptiveError::StepTooSmall { t, h_min, error_norm: err, last: Box::new(e) });
            }
            h = if floor > 1.0 { h_min } else { h_new };
        }
        Ok(self.stats)
    }
}
