use super::linear_system::LinearSystem;
use super::trust_region::{uses_trust_region, TrustRegion};
use super::{
    CheckedQuantity, Globalization, LinearSolverChoice, NewtonSettings, NonFiniteQuantity, NonlinearError,
    NonlinearProblem, SolveStats,
};
use crate::linsolve::{CscRef, SparseDirectSolver};

/// Consecutive iterations that crawl — the full step raised the residual and the residual
/// search along Δv reduced it by less than 10 % (a residual ratio above 0.9) — after which Newton gives up
/// (`NotConverged`) instead of spending its remaining iterations: the Newton direction is then
/// huge (A near singular, e.g. a buckling spring), and a halved time step (with
/// `adaptive_halving`) converges in a few iterations where the crawl needed 40 and failed.
pub const CRAWL_LIMIT: usize = 5;

/// Projected globalization ([`Globalization::Projected`]) leaves its global phase for exact
/// Newton after a full definite step that contracted the residual at least this much.
const PROJECTED_EXIT_CONTRACTION: f64 = 0.5;

/// Residual, relative to the solve's first, below which Newton asks the problem for its exact
/// model ([`NonlinearProblem::iterate_moved`] with the iterate as its own previous one): a
/// problem that linearizes its matrix along the path (springs' mixed tension) converges with
/// the exact Jacobian, quadratically, once this close to the root.
pub(super) const EXACT_MODEL_RESIDUAL: f64 = 1e-2;

/// Contraction ‖g_{k+1}‖/‖g_k‖ above which a residual-searched iteration counts as a crawl.
const CRAWL_CONTRACTION: f64 = 0.9;

/// Diagonal shifts tried in definite mode, in multiples of the largest diagonal entry, when
/// even the projected matrix is not positive definite: Nocedal & Wright's "Cholesky with added
/// multiple of the identity" (*Numerical Optimization*, Alg. 3.3: β = 10⁻³, growing ×4 here).
pub(super) const SHIFTS: [f64; 6] = [1e-3, 4e-3, 1.6e-2, 6.4e-2, 0.256, 1.0];

/// Largest forcing term η of the Krylov solves: GMRES stops at ‖A·Δv + g‖ ≤ η·‖g‖ with
/// η = min(η_max, ‖g‖/‖g₀‖), which keeps Newton's local convergence quadratic in the residual
/// (‖g_{k+1}‖ ≤ C·‖g_k‖² + η·‖g_k‖; Eisenstat & Walker, *SIAM J. Sci. Comput.* 17, 1996, and
/// Kelley, *Iterative Methods for Linear and Nonlinear Equations*, 1995, Thm. 6.1.4).
const KRYLOV_FORCING_MAX: f64 = 1e-2;

/// Relative tolerance of the check of a single-iteration step: Φ(v₁) ≤ Φ(v₀) +
/// tol·(|Φ(v₀)| + |Φ(v₁)|) (with a potential), else ‖g(v₁)‖ ≤ (1 + tol)·‖g(v₀)‖. Far above the
/// rounding of Φ (a few ε times the sum of its terms), far below any blow-up.
pub const STEP_CHECK_RTOL: f64 = 1e-9;

/// The relative part of Newton's residual test counts ‖g₀‖, the residual at the guess, only up
/// to this many times ‖v‖ (the problem's `step_norm` of the iterate): convergence needs
/// ‖g‖ ≤ atol + rtol·min(‖g₀‖, κ·‖v‖). Where A ⪰ M (the residual in velocity units, as the
/// particle problem's is) ‖v − v*‖ ≤ ‖g‖, so an accepted iterate is within κ·rtol of the root
/// relative to its own size, however bad the guess. A BDF2 extrapolation at h = 10⁶ s has
/// ‖g₀‖ ≈ 5·10¹⁴ m/s against a solution of 5·10⁻⁷ m/s: relative to ‖g₀‖ alone an iterate
/// 2.5·10⁶ m/s from the root passed, and the chain stood upright. At ordinary steps
/// ‖g₀‖ ≤ κ·‖v‖ and the test is the classical one.
pub const GUESS_RESIDUAL_CAP: f64 = 1e3;

