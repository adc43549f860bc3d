//! Quasi-Newton (L-BFGS) with a prefactored initial Hessian, for a bounded cost per solve:
//! the building block of issue 10's budgeted mode (Liu, Bouaziz & Kavan 2017, *Quasi-Newton
//! Methods for Real-Time Simulation of Hyperelastic Materials*, ACM TOG 36(3)).
//!
//! On a problem with a potential Φ (∇Φ = g), each iteration takes the L-BFGS direction
//! d = −H·g by the two-loop recursion (Nocedal & Wright, *Numerical Optimization*, Alg. 7.4)
//! over the last `memory` pairs (s, y) = (Δv, Δg), with H₀ = A₀⁻¹, A₀ the problem's constant
//! matrix ([`NonlinearProblem::write_constant_matrix`]) factorized once and kept while the
//! problem's [`MatrixKey`] and weights stay the same — across solves, so that a time step costs
//! triangular solves and residuals, never a factorization. The two latest factorizations are
//! kept (a halved step alternates between h/2 and h). An isotropic A₀ — Liu's matrix is
//! L ⊗ I over the coordinates — is factorized through its scalar L
//! ([`crate::linsolve::KroneckerSolver`]): about D³ cheaper, and each solve D times cheaper. The step along d is accepted by
//! Armijo backtracking on Φ; a direction that does not descend restarts the memory. The solve
//! stops at the residual tolerance or after the iteration budget, and reports the residual
//! reached either way: a budgeted solve is not an error.
//!
//! The initial Hessian is that constant matrix ([`InitialHessian::Constant`], Liu et al.
//! 2013's M + h²·Σ k·(A_i A_iᵀ ⊗ I) for springs, factorized once per step size and topology),
//! the definite system matrix at the start of the solve that factorizes it, kept as long
//! ([`InitialHessian::Frozen`]), or the definite system matrix at the start of every solve
//! ([`InitialHessian::SolveStart`], one factorization per solve, closest to the Hessian).
//!
//! The budgeted mode of the implicit integrators
//! ([`crate::integrator::implicit::NonlinearSolverKind::QuasiNewton`]) runs it and puts the
//! energy guard on top, since a solve stopped by its budget is not converged.
//!
//! Not covered: problems without a potential (the line search needs Φ), iterative linear
//! solvers for A₀.

use super::linear_system::LinearSystem;
use super::{LinearSolverChoice, NonFiniteQuantity, NonlinearError, NonlinearProblem, SolveStats};
use crate::linsolve::{CscRef, SparseDirectSolver};
use crate::setters::chainable_setters;

/// Which matrix is L-BFGS's initial Hessian A₀.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialHessian {
    /// The problem's constant matrix ([`NonlinearProblem::write_constant_matrix`]; for springs
    /// Liu et al. 2013's Laplacian M + h²·Σ k·(A_i A_iᵀ ⊗ I)), factorized once and kept across
    /// solves while the [`MatrixKey`](super::MatrixKey) and weights hold (the default).
    #[default]
    Constant,
    /// The definite (projected) system matrix at the guess of the solve that factorizes it,
    /// kept across later solves like [`InitialHessian::Constant`] (a stale Hessian).
    Frozen,
    /// The definite (projected) system matrix at the guess of every solve: one factorization
    /// per solve.
    SolveStart,
}

/// Options of a quasi-Newton solve. Plain data; every field has a documented default.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct QuasiNewtonSettings {
    /// Pairs (s, y) kept (default 8; 0 keeps 1, and at most [`MAX_MEMORY`]).
    pub memory: usize,
    /// Iteration budget per solve (default 20).
    pub max_iterations: usize,
    /// Absolute residual tolerance, in the problem's residual norm (default 1e-9).
    pub residual_atol: f64,
    /// Residual tolerance relative to the residual at the guess (default 1e-6).
    pub residual_rtol: f64,
    /// Halvings of the step per line search (default 12).
    pub max_backtracks: usize,
    /// Linear solver of A₀ (default [`LinearSolverChoice::Direct`]; a direct solver only:
    /// CG would need the problem's weights in every solve, so [`LinearSolverChoice::Pcg`] is
    /// taken as `Direct`).
    pub linear_solver: LinearSolverChoice,
    /// The initial Hessian (default [`InitialHessian::Constant`]).
    pub initial_hessian: InitialHessian,
}

