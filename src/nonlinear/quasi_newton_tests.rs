//! Unit tests of [`super::QuasiNewton`] (split from quasi_newton.rs to keep it under ~600 lines).

use super::*;
use crate::nonlinear::test_support::{newton_settings, tridiagonal_pattern};
use crate::nonlinear::{MatrixKey, MatrixPattern, Newton, NewtonSettings};

/// Φ(v) = ½Σ w_k (v_k − b_k)² + Σ φ(v_k − v_{k+1}), φ(d) = ½c·d² + ¼q·d⁴: convex, a
/// tridiagonal Hessian, and the quartic term makes the constant A₀ (at the guess) inexact.
struct Chain {
    w: Vec<f64>,
    b: Vec<f64>,
    c: f64,
    q: f64,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    diagonal: Vec<usize>,
}

impl Chain {
    fn new(n: usize) -> Self {
        let (col_offsets, row_indices, diagonal) = tridiagonal_pattern(n);
        let w = (0..n).map(|k| 1.0 + 0.1 * k as f64).collect();
        let b = (0..n).map(|k| (k as f64 * 0.7).sin()).collect();
        Self { w, b, c: 50.0, q: 400.0, col_offsets, row_indices, diagonal }
    }
    fn dphi(&self, d: f64) -> f64 {
        self.c * d + self.q * d * d * d
    }
    fn ddphi(&self, d: f64) -> f64 {
        self.c + 3.0 * self.q * d * d
    }
}

impl NonlinearProblem for Chain {
    fn len(&self) -> usize {
        self.w.len()
    }
    fn weights(&self) -> &[f64] {
        &self.w
    }
    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
        let n = v.len();
        for k in 0..n {
            g[k] = self.w[k] * (v[k] - self.b[k]);
        }
        for k in 0..n - 1 {
            let f = self.dphi(v[k] - v[k + 1]);
            g[k] += f;
            g[k + 1] -= f;
        }
        let total: f64 = self.w.iter().sum();
        (g.iter().zip(&self.w).map(|(gk, wk)| gk * gk / wk).sum::<f64>() / total).sqrt()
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
        let quad: f64 = v.iter().zip(&self.b).zip(&self.w).map(|((vk, bk), wk)| 0.5 * wk * (vk - bk).powi(2)).sum();
        let coupling: f64 = v
            .windows(2)
            .map(|p| {
                let d = p[0] - p[1];
                0.5 * self.c * d * d + 0.25 * self.q * d.powi(4)
            })
            .sum();
        quad + coupling
    }
    fn pattern(&mut self) -> MatrixPattern<'_> {
        let n = self.w.len();
        MatrixPattern {
            layout_version: 1,
            symbolic_version: 1,
            dim: n,
            coupled_dim: n,
            coupled_nnz: self.row_indices.len(),
            block: 1,
            col_offsets: &self.col_offsets,
            row_indices: &self.row_indices,
            diagonal: &self.diagonal,
        }
    }
    fn matrix_key(&self) -> MatrixKey {
        MatrixKey { structure: 1, parameters: [1.0, 1.0] }
    }
    fn write_matrix(&mut self, v: &[f64], _project: bool, values: &mut [f64]) {
        let n = v.len();
        values.fill(0.0);
        for k in 0..n {
            values[self.diagonal[k]] = self.w[k];
        }
        for k in 0..n - 1 {
            let a = self.ddphi(v[k] - v[k + 1]);
            values[self.diagonal[k]] += a;
            values[self.diagonal[k + 1]] += a;
            // (k + 1, k) in column k, (k, k + 1) in column k + 1.
            values[self.diagonal[k] + 1] -= a;
            values[self.diagonal[k + 1] - 1] -= a;
        }
    }
}

