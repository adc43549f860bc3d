use super::backward_euler::BackwardEulerScheme;
use super::stepper::ImplicitScheme;
use super::{implicit_integrator, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// Backward Euler truncated after one Newton step.
#[derive(Clone, Debug)]
pub(crate) struct LinearizedScheme(BackwardEulerScheme);

impl Default for LinearizedScheme {
    fn default() -> Self {
        let mut be = BackwardEulerScheme::default();
        be.single_iteration = true;
        Self(be)
    }
}

impl ImplicitScheme for LinearizedScheme {
    fn attempt<const D: usize>(
        &mut self,
        newton: &mut NewtonSolver,
        model: &mut Model<D>,
        state: &mut State<D>,
        t: f64,
        h: f64,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.0.solve(newton, model, state, t, h, stats)
    }
}

implicit_integrator! {
    /// Linearized backward Euler (Baraff & Witkin 1998): exactly one Newton step of backward
    /// Euler from v₀, (M − h·D − h²·K)·Δv = h·f(x₀ + h·v₀, v₀), v₁ = v₀ + Δv, x₁ = x₀ + h·v₁, with
    /// K and D at (x₀ + h·v₀, v₀); no line search, no convergence test. (Baraff & Witkin
    /// linearize at (x₀, v₀) instead, solving (M − h·D − h²·K)·Δv = h·(f₀ + h·K·v₀); the two
    /// differ by O(h²) per step and agree on linear scenes.)
    ///
    /// Order 1 and, on a linear scene, exactly backward Euler (one Newton step solves a
    /// linear system). On nonlinear scenes it is stable in practice but not energy-bounded in
    /// theory; its error against converged backward Euler is O(h²) per step.
    LinearizedBackwardEuler, LinearizedScheme, "linearized-backward-euler"
}
