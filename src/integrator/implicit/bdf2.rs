use super::common::{
    end_derivative, fit, free_accelerations, velocity_stage, write_end, write_estimate, BudgetGuard, ImplicitSolver,
    StartPoint,
};
use super::damping_reference::DampingReference;
use super::{NewtonOptions, NewtonSolver, ResidualWork};
use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::{
    Implicitness, Scheme, SchemeInfo, SchemeType, Stability, StabilityModel, StepError, StepStats,
};
use crate::model::Model;
use crate::state::State;

/// Largest step ratio ω = h_n/h_{n−1} allowed under error control: variable-step BDF2 is
/// zero-stable for ω < 1 + √2 (Grigorieff 1983; Hairer, Nørsett & Wanner, *Solving ODEs I*,
/// §III.5).
pub const MAX_RATIO: f64 = 2.0;

/// y_{n−1} and the step that led from it to y_n (free DOFs).
#[derive(Clone, Debug, Default)]
struct History {
    valid: bool,
    x_prev: Vec<f64>,
    v_prev: Vec<f64>,
    h_prev: f64,
}

impl History {
    fn copy_from(&mut self, o: &History) {
        self.valid = o.valid;
        self.h_prev = o.h_prev;
        for (dst, src) in [(&mut self.x_prev, &o.x_prev), (&mut self.v_prev, &o.v_prev)] {
            dst.clear();
            dst.extend_from_slice(src);
        }
    }
}

/// What a failed halved fixed step must be able to undo.
#[derive(Clone, Debug, Default)]
struct Saved {
    history: History,
    start: StartPoint,
    a0: Vec<f64>,
}

/// Variable-step BDF2: y_{n+1} = a₀·y_n + a₁·y_{n−1} + γ·h_n·F(y_{n+1}) with ω = h_n/h_{n−1},
/// γ = (1+ω)/(1+2ω), a₀ = (1+ω)²/(1+2ω), a₁ = −ω²/(1+2ω), applied to x and v and solved by
/// Newton on v_{n+1}: x_{n+1} = x̄ + γh·v_{n+1}, g = M(v_{n+1} − v̄) − γh·f(x_{n+1}, v_{n+1}),
/// A = M − γh·D − γ²h²·K (Hairer & Wanner, *Solving ODEs II*, §III.5).
///
/// Order 2; A- and L-stable (for constant h; zero-stable for ω < 1 + √2). Started by one
/// backward-Euler step, and restarted that way whenever the state it starts from is not exactly
/// where its last accepted step ended (after [`Scheme::reset`], a topology change, a failed
/// step, or a state edited between steps). Dissipative: on x'' = −ω²x the energy ratio per step
/// tends to the dominant |ξ|² of (3/2 − z)ξ² − 2ξ + 1/2 = 0, z = ±ihω (docs/oracles.md).
///
/// Newton starts from the predictor: the quadratic through y_{n−1}, y_n with slope F_n at t_n,
/// p = y_n + h·F_n + ω²·(y_{n−1} − y_n + h_{n−1}·F_n), with F_n = (v_n, a_n) and
/// a_n = (v_n − v̄)/(γh) from the step that produced y_n (no extra evaluation). A fixed step
/// freezes the direction of [`crate::force::DampingJacobian::Frozen`] spring dampers at the
/// extrapolated x̄ = x_n + ω(x_n − x_{n−1}) (order 2 kept).
///
/// **Error estimate** (Milne): the corrector's local error is −h³·(1+ω)²/(6ω(1+2ω))·y'''
/// and the predictor's h³(1+ω)/(6ω)·y''', so y₁ − p = h³(1+ω)(2+3ω)/(6ω(1+2ω))·y''' and
/// e = (1+ω)/(2+3ω)·(y₁ − p) (2/5 at ω = 1) estimates the local error, of order k = 3. The
/// backward-Euler start uses its own estimate (h/2)(F₁ − F₀). Error control caps the step
/// ratio at [`MAX_RATIO`]. A fixed step computes no estimate.
///
/// With [`NewtonOptions::solver`] = [`super::NonlinearSolverKind::QuasiNewton`] (the budgeted
/// mode) the step is solved by L-BFGS within an iteration budget and checked by the energy
/// guard: the work W = v₊ᵀg/γ that the residual g it leaves does in BDF2's own energy balance
/// ([`super::ResidualWork`], with its G-norm identity) may not exceed the tolerance of
/// [`super::StepEnergy`] (one more force evaluation per step); a refused step is halved or
/// fails with [`StepError::EnergyRise`] (`after` = K₀ + U₀ + W) as [`super::BackwardEuler`]'s.
///
/// ```
/// use stiff::prelude::*;
/// // x'' = −x at hω = 0.5: after the start, the energy ratio per step approaches the
/// // dominant root's |ξ|² = 0.980895 (docs/oracles.md, 6 digits; the parasitic root has died out).
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let mut bdf2 = Bdf2::default();
/// let mut ratio = 0.0;
/// for _ in 0..200 {
///     let e0 = sys.energy().mechanical();
///     sys.step(&mut bdf2, 0.5).unwrap();
///     ratio = sys.energy().mechanical() / e0;
/// }
/// assert!((ratio - 0.980895).abs() < 1e-6);
/// ```
pub struct Bdf2 {
    solver: ImplicitSolver,
    history: History,
    /// y_n, a_n; `start` says where they hold.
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
    /// The last attempt succeeded with free DOFs.
    attempted: bool,
    end: Vec<f64>,
    has_end: bool,
    saved: Saved,
    /// Where fixed steps freeze the spring dampers' direction (x̄ = x_n + ω(x_n − x_{n−1})).
    reference: DampingReference,
}

