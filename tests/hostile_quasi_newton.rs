//! Hostile input against `QuasiNewton` at the nonlinear layer (the budgeted mode's solver,
//! which knows no particles): `resume` before and after solves, resets and failures; budgets
//! of 0 and 1; memory 0; a potential or residual that turns NaN mid-solve. The integrator-level
//! cases are in tests/hostile_implicit.rs; the oracles in docs/oracles.md ("Hostile input").

use stiff::integrator::implicit::QuasiNewtonSettings;
use stiff::nonlinear::{
    MatrixKey, MatrixPattern, NonFiniteQuantity, NonlinearError, NonlinearProblem, QuasiNewton, SolveStats,
};

/// Φ(v) = Σ ½(v_k − c)² + ¼·q·v_k⁴ on `n` unknowns of unit weight (g = v − c + q·v³, a
/// diagonal system matrix 1 + 3q·v²), whose potential, residual or matrix turns `bad` once
/// v₀ exceeds `above`: the nonlinear layer's view of a force gone wrong mid-solve.
struct Quartic {
    n: usize,
    c: f64,
    q: f64,
    above: f64,
    bad: NonlinearBad,
    w: Vec<f64>,
    offsets: Vec<usize>,
    rows: Vec<usize>,
}

#[derive(Clone, Copy, PartialEq)]
enum NonlinearBad {
    None,
    Potential,
    Residual,
}

impl Quartic {
    fn new(n: usize, c: f64, q: f64, above: f64, bad: NonlinearBad) -> Self {
        Self { n, c, q, above, bad, w: vec![1.0; n], offsets: (0..=n).collect(), rows: (0..n).collect() }
    }
    fn poisoned(&self, v: &[f64], what: NonlinearBad) -> bool {
        self.bad == what && v[0] > self.above
    }
}

impl NonlinearProblem for Quartic {
    fn len(&self) -> usize {
        self.n
    }
    fn weights(&self) -> &[f64] {
        &self.w
    }
    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
        for (gk, vk) in g.iter_mut().zip(v) {
            *gk = vk - self.c + self.q * vk.powi(3);
        }
        if self.poisoned(v, NonlinearBad::Residual) {
            g[0] = f64::NAN;
        }
        (g.iter().map(|x| x * x).sum::<f64>() / self.n as f64).sqrt()
    }
    fn is_linear(&self) -> bool {
        false
    }
    fn is_symmetric(&self) -> bool {
        true
    }
    fn has_potential(&self) -> bool {
        true
    }
    fn potential(&mut self, v: &[f64]) -> f64 {
        if self.poisoned(v, NonlinearBad::Potential) {
            return f64::NAN;
        }
        v.iter().map(|vk| 0.5 * (vk - self.c).powi(2) + 0.25 * self.q * vk.powi(4)).sum()
    }
    fn pattern(&mut self) -> MatrixPattern<'_> {
        MatrixPattern {
            layout_version: 1,
            symbolic_version: 1,
            dim: self.n,
            coupled_dim: self.n,
            coupled_nnz: self.n,
            block: 1,
            col_offsets: &self.offsets,
            row_indices: &self.rows,
            diagonal: &self.rows,
        }
    }
    fn matrix_key(&self) -> MatrixKey {
        MatrixKey { structure: 1, parameters: [1.0, 1.0] }
    }
    fn write_matrix(&mut self, v: &[f64], _project: bool, values: &mut [f64]) {
        for (a, vk) in values.iter_mut().zip(v) {
            *a = 1.0 + 3.0 * self.q * vk * vk;
        }
    }
}

fn qn(budget: usize, memory: usize) -> QuasiNewtonSettings {
    QuasiNewtonSettings::default().max_iterations(budget).memory(memory).residual_rtol(0.0).residual_atol(1e-12)
}

