//! Unit tests of [`super::Newton`] (split from newton.rs to keep it under ~600 lines).

use super::*;
use crate::nonlinear::test_support::{newton_settings as settings, tridiagonal_pattern};
use crate::nonlinear::{AssembledMatrix, MatrixKey, MatrixPattern};

/// The discrete 1-D problem g(v) = L·v + c·v³ − b (L = tridiag(−1, 2, −1)), the gradient of
/// Φ(v) = ½vᵀLv + (c/4)Σv_k⁴ − bᵀv, with Hessian L + 3c·diag(v²): no particles, no time.
struct Cubic {
    n: usize,
    c: f64,
    b: Vec<f64>,
    weights: Vec<f64>,
    col_offsets: Vec<usize>,
    row_indices: Vec<usize>,
    diagonal: Vec<usize>,
}

impl Cubic {
    fn new(n: usize, c: f64) -> Self {
        let (col_offsets, row_indices, diagonal) = tridiagonal_pattern(n);
        let b = (0..n).map(|k| 3.0 + (k as f64).sin()).collect();
        Self { n, c, b, weights: vec![1.0; n], col_offsets, row_indices, diagonal }
    }
}

impl NonlinearProblem for Cubic {
    fn len(&self) -> usize {
        self.n
    }
    fn weights(&self) -> &[f64] {
        &self.weights
    }
    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
        for k in 0..self.n {
            let left = if k > 0 { v[k - 1] } else { 0.0 };
            let right = if k + 1 < self.n { v[k + 1] } else { 0.0 };
            g[k] = 2.0 * v[k] - left - right + self.c * v[k].powi(3) - self.b[k];
        }
        (g.iter().map(|x| x * x).sum::<f64>() / self.n as f64).sqrt()
    }
    fn is_linear(&self) -> bool {
        self.c == 0.0
    }
    fn is_symmetric(&self) -> bool {
        true
    }
    fn has_potential(&self) -> bool {
        true
    }
    fn potential(&mut self, v: &[f64]) -> f64 {
        let mut phi = 0.0;
        for k in 0..self.n {
            let right = if k + 1 < self.n { v[k + 1] } else { 0.0 };
            phi += v[k] * v[k] - v[k] * right + 0.25 * self.c * v[k].powi(4) - self.b[k] * v[k];
        }
        phi
    }
    fn pattern(&mut self) -> MatrixPattern<'_> {
        MatrixPattern {
            layout_version: 1,
            symbolic_version: 1,
            dim: self.n,
            coupled_dim: self.n,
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
        for (j, (cols, vj)) in self.col_offsets.windows(2).zip(v).enumerate() {
            for (value, &i) in values[cols[0]..cols[1]].iter_mut().zip(&self.row_indices[cols[0]..cols[1]]) {
                *value = if i == j { 2.0 + 3.0 * self.c * vj * vj } else { -1.0 };
            }
        }
    }
    fn roundoff_floor(&mut self, _v: &[f64], _g: &[f64], _m: AssembledMatrix<'_>) -> f64 {
        0.0
    }
}

#[test]
fn converges_quadratically_without_knowing_the_problem() {
    for globalization in [Globalization::Merit, Globalization::Descent, Globalization::None] {
        let mut p = Cubic::new(8, 1.0);
        let mut newton = Newton::new();
        let mut stats = SolveStats::default();
        newton.solve(&mut p, &[0.0; 8], &settings(globalization), &mut stats).unwrap();
        let mut g = [0.0; 8];
        let v = newton.solution().to_vec();
        assert!(p.residual(&v, &mut g) <= 1e-12, "{globalization:?}: {stats:?}");
        // Quadratic local convergence: r_{k+1} ≤ C·r_k² once r_k < 0.1. The ratio tends to
        // about ‖J⁻¹‖·‖J''‖/2 at the root; measured 0.18–0.22 on every path, so C = 1.
        let r = stats.residuals.as_slice();
        for w in r.windows(2).filter(|w| w[0] < 1e-1 && w[1] > 1e-14) {
            assert!(w[1] <= w[0] * w[0], "{globalization:?}: residuals {r:?}");
        }
        assert_eq!(stats.iterations, stats.factorizations, "{globalization:?}");
    }
}

