//! Decisions shared by the error-controlled drivers ([`crate::driver::AdaptiveStepper`] and
//! [`super::AdaptiveOde`]): where a run stops, how the last step lands on the end time, the
//! minimum step, and what a failed attempt means.

use super::AdaptiveOptions;
use crate::integrator::StepError;

/// True once `t` is within rounding of `t_end` (4ε relative): where the stepper stops.
pub fn reached(t: f64, t_end: f64) -> bool {
    t_end - t <= 4.0 * f64::EPSILON * t_end.abs().max(t.abs())
}

/// True when `a` and `b` agree to rounding.
pub(crate) fn close(a: f64, b: f64) -> bool {
    reached(a, b) && reached(b, a)
}

/// The step to try from `t` towards `t_end`: `h`, or what is left when `h` would come within
/// 1 % of it or pass it.
pub(crate) fn clip_to_end(t: f64, t_end: f64, h: f64) -> f64 {
    let left = t_end - t;
    if 1.01 * h >= left {
        left
    } else {
        h
    }
}

/// The smallest step allowed at time t.
pub(crate) fn min_step_at(options: &AdaptiveOptions, t: f64) -> f64 {
    options.min_step.max(16.0 * f64::EPSILON * t.abs())
}

/// How an attempt's failure is handled: the counter it bumps, or `None` when retrying cannot
/// help.
pub(crate) enum Failure {
    ErrorTest(f64),
    Newton,
    NonFinite,
}

pub(crate) fn classify(e: &StepError) -> Option<Failure> {
    match e {
        StepError::LocalErrorTooLarge { error_norm, .. } if error_norm.is_finite() => {
            Some(Failure::ErrorTest(*error_norm))
        }
        StepError::LocalErrorTooLarge { .. } | StepError::NonFinite { .. } => Some(Failure::NonFinite),
        StepError::NewtonNotConverged { .. }
        | StepError::NewtonUpdateNotConverged { .. }
        | StepError::HalvingLimit { .. }
        | StepError::StepCheckFailed { .. }
        | StepError::EnergyRise { .. }
        | StepError::LinearSolve(_) => Some(Failure::Newton),
        StepError::InvalidStepSize { .. } | StepError::System(_) => None,
    }
}
