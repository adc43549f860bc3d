//! Running a scene's `run` section to its end time with limits and checks — what `stiff run`
//! does, for programs that want the same guarantees.
//!
//! [`run_scene`] steps a [`ParticleSystem`] to `t_end` with a fixed step or with error control,
//! records energy at every output interval, and stops with a [`RunError`] instead of returning
//! a wrong answer:
//! - **before it starts** when the run would exceed [`RunLimits::max_steps`] (a fixed-step run
//!   needs ⌈t_end/dt⌉ steps) or [`RunLimits::max_samples`] (⌈t_end/interval⌉ + 1 samples), or
//!   when the initial state has a non-finite force or energy;
//! - **while it runs** when a step fails, an adaptive run reaches the step limit, an energy
//!   term turns non-finite, or the energy balance rises (see [`energy_check`]).
//!
//! Steps are never lengthened: the last step before each output time and before `t_end` is
//! shortened to land on it (which is why `dt > t_end` is refused by
//! [`super::RunSpec::settings`]). The energy is checked every [`RunLimits::check_interval`]
//! steps, at every sample and at the end; a failed run hands back the last state that passed
//! ([`RunFailure::last_good`]) and the samples recorded so far.

use crate::setters::chainable_setters;
use std::fmt;

use super::build::RunSettings;
use super::echo::Num;
use crate::driver::AdaptiveStepper;
use crate::integrator::adaptive::AdaptiveError;
use crate::integrator::{Integrator, StepError, StepStats};
use crate::state::State;
use crate::system::{EnergyReport, ParticleSystem};

/// Bounds on one run. Plain data; every field's default is in its doc.
/// `#[non_exhaustive]`: build it with `RunLimits::default()` and the chainable setters of the
/// same name (`RunLimits::default().max_steps(1000)`), or assign the fields.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct RunLimits {
    /// Most steps per run (default 10 000 000). A fixed-step run that needs more is refused
    /// before it starts; an adaptive run stops when it gets there.
    pub max_steps: u64,
    /// Most energy samples per run, start and end included (default 100 000).
    pub max_samples: usize,
    /// Largest allowed rise of the energy balance, relative to the energy scale (default 0.25;
    /// see [`energy_check`]).
    pub energy_tolerance: f64,
    /// Steps between energy checks, besides those at samples and at the end (default 100:
    /// one potential-energy evaluation per 100 steps).
    pub check_interval: usize,
}

chainable_setters!(RunLimits { max_steps: u64, max_samples: usize, energy_tolerance: f64, check_interval: usize });

impl Default for RunLimits {
    fn default() -> Self {
        Self { max_steps: 10_000_000, max_samples: 100_000, energy_tolerance: 0.25, check_interval: 100 }
    }
}

/// How a run steps: a fixed step (the scene's `dt`) or error control.
pub enum Stepping<const D: usize> {
    /// Steps of `dt` with this integrator.
    Fixed(Box<dyn Integrator<D>>),
    /// Error-controlled steps (the scene's `dt` is not used).
    Adaptive(Box<AdaptiveStepper<D>>),
}

/// Energy and extent at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time in s.
    pub t: f64,
    /// Energy terms.
    pub energy: EnergyReport,
    /// max over particles of |x_i| in m.
    pub max_abs_x: f64,
}

impl Sample {
    /// The sample of `sys` now (one potential-energy evaluation).
    pub fn of<const D: usize>(sys: &mut ParticleSystem<D>) -> Self {
        let max_abs_x = sys.positions().iter().map(|p| p.iter().map(|c| c * c).sum::<f64>().sqrt()).fold(0.0, f64::max);
        Self { t: sys.time(), energy: sys.energy(), max_abs_x }
    }
}