chainable_setters!(QuasiNewtonSettings {
    memory: usize,
    max_iterations: usize,
    residual_atol: f64,
    residual_rtol: f64,
    max_backtracks: usize,
    linear_solver: LinearSolverChoice,
    initial_hessian: InitialHessian,
});

impl Default for QuasiNewtonSettings {
    fn default() -> Self {
        Self {
            memory: 8,
            max_iterations: 20,
            residual_atol: 1e-9,
            residual_rtol: 1e-6,
            max_backtracks: 12,
            linear_solver: LinearSolverChoice::Direct,
            initial_hessian: InitialHessian::Constant,
        }
    }
}

/// Most pairs a solve keeps, whatever [`QuasiNewtonSettings::memory`] asks: the ring of pairs is
/// allocated whole (2·n·memory values), so `memory` = usize::MAX overflowed its size (a panic)
/// and any absurd value would allocate without bound. L-BFGS memories are 3–20 in practice.
pub const MAX_MEMORY: usize = 1024;

/// How a quasi-Newton solve ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuasiNewtonOutcome {
    /// Iterations done (each one solve with A₀ and at least one residual).
    pub iterations: usize,
    /// The residual norm reached.
    pub residual: f64,
    /// The tolerance it was tested against.
    pub tolerance: f64,
    /// True when the residual reached the tolerance; false when the budget ran out first.
    pub converged: bool,
}

/// Relative difference of the matrix parameters (h and the scheme's coefficients) below which a
/// held A₀ is reused: rounding, not another step size.
const SAME_KEY: f64 = 1e-9;

/// Factorizations of A₀ kept at most: the current one and three earlier (h, h/2, and
/// budgeted BDF2's two coefficients). A factorization of Liu's scalar L is small.
const HELD_FACTORIZATIONS: usize = 4;

/// Armijo's sufficient-decrease constant c₁ of the line search on Φ.
const ARMIJO: f64 = 1e-4;

/// Relative slack of Φ below which it is flat to rounding (the approximate Armijo test
/// applies, as in Newton's line search).
const ENERGY_SLACK: f64 = 1e-12;

/// L-BFGS with a prefactored initial Hessian (module docs of `quasi_newton`). All vectors are
/// owned and sized by [`QuasiNewton::resize`]: a solve allocates nothing once sized.
#[derive(Default)]
pub struct QuasiNewton {
    system: LinearSystem,
    /// Earlier factorizations, most recent first (up to [`HELD_FACTORIZATIONS`] − 1), kept so
    /// that steps alternating between a few A₀ — a step halved by the energy guard (h/2, then
    /// h again), budgeted BDF2 retrying a step as backward Euler (γ = 1 instead of 2/3) —
    /// refactor none of them.
    previous: Vec<LinearSystem>,
    v: Vec<f64>,
    g: Vec<f64>,
    g_new: Vec<f64>,
    dir: Vec<f64>,
    q: Vec<f64>,
    trial: Vec<f64>,
    rhs: Vec<f64>,
    /// `memory` rows of s and of y, a ring starting at `oldest`.
    s: Vec<f64>,
    y: Vec<f64>,
    rho: Vec<f64>,
    alpha: Vec<f64>,
    pairs: usize,
    oldest: usize,
    memory: usize,
    /// Where the last solve stopped when its budget ran out, for [`QuasiNewton::resume`].
    stopped: Option<Stopped>,
}

/// The line search's state at an iterate a solve's budget stopped at: Φ and ‖g‖ there (g itself
/// and the pairs stay in the solver), and the tolerance of the solve.
#[derive(Clone, Copy, Debug)]
struct Stopped {
    phi: f64,
    residual: f64,
    tolerance: f64,
}

impl QuasiNewton {
    /// A solver (sized on the first solve).
    pub fn new() -> Self {
        Self::default()
    }

    /// Drops the held factorization of A₀.
    pub fn reset(&mut self) {
        self.system.invalidate();
        self.previous.iter_mut().for_each(LinearSystem::invalidate);
        self.stopped = None;
    }

    /// The last iterate of the last solve.
    pub fn solution(&self) -> &[f64] {
        &self.v
    }

