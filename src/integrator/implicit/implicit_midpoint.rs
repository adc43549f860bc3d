use super::stepper::ImplicitScheme;
use super::{implicit_integrator, NewtonProblem, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// The implicit-midpoint step as a Newton problem in v₁: v_m = (v₀ + v₁)/2,
/// x_m = x₀ + (h/2)·v_m, g(v₁) = M(v₁ − v₀) − h·f(x_m, v_m, t₀ + h/2), A = M − (h/2)·D − (h²/4)·K.
#[derive(Clone, Debug, Default)]
pub(crate) struct MidpointScheme {
    x0: Vec<f64>,
    v0: Vec<f64>,
    x_hat: Vec<f64>,
    v_hat: Vec<f64>,
}

impl ImplicitScheme for MidpointScheme {
    fn attempt<const D: usize>(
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
        let n = dofs.len();
        for b in [&mut self.x0, &mut self.v0, &mut self.x_hat, &mut self.v_hat] {
            b.resize(n, 0.0);
        }
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        for k in 0..n {
            // x_m = x₀ + (h/2)(v₀ + v₁)/2 = (x₀ + (h/4)·v₀) + (h/4)·v₁; v_m = v₀/2 + v₁/2.
            self.x_hat[k] = self.x0[k] + 0.25 * h * self.v0[k];
            self.v_hat[k] = 0.5 * self.v0[k];
        }
        let problem = NewtonProblem {
            t0: t,
            t_end: t + h,
            t_eval: t + 0.5 * h,
            x_hat: &self.x_hat,
            x_scale: 0.25 * h,
            v_hat: Some(&self.v_hat),
            v_scale: 0.5,
            v_base: &self.v0,
            force_scale: h,
            single_iteration: false,
        };
        newton.solve(model, &problem, &self.v0, stats)?;
        let (x, v) = state.split_mut();
        let v1 = newton.solution();
        for (k, &i) in newton.dofs().full_indices().iter().enumerate() {
            x[i] = self.x0[k] + 0.5 * h * (self.v0[k] + v1[k]);
            v[i] = v1[k];
        }
        Ok(())
    }
}

implicit_integrator! {
    /// Implicit midpoint: y₁ = y₀ + h·F((y₀ + y₁)/2, t₀ + h/2) on y = (x, v), solved by Newton on
    /// v₁ with A = M − (h/2)·D − (h²/4)·K.
    ///
    /// Order 2, symplectic and symmetric; A-stable with |R(iθ)| = 1 and R(z) → −1 as z → −∞
    /// (stiff modes are not damped: they flip sign each step). It conserves quadratic
    /// invariants, so the energy of a linear spring system is conserved exactly (to round-off)
    /// at any h, with phase error 2·arctan(hω/2) per step (Hairer, Lubich & Wanner, GNI §IV.2).
    ImplicitMidpoint, MidpointScheme, "implicit-midpoint"
}
