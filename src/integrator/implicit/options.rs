pub use crate::nonlinear::{InitialHessian, LinearSolverChoice, PcgOptions, QuasiNewtonSettings};
use crate::setters::chainable_setters;

/// Which nonlinear solver backward Euler and BDF2 run on their step
/// ([`NewtonOptions::solver`]; the other implicit schemes always run Newton).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NonlinearSolverKind {
    /// Newton's method to the tolerances of [`NewtonOptions`] (the default): a step either
    /// converges or fails.
    #[default]
    Newton,
    /// The **budgeted mode** for animation: L-BFGS on the incremental potential with a
    /// constant, prefactored initial Hessian ([`crate::nonlinear::QuasiNewton`]; Liu, Bouaziz
    /// & Kavan 2017, with Liu et al. 2013's M + h²·Σ k·(A_i A_iᵀ ⊗ I) for springs), at most
    /// `max_iterations` iterations per step (the budget). A step whose budget runs out returns
    /// the iterate it reached — not an error — with the residual reached, the tolerance and
    /// [`crate::integrator::StepStats::unconverged_solves`] reported; every step is then
    /// checked by the energy guard ([`super::StepEnergy`]) and halved or refused when it
    /// created energy. The tolerances are [`NewtonOptions::residual_rtol`] and
    /// [`NewtonOptions::residual_atol`] (the settings' own are not read); `memory`,
    /// `max_iterations`, `max_backtracks`, `initial_hessian` and `linear_solver` (direct or LU)
    /// are the settings'. Scenes without an incremental potential (a time-dependent or
    /// non-Rayleigh force) and linear scenes (one exact step) are solved by Newton.
    QuasiNewton(QuasiNewtonSettings),
}

impl NonlinearSolverKind {
    /// Command-line names: `newton`, `quasi-newton`.
    pub const NAMES: &'static [&'static str] = &["newton", "quasi-newton"];

    /// Parses a command-line name (see [`NonlinearSolverKind::NAMES`]); quasi-Newton with
    /// default settings, `budget` iterations per step when given.
    pub fn from_name(name: &str, budget: Option<usize>) -> Option<Self> {
        match name {
            "newton" => Some(Self::Newton),
            "quasi-newton" | "qn" | "lbfgs" => {
                let settings = QuasiNewtonSettings::default();
                Some(Self::QuasiNewton(settings.max_iterations(budget.unwrap_or(settings.max_iterations))))
            }
            _ => None,
        }
    }

    /// The budgeted mode with `budget` iterations per step and default settings otherwise.
    pub fn quasi_newton(budget: usize) -> Self {
        Self::QuasiNewton(QuasiNewtonSettings::default().max_iterations(budget))
    }
}

