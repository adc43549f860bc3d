use crate::integrator::adaptive::stepping::{classify, clip_to_end, close, min_step_at, reached, Failure};
use crate::integrator::adaptive::{
    starting_step, AdaptiveError, AdaptiveOptions, AdaptiveStats, ErrorNorm, HermiteSegment, PiController, StepDoubling,
};
use crate::integrator::{Integrator, Scheme, StepError, StepStats};
use crate::model::Model;
use crate::ode::OdeSystem;
use crate::state::{as_points, State};
use crate::system::ParticleSystem;

/// A dense-output value handed to the frame callback of [`AdaptiveStepper::run_with_output`].
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a, const D: usize> {
    /// The requested time.
    pub t: f64,
    /// Positions of every particle at `t` (kinematic ones on their path, pinned ones fixed).
    pub positions: &'a [[f64; D]],
    /// Velocities of every particle at `t`.
    pub velocities: &'a [[f64; D]],
}

/// Error-controlled time stepping of a [`ParticleSystem`] with any [`Scheme`] (one without an
/// error estimate of its own is wrapped in [`StepDoubling`]).
///
/// Every attempt goes through [`ParticleSystem::step`], so a rejected or failed attempt leaves
/// the state, time and energy ledger exactly as they were, kinematic particles are snapped after
/// an accepted one, and a topology change resets the scheme. Decisions follow
/// [`AdaptiveOptions`] and [`PiController`]; each is counted in [`AdaptiveStats`]:
/// - error norm ≤ 1: accepted, next h from the PI controller;
/// - error norm > 1: rejected, retried with the smaller h of the controller;
/// - Newton failure (no convergence, failed linear solve) or a non-finite trial: retried with
///   h·`failure_shrink`;
/// - a failure at the minimum step: [`AdaptiveError::StepTooSmall`], naming h_min and t; a
///   rejection or failure while the tolerance is below round-off (the floor of
///   [`ErrorNorm::roundoff_floor`] exceeds 1) goes straight to the minimum step;
/// - a failure no smaller step can fix (e.g. an invalid system): [`AdaptiveError::Step`].
///
/// The last step of a run is stretched or shortened (by at most 1 %, or to what is left) to land
/// on the end time. Output at requested times comes from [`HermiteSegment`] interpolation and
/// never shortens a step.
///
/// ```
/// use stiff::integrator::adaptive::embedded_scheme;
/// use stiff::prelude::*;
///
/// // A damped chain stepped by TR-BDF2 to a relative tolerance of 1e-4 over 0.5 s.
/// let mut chain: ParticleSystem<3> = Chain::new(20).stiffness(1e4).damping(0.1).build()?;
/// let options = AdaptiveOptions::default().rtol(1e-4).atol(1e-6);
/// let scheme = embedded_scheme::<3>(IntegratorKind::TrBdf2, &options);
/// let mut stepper = AdaptiveStepper::new(scheme, options)?;
/// let stats = stepper.run_until(&mut chain, 0.5, |_, _h| {})?;
/// assert!((chain.time() - 0.5).abs() < 1e-12);
/// println!("{} steps accepted, {} rejected; {}", stats.accepted, stats.rejected, stats.work);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct AdaptiveStepper<const D: usize> {
    scheme: Box<dyn Scheme<D>>,
    options: AdaptiveOptions,
    controller: PiController,
    norm: ErrorNorm,
    y0: Vec<f64>,
    error: Vec<f64>,
    h_next: Option<f64>,
    stats: AdaptiveStats,
    segment: HermiteSegment,
    frame_y: Vec<f64>,
}

/// One attempt as an [`Integrator`], so that [`ParticleSystem::step`] guards it: a rejection
/// is returned as [`StepError::LocalErrorTooLarge`] and the state is restored.
struct Trial<'a, const D: usize> {
    scheme: &'a mut dyn Scheme<D>,
    options: &'a AdaptiveOptions,
    norm: &'a mut ErrorNorm,
    y0: &'a mut Vec<f64>,
    error: &'a mut Vec<f64>,
    work: &'a mut StepStats,
    error_norm: f64,
    /// The round-off floor alone exceeded 1: no step size can meet the tolerance.
    below_roundoff: bool,
}

