use super::line_search::{search_potential, search_residual};
use super::problem::{Evaluator, NewtonProblem};
use super::system_matrix::SystemMatrix;
use super::{FreeDofs, LinearSolverChoice, NewtonOptions};
use crate::integrator::{StepError, StepStats};
use crate::linsolve::{CscRef, SparseDirectSolver};
use crate::model::Model;
use crate::state::State;

/// A full Newton step that shrinks the residual norm by this factor is accepted without a
/// line search (Newton's local phase; cf. the natural-monotonicity test of Deuflhard,
/// *Newton Methods for Nonlinear Problems*, 2004, §3.1).
const LOCAL_CONTRACTION: f64 = 0.5;

/// Multiple of ε·(size of the terms of g) below which a residual is rounding noise.
const ROUNDOFF_FACTOR: f64 = 16.0;

/// Newton's method on the end-of-step velocities of the free DOFs, for any implicit scheme
/// described by a [`NewtonProblem`].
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
/// All vectors are owned and sized when the topology changes: a step allocates nothing
/// (argmin's line search, used only when the full step fails the Armijo test, clones its
/// `Vec<f64>` parameters; faer's LU fallback grows its storage).
#[derive(Default)]
pub struct NewtonSolver {
    options: NewtonOptions,
    eval: Evaluator,
    v: Vec<f64>,
    g: Vec<f64>,
    dir: Vec<f64>,
    trial: Vec<f64>,
    g_trial: Vec<f64>,
    rhs: Vec<f64>,
    weights: Vec<f64>,
    matrix: SystemMatrix,
    refactor: bool,
    /// The factorization in use was made for another step size (see
    /// [`NewtonOptions::reuse_step_ratio`]): one Newton step is then not exact even on a
    /// linear scene.
    stale: bool,
    /// An exact step of a linear scene converged with the held factorization (see
    /// [`NewtonSolver::solve`]): later steps with the same A skip the residual check.
    verified: bool,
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
        self.matrix.invalidate();
        self.refactor = false;
        self.verified = false;
    }

    /// The free-DOF layout of the last [`NewtonSolver::prepare`].
    pub fn dofs(&self) -> &FreeDofs {
        &self.eval.dofs
    }

    /// The converged velocities of the last successful [`NewtonSolver::solve`].
    pub fn solution(&self) -> &[f64] {
        &self.v
    }

    /// The last assembled A = M − α·h·D − β·h²·K (full symmetric CSC over the free DOFs).
    pub fn system_matrix(&self) -> Option<CscRef<'_>> {
        self.matrix.matrix()
    }

    /// The direct solver, for diagnostics (factor storage, supernodal or simplicial).
    pub fn direct_solver(&self) -> &SparseDirectSolver {
        self.matrix.direct()
    }

    /// Reads the free-DOF layout and masses of `model` and the non-free coordinates of
    /// `state`, sizing every buffer. Schemes call it before building their [`NewtonProblem`].
    pub fn prepare<const D: usize>(&mut self, model: &Model<D>, state: &State<D>) -> &FreeDofs {
        let before = self.eval.dofs.len();
        self.eval.prepare(model, state);
        let n = self.eval.dofs.len();
        if n != before || self.v.len() != n {
            for b in [&mut self.v, &mut self.g, &mut self.dir, &mut self.trial, &mut self.g_trial, &mut self.rhs] {
                b.resize(n, 0.0);
            }
        }
        self.weights.resize(n, 0.0);
        let total = self.eval.dofs.total_mass();
        for (w, m) in self.weights.iter_mut().zip(self.eval.dofs.masses()) {
            *w = 1.0 / (m * total);
        }
        &self.eval.dofs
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
        let o = self.options;
        self.matrix.set_dense_fraction(o.dense_fraction);
        let props = model.properties();
        let direct = !matches!(o.linear_solver, LinearSolverChoice::Pcg(_));
        // One exact Newton step solves a linear system; the update test is then vacuous.
        let exact_step = props.linear && direct;
        if exact_step
            && o.reuse_linear_factorization
            && self.verified
            && self.holds_matrix(model, problem, o.project_definite)
        {
            return self.reused_linear_step::<D>(model, problem, stats);
        }
        self.v.copy_from_slice(guess);
        let mut r = self.eval.residual(model, problem, &self.v, &mut self.g);
        stats.force_evaluations += 1;
        stats.residuals.clear();
        stats.residuals.push(r);
        let tolerance = o.residual_atol + o.residual_rtol * r;
        let not_converged =
            |iterations, residual| StepError::NewtonNotConverged { iterations, residual, tolerance, t: problem.t0 };
        if !r.is_finite() {
            return Err(self.non_finite::<D>(problem).unwrap_or(not_converged(0, r)));
        }
        if r <= tolerance {
            return Ok(());
        }
        if exact_step {
            // From v = 0 the one step computes v₁ = A⁻¹(M·v_b + h_f·f(x̂, û)) directly; from the
            // guess v₀ it would form v₀ + Δv and lose log₁₀(1 + h·|λ|) digits when a stiff mode
            // decays.
            self.v.fill(0.0);
            r = self.eval.residual(model, problem, &self.v, &mut self.g);
            stats.force_evaluations += 1;
        }
        let max_iterations = if problem.single_iteration { 1 } else { o.max_iterations };
        for iteration in 1..=max_iterations {
            self.ensure_factorization(model, problem, props.linear, o.project_definite, false, stats)?;
            let target = match o.linear_solver {
                LinearSolverChoice::Pcg(p) => (p.forcing * r).max(0.1 * tolerance),
                _ => 0.0,
            };
            self.matrix.solve(&self.g, &mut self.dir, &mut self.rhs, &self.weights, target, stats)?;
            stats.newton_iterations += 1;
            if problem.single_iteration {
                for (vk, dk) in self.v.iter_mut().zip(&self.dir) {
                    *vk += dk;
                }
                return Ok(());
            }
            let r_new = self.update(model, problem, props.linear, props.variational, r, target, stats)?;
            stats.residuals.push(r_new);
            if !r_new.is_finite() {
                return Err(self.non_finite::<D>(problem).unwrap_or(not_converged(iteration, r_new)));
            }
            let contraction = r_new / r;
            if o.modified_newton {
                // A fresh Jacobian that contracts poorly is far from the root, not stale; refactoring
                // at the next iterate is then what full Newton would do anyway.
                self.refactor = contraction > o.modified_newton_contraction;
            }
            r = r_new;
            let update = {
                // The error left after the update, estimated from the observed contraction.
                let left = if contraction < 1.0 { contraction / (1.0 - contraction) } else { f64::INFINITY };
                left * self.dofs_update_norm() <= o.update_atol + o.update_rtol * self.eval.dofs.velocity_norm(&self.v)
            };
            let exact = exact_step && !self.stale;
            // The rounding level is only worth computing once the update test passes.
            if (exact || update) && (r <= tolerance || r <= self.roundoff_floor(problem, props.velocity_dependent)) {
                self.verified = exact && iteration == 1;
                return Ok(());
            }
        }
        Err(not_converged(max_iterations, r))
    }

    /// The level below which ‖g‖ cannot be resolved: ROUNDOFF_FACTOR·ε times the norm of
    /// m_k(|v_k| + |v_b,k|) + |g_k| + h_f·(Σ_j |K_kj|·|x_j| + Σ_j |D_kj|·|u_j|), the terms g is
    /// summed from (estimated from the last assembled A, see `SystemMatrix::term_magnitudes`;
    /// zero before any assembly). A tolerance
    /// below it could never be met (e.g. an absolute tolerance of 0 on a scene at rest).
    fn roundoff_floor(&mut self, problem: &NewtonProblem<'_>, damping: bool) -> f64 {
        let dofs = &self.eval.dofs;
        let terms = &mut self.rhs;
        let scales = (problem.x_scale, problem.v_scale);
        if !self.matrix.term_magnitudes((&self.eval.x, &self.eval.u), scales, dofs.full_indices(), damping, terms) {
            return 0.0;
        }
        let mass = dofs.masses();
        for k in 0..terms.len() {
            terms[k] += mass[k] * (self.v[k].abs() + problem.v_base[k].abs()) + self.g[k].abs();
        }
        ROUNDOFF_FACTOR * f64::EPSILON * dofs.residual_norm(terms)
    }

    /// True when the held factorization is of this problem's A (same coefficients, masses,
    /// topology, solver, and projection `project`).
    fn holds_matrix<const D: usize>(&self, model: &Model<D>, problem: &NewtonProblem<'_>, project: bool) -> bool {
        self.matrix.holds(
            model.topology_version(),
            problem.damping_coefficient(),
            problem.stiffness_coefficient(),
            project,
            self.options.linear_solver,
            self.eval.dofs.masses(),
        )
    }

    /// The step of a linear scene whose A is held and was verified: g(v) = A·v + g(0) exactly,
    /// so v₁ = −A⁻¹·g(0) is one force evaluation and one solve. The residual at v₁ is not
    /// evaluated — the factorization's first step showed that it is at rounding level, and
    /// nothing it depends on (A, the scene's linearity) has changed since.
    fn reused_linear_step<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        problem: &NewtonProblem<'_>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        self.v.fill(0.0);
        let r = self.eval.residual(model, problem, &self.v, &mut self.g);
        stats.force_evaluations += 1;
        stats.residuals.clear();
        stats.residuals.push(r);
        if !r.is_finite() {
            let tolerance = self.options.residual_atol;
            let not_converged = StepError::NewtonNotConverged { iterations: 0, residual: r, tolerance, t: problem.t0 };
            return Err(self.non_finite::<D>(problem).unwrap_or(not_converged));
        }
        stats.factorization_reuses += 1;
        stats.linear_solver = self.matrix.kind();
        self.matrix.solve(&self.g, &mut self.v, &mut self.rhs, &self.weights, 0.0, stats)?;
        stats.newton_iterations += 1;
        Ok(())
    }

    /// A non-finite residual caused by a non-finite force, as the error naming its particle.
    fn non_finite<const D: usize>(&self, problem: &NewtonProblem<'_>) -> Option<StepError> {
        let particle = self.eval.first_non_finite_force::<D>()?;
        Some(StepError::NonFinite { particle, quantity: "force", t: problem.t_end })
    }

    /// ‖Δv‖ of the update just taken (`trial` holds the previous iterate after the swap).
    fn dofs_update_norm(&mut self) -> f64 {
        for ((d, v), old) in self.dir.iter_mut().zip(&self.v).zip(&self.trial) {
            *d = v - old;
        }
        self.eval.dofs.velocity_norm(&self.dir)
    }

    /// Makes a factorization valid for this problem available, reusing the held one when the
    /// scene is linear or modified Newton allows it.
    fn ensure_factorization<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        problem: &NewtonProblem<'_>,
        linear: bool,
        project: bool,
        force: bool,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let o = &self.options;
        let (damping, stiffness) = (problem.damping_coefficient(), problem.stiffness_coefficient());
        let held = self.holds_matrix(model, problem, project);
        // Modified Newton may also keep a factorization for a nearby step size.
        let near = o.modified_newton
            && o.reuse_step_ratio > 0.0
            && !held
            && self.matrix.holds_near(
                model.topology_version(),
                damping,
                stiffness,
                project,
                o.linear_solver,
                self.eval.dofs.masses(),
                o.reuse_step_ratio,
            );
        let reuse = !force
            && ((held && ((linear && o.reuse_linear_factorization) || (o.modified_newton && !self.refactor)))
                || (near && !self.refactor));
        if reuse {
            stats.factorization_reuses += 1;
            stats.linear_solver = self.matrix.kind();
            self.stale = !held;
            return Ok(());
        }
        self.stale = false;
        self.verified = false;
        // The evaluator's buffers hold x(v), u(v) of the current iterate: its last evaluation
        // was the residual there.
        let result = self.matrix.assemble_and_factor(
            model,
            problem.t_eval,
            &self.eval.x,
            &self.eval.u,
            self.eval.dofs.masses(),
            damping,
            stiffness,
            project,
            o.linear_solver,
            stats,
        );
        self.refactor = false;
        result
    }

    /// Moves v along dir, globalized as documented on [`NewtonOptions::line_search`]; leaves the
    /// previous iterate in `trial`, the residual at the new v in `g`, and returns its norm.
    ///
    /// The full step is evaluated first and accepted when it contracts the residual by
    /// [`LOCAL_CONTRACTION`]: Newton is then in its local phase, where merit tests only slow it
    /// down. Otherwise, on a variational scene, an Armijo search on the incremental potential
    /// Φ runs along a direction that descends Φ — the Newton direction, or, when A is
    /// indefinite and that direction ascends Φ, the direction of the projected (definite)
    /// Jacobian. Everywhere else, and when Φ cannot resolve the decrease, the search is on ‖g‖.
    #[allow(clippy::too_many_arguments)]
    fn update<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        problem: &NewtonProblem<'_>,
        linear: bool,
        variational: bool,
        r: f64,
        cg_target: f64,
        stats: &mut StepStats,
    ) -> Result<f64, StepError> {
        let o = self.options;
        for ((t, vk), dk) in self.trial.iter_mut().zip(&self.v).zip(&self.dir) {
            *t = vk + dk;
        }
        let r_full = self.eval.residual(model, problem, &self.trial, &mut self.g_trial);
        stats.force_evaluations += 1;
        let mut r_new = r_full;
        let local_phase = r_full <= LOCAL_CONTRACTION * r;
        if o.line_search && !linear && !local_phase {
            let mut full_step = Some(r_full);
            let mut accepted = None;
            if variational {
                let mut slope: f64 = self.g.iter().zip(&self.dir).map(|(a, b)| a * b).sum();
                let descends = slope < 0.0;
                if !descends && !o.project_definite {
                    self.ensure_factorization(model, problem, false, true, true, stats)?;
                    self.matrix.solve(&self.g, &mut self.dir, &mut self.rhs, &self.weights, cg_target, stats)?;
                    slope = self.g.iter().zip(&self.dir).map(|(a, b)| a * b).sum();
                    full_step = None;
                }
                if slope < 0.0 {
                    accepted = search_potential(
                        model,
                        &mut self.eval,
                        problem,
                        &self.v,
                        &self.g,
                        &self.dir,
                        full_step,
                        &mut self.trial,
                        &mut self.g_trial,
                        o.max_backtracks,
                        stats,
                    );
                }
            }
            r_new = match accepted {
                Some(r_accepted) => r_accepted,
                None => search_residual(
                    model,
                    &mut self.eval,
                    problem,
                    &self.v,
                    &self.dir,
                    r,
                    full_step,
                    &mut self.trial,
                    &mut self.g_trial,
                    o.max_backtracks,
                    stats,
                ),
            };
        }
        std::mem::swap(&mut self.v, &mut self.trial);
        std::mem::swap(&mut self.g, &mut self.g_trial);
        Ok(r_new)
    }
}