/// Krylov mode keeps the factor of the preconditioner P for the next Newton iteration (and
/// step, while the matrix key holds) when the last GMRES solve needed at most this many
/// iterations; only A is then reassembled. A stale P slows GMRES, not Newton: the direction
/// is still the exact one to the forcing tolerance.
pub(super) const KRYLOV_REUSE_ITERATIONS: usize = 12;

/// Newton's method on a [`NonlinearProblem`]: time-unaware, and knowing nothing of what the
/// unknowns are.
///
/// Each iteration solves A·Δv = −g with the problem's system matrix A at the current iterate,
/// then globalizes along Δv ([`Globalization`]; the line searches are in
/// `newton_line_search.rs`; assembly, factorization and reuse in `newton_factorization.rs`). With [`Globalization::TrustRegion`], on a symmetric problem with a
/// potential, each iteration instead minimizes the quadratic model of Φ in a trust region by
/// Steihaug–Toint CG preconditioned by the factor of the definite matrix (`trust_region.rs`). Convergence after an update needs
/// ‖g‖ ≤ atol + rtol·min(‖g₀‖, κ·‖v‖) ([`GUESS_RESIDUAL_CAP`]; or ‖g‖ below the problem's round-off floor) and, with
/// [`NewtonSettings::update_test`], θ/(1 − θ)·‖Δv‖ ≤ update_atol + update_rtol·‖v‖ with θ the
/// observed contraction (Hairer & Wanner, *Solving ODEs II*, §IV.8). At the initial guess the
/// residual test alone decides, and nothing is assembled or factored.
///
/// What a problem does not need is skipped:
/// - a **linear** problem with a direct solver takes its one exact step from v = 0 (so that the
///   result is −A⁻¹g(0), without the cancellation of v₀ + Δv when stiff modes decay), keeps the
///   factorization while the [`super::MatrixKey`] holds and, once a step with it converged in
///   one iteration, takes later steps as one residual and one solve, with no test;
/// - **modified Newton** keeps the factorization across iterations and solves while the
///   contraction stays at or below [`NewtonSettings::modified_newton_contraction`] (also for
///   keys within [`NewtonSettings::reuse_step_ratio`]); on a non-symmetric problem it iterates
///   with the factor of the symmetric part P = (A + Aᵀ)/2 alone (simplified Newton: no GMRES,
///   no assembly between factorizations — GMRES on the exact A cost ~13× a P-solve per
///   iteration on a damped cloth and saved only half the iterations).
///
/// In **definite** mode (minimization) the matrix is made positive definite — exact, else the
/// problem's projection, else shifted by multiples of its largest diagonal entry — so that the
/// direction descends the potential.
///
/// Every vector is owned and resized only when the problem's size changes: an iteration
/// allocates nothing, line searches included (they work on the solver's own buffers); only
/// faer's LU fallback grows its storage.
#[derive(Default)]
pub struct Newton {
    pub(super) v: Vec<f64>,
    pub(super) g: Vec<f64>,
    pub(super) dir: Vec<f64>,
    pub(super) trial: Vec<f64>,
    pub(super) g_trial: Vec<f64>,
    pub(super) rhs: Vec<f64>,
    pub(super) cg_weights: Vec<f64>,
    pub(super) system: LinearSystem,
    /// The contraction of the last modified-Newton iteration asks for a new factorization.
    pub(super) refactor: bool,
    /// The factorization in use is only near the current key: one step is not exact even on
    /// a linear problem.
    pub(super) stale: bool,
    /// An exact step of a linear problem converged with the held factorization: later solves
    /// with the same key skip the residual check.
    pub(super) verified: bool,
    /// Φ at the current iterate (descent globalization and the trust region).
    pub(super) phi: f64,
    /// The trust region's buffers and carried radius.
    pub(super) trust: TrustRegion,
    /// The last contraction observed with the held factorization ([`NewtonSettings::predicted_convergence`]);
    /// `None` after a new factorization.
    pub(super) rate: Option<f64>,
}

impl Newton {
    /// A solver with empty buffers (sized on the first solve).
    pub fn new() -> Self {
        Self::default()
    }

