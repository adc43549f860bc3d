use super::common::{
    end_derivative, fit, free_accelerations, velocity_stage, write_end, write_estimate, BudgetGuard, ImplicitSolver,
    StartPoint,
};
use super::damping_reference::DampingReference;
use super::{NewtonOptions, NewtonSolver, Predictor};
use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::{
    Implicitness, Scheme, SchemeInfo, SchemeType, Stability, StabilityModel, StepError, StepStats,
};
use crate::model::Model;
use crate::state::State;

/// Backward (implicit) Euler: v₁ = v₀ + h·M⁻¹f(x₁, v₁, t₀ + h), x₁ = x₀ + h·v₁, solved by
/// Newton on v₁ with A = M − h·D − h²·K.
///
/// Order 1; A- and L-stable (R(z) = 1/(1 − z) → 0 as z → −∞), so stiff springs are damped
/// rather than resolved: on x'' = −ω²x the energy shrinks by exactly 1/(1 + h²ω²) per step.
/// For a variational scene the step minimises the incremental potential
/// ½‖v − v₀‖²_M + U(x₀ + h·v) + h·R(v) (Gast et al. 2015), which the line search uses
/// (Hairer & Wanner, *Solving ODEs II*, §IV.3). A fixed step freezes the direction of
/// [`crate::force::DampingJacobian::Frozen`] spring dampers at x̄ = x₀ (first order kept), which
/// makes that potential exact and its Hessian symmetric.
///
/// **Error estimate** (for error control): the local error is −(h²/2)·y'' + O(h³); the
/// difference to the trapezoidal rule estimates it, e = (h/2)·(F(y₁) − F(y₀)), i.e.
/// e_x = (h/2)(v₁ − v₀), e_v = (h/2)(a₁ − a₀), with a₁ = (v₁ − v₀)/h (the converged step's own
/// acceleration) and a₀ the acceleration at the start (carried over from the previous step,
/// else one force evaluation). The estimate is O(h²): the controller's order is k = 2. A fixed
/// step computes no estimate.
///
/// With [`NewtonOptions::solver`] = [`super::NonlinearSolverKind::QuasiNewton`] (the budgeted
/// mode) the step is solved by L-BFGS within an iteration budget instead and checked by the
/// energy guard ([`super::StepEnergy`], as [`super::LinearizedBackwardEuler`]): a step that
/// creates energy is halved when [`NewtonOptions::adaptive_halving`] is on, else fails with
/// [`StepError::EnergyRise`], the state as before the step.
///
/// ```
/// use stiff::prelude::*;
/// // x'' = −x: the energy shrinks by exactly 1/(1 + h²) per step, so a step of hω = 10⁴
/// // leaves 10⁻⁸ of it (L-stability: stiff modes are damped, not resolved).
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let mut be = BackwardEuler::default();
/// for h in [0.5, 1e4] {
///     let e0 = sys.energy().mechanical();
///     sys.step(&mut be, h).unwrap();
///     let factor = sys.energy().mechanical() / e0;
///     assert!((factor - 1.0 / (1.0 + h * h)).abs() < 1e-9 * factor);
/// }
/// ```
pub struct BackwardEuler {
    solver: ImplicitSolver,
    x0: Vec<f64>,
    v0: Vec<f64>,
    a0: Vec<f64>,
    x1: Vec<f64>,
    a1: Vec<f64>,
    e_x: Vec<f64>,
    e_v: Vec<f64>,
    full: Vec<f64>,
    /// Where `a0` is the acceleration (valid only there).
    start: StartPoint,
    /// The last attempt succeeded with free DOFs: `x1`, `a1` and the solution are its end.
    attempted: bool,
    end: Vec<f64>,
    has_end: bool,
    predictor: Predictor,
    /// The end of the last accepted step and its mean acceleration (v₁ − v₀)/h, for the
    /// extrapolating predictor.
    previous: StartPoint,
    a_previous: Vec<f64>,
    guess: Vec<f64>,
    /// Where fixed steps freeze the spring dampers' direction (x̄ = x_n).
    reference: DampingReference,
}

impl Default for BackwardEuler {
    fn default() -> Self {
        Self::new(NewtonOptions::default())
    }
}