/// Options of the Newton solve inside every implicit step. Plain data; every field has a
/// documented default. The struct is `#[non_exhaustive]` (new fields are not breaking changes):
/// start from [`NewtonOptions::default()`] and set fields with the chainable setters of the same
/// name, or assign them (`options.max_iterations = 20`).
///
/// **Norms.** With M the lumped mass over the free DOFs and M_tot = Σ m_k, the residual
/// g = M(v − v_b) − h_f·f is measured as ‖g‖ = √(Σ g_k²/m_k / M_tot) and an update Δv as
/// ‖Δv‖ = √(Σ m_k Δv_k² / M_tot). Both are in **m/s**: the mass-weighted RMS of the velocity
/// change M⁻¹g the residual asks for, and of the velocity update.
///
/// **Convergence** after an update Δv needs both
/// ‖g‖ ≤ `residual_atol` + `residual_rtol`·min(‖g₀‖, 10³·‖v‖) (g₀: residual at the initial
/// guess; the cap, [`crate::nonlinear::GUESS_RESIDUAL_CAP`], keeps an absurd guess — BDF2's
/// extrapolation at h = 10⁶ s — from loosening the test) and
/// θ/(1 − θ)·‖Δv‖ ≤ `update_atol` + `update_rtol`·‖v‖, where θ = ‖g_new‖/‖g_old‖ is the observed
/// contraction: the left-hand side estimates the velocity error left after the update
/// (Hairer & Wanner, *Solving ODEs II*, §IV.8), so a fast-contracting Newton step passes it
/// even when Δv itself is large, and a stagnating one (θ → 1) never does. The update test is skipped only where one exact
/// Newton step solves the system (linear scene, direct solver). At the initial guess, before any
/// update, the residual test alone decides — then no matrix is assembled or factored. A
/// residual below its own rounding level (16·ε times the norm of the terms it is summed from,
/// h_f·(|K|·|x| + |D|·|u|) estimated from the assembled A) also passes the residual test, so that a
/// tolerance below round-off cannot make a solved step fail.
///
/// ```
/// use stiff::prelude::*;
///
/// // Tighter than the default, no line search, and fail instead of halving the step.
/// let options = NewtonOptions::default()
///     .residual_rtol(1e-10)
///     .max_iterations(20)
///     .line_search(false)
///     .adaptive_halving(false);
/// let mut chain: ParticleSystem<2> = Chain::new(10).stiffness(1e4).build()?;
/// let mut scheme = BackwardEuler::new(options);
/// let stats = chain.step(&mut scheme, 0.01)?;
/// assert!(stats.newton_iterations >= 1 && stats.newton_iterations <= 20);
/// assert_eq!(stats.step_halvings, 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct NewtonOptions {
    /// Relative residual tolerance, against the residual at the initial guess (default 1e-6).
    pub residual_rtol: f64,
    /// Absolute residual tolerance in m/s (default 1e-9).
    pub residual_atol: f64,
    /// Relative tolerance of the estimated velocity error, against ‖v‖ (default 1e-5).
    pub update_rtol: f64,
    /// Absolute tolerance of the estimated velocity error in m/s (default 1e-8).
    pub update_atol: f64,
    /// Newton iterations (linear solves) per step before giving up (default 40; a solve whose
    /// residual search crawls stops after [`crate::nonlinear::CRAWL_LIMIT`] such iterations).
    pub max_iterations: usize,
    /// Globalize with a line search (default true): on the incremental potential when the
    /// scene is variational and the direction descends, otherwise on the residual norm.
    /// Linear scenes never search (one Newton step is exact).
    pub line_search: bool,
    /// Step halvings per line search (default 12, so steps down to 2⁻¹² are tried).
    pub max_backtracks: usize,
    /// Modified Newton (default false): reuse the last factorization across iterations and
    /// steps while the contraction ratio ‖g_{k+1}‖/‖g_k‖ stays at or below
    /// `modified_newton_contraction`; refactor when it exceeds it, and whenever h, the
    /// scheme's coefficients, the masses or the topology changed.
    pub modified_newton: bool,
    /// Contraction ratio above which modified Newton refactors (default 0.5).
    pub modified_newton_contraction: f64,
    /// With modified Newton, keep a factorization of A = M − α·h₀·D − β·h₀²·K for a step h
    /// while |h/h₀ − 1| ≤ this ratio (default 0: only the same h). The stale A then only slows
    /// Newton down, and the contraction rule above refactors when it slows down too much —
    /// CVODE's policy with its dgmax = 0.3 (Hindmarsh et al., *ACM TOMS* 31, 2005). Error-controlled
    /// stepping ([`crate::integrator::adaptive`]) uses 0.3, so that small step-size changes do
    /// not refactor.
    pub reuse_step_ratio: f64,
    /// Ask forces for a negative semi-definite K (springs clamp their compressed cross term),
    /// so that A stays positive definite and Cholesky always applies (default false). Newton
    /// then uses an approximate Jacobian and converges linearly near compressed springs.
    pub project_definite: bool,
    /// Projected Newton while far from the root (default false): on a variational scene each
    /// iteration of the global phase solves with the definite (projected) matrix and searches
    /// the incremental potential, and exact Newton takes over once a full step halves the
    /// residual ([`crate::nonlinear::Globalization::Projected`]). Only with `line_search`.
    pub projected_newton: bool,
    /// Linear solver (default [`LinearSolverChoice::Direct`]).
    pub linear_solver: LinearSolverChoice,
    /// Fill fraction nnz/dim² of the coupled Jacobian pattern above which the direct solvers
    /// factorize densely with faer's dense kernels (reported as
    /// [`crate::linsolve::LinearSolverKind::Dense`]; patterns below
    /// [`crate::linsolve::DENSE_MIN_DIM`] rows stay sparse). Default
    /// [`crate::linsolve::DEFAULT_DENSE_FRACTION`] (0.25); above 1 never, 0 always.
    pub dense_fraction: f64,
    /// On a linear scene with fixed h, factor A once and reuse it in every later step
    /// (default true; off only to measure what the reuse saves).
    pub reuse_linear_factorization: bool,
    /// When Newton or the linear solve fails, retry the step as sub-steps of half the size
    /// (again halving on failure) so that it still ends at t + h (default true: a large step
    /// on a stiff, strongly nonlinear scene then costs more instead of failing; every halving
    /// is counted in `StepStats::step_halvings`). A non-finite force is never retried.
    pub adaptive_halving: bool,
    /// Halvings allowed per step in adaptive mode (default 10: sub-steps down to h/1024).
    pub max_halvings: usize,
    /// Trust-region Newton instead of the line search (default false; only with
    /// `line_search`, and before `projected_newton`): each iteration minimizes the quadratic
    /// model of the incremental potential by Steihaug–Toint CG on the exact A, preconditioned by
    /// the Cholesky factor of the definite (projected) matrix, inside a region in that matrix's
    /// norm ([`crate::nonlinear::Globalization::TrustRegion`]). One factorization per iteration;
    /// a rejected step is re-solved with a smaller region (counted in
    /// `StepStats::line_search_backtracks`). Scenes without an incremental potential or with a
    /// non-symmetric A (dampers with `DampingJacobian::Full`) keep the line search.
    pub trust_region: bool,
    /// The nonlinear solver of backward Euler and BDF2 (default
    /// [`NonlinearSolverKind::Newton`]; [`NonlinearSolverKind::QuasiNewton`] is the budgeted
    /// mode for animation, checked by the energy guard). Other schemes ignore it.
    pub solver: NonlinearSolverKind,
    /// With `modified_newton`, accept the first update of a solve without evaluating the
    /// residual at it when the contraction θ observed in an earlier solve with the same
    /// factorization bounds the error it leaves: θ/(1 − θ)·‖Δv‖ within the update test
    /// (CVODE's convergence test with its carried rate estimate, Hindmarsh et al., *ACM TOMS*
    /// 31, 2005, §2.1). Saves one force evaluation per converged step; default false (the
    /// variable-order BDF sets it: its error estimate sees what such a step leaves).
    pub predicted_convergence: bool,
    /// In the budgeted mode, how many more budgets a step the energy guard refuses gets before
    /// it is refused (default 1): L-BFGS continues from the iterate it stopped at, with its
    /// pairs and A₀ ([`crate::nonlinear::QuasiNewton::resume`]), and the guard checks again.
    /// A refusal otherwise costs the budget spent plus two half steps (and a factorization of
    /// A₀(h/2)); continuing costs one more budget and keeps the step whole. Counted in
    /// [`crate::integrator::StepStats::budget_extensions`].
    pub budget_extensions: usize,
    /// Mixed (primal–dual) Newton for stiff springs (default false): between Newton
    /// iterations, the geometric stiffness of each spring — the (τ/ℓ)(I − n̂n̂ᵀ) term of K —
    /// takes the tension linearized along the last update, τ = k(n̄·d − L) with n̄ the spring's
    /// direction at the previous iterate, instead of k(ℓ − L) at the current one, which a
    /// transverse move inflates by its second-order stretch (see
    /// [`crate::force::Force::set_tension_reference`]). The residual, the potential and the
    /// tolerances are unchanged; the first matrix of a solve takes the tension linearized from
    /// x(0) = x̂ (x_n for backward Euler). Near the root the two tensions agree to O(k·|Δx|²),
    /// so the local convergence stays quadratic. Fixed-step solves of more than one iteration
    /// only (linearized schemes take the exact matrix), on scenes whose system matrix is
    /// symmetric (with exact-direction dampers, `DampingJacobian::Full`, the damped chain at
    /// h = 0.1 took 13.1 iterations per step against 9.7 primal). On a scene with springs and the
    /// default `line_search` (without `trust_region` or `projected_newton`), mixed Newton
    /// takes **full steps**: a search on the primal merit (Φ or ‖g‖) refuses the transverse
    /// moves whose second-order stretch the mixed model ignores, and a solve that does not
    /// converge is halved like any other. Measured over 1 s of backward Euler
    /// (`cargo run --release --example newton_counts -- all default,default-mixed`, docs/newton-counts.txt):
    /// damped chain 5.20 / 4.20 / 3.05 Newton iterations per step at h = 0.1 / 1/30 / 0.01
    /// (6.40 / 4.67 / 3.19 primal), damped 16×16 cloth 4.77 (5.73), 32×32 cloth 7.00 (9.50).
    /// Not the default: without a merit test the full steps can end on another root of the
    /// step's equations than the globalized solvers' — on the undamped 16×16 cloth at h = 1/30
    /// (tests/trust_region.rs's scene) the second step's root is 2 cm/s from the one the line
    /// search and the trust region both reach (a saddle of the incremental potential, not its
    /// minimizer, when the sheet buckles).
    pub linearized_tension: bool,
    /// Give up a Newton solve once its residual has not fallen below the lowest value it
    /// reached for this many iterations (default 0: never), instead of running on to
    /// `max_iterations` — with `adaptive_halving` the halved step starts sooner. On the damped
    /// 32×32 cloth at h = 1/30 a second step's solve wandered 40 iterations before its
    /// halving (12: 9.23 Newton iterations per step over 1 s against 9.50), but on the 12×12
    /// one at h = 0.1 a solve that would have converged in 22 was halved (93 iterations over
    /// 1 s against 77): opt-in. Where nearly every frame halves — the 81×81 k = 10⁶ cloth at
    /// h = 1/30, which buckles in every frame — it pays: with `linearized_tension` and a limit
    /// of 6, 97.7 Newton iterations per frame over the first 10 frames instead of about 247
    /// (`cargo run --release --example implicit_cloth -- 81 10 1e-8 40 0 1 0 0 0 0 1 6`;
    /// docs/newton-counts.txt, "Session 10"). The trust region applies it too (since
    /// session 10).
    pub stall_limit: usize,
}