/// What a run recorded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunRecord {
    /// At t = start.
    pub start: Option<Sample>,
    /// At the end of the run (of a failed run: the last state that passed the checks).
    pub end: Option<Sample>,
    /// At every output interval, start and end included (empty without an interval).
    pub history: Vec<Sample>,
    /// Work of the fixed-step integrator, accumulated (adaptive runs: see the stepper's stats).
    pub stats: StepStats,
    /// Steps taken.
    pub steps: u64,
    /// Largest energy scale seen by the checks (see [`energy_check`]).
    pub energy_scale: f64,
}

/// Why a run stopped before `t_end`, or was not started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The run needs more steps than allowed.
    #[error(
        "the run needs {} steps (t_end / dt = {} / {}), above the limit of {limit} steps per run (raise it with --max-steps)",
        Num(*needed), Num(*t_end), Num(*dt)
    )]
    TooManySteps {
        /// Steps needed (a float: it can exceed any integer).
        needed: f64,
        /// The limit.
        limit: u64,
        /// The end time.
        t_end: f64,
        /// The step size.
        dt: f64,
    },
    /// An adaptive run reached the step limit before t_end.
    #[error("the run reached the limit of {limit} steps at t = {} s before t_end = {} s (raise it with --max-steps)", Num(*t), Num(*t_end))]
    StepLimitReached {
        /// The limit.
        limit: u64,
        /// Time reached.
        t: f64,
        /// The end time.
        t_end: f64,
    },
    /// The output interval asks for more samples than allowed.
    #[error(
        "an output interval of {} s up to t_end = {} s needs {} samples, above the limit of {limit} (raise it with --max-samples)",
        Num(*interval), Num(*t_end), Num(*needed)
    )]
    TooManySamples {
        /// Samples needed.
        needed: f64,
        /// The limit.
        limit: usize,
        /// The output interval.
        interval: f64,
        /// The end time.
        t_end: f64,
    },
    /// The force on a particle is not finite in the initial state: a value of the scene (a
    /// mass, a position, a stiffness) overflows, whatever the step size.
    #[error(
        "the force on particle {particle} is not finite at t = {} s ({value}; its mass is {} kg): a value of the scene overflows, whatever the step size",
        Num(*t), Num(*mass)
    )]
    InitialForce {
        /// The particle.
        particle: usize,
        /// A non-finite component of the force.
        value: f64,
        /// Its mass.
        mass: f64,
        /// The start time.
        t: f64,
    },
    /// An energy term or the extent is not finite.
    #[error("at t = {} s the {quantity} is not finite ({value})", Num(*t))]
    NonFiniteEnergy {
        /// When.
        t: f64,
        /// "kinetic energy", "potential energy", "dissipated energy", "external work" or "extent max |x|".
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// The energy balance rose beyond the tolerance: the integration is unstable or too
    /// inaccurate (a step above the stability limit, a tolerance too loose).
    #[error(
        "at t = {} s the energy balance (kinetic + potential + dissipated − external work) rose by {rise:.3e} J since t = {} s, more than the tolerance {tolerance} × the energy scale {scale:.3e} J (a step above the stability limit, or a tolerance too loose; --energy-tolerance sets the tolerance)",
        Num(*t), Num(*t0)
    )]
    EnergyRose {
        /// When.
        t: f64,
        /// Start time.
        t0: f64,
        /// The rise in J.
        rise: f64,
        /// The relative tolerance.
        tolerance: f64,
        /// The energy scale in J.
        scale: f64,
    },
    /// A fixed step failed; the state is the last good one.
    #[error("the run stopped at t = {} s after {steps} steps: {source}{}", Num(*t), step_hint(*t, source))]
    Step {
        /// Time of the last good state.
        t: f64,
        /// Steps completed.
        steps: u64,
        /// Why the step failed.
        source: StepError,
    },
    /// An error-controlled run stopped; the state is the last accepted one.
    #[error("the adaptive run stopped after {steps} accepted steps: {source}")]
    Adaptive {
        /// Accepted steps.
        steps: u64,
        /// Why (names the time and, for a too small step, the minimum step).
        source: AdaptiveError,
    },
}