impl<const D: usize> Integrator<D> for Trial<'_, D> {
    fn name(&self) -> &'static str {
        self.scheme.info().name
    }

    fn step(&mut self, model: &mut Model<D>, state: &mut State<D>, h: f64) -> Result<StepStats, StepError> {
        let o = self.options;
        self.norm.update_for_model(model, o.rtol, o.atol, o.velocity_atol());
        self.y0.clear();
        self.y0.extend_from_slice(state.y());
        self.error.clear();
        self.error.resize(self.y0.len(), 0.0);
        let t = state.t;
        self.error_norm = f64::NAN;
        // Known before the attempt: a failure (e.g. a Newton iteration that cannot reach a
        // tolerance below round-off) is then not helped by a smaller step either.
        self.below_roundoff = self.norm.roundoff_floor(self.y0, self.y0) > 1.0;
        self.scheme.attempt(model, state, h, Some(self.error), self.work)?;
        self.work.steps += 1;
        let y1 = state.y();
        let estimate = self.scheme.error_norm(self.norm, self.error, self.y0, y1);
        let floor = self.norm.roundoff_floor(self.y0, y1);
        // NaN must survive: f64::max would drop it.
        let err = if estimate.is_nan() { estimate } else { estimate.max(floor) };
        self.error_norm = err;
        self.below_roundoff |= floor > 1.0;
        if err <= 1.0 {
            Ok(StepStats::default())
        } else {
            Err(StepError::LocalErrorTooLarge { t, h, error_norm: err })
        }
    }

    fn first_evaluation_at_start(&self) -> bool {
        self.scheme.first_evaluation_at_start()
    }

    fn reset(&mut self) {
        Scheme::reset(&mut *self.scheme);
    }
}

impl<const D: usize> AdaptiveStepper<D> {
    /// A stepper for `scheme` with `options` (checked). A scheme without an error estimate of
    /// its own ([`crate::integrator::SchemeInfo::estimate_order`] `None`) gets one by
    /// [`StepDoubling`].
    pub fn new(scheme: Box<dyn Scheme<D>>, options: AdaptiveOptions) -> Result<Self, AdaptiveError> {
        options.validate()?;
        let mut scheme = scheme;
        if scheme.info().estimate_order.is_none() {
            scheme = Box::new(StepDoubling::new(scheme));
        }
        scheme.set_tolerances(&options);
        Ok(Self {
            scheme,
            controller: PiController::new(&options),
            options,
            norm: ErrorNorm::default(),
            y0: Vec::new(),
            error: Vec::new(),
            h_next: None,
            stats: AdaptiveStats::new(),
            segment: HermiteSegment::default(),
            frame_y: Vec::new(),
        })
    }

    /// The options.
    pub fn options(&self) -> &AdaptiveOptions {
        &self.options
    }

    /// The scheme.
    pub fn scheme(&self) -> &dyn Scheme<D> {
        self.scheme.as_ref()
    }

    /// Statistics since construction (or the last [`AdaptiveStepper::reset`]).
    pub fn stats(&self) -> &AdaptiveStats {
        &self.stats
    }

    /// The step size the next attempt will use (`None` before the first step).
    pub fn next_step_size(&self) -> Option<f64> {
        self.h_next
    }

    /// Forgets the step size, the controller's history, the scheme's history and the
    /// statistics (call it after editing the state from outside).
    pub fn reset(&mut self) {
        self.h_next = None;
        self.controller.reset();
        Scheme::reset(self.scheme.as_mut());
        self.stats = AdaptiveStats::new();
    }

    /// The order k of the scheme's estimate (the controller's exponent 1/k).
    fn estimate_order(&self) -> usize {
        let info = self.scheme.info();
        info.estimate_order.unwrap_or(info.order + 1)
    }

    /// Evaluates y' = F(t, y) at the system's current state into `out` (one force evaluation).
    fn derivative(sys: &mut ParticleSystem<D>, y: &mut Vec<f64>, out: &mut Vec<f64>) {
        y.clear();
        y.extend_from_slice(sys.state().y());
        out.resize(y.len(), 0.0);
        let t = sys.time();
        OdeSystem::rhs(sys.model_mut(), t, y, out);
    }

