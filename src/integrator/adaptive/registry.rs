use super::{AdaptiveOptions, StepDoubling};
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{IntegratorKind, Scheme};

/// The error-controlled form of a registry scheme: the scheme itself where it has its own
/// estimate ([`crate::integrator::SchemeInfo::estimate_order`]: the Dormand–Prince pairs,
/// backward Euler, BDF2, TR-BDF2, ESDIRK3), otherwise wrapped in [`StepDoubling`]. Implicit
/// schemes get the Newton options of [`crate::integrator::implicit::adaptive_newton_options`]
/// for `options` (also set again by [`crate::driver::AdaptiveStepper::new`]).
pub fn embedded_scheme<const D: usize>(kind: IntegratorKind, options: &AdaptiveOptions) -> Box<dyn Scheme<D>> {
    let mut scheme = kind.build_scheme::<D>(NewtonOptions::default());
    if kind.info().estimate_order.is_none() {
        scheme = Box::new(StepDoubling::new(scheme));
    }
    scheme.set_tolerances(options);
    scheme
}