    /// The initial Hessian A₀ last written (full CSC over the unknowns), if any.
    pub fn initial_matrix(&self) -> Option<CscRef<'_>> {
        self.system.matrix()
    }

    /// The direct solver of A₀, for diagnostics.
    pub fn direct_solver(&self) -> &SparseDirectSolver {
        self.system.direct()
    }

    /// Sizes every buffer for `n` unknowns and `memory` pairs (clamped to 1..=[`MAX_MEMORY`]).
    pub fn resize(&mut self, n: usize, memory: usize) {
        let memory = memory.clamp(1, MAX_MEMORY);
        for b in [&mut self.v, &mut self.g, &mut self.g_new, &mut self.dir, &mut self.q, &mut self.trial, &mut self.rhs]
        {
            b.resize(n, 0.0);
        }
        self.s.resize(n * memory, 0.0);
        self.y.resize(n * memory, 0.0);
        self.rho.resize(memory, 0.0);
        self.alpha.resize(memory, 0.0);
        self.memory = memory;
    }

    /// Minimizes the problem's potential from `guess` until ‖g‖ ≤ atol + rtol·‖g(guess)‖ or
    /// the budget is spent; the last iterate is [`QuasiNewton::solution`]. A line search that
    /// finds no decrease after the first iteration also ends the solve, unconverged, at the
    /// iterate reached. Errors: a problem without a potential
    /// ([`NonlinearError::LineSearchFailed`] at iteration 0), a non-finite residual, a failed
    /// factorization of A₀, or no decrease in the first iteration.
    pub fn solve<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        guess: &[f64],
        settings: &QuasiNewtonSettings,
        stats: &mut SolveStats,
    ) -> Result<QuasiNewtonOutcome, NonlinearError> {
        let n = problem.len();
        let memory = settings.memory.clamp(1, MAX_MEMORY);
        if self.v.len() != n || self.memory != memory {
            self.resize(n, memory);
        }
        self.v.copy_from_slice(guess);
        self.pairs = 0;
        self.oldest = 0;
        self.stopped = None;
        let r = problem.residual(&self.v, &mut self.g);
        stats.residual_evaluations += 1;
        stats.residuals.push(r);
        stats.residual = r;
        let tolerance = settings.residual_atol + settings.residual_rtol * r;
        if !r.is_finite() {
            return Err(non_finite(NonFiniteQuantity::Residual, 0, r, tolerance));
        }
        if r <= tolerance || n == 0 {
            return Ok(QuasiNewtonOutcome { iterations: 0, residual: r, tolerance, converged: true });
        }
        if !problem.has_potential() {
            return Err(NonlinearError::LineSearchFailed { iteration: 0, residual: r });
        }
        self.prepare_initial_hessian(problem, settings, stats)?;
        let phi = problem.potential(&self.v);
        self.iterate(problem, settings, stats, Stopped { phi, residual: r, tolerance }, true)
    }

    /// Continues the last solve, whose budget ran out, for another `settings.max_iterations`
    /// iterations from the iterate it stopped at, with its pairs, A₀ and tolerance: the
    /// iterates are those of one solve with the budgets added. `problem` must be the problem
    /// of that solve. `None` (nothing done) when the last solve converged, stalled or failed,
    /// or after [`QuasiNewton::reset`].
    pub fn resume<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        settings: &QuasiNewtonSettings,
        stats: &mut SolveStats,
    ) -> Result<Option<QuasiNewtonOutcome>, NonlinearError> {
        let Some(at) = self.stopped.take() else {
            return Ok(None);
        };
        self.iterate(problem, settings, stats, at, false).map(Some)
    }

    /// Up to `settings.max_iterations` L-BFGS iterations from `self.v` (Φ, ‖g‖ and the
    /// tolerance in `at`); `first` when the first of them starts the solve (a line search
    /// finding no decrease there is an error, later it ends the solve at the iterate reached).
    fn iterate<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        settings: &QuasiNewtonSettings,
        stats: &mut SolveStats,
        at: Stopped,
        first: bool,
    ) -> Result<QuasiNewtonOutcome, NonlinearError> {
        let Stopped { mut phi, residual: mut r, tolerance } = at;
        let outcome =
            |iterations, residual, converged| QuasiNewtonOutcome { iterations, residual, tolerance, converged };
        for iteration in 1..=settings.max_iterations {
            self.direction(stats, tolerance)?;
            let mut slope = dot(&self.g, &self.dir);
            if slope.is_nan() || slope >= 0.0 {
                // Not a descent direction (curvature pairs gone stale): restart from −A₀⁻¹g.
                self.pairs = 0;
                self.direction(stats, tolerance)?;
                slope = dot(&self.g, &self.dir);
                if slope.is_nan() || slope >= 0.0 {
                    return Err(NonlinearError::LineSearchFailed { iteration, residual: r });
                }
            }
            let (mut step, mut accepted) = (1.0, None);
            for backtrack in 0..=settings.max_backtracks {
                for ((t, v), d) in self.trial.iter_mut().zip(&self.v).zip(&self.dir) {
                    *t = v + step * d;
                }
                let phi_trial = problem.potential(&self.trial);
                let armijo = phi_trial <= phi + ARMIJO * step * slope;
                // Where Φ is flat to rounding, the approximate Armijo condition on the
                // directional derivative, g(trial)·d ≤ (2c₁ − 1)·g·d (Hager & Zhang 2005).
                if phi_trial.is_finite() && (armijo || phi_trial <= phi + ENERGY_SLACK * phi.abs()) {
                    let r_trial = problem.residual(&self.trial, &mut self.g_new);
                    stats.residual_evaluations += 1;
                    if armijo || !r_trial.is_finite() || dot(&self.g_new, &self.dir) <= (2.0 * ARMIJO - 1.0) * slope {
                        accepted = Some((phi_trial, r_trial));
                        break;
                    }
                }
                if backtrack < settings.max_backtracks {
                    stats.line_search_backtracks += 1;
                    step *= 0.5;
                }
            }
            let Some((phi_new, r_new)) = accepted else {
                if first && iteration == 1 {
                    return Err(NonlinearError::LineSearchFailed { iteration, residual: r });
                }
                // Stalled (Φ resolves no further decrease): the iterate reached is the result.
                return Ok(outcome(iteration - 1, r, false));
            };
            stats.iterations += 1;
            stats.residuals.push(r_new);
            stats.residual = r_new;
            if !r_new.is_finite() {
                return Err(non_finite(NonFiniteQuantity::Residual, iteration, r_new, tolerance));
            }
            self.push_pair();
            std::mem::swap(&mut self.v, &mut self.trial);
            std::mem::swap(&mut self.g, &mut self.g_new);
            (phi, r) = (phi_new, r_new);
            if r <= tolerance {
                return Ok(outcome(iteration, r, true));
            }
        }
        self.stopped = Some(Stopped { phi, residual: r, tolerance });
        Ok(outcome(settings.max_iterations, r, false))
    }

    /// Factorizes A₀ unless the one held is for the same key and weights.
    fn prepare_initial_hessian<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        settings: &QuasiNewtonSettings,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        let key = problem.matrix_key();
        let keep = settings.initial_hessian != InitialHessian::SolveStart;
        // A₀ only preconditions L-BFGS: one held for a step size equal to this one up to rounding
        // (a halved step's last sub-step, t_end − t, against h/2) serves as well.
        // A₀ is solved with a direct solver only: CG is called without the problem's weights
        // here, and with empty weights its stopping test passed at dir = 0 — every solve then
        // failed its first line search, reported as Newton not converging. PCG asks for Cholesky.
        let solver = match settings.linear_solver {
            LinearSolverChoice::Pcg(_) => LinearSolverChoice::Direct,
            direct => direct,
        };
        let held = |s: &LinearSystem| s.holds_near(key, true, solver, problem.weights(), SAME_KEY);
        if keep && held(&self.system) {
            stats.factorization_reuses += 1;
            return Ok(());
        }
        if keep {
            if let Some(k) = self.previous.iter().position(held) {
                // The held one becomes current; the current one moves to the front of the rest.
                let found = self.previous.remove(k);
                self.previous.insert(0, std::mem::replace(&mut self.system, found));
                stats.factorization_reuses += 1;
                return Ok(());
            }
        }
        // Factorize into the least recently used slot once all are taken.
        let spare = if self.previous.len() + 1 < HELD_FACTORIZATIONS {
            LinearSystem::default()
        } else {
            self.previous.pop().unwrap_or_default()
        };
        let current = std::mem::replace(&mut self.system, spare);
        if current.kind().is_some() {
            self.previous.reserve_exact(HELD_FACTORIZATIONS);
            self.previous.insert(0, current);
        }
        let start = std::time::Instant::now();
        self.system.fit(problem.pattern());
        if settings.initial_hessian == InitialHessian::Constant {
            problem.write_constant_matrix(&self.v, self.system.values_mut());
        } else {
            problem.write_matrix(&self.v, true, self.system.values_mut());
        }
        stats.matrix_assemblies += 1;
        stats.time_assembly += start.elapsed();
        // A₀ is symmetric whenever the problem's definite matrix is, even where the exact
        // matrix is not (springs' dampers): Cholesky then applies.
        let symmetric = problem.is_symmetric() || self.system.values_are_symmetric();
        self.system
            .factor(key, true, solver, symmetric, problem.weights(), stats)
            .map_err(|source| NonlinearError::LinearSolve { source, iteration: 0 })?;
        Ok(())
    }

    /// dir = −H·g by the two-loop recursion with H₀ = A₀⁻¹.
    fn direction(&mut self, stats: &mut SolveStats, tolerance: f64) -> Result<(), NonlinearError> {
        let n = self.g.len();
        self.q.copy_from_slice(&self.g);
        for k in (0..self.pairs).rev() {
            let slot = (self.oldest + k) % self.memory;
            let s = &self.s[slot * n..(slot + 1) * n];
            let y = &self.y[slot * n..(slot + 1) * n];
            let a = self.rho[slot] * dot(s, &self.q);
            self.alpha[slot] = a;
            for (qk, yk) in self.q.iter_mut().zip(y) {
                *qk -= a * yk;
            }
        }
        // dir = −A₀⁻¹q (the linear system solves A·dir = −rhs; the weights are CG's only).
        self.system
            .solve(&self.q, &mut self.dir, &mut self.rhs, &[], tolerance, stats)
            .map_err(|source| NonlinearError::LinearSolve { source, iteration: stats.iterations })?;
        // The second loop on z = −dir, kept negated.
        for k in 0..self.pairs {
            let slot = (self.oldest + k) % self.memory;
            let s = &self.s[slot * n..(slot + 1) * n];
            let y = &self.y[slot * n..(slot + 1) * n];
            let beta = self.rho[slot] * -dot(y, &self.dir);
            let c = self.alpha[slot] - beta;
            for (dk, sk) in self.dir.iter_mut().zip(s) {
                *dk -= c * sk;
            }
        }
        Ok(())
    }

    /// Stores (s, y) = (trial − v, g_new − g) when its curvature sᵀy is positive (a pair
    /// without curvature is dropped, so that H stays positive definite).
    fn push_pair(&mut self) {
        let (mut sy, mut ss, mut yy) = (0.0, 0.0, 0.0);
        for k in 0..self.v.len() {
            let (sk, yk) = (self.trial[k] - self.v[k], self.g_new[k] - self.g[k]);
            sy += sk * yk;
            ss += sk * sk;
            yy += yk * yk;
        }
        if sy.is_nan() || sy <= f64::EPSILON * (ss * yy).sqrt() {
            return;
        }
        let n = self.v.len();
        let slot = if self.pairs < self.memory { (self.oldest + self.pairs) % self.memory } else { self.oldest };
        let (s, y) = (&mut self.s[slot * n..(slot + 1) * n], &mut self.y[slot * n..(slot + 1) * n]);
        for k in 0..n {
            s[k] = self.trial[k] - self.v[k];
            y[k] = self.g_new[k] - self.g[k];
        }
        self.rho[slot] = 1.0 / sy;
        if self.pairs < self.memory {
            self.pairs += 1;
        } else {
            self.oldest = (self.oldest + 1) % self.memory;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn non_finite(quantity: NonFiniteQuantity, iteration: usize, residual: f64, tolerance: f64) -> NonlinearError {
    NonlinearError::NonFinite { quantity, iteration, residual, tolerance }
}

#[cfg(test)]
#[path = "quasi_newton_tests.rs"]
mod tests;