/// What a step failure most likely means, for the message.
fn step_hint(t: f64, e: &StepError) -> &'static str {
    match e {
        // A force that is not finite where the step started: no step size fixes that.
        StepError::NonFinite { t: at, .. } if *at == t => " (at the start of the step: a value of the scene overflows)",
        StepError::NonFinite { .. } => " (the step size is probably above the stability limit: try a smaller --dt)",
        _ => "",
    }
}

/// A run that stopped early: why, what it recorded, and the last state that passed the checks.
#[derive(Debug)]
pub struct RunFailure<const D: usize> {
    /// Why it stopped.
    pub error: RunError,
    /// Samples and work so far; `end` is the sample of [`RunFailure::last_good`].
    pub record: RunRecord,
    /// The last state that passed the checks (the state the system is in after a failed step).
    pub last_good: State<D>,
    /// False when the run was refused before its first step (a limit, or an initial state
    /// with a non-finite force or energy): nothing was run.
    pub started: bool,
}

impl<const D: usize> fmt::Display for RunFailure<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.error.fmt(f)
    }
}

/// Called as a run goes (both methods default to doing nothing).
pub trait RunObserver<const D: usize> {
    /// After every accepted step.
    fn on_step(&mut self, _sys: &ParticleSystem<D>) {}
    /// At every sample (output interval, start and end).
    fn on_sample(&mut self, _sys: &ParticleSystem<D>, _sample: &Sample) {}
    /// At every energy check (every [`RunLimits::check_interval`] steps, at samples, at the
    /// end, and at the start), with the sample the check used.
    fn on_check(&mut self, _sys: &ParticleSystem<D>, _sample: &Sample) {}
}

impl<const D: usize> RunObserver<D> for () {}

/// The energy scale of a sample: max(|kinetic| + |potential|, |external work|) in J.
pub fn energy_scale(s: &Sample) -> f64 {
    (s.energy.kinetic.abs() + s.energy.potential.abs()).max(s.energy.external_work.abs())
}

/// Checks one sample against the start of the run.
///
/// Fails when an energy term or the extent is not finite, or when the balance
/// B = kinetic + potential + dissipated − external work rose since `start` by more than
/// `tolerance · scale`, with `scale` the largest [`energy_scale`] seen so far. The exact flow
/// keeps B constant; numerical damping lowers it (never flagged); instability raises it
/// until it dominates the scale, so a blow-up gives a rise of about 1 × scale. The default
/// tolerance 0.25 sits between the two: on the standard scenes (`stiff scene cloth|chain|jelly|bank`)
/// at their default steps over 1 s, sampled every 0.01 s, the largest rise of any stable
/// scheme in the registry is 0.08 (symplectic Euler on the oscillator bank, whose fastest
/// oscillators run at hω ≈ 1, where its modified energy differs most), while explicit midpoint
/// — unstable on undamped springs, |R(iθ)|² = 1 + θ⁴/4 — reaches 1.0 on the cloth, the chain
/// and the bank.
pub fn energy_check(start: &Sample, now: &Sample, scale: f64, tolerance: f64) -> Result<(), RunError> {
    let e = &now.energy;
    for (quantity, value) in [
        ("kinetic energy", e.kinetic),
        ("potential energy", e.potential),
        ("dissipated energy", e.dissipated),
        ("external work", e.external_work),
        ("extent max |x|", now.max_abs_x),
    ] {
        if !value.is_finite() {
            return Err(RunError::NonFiniteEnergy { t: now.t, quantity, value });
        }
    }
    let rise = e.balance() - start.energy.balance();
    if rise > 0.0 && rise > tolerance * scale {
        return Err(RunError::EnergyRose { t: now.t, t0: start.t, rise, tolerance, scale });
    }
    Ok(())
}

