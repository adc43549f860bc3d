use super::common::{fit, write_end, ImplicitSolver};
use super::damping_reference::DampingReference;
use super::{NewtonOptions, NewtonProblem, NewtonSolver};
use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::{
    Implicitness, Scheme, SchemeInfo, SchemeType, Stability, StabilityModel, StepError, StepStats,
};
use crate::model::Model;
use crate::state::State;

/// Implicit midpoint: y₁ = y₀ + h·F((y₀ + y₁)/2, t₀ + h/2) on y = (x, v), solved by Newton on
/// v₁ with A = M − (h/2)·D − (h²/4)·K.
///
/// Order 2, symplectic and symmetric; A-stable with |R(iθ)| = 1 and R(z) → −1 as z → −∞
/// (stiff modes are not damped: they flip sign each step). It conserves quadratic
/// invariants, so the energy of a linear spring system is conserved exactly (to round-off)
/// at any h, with phase error 2·arctan(hω/2) per step (Hairer, Lubich & Wanner, GNI §IV.2).
///
/// As a Newton problem in v₁: v_m = (v₀ + v₁)/2, x_m = x₀ + (h/2)·v_m,
/// g(v₁) = M(v₁ − v₀) − h·f(x_m, v_m, t₀ + h/2). A step freezes the direction of
/// [`crate::force::DampingJacobian::Frozen`] spring dampers at x̄ = x₀ + (h/2)·v₀ (an O(h²)
/// error in the midpoint's direction: order 2 kept, but a damped step is then no longer
/// exactly symmetric). Error control estimates its error by step
/// doubling ([`crate::integrator::adaptive::StepDoubling`]).
///
/// ```
/// use stiff::prelude::*;
/// // x'' = −x: the energy is conserved at any step size.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let e0 = sys.energy().mechanical();
/// let mut midpoint = ImplicitMidpoint::default();
/// for _ in 0..100 {
///     sys.step(&mut midpoint, 3.0).unwrap();
/// }
/// assert!((sys.energy().mechanical() - e0).abs() < 1e-12);
/// ```
pub struct ImplicitMidpoint {
    solver: ImplicitSolver,
    x0: Vec<f64>,
    v0: Vec<f64>,
    x_hat: Vec<f64>,
    v_hat: Vec<f64>,
    x1: Vec<f64>,
    /// Where fixed steps freeze the spring dampers' direction (x̄ = x_n + (h/2)·v_n).
    reference: DampingReference,
}

impl Default for ImplicitMidpoint {
    fn default() -> Self {
        Self::new(NewtonOptions::default())
    }
}

impl ImplicitMidpoint {
    /// The integrator with the given Newton options.
    pub fn new(options: NewtonOptions) -> Self {
        Self {
            solver: ImplicitSolver::new(options),
            x0: Vec::new(),
            v0: Vec::new(),
            x_hat: Vec::new(),
            v_hat: Vec::new(),
            x1: Vec::new(),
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
}

impl SchemeType for ImplicitMidpoint {
    const INFO: SchemeInfo = SchemeInfo {
        name: "implicit-midpoint",
        order: 2,
        estimate_order: None,
        implicitness: Implicitness::Implicit,
        stability: Stability::AStable,
        linear_model: Some(StabilityModel::Rational { numerator: &[1.0, 0.5], denominator: &[1.0, -0.5] }),
        made_for_error_control: false,
    };
    fn with_options(newton: NewtonOptions) -> Self {
        Self::new(newton)
    }
}

impl<const D: usize> Scheme<D> for ImplicitMidpoint {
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
        _error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t = state.t;
        let newton = &mut self.solver.newton;
        let n = newton.prepare(model, state).len();
        if n == 0 {
            return Ok(());
        }
        fit(n, [&mut self.x0, &mut self.v0, &mut self.x_hat, &mut self.v_hat, &mut self.x1]);
        let dofs = newton.dofs();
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
        // Fixed steps freeze the dampers along d̂(x₀ + (h/2)·v₀) (`DampingJacobian::Frozen`): an
        // O(h²) error in the midpoint's direction, which keeps order 2.
        let (x0, v0) = (&self.x0, &self.v0);
        let freeze = _error.is_none();
        let x_ref = |k: usize| x0[k] + 0.5 * h * v0[k];
        self.reference.solve(NewtonSolver::solve, freeze, x_ref, newton, model, state, &problem, &self.v0, stats)?;
        let v1 = newton.solution();
        for k in 0..n {
            self.x1[k] = self.x0[k] + 0.5 * h * (self.v0[k] + v1[k]);
        }
        write_end(state, newton.dofs(), &self.x1, v1);
        Ok(())
    }

    fn reset(&mut self) {
        self.solver.newton.reset();
    }

    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        self.solver.set_tolerances(options);
    }

    fn halving(&self) -> Option<usize> {
        self.solver.halving()
    }
}
