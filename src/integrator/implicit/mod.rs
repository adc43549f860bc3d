//! Implicit schemes solved by Newton's method on the end-of-step velocities of the free DOFs.
//!
//! Every scheme reduces its step to a [`NewtonProblem`] — affine maps x(v), u(v) and the
//! residual g(v) = M(v − v_b) − h_f·f(x(v), u(v), t) — and the scheme-agnostic
//! [`NewtonSolver`] solves it with A = M − α·h·D − β·h²·K from the assembled sparse Jacobians:
//!
//! | scheme | α | β | order | stability |
//! |---|---|---|---|---|
//! | [`BackwardEuler`], [`LinearizedBackwardEuler`] | 1 | 1 | 1 | L-stable |
//! | [`ImplicitMidpoint`] | 1/2 | 1/4 | 2 | A-stable, symplectic |
//! | [`Bdf2`] (constant step) | 2/3 | 4/9 | 2 | L-stable |
//!
//! Not covered: error control with step-size adaptation (only the halving retry of
//! [`NewtonOptions::adaptive_halving`]), and forces without a Jacobian beyond treating their
//! contribution to K and D as zero.

mod backward_euler;
mod bdf2;
mod free_dofs;
mod implicit_midpoint;
mod linearized_backward_euler;
mod newton;
mod options;
mod problem;
mod stepper;

pub use backward_euler::BackwardEuler;
pub use bdf2::Bdf2;
pub use free_dofs::FreeDofs;
pub use implicit_midpoint::ImplicitMidpoint;
pub use linearized_backward_euler::LinearizedBackwardEuler;
pub use newton::NewtonSolver;
pub use options::{LinearSolverChoice, NewtonOptions, PcgOptions};
pub use problem::NewtonProblem;

/// Defines a public implicit integrator from a scheme type: the struct (owning its
/// [`NewtonSolver`]), constructors, option accessors and the [`crate::integrator::Integrator`]
/// impl that routes steps through [`stepper::take_step`].
macro_rules! implicit_integrator {
    ($(#[$doc:meta])* $name:ident, $scheme:ty, $cli:literal) => {
        $(#[$doc])*
        pub struct $name {
            newton: $crate::integrator::implicit::NewtonSolver,
            scheme: $scheme,
        }

        impl Default for $name {
            fn default() -> Self {
                Self::new($crate::integrator::implicit::NewtonOptions::default())
            }
        }

        impl $name {
            /// The integrator with the given Newton options.
            pub fn new(options: $crate::integrator::implicit::NewtonOptions) -> Self {
                Self { newton: $crate::integrator::implicit::NewtonSolver::new(options), scheme: Default::default() }
            }

            /// The Newton options.
            pub fn options(&self) -> &$crate::integrator::implicit::NewtonOptions {
                self.newton.options()
            }

            /// Replaces the Newton options (drops the held factorization).
            pub fn set_options(&mut self, options: $crate::integrator::implicit::NewtonOptions) {
                self.newton.set_options(options);
            }

            /// The Newton solver (last system matrix, factor diagnostics).
            pub fn newton(&self) -> &$crate::integrator::implicit::NewtonSolver {
                &self.newton
            }
        }

        impl<const D: usize> $crate::integrator::Integrator<D> for $name {
            fn name(&self) -> &'static str {
                $cli
            }

            fn step(
                &mut self,
                model: &mut $crate::model::Model<D>,
                state: &mut $crate::state::State<D>,
                h: f64,
            ) -> Result<$crate::integrator::StepStats, $crate::integrator::StepError> {
                $crate::integrator::implicit::stepper::take_step(&mut self.scheme, &mut self.newton, model, state, h)
            }

            fn reset(&mut self) {
                self.newton.reset();
                $crate::integrator::implicit::stepper::ImplicitScheme::reset(&mut self.scheme);
            }
        }
    };
}
pub(crate) use implicit_integrator;
