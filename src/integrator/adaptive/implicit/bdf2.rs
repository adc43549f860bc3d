use super::common::{adaptive_newton_options, end_derivative, fit, free_accelerations, write_end, StartPoint};
use crate::integrator::adaptive::{AdaptiveOptions, EmbeddedScheme};
use crate::integrator::implicit::{NewtonOptions, NewtonProblem, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// Largest step ratio ω = h_n/h_{n−1} allowed: variable-step BDF2 is zero-stable for
/// ω < 1 + √2 (Grigorieff 1983; Hairer, Nørsett & Wanner, *Solving ODEs I*, §III.5).
pub const MAX_RATIO: f64 = 2.0;

/// Variable-step BDF2 with a predictor–corrector (Milne) error estimate, for error control.
///
/// With ω = h/h_p (h_p the previous step), the corrector is the step of
/// [`crate::integrator::implicit::Bdf2`]: y₁ = a₀·y_n + a₁·y_{n−1} + γh·F(y₁) with
/// γ = (1+ω)/(1+2ω), a₀ = (1+ω)²/(1+2ω), a₁ = −ω²/(1+2ω), solved by Newton on v₁. Its local
/// error is −h³·(1+ω)²/(6ω(1+2ω))·y''' (−(2/9)h³y''' at ω = 1). The predictor is the quadratic
/// through y_{n−1}, y_n with slope F_n at t_n,
///
/// p = y_n + h·F_n + ω²·(y_{n−1} − y_n + h_p·F_n),  whose error is h³(1+ω)/(6ω)·y''',
///
/// so y₁ − p = h³(1+ω)(2+3ω)/(6ω(1+2ω))·y''' and the estimate of the local error is
///
/// e = (1+ω)/(2+3ω)·(y₁ − p)  (2/5 at ω = 1),
///
/// of order k = 3. F_n = (v_n, a_n) with a_n = (v_n − v̄)/(γh) from the step that produced y_n.
/// The predicted velocities are Newton's initial guess. The first step (no history) is a
/// backward-Euler step with its own estimate (h/2)(F₁ − F₀). The step ratio is capped at
/// [`MAX_RATIO`].
pub struct AdaptiveBdf2 {
    newton: NewtonSolver,
    base: NewtonOptions,
    /// y_{n−1} and h_p; valid when `start` holds (the attempt starts at y_n).
    x_prev: Vec<f64>,
    v_prev: Vec<f64>,
    h_prev: f64,
    history: bool,
    /// y_n, a_n.
    x0: Vec<f64>,
    v0: Vec<f64>,
    a0: Vec<f64>,
    start: StartPoint,
    /// The attempt's candidate y₁, a₁ and work vectors.
    x1: Vec<f64>,
    a1: Vec<f64>,
    x_bar: Vec<f64>,
    v_bar: Vec<f64>,
    guess: Vec<f64>,
    e_x: Vec<f64>,
    e_v: Vec<f64>,
    full: Vec<f64>,
    h_try: f64,
    end: Vec<f64>,
    has_end: bool,
}

impl Default for AdaptiveBdf2 {
    fn default() -> Self {
        Self::new(NewtonOptions::default())
    }
}

impl AdaptiveBdf2 {
    /// The scheme with `newton` as the base of its Newton options.
    pub fn new(newton: NewtonOptions) -> Self {
        Self {
            newton: NewtonSolver::new(newton),
            base: newton,
            x_prev: Vec::new(),
            v_prev: Vec::new(),
            h_prev: 0.0,
            history: false,
            x0: Vec::new(),
            v0: Vec::new(),
            a0: Vec::new(),
            start: StartPoint::default(),
            x1: Vec::new(),
            a1: Vec::new(),
            x_bar: Vec::new(),
            v_bar: Vec::new(),
            guess: Vec::new(),
            e_x: Vec::new(),
            e_v: Vec::new(),
            full: Vec::new(),
            h_try: 0.0,
            end: Vec::new(),
            has_end: false,
        }
    }

    /// Seeds the history with y_{n−1} = (x_prev, v_prev) (free DOFs, [`crate::state::DofMap`]
    /// order) one step `h_prev` before the state the next attempt starts from, e.g. from a known
    /// solution; that attempt then takes a BDF2 step instead of the backward-Euler start.
    pub fn seed_history<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &State<D>,
        h_prev: f64,
        x_prev: &[f64],
        v_prev: &[f64],
    ) {
        let dofs = self.newton.prepare(model, state);
        let n = dofs.len();
        fit(n, [&mut self.x0, &mut self.v0, &mut self.a0]);
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        free_accelerations(model, state, self.newton.dofs(), &mut self.full, &mut self.a0);
        self.start.set(state.t, &self.x0, &self.v0);
        self.x_prev.clear();
        self.x_prev.extend_from_slice(x_prev);
        self.v_prev.clear();
        self.v_prev.extend_from_slice(v_prev);
        self.h_prev = h_prev;
        self.history = true;
    }

    /// The Newton solver.
    pub fn newton(&self) -> &NewtonSolver {
        &self.newton
    }
}