/// Checks the limits of a run before it starts: steps (fixed step only) and samples.
pub fn check_limits(run: &RunSettings, fixed_step: bool, limits: &RunLimits) -> Result<(), RunError> {
    if fixed_step {
        let needed = (run.t_end / run.dt).ceil();
        // dt and t_end are positive and finite (checked by the scene), so `needed` is not NaN.
        if needed > limits.max_steps as f64 {
            return Err(RunError::TooManySteps { needed, limit: limits.max_steps, t_end: run.t_end, dt: run.dt });
        }
    }
    if let Some(interval) = run.output_interval {
        let needed = (run.t_end / interval).ceil() + 1.0;
        if needed > limits.max_samples as f64 {
            return Err(RunError::TooManySamples { needed, limit: limits.max_samples, interval, t_end: run.t_end });
        }
    }
    Ok(())
}

/// The first particle whose force is not finite at the current state, with the value.
fn first_non_finite_force<const D: usize>(sys: &mut ParticleSystem<D>) -> Option<(usize, f64)> {
    let mut f = vec![0.0; D * sys.len()];
    let t = sys.time();
    let (model, state) = sys.parts_mut();
    model.eval_forces(t, state.positions_flat(), state.velocities_flat(), &mut f);
    let k = f.iter().position(|c| !c.is_finite())?;
    Some((k / D, f[k]))
}

/// The next fixed step from `t` towards `target` with nominal size `dt`: `dt`, or the shorter
/// step that lands on `target`, or `None` once `t` is there. Times within 10⁻⁶·dt of the
/// target count as there, so that rounding in t = Σh never adds a sliver of a step.
fn next_step(t: f64, dt: f64, target: f64) -> Option<f64> {
    let left = target - t;
    if left <= 1e-6 * dt {
        None
    } else if left <= dt * (1.0 + 1e-6) {
        Some(left)
    } else {
        Some(dt)
    }
}

/// State of one run between the steps.
struct Runner<'a, const D: usize, O> {
    sys: &'a mut ParticleSystem<D>,
    limits: RunLimits,
    observer: &'a mut O,
    record: RunRecord,
    start: Sample,
    last_good: State<D>,
    since_check: usize,
}

impl<const D: usize, O: RunObserver<D>> Runner<'_, D, O> {
    fn fail(self, error: RunError) -> Box<RunFailure<D>> {
        Box::new(RunFailure { error, record: self.record, last_good: self.last_good, started: true })
    }

    fn refuse(self, error: RunError) -> Box<RunFailure<D>> {
        Box::new(RunFailure { started: false, ..*self.fail(error) })
    }

    /// Samples the system, checks the energy, and on success makes the state the last good one.
    fn check(&mut self) -> Result<Sample, RunError> {
        let sample = Sample::of(self.sys);
        self.observer.on_check(self.sys, &sample);
        self.record.energy_scale = self.record.energy_scale.max(energy_scale(&sample));
        energy_check(&self.start, &sample, self.record.energy_scale, self.limits.energy_tolerance)?;
        self.last_good.clone_from(self.sys.state());
        self.record.end = Some(sample);
        self.since_check = 0;
        Ok(sample)
    }

    /// After an accepted step: the observer, and an energy check every `check_interval` steps.
    fn stepped(&mut self) -> Result<(), RunError> {
        self.record.steps += 1;
        self.observer.on_step(self.sys);
        self.since_check += 1;
        if self.since_check >= self.limits.check_interval.max(1) {
            self.check()?;
        }
        Ok(())
    }

    fn sample(&mut self) -> Result<(), RunError> {
        let sample = self.check()?;
        self.record.history.push(sample);
        self.observer.on_sample(self.sys, &sample);
        Ok(())
    }
}