    fn first_step(&mut self, sys: &mut ParticleSystem<D>) -> f64 {
        if let Some(h) = self.options.initial_step {
            return h;
        }
        let o = self.options;
        let k = self.estimate_order();
        self.norm.update_for_model(sys.model(), o.rtol, o.atol, o.velocity_atol());
        let seg = &mut self.segment;
        Self::derivative(sys, &mut seg.y0, &mut seg.f0);
        seg.resize(seg.y0.len());
        let t = sys.time();
        let model = sys.model_mut();
        let h = starting_step(&self.norm, k, t, &seg.y0, &seg.f0, (&mut seg.y1, &mut seg.f1), |t, y, f| {
            OdeSystem::rhs(model, t, y, f)
        });
        self.stats.extra_force_evaluations += 2;
        h
    }

    /// Takes one accepted step towards `t_end` (never past it), retrying rejected and failed
    /// attempts with smaller steps. Returns the size of the accepted step.
    pub fn step(&mut self, sys: &mut ParticleSystem<D>, t_end: f64) -> Result<f64, AdaptiveError> {
        let t = sys.time();
        if t_end.is_nan() || t_end <= t {
            return Err(AdaptiveError::InvalidEndTime { t, t_end });
        }
        if self.stats.accepted >= self.options.max_steps {
            let h = self.h_next.unwrap_or(f64::NAN);
            return Err(AdaptiveError::TooManySteps { steps: self.stats.accepted, t, h });
        }
        let mut h = match self.h_next {
            Some(h) => h,
            None => {
                let h = self.first_step(sys);
                self.stats.initial_step = h;
                h
            }
        };
        let k = self.estimate_order();
        loop {
            let h_min = min_step_at(&self.options, t);
            h = clip_to_end(t, t_end, h.clamp(h_min, self.options.max_step));
            let mut trial = Trial {
                scheme: self.scheme.as_mut(),
                options: &self.options,
                norm: &mut self.norm,
                y0: &mut self.y0,
                error: &mut self.error,
                work: &mut self.stats.work,
                error_norm: f64::NAN,
                below_roundoff: false,
            };
            let result = sys.step(&mut trial, h);
            let (err, below_roundoff) = (trial.error_norm, trial.below_roundoff);
            match result {
                Ok(_) => {
                    self.scheme.accept(sys.state());
                    self.stats.record_accepted(h);
                    let ratio = self.scheme.max_step_ratio();
                    let proposal = self.controller.accept(h, err, k);
                    self.h_next = Some(self.scheme.propose_step(h, err, true, proposal).min(ratio * h));
                    return Ok(h);
                }
                Err(e) => {
                    self.scheme.reject();
                    let h_new = match classify(&e) {
                        Some(Failure::ErrorTest(err)) => {
                            self.stats.rejected += 1;
                            let proposal = self.controller.reject(h, err, k);
                            self.scheme.propose_step(h, err, false, proposal)
                        }
                        Some(Failure::Newton) => {
                            self.stats.newton_failures += 1;
                            self.controller.failure(h)
                        }
                        Some(Failure::NonFinite) => {
                            self.stats.non_finite_failures += 1;
                            self.controller.failure(h)
                        }
                        None => return Err(AdaptiveError::Step { t, source: e }),
                    };
                    // A tolerance below round-off cannot be met by shrinking: one last try at
                    // the minimum step, rather than dozens of futile reductions.
                    let proposal = if below_roundoff { h_min } else { h_new };
                    let next = clip_to_end(t, t_end, proposal.clamp(h_min, self.options.max_step));
                    // The retry must be smaller than the rejected step: at the minimum step, or
                    // when the rest of the interval (less than 1.01·h_min) is all that is left
                    // to try, the same attempt would be repeated forever.
                    if h <= h_min * (1.0 + 1e-9) || next >= h {
                        self.h_next = Some(h_min);
                        return Err(AdaptiveError::StepTooSmall { t, h_min, error_norm: err, last: Box::new(e) });
                    }
                    h = next;
                }
            }
        }
    }

