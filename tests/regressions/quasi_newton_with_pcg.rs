//! The budgeted mode with `QuasiNewtonSettings::linear_solver` = PCG failed every step with
//! "Newton did not converge in 1 iterations" (10 halvings, then `HalvingLimit`), on a chain
//! that converges with the direct solver. Root cause: L-BFGS solves A₀ without the problem's
//! weights (an empty slice), and PCG's stopping test over empty weights passed at its start,
//! dir = 0: no descent direction, a failed line search, mapped to "not converged". A₀ is
//! solved with a direct solver only (as documented), so PCG is now taken as the direct solver.

use super::scenes::line_chain;
use stiff::integrator::implicit::{LinearSolverChoice, QuasiNewtonSettings};
use stiff::prelude::*;

fn chain() -> ParticleSystem<2> {
    line_chain(1e4, 0.1, [0.0; 2])
}

fn run(solver: LinearSolverChoice) -> Vec<f64> {
    let settings = QuasiNewtonSettings::default().linear_solver(solver);
    let options = NewtonOptions::default().solver(NonlinearSolverKind::QuasiNewton(settings)).adaptive_halving(false);
    let mut be = BackwardEuler::new(options);
    let mut sys = chain();
    for s in 0..5 {
        let stats = sys.step(&mut be, 1.0 / 30.0).unwrap_or_else(|e| panic!("{solver:?}, step {s}: {e}"));
        assert!(stats.newton_iterations > 1, "{stats}");
    }
    sys.state().y().to_vec()
}

#[test]
fn pcg_for_the_initial_hessian_runs_as_the_direct_solver() {
    let pcg = LinearSolverChoice::from_name("pcg").unwrap();
    assert!(matches!(pcg, LinearSolverChoice::Pcg(_)));
    assert_eq!(run(pcg), run(LinearSolverChoice::Direct));
}
