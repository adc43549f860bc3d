use super::explicit::{Dop853, Dopri5};
use super::implicit::{
    adaptive_newton_options, AdaptiveBackwardEuler, AdaptiveBdf2, BdfFamily, Esdirk, Rosenbrock, VariableBdf,
};
use super::{AdaptiveOptions, Auto, EmbeddedScheme, StepDoubling};
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::IntegratorKind;

/// The error-controlled form of a registry scheme: its own estimate where it has one
/// ([`IntegratorKind::has_embedded_estimate`]: the Dormand–Prince pairs, backward Euler, BDF2,
/// TR-BDF2, ESDIRK3), otherwise [`StepDoubling`] around the fixed-step integrator (order
/// [`IntegratorKind::order`]; implicit ones with the Newton options of
/// [`adaptive_newton_options`] for `options`).
pub fn embedded_scheme<const D: usize>(kind: IntegratorKind, options: &AdaptiveOptions) -> Box<dyn EmbeddedScheme<D>> {
    let newton = NewtonOptions::default();
    match kind {
        IntegratorKind::Dopri5 => Box::new(Dopri5::default()),
        IntegratorKind::Dop853 => Box::new(Dop853::default()),
        IntegratorKind::BackwardEuler => Box::new(AdaptiveBackwardEuler::new(newton)),
        IntegratorKind::Bdf2 => Box::new(AdaptiveBdf2::new(newton)),
        IntegratorKind::TrBdf2 => Box::new(Esdirk::tr_bdf2(newton)),
        IntegratorKind::Esdirk3 => Box::new(Esdirk::esdirk3(newton)),
        IntegratorKind::Rodas5p => Box::new(Rosenbrock::rodas5p()),
        IntegratorKind::Ros34pw2 => Box::new(Rosenbrock::ros34pw2()),
        IntegratorKind::Vbdf => Box::new(VariableBdf::new(BdfFamily::Ndf, newton)),
        IntegratorKind::Auto => Box::new(Auto::new(options, newton)),
        _ => Box::new(StepDoubling::new(kind.build_with::<D>(adaptive_newton_options(options, newton)), kind.order())),
    }
}