impl<const D: usize> EmbeddedScheme<D> for AdaptiveBdf2 {
    fn name(&self) -> &'static str {
        "bdf2"
    }
    fn order(&self) -> usize {
        2
    }
    fn estimate_order(&self) -> usize {
        3
    }
    fn max_step_ratio(&self) -> f64 {
        MAX_RATIO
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
        self.h_try = h;
        let t = state.t;
        let n = self.newton.prepare(model, state).len();
        if n == 0 {
            return Ok(());
        }
        let bufs = [
            &mut self.x0,
            &mut self.v0,
            &mut self.a0,
            &mut self.x1,
            &mut self.a1,
            &mut self.x_bar,
            &mut self.v_bar,
            &mut self.guess,
            &mut self.e_x,
            &mut self.e_v,
        ];
        fit(n, bufs);
        let dofs = self.newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        let continues = self.start.holds(t, &self.x0, &self.v0);
        if !continues {
            self.history = false;
            free_accelerations(model, state, dofs, &mut self.full, &mut self.a0);
            stats.force_evaluations += 1;
            self.start.set(t, &self.x0, &self.v0);
        }
        let history = self.history && self.x_prev.len() == n;
        // Backward Euler (start) or BDF2 as x = x̄ + c·v, g = M(v − v̄) − c·f.
        let (c, w) = if history {
            let w = h / self.h_prev;
            let (a0c, a1c) = ((1.0 + w) * (1.0 + w) / (1.0 + 2.0 * w), -w * w / (1.0 + 2.0 * w));
            let w2 = w * w;
            for k in 0..n {
                self.x_bar[k] = a0c * self.x0[k] + a1c * self.x_prev[k];
                self.v_bar[k] = a0c * self.v0[k] + a1c * self.v_prev[k];
                // The predictor's velocities (its positions are formed after the solve).
                self.guess[k] =
                    self.v0[k] + h * self.a0[k] + w2 * (self.v_prev[k] - self.v0[k] + self.h_prev * self.a0[k]);
            }
            ((1.0 + w) / (1.0 + 2.0 * w) * h, w)
        } else {
            self.x_bar.copy_from_slice(&self.x0);
            self.v_bar.copy_from_slice(&self.v0);
            self.guess.copy_from_slice(&self.v0);
            (h, 0.0)
        };
        let problem = NewtonProblem {
            t0: t,
            t_end: t + h,
            t_eval: t + h,
            x_hat: &self.x_bar,
            x_scale: c,
            v_hat: None,
            v_scale: 1.0,
            v_base: &self.v_bar,
            force_scale: c,
            single_iteration: false,
        };
        self.newton.solve(model, &problem, &self.guess, stats)?;
        let v1 = self.newton.solution();
        if history {
            let w2 = w * w;
            let factor = (1.0 + w) / (2.0 + 3.0 * w);
            for k in 0..n {
                self.x1[k] = self.x_bar[k] + c * v1[k];
                self.a1[k] = (v1[k] - self.v_bar[k]) / c;
                let px = self.x0[k] + h * self.v0[k] + w2 * (self.x_prev[k] - self.x0[k] + self.h_prev * self.v0[k]);
                self.e_x[k] = factor * (self.x1[k] - px);
                self.e_v[k] = factor * (v1[k] - self.guess[k]);
            }
        } else {
            for k in 0..n {
                self.x1[k] = self.x0[k] + h * v1[k];
                self.a1[k] = (v1[k] - self.v0[k]) / h;
                self.e_x[k] = 0.5 * h * (v1[k] - self.v0[k]);
                self.e_v[k] = 0.5 * h * (self.a1[k] - self.a0[k]);
            }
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
        // y_{n−1} ← y_n, y_n ← y₁.
        std::mem::swap(&mut self.x_prev, &mut self.x0);
        std::mem::swap(&mut self.v_prev, &mut self.v0);
        self.h_prev = self.h_try;
        self.history = true;
        self.x0.clear();
        self.x0.extend_from_slice(&self.x1);
        self.v0.clear();
        self.v0.extend_from_slice(self.newton.solution());
        std::mem::swap(&mut self.a0, &mut self.a1);
        self.start.set(state.t, &self.x0, &self.v0);
    }

    fn reject(&mut self) {
        self.has_end = false;
    }

    fn reset(&mut self) {
        self.start.clear();
        self.history = false;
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
