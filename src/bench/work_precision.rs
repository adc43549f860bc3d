//! Work-precision: error at T against wall time over a sweep of step sizes, with the Pareto
//! front (the points no other point beats in both time and error).

use crate::setters::chainable_setters;
use std::time::Instant;

use super::case::BenchCase;
use super::error::BenchError;
use super::error_metric::{position_error, PositionError};
use super::reference::ReferenceSolution;
use crate::integrator::{IntegratorKind, StepStats};

/// Options of one work-precision measurement.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct TimingOptions {
    /// Most timed repeats per point (the median is reported).
    pub repeats: usize,
    /// Stop repeating a point once its runs took this long in total (s); at least one run.
    pub time_budget: f64,
}

chainable_setters!(TimingOptions { repeats: usize, time_budget: f64 });

/// One run of a case with one integrator at one step size.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorkPoint {
    /// The integrator's name.
    pub integrator: String,
    /// Step size (s).
    pub h: f64,
    /// Steps taken.
    pub steps: usize,
    /// Force evaluations.
    pub force_evaluations: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Numeric factorizations.
    pub factorizations: usize,
    /// Median wall time of the run over the repeats (s), scene construction excluded.
    pub time: f64,
    /// Timed repeats.
    pub repeats: usize,
    /// Position error at T (None when the run failed).
    pub error: Option<PositionError>,
    /// Why the run failed.
    pub failure: Option<String>,
    /// On the case's Pareto front (set by [`mark_pareto`]).
    pub pareto: bool,
    /// The relative tolerance of an error-controlled run (then `h` is the mean step T/steps).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Rejected and failed attempts of an error-controlled run.
    #[serde(default)]
    pub rejected: Option<usize>,
    /// Stopped by a wall-time cap (its run or its case's) before T: not a failure, the point
    /// was not measured. `steps` and `time` are what was done by then.
    #[serde(default)]
    pub capped: bool,
}

impl WorkPoint {
    /// A point that was not run because its case's time cap was spent.
    pub fn skipped(integrator: &str, h: f64, rtol: Option<f64>) -> Self {
        Self {
            integrator: integrator.into(),
            h,
            steps: 0,
            force_evaluations: 0,
            newton_iterations: 0,
            factorizations: 0,
            time: 0.0,
            repeats: 0,
            error: None,
            failure: None,
            pareto: false,
            rtol,
            rejected: None,
            capped: true,
        }
    }
}

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// How a timed run ended.
enum RunEnd {
    Done(StepStats),
    Failed(String),
    Capped(StepStats),
}

/// Steps `sys` to `horizon` with `h` exactly as [`crate::system::ParticleSystem::run_until`]
/// does, stopping once `limit` seconds of wall time have passed.
fn run_capped(
    sys: &mut crate::system::ParticleSystem<3>,
    integrator: &mut dyn crate::integrator::Integrator<3>,
    h: f64,
    horizon: f64,
    limit: f64,
    start: Instant,
) -> RunEnd {
    let mut total = StepStats::default();
    let slack = 1e-6 * h;
    while sys.time() < horizon - slack {
        let left = horizon - sys.time();
        let step = if left > h + slack || (left - h).abs() <= slack { h } else { left };
        match sys.step(integrator, step) {
            Ok(stats) => total.accumulate(&stats),
            Err(e) => return RunEnd::Failed(e.to_string()),
        }
        if start.elapsed().as_secs_f64() > limit && sys.time() < horizon - slack {
            return RunEnd::Capped(total);
        }
    }
    RunEnd::Done(total)
}