impl Default for Bdf2 {
    fn default() -> Self {
        Self::new(NewtonOptions::default())
    }
}

impl Bdf2 {
    /// The integrator with the given Newton options (the base of error control's, see
    /// [`super::adaptive_newton_options`]).
    pub fn new(options: NewtonOptions) -> Self {
        Self {
            solver: ImplicitSolver::new(options),
            history: History::default(),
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
            attempted: false,
            end: Vec::new(),
            has_end: false,
            saved: Saved::default(),
            reference: DampingReference::default(),
        }
    }

    /// Whether fixed steps freeze the direction of [`crate::force::DampingJacobian::Frozen`]
    /// spring dampers (default true). Off, every step sees the exact force
    /// ([`crate::gradient`] differentiates either: `GradientRun::frozen_damping`).
    pub fn with_frozen_damping(mut self, on: bool) -> Self {
        self.reference.enabled = on;
        self
    }

    /// The Newton options.
    pub fn options(&self) -> &NewtonOptions {
        self.solver.newton.options()
    }

    /// Replaces the Newton options (drops the held factorization).
    pub fn set_options(&mut self, options: NewtonOptions) {
        self.solver.set_options(options);
    }

    /// The Newton solver (last system matrix, factor diagnostics).
    pub fn newton(&self) -> &NewtonSolver {
        &self.solver.newton
    }

    /// Seeds the history with y_{n−1} = (x_prev, v_prev) (free DOFs, [`crate::state::DofMap`]
    /// order) one step `h_prev` before the state the next attempt starts from, e.g. from a known
    /// solution; that attempt then takes a BDF2 step instead of the backward-Euler start (one
    /// force evaluation, for a_n).
    pub fn seed_history<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &State<D>,
        h_prev: f64,
        x_prev: &[f64],
        v_prev: &[f64],
    ) {
        let newton = &mut self.solver.newton;
        let n = newton.prepare(model, state).len();
        fit(n, [&mut self.x0, &mut self.v0, &mut self.a0]);
        let dofs = newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        free_accelerations(model, state, dofs, &mut self.full, &mut self.a0);
        self.start.set(state.t, &self.x0, &self.v0);
        let h = &mut self.history;
        h.x_prev.clear();
        h.x_prev.extend_from_slice(x_prev);
        h.v_prev.clear();
        h.v_prev.extend_from_slice(v_prev);
        h.h_prev = h_prev;
        h.valid = true;
    }
}

