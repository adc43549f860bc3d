//! What the implicit schemes share: their Newton solver with its options, the velocity-stage
//! Newton problem, and the bookkeeping of free-DOF values between steps.

use super::damping_reference::DampingReference;
use super::energy_guard::{ResidualWork, StepEnergy};
use super::{FreeDofs, NewtonOptions, NewtonProblem, NewtonSolver};
use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::ode::SecondOrderSystem;
use crate::state::State;

/// Share of the local tolerance left to Newton's error: its tests are set to κ times the
/// error-control tolerances (CVODE uses 0.1 of its tolerance; a smaller share keeps Newton's
/// error out of the estimate at the price of an iteration now and then).
pub const NEWTON_SHARE: f64 = 0.05;

/// Relative reduction of the residual Newton must reach besides its absolute test (the update
/// test, tied to the tolerance, decides convergence).
const RESIDUAL_RTOL: f64 = 0.5;

/// Newton iterations per stage before the step is given up and retried smaller: a stage that
/// does not converge in this many is better solved with a smaller h (Hairer & Wanner's RADAU5
/// stops at 7).
const MAX_ITERATIONS: usize = 8;

/// The Newton options of an error-controlled implicit scheme, from `base`: modified Newton
/// (the factorization is reused across stages, iterations and steps while the contraction
/// stays ≤ 0.5 and h changes by at most 30 %, [`NewtonOptions::reuse_step_ratio`]), and
/// convergence tests at [`NEWTON_SHARE`] of the tolerances: the residual and the estimated
/// velocity error below κ·(atol_v + rtol·‖v‖) in m/s (mass-weighted RMS), which bounds the
/// velocity correction Newton leaves since ‖A⁻¹g‖_M ≤ ‖M⁻¹g‖_M when K and D are negative
/// semi-definite.
pub fn adaptive_newton_options(options: &AdaptiveOptions, base: NewtonOptions) -> NewtonOptions {
    let atol_v = options.velocity_atol();
    NewtonOptions {
        residual_atol: NEWTON_SHARE * atol_v,
        residual_rtol: RESIDUAL_RTOL,
        update_atol: NEWTON_SHARE * atol_v,
        update_rtol: NEWTON_SHARE * options.rtol,
        max_iterations: MAX_ITERATIONS,
        modified_newton: true,
        reuse_step_ratio: 0.3,
        adaptive_halving: false,
        ..base
    }
}

/// The Newton solver of an implicit scheme and the options it was given (the base that error
/// control adapts, see [`adaptive_newton_options`]).
#[derive(Default)]
pub(crate) struct ImplicitSolver {
    pub(crate) newton: NewtonSolver,
    base: NewtonOptions,
}

impl ImplicitSolver {
    pub(crate) fn new(options: NewtonOptions) -> Self {
        Self { newton: NewtonSolver::new(options), base: options }
    }

    /// Replaces the options, also as the base of error control (drops the factorization).
    pub(crate) fn set_options(&mut self, options: NewtonOptions) {
        self.base = options;
        self.newton.set_options(options);
    }

    /// Ties Newton's tolerances to those of an error-controlled run.
    pub(crate) fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        self.newton.set_options(adaptive_newton_options(options, self.base));
    }

    /// Halvings a failed fixed step may take ([`crate::integrator::Scheme::halving`]).
    pub(crate) fn halving(&self) -> Option<usize> {
        self.newton.options().halvings()
    }
}

/// The Newton problem of a stage whose positions follow its velocities as x = x̂ + c·v, with
/// residual g(v) = M(v − v̂) − c·f(x, v, t_eval), hence A = M − c·D − c²·K: backward Euler
/// (c = h), BDF2 (c = γh) and ESDIRK stages (c = γh), of a step from `t` of size `h`.
pub(crate) fn velocity_stage<'a>(
    t: f64,
    h: f64,
    t_eval: f64,
    x_hat: &'a [f64],
    c: f64,
    v_hat: &'a [f64],
) -> NewtonProblem<'a> {
    NewtonProblem {
        t0: t,
        t_end: t + h,
        t_eval,
        x_hat,
        x_scale: c,
        v_hat: None,
        v_scale: 1.0,
        v_base: v_hat,
        force_scale: c,
        single_iteration: false,
    }
}

/// The energy guard of a budgeted (quasi-Newton) step of backward Euler or BDF2: such a step
/// is not converged by construction, so it must not create energy — backward Euler's balance
/// ([`StepEnergy`], the check of linearized backward Euler; [`BudgetGuard::check`]), or for
/// BDF2 the work of the residual it leaves in BDF2's balance ([`ResidualWork`];
/// [`BudgetGuard::check_work`]). Empty when the step runs Newton.
pub(crate) struct BudgetGuard(Option<StepEnergy>);