/// Runs `sys` from its current time to `run.t_end` (see the module docs): fixed steps of
/// `run.dt` or error control, by `stepping`; energy samples every `run.output_interval`.
///
/// On failure the system is left in the state where the run stopped (after a failed step: the
/// last good step; after a failed energy check: the state that failed it), and
/// [`RunFailure::last_good`] holds the last state that passed the checks.
pub fn run_scene<const D: usize, O: RunObserver<D>>(
    sys: &mut ParticleSystem<D>,
    run: &RunSettings,
    stepping: &mut Stepping<D>,
    limits: &RunLimits,
    observer: &mut O,
) -> Result<RunRecord, Box<RunFailure<D>>> {
    let start = Sample::of(sys);
    let mut runner = Runner {
        last_good: sys.state().clone(),
        sys,
        limits: *limits,
        observer,
        record: RunRecord { start: Some(start), end: Some(start), ..RunRecord::default() },
        start,
        since_check: 0,
    };
    if let Err(e) = check_limits(run, matches!(stepping, Stepping::Fixed(_)), limits) {
        return Err(runner.refuse(e));
    }
    if let Some((particle, value)) = first_non_finite_force(runner.sys) {
        let (t, mass) = (runner.sys.time(), runner.sys.model().masses()[particle]);
        return Err(runner.refuse(RunError::InitialForce { particle, value, mass, t }));
    }
    runner.record.energy_scale = energy_scale(&start);
    runner.observer.on_check(runner.sys, &start);
    if let Err(e) = energy_check(&start, &start, runner.record.energy_scale, limits.energy_tolerance) {
        return Err(runner.refuse(e));
    }
    if run.output_interval.is_some() {
        runner.record.history.push(start);
        runner.observer.on_sample(runner.sys, &start);
    }
    let t0 = runner.sys.time();
    let interval = run.output_interval.unwrap_or(run.t_end - t0);
    for k in 1.. {
        let target = (t0 + k as f64 * interval).min(run.t_end);
        let result = match stepping {
            Stepping::Fixed(integrator) => fixed_to(&mut runner, integrator.as_mut(), run.dt, target),
            Stepping::Adaptive(stepper) => adaptive_to(&mut runner, stepper, target, run.t_end),
        };
        if let Err(e) = result {
            return Err(runner.fail(e));
        }
        let at_end = target >= run.t_end;
        let checked = if run.output_interval.is_some() || at_end {
            if run.output_interval.is_some() {
                runner.sample()
            } else {
                runner.check().map(|_| ())
            }
        } else {
            Ok(())
        };
        if let Err(e) = checked {
            return Err(runner.fail(e));
        }
        if at_end {
            break;
        }
    }
    Ok(runner.record)
}

fn fixed_to<const D: usize, O: RunObserver<D>>(
    runner: &mut Runner<'_, D, O>,
    integrator: &mut dyn Integrator<D>,
    dt: f64,
    target: f64,
) -> Result<(), RunError> {
    while let Some(h) = next_step(runner.sys.time(), dt, target) {
        match runner.sys.step(integrator, h) {
            Ok(step) => runner.record.stats.accumulate(&step),
            Err(source) => {
                runner.last_good.clone_from(runner.sys.state());
                runner.record.end = Some(Sample::of(runner.sys));
                return Err(RunError::Step { t: runner.sys.time(), steps: runner.record.steps, source });
            }
        }
        runner.stepped()?;
    }
    Ok(())
}

fn adaptive_to<const D: usize, O: RunObserver<D>>(
    runner: &mut Runner<'_, D, O>,
    stepper: &mut AdaptiveStepper<D>,
    target: f64,
    t_end: f64,
) -> Result<(), RunError> {
    use crate::integrator::adaptive::reached;
    while !reached(runner.sys.time(), target) {
        if runner.record.steps >= runner.limits.max_steps {
            return Err(RunError::StepLimitReached { limit: runner.limits.max_steps, t: runner.sys.time(), t_end });
        }
        if let Err(source) = stepper.step(runner.sys, target) {
            runner.last_good.clone_from(runner.sys.state());
            runner.record.end = Some(Sample::of(runner.sys));
            return Err(RunError::Adaptive { steps: runner.record.steps, source });
        }
        runner.stepped()?;
    }
    Ok(())
}