impl SchemeType for Bdf2 {
    const INFO: SchemeInfo = SchemeInfo {
        name: "bdf2",
        order: 2,
        estimate_order: Some(3),
        implicitness: Implicitness::Implicit,
        stability: Stability::LStable,
        // (3/2)ξ² − 2ξ + 1/2 = z·ξ².
        linear_model: Some(StabilityModel::TwoStep { alpha: [0.5, -2.0, 1.5], beta: [0.0, 0.0, 1.0] }),
        made_for_error_control: false,
    };
    fn with_options(newton: NewtonOptions) -> Self {
        Self::new(newton)
    }
}

impl<const D: usize> Scheme<D> for Bdf2 {
    fn info(&self) -> SchemeInfo {
        Self::INFO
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
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.has_end = false;
        self.attempted = false;
        self.h_try = h;
        let t = state.t;
        let newton = &mut self.solver.newton;
        let n = newton.prepare(model, state).len();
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
        let dofs = newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        if !self.start.holds(t, &self.x0, &self.v0) {
            self.history.valid = false;
            self.start.clear();
            // a₀ serves only the backward-Euler start's estimate.
            if error.is_some() {
                free_accelerations(model, state, dofs, &mut self.full, &mut self.a0);
                stats.force_evaluations += 1;
                self.start.set(t, &self.x0, &self.v0);
            }
        }
        let mut with_history = self.history.valid && self.history.x_prev.len() == n;
        let w = loop {
            let hist = &self.history;
            // Backward Euler (start) or BDF2 as x = x̄ + c·v, g = M(v − v̄) − c·f.
            let (c, w) = if with_history {
                let w = h / hist.h_prev;
                let (a0c, a1c) = ((1.0 + w) * (1.0 + w) / (1.0 + 2.0 * w), -w * w / (1.0 + 2.0 * w));
                let w2 = w * w;
                for k in 0..n {
                    self.x_bar[k] = a0c * self.x0[k] + a1c * hist.x_prev[k];
                    self.v_bar[k] = a0c * self.v0[k] + a1c * hist.v_prev[k];
                    // The predictor's velocities (its positions are formed after the solve).
                    self.guess[k] =
                        self.v0[k] + h * self.a0[k] + w2 * (hist.v_prev[k] - self.v0[k] + hist.h_prev * self.a0[k]);
                }
                ((1.0 + w) / (1.0 + 2.0 * w) * h, w)
            } else {
                self.x_bar.copy_from_slice(&self.x0);
                self.v_bar.copy_from_slice(&self.v0);
                self.guess.copy_from_slice(&self.v0);
                (h, 0.0)
            };
            let problem = velocity_stage(t, h, t + h, &self.x_bar, c, &self.v_bar);
            let guard = BudgetGuard::start(newton, model, state);
            // Fixed steps freeze the dampers along d̂(x̄), x̄ = x_n + ω(x_n − x_{n−1}) (= 2x_n − x_{n−1}
            // at constant step; x_n for the backward-Euler start): an O(h²) error in the end point's
            // direction, which keeps order 2 (`DampingJacobian::Frozen`).
            let (x0, x_prev) = (&self.x0, &hist.x_prev);
            let x_ref = |k: usize| if with_history { x0[k] + w * (x0[k] - x_prev[k]) } else { x0[k] };
            let freeze = error.is_none();
            let enabled = self.reference.enabled;
            let (v0, x_bar, v_bar) = (&self.v0, &self.x_bar, &self.v_bar);
            let (x1, a1, full) = (&mut self.x1, &mut self.a1, &mut self.full);
            let end = |newton: &NewtonSolver, model: &mut Model<D>, state: &mut State<D>, stats: &mut StepStats| {
                let v1 = newton.solution();
                for k in 0..n {
                    x1[k] = x_bar[k] + c * v1[k];
                    a1[k] = (v1[k] - v_bar[k]) / c;
                }
                let dofs = newton.dofs();
                write_end(state, dofs, x1, v1);
                // The budget's residual g(v₊) = M(v₊ − v̄) − c·f(x₊, v₊) of the equation solved (the
                // dampers frozen again at x̄ when the solve froze them), and its work W = (h/c)·v₊ᵀg in
                // BDF2's balance (`ResidualWork`): one force evaluation.
                let mut work = 0.0;
                if guard.is_on() {
                    full.clear();
                    full.extend_from_slice(state.positions_flat());
                    let frozen = freeze && enabled && {
                        for k in 0..n {
                            full[dofs.full_indices()[k]] = x_ref(k);
                        }
                        model.freeze_damping_directions(t + h, Some(&full[..]))
                    };
                    model.eval_forces(t + h, state.positions_flat(), state.velocities_flat(), full);
                    stats.force_evaluations += 1;
                    if frozen {
                        model.freeze_damping_directions(t + h, None);
                    }
                    let idx = dofs.full_indices();
                    work = ResidualWork::work_of(dofs.masses(), v1, v_bar, |k| full[idx[k]], c, h / c);
                }
                guard.check_work(model, state, h, work, (dofs, x0, v0), stats)
            };
            let frozen_at = (freeze, x_ref);
            let guess = &self.guess;
            let checked = guard.solve_checked(
                &mut self.reference,
                frozen_at,
                newton,
                model,
                state,
                &problem,
                guess,
                stats,
                end,
            )?;
            match checked {
                // A refused BDF2 step is retried as backward Euler (BDF2's own start) before any
                // halving: its numerical dissipation absorbs what the budget's residual does (README,
                // the budgeted mode), at the price of first order for that step.
                Err(StepError::EnergyRise { .. }) if with_history && guard.is_on() => {
                    with_history = false;
                    stats.budget_restarts += 1;
                }
                checked => {
                    checked?;
                    break w;
                }
            }
        };
        let hist = &self.history;
        let v1 = newton.solution();
        let dofs = newton.dofs();
        if let Some(error) = error {
            if with_history {
                let (w2, factor) = (w * w, (1.0 + w) / (2.0 + 3.0 * w));
                for k in 0..n {
                    let px =
                        self.x0[k] + h * self.v0[k] + w2 * (hist.x_prev[k] - self.x0[k] + hist.h_prev * self.v0[k]);
                    self.e_x[k] = factor * (self.x1[k] - px);
                    self.e_v[k] = factor * (v1[k] - self.guess[k]);
                }
            } else {
                for k in 0..n {
                    self.e_x[k] = 0.5 * h * (v1[k] - self.v0[k]);
                    self.e_v[k] = 0.5 * h * (self.a1[k] - self.a0[k]);
                }
            }
            write_estimate(dofs, &self.e_x, &self.e_v, error);
            end_derivative(model, state, t + h, dofs, &self.a1, &mut self.end);
            self.has_end = true;
        }
        self.attempted = true;
        Ok(())
    }

