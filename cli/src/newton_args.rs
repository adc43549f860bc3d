//! The command line's choices of the implicit schemes' Newton solve (`stiff run`), and the
//! [`NewtonOptions`] they make.

use clap::builder::PossibleValuesParser;
use clap::Args;
use stiff::integrator::implicit::{LinearSolverChoice, NewtonOptions, NonlinearSolverKind};

use crate::error::CliError;

/// How the implicit schemes solve their steps. Every flag left out keeps the library's default
/// (`NewtonOptions::default()`).
#[derive(Args, Clone, Debug, Default)]
pub struct NewtonArgs {
    /// Linear solver of the implicit schemes' Newton steps: direct (sparse Cholesky, the
    /// default), lu, pcg (block-Jacobi preconditioned CG: memory linear in the size) or pcg-jacobi.
    #[arg(long = "linear-solver", value_name = "NAME", value_parser = PossibleValuesParser::new(LinearSolverChoice::NAMES))]
    pub linear_solver: Option<String>,
    /// Nonlinear solver of backward-euler and bdf2 (fixed steps): newton (the default, to
    /// convergence) or quasi-newton — the budgeted mode for animation: L-BFGS on the incremental
    /// potential with a prefactored constant matrix, at most --budget iterations per step,
    /// every step checked by the energy guard.
    #[arg(long = "solver", value_name = "NAME", value_parser = PossibleValuesParser::new(NonlinearSolverKind::NAMES))]
    pub solver: Option<String>,
    /// Iterations per step of --solver quasi-newton (default 20); alone it selects quasi-newton.
    #[arg(long = "budget", value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub budget: Option<u64>,
    /// Mixed (primal–dual) Newton on spring scenes: the springs' geometric stiffness takes the
    /// tension linearized along the last update, with full steps (`NewtonOptions::linearized_tension`;
    /// fewer iterations on stiff cloth, but full steps may end on another root of a buckling step).
    #[arg(long = "mixed-newton")]
    pub mixed_newton: bool,
    /// Globalize Newton with a trust region on the incremental potential instead of the line
    /// search (`NewtonOptions::trust_region`; symmetric scenes with a potential).
    #[arg(long = "trust-region")]
    pub trust_region: bool,
    /// Give up a Newton solve after N iterations without a new lowest residual, so that its
    /// step is halved sooner (`NewtonOptions::stall_limit`; default: never).
    #[arg(long = "stall-limit", value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub stall_limit: Option<u64>,
    /// Newton iterations per step before the step is halved or fails (default 40).
    #[arg(long = "max-newton-iterations", value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_newton_iterations: Option<u64>,
}

impl NewtonArgs {
    /// The options these flags make.
    pub fn options(&self) -> Result<NewtonOptions, CliError> {
        let size = |n: u64| usize::try_from(n).unwrap_or(usize::MAX);
        let mut newton = NewtonOptions::default();
        if let Some(name) = &self.linear_solver {
            newton.linear_solver = LinearSolverChoice::from_name(name).unwrap_or_default();
        }
        let budget = self.budget.map(size);
        if let Some(name) = self.solver.as_deref().or(budget.map(|_| "quasi-newton")) {
            newton.solver = NonlinearSolverKind::from_name(name, budget).unwrap_or_default();
            if budget.is_some() && newton.solver == NonlinearSolverKind::Newton {
                return Err(CliError::BudgetWithNewton);
            }
        }
        newton.linearized_tension |= self.mixed_newton;
        newton.trust_region |= self.trust_region;
        if let Some(n) = self.stall_limit {
            newton.stall_limit = size(n);
        }
        if let Some(n) = self.max_newton_iterations {
            newton.max_iterations = size(n);
        }
        Ok(newton)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_flag_is_the_library_default() {
        assert_eq!(NewtonArgs::default().options().unwrap(), NewtonOptions::default());
    }

    #[test]
    fn each_flag_sets_its_option() {
        let args = NewtonArgs {
            mixed_newton: true,
            trust_region: true,
            stall_limit: Some(6),
            max_newton_iterations: Some(15),
            ..NewtonArgs::default()
        };
        let o = args.options().unwrap();
        assert!(o.linearized_tension && o.trust_region);
        assert_eq!((o.stall_limit, o.max_iterations), (6, 15));
        let budgeted = NewtonArgs { budget: Some(3), ..NewtonArgs::default() }.options().unwrap();
        assert_eq!(budgeted.solver, NonlinearSolverKind::quasi_newton(3));
        let newton_with_budget = NewtonArgs { solver: Some("newton".into()), budget: Some(3), ..NewtonArgs::default() };
        assert!(matches!(newton_with_budget.options(), Err(CliError::BudgetWithNewton)));
    }
}
