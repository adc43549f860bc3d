//! Tolerance sweeps: the error-controlled schemes at rtol = 1e-2 … 1e-8 (atol = rtol, in m for
//! positions and m/s for velocities), measured like the fixed-step sweeps so that their points
//! sit on the same work-precision diagrams.

use std::time::Instant;

use super::case::{BenchCase, Suite};
use super::error::BenchError;
use super::error_metric::{position_error, PositionError};
use super::reference::ReferenceSolution;
use super::work_precision::{median, TimingOptions, WorkPoint};
use crate::driver::AdaptiveStepper;
use crate::integrator::adaptive::{embedded_scheme, reached, AdaptiveOptions, AdaptiveStats};
use crate::integrator::IntegratorKind;

/// Tolerances of the full suite.
pub const FULL_TOLERANCES: [f64; 7] = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];

/// Tolerances of the quick suite.
pub const QUICK_TOLERANCES: [f64; 3] = [1e-2, 1e-4, 1e-6];

/// The integrators of the fixed-step phases of `suite`: every scheme in the full suite; the
/// quick suite leaves out the ones made for error control
/// ([`crate::integrator::SchemeInfo::made_for_error_control`]).
pub fn fixed_step_kinds(suite: Suite) -> Vec<IntegratorKind> {
    IntegratorKind::ALL.iter().copied().filter(|k| suite == Suite::Full || !k.info().made_for_error_control).collect()
}

/// The schemes whose tolerance `suite` sweeps, each in its error-controlled form
/// ([`crate::integrator::adaptive::embedded_scheme`]): those with their own error estimate, and
/// in the full suite also implicit midpoint (step doubling: three solves per step).
pub fn swept_kinds(suite: Suite) -> Vec<IntegratorKind> {
    IntegratorKind::ALL
        .iter()
        .copied()
        .filter(|&k| k.has_embedded_estimate() || (suite == Suite::Full && k == IntegratorKind::ImplicitMidpoint))
        .collect()
}

/// Limits of one error-controlled run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveLimits {
    /// Most accepted steps.
    pub max_steps: usize,
    /// Most wall time in s (beyond it the run is stopped and its point marked
    /// [`WorkPoint::capped`], not failed).
    pub max_time: f64,
}

/// The adaptive options of a sweep point: rtol = atol = `rtol`, at most `max_steps` steps.
pub fn sweep_options(rtol: f64, max_steps: usize) -> AdaptiveOptions {
    AdaptiveOptions { max_steps, ..AdaptiveOptions::with_tolerances(rtol, rtol) }
}

/// Runs `case` to T with `kind` under error control at `rtol` (energy tracking off), timing up
/// to `opts.repeats` runs. `h` of the point is the mean accepted step T/steps.
pub fn measure_adaptive(
    case: &BenchCase,
    kind: IntegratorKind,
    rtol: f64,
    limits: &AdaptiveLimits,
    reference: &ReferenceSolution,
    opts: &TimingOptions,
) -> Result<WorkPoint, BenchError> {
    let mut times = Vec::new();
    let mut last: Option<(AdaptiveStats, Result<PositionError, String>)> = None;
    let mut spent = 0.0;
    let mut capped = false;
    while times.len() < opts.repeats.max(1) && (times.is_empty() || spent < opts.time_budget) {
        let mut sys = case.scene.build().map_err(|source| BenchError::Scene { case: case.name.clone(), source })?;
        sys.set_energy_tracking(false);
        let options = sweep_options(rtol, limits.max_steps);
        let mut stepper = AdaptiveStepper::new(embedded_scheme::<3>(kind, &options), options)
            .map_err(|source| BenchError::Adaptive { case: case.name.clone(), source })?;
        let start = Instant::now();
        let mut run = Ok(());
        while run.is_ok() && !reached(sys.time(), case.horizon) {
            run = stepper.step(&mut sys, case.horizon).map(|_| ()).map_err(|e| e.to_string());
            if run.is_ok() && start.elapsed().as_secs_f64() > limits.max_time && !reached(sys.time(), case.horizon) {
                run = Err(format!("stopped at t = {} s by the {} s cap", sys.time(), limits.max_time));
                capped = true;
            }
        }
        let elapsed = start.elapsed().as_secs_f64();
        spent += elapsed;
        times.push(elapsed);
        match run {
            Ok(()) => {
                let free: Vec<bool> = sys.model().kinds().iter().map(|k| k.is_free()).collect();
                last = Some((*stepper.stats(), Ok(position_error(sys.positions(), &reference.positions, &free))));
            }
            Err(e) => {
                // Deterministic (or too slow): no point in repeating it.
                last = Some((*stepper.stats(), Err(e)));
                break;
            }
        }
    }
    let (stats, outcome) = last.expect("at least one run");
    Ok(WorkPoint {
        integrator: kind.name().into(),
        h: if stats.accepted > 0 { case.horizon / stats.accepted as f64 } else { f64::NAN },
        steps: stats.accepted,
        force_evaluations: stats.force_evaluations(),
        newton_iterations: stats.work.newton_iterations,
        factorizations: stats.factorizations(),
        time: median(times.clone()),
        repeats: times.len(),
        error: outcome.as_ref().ok().copied(),
        failure: outcome.err().filter(|_| !capped),
        pareto: false,
        rtol: Some(rtol),
        rejected: Some(stats.attempts() - stats.accepted),
        capped,
    })
}