    fn accept(&mut self, state: &State<D>) {
        if !self.attempted {
            return;
        }
        // y_{n−1} ← y_n, y_n ← y₁.
        let hist = &mut self.history;
        std::mem::swap(&mut hist.x_prev, &mut self.x0);
        std::mem::swap(&mut hist.v_prev, &mut self.v0);
        hist.h_prev = self.h_try;
        hist.valid = true;
        self.x0.clear();
        self.x0.extend_from_slice(&self.x1);
        self.v0.clear();
        self.v0.extend_from_slice(self.solver.newton.solution());
        std::mem::swap(&mut self.a0, &mut self.a1);
        self.start.set(state.t, &self.x0, &self.v0);
        self.attempted = false;
    }

    fn reject(&mut self) {
        self.has_end = false;
        self.attempted = false;
    }

    fn reset(&mut self) {
        self.start.clear();
        self.history.valid = false;
        self.has_end = false;
        self.attempted = false;
        self.solver.newton.reset();
    }

    fn end_derivative(&self) -> Option<&[f64]> {
        self.has_end.then_some(&self.end[..])
    }

    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        self.solver.set_tolerances(options);
    }

    fn halving(&self) -> Option<usize> {
        self.solver.halving()
    }

    fn save_history(&mut self) {
        self.saved.history.copy_from(&self.history);
        self.saved.start.copy_from(&self.start);
        self.saved.a0.clear();
        self.saved.a0.extend_from_slice(&self.a0);
    }

    fn restore_history(&mut self) {
        self.history.copy_from(&self.saved.history);
        self.start.copy_from(&self.saved.start);
        self.a0.clear();
        self.a0.extend_from_slice(&self.saved.a0);
        self.attempted = false;
    }
}