impl BudgetGuard {
    /// Measures the start of the step from `state` when `newton` will run the budgeted mode.
    pub(crate) fn start<const D: usize>(newton: &NewtonSolver, model: &mut Model<D>, state: &State<D>) -> Self {
        let budgeted = newton.is_budgeted(model);
        Self(budgeted.then(|| StepEnergy::start(model, state.t, state.positions_flat(), state.velocities_flat())))
    }

    /// Checks the candidate end already written into `state` (step of size `h` from
    /// `state.t`); on failure writes the free start values `(x0, v0)` back, so that the state
    /// is as before the step, and returns [`StepError::EnergyRise`].
    pub(crate) fn check<const D: usize>(
        &self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        start: (&FreeDofs, &[f64], &[f64]),
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.check_rise(model, state, h, None, start, stats)
    }

    /// Solves `problem` from `guess` ([`NewtonSolver::solve_step`], the dampers frozen at x̄
    /// by `reference` when `freeze`), then `check`s the result — `check` writes the end into
    /// `state` and returns this guard's verdict. A refusal the guard may answer
    /// ([`BudgetGuard::may_extend`]) continues the budgeted solve for another budget
    /// ([`NewtonSolver::resume_step`]) and checks again. A failed solve is the outer error;
    /// the last verdict is the inner result (the state as before the step when it is an error).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve_checked<const D: usize>(
        &self,
        reference: &mut DampingReference,
        (freeze, x_ref): (bool, impl Fn(usize) -> f64 + Copy),
        newton: &mut NewtonSolver,
        model: &mut Model<D>,
        state: &mut State<D>,
        problem: &NewtonProblem<'_>,
        guess: &[f64],
        stats: &mut StepStats,
        mut check: impl FnMut(&NewtonSolver, &mut Model<D>, &mut State<D>, &mut StepStats) -> Result<(), StepError>,
    ) -> Result<Result<(), StepError>, StepError> {
        reference.solve(NewtonSolver::solve_step, freeze, x_ref, newton, model, state, problem, guess, stats)?;
        let mut extensions = 0;
        loop {
            let refusal = match check(newton, model, state, stats) {
                Err(refusal) if self.may_extend(&refusal, &mut extensions, newton.options()) => refusal,
                checked => return Ok(checked),
            };
            let resume = NewtonSolver::resume_step;
            if !reference.solve(resume, freeze, x_ref, newton, model, state, problem, guess, stats)? {
                return Ok(Err(refusal));
            }
            stats.budget_extensions += 1;
        }
    }

    /// True when `refusal` (a check's error) may be answered by continuing the budgeted solve
    /// for another budget ([`NewtonOptions::budget_extensions`]), counting it in `extensions`.
    pub(crate) fn may_extend(&self, refusal: &StepError, extensions: &mut usize, options: &NewtonOptions) -> bool {
        let extend =
            self.is_on() && matches!(refusal, StepError::EnergyRise { .. }) && *extensions < options.budget_extensions;
        *extensions += usize::from(extend);
        extend
    }

    /// True when the step runs the budgeted mode (the guard will check it).
    pub(crate) fn is_on(&self) -> bool {
        self.0.is_some()
    }

    /// As [`BudgetGuard::check`], but the rise counted is `work`, the residual's work W in
    /// BDF2's balance ([`ResidualWork`]), against the same tolerance.
    pub(crate) fn check_work<const D: usize>(
        &self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        work: f64,
        start: (&FreeDofs, &[f64], &[f64]),
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.check_rise(model, state, h, Some(work), start, stats)
    }

    /// The check of [`BudgetGuard::check`] (`work` = None: backward Euler's balance) and of
    /// [`BudgetGuard::check_work`].
    fn check_rise<const D: usize>(
        &self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        work: Option<f64>,
        (dofs, x0, v0): (&FreeDofs, &[f64], &[f64]),
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        match self.0 {
            Some(energy) => check_step_end(energy, model, state, h, work, (dofs, x0, v0), stats),
            None => Ok(()),
        }
    }
}

