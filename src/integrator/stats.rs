use std::time::Duration;

use crate::linsolve::LinearSolverKind;
pub use crate::nonlinear::ResidualHistory;

/// The Jacobian a step's Newton solve iterated with, as chosen from the scene and the scheme
/// (reported in [`StepStats::newton_jacobian`]).
///
/// Spring dampers are what decides it: their force depends on x through their direction, and
/// that derivative is not symmetric. Fixed-step implicit schemes freeze the direction for the
/// step ([`crate::force::DampingJacobian::Frozen`], the default): the Jacobian is then exact
/// and symmetric. Error-controlled schemes, and schemes with `with_frozen_damping(false)`, take
/// the true force, whose exact Jacobian is non-symmetric (GMRES). Springs built with
/// [`crate::force::DampingJacobian::Symmetric`] drop the non-symmetric part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum NewtonJacobian {
    /// The exact Jacobian, symmetric (no spring damper depends on x): Cholesky, or LDLᵀ when
    /// indefinite; quadratic local convergence.
    ExactSymmetric,
    /// The exact Jacobian of the step with its spring dampers frozen along a reference
    /// direction: symmetric, quadratic local convergence.
    FrozenDampers,
    /// The exact Jacobian of the true damped force, non-symmetric: GMRES preconditioned by the
    /// factor of its symmetric part (LU as a fallback); quadratic local convergence.
    ExactNonSymmetric,
    /// An approximation — dampers with `DampingJacobian::Symmetric`, a projected
    /// (`project_definite`) K, or a force without a Jacobian: Newton converges **linearly**.
    Approximate,
}

impl std::fmt::Display for NewtonJacobian {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::ExactSymmetric => "exact symmetric",
            Self::FrozenDampers => "exact, frozen dampers",
            Self::ExactNonSymmetric => "exact non-symmetric",
            Self::Approximate => "approximate",
        })
    }
}

/// What one step (or, accumulated, one run) did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Steps taken (1 for a single step; summed over a run).
    pub steps: usize,
    /// Evaluations of f(x, v, t).
    pub force_evaluations: usize,
    /// Assemblies of K (and D).
    pub jacobian_assemblies: usize,
    /// Assemblies that included D (zero when no force depends on v).
    pub damping_assemblies: usize,
    /// Newton iterations (linear solves of the Newton system).
    pub newton_iterations: usize,
    /// Residual norms of the last step's Newton iterations.
    pub residuals: ResidualHistory,
    /// Numeric factorizations done.
    pub factorizations: usize,
    /// Times a previous factorization was reused instead.
    pub factorization_reuses: usize,
    /// Symbolic analyses done (once per pattern).
    pub symbolic_analyses: usize,
    /// The linear solver that ran last.
    pub linear_solver: Option<LinearSolverKind>,
    /// The Jacobian the last Newton solve iterated with (`None` when no Newton solve ran, e.g.
    /// an explicit step, a Rosenbrock step or a budgeted quasi-Newton solve).
    pub newton_jacobian: Option<NewtonJacobian>,
    /// Times Cholesky failed (not positive definite) and the fallback ran.
    pub indefinite_fallbacks: usize,
    /// Conjugate-gradient iterations (matrix-free solver).
    pub cg_iterations: usize,
    /// GMRES iterations (the exact non-symmetric Newton system, preconditioned by the
    /// Cholesky factor of its symmetric part: `linear_solver` is then `Gmres`).
    pub krylov_iterations: usize,
    /// GMRES solves that fell back to LU.
    pub krylov_fallbacks: usize,
    /// Line-search backtracks.
    pub line_search_backtracks: usize,
    /// Step halvings of the adaptive retry mode.
    pub step_halvings: usize,
    /// Switches between an explicit and an implicit scheme (the automatic choice).
    pub scheme_switches: usize,
    /// Time spent assembling Jacobians and system matrices.
    pub time_assembly: Duration,
    /// Time spent in numeric factorizations.
    pub time_factorization: Duration,
    /// Time spent in triangular solves / CG.
    pub time_solve: Duration,
    /// The residual norm the last nonlinear solve of the last step reached (m/s, the norm of
    /// [`crate::integrator::implicit::NewtonOptions`]; 0 when nothing was solved).
    pub residual: f64,
    /// The residual tolerance that solve was tested against: Newton's atol + rtol·min(‖g(guess)‖,
    /// κ·‖v‖) ([`crate::nonlinear::GUESS_RESIDUAL_CAP`]), quasi-Newton's atol + rtol·‖g(guess)‖
    /// (the round-off floor Newton may also accept is not included).
    pub residual_tolerance: f64,
    /// Solves that stopped at their iteration budget without reaching the tolerance (the
    /// budgeted quasi-Newton mode, [`crate::integrator::implicit::NonlinearSolverKind`]);
    /// their steps were accepted with the residual reached. Always 0 with Newton.
    pub unconverged_solves: usize,
    /// Newton solves ended after one iteration by the carried contraction, without a residual
    /// at the result ([`crate::integrator::implicit::NewtonOptions::predicted_convergence`]).
    pub predicted_convergences: usize,
    /// Budgeted steps the energy guard refused and that continued for another budget instead
    /// of being refused ([`crate::integrator::implicit::NewtonOptions::budget_extensions`]).
    pub budget_extensions: usize,
    /// Budgeted BDF2 steps the energy guard refused that were retried as a backward Euler step
    /// (BDF2's start) before any halving.
    pub budget_restarts: usize,
}