/// [`Cubic`] recording the solver's [`NonlinearProblem::iterate_moved`] calls.
struct Recording {
    cubic: Cubic,
    moves: Vec<(Vec<f64>, Vec<f64>, f64)>,
}

impl NonlinearProblem for Recording {
    fn len(&self) -> usize {
        self.cubic.len()
    }
    fn weights(&self) -> &[f64] {
        self.cubic.weights()
    }
    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
        self.cubic.residual(v, g)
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
        self.cubic.potential(v)
    }
    fn pattern(&mut self) -> MatrixPattern<'_> {
        self.cubic.pattern()
    }
    fn matrix_key(&self) -> MatrixKey {
        self.cubic.matrix_key()
    }
    fn write_matrix(&mut self, v: &[f64], project: bool, values: &mut [f64]) {
        self.cubic.write_matrix(v, project, values)
    }
    fn iterate_moved(&mut self, previous: &[f64], current: &[f64]) {
        let mut g = vec![0.0; current.len()];
        let r = self.cubic.residual(current, &mut g);
        self.moves.push((previous.to_vec(), current.to_vec(), r));
    }
}

#[test]
fn each_update_is_reported_and_the_local_phase_asks_for_the_exact_model() {
    let mut p = Recording { cubic: Cubic::new(8, 4.0), moves: Vec::new() };
    let mut newton = Newton::new();
    let mut stats = SolveStats::default();
    newton.solve(&mut p, &[0.0; 8], &settings(Globalization::Merit), &mut stats).unwrap();
    // One report per iteration, each from the iterate the last one reached.
    assert_eq!(p.moves.len(), stats.iterations, "{stats:?}");
    let r0 = stats.residuals.as_slice()[0];
    let mut last = vec![0.0; 8];
    for (previous, current, r) in &p.moves {
        let local = *r <= EXACT_MODEL_RESIDUAL * r0;
        // Far from the root the previous iterate; in the local phase the iterate itself.
        assert_eq!(previous, if local { current } else { &last }, "r = {r:e}, r0 = {r0:e}");
        last.clone_from(current);
    }
    assert_eq!(&last[..], newton.solution());
    assert!(p.moves.first().is_some_and(|m| m.2 > EXACT_MODEL_RESIDUAL * r0), "no global phase: {stats:?}");
    assert!(p.moves.last().is_some_and(|m| m.0 == m.1), "no local phase: {stats:?}");
}

/// A problem in one unknown, g(v) = `residual`(v) with Jacobian `jacobian`(v) and, when given,
/// the potential Φ = `potential`(v); its projected matrix is `projected`.
struct Scalar {
    residual: fn(f64) -> f64,
    jacobian: fn(f64) -> f64,
    potential: Option<fn(f64) -> f64>,
    projected: f64,
    weights: Vec<f64>,
    pattern: (Vec<usize>, Vec<usize>, Vec<usize>),
}

impl Scalar {
    /// g(v) = v² + 1: no root, so Newton's residual never stays down.
    fn no_root() -> Self {
        Self::new(|v| v * v + 1.0, |v| 2.0 * v, None, 1.0)
    }

    /// Φ(v) = −½v², unbounded below, g = −v: every step that descends Φ raises ‖g‖, so the
    /// trust region decreases Φ at every iteration while the residual never beats its first value.
    fn hilltop() -> Self {
        Self::new(|v| -v, |_| -1.0, Some(|v| -0.5 * v * v), 1.0)
    }

    fn new(
        residual: fn(f64) -> f64,
        jacobian: fn(f64) -> f64,
        potential: Option<fn(f64) -> f64>,
        projected: f64,
    ) -> Self {
        Self { residual, jacobian, potential, projected, weights: vec![1.0], pattern: tridiagonal_pattern(1) }
    }
}

