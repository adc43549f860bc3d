use super::common::{adaptive_newton_options, end_derivative, fit, free_accelerations, write_end, StartPoint};
use crate::integrator::adaptive::{AdaptiveOptions, EmbeddedScheme};
use crate::integrator::implicit::{NewtonOptions, NewtonProblem, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// Backward Euler with a local error estimate, for error control.
///
/// The step is that of [`crate::integrator::implicit::BackwardEuler`] (Newton on v₁ with
/// A = M − h·D − h²·K). Its local error is −(h²/2)·y'' + O(h³); the difference to the
/// trapezoidal rule estimates it:
///
/// e = (h/2)·(F(y₁) − F(y₀)),  i.e.  e_x = (h/2)(v₁ − v₀),  e_v = (h/2)(a₁ − a₀),
///
/// with a₁ = (v₁ − v₀)/h (the converged step's own acceleration) and a₀ the acceleration at
/// the start (carried over from the previous step, else one force evaluation). The estimate is
/// O(h²): the controller's order is k = 2.
pub struct AdaptiveBackwardEuler {
    newton: NewtonSolver,
    base: NewtonOptions,
    x0: Vec<f64>,
    v0: Vec<f64>,
    a0: Vec<f64>,
    x1: Vec<f64>,
    a1: Vec<f64>,
    e_x: Vec<f64>,
    e_v: Vec<f64>,
    full: Vec<f64>,
    start: StartPoint,
    end: Vec<f64>,
    has_end: bool,
}

impl Default for AdaptiveBackwardEuler {
    fn default() -> Self {
        Self::new(NewtonOptions::default())
    }
}

impl AdaptiveBackwardEuler {
    /// The scheme with `newton` as the base of its Newton options (see
    /// [`super::adaptive_newton_options`]).
    pub fn new(newton: NewtonOptions) -> Self {
        Self {
            newton: NewtonSolver::new(newton),
            base: newton,
            x0: Vec::new(),
            v0: Vec::new(),
            a0: Vec::new(),
            x1: Vec::new(),
            a1: Vec::new(),
            e_x: Vec::new(),
            e_v: Vec::new(),
            full: Vec::new(),
            start: StartPoint::default(),
            end: Vec::new(),
            has_end: false,
        }
    }

    /// The Newton solver.
    pub fn newton(&self) -> &NewtonSolver {
        &self.newton
    }
}

impl<const D: usize> EmbeddedScheme<D> for AdaptiveBackwardEuler {
    fn name(&self) -> &'static str {
        "backward-euler"
    }
    fn order(&self) -> usize {
        1
    }
    fn estimate_order(&self) -> usize {
        2
    }

    // Several parallel per-DOF arrays are combined: an index reads more clearly than zips.
    #[allow(clippy::needless_range_loop)]
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: &mut [f64],
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.has_end = false;
        let t = state.t;
        let n = self.newton.prepare(model, state).len();
        if n == 0 {
            return Ok(());
        }
        fit(n, [&mut self.x0, &mut self.v0, &mut self.a0, &mut self.x1, &mut self.a1, &mut self.e_x, &mut self.e_v]);
        let dofs = self.newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        if !self.start.holds(t, &self.x0, &self.v0) {
            free_accelerations(model, state, dofs, &mut self.full, &mut self.a0);
            stats.force_evaluations += 1;
            self.start.set(t, &self.x0, &self.v0);
        }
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
            single_iteration: false,
        };
        self.newton.solve(model, &problem, &self.v0, stats)?;
        let v1 = self.newton.solution();
        for k in 0..n {
            self.x1[k] = self.x0[k] + h * v1[k];
            self.a1[k] = (v1[k] - self.v0[k]) / h;
            self.e_x[k] = 0.5 * h * (v1[k] - self.v0[k]);
            self.e_v[k] = 0.5 * h * (self.a1[k] - self.a0[k]);
        }
        let dofs = self.newton.dofs();
        write_end(state, dofs, (&self.x1, v1), (&self.e_x, &self.e_v), error);
        end_derivative(model, state, t + h, dofs, &self.a1, &mut self.end);
        self.has_end = true;
        Ok(())
    }

    fn accept(&mut self, state: &State<D>) {
        if self.x1.is_empty() {
            return;
        }
        let v1 = self.newton.solution();
        self.start.set(state.t, &self.x1, v1);
        std::mem::swap(&mut self.a0, &mut self.a1);
    }

    fn reject(&mut self) {
        self.has_end = false;
    }

    fn reset(&mut self) {
        self.start.clear();
        self.has_end = false;
        self.newton.reset();
    }

    fn end_derivative(&self) -> Option<&[f64]> {
        self.has_end.then_some(&self.end[..])
    }

    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        self.newton.set_options(adaptive_newton_options(options, self.base));
    }
}
