//! Explicit embedded Runge–Kutta pairs with error estimates: the adaptive baselines.
//!
//! | scheme | order | estimate order k | evaluations per step | stability (real axis) |
//! |---|---|---|---|---|
//! | [`Dopri5`] | 5 | 5 | 6 (first same as last) | h·λ ≥ −3.3 |
//! | [`Dop853`] | 8 | 8 | 12 (11 on a retry) | h·λ ≥ −6.0 |
//!
//! Both step any [`crate::ode::OdeSystem`] (`attempt_ode`), a particle system through
//! [`super::EmbeddedScheme`], and, ignoring their estimates, serve as fixed-step
//! [`crate::integrator::Integrator`]s.

mod dop853;
mod dop853_tableau;
mod dopri5;
mod fsal;

pub use dop853::Dop853;
pub use dopri5::Dopri5;

/// Implements [`crate::integrator::Integrator`] for an embedded pair with
/// `attempt_ode(sys, t, y, h, None) -> evals` and `commit(t, y)`: a fixed step with the
/// higher-order formula.
macro_rules! fixed_step_integrator {
    ($ty:ty, $name:literal) => {
        impl<const D: usize> $crate::integrator::Integrator<D> for $ty {
            fn name(&self) -> &'static str {
                $name
            }
            fn step(
                &mut self,
                model: &mut $crate::model::Model<D>,
                state: &mut $crate::state::State<D>,
                h: f64,
            ) -> Result<$crate::integrator::StepStats, $crate::integrator::StepError> {
                let t = state.t;
                let evals = self.attempt_ode(model, t, state.y_mut(), h, None);
                self.commit(t + h, state.y());
                Ok($crate::integrator::StepStats::explicit(evals))
            }
            fn reset(&mut self) {
                self.forget();
            }
        }
    };
}
pub(crate) use fixed_step_integrator;