impl StepStats {
    /// Adds another step's counts to these (the residual history and solver kind become the
    /// other's: the latest step's).
    pub fn accumulate(&mut self, o: &StepStats) {
        self.steps += o.steps;
        self.force_evaluations += o.force_evaluations;
        self.jacobian_assemblies += o.jacobian_assemblies;
        self.damping_assemblies += o.damping_assemblies;
        self.newton_iterations += o.newton_iterations;
        self.residuals = o.residuals;
        self.factorizations += o.factorizations;
        self.factorization_reuses += o.factorization_reuses;
        self.symbolic_analyses += o.symbolic_analyses;
        self.linear_solver = o.linear_solver.or(self.linear_solver);
        self.newton_jacobian = o.newton_jacobian.or(self.newton_jacobian);
        self.indefinite_fallbacks += o.indefinite_fallbacks;
        self.cg_iterations += o.cg_iterations;
        self.krylov_iterations += o.krylov_iterations;
        self.krylov_fallbacks += o.krylov_fallbacks;
        self.line_search_backtracks += o.line_search_backtracks;
        self.step_halvings += o.step_halvings;
        self.scheme_switches += o.scheme_switches;
        self.time_assembly += o.time_assembly;
        self.time_factorization += o.time_factorization;
        self.time_solve += o.time_solve;
        if o.residual_tolerance > 0.0 || o.residual > 0.0 {
            self.residual = o.residual;
            self.residual_tolerance = o.residual_tolerance;
        }
        self.unconverged_solves += o.unconverged_solves;
        self.predicted_convergences += o.predicted_convergences;
        self.budget_extensions += o.budget_extensions;
        self.budget_restarts += o.budget_restarts;
    }

    /// True when every solve counted here reached its tolerance (no budget ran out).
    pub fn converged(&self) -> bool {
        self.unconverged_solves == 0
    }

    /// Stats of one explicit step with `evals` force evaluations.
    pub fn explicit(evals: usize) -> Self {
        Self { steps: 1, force_evaluations: evals, ..Self::default() }
    }
}

/// One line with the counts a reader looks at first, e.g.
/// `60 steps, 644 Newton iterations (10.7 per step, exact, frozen dampers Jacobian), 700 factorizations (cholesky), 2 step halvings, 644 force evaluations`
/// (the Jacobian, solver, fallbacks, CG iterations, backtracks and halvings only when there are any).
impl std::fmt::Display for StepStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} steps", self.steps)?;
        if self.newton_iterations > 0 {
            let per_step = self.newton_iterations as f64 / self.steps.max(1) as f64;
            write!(f, ", {} Newton iterations ({per_step:.1} per step", self.newton_iterations)?;
            if let Some(jacobian) = self.newton_jacobian {
                write!(f, ", {jacobian} Jacobian")?;
            }
            write!(f, ")")?;
        }
        if self.factorizations > 0 || self.factorization_reuses > 0 {
            write!(f, ", {} factorizations", self.factorizations)?;
            if let Some(kind) = self.linear_solver {
                write!(f, " ({kind})")?;
            }
            if self.factorization_reuses > 0 {
                write!(f, ", {} reused", self.factorization_reuses)?;
            }
        }
        if self.indefinite_fallbacks > 0 {
            write!(f, ", {} indefinite fallbacks", self.indefinite_fallbacks)?;
        }
        if self.cg_iterations > 0 {
            write!(f, ", {} CG iterations", self.cg_iterations)?;
        }
        if self.krylov_iterations > 0 {
            write!(f, ", {} GMRES iterations", self.krylov_iterations)?;
        }
        if self.line_search_backtracks > 0 {
            write!(f, ", {} line-search backtracks", self.line_search_backtracks)?;
        }
        if self.step_halvings > 0 {
            write!(f, ", {} step halvings", self.step_halvings)?;
        }
        if self.budget_extensions > 0 {
            write!(f, ", {} budget extensions", self.budget_extensions)?;
        }
        if self.budget_restarts > 0 {
            write!(f, ", {} BDF2 steps retried as backward Euler", self.budget_restarts)?;
        }
        if self.unconverged_solves > 0 {
            write!(
                f,
                ", {} solves stopped at their budget (last residual {:.3e} m/s, tolerance {:.3e})",
                self.unconverged_solves, self.residual, self.residual_tolerance
            )?;
        }
        write!(f, ", {} force evaluations", self.force_evaluations)
    }
}
