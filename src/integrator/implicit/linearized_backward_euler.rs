use super::common::{check_step_end, fit, velocity_stage, write_end, ImplicitSolver};
use super::damping_reference::DampingReference;
use super::energy_guard::StepEnergy;
use super::{NewtonOptions, NewtonProblem, NewtonSolver};
use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::{
    Implicitness, Scheme, SchemeInfo, SchemeType, Stability, StabilityModel, StepError, StepStats,
};
use crate::model::Model;
use crate::state::State;

/// Linearized backward Euler (Baraff & Witkin 1998): exactly one Newton step of backward
/// Euler from v₀, (M − h·D − h²·K)·Δv = h·f(x₀ + h·v₀, v₀), v₁ = v₀ + Δv, x₁ = x₀ + h·v₁, with
/// K and D at (x₀ + h·v₀, v₀); no line search, no convergence test. (Baraff & Witkin
/// linearize at (x₀, v₀) instead, solving (M − h·D − h²·K)·Δv = h·(f₀ + h·K·v₀); the two
/// differ by O(h²) per step and agree on linear scenes.)
///
/// [`crate::force::DampingJacobian::Frozen`] spring dampers are frozen along d̂(x₀) for the
/// solve (an O(h) direction error: order 1 kept; the system becomes symmetric).
///
/// Order 1 and, on a linear scene, exactly backward Euler (one Newton step solves a linear
/// system), hence L-stable there. Linearly implicit: on nonlinear scenes it is stable in
/// practice but not energy-bounded in theory; its error against converged backward Euler is
/// O(h²) per step.
///
/// **Checked.** On nonlinear scenes the step is accepted only when (1) it does not raise the
/// incremental potential (Newton's single-step check, [`crate::nonlinear::STEP_CHECK_RTOL`]) and
/// (2) it does not create energy: the energy guard ([`StepEnergy`]) bounds the rise of
/// K + U + dissipated − external work over the step (dissipation and external work at the
/// step's end, backward Euler's quadrature) by [`super::ENERGY_GUARD_RTOL`] = 5 % of the energy
/// the step exchanged. A failing step is retried in halves when
/// [`NewtonOptions::adaptive_halving`] is on (each accepted sub-step checked on its own), else,
/// or when the halvings run out, it fails with [`StepError::EnergyRise`] (or
/// [`StepError::StepCheckFailed`]) naming t, h and the energies, the state as before the step.
/// The guard costs two potential evaluations and one power evaluation per step (counted in
/// `force_evaluations` when the power is not zero). On linear scenes the step is backward
/// Euler's exactly, and nothing is checked.
///
/// ```
/// use stiff::prelude::*;
/// // On a linear scene one step is backward Euler's: the energy of x'' = −x shrinks by
/// // exactly 1/(1 + h²), with one linear solve.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let (h, e0) = (0.5, sys.energy().mechanical());
/// let stats = sys.step(&mut LinearizedBackwardEuler::default(), h).unwrap();
/// assert_eq!(stats.newton_iterations, 1);
/// assert!((sys.energy().mechanical() / e0 - 1.0 / (1.0 + h * h)).abs() < 1e-12);
/// ```
pub struct LinearizedBackwardEuler {
    solver: ImplicitSolver,
    x0: Vec<f64>,
    v0: Vec<f64>,
    x1: Vec<f64>,
    /// Where the spring dampers' direction is frozen (x̄ = x_n).
    reference: DampingReference,
}

impl Default for LinearizedBackwardEuler {
    fn default() -> Self {
        Self::new(NewtonOptions::default())
    }
}

impl LinearizedBackwardEuler {
    /// The integrator with the given Newton options (only the linear solver and the step
    /// halving apply: there is no iteration to control).
    pub fn new(options: NewtonOptions) -> Self {
        Self {
            solver: ImplicitSolver::new(options),
            x0: Vec::new(),
            v0: Vec::new(),
            x1: Vec::new(),
            reference: DampingReference::default(),
        }
    }

    /// Whether fixed steps freeze the direction of [`crate::force::DampingJacobian::Frozen`]
    /// spring dampers (default true). Off, every step sees the exact
    /// force.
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

impl SchemeType for LinearizedBackwardEuler {
    const INFO: SchemeInfo = SchemeInfo {
        name: "linearized-backward-euler",
        order: 1,
        estimate_order: None,
        implicitness: Implicitness::LinearlyImplicit,
        stability: Stability::LStable,
        // A linearized backward-Euler step solves a linear problem exactly (docs/oracles.md).
        linear_model: Some(StabilityModel::Rational { numerator: &[1.0], denominator: &[1.0, -1.0] }),
        made_for_error_control: false,
    };
    fn with_options(newton: NewtonOptions) -> Self {
        Self::new(newton)
    }
}

impl<const D: usize> Scheme<D> for LinearizedBackwardEuler {
    fn info(&self) -> SchemeInfo {
        Self::INFO
    }

    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        _error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t = state.t;
        // One Newton step solves a linear scene exactly: the guard has nothing to catch there.
        let linear = model.properties().linear;
        let newton = &mut self.solver.newton;
        let n = newton.prepare(model, state).len();
        if n == 0 {
            return Ok(());
        }
        fit(n, [&mut self.x0, &mut self.v0, &mut self.x1]);
        let dofs = newton.dofs();
        dofs.gather(state.positions_flat(), &mut self.x0);
        dofs.gather(state.velocities_flat(), &mut self.v0);
        let energy = (!linear).then(|| StepEnergy::start(model, t, state.positions_flat(), state.velocities_flat()));
        let problem = NewtonProblem { single_iteration: true, ..velocity_stage(t, h, t + h, &self.x0, h, &self.v0) };
        // The dampers frozen along d̂(x_n) (`DampingJacobian::Frozen`): a symmetric system.
        let x0 = &self.x0;
        self.reference.solve(NewtonSolver::solve, true, |k| x0[k], newton, model, state, &problem, &self.v0, stats)?;
        let v1 = newton.solution();
        for ((x1, x0), v) in self.x1.iter_mut().zip(&self.x0).zip(v1) {
            *x1 = x0 + h * v;
        }
        write_end(state, newton.dofs(), &self.x1, v1);
        match energy {
            Some(energy) => {
                check_step_end(energy, model, state, h, None, (self.solver.newton.dofs(), &self.x0, &self.v0), stats)
            }
            None => Ok(()),
        }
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
