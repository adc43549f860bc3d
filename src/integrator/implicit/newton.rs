use super::problem::{Evaluator, NewtonProblem, ParticleProblem};
use super::{FreeDofs, NewtonOptions, NonlinearSolverKind};
use crate::integrator::{NewtonJacobian, StepError, StepStats};
use crate::linsolve::{CscRef, SparseDirectSolver};
use crate::model::Model;
use crate::nonlinear::{
    Globalization, Newton, NewtonSettings, NonlinearError, QuasiNewton, QuasiNewtonSettings, SolveStats,
};
use crate::state::State;

/// Newton's method on the end-of-step velocities of the free DOFs, for any implicit scheme
/// described by a [`NewtonProblem`]: the particle adapter of [`crate::nonlinear::Newton`].
///
/// Each iteration solves A·Δv = −g with A = M − α·h·D − β·h²·K assembled from the forces'
/// Jacobians at the current iterate, then globalizes along Δv (see
/// [`NewtonOptions::line_search`]). Convergence is tested as documented on
/// [`NewtonOptions`]. What the scene does not need is skipped, each visible in
/// [`StepStats`]. The residual is first checked at the scheme's guess (normally v₀); on linear
/// scenes with a direct solver the one Newton step is then taken from v = 0 instead, so that it
/// yields v₁ without cancellation. Skipped work:
/// - a converged initial guess: no assembly, no factorization;
/// - a velocity-independent scene: D is never assembled (`damping_assemblies` stays 0);
/// - a linear scene at fixed h: A is assembled and factored once and reused by every later
///   step (`factorization_reuses`) until h, the scheme's coefficients, the masses or the
///   topology change; once the first step with a factorization converged in its one exact
///   iteration, each later step with it is one force evaluation and one solve, without the
///   check at the guess or at the result (`residuals` then holds only ‖g(0)‖);
/// - with [`NewtonOptions::modified_newton`], the factorization is reused across iterations
///   and steps under the contraction rule documented there;
/// - a scene without free DOF: nothing at all.
///
/// All vectors are owned and sized when the topology changes: a step allocates nothing,
/// line searches included (only faer's LU fallback grows its storage).
///
/// [`NewtonSolver::solve_step`] (backward Euler, BDF2) runs the solver kind of
/// [`NewtonOptions::solver`] instead: with [`NonlinearSolverKind::QuasiNewton`], the budgeted
/// L-BFGS of [`crate::nonlinear::QuasiNewton`] on the incremental potential, its constant
/// initial Hessian (the problem's `write_constant_matrix`) factorized once per h and topology.
#[derive(Default)]
pub struct NewtonSolver {
    options: NewtonOptions,
    eval: Evaluator,
    newton: Newton,
    quasi: QuasiNewton,
    /// The last solve was quasi-Newton's: its iterate is the solution.
    quasi_used: bool,
}

impl NewtonSolver {
    /// A solver with the given options.
    pub fn new(options: NewtonOptions) -> Self {
        Self { options, ..Self::default() }
    }

    /// The options.
    pub fn options(&self) -> &NewtonOptions {
        &self.options
    }

    /// Replaces the options (drops the held factorization).
    pub fn set_options(&mut self, options: NewtonOptions) {
        self.options = options;
        self.reset();
    }

    /// Drops the held factorizations (the symbolic analysis of the pattern is kept).
    pub fn reset(&mut self) {
        self.newton.reset();
        self.quasi.reset();
    }

    /// The free-DOF layout of the last [`NewtonSolver::prepare`].
    pub fn dofs(&self) -> &FreeDofs {
        &self.eval.dofs
    }

    /// The velocities of the last successful solve (converged, or — after a budgeted
    /// quasi-Newton solve — the iterate its budget reached).
    pub fn solution(&self) -> &[f64] {
        if self.quasi_used {
            self.quasi.solution()
        } else {
            self.newton.solution()
        }
    }