/// Ends a step whose result the state holds (positions and velocities at t + h, `state.t` still
/// t) and checks it: K₁, U₁ and the step's dissipation and external work ([`StepEnergy::finish`],
/// one force evaluation when the power is not zero), then the energy balance ([`StepEnergy::check`])
/// or, with `work`, the residual's work ([`ResidualWork`]). A refused step is undone, the free
/// DOFs set back to `start` = (dofs, x₀, v₀), so that a halving retries from the step's start.
pub(crate) fn check_step_end<const D: usize>(
    mut energy: StepEnergy,
    model: &mut Model<D>,
    state: &mut State<D>,
    h: f64,
    work: Option<f64>,
    (dofs, x0, v0): (&FreeDofs, &[f64], &[f64]),
    stats: &mut StepStats,
) -> Result<(), StepError> {
    if !model.power_is_zero() {
        stats.force_evaluations += 1;
    }
    let t = state.t;
    energy.finish(model, h, t + h, state.positions_flat(), state.velocities_flat());
    let checked = match work {
        None => energy.check(t, h),
        Some(work) => ResidualWork { energy, work }.check(t, h),
    };
    if checked.is_err() {
        write_end(state, dofs, x0, v0);
    }
    checked
}

/// Work vectors over the free DOFs, sized on use.
pub(crate) fn fit<'a>(n: usize, bufs: impl IntoIterator<Item = &'a mut Vec<f64>>) {
    for b in bufs {
        if b.len() != n {
            b.resize(n, 0.0);
        }
    }
}

/// Accelerations M⁻¹f of the free DOFs at (t, state) into `out` (one force evaluation);
/// `full` is a work vector of length D·n.
pub(crate) fn free_accelerations<const D: usize>(
    model: &mut Model<D>,
    state: &State<D>,
    dofs: &FreeDofs,
    full: &mut Vec<f64>,
    out: &mut [f64],
) {
    full.resize(state.positions_flat().len(), 0.0);
    model.eval_accelerations(state.t, state.positions_flat(), state.velocities_flat(), full);
    dofs.gather(full, out);
}

/// Writes the free end values into `state`.
pub(crate) fn write_end<const D: usize>(state: &mut State<D>, dofs: &FreeDofs, x1: &[f64], v1: &[f64]) {
    let (x, v) = state.split_mut();
    dofs.scatter(x1, x);
    dofs.scatter(v1, v);
}

/// Writes the free parts (e_x, e_v) of an error estimate into the full-layout `error`
/// (positions then velocities; the other entries stay zero).
pub(crate) fn write_estimate(dofs: &FreeDofs, e_x: &[f64], e_v: &[f64], error: &mut [f64]) {
    let half = error.len() / 2;
    let (ex, ev) = error.split_at_mut(half);
    dofs.scatter(e_x, ex);
    dofs.scatter(e_v, ev);
}

/// y' = F(t₁, y₁) in the full layout at the candidate end `state` (time `t1`), from the free
/// accelerations `a1`: ẋ from the model (free: v; kinematic: the path's velocity; pinned: 0),
/// v̇ = a1 on free DOFs and 0 elsewhere.
pub(crate) fn end_derivative<const D: usize>(
    model: &mut Model<D>,
    state: &State<D>,
    t1: f64,
    dofs: &FreeDofs,
    a1: &[f64],
    out: &mut Vec<f64>,
) {
    let half = state.positions_flat().len();
    out.clear();
    out.resize(2 * half, 0.0);
    let (xdot, vdot) = out.split_at_mut(half);
    model.position_rate(t1, state.velocities_flat(), xdot);
    dofs.scatter(a1, vdot);
}

/// Where the last accepted step of a scheme ended (free DOFs), so that an attempt can tell
/// whether it continues it — and may use what was computed there (the acceleration, multistep
/// history) — or starts afresh (the state was edited, or a step failed and was restored).
/// Times are compared exactly: every driver hands the accepted end time to
/// [`crate::integrator::Scheme::accept`] and starts the next attempt from it.
#[derive(Clone, Debug, Default)]
pub(crate) struct StartPoint {
    valid: bool,
    t: f64,
    x: Vec<f64>,
    v: Vec<f64>,
}

impl StartPoint {
    pub(crate) fn holds(&self, t: f64, x: &[f64], v: &[f64]) -> bool {
        self.valid && self.t == t && self.x == x && self.v == v
    }

    pub(crate) fn set(&mut self, t: f64, x: &[f64], v: &[f64]) {
        self.valid = true;
        self.t = t;
        self.x.clear();
        self.x.extend_from_slice(x);
        self.v.clear();
        self.v.extend_from_slice(v);
    }

    pub(crate) fn clear(&mut self) {
        self.valid = false;
    }

    /// Copies `other` into these buffers (no allocation once they are sized).
    pub(crate) fn copy_from(&mut self, other: &StartPoint) {
        self.set(other.t, &other.x, &other.v);
        self.valid = other.valid;
    }
}