#[test]
fn quasi_newton_resume_is_a_no_op_until_a_budget_runs_out() {
    let mut problem = Quartic::new(4, 3.0, 1.0, f64::INFINITY, NonlinearBad::None);
    let mut solver = QuasiNewton::new();
    let mut stats = SolveStats::default();
    // Before any solve, after a converged one, after a reset, after a failed one: nothing.
    assert_eq!(solver.resume(&mut problem, &qn(5, 4), &mut stats).unwrap(), None);
    let done = solver.solve(&mut problem, &[0.0; 4], &qn(100, 4), &mut stats).unwrap();
    assert!(done.converged, "{done:?}");
    assert_eq!(solver.resume(&mut problem, &qn(5, 4), &mut stats).unwrap(), None);
    let out = solver.solve(&mut problem, &[0.0; 4], &qn(1, 4), &mut stats).unwrap();
    assert!(!out.converged && out.iterations == 1, "{out:?}");
    solver.reset();
    assert_eq!(solver.resume(&mut problem, &qn(5, 4), &mut stats).unwrap(), None);
    let err = solver.solve(&mut problem, &[f64::NAN; 4], &qn(1, 4), &mut stats).unwrap_err();
    assert!(
        matches!(err, NonlinearError::NonFinite { quantity: NonFiniteQuantity::Residual, iteration: 0, .. }),
        "{err:?}"
    );
    assert_eq!(solver.resume(&mut problem, &qn(5, 4), &mut stats).unwrap(), None);
    // Budgets of 1 resumed reach one solve's iterates bit for bit; memory 0 runs as 1 pair.
    for memory in [0, 1, 4] {
        let mut one = QuasiNewton::new();
        let whole = one.solve(&mut problem, &[0.0; 4], &qn(6, memory), &mut stats).unwrap();
        let whole_v = one.solution().to_vec();
        let mut parts = QuasiNewton::new();
        let mut last = parts.solve(&mut problem, &[0.0; 4], &qn(1, memory), &mut stats).unwrap();
        let mut total = last.iterations;
        while !last.converged && total < whole.iterations {
            last = parts.resume(&mut problem, &qn(1, memory), &mut stats).unwrap().expect("stopped at its budget");
            total += last.iterations;
        }
        assert_eq!(total, whole.iterations, "memory {memory}");
        assert_eq!(parts.solution(), &whole_v[..], "memory {memory}");
    }
    // A budget of 0 stops at the guess, and so does every resume with it: bounded by the caller.
    let zero = solver.solve(&mut problem, &[0.0; 4], &qn(0, 4), &mut stats).unwrap();
    assert_eq!((zero.iterations, zero.converged), (0, false));
    for _ in 0..3 {
        let again = solver.resume(&mut problem, &qn(0, 4), &mut stats).unwrap().expect("stopped at its budget");
        assert_eq!(again.iterations, 0);
        assert_eq!(solver.solution(), &[0.0; 4]);
    }
}

#[test]
fn quasi_newton_on_a_potential_or_residual_gone_non_finite_mid_solve() {
    // Φ turns NaN past v₀ = 1.5 (the root is near 1.2 for c = 2, q = 0.5, the first full step
    // overshoots): the line search backtracks from the NaN and the solve still converges, or
    // stops at a finite iterate.
    let mut stats = SolveStats::default();
    for (above, bad) in [(1.3, NonlinearBad::Potential), (0.5, NonlinearBad::Potential), (0.5, NonlinearBad::Residual)]
    {
        let mut problem = Quartic::new(3, 2.0, 0.5, above, bad);
        let mut solver = QuasiNewton::new();
        let result = solver.solve(&mut problem, &[0.0; 3], &qn(50, 4), &mut stats);
        println!("poisoned above {above}: {result:?}");
        match result {
            Ok(out) => {
                assert!(out.residual.is_finite() && solver.solution().iter().all(|v| v.is_finite()), "{out:?}");
                assert!(solver.solution()[0] <= above, "accepted a poisoned iterate: {:?}", solver.solution());
            }
            Err(NonlinearError::NonFinite { .. } | NonlinearError::LineSearchFailed { .. }) => {}
            Err(other) => panic!("above {above}: {other:?}"),
        }
    }
}