impl BackwardEuler {
    /// The integrator with the given Newton options (the base of error control's, see
    /// [`super::adaptive_newton_options`]).
    pub fn new(options: NewtonOptions) -> Self {
        Self {
            solver: ImplicitSolver::new(options),
            x0: Vec::new(),
            v0: Vec::new(),
            a0: Vec::new(),
            x1: Vec::new(),
            a1: Vec::new(),
            e_x: Vec::new(),
            e_v: Vec::new(),
            full: Vec::new(),
            start: StartPoint::default(),
            attempted: false,
            end: Vec::new(),
            has_end: false,
            predictor: Predictor::Start,
            previous: StartPoint::default(),
            a_previous: Vec::new(),
            guess: Vec::new(),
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

    /// The integrator with Newton's initial guess given by `predictor` (see [`Predictor`]).
    pub fn with_predictor(mut self, predictor: Predictor) -> Self {
        self.predictor = predictor;
        self
    }

    /// Newton's initial guess.
    pub fn predictor(&self) -> Predictor {
        self.predictor
    }

    /// Sets Newton's initial guess for the next steps.
    pub fn set_predictor(&mut self, predictor: Predictor) {
        self.predictor = predictor;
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
}

impl SchemeType for BackwardEuler {
    const INFO: SchemeInfo = SchemeInfo {
        name: "backward-euler",
        order: 1,
        estimate_order: Some(2),
        implicitness: Implicitness::Implicit,
        stability: Stability::LStable,
        linear_model: Some(StabilityModel::Rational { numerator: &[1.0], denominator: &[1.0, -1.0] }),
        made_for_error_control: false,
    };
    fn with_options(newton: NewtonOptions) -> Self {
        Self::new(newton)
    }
}

impl<const D: usize> Scheme<D> for BackwardEuler {
    fn info(&self) -> SchemeInfo {
        Self::INFO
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
        let t = state.t;
        let newton = &mut self.solver.newton;
        let n = newton.prepare(model, state).len();
        if n == 0 {
            return Ok(());
        }
        fit(n, [&mut self.x0, &mut self.v0, &mut self.a0, &mut self.x1, &mut self.a1, &mut self.e_x, &mut self.e_v]);
        let dofs = newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        let estimate = error.is_some();
        if estimate && !self.start.holds(t, &self.x0, &self.v0) {
            free_accelerations(model, state, dofs, &mut self.full, &mut self.a0);
            stats.force_evaluations += 1;
            self.start.set(t, &self.x0, &self.v0);
        }
        let problem = velocity_stage(t, h, t + h, &self.x0, h, &self.v0);
        let guess = match self.predictor {
            Predictor::Extrapolate { theta } if self.previous.holds(t, &self.x0, &self.v0) => {
                fit(n, [&mut self.guess]);
                let theta = theta.clamp(0.0, 1.0);
                for k in 0..n {
                    self.guess[k] = self.v0[k] + theta * h * self.a_previous[k];
                }
                &self.guess
            }
            _ => &self.v0,
        };
        let guard = BudgetGuard::start(newton, model, state);
        // Fixed steps freeze the dampers along d̂(x_n) (`DampingJacobian::Frozen`): an O(h)
        // direction error, which keeps order 1; error-controlled ones see the true force.
        let (x0, v0, x1, a1) = (&self.x0, &self.v0, &mut self.x1, &mut self.a1);
        let frozen_at = (error.is_none(), |k: usize| x0[k]);
        let end = |newton: &NewtonSolver, model: &mut Model<D>, state: &mut State<D>, stats: &mut StepStats| {
            let v1 = newton.solution();
            for k in 0..n {
                x1[k] = x0[k] + h * v1[k];
                a1[k] = (v1[k] - v0[k]) / h;
            }
            let dofs = newton.dofs();
            write_end(state, dofs, x1, v1);
            guard.check(model, state, h, (dofs, x0, v0), stats)
        };
        guard.solve_checked(&mut self.reference, frozen_at, newton, model, state, &problem, guess, stats, end)??;
        let v1 = newton.solution();
        let dofs = newton.dofs();
        if let Some(error) = error {
            for k in 0..n {
                self.e_x[k] = 0.5 * h * (v1[k] - self.v0[k]);
                self.e_v[k] = 0.5 * h * (self.a1[k] - self.a0[k]);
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
        self.start.set(state.t, &self.x1, self.solver.newton.solution());
        if self.predictor != Predictor::Start {
            self.previous.set(state.t, &self.x1, self.solver.newton.solution());
            self.a_previous.clear();
            self.a_previous.extend_from_slice(&self.a1);
        }
        std::mem::swap(&mut self.a0, &mut self.a1);
        self.attempted = false;
    }

    fn reject(&mut self) {
        self.has_end = false;
        self.attempted = false;
    }

    fn reset(&mut self) {
        self.start.clear();
        self.previous.clear();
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
}