/// Runs `case` with `kind` at step `h` (energy tracking off), timing up to `opts.repeats` runs.
/// A run still short of T after `limit` s of wall time is stopped and the point is marked
/// [`WorkPoint::capped`].
pub fn measure(
    case: &BenchCase,
    kind: IntegratorKind,
    h: f64,
    reference: &ReferenceSolution,
    opts: &TimingOptions,
    limit: f64,
) -> Result<WorkPoint, BenchError> {
    let mut times = Vec::new();
    let mut last: Option<(StepStats, Result<PositionError, String>)> = None;
    let mut spent = 0.0;
    let mut capped = false;
    while times.len() < opts.repeats.max(1) && (times.is_empty() || spent < opts.time_budget) {
        let mut sys = case.scene.build().map_err(|source| BenchError::Scene { case: case.name.clone(), source })?;
        sys.set_energy_tracking(false);
        let mut integrator = kind.build::<3>();
        let start = Instant::now();
        let run = run_capped(&mut sys, integrator.as_mut(), h, case.horizon, limit, start);
        let elapsed = start.elapsed().as_secs_f64();
        spent += elapsed;
        let run = match run {
            RunEnd::Done(stats) => Ok(stats),
            RunEnd::Failed(e) => Err(e),
            RunEnd::Capped(stats) => {
                times.push(elapsed);
                last = Some((stats, Err(format!("stopped at t = {} s by the {limit} s cap", sys.time()))));
                capped = true;
                break;
            }
        };
        match run {
            Ok(stats) => {
                let free: Vec<bool> = sys.model().kinds().iter().map(|k| k.is_free()).collect();
                let err = position_error(sys.positions(), &reference.positions, &free);
                times.push(elapsed);
                last = Some((stats, Ok(err)));
            }
            Err(e) => {
                // A failure is deterministic: no point in repeating it.
                times.push(elapsed);
                last = Some((StepStats::default(), Err(e)));
                break;
            }
        }
    }
    let (stats, outcome) = last.expect("at least one run");
    let (error, failure) = match outcome {
        Ok(e) => (Some(e), None),
        Err(_) if capped => (None, None),
        Err(e) => (None, Some(e)),
    };
    Ok(WorkPoint {
        integrator: kind.name().into(),
        h,
        steps: stats.steps,
        force_evaluations: stats.force_evaluations,
        newton_iterations: stats.newton_iterations,
        factorizations: stats.factorizations,
        time: median(times.clone()),
        repeats: times.len(),
        error,
        failure,
        pareto: false,
        rtol: None,
        rejected: None,
        capped,
    })
}

/// The sweep's step sizes: h_top·2⁻ʲ for j = 0 … points − 1, with h_top = min(4·default h,
/// 0.95·largest stable h), dropping steps that would need more than `max_steps` steps.
pub fn sweep_steps(case: &BenchCase, stable: Option<f64>, points: usize, max_steps: usize) -> Vec<f64> {
    let top = stable.map_or(4.0 * case.default_h, |s| (0.95 * s).min(4.0 * case.default_h));
    (0..points).map(|j| top / 2f64.powi(j as i32)).filter(|h| case.horizon / h <= max_steps as f64).collect()
}

/// Marks the points on the Pareto front of (time, max error): a successful point is on it when
/// no other successful point has both smaller-or-equal time and error, one of them strictly.
pub fn mark_pareto(points: &mut [WorkPoint]) {
    let coords: Vec<Option<(f64, f64)>> =
        points.iter().map(|p| p.error.filter(|e| e.max.is_finite()).map(|e| (p.time, e.max))).collect();
    for (i, p) in points.iter_mut().enumerate() {
        p.pareto = coords[i].is_some_and(|(t, e)| {
            !coords
                .iter()
                .enumerate()
                .any(|(j, c)| j != i && c.is_some_and(|(tj, ej)| tj <= t && ej <= e && (tj < t || ej < e)))
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(time: f64, err: Option<f64>) -> WorkPoint {
        WorkPoint {
            integrator: "x".into(),
            h: 0.1,
            steps: 1,
            force_evaluations: 1,
            newton_iterations: 0,
            factorizations: 0,
            time,
            repeats: 1,
            error: err.map(|e| PositionError { max: e, rms: e }),
            failure: None,
            pareto: false,
            rtol: None,
            rejected: None,
            capped: false,
        }
    }

    #[test]
    fn pareto_front() {
        let mut pts = vec![point(1.0, Some(1.0)), point(2.0, Some(0.5)), point(3.0, Some(0.7)), point(0.5, None)];
        mark_pareto(&mut pts);
        let front: Vec<bool> = pts.iter().map(|p| p.pareto).collect();
        assert_eq!(front, [true, true, false, false]);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
    }
}