    /// Drops the held factorization (the symbolic analysis of the pattern is kept).
    pub fn reset(&mut self) {
        self.system.invalidate();
        self.trust.forget_radius();
        self.refactor = false;
        self.verified = false;
        self.rate = None;
    }

    /// The last iterate: the root after a successful [`Newton::solve`].
    pub fn solution(&self) -> &[f64] {
        &self.v
    }

    /// The residual at [`Newton::solution`] (after a solve that iterated at least once).
    pub fn residual(&self) -> &[f64] {
        &self.g
    }

    /// The last assembled system matrix (full CSC storage over the problem's pattern).
    pub fn system_matrix(&self) -> Option<CscRef<'_>> {
        self.system.matrix()
    }

    /// The direct solver, for diagnostics (factor storage, supernodal or simplicial).
    pub fn direct_solver(&self) -> &SparseDirectSolver {
        self.system.direct()
    }

    /// Sizes the buffers for `n` unknowns (no allocation when the size is unchanged).
    pub fn resize(&mut self, n: usize) {
        for b in [&mut self.v, &mut self.g, &mut self.dir, &mut self.trial, &mut self.g_trial, &mut self.rhs] {
            b.resize(n, 0.0);
        }
        self.cg_weights.resize(n, 0.0);
        self.trust.resize(n);
    }

    /// Solves `problem` from `guess`; on success the root is [`Newton::solution`]. Counters,
    /// timings and the residual history are added to `stats`.
    pub fn solve<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        guess: &[f64],
        settings: &NewtonSettings,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        let s = settings;
        let n = problem.len();
        self.resize(n);
        if n == 0 {
            return Ok(());
        }
        self.system.set_dense_fraction(s.dense_fraction);
        let total: f64 = problem.weights().iter().sum();
        for (c, w) in self.cg_weights.iter_mut().zip(problem.weights()) {
            *c = 1.0 / (w * total);
        }
        let linear = problem.is_linear();
        let direct = !matches!(s.linear_solver, LinearSolverChoice::Pcg(_));
        // One exact Newton step solves a linear system; the update test is then vacuous.
        let exact_step = linear && direct;
        if exact_step && s.reuse_linear_factorization && self.verified && self.holds(problem, s, s.project_definite) {
            return self.reused_linear_step(problem, s, stats);
        }
        self.v.copy_from_slice(guess);
        let mut r = problem.residual(&self.v, &mut self.g);
        stats.residual_evaluations += 1;
        stats.residuals.clear();
        stats.residuals.push(r);
        stats.residual = r;
        let tolerance = s.residual_atol + s.residual_rtol * r;
        stats.residual_tolerance = tolerance;
        let non_finite =
            |quantity, iteration, residual| NonlinearError::NonFinite { quantity, iteration, residual, tolerance };
        if !r.is_finite() {
            return Err(non_finite(NonFiniteQuantity::Residual, 0, r));
        }
        if s.globalization == Globalization::Descent {
            self.phi = problem.potential(&self.v);
            if !self.phi.is_finite() {
                return Err(non_finite(NonFiniteQuantity::Potential, 0, r));
            }
        }
        if r <= tolerance {
            return Ok(());
        }
        if exact_step {
            // From v = 0 the one step computes −A⁻¹·g(0) directly; from the guess v₀ it would
            // form v₀ + Δv and lose log₁₀(1 + h·|λ|) digits when a stiff mode decays.
            self.v.fill(0.0);
            r = problem.residual(&self.v, &mut self.g);
            stats.residual_evaluations += 1;
            stats.residual = r;
        }
        if s.globalization == Globalization::TrustRegion && uses_trust_region(problem, s) {
            return self.solve_trust_region(problem, s, r, tolerance, stats);
        }
        let r_first = r;
        let max_iterations = if s.single_iteration { 1 } else { s.max_iterations };
        let mut crawls = 0;
        let (mut best, mut best_iteration) = (r, 0);
        let stall_limit = if s.globalization == Globalization::Descent { 0 } else { s.stall_limit };
        let mut failed_update = None;
        // The residual tolerance at the last iterate (capped by its size).
        let mut capped = tolerance;
        // Projected globalization: the global phase takes definite directions on Φ.
        let projecting = s.globalization == Globalization::Projected
            && !linear
            && !s.project_definite
            && !s.definite
            && problem.has_potential();
        let mut global = projecting;
        for iteration in 1..=max_iterations {
            if s.definite {
                let projected = self.factor_definite(problem, s, iteration, stats)?;
                stats.projected_iterations += usize::from(projected);
            } else if global {
                self.factor_projected(problem, s, iteration, stats)?;
                stats.projected_iterations += 1;
            } else {
                self.ensure_factorization(problem, s, linear, s.project_definite, false, iteration, stats)?;
            }
            let target = match s.linear_solver {
                LinearSolverChoice::Pcg(p) => (p.forcing * r).max(0.1 * tolerance),
                _ if self.system.is_krylov() => {
                    // A single iteration must be as exact as a direct solve would make it.
                    // No floor at the Newton tolerance: the last iterations then solve as
                    // exactly as a factorization would, and the converged step lands as close
                    // to the root as exact Newton's (smooth in the scene's parameters).
                    let eta = if s.single_iteration { 1e-10 } else { KRYLOV_FORCING_MAX.min(r / r_first) };
                    (eta * r).max(1e-14 * r_first)
                }
                _ => 0.0,
            };
            let simplified = s.modified_newton && self.system.is_krylov();
            let solved = if simplified || (global && self.system.is_krylov() && self.system.precond_is_definite()) {
                // The definite direction −P⁻¹g from the preconditioner's factor: no GMRES.
                // Modified Newton iterates with an approximate matrix anyway: P itself, the
                // symmetric part, is that matrix (simplified Newton, Hairer & Wanner §IV.8).
                self.system.solve_preconditioner(&self.g, &mut self.dir, stats)
            } else {
                self.system.solve(&self.g, &mut self.dir, &mut self.rhs, &self.cg_weights, target, stats)
            };
            solved.map_err(|source| NonlinearError::LinearSolve { source, iteration })?;
            stats.iterations += 1;
            if s.single_iteration {
                if !linear {
                    self.check_single_step(problem, r, stats)?;
                }
                for (vk, dk) in self.v.iter_mut().zip(&self.dir) {
                    *vk += dk;
                }
                return Ok(());
            }
            if iteration == 1 && self.predicts_convergence(problem, s, linear, global) {
                stats.predicted_convergences += 1;
                return Ok(());
            }
            let (r_new, searched_residual, full_step) = match s.globalization {
                Globalization::Descent => (self.descend(problem, s, r, tolerance, iteration, stats)?, false, false),
                _ if global => self.update_projected(problem, s, r, stats),
                _ => self.update(problem, s, linear, r, target, iteration, stats)?,
            };
            stats.residuals.push(r_new);
            stats.residual = r_new;
            if !r_new.is_finite() {
                return Err(non_finite(NonFiniteQuantity::Residual, iteration, r_new));
            }
            // Every globalization leaves the previous iterate in `trial`. In the local phase the
            // model is linearized at the iterate itself: the exact Jacobian, quadratic Newton.
            let previous = if r_new <= EXACT_MODEL_RESIDUAL * r_first { &self.v } else { &self.trial };
            problem.iterate_moved(previous, &self.v);
            let contraction = r_new / r;
            self.rate = Some(contraction);
            if projecting {
                // Exact Newton once a full definite step contracts well (the local phase);
                // back to definite directions when an exact full step is refused.
                global = if global { !(full_step && contraction <= PROJECTED_EXIT_CONTRACTION) } else { !full_step };
            }
            crawls = if searched_residual && contraction > CRAWL_CONTRACTION { crawls + 1 } else { 0 };
            if s.modified_newton {
                // A fresh matrix that contracts poorly is far from the root, not stale;
                // refactoring at the next iterate is then what full Newton would do anyway.
                self.refactor = contraction > s.modified_newton_contraction;
            }
            r = r_new;
            let exact = exact_step && !self.stale;
            capped = self.capped_tolerance(problem, s, tolerance);
            stats.residual_tolerance = capped;
            let tolerance = capped;
            let residual_passes = r <= tolerance;
            let update = exact || !s.update_test || {
                let (estimate, allowed) = self.update_error(problem, s, contraction);
                let passes = estimate <= allowed;
                // Remembered for the error when only the update test keeps failing.
                failed_update = (residual_passes && !passes).then_some((estimate, allowed));
                passes
            };
            // The rounding level is only worth computing once the update test passes.
            if update && (residual_passes || r <= self.roundoff_floor(problem)) {
                self.verified = exact && iteration == 1;
                return Ok(());
            }
            if crawls >= CRAWL_LIMIT {
                return Err(self.not_converged(iteration, r, tolerance, failed_update));
            }
            if r < best {
                best = r;
                best_iteration = iteration;
            } else if stall_limit > 0 && iteration - best_iteration >= stall_limit {
                return Err(self.not_converged(iteration, r, tolerance, failed_update));
            }
        }
        Err(self.not_converged(max_iterations, r, capped, failed_update))
    }

    /// The residual tolerance atol + rtol·‖g₀‖ (`tolerance`) at the current iterate v, capped
    /// at atol + rtol·[`GUESS_RESIDUAL_CAP`]·‖v‖.
    pub(super) fn capped_tolerance<P: NonlinearProblem>(&self, problem: &P, s: &NewtonSettings, tolerance: f64) -> f64 {
        let cap = s.residual_atol + s.residual_rtol * GUESS_RESIDUAL_CAP * problem.step_norm(&self.v);
        tolerance.min(cap)
    }

    /// [`NewtonSettings::predicted_convergence`]: after the first solve of an iteration with a
    /// held factorization whose contraction θ < 1 was observed, takes the update v + Δv as the
    /// root when θ/(1 − θ)·‖Δv‖ ≤ update_atol + update_rtol·‖v + Δv‖ — the update test with
    /// the carried rate instead of one measured at the cost of a residual (CVODE's test,
    /// Hindmarsh et al., *ACM TOMS* 31, 2005, §2.1). Returns whether it did; the residual at
    /// the root is then not known ([`Newton::residual`] holds the one at the guess).
    fn predicts_convergence<P: NonlinearProblem>(
        &mut self,
        problem: &P,
        s: &NewtonSettings,
        linear: bool,
        global: bool,
    ) -> bool {
        let plain = matches!(s.globalization, Globalization::None | Globalization::Merit);
        let Some(theta) = self.rate else { return false };
        if !s.predicted_convergence || !s.modified_newton || !s.update_test || linear || global || s.definite || !plain
        {
            return false;
        }
        if theta.is_nan() || theta >= 1.0 {
            return false;
        }
        for ((t, vk), dk) in self.trial.iter_mut().zip(&self.v).zip(&self.dir) {
            *t = vk + dk;
        }
        let estimate = theta / (1.0 - theta) * problem.step_norm(&self.dir);
        let allowed = s.update_atol + s.update_rtol * problem.step_norm(&self.trial);
        if estimate <= allowed {
            std::mem::swap(&mut self.v, &mut self.trial);
            return true;
        }
        false
    }

    /// The update test's estimate of the error left after the last update, and what it must
    /// not exceed: θ/(1 − θ)·‖Δv‖ against update_atol + update_rtol·‖v‖, θ the observed
    /// contraction (Hairer & Wanner, *Solving ODEs II*, §IV.8). A contraction θ ≥ 1 carries no
    /// rate: it happens once the residual stagnates at its rounding level, where the update
    /// itself, ‖Δv‖, is the estimate (the residual test must pass too, so it is never used
    /// while Newton is still far from the root). With θ/(1 − θ) = ∞ there, a residual of
    /// 1.4e-9 under a tolerance of 0.14 was reported as not converged.
    pub(super) fn update_error<P: NonlinearProblem>(
        &mut self,
        problem: &P,
        s: &NewtonSettings,
        contraction: f64,
    ) -> (f64, f64) {
        let rate = if contraction < 1.0 { contraction / (1.0 - contraction) } else { 1.0 };
        (rate * self.update_norm(problem), s.update_atol + s.update_rtol * problem.step_norm(&self.v))
    }

    /// The error of an unconverged solve: the update test's figures when the residual passed
    /// and only the update test failed, else the residual's.
    pub(super) fn not_converged(
        &self,
        iterations: usize,
        residual: f64,
        tolerance: f64,
        failed_update: Option<(f64, f64)>,
    ) -> NonlinearError {
        match failed_update {
            Some((update, update_tolerance)) => {
                NonlinearError::UpdateNotConverged { iterations, residual, update, update_tolerance }
            }
            None => NonlinearError::NotConverged { iterations, residual, tolerance },
        }
    }

    /// The check of a single-iteration step v₁ = v₀ + Δv, which is not a converged root: with a
    /// potential Φ (the incremental potential of a variational time step), Φ(v₁) must not
    /// exceed Φ(v₀) by more than [`STEP_CHECK_RTOL`]·(|Φ(v₀)| + |Φ(v₁)|) — a Newton step on a
    /// convex Φ lowers it by about ½ΔvᵀAΔv, so a rise means the linearization was not valid
    /// over the step; without one, ‖g(v₁)‖ ≤ (1 + [`STEP_CHECK_RTOL`])·‖g(v₀)‖. A non-finite
    /// value fails too. Costs one potential pair or one residual.
    fn check_single_step<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        r: f64,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        for ((t, vk), dk) in self.trial.iter_mut().zip(&self.v).zip(&self.dir) {
            *t = vk + dk;
        }
        let (quantity, before, after, allowed) = if problem.has_potential() {
            let before = problem.potential(&self.v);
            let after = problem.potential(&self.trial);
            (CheckedQuantity::Potential, before, after, before + STEP_CHECK_RTOL * (before.abs() + after.abs()))
        } else {
            let after = problem.residual(&self.trial, &mut self.g_trial);
            stats.residual_evaluations += 1;
            stats.residuals.push(after);
            stats.residual = after;
            (CheckedQuantity::Residual, r, after, (1.0 + STEP_CHECK_RTOL) * r)
        };
        if after.is_finite() && after <= allowed {
            return Ok(());
        }
        Err(NonlinearError::StepCheckFailed { quantity, before, after })
    }

    /// The problem's round-off floor at the current iterate, from the held matrix (0 when none
    /// is held).
    pub(super) fn roundoff_floor<P: NonlinearProblem>(&mut self, problem: &mut P) -> f64 {
        match self.system.assembled() {
            Some(m) => problem.roundoff_floor(&self.v, &self.g, m),
            None => 0.0,
        }
    }

    /// The step of a linear problem whose matrix is held and was verified: g(v) = A·v + g(0)
    /// exactly, so v₁ = −A⁻¹·g(0) is one residual and one solve. The residual at v₁ is not
    /// evaluated — the factorization's first step showed that it is at rounding level, and
    /// nothing it depends on has changed since.
    fn reused_linear_step<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        self.v.fill(0.0);
        let r = problem.residual(&self.v, &mut self.g);
        stats.residual_evaluations += 1;
        stats.residuals.clear();
        stats.residuals.push(r);
        stats.residual = r;
        if !r.is_finite() {
            let (quantity, tolerance) = (NonFiniteQuantity::Residual, s.residual_atol);
            return Err(NonlinearError::NonFinite { quantity, iteration: 0, residual: r, tolerance });
        }
        stats.factorization_reuses += 1;
        stats.linear_solver = self.system.kind();
        self.system
            .solve(&self.g, &mut self.v, &mut self.rhs, &self.cg_weights, 0.0, stats)
            .map_err(|source| NonlinearError::LinearSolve { source, iteration: 1 })?;
        stats.iterations += 1;
        Ok(())
    }

    /// ‖Δv‖ of the update just taken (`trial` holds the previous iterate after the swap).
    pub(super) fn update_norm<P: NonlinearProblem>(&mut self, problem: &P) -> f64 {
        for ((d, v), old) in self.dir.iter_mut().zip(&self.v).zip(&self.trial) {
            *d = v - old;
        }
        problem.step_norm(&self.dir)
    }
}

#[cfg(test)]
#[path = "newton_tests.rs"]
mod tests;
