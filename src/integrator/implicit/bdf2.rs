use super::backward_euler::BackwardEulerScheme;
use super::stepper::ImplicitScheme;
use super::{implicit_integrator, NewtonProblem, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// What BDF2 remembers between steps (free DOFs only).
#[derive(Clone, Debug, Default)]
struct History {
    valid: bool,
    /// y_{n−1} and h_{n−1}.
    x_prev: Vec<f64>,
    v_prev: Vec<f64>,
    h_prev: f64,
    /// y_n as this scheme produced it, and t_n: the next step may use the history only if
    /// the state it starts from is exactly this one.
    x_last: Vec<f64>,
    v_last: Vec<f64>,
    t_last: f64,
}

impl History {
    fn copy_from(&mut self, o: &History) {
        self.valid = o.valid;
        for (dst, src) in [
            (&mut self.x_prev, &o.x_prev),
            (&mut self.v_prev, &o.v_prev),
            (&mut self.x_last, &o.x_last),
            (&mut self.v_last, &o.v_last),
        ] {
            dst.clear();
            dst.extend_from_slice(src);
        }
        self.h_prev = o.h_prev;
        self.t_last = o.t_last;
    }

    fn continues(&self, t: f64, x: &[f64], v: &[f64]) -> bool {
        // t is compared loosely: a driver may reach t_n as t₀ + h or by summing sub-steps.
        self.valid
            && self.x_last == x
            && self.v_last == v
            && (t - self.t_last).abs() <= 1e-12 * t.abs().max(self.h_prev)
    }

    /// Records a step from (x_n, v_n) of size h that ended at (x, v), t.
    fn advance(&mut self, x_n: &[f64], v_n: &[f64], h: f64, x: &[f64], v: &[f64], t: f64) {
        for (dst, src) in
            [(&mut self.x_prev, x_n), (&mut self.v_prev, v_n), (&mut self.x_last, x), (&mut self.v_last, v)]
        {
            dst.clear();
            dst.extend_from_slice(src);
        }
        self.h_prev = h;
        self.t_last = t;
        self.valid = true;
    }
}

/// Variable-step BDF2 as a Newton problem: with ω = h_n/h_{n−1}, γ = (1+ω)/(1+2ω),
/// a₀ = (1+ω)²/(1+2ω), a₁ = −ω²/(1+2ω), y_{n+1} = a₀·y_n + a₁·y_{n−1} + γ·h·F(y_{n+1}) for
/// y = (x, v): x_{n+1} = x̄ + γh·v_{n+1}, g = M(v_{n+1} − v̄) − γh·f(x_{n+1}, v_{n+1}),
/// A = M − γh·D − γ²h²·K.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bdf2Scheme {
    starter: BackwardEulerScheme,
    history: History,
    saved: History,
    x_n: Vec<f64>,
    v_n: Vec<f64>,
    x_bar: Vec<f64>,
    v_bar: Vec<f64>,
    x_new: Vec<f64>,
}

impl ImplicitScheme for Bdf2Scheme {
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
        for b in [&mut self.x_n, &mut self.v_n, &mut self.x_bar, &mut self.v_bar, &mut self.x_new] {
            b.resize(n, 0.0);
        }
        dofs.gather(state.positions_flat(), &mut self.x_n);
        dofs.gather(state.velocities_flat(), &mut self.v_n);
        if !self.history.continues(t, &self.x_n, &self.v_n) {
            self.starter.solve(newton, model, state, t, h, stats)?;
            let dofs = newton.dofs();
            dofs.gather(state.positions_flat(), &mut self.x_new);
            self.history.advance(&self.x_n, &self.v_n, h, &self.x_new, newton.solution(), t + h);
            return Ok(());
        }
        let w = h / self.history.h_prev;
        let gamma = (1.0 + w) / (1.0 + 2.0 * w);
        let a0 = (1.0 + w) * (1.0 + w) / (1.0 + 2.0 * w);
        let a1 = -w * w / (1.0 + 2.0 * w);
        for k in 0..n {
            self.x_bar[k] = a0 * self.x_n[k] + a1 * self.history.x_prev[k];
            self.v_bar[k] = a0 * self.v_n[k] + a1 * self.history.v_prev[k];
        }
        let gh = gamma * h;
        let problem = NewtonProblem {
            t0: t,
            t_end: t + h,
            t_eval: t + h,
            x_hat: &self.x_bar,
            x_scale: gh,
            v_hat: None,
            v_scale: 1.0,
            v_base: &self.v_bar,
            force_scale: gh,
            single_iteration: false,
        };
        newton.solve(model, &problem, &self.v_n, stats)?;
        let v1 = newton.solution();
        for ((xn, xb), vk) in self.x_new.iter_mut().zip(&self.x_bar).zip(v1) {
            *xn = xb + gh * vk;
        }
        let (x, v) = state.split_mut();
        let dofs = newton.dofs();
        dofs.scatter(&self.x_new, x);
        dofs.scatter(v1, v);
        self.history.advance(&self.x_n, &self.v_n, h, &self.x_new, v1, t + h);
        Ok(())
    }

    fn checkpoint(&mut self) {
        self.saved.copy_from(&self.history);
    }

    fn rollback(&mut self) {
        self.history.copy_from(&self.saved);
    }

    fn reset(&mut self) {
        self.history.valid = false;
    }
}

implicit_integrator! {
    /// Variable-step BDF2: y_{n+1} = a₀·y_n + a₁·y_{n−1} + γ·h_n·F(y_{n+1}) with ω = h_n/h_{n−1},
    /// γ = (1+ω)/(1+2ω), a₀ = (1+ω)²/(1+2ω), a₁ = −ω²/(1+2ω), applied to x and v and solved by
    /// Newton on v_{n+1} with A = M − γh·D − γ²h²·K (Hairer & Wanner, *Solving ODEs II*, §III.5).
    ///
    /// Order 2; A- and L-stable (for constant h; zero-stable for ω < 1 + √2). Started by one
    /// backward-Euler step, and restarted that way whenever the history does not continue the
    /// current state (after [`crate::integrator::Integrator::reset`], a topology change, or a
    /// state edited between steps). Dissipative: on x'' = −ω²x the energy ratio per step tends
    /// to the dominant |ξ|² of (3/2 − z)ξ² − 2ξ + 1/2 = 0, z = ±ihω (docs/oracles.md).
    Bdf2, Bdf2Scheme, "bdf2"
}
