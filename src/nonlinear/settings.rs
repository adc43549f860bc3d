use crate::linsolve::Preconditioner;
use crate::setters::chainable_setters;

/// How the Newton systems A·Δv = −g are solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverChoice {
    /// Sparse Cholesky, falling back to LDLᵀ when A is not positive definite and to LU on a
    /// zero pivot or a non-symmetric Jacobian (the default).
    #[default]
    Direct,
    /// Sparse LU with partial pivoting for every system.
    Lu,
    /// Preconditioned conjugate gradients: no factorization (see [`crate::linsolve::PcgSolver`]).
    Pcg(PcgOptions),
}

impl LinearSolverChoice {
    /// Command-line names: `direct`, `lu`, `pcg` (block-Jacobi), `pcg-jacobi`.
    pub const NAMES: &'static [&'static str] = &["direct", "lu", "pcg", "pcg-jacobi"];

    /// Parses a command-line name (see [`LinearSolverChoice::NAMES`]), PCG with default options.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "direct" | "cholesky" => Some(Self::Direct),
            "lu" => Some(Self::Lu),
            "pcg" | "pcg-block-jacobi" => Some(Self::Pcg(PcgOptions::default())),
            "pcg-jacobi" => {
                Some(Self::Pcg(PcgOptions { preconditioner: Preconditioner::Jacobi, ..Default::default() }))
            }
            _ => None,
        }
    }
}

impl std::str::FromStr for LinearSolverChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
            .ok_or_else(|| format!("unknown linear solver '{s}' (expected one of: {})", Self::NAMES.join(", ")))
    }
}

/// Options of the conjugate-gradient linear solver.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct PcgOptions {
    /// Preconditioner (default [`Preconditioner::BlockJacobi`]).
    pub preconditioner: Preconditioner,
    /// Iteration limit per linear solve (default 5000).
    pub max_iterations: usize,
    /// Forcing term η of inexact Newton: CG stops when its residual, in the Newton residual
    /// norm, is below max(η·‖g‖, 0.1·Newton tolerance) (default 1e-3).
    pub forcing: f64,
}

chainable_setters!(PcgOptions { preconditioner: Preconditioner, max_iterations: usize, forcing: f64 });

impl Default for PcgOptions {
    fn default() -> Self {
        Self { preconditioner: Preconditioner::BlockJacobi, max_iterations: 5000, forcing: 1e-3 }
    }
}

/// How Newton moves from an iterate along its direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Globalization {
    /// Take the full step.
    None,
    /// Root finding: the full step when it contracts the residual by half; otherwise an Armijo
    /// search on the potential along a descent direction (when the problem has one), else a
    /// backtracking search on the residual norm (see [`super::Newton`]).
    Merit,
    /// Root finding with a definite global phase (projected Newton): while far from the root,
    /// each direction solves with a positive definite approximation P of the system matrix
    /// (the problem's projection, e.g. springs clamping their compressed cross term; for a
    /// non-symmetric matrix its symmetric part when that is definite) and
    /// is searched by Armijo on the potential, else on ‖g‖; after a full step that halves the
    /// residual, exact Newton as [`Globalization::Merit`], back to P whenever an exact full
    /// step is refused. Problems without a potential get [`Globalization::Merit`].
    Projected,
    /// Trust-region Newton on the potential (Steihaug–Toint truncated CG on the exact Hessian,
    /// preconditioned by the Cholesky factor of the problem's definite matrix, in a region
    /// measured in that matrix's norm; see [`super::Newton`]). For problems with a potential
    /// and a symmetric matrix, solved with [`LinearSolverChoice::Direct`]; every other problem
    /// (no potential, a non-symmetric matrix such as springs with the exact damper Jacobian,
    /// linear problems, single-iteration solves, CG or LU solvers) gets
    /// [`Globalization::Merit`].
    TrustRegion,
    /// Minimization: Armijo backtracking on the potential (or the approximate Armijo condition
    /// where the potential is flat to rounding); no acceptable step is an error.
    Descent,
}

/// Settings of one [`super::Newton`] solve. Plain data; the implicit integrators build them
/// from their `NewtonOptions`, the minimizers from theirs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    /// Relative residual tolerance, against the residual at the initial guess.
    pub residual_rtol: f64,
    /// Absolute residual tolerance (in the problem's residual norm).
    pub residual_atol: f64,
    /// Test the estimated error left after an update: θ/(1 − θ)·‖Δv‖ ≤ `update_atol` +
    /// `update_rtol`·‖v‖ with θ the observed contraction (off: the residual test alone).
    pub update_test: bool,
    /// Relative tolerance of the update test.
    pub update_rtol: f64,
    /// Absolute tolerance of the update test.
    pub update_atol: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Accept the first Newton step without any test (linearized schemes).
    pub single_iteration: bool,
    /// Globalization.
    pub globalization: Globalization,
    /// Step halvings per line search.
    pub max_backtracks: usize,
    /// Reuse the held factorization across iterations and solves while the contraction stays
    /// at or below `modified_newton_contraction`.
    pub modified_newton: bool,
    /// Contraction ratio above which modified Newton refactors.
    pub modified_newton_contraction: f64,
    /// With modified Newton, keep a factorization whose [`super::MatrixKey`] parameters are
    /// within this ratio of the current ones.
    pub reuse_step_ratio: f64,
    /// Ask the problem for its definite (projected) matrix.
    pub project_definite: bool,
    /// Minimization: make the matrix positive definite (exact, else projected, else shifted).
    pub definite: bool,
    /// Linear solver.
    pub linear_solver: LinearSolverChoice,
    /// Fill fraction above which the direct solver factorizes densely.
    pub dense_fraction: f64,
    /// On a linear problem, factor once and reuse while the key holds.
    pub reuse_linear_factorization: bool,
    /// With `modified_newton`, end a solve after its first update without a residual at it
    /// when the contraction θ observed earlier with the held factorization gives
    /// θ/(1 − θ)·‖Δv‖ ≤ `update_atol` + `update_rtol`·‖v‖ (CVODE's carried rate).
    pub predicted_convergence: bool,
    /// Root finding (not [`Globalization::Descent`]): give up (`NotConverged`) once the residual
    /// has not fallen below its lowest value of the solve for this many iterations, instead of
    /// running on to `max_iterations` (0: never) — the caller's step halving then starts
    /// sooner ([`super::Newton`]).
    pub stall_limit: usize,
}
