use super::newton::{self, NewtonSettings, NewtonWorkspace};
use super::{lbfgs, EnergyBuffers, MinimizeError, StaticEnergy};
use crate::linsolve::LinearSolverKind;
use crate::setters::chainable_setters;
use crate::state::as_points_mut;
use crate::system::ParticleSystem;

/// How [`solve_equilibrium`] minimises the energy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EquilibriumMethod {
    /// Newton's method on the assembled sparse Hessian −K with a line search on the energy:
    /// a handful of iterations, each one factorization. Needs every force's Jacobian.
    #[default]
    Newton,
    /// argmin's L-BFGS with a backtracking line search: gradients only (no Jacobians), but
    /// O(√κ) iterations on a Hessian of condition number κ — thousands on a stiff cloth.
    Lbfgs,
}

/// Options of [`solve_equilibrium`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct EquilibriumOptions {
    /// The method (default [`EquilibriumMethod::Newton`]).
    pub method: EquilibriumMethod,
    /// Converged when the max-norm of the force on the free particles is at most this, in
    /// newtons (default 1e-9).
    pub force_tolerance: f64,
    /// Iterations before [`MinimizeError::NotConverged`] (default 20000, sized for L-BFGS,
    /// which needs O(√κ) iterations on an energy with Hessian condition number κ; Newton
    /// typically stops after 10–50).
    pub max_iterations: usize,
    /// Correction pairs kept by L-BFGS (default 10).
    pub lbfgs_memory: usize,
    /// Step halvings per Newton line search before [`MinimizeError::LineSearchFailed`]
    /// (default 30).
    pub max_backtracks: usize,
}

chainable_setters!(EquilibriumOptions {
    method: EquilibriumMethod,
    force_tolerance: f64,
    max_iterations: usize,
    lbfgs_memory: usize,
    max_backtracks: usize
});

impl Default for EquilibriumOptions {
    fn default() -> Self {
        Self {
            method: EquilibriumMethod::default(),
            force_tolerance: 1e-9,
            max_iterations: 20_000,
            lbfgs_memory: 10,
            max_backtracks: 30,
        }
    }
}

impl EquilibriumOptions {
    /// Checks the ranges documented on the fields.
    pub fn validate(&self) -> Result<(), MinimizeError> {
        let t = self.force_tolerance;
        if !(t.is_finite() && t > 0.0) {
            return Err(MinimizeError::InvalidOption {
                name: "force_tolerance",
                value: t,
                requirement: "positive and finite",
            });
        }
        if self.max_iterations == 0 {
            return Err(MinimizeError::InvalidOption { name: "max_iterations", value: 0.0, requirement: "at least 1" });
        }
        if self.lbfgs_memory == 0 {
            return Err(MinimizeError::InvalidOption { name: "lbfgs_memory", value: 0.0, requirement: "at least 1" });
        }
        Ok(())
    }
}

/// What a method did (internal; [`EquilibriumReport`] adds the energy and counters).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Progress {
    pub(crate) iterations: usize,
    pub(crate) residual: f64,
    pub(crate) hessian_assemblies: usize,
    pub(crate) factorizations: usize,
    pub(crate) projected: usize,
    pub(crate) line_search_backtracks: usize,
    pub(crate) restarts: usize,
    pub(crate) linear_solver: Option<LinearSolverKind>,
}

/// The outcome of [`solve_equilibrium`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumReport {
    /// The method used.
    pub method: EquilibriumMethod,
    /// Iterations done.
    pub iterations: usize,
    /// Potential energy at the equilibrium.
    pub energy: f64,
    /// Max-norm of the force on the free particles at the equilibrium, in newtons.
    pub residual_force: f64,
    /// Energy evaluations.
    pub energy_evaluations: usize,
    /// Gradient (force) evaluations.
    pub gradient_evaluations: usize,
    /// Hessian assemblies (Newton).
    pub hessian_assemblies: usize,
    /// Numeric factorizations (Newton).
    pub factorizations: usize,
    /// Newton iterations whose exact Hessian was not positive definite, so the projected
    /// (or shifted) one was used.
    pub projected_iterations: usize,
    /// Step halvings of the line search (Newton).
    pub line_search_backtracks: usize,
    /// Restarts of L-BFGS with an empty memory after argmin stopped early.
    pub restarts: usize,
    /// The linear solver of the last Newton step.
    pub linear_solver: Option<LinearSolverKind>,
}

/// Newton needs K from every force whose force at rest is not zero.
pub(crate) fn check_jacobians<const D: usize>(energy: &StaticEnergy<'_, D>) -> Result<(), MinimizeError> {
    for (force, f) in energy.model_ref().forces().iter().enumerate() {
        if !f.properties().has_jacobian {
            return Err(MinimizeError::MissingJacobian { force, name: f.name().to_string() });
        }
    }
    Ok(())
}

/// Moves the free particles of `sys` to a static equilibrium — a minimiser of the potential
/// energy E(p) of [`StaticEnergy`], i.e. a point where the force on every free particle
/// vanishes (∇E = −f = 0) — and sets their velocities to zero. Pinned particles stay, kinematic
/// ones are held where their path is at the current time.
///
/// Errors: [`MinimizeError::NonConservative`] for a scene without energy, [`MinimizeError::NotConverged`]
/// (with the iterations, the residual force and the tolerance), [`MinimizeError::LineSearchFailed`],
/// [`MinimizeError::NonFinite`]. On any error the system is unchanged.
pub fn solve_equilibrium<const D: usize>(
    sys: &mut ParticleSystem<D>,
    options: &EquilibriumOptions,
) -> Result<EquilibriumReport, MinimizeError> {
    options.validate()?;
    sys.validate()?;
    let (model, state) = sys.parts_mut();
    let mut buffers = EnergyBuffers::default();
    let mut energy = StaticEnergy::new(model, state, &mut buffers)?;
    let mut p = vec![0.0; energy.dim()];
    energy.start(&mut p);
    let progress = if p.is_empty() {
        Progress::default()
    } else {
        match options.method {
            EquilibriumMethod::Lbfgs => lbfgs::minimize(&mut energy, &mut p, options)?,
            EquilibriumMethod::Newton => {
                check_jacobians(&energy)?;
                let settings = NewtonSettings {
                    method: "Newton",
                    tolerance: options.force_tolerance,
                    max_iterations: options.max_iterations,
                    max_backtracks: options.max_backtracks,
                };
                newton::minimize(&mut NewtonWorkspace::default(), &mut energy, &mut p, None, &settings)?
            }
        }
    };
    let e = energy.energy(&p);
    let report = EquilibriumReport {
        method: options.method,
        iterations: progress.iterations,
        energy: e,
        residual_force: progress.residual,
        energy_evaluations: energy.energy_evaluations(),
        gradient_evaluations: energy.gradient_evaluations(),
        hessian_assemblies: progress.hessian_assemblies,
        factorizations: progress.factorizations,
        projected_iterations: progress.projected,
        line_search_backtracks: progress.line_search_backtracks,
        restarts: progress.restarts,
        linear_solver: progress.linear_solver,
    };
    let free = buffers.free_particles();
    let state = sys.state_mut();
    let x = state.positions_mut();
    for (k, &q) in free.iter().enumerate() {
        x[q].copy_from_slice(&p[D * k..D * k + D]);
    }
    let (_, v) = state.split_mut();
    let v = as_points_mut::<D>(v);
    for &q in free {
        v[q] = [0.0; D];
    }
    Ok(report)
}
