//! Explicit schemes: the baselines. Each struct owns its stage buffers, sized on first use, so
//! steady-state stepping does not allocate.
//!
//! First-order schemes step any [`crate::ode::OdeSystem`]; the symplectic ones step a
//! [`crate::ode::SecondOrderSystem`] (positions and velocities updated separately).
//!
//! | scheme | order | evaluations | stability |
//! |---|---|---|---|
//! | [`ForwardEuler`] | 1 | 1 | −2 ≤ hλ ≤ 0; unstable on oscillators |
//! | [`SymplecticEuler`], [`SymplecticEulerAdjoint`] | 1 | 1 | hω < 2 |
//! | [`ExplicitMidpoint`] | 2 | 2 | −2 ≤ hλ ≤ 0; unstable on oscillators |
//! | [`Rk4`] | 4 | 4 | −2.785 ≤ hλ ≤ 0; hω ≤ 2√2 |
//! | [`VelocityVerlet`] | 2 | 1 (2 with v-dependent forces) | hω < 2 |

mod explicit_midpoint;
mod forward_euler;
mod rk4;
mod symplectic_euler;
mod velocity_verlet;

pub use explicit_midpoint::ExplicitMidpoint;
pub use forward_euler::ForwardEuler;
pub use rk4::Rk4;
pub use symplectic_euler::{SymplecticEuler, SymplecticEulerAdjoint};
pub use velocity_verlet::VelocityVerlet;

/// Resizes a stage buffer (allocates only when the system size changes).
pub(crate) fn fit(buf: &mut Vec<f64>, n: usize) {
    if buf.len() != n {
        buf.resize(n, 0.0);
    }
}

/// Implements [`crate::integrator::Integrator`] for a first-order scheme with a
/// `step_ode(&mut self, sys, t, y, h)` method and `$evals` force evaluations per step.
macro_rules! first_order_integrator {
    ($ty:ty, $name:literal, $evals:expr) => {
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
                self.step_ode(model, t, state.y_mut(), h);
                Ok($crate::integrator::StepStats::explicit($evals))
            }
            fn first_evaluation_at_start(&self) -> bool {
                true
            }
        }
    };
}
pub(crate) use first_order_integrator;

/// Same for a second-order scheme with `step_second_order(&mut self, sys, t, x, v, h) -> evals`;
/// `$starts_at_start` says whether its first evaluation is at the start state
/// ([`crate::integrator::Integrator::first_evaluation_at_start`]).
macro_rules! second_order_integrator {
    ($ty:ty, $name:literal, $starts_at_start:expr) => {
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
                let (x, v) = state.split_mut();
                let evals = self.step_second_order(model, t, x, v, h);
                Ok($crate::integrator::StepStats::explicit(evals))
            }
            fn first_evaluation_at_start(&self) -> bool {
                $starts_at_start
            }
            fn reset(&mut self) {
                self.forget();
            }
        }
    };
}
pub(crate) use second_order_integrator;