    /// The last assembled A = M − α·h·D − β·h²·K (full symmetric CSC over the free DOFs), or
    /// after a quasi-Newton solve its initial Hessian A₀.
    pub fn system_matrix(&self) -> Option<CscRef<'_>> {
        if self.quasi_used {
            self.quasi.initial_matrix()
        } else {
            self.newton.system_matrix()
        }
    }

    /// The direct solver of the last solve, for diagnostics (factor storage, supernodal or
    /// simplicial).
    pub fn direct_solver(&self) -> &SparseDirectSolver {
        if self.quasi_used {
            self.quasi.direct_solver()
        } else {
            self.newton.direct_solver()
        }
    }

    /// True when [`NewtonSolver::solve_step`] on `model` runs the budgeted quasi-Newton mode:
    /// it is selected, there are free DOFs, and the scene is nonlinear with an incremental
    /// potential. Such a step is not converged by construction (check it).
    pub fn is_budgeted<const D: usize>(&self, model: &Model<D>) -> bool {
        matches!(self.options.solver, NonlinearSolverKind::QuasiNewton(_))
            && !self.eval.dofs.is_empty()
            && !model.properties().linear
            && ParticleProblem::merit_potential(model)
    }

    /// Solves `problem` from `guess` with the solver kind of [`NewtonOptions::solver`]: Newton
    /// ([`NewtonSolver::solve`]), or, when [`NewtonSolver::is_budgeted`], quasi-Newton within
    /// its budget — an exhausted budget is not an error: the iterate reached is the solution
    /// and the residual reached is in `stats` (`residual`, `residual_tolerance`,
    /// `unconverged_solves`).
    pub fn solve_step<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        problem: &NewtonProblem<'_>,
        guess: &[f64],
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let NonlinearSolverKind::QuasiNewton(qs) = self.options.solver else {
            return self.solve(model, problem, guess, stats);
        };
        if !self.is_budgeted(model) {
            return self.solve(model, problem, guess, stats);
        }
        self.quasi_used = true;
        let outcome = self.run_budgeted(model, problem, qs, stats, |quasi, adapter, settings, s| {
            quasi.solve(adapter, guess, settings, s)
        })?;
        stats.residual = outcome.residual;
        stats.residual_tolerance = outcome.tolerance;
        stats.unconverged_solves += usize::from(!outcome.converged);
        Ok(())
    }

    /// Continues the budgeted solve of the last [`NewtonSolver::solve_step`] on the same
    /// `problem` for another budget ([`QuasiNewton::resume`](crate::nonlinear::QuasiNewton::resume)),
    /// e.g. when the energy guard refused the iterate its budget stopped at. `Ok(false)`, doing
    /// nothing, when there is nothing to continue (Newton ran, or the solve converged or
    /// stalled). `_guess` is unused: it keeps the signature of `solve_step`.
    pub fn resume_step<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        problem: &NewtonProblem<'_>,
        _guess: &[f64],
        stats: &mut StepStats,
    ) -> Result<bool, StepError> {
        let NonlinearSolverKind::QuasiNewton(qs) = self.options.solver else {
            return Ok(false);
        };
        // A budget of 0 cannot move the iterate: its check would refuse it again, once per
        // extension allowed (`budget_extensions` = usize::MAX never returned).
        if !self.quasi_used || !self.is_budgeted(model) || qs.max_iterations == 0 {
            return Ok(false);
        }
        let resumed = self.run_budgeted(model, problem, qs, stats, |quasi, adapter, settings, s| {
            quasi.resume(adapter, settings, s)
        })?;
        let Some(outcome) = resumed else {
            return Ok(false);
        };
        stats.residual = outcome.residual;
        stats.residual_tolerance = outcome.tolerance;
        // The solve counted unconverged by `solve_step` is the one continued here.
        if outcome.converged {
            stats.unconverged_solves = stats.unconverged_solves.saturating_sub(1);
        }
        Ok(true)
    }

    /// Runs `solve` (a solve or a continuation of [`QuasiNewton`]) on `problem` as the budgeted
    /// mode sees it — the options' tolerances in `qs`, the incremental potential as merit — and
    /// adds its counts to `stats`.
    fn run_budgeted<const D: usize, T>(
        &mut self,
        model: &mut Model<D>,
        problem: &NewtonProblem<'_>,
        qs: QuasiNewtonSettings,
        stats: &mut StepStats,
        solve: impl FnOnce(
            &mut QuasiNewton,
            &mut ParticleProblem<'_, '_, D>,
            &QuasiNewtonSettings,
            &mut SolveStats,
        ) -> Result<T, NonlinearError>,
    ) -> Result<T, StepError> {
        let o = &self.options;
        let settings = QuasiNewtonSettings { residual_rtol: o.residual_rtol, residual_atol: o.residual_atol, ..qs };
        let mut adapter = ParticleProblem {
            model,
            eval: &mut self.eval,
            problem,
            damping_assemblies: 0,
            variational: true,
            linearized_tension: false,
        };
        let mut s = SolveStats::default();
        let result = solve(&mut self.quasi, &mut adapter, &settings, &mut s);
        stats.damping_assemblies += adapter.damping_assemblies;
        add_solve_stats(stats, &s);
        result.map_err(|e| self.step_error::<D>(e, problem, settings.residual_atol))
    }

    /// Reads the free-DOF layout and masses of `model` and the non-free coordinates of
    /// `state`, sizing every buffer. Schemes call it before building their [`NewtonProblem`].
    pub fn prepare<const D: usize>(&mut self, model: &Model<D>, state: &State<D>) -> &FreeDofs {
        self.eval.prepare(model, state);
        self.newton.resize(self.eval.dofs.len());
        &self.eval.dofs
    }

    /// The settings of the nonlinear driver for one solve of `problem`.
    fn settings(&self, problem: &NewtonProblem<'_>) -> NewtonSettings {
        let o = &self.options;
        NewtonSettings {
            residual_rtol: o.residual_rtol,
            residual_atol: o.residual_atol,
            update_test: true,
            update_rtol: o.update_rtol,
            update_atol: o.update_atol,
            max_iterations: o.max_iterations,
            single_iteration: problem.single_iteration,
            globalization: match (o.line_search, o.trust_region, o.projected_newton) {
                (false, _, _) => Globalization::None,
                (true, true, _) => Globalization::TrustRegion,
                (true, false, false) => Globalization::Merit,
                (true, false, true) => Globalization::Projected,
            },
            max_backtracks: o.max_backtracks,
            modified_newton: o.modified_newton,
            modified_newton_contraction: o.modified_newton_contraction,
            reuse_step_ratio: o.reuse_step_ratio,
            project_definite: o.project_definite,
            definite: false,
            linear_solver: o.linear_solver,
            dense_fraction: o.dense_fraction,
            reuse_linear_factorization: o.reuse_linear_factorization,
            predicted_convergence: o.predicted_convergence,
            stall_limit: o.stall_limit,
        }
    }

    /// Solves `problem` from `guess` (free-DOF velocities); on success the root is
    /// [`NewtonSolver::solution`]. [`NewtonSolver::prepare`] must have been called with the same
    /// model and state. Counters and timings are added to `stats`.
    pub fn solve<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        problem: &NewtonProblem<'_>,
        guess: &[f64],
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        if self.eval.dofs.is_empty() {
            return Ok(());
        }
        let mut settings = self.settings(problem);
        stats.newton_jacobian = Some(Self::jacobian_kind(model, &self.options));
        let variational = ParticleProblem::merit_potential(model);
        // Symmetric problems only: with exact-direction dampers (non-symmetric, GMRES) the mixed
        // model took 13.1 Newton iterations per step on the damped chain at h = 0.1 against 9.7.
        let symmetric = model.properties().symmetric;
        let mut linearized_tension = self.options.linearized_tension && !problem.single_iteration && symmetric;
        if linearized_tension {
            // The first matrix takes the tension linearized from x(0) = x̂ (x_n for backward
            // Euler): the step's first move is a Newton move like the later ones.
            self.eval.set_base_point(problem);
            linearized_tension = model.set_tension_reference(problem.t_eval, Some(&self.eval.x));
            if linearized_tension && settings.globalization == Globalization::Merit {
                // Mixed Newton takes full steps: a search on the primal Φ or ‖g‖ refuses the
                // transverse moves whose stretch the mixed model rightly ignores (damped 32×32
                // cloth, h = 1/30: 7.00 Newton iterations per step with full steps, 8.7–12.9
                // with the merit search, `examples/newton_counts`).
                settings.globalization = Globalization::None;
            }
        }
        let mut adapter = ParticleProblem {
            model,
            eval: &mut self.eval,
            problem,
            damping_assemblies: 0,
            variational,
            linearized_tension,
        };
        let mut s = SolveStats::default();
        let result = self.newton.solve(&mut adapter, guess, &settings, &mut s);
        if linearized_tension {
            // Every Jacobian outside this solve (gradients, the next solve's first matrix) is
            // the exact one.
            adapter.model.set_tension_reference(problem.t_eval, None);
        }
        stats.damping_assemblies += adapter.damping_assemblies;
        add_solve_stats(stats, &s);
        self.quasi_used = false;
        result.map_err(|e| self.step_error::<D>(e, problem, settings.residual_atol))?;
        stats.residual = s.residual;
        stats.residual_tolerance = s.residual_tolerance;
        Ok(())
    }

    /// The Jacobian Newton iterates with on `model` under `options`.
    fn jacobian_kind<const D: usize>(model: &Model<D>, options: &NewtonOptions) -> NewtonJacobian {
        let p = model.properties();
        // Modified Newton on a non-symmetric problem iterates with the symmetric part alone.
        if !p.exact_jacobian || options.project_definite || (options.modified_newton && !p.symmetric) {
            NewtonJacobian::Approximate
        } else if p.symmetric && model.dampers_frozen() {
            NewtonJacobian::FrozenDampers
        } else if p.symmetric {
            NewtonJacobian::ExactSymmetric
        } else {
            NewtonJacobian::ExactNonSymmetric
        }
    }

    /// The step error of a failed nonlinear solve of `problem` (`atol`: the residual
    /// tolerance reported where the solver names none).
    fn step_error<const D: usize>(&self, e: NonlinearError, problem: &NewtonProblem<'_>, atol: f64) -> StepError {
        match e {
            NonlinearError::NotConverged { iterations, residual, tolerance } => {
                StepError::NewtonNotConverged { iterations, residual, tolerance, t: problem.t0 }
            }
            NonlinearError::UpdateNotConverged { iterations, residual, update, update_tolerance } => {
                StepError::NewtonUpdateNotConverged { iterations, residual, update, update_tolerance, t: problem.t0 }
            }
            NonlinearError::NonFinite { iteration, residual, tolerance, .. } => match self.non_finite::<D>(problem) {
                Some(e) => e,
                None => StepError::NewtonNotConverged { iterations: iteration, residual, tolerance, t: problem.t0 },
            },
            NonlinearError::LinearSolve { source, .. } => StepError::LinearSolve(source),
            NonlinearError::StepCheckFailed { quantity, before, after } => StepError::StepCheckFailed {
                t: problem.t0,
                h: problem.t_end - problem.t0,
                quantity: quantity.name(),
                before,
                after,
            },
            NonlinearError::LineSearchFailed { iteration, residual }
            | NonlinearError::TrustRegionFailed { iteration, residual, .. } => {
                StepError::NewtonNotConverged { iterations: iteration, residual, tolerance: atol, t: problem.t0 }
            }
            NonlinearError::Indefinite { iteration, .. } => StepError::NewtonNotConverged {
                iterations: iteration,
                residual: f64::NAN,
                tolerance: atol,
                t: problem.t0,
            },
        }
    }

    /// A non-finite residual caused by a non-finite force, as the error naming its particle.
    fn non_finite<const D: usize>(&self, problem: &NewtonProblem<'_>) -> Option<StepError> {
        let particle = self.eval.first_non_finite_force::<D>()?;
        Some(StepError::NonFinite { particle, quantity: "force", t: problem.t_end })
    }
}

/// Adds the counters and timings of one nonlinear solve to a step's statistics (the residual
/// history and the solver kind become the solve's).
pub(crate) fn add_solve_stats(stats: &mut StepStats, s: &SolveStats) {
    stats.force_evaluations += s.residual_evaluations;
    stats.jacobian_assemblies += s.matrix_assemblies;
    stats.newton_iterations += s.iterations;
    if !s.residuals.is_empty() {
        stats.residuals = s.residuals;
    }
    stats.factorizations += s.factorizations;
    stats.factorization_reuses += s.factorization_reuses;
    stats.symbolic_analyses += s.symbolic_analyses;
    if s.linear_solver.is_some() {
        stats.linear_solver = s.linear_solver;
    }
    stats.indefinite_fallbacks += s.indefinite_fallbacks;
    stats.cg_iterations += s.cg_iterations;
    stats.krylov_iterations += s.krylov_iterations;
    stats.krylov_fallbacks += s.krylov_fallbacks;
    stats.line_search_backtracks += s.line_search_backtracks;
    stats.time_assembly += s.time_assembly;
    stats.time_factorization += s.time_factorization;
    stats.time_solve += s.time_solve;
    stats.predicted_convergences += s.predicted_convergences;
}
