//! Explicit schemes: the baselines and the explicit embedded pairs. Each struct owns its stage
//! buffers, sized on first use, so steady-state stepping does not allocate.
//!
//! Each also steps a plain ODE: the Runge–Kutta schemes any [`crate::ode::OdeSystem`]
//! (`step_ode`, or `attempt_ode` for the pairs, which [`crate::integrator::adaptive::AdaptiveOde`]
//! drives), the partitioned ones a [`crate::ode::SecondOrderSystem`] (`step_second_order`).
//!
//! | scheme | order | evaluations | estimate order | stability |
//! |---|---|---|---|---|
//! | [`ForwardEuler`] | 1 | 1 | – | −2 ≤ hλ ≤ 0; unstable on oscillators |
//! | [`SymplecticEuler`], [`SymplecticEulerAdjoint`] | 1 | 1 | – | hω < 2 |
//! | [`ExplicitMidpoint`] | 2 | 2 | – | −2 ≤ hλ ≤ 0; unstable on oscillators |
//! | [`Rk4`] | 4 | 4 | – | −2.785 ≤ hλ ≤ 0; hω ≤ 2√2 |
//! | [`VelocityVerlet`] | 2 | 1 (2 with v-dependent forces) | – | hω < 2 |
//! | [`Dopri5`] | 5 | 6 (first same as last) | 5 | h·λ ≥ −3.3 |
//! | [`Dop853`] | 8 | 12 (11 on a retry) | 8 | h·λ ≥ −6.0 |

/// The `Scheme` impl of a one-step Runge–Kutta scheme without an error estimate: the attempt is
/// the type's `step_ode` on the model (every attempt is accepted by the fixed-step driver), and
/// `$evaluations` force evaluations per step are counted.
macro_rules! single_step_scheme {
    ($scheme:ty, $evaluations:expr) => {
        impl<const D: usize> crate::integrator::Scheme<D> for $scheme {
            fn info(&self) -> crate::integrator::SchemeInfo {
                <Self as crate::integrator::SchemeType>::INFO
            }
            fn first_evaluation_at_start(&self) -> bool {
                true
            }
            fn attempt(
                &mut self,
                model: &mut crate::model::Model<D>,
                state: &mut crate::state::State<D>,
                h: f64,
                _error: Option<&mut [f64]>,
                stats: &mut crate::integrator::StepStats,
            ) -> Result<(), crate::integrator::StepError> {
                let t = state.t;
                self.step_ode(model, t, state.y_mut(), h);
                stats.force_evaluations += $evaluations;
                Ok(())
            }
        }
    };
}

mod dop853;
mod dop853_tableau;
mod dopri5;
mod explicit_midpoint;
mod forward_euler;
mod fsal;
mod rk4;
mod symplectic_euler;
mod symplectic_euler_adjoint;
mod velocity_verlet;

pub use dop853::Dop853;
pub use dopri5::Dopri5;
pub use explicit_midpoint::ExplicitMidpoint;
pub use forward_euler::ForwardEuler;
pub use rk4::Rk4;
pub use symplectic_euler::SymplecticEuler;
pub use symplectic_euler_adjoint::SymplecticEulerAdjoint;
pub use velocity_verlet::VelocityVerlet;

/// Resizes a stage buffer (allocates only when the system size changes).
pub(crate) fn fit(buf: &mut Vec<f64>, n: usize) {
    if buf.len() != n {
        buf.resize(n, 0.0);
    }
}
