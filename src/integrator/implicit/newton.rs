use super::problem::{Evaluator, NewtonProblem, ParticleProblem};
use super::{FreeDofs, NewtonOptions};
use crate::integrator::{StepError, StepStats};
use crate::linsolve::{CscRef, SparseDirectSolver};
use crate::model::Model;
use crate::nonlinear::{Globalization, Newton, NewtonSettings, NonlinearError, SolveStats};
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
#[derive(Default)]
pub struct NewtonSolver {
    options: NewtonOptions,
    eval: Evaluator,
    newton: Newton,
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

    /// Drops the held factorization (the symbolic analysis of the pattern is kept).
    pub fn reset(&mut self) {
        self.newton.reset();
    }

    /// The free-DOF layout of the last [`NewtonSolver::prepare`].
    pub fn dofs(&self) -> &FreeDofs {
        &self.eval.dofs
    }

    /// The converged velocities of the last successful [`NewtonSolver::solve`].
    pub fn solution(&self) -> &[f64] {
        self.newton.solution()
    }

    /// The last assembled A = M − α·h·D − β·h²·K (full symmetric CSC over the free DOFs).
    pub fn system_matrix(&self) -> Option<CscRef<'_>> {
        self.newton.system_matrix()
    }

    /// The direct solver, for diagnostics (factor storage, supernodal or simplicial).
    pub fn direct_solver(&self) -> &SparseDirectSolver {
        self.newton.direct_solver()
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
        let settings = self.settings(problem);
        let variational = ParticleProblem::merit_potential(model);
        let mut adapter = ParticleProblem { model, eval: &mut self.eval, problem, damping_assemblies: 0, variational };
        let mut s = SolveStats::default();
        let result = self.newton.solve(&mut adapter, guess, &settings, &mut s);
        stats.damping_assemblies += adapter.damping_assemblies;
        add_solve_stats(stats, &s);
        result.map_err(|e| match e {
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
            | NonlinearError::TrustRegionFailed { iteration, residual, .. } => StepError::NewtonNotConverged {
                iterations: iteration,
                residual,
                tolerance: settings.residual_atol,
                t: problem.t0,
            },
            NonlinearError::Indefinite { iteration, .. } => StepError::NewtonNotConverged {
                iterations: iteration,
                residual: f64::NAN,
                tolerance: settings.residual_atol,
                t: problem.t0,
            },
        })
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
}