#[test]
fn with_a_large_budget_it_reaches_newtons_root() {
    let mut p = Chain::new(30);
    let guess = vec![0.0; 30];
    let settings =
        QuasiNewtonSettings { max_iterations: 500, residual_rtol: 0.0, residual_atol: 1e-12, ..Default::default() };
    let mut qn = QuasiNewton::new();
    let mut s = SolveStats::default();
    let out = qn.solve(&mut p, &guess, &settings, &mut s).unwrap();
    assert!(out.converged && out.residual <= 1e-12, "{out:?}");
    // Measured: 11 iterations (7 backtracks); Newton with the exact Hessian needs ~5.
    assert!((2..=30).contains(&out.iterations), "{out:?}");
    // One factorization of A₀ for the whole solve; every iteration is solves and residuals.
    assert_eq!(s.factorizations, 1);
    let mut newton = Newton::new();
    newton.resize(30);
    let ns = NewtonSettings {
        residual_atol: 1e-13,
        update_test: false,
        update_atol: 0.0,
        max_iterations: 50,
        reuse_linear_factorization: false,
        ..newton_settings(crate::nonlinear::Globalization::Merit)
    };
    newton.solve(&mut p, &guess, &ns, &mut SolveStats::default()).unwrap();
    let diff = qn.solution().iter().zip(newton.solution()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    // ‖v − v*‖ ≤ ‖A⁻¹‖·‖g‖ with A ⪰ min w = 1: both residuals ≤ 1e-12 (weighted RMS over 30).
    assert!(diff <= 1e-10, "{diff:e}");
    // A second solve from the same start reuses A₀.
    let mut s2 = SolveStats::default();
    qn.solve(&mut p, &guess, &settings, &mut s2).unwrap();
    assert_eq!((s2.factorizations, s2.factorization_reuses), (0, 1));
}

#[test]
fn a_budget_bounds_the_iterations_and_reports_the_residual_reached() {
    let mut p = Chain::new(30);
    let guess = vec![0.0; 30];
    let settings =
        QuasiNewtonSettings { max_iterations: 3, residual_rtol: 0.0, residual_atol: 1e-14, ..Default::default() };
    let mut s = SolveStats::default();
    let mut qn = QuasiNewton::new();
    let out = qn.solve(&mut p, &guess, &settings, &mut s).unwrap();
    assert!(!out.converged);
    assert_eq!((out.iterations, s.iterations), (3, 3));
    let r0 = s.residuals.as_slice()[0];
    assert!(out.residual < 0.5 * r0 && out.residual == s.residual, "{r0} → {}", out.residual);
    // The line search accepts only sufficient decrease of Φ.
    let end = qn.solution().to_vec();
    assert!(p.potential(&end) < p.potential(&guess));
}

#[test]
fn a_resumed_solve_continues_as_one_solve_with_the_budgets_added() {
    let mut p = Chain::new(30);
    let guess = vec![0.0; 30];
    let budget =
        |m| QuasiNewtonSettings { max_iterations: m, residual_rtol: 0.0, residual_atol: 1e-14, ..Default::default() };
    let mut whole = QuasiNewton::new();
    let mut s_whole = SolveStats::default();
    let out_whole = whole.solve(&mut p, &guess, &budget(7), &mut s_whole).unwrap();
    assert!(!out_whole.converged, "the test needs a budget that runs out");
    let mut split = QuasiNewton::new();
    let mut s_split = SolveStats::default();
    split.solve(&mut p, &guess, &budget(3), &mut s_split).unwrap();
    let out = split.resume(&mut p, &budget(4), &mut s_split).unwrap().expect("the budget ran out: resumable");
    // The same iterates (bit for bit), the pairs and A₀ carried over: no second factorization.
    assert_eq!(split.solution(), whole.solution());
    assert_eq!((out.iterations, out.residual, out.tolerance), (4, out_whole.residual, out_whole.tolerance));
    assert_eq!((s_split.iterations, s_split.factorizations), (7, 1));
    // Nothing to resume after a converged solve or a reset.
    let mut qn = QuasiNewton::new();
    let converged = QuasiNewtonSettings { max_iterations: 200, ..budget(0) };
    assert!(qn.solve(&mut p, &guess, &converged, &mut SolveStats::default()).unwrap().converged);
    assert!(qn.resume(&mut p, &budget(4), &mut SolveStats::default()).unwrap().is_none());
    split.reset();
    assert!(split.resume(&mut p, &budget(4), &mut SolveStats::default()).unwrap().is_none());
}