impl NonlinearProblem for Scalar {
    fn len(&self) -> usize {
        1
    }
    fn weights(&self) -> &[f64] {
        &self.weights
    }
    fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
        g[0] = (self.residual)(v[0]);
        g[0].abs()
    }
    fn is_linear(&self) -> bool {
        false
    }
    fn is_symmetric(&self) -> bool {
        true
    }
    fn has_potential(&self) -> bool {
        self.potential.is_some()
    }
    fn potential(&mut self, v: &[f64]) -> f64 {
        self.potential.map_or(f64::NAN, |phi| phi(v[0]))
    }
    fn pattern(&mut self) -> MatrixPattern<'_> {
        let (c, r, d) = &self.pattern;
        MatrixPattern {
            layout_version: 1,
            symbolic_version: 1,
            dim: 1,
            coupled_dim: 1,
            coupled_nnz: 1,
            block: 1,
            col_offsets: c,
            row_indices: r,
            diagonal: d,
        }
    }
    fn matrix_key(&self) -> MatrixKey {
        MatrixKey { structure: 1, parameters: [1.0, 1.0] }
    }
    fn write_matrix(&mut self, v: &[f64], project: bool, values: &mut [f64]) {
        values[0] = if project && self.potential.is_some() { self.projected } else { (self.jacobian)(v[0]) };
    }
}

#[test]
fn a_stalled_solve_gives_up_after_the_stall_limit() {
    for limit in [0, 3, 6] {
        let mut p = Scalar::no_root();
        let s = NewtonSettings { stall_limit: limit, ..settings(Globalization::None) };
        let mut stats = SolveStats::default();
        let err = Newton::new().solve(&mut p, &[0.7], &s, &mut stats).unwrap_err();
        let NonlinearError::NotConverged { iterations, .. } = err else { panic!("{err:?}") };
        let r = stats.residuals.as_slice();
        if limit == 0 {
            assert_eq!(iterations, s.max_iterations, "{r:?}");
            continue;
        }
        // It stopped the first time `limit` iterations in a row left the lowest residual
        // (the history's minimum over the earlier ones) unbeaten.
        assert!(iterations < s.max_iterations, "{r:?}");
        let best = r[..=iterations - limit].iter().copied().fold(f64::INFINITY, f64::min);
        assert!(r[iterations - limit + 1..=iterations].iter().all(|&x| x >= best), "limit {limit}: {r:?}");
        for k in limit..iterations {
            let best = r[..=k - limit].iter().copied().fold(f64::INFINITY, f64::min);
            assert!(r[k - limit + 1..=k].iter().any(|&x| x < best), "limit {limit} stopped late at {k}: {r:?}");
        }
    }
}

#[test]
fn the_trust_region_gives_up_after_the_stall_limit() {
    for limit in [0, 4] {
        let mut p = Scalar::hilltop();
        let s = NewtonSettings { stall_limit: limit, max_iterations: 20, ..settings(Globalization::TrustRegion) };
        let mut stats = SolveStats::default();
        let err = Newton::new().solve(&mut p, &[0.5], &s, &mut stats).unwrap_err();
        let NonlinearError::NotConverged { iterations, .. } = err else { panic!("{err:?}") };
        let r = stats.residuals.as_slice();
        assert!(r.windows(2).all(|w| w[1] > w[0]), "the residual should only grow: {r:?}");
        assert_eq!(iterations, if limit == 0 { s.max_iterations } else { limit }, "{r:?}");
    }
}

#[test]
fn a_linear_problem_reuses_its_factorization() {
    let mut p = Cubic::new(6, 0.0);
    let mut newton = Newton::new();
    let s = settings(Globalization::Merit);
    let mut first = SolveStats::default();
    newton.solve(&mut p, &[1.0; 6], &s, &mut first).unwrap();
    assert_eq!((first.iterations, first.factorizations), (1, 1), "{first:?}");
    let mut second = SolveStats::default();
    newton.solve(&mut p, &[0.5; 6], &s, &mut second).unwrap();
    // Verified by the first solve: one residual, one solve with the held factor.
    assert_eq!((second.iterations, second.factorizations, second.factorization_reuses), (1, 0, 1));
    let mut g = [0.0; 6];
    let v = newton.solution().to_vec();
    // One exact step of a well-conditioned 6×6 system: rounding only.
    assert!(p.residual(&v, &mut g) <= 1e-14);
}