    /// Steps until `t_end`, calling `observe` after every accepted step with the system and the
    /// step size. Returns the statistics so far.
    pub fn run_until(
        &mut self,
        sys: &mut ParticleSystem<D>,
        t_end: f64,
        mut observe: impl FnMut(&ParticleSystem<D>, f64),
    ) -> Result<AdaptiveStats, AdaptiveError> {
        if t_end.is_nan() || t_end < sys.time() {
            return Err(AdaptiveError::InvalidEndTime { t: sys.time(), t_end });
        }
        while !reached(sys.time(), t_end) {
            let h = self.step(sys, t_end)?;
            observe(sys, h);
        }
        Ok(self.stats)
    }

    /// Steps until the last of `times` (ascending, none before the current time), calling
    /// `frame` at each requested time with positions and velocities from Hermite interpolation
    /// of the step that contains it ([`HermiteSegment`]; the accepted state itself when a time
    /// coincides with a step end). Steps are not shortened for the frames. The end derivative of
    /// each step comes from the scheme when it has one, else costs one force evaluation.
    pub fn run_with_output(
        &mut self,
        sys: &mut ParticleSystem<D>,
        times: &[f64],
        mut frame: impl FnMut(&Frame<'_, D>),
    ) -> Result<AdaptiveStats, AdaptiveError> {
        let t_start = sys.time();
        let Some(&t_end) = times.last() else { return Ok(self.stats) };
        for (i, &t) in times.iter().enumerate() {
            let before = if i == 0 { t_start } else { times[i - 1] };
            if t.is_nan() || t < before {
                return Err(AdaptiveError::InvalidEndTime { t: before, t_end: t });
            }
        }
        let mut next = 0;
        let emit_current = |sys: &ParticleSystem<D>, frame: &mut dyn FnMut(&Frame<'_, D>), t: f64| {
            frame(&Frame { t, positions: sys.positions(), velocities: sys.velocities() });
        };
        while next < times.len() && close(times[next], sys.time()) {
            emit_current(sys, &mut frame, times[next]);
            self.stats.frames += 1;
            next += 1;
        }
        if next == times.len() {
            return Ok(self.stats);
        }
        // F at the start, kept in segment.f1 as "the derivative at the current state".
        {
            let seg = &mut self.segment;
            Self::derivative(sys, &mut seg.y1, &mut seg.f1);
            seg.resize(seg.y1.len());
            self.stats.extra_force_evaluations += 1;
        }
        while next < times.len() {
            let t0 = sys.time();
            let h = self.step(sys, t_end)?;
            let t1 = sys.time();
            let seg = &mut self.segment;
            std::mem::swap(&mut seg.y0, &mut seg.y1);
            std::mem::swap(&mut seg.f0, &mut seg.f1);
            seg.t0 = t0;
            seg.h = h;
            match self.scheme.end_derivative() {
                Some(f) => {
                    seg.y1.clear();
                    seg.y1.extend_from_slice(sys.state().y());
                    seg.f1.clear();
                    seg.f1.extend_from_slice(f);
                }
                None => {
                    Self::derivative(sys, &mut seg.y1, &mut seg.f1);
                    self.stats.extra_force_evaluations += 1;
                }
            }
            while next < times.len() && (times[next] <= t1 || close(times[next], t1)) {
                let t = times[next];
                if close(t, t1) {
                    emit_current(sys, &mut frame, t);
                } else {
                    self.frame_y.resize(seg.y0.len(), 0.0);
                    seg.eval(t, &mut self.frame_y);
                    let model = sys.model();
                    let half = self.frame_y.len() / 2;
                    let (x, v) = self.frame_y.split_at_mut(half);
                    for p in 0..model.n_particles() {
                        if let Some(path) = model.trajectory(p) {
                            x[D * p..D * p + D].copy_from_slice(&path.position(t));
                            v[D * p..D * p + D].copy_from_slice(&path.velocity(t));
                        }
                    }
                    frame(&Frame { t, positions: as_points(x), velocities: as_points(v) });
                }
                self.stats.frames += 1;
                next += 1;
            }
        }
        Ok(self.stats)
    }
}
