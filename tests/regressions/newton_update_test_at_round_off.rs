//! Newton reported `NotConverged` with a residual far below its tolerance ("residual 1.415e-9 >
//! tolerance 1.378e-1"). Root cause: the update test θ/(1 − θ)·‖Δv‖ ≤ tol used θ =
//! ‖g_{k+1}‖/‖g_k‖, which is ≥ 1 once the residual stagnates at its rounding level; θ/(1 − θ)
//! was then taken as ∞, so the test could never pass, and the error named the residual (which
//! had passed) instead of the update test (which had not). Now a contraction θ ≥ 1 (no rate to
//! extrapolate) uses ‖Δv‖ itself as the estimate — the residual test must pass as well — and a
//! solve that fails only the update test says so with the update's figures.
//!
//! Oracle: a scalar problem g(v) = v³ − 1 + ε_k whose residual carries a planted "rounding
//! error" ε_k = ±δ alternating between evaluations (δ = 1e-8). Newton from v = 2 converges
//! quadratically until |v − 1| ~ δ; then ‖g‖ stagnates at 2δ (θ = 1 to rounding, every other
//! iteration ≥ 1) while the iterates move by ‖Δv‖ = 2δ/3 around the root. Worked out by hand
//! (and in a 20-line script): with an update tolerance of 1e-8 the estimate θ/(1 − θ)·‖Δv‖ is
//! 1.3e-6 at the last contracting iteration (5), and ∞ or ~0.4 after it, so the old test failed
//! after every iteration; ‖Δv‖ = 6.7e-9 passes at the first θ ≥ 1 (iteration 7).

use stiff::nonlinear::{
    Globalization, LinearSolverChoice, MatrixKey, MatrixPattern, Newton, NewtonSettings, NonlinearError,
    NonlinearProblem, SolveStats,
};

/// g(v) = v³ − 1 ± δ, the sign flipping at every evaluation; Jacobian 3v².
struct NoisyCubic {
    delta: f64,
    evaluations: usize,
}

const PATTERN: ([usize; 2], [usize; 1], [usize; 1]) = ([0, 1], [0], [0]);

impl NonlinearProblem for NoisyCubic {
    fn len(&self) -> usize {
        1
    }
    fn weights(&self) -> &[f64] {
        &[1.0]
    }
    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
        self.evaluations += 1;
        let noise = if self.evaluations.is_multiple_of(2) { self.delta } else { -self.delta };
        g[0] = v[0].powi(3) - 1.0 + noise;
        g[0].abs()
    }
    fn is_linear(&self) -> bool {
        false
    }
    fn is_symmetric(&self) -> bool {
        true
    }
    fn pattern(&mut self) -> MatrixPattern<'_> {
        MatrixPattern {
            layout_version: 1,
            symbolic_version: 1,
            dim: 1,
            coupled_dim: 1,
            coupled_nnz: 1,
            block: 1,
            col_offsets: &PATTERN.0,
            row_indices: &PATTERN.1,
            diagonal: &PATTERN.2,
        }
    }
    fn matrix_key(&self) -> MatrixKey {
        MatrixKey { structure: 1, parameters: [1.0, 1.0] }
    }
    fn write_matrix(&mut self, v: &[f64], _project: bool, values: &mut [f64]) {
        values[0] = 3.0 * v[0] * v[0];
    }
}

fn settings(update_atol: f64) -> NewtonSettings {
    NewtonSettings {
        residual_rtol: 0.1,
        residual_atol: 0.0,
        update_test: true,
        update_rtol: 0.0,
        update_atol,
        max_iterations: 10,
        single_iteration: false,
        globalization: Globalization::None,
        max_backtracks: 0,
        modified_newton: false,
        modified_newton_contraction: 0.5,
        reuse_step_ratio: 0.0,
        project_definite: false,
        definite: false,
        linear_solver: LinearSolverChoice::Direct,
        dense_fraction: 2.0,
        reuse_linear_factorization: false,
        predicted_convergence: false,
        stall_limit: 0,
    }
}

const DELTA: f64 = 1e-8;

#[test]
fn a_residual_stagnating_at_round_off_converges_on_the_update_itself() {
    let mut problem = NoisyCubic { delta: DELTA, evaluations: 0 };
    let mut newton = Newton::new();
    let mut stats = SolveStats::default();
    newton.solve(&mut problem, &[2.0], &settings(1e-8), &mut stats).unwrap_or_else(|e| panic!("{e}"));
    // Within the noise of the root: |v − 1| ≤ δ/3 after a step from the noise floor.
    assert!((newton.solution()[0] - 1.0).abs() <= DELTA, "{:?}", newton.solution());
    assert!(stats.iterations <= 8, "{} iterations", stats.iterations);
}

#[test]
fn a_failing_update_test_is_reported_as_such() {
    let mut problem = NoisyCubic { delta: DELTA, evaluations: 0 };
    let mut newton = Newton::new();
    let mut stats = SolveStats::default();
    // An update tolerance below the 2δ/3 the iterates move by can never pass.
    let err = newton.solve(&mut problem, &[2.0], &settings(1e-12), &mut stats).unwrap_err();
    match err {
        NonlinearError::UpdateNotConverged { iterations, residual, update, update_tolerance } => {
            assert_eq!(iterations, 10);
            // The residual passed its tolerance, 0.1·‖g(2)‖ = 0.7.
            assert!(residual <= 0.7, "{residual:e}");
            assert!(update > update_tolerance, "{update:e} vs {update_tolerance:e}");
            assert_eq!(update_tolerance, 1e-12);
        }
        other => panic!("expected UpdateNotConverged, got {other}"),
    }
}