chainable_setters!(NewtonOptions {
    residual_rtol: f64,
    residual_atol: f64,
    update_rtol: f64,
    update_atol: f64,
    max_iterations: usize,
    line_search: bool,
    max_backtracks: usize,
    modified_newton: bool,
    modified_newton_contraction: f64,
    reuse_step_ratio: f64,
    project_definite: bool,
    projected_newton: bool,
    linear_solver: LinearSolverChoice,
    dense_fraction: f64,
    reuse_linear_factorization: bool,
    adaptive_halving: bool,
    max_halvings: usize,
    trust_region: bool,
    solver: NonlinearSolverKind,
    predicted_convergence: bool,
    budget_extensions: usize,
    linearized_tension: bool,
    stall_limit: usize,
});

impl NewtonOptions {
    /// Halvings a failed fixed step may take: `max_halvings` with `adaptive_halving`, else none
    /// ([`crate::integrator::Scheme::halving`]).
    pub(crate) fn halvings(&self) -> Option<usize> {
        self.adaptive_halving.then_some(self.max_halvings)
    }
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            residual_rtol: 1e-6,
            residual_atol: 1e-9,
            update_rtol: 1e-5,
            update_atol: 1e-8,
            max_iterations: 40,
            line_search: true,
            max_backtracks: 12,
            modified_newton: false,
            modified_newton_contraction: 0.5,
            reuse_step_ratio: 0.0,
            project_definite: false,
            projected_newton: false,
            linear_solver: LinearSolverChoice::Direct,
            dense_fraction: crate::linsolve::DEFAULT_DENSE_FRACTION,
            reuse_linear_factorization: true,
            adaptive_halving: true,
            max_halvings: 10,
            trust_region: false,
            solver: NonlinearSolverKind::Newton,
            predicted_convergence: false,
            budget_extensions: 1,
            linearized_tension: false,
            stall_limit: 0,
        }
    }
}
