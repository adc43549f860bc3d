use super::stepper::ImplicitScheme;
use super::{implicit_integrator, NewtonProblem, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// The backward-Euler step as a Newton problem: x₁ = x₀ + h·v₁,
/// g(v₁) = M(v₁ − v₀) − h·f(x₁, v₁, t₀ + h), A = M − h·D − h²·K.
#[derive(Clone, Debug, Default)]
pub(crate) struct BackwardEulerScheme {
    x0: Vec<f64>,
    v0: Vec<f64>,
    /// Accept the first Newton step (linearized backward Euler).
    pub(crate) single_iteration: bool,
}

impl BackwardEulerScheme {
    /// Solves the step and returns nothing; the end state is written into `state`.
    pub(crate) fn solve<const D: usize>(
        &mut self,
        newton: &mut NewtonSolver,
        model: &mut Model<D>,
        state: &mut State<D>,
        t: f64,
        h: f64,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let dofs = newton.prepare(model, state);
        if dofs.is_empty() {
            return Ok(());
        }
        self.x0.resize(dofs.len(), 0.0);
        self.v0.resize(dofs.len(), 0.0);
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        let problem = NewtonProblem {
            t0: t,
            t_end: t + h,
            t_eval: t + h,
            x_hat: &self.x0,
            x_scale: h,
            v_hat: None,
            v_scale: 1.0,
            v_base: &self.v0,
            force_scale: h,
            single_iteration: self.single_iteration,
        };
        newton.solve(model, &problem, &self.v0, stats)?;
        let (x, v) = state.split_mut();
        let v1 = newton.solution();
        for (k, &i) in newton.dofs().full_indices().iter().enumerate() {
            x[i] = self.x0[k] + h * v1[k];
            v[i] = v1[k];
        }
        Ok(())
    }
}

impl ImplicitScheme for BackwardEulerScheme {
    fn attempt<const D: usize>(
        &mut self,
        newton: &mut NewtonSolver,
        model: &mut Model<D>,
        state: &mut State<D>,
        t: f64,
        h: f64,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.solve(newton, model, state, t, h, stats)
    }
}

implicit_integrator! {
    /// Backward (implicit) Euler: v₁ = v₀ + h·M⁻¹f(x₁, v₁, t₀ + h), x₁ = x₀ + h·v₁, solved by
    /// Newton on v₁ with A = M − h·D − h²·K.
    ///
    /// Order 1; A- and L-stable (R(z) = 1/(1 − z) → 0 as z → −∞), so stiff springs are damped
    /// rather than resolved: on x'' = −ω²x the energy shrinks by exactly 1/(1 + h²ω²) per step.
    /// For a variational scene the step minimises the incremental potential
    /// ½‖v − v₀‖²_M + U(x₀ + h·v) + h·R(v) (Gast et al. 2015), which the line search uses.
    BackwardEuler, BackwardEulerScheme, "backward-euler"
}
