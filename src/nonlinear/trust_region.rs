//! The trust-region globalization of [`Newton`] ([`Globalization::TrustRegion`]): Newton on
//! the potential Φ of a problem whose system matrix is its symmetric Hessian H = ∇²Φ.
//!
//! Each iteration minimizes the quadratic model m(p) = gᵀp + ½pᵀHp over the ball
//! ‖p‖_P ≤ Δ by the Steihaug–Toint truncated conjugate-gradient method (Steihaug, *SIAM J.
//! Numer. Anal.* 20, 1983; Toint 1981; Nocedal & Wright, *Numerical Optimization*, 2nd ed.,
//! Alg. 7.2; Conn, Gould & Toint, *Trust-Region Methods*, 2000, §7.5): CG on H·p = −g from
//! p = 0, preconditioned by the Cholesky factor of the problem's definite (projected) matrix P
//! (`write_matrix(v, project = true, ..)`), stopped at negative curvature or at the boundary
//! of the region in P's norm ‖p‖_P = √(pᵀPp) (so the region is an ellipsoid shaped like P,
//! and the first CG step is P's definite Newton step −P⁻¹g), else at the inexact-Newton
//! forcing tolerance. The exact H is only multiplied, never factored: one factorization (of P)
//! per iteration, CG steps cost a triangular solve and a sparse product each.
//!
//! The step is accepted when the ratio ρ = (Φ(v) − Φ(v + p)) / (−m(p)) of actual to predicted
//! reduction exceeds [`ACCEPT_RATIO`]; Δ shrinks to ¼‖p‖_P when ρ < ¼ and doubles when ρ > ¾ on
//! the boundary (N&W Alg. 4.1). A rejected step is re-solved with the same factor and the
//! smaller Δ (counted as a line-search backtrack: a trial beyond the first, no new matrix).
//! Where Φ cannot resolve the predicted reduction (below 10⁻¹² of |Φ|), the residual decides:
//! the step is accepted when it lowers ‖g‖. Once the Newton step of H lies inside the region
//! and ρ is good, the step *is* the Newton step (to the forcing tolerance
//! η = min(10⁻², ‖g‖/‖g₀‖), Eisenstat & Walker 1996), so the local convergence stays quadratic.
//!
//! Every solve starts from Δ₀ = ‖P⁻¹g‖_P, the length of P's Newton step (starting from the
//! radius the previous solve ended with measured worse, see [`CARRY_RADIUS`]). Convergence is
//! tested as in the line-search driver (residual and update tests).
//!
//! Applies when the problem has a potential, a symmetric matrix, is nonlinear, and the linear
//! solver is [`LinearSolverChoice::Direct`]; elsewhere the driver falls back to
//! [`Globalization::Merit`].

use std::time::Instant;

use super::newton::{Newton, EXACT_MODEL_RESIDUAL};
use super::{
    Globalization, LinearSolverChoice, NewtonSettings, NonFiniteQuantity, NonlinearError, NonlinearProblem, SolveStats,
};
use crate::linsolve::LinearSolveError;

/// ρ above which a step is accepted (N&W's η; small, so that any real decrease counts).
const ACCEPT_RATIO: f64 = 1e-4;

/// ρ below which the radius shrinks to ¼ of the step's length.
const SHRINK_RATIO: f64 = 0.25;

/// ρ above which a boundary step doubles the radius.
const EXPAND_RATIO: f64 = 0.75;

/// Growth of the radius after a good boundary step (×4 measured the same on the undamped
/// 32×32 cloth: 14.8 against 14.1 iterations per step).
const EXPAND_FACTOR: f64 = 2.0;

/// CG iterations per subproblem (the step reached so far is kept when they run out: CG
/// decreases the model monotonically).
const CG_MAX_ITERATIONS: usize = 60;

/// Largest forcing term of the CG solves (as the Krylov solves of the line-search driver).
const FORCING_MAX: f64 = 1e-2;

/// Below this fraction of |Φ| a predicted reduction is rounding noise.
const POTENTIAL_ROUNDOFF: f64 = 1e-12;

/// Start each solve from the radius the previous one ended with (else from ‖P⁻¹g‖_P, the
/// default): carried, the undamped 32×32 cloth took 18.6 iterations per step instead of 14.1
/// (a radius shrunk in a hard step holds the next, easier one back).
const CARRY_RADIUS: bool = false;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// True when the trust region applies to `problem` under `s` (see the module docs).
pub(super) fn uses_trust_region<P: NonlinearProblem>(problem: &P, s: &NewtonSettings) -> bool {
    problem.has_potential()
        && problem.is_symmetric()
        && !problem.is_linear()
        && !s.single_iteration
        && !s.definite
        && s.linear_solver == LinearSolverChoice::Direct
}

/// The trust region's own buffers (CG's preconditioned residual, direction and product) and the
/// radius carried between solves. Sized with the solver; nothing is allocated per iteration.
#[derive(Default)]
pub(crate) struct TrustRegion {
    z: Vec<f64>,
    d: Vec<f64>,
    hd: Vec<f64>,
    radius: f64,
}

impl TrustRegion {
    pub(super) fn resize(&mut self, n: usize) {
        for b in [&mut self.z, &mut self.d, &mut self.hd] {
            b.resize(n, 0.0);
        }
    }

    pub(super) fn forget_radius(&mut self) {
        self.radius = 0.0;
    }
}

/// One subproblem's step (in the solver's `dir`).
struct Step {
    /// −m(p) = −(gᵀp + ½pᵀHp), the predicted reduction of Φ.
    predicted: f64,
    /// ‖p‖_P.
    norm: f64,
    /// The step ended on the boundary (negative curvature or the radius).
    boundary: bool,
    /// The radius used (Δ₀ when none was given).
    radius: f64,
}

impl Newton {
    /// The trust-region iteration from the current iterate `v` with residual `g` (norm `r`,
    /// above `tolerance`); see the module docs.
    pub(super) fn solve_trust_region<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        mut r: f64,
        tolerance: f64,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        debug_assert_eq!(s.globalization, Globalization::TrustRegion);
        self.phi = problem.potential(&self.v);
        if !self.phi.is_finite() {
            return Err(NonlinearError::NonFinite {
                quantity: NonFiniteQuantity::Potential,
                iteration: 0,
                residual: r,
                tolerance,
            });
        }
        let r_first = r;
        let mut radius = if CARRY_RADIUS && self.trust.radius > 0.0 { Some(self.trust.radius) } else { None };
        let mut failed_update = None;
        let mut capped = tolerance;
        let (mut best, mut best_iteration) = (r, 0);
        for iteration in 1..=s.max_iterations {
            self.factor_trust_region(problem, s, iteration, stats)?;
            stats.iterations += 1;
            let target = (FORCING_MAX.min(r / r_first) * r).max(1e-14 * r_first);
            let mut rejections = 0;
            let r_new = loop {
                let step = self
                    .steihaug(radius, target, stats)
                    .map_err(|source| NonlinearError::LinearSolve { source, iteration })?;
                for ((t, vk), pk) in self.trial.iter_mut().zip(&self.v).zip(&self.dir) {
                    *t = vk + pk;
                }
                let phi_trial = problem.potential(&self.trial);
                let resolvable = step.predicted > POTENTIAL_ROUNDOFF * (self.phi.abs() + phi_trial.abs());
                let mut r_trial = None;
                let rho = if !phi_trial.is_finite() {
                    f64::NEG_INFINITY
                } else if resolvable {
                    (self.phi - phi_trial) / step.predicted
                } else {
                    // Φ cannot tell: the step is judged by the residual it leaves.
                    let rt = problem.residual(&self.trial, &mut self.g_trial);
                    stats.residual_evaluations += 1;
                    r_trial = Some(rt);
                    if rt < r {
                        1.0
                    } else {
                        0.0
                    }
                };
                let mut delta = step.radius;
                if rho < SHRINK_RATIO {
                    delta = SHRINK_RATIO * step.norm.min(delta);
                } else if rho > EXPAND_RATIO && step.boundary {
                    delta *= EXPAND_FACTOR;
                }
                radius = Some(delta);
                if rho > ACCEPT_RATIO {
                    let rt = match r_trial {
                        Some(rt) => rt,
                        None => {
                            stats.residual_evaluations += 1;
                            problem.residual(&self.trial, &mut self.g_trial)
                        }
                    };
                    self.phi = phi_trial;
                    std::mem::swap(&mut self.v, &mut self.trial);
                    std::mem::swap(&mut self.g, &mut self.g_trial);
                    break rt;
                }
                rejections += 1;
                stats.line_search_backtracks += 1;
                if rejections > s.max_backtracks || delta.is_nan() || delta <= 0.0 {
                    return Err(NonlinearError::TrustRegionFailed { iteration, radius: delta, residual: r });
                }
            };
            self.trust.radius = radius.unwrap_or(0.0);
            stats.residuals.push(r_new);
            stats.residual = r_new;
            if !r_new.is_finite() {
                return Err(NonlinearError::NonFinite {
                    quantity: NonFiniteQuantity::Residual,
                    iteration,
                    residual: r_new,
                    tolerance,
                });
            }
            // As in the line-search driver: the model from the previous iterate (left in
            // `trial`), the exact one in the local phase.
            let previous = if r_new <= EXACT_MODEL_RESIDUAL * r_first { &self.v } else { &self.trial };
            problem.iterate_moved(previous, &self.v);
            let contraction = r_new / r;
            r = r_new;
            capped = self.capped_tolerance(problem, s, tolerance);
            stats.residual_tolerance = capped;
            let tolerance = capped;
            let residual_passes = r <= tolerance;
            let update = !s.update_test || {
                let (estimate, allowed) = self.update_error(problem, s, contraction);
                let passes = estimate <= allowed;
                failed_update = (residual_passes && !passes).then_some((estimate, allowed));
                passes
            };
            if update && (residual_passes || r <= self.roundoff_floor(problem)) {
                return Ok(());
            }
            // The stall limit as in the line-search driver: Φ decreases at every accepted
            // step, but the residual may not.
            if r < best {
                (best, best_iteration) = (r, iteration);
            } else if s.stall_limit > 0 && iteration - best_iteration >= s.stall_limit {
                return Err(self.not_converged(iteration, r, tolerance, failed_update));
            }
        }
        Err(self.not_converged(s.max_iterations, r, capped, failed_update))
    }

    /// Writes the definite matrix P at the current iterate and factorizes it (Cholesky; when
    /// even P is not positive definite, shifted by [`super::newton::SHIFTS`] times its largest diagonal entry
    /// until it is), then overwrites the values with the exact Hessian H for CG's products.
    fn factor_trust_region<P: NonlinearProblem>(
        &mut self,
        problem: &mut P,
        s: &NewtonSettings,
        iteration: usize,
        stats: &mut SolveStats,
    ) -> Result<(), NonlinearError> {
        let key = problem.matrix_key();
        let err = |source: LinearSolveError| NonlinearError::LinearSolve { source, iteration };
        self.assemble(problem, true, stats);
        let solver = LinearSolverChoice::Direct;
        if self.system.factor(key, true, solver, true, problem.weights(), stats).map_err(err)? {
            stats.projected_iterations += 1;
            self.factor_shifted(problem, key, solver, iteration, stats)?;
        }
        let start = Instant::now();
        problem.write_matrix(&self.v, s.project_definite, self.system.values_mut());
        stats.matrix_assemblies += 1;
        stats.time_assembly += start.elapsed();
        Ok(())
    }

    /// Steihaug–Toint CG on H·p = −g in the region ‖p‖_P ≤ Δ (Δ₀ = ‖P⁻¹g‖_P when `radius` is
    /// `None`), to ‖H·p + g‖ ≤ `target` in the residual norm; the step is left in `dir`.
    ///
    /// ‖p‖²_P, pᵀPd and dᵀPd follow from CG's recurrences without products with P (Conn, Gould
    /// & Toint 2000, §7.5.1; Gould, Lucidi, Roma & Toint, *SIAM J. Optim.* 9, 1999):
    /// ‖p⁺‖² = ‖p‖² + 2α·pᵀPd + α²·dᵀPd, (pᵀPd)⁺ = β(pᵀPd + α·dᵀPd), (dᵀPd)⁺ = r⁺ᵀz⁺ + β²·dᵀPd.
    fn steihaug(&mut self, radius: Option<f64>, target: f64, stats: &mut SolveStats) -> Result<Step, LinearSolveError> {
        let Newton { system, g, dir: p, rhs: r, cg_weights: w, trust, .. } = self;
        let TrustRegion { z, d, hd, .. } = trust;
        let norm = |r: &[f64]| r.iter().zip(w.iter()).map(|(x, wk)| x * x * wk).sum::<f64>().sqrt();
        p.fill(0.0);
        r.copy_from_slice(g);
        z.copy_from_slice(r);
        system.solve_factor_in_place(z, stats)?;
        for (dk, zk) in d.iter_mut().zip(z.iter()) {
            *dk = -zk;
        }
        let mut rz = dot(r, z);
        let radius = radius.unwrap_or_else(|| rz.max(0.0).sqrt());
        let (mut pp, mut pd, mut dd) = (0.0, 0.0, rz);
        let mut boundary = false;
        for k in 0..CG_MAX_ITERATIONS {
            system.multiply(d, hd);
            stats.cg_iterations += 1;
            let kappa = dot(d, hd);
            let alpha = rz / kappa;
            let pp_next = pp + 2.0 * alpha * pd + alpha * alpha * dd;
            if kappa <= 0.0 || pp_next >= radius * radius {
                // To the boundary along d: the root τ ≥ 0 of ‖p + τd‖²_P = Δ².
                let tau = (-pd + (pd * pd + dd * (radius * radius - pp)).max(0.0).sqrt()) / dd;
                for (pk, dk) in p.iter_mut().zip(d.iter()) {
                    *pk += tau * dk;
                }
                pp = radius * radius;
                boundary = true;
                break;
            }
            for ((pk, rk), (dk, hk)) in p.iter_mut().zip(r.iter_mut()).zip(d.iter().zip(hd.iter())) {
                *pk += alpha * dk;
                *rk += alpha * hk;
            }
            pp = pp_next;
            if norm(r) <= target || k + 1 == CG_MAX_ITERATIONS {
                break;
            }
            z.copy_from_slice(r);
            system.solve_factor_in_place(z, stats)?;
            let rz_next = dot(r, z);
            let beta = rz_next / rz;
            rz = rz_next;
            pd = beta * (pd + alpha * dd);
            dd = rz + beta * beta * dd;
            for (dk, zk) in d.iter_mut().zip(z.iter()) {
                *dk = -zk + beta * *dk;
            }
        }
        // −m(p) from one more product (exact also for the boundary step).
        system.multiply(p, hd);
        let predicted = -(dot(g, p) + 0.5 * dot(p, hd));
        Ok(Step { predicted, norm: pp.max(0.0).sqrt(), boundary, radius })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nonlinear::test_support::{newton_settings, tridiagonal_pattern};
    use crate::nonlinear::{AssembledMatrix, MatrixKey, MatrixPattern};

    /// Φ(v) = (a/2)·vᵀLv + Σ φ(v_k) − bᵀv with L = tridiag(−1, 2, −1) and a separable φ:
    /// g = a·Lv + φ'(v) − b, H = a·L + diag(φ''(v)); the projection clamps φ'' at 0 (a·L is
    /// positive definite, so the projected matrix is).
    struct Separable {
        n: usize,
        a: f64,
        phi: fn(f64) -> (f64, f64, f64),
        b: Vec<f64>,
        weights: Vec<f64>,
        col_offsets: Vec<usize>,
        row_indices: Vec<usize>,
        diagonal: Vec<usize>,
        lie: bool,
    }

    impl Separable {
        fn new(n: usize, a: f64, phi: fn(f64) -> (f64, f64, f64), b: f64) -> Self {
            let (col_offsets, row_indices, diagonal) = tridiagonal_pattern(n);
            let b = (0..n).map(|k| b * (1.0 + 0.1 * (k as f64).sin())).collect();
            Self { n, a, phi, b, weights: vec![1.0; n], col_offsets, row_indices, diagonal, lie: false }
        }
        fn lv(&self, v: &[f64], k: usize) -> f64 {
            let left = if k > 0 { v[k - 1] } else { 0.0 };
            let right = if k + 1 < self.n { v[k + 1] } else { 0.0 };
            2.0 * v[k] - left - right
        }
    }

    impl NonlinearProblem for Separable {
        fn len(&self) -> usize {
            self.n
        }
        fn weights(&self) -> &[f64] {
            &self.weights
        }
        fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
            for k in 0..self.n {
                g[k] = self.a * self.lv(v, k) + (self.phi)(v[k]).1 - self.b[k];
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
            let phi: f64 =
                (0..self.n).map(|k| 0.5 * self.a * v[k] * self.lv(v, k) + (self.phi)(v[k]).0 - self.b[k] * v[k]).sum();
            if self.lie {
                -phi
            } else {
                phi
            }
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
        fn write_matrix(&mut self, v: &[f64], project: bool, values: &mut [f64]) {
            for (j, cols) in self.col_offsets.windows(2).enumerate() {
                for (value, &i) in values[cols[0]..cols[1]].iter_mut().zip(&self.row_indices[cols[0]..cols[1]]) {
                    *value = if i == j {
                        let c = (self.phi)(v[j]).2;
                        2.0 * self.a + if project { c.max(0.0) } else { c }
                    } else {
                        -self.a
                    };
                }
            }
        }
        fn roundoff_floor(&mut self, _v: &[f64], _g: &[f64], _m: AssembledMatrix<'_>) -> f64 {
            0.0
        }
    }

    fn double_well(x: f64) -> (f64, f64, f64) {
        (0.25 * (x * x - 1.0).powi(2), x * x * x - x, 3.0 * x * x - 1.0)
    }

    fn log_well(x: f64) -> (f64, f64, f64) {
        let q = 1.0 + x * x;
        (q.ln(), 2.0 * x / q, 2.0 * (1.0 - x * x) / (q * q))
    }

    fn quartic(x: f64) -> (f64, f64, f64) {
        (0.25 * x.powi(4), x.powi(3), 3.0 * x * x)
    }

    fn solve(
        p: &mut Separable,
        v0: f64,
        globalization: Globalization,
    ) -> (Result<(), NonlinearError>, SolveStats, Vec<f64>) {
        let mut newton = Newton::new();
        let mut stats = SolveStats::default();
        let guess = vec![v0; p.n];
        let result = newton.solve(p, &guess, &newton_settings(globalization), &mut stats);
        (result, stats, newton.solution().to_vec())
    }

    #[test]
    fn converges_quadratically_on_a_convex_problem() {
        let mut p = Separable::new(12, 1.0, quartic, 3.0);
        let (result, stats, v) = solve(&mut p, 0.0, Globalization::TrustRegion);
        result.unwrap();
        let mut g = vec![0.0; 12];
        assert!(p.residual(&v, &mut g) <= 1e-12, "{stats:?}");
        // r_{k+1} ≤ C·r_k² once r_k < 0.1 (the ratio tends to ‖H⁻¹‖·‖H'‖/2 at the root, measured
        // below 0.3 here, so C = 1): the interior steps are exact Newton steps.
        let r = stats.residuals.as_slice();
        for w in r.windows(2).filter(|w| w[0] < 1e-1 && w[1] > 1e-14) {
            assert!(w[1] <= w[0] * w[0], "residuals {r:?}");
        }
        // One factorization (of P) per iteration.
        assert_eq!(stats.iterations, stats.factorizations);
    }

    /// Φ = (a/2)·vᵀLv + Σ ln(1 + v_k²) from v = 5: φ'' < 0 for |v_k| > 1, so H is indefinite
    /// in the whole global phase. The line search (merit) needs 27 iterations and 33
    /// factorizations, the trust region 13 (measured); both end at the root v = 0.
    #[test]
    fn takes_fewer_iterations_than_the_line_search_on_a_non_convex_problem() {
        let run = |globalization| {
            let mut p = Separable::new(20, 0.01, log_well, 0.0);
            let (result, stats, v) = solve(&mut p, 5.0, globalization);
            result.unwrap_or_else(|e| panic!("{globalization:?}: {e}"));
            assert!(v.iter().all(|x| x.abs() < 1e-9), "{globalization:?}: {v:?}");
            stats
        };
        let merit = run(Globalization::Merit);
        let trust = run(Globalization::TrustRegion);
        assert!(merit.iterations >= 20, "{merit:?}");
        assert!(trust.iterations <= 16 && trust.factorizations <= 16, "{trust:?}");
    }

    /// A double well φ = (v² − 1)²/4 started at the hump v ≈ 0: the line search converges in
    /// two iterations to the root next to the start, a maximum of Φ along every v_k (Φ = 5.0);
    /// the trust region leaves along negative curvature to a minimum (Φ < 0, H definite).
    #[test]
    fn finds_a_minimum_where_the_line_search_stops_at_a_maximum() {
        let mut p = Separable::new(20, 0.01, double_well, 0.001);
        let (result, _, v) = solve(&mut p, 0.01, Globalization::Merit);
        result.unwrap();
        assert!(p.potential(&v) > 4.0);
        let (result, stats, v) = solve(&mut p, 0.01, Globalization::TrustRegion);
        result.unwrap();
        assert!(p.potential(&v) < 0.0, "{stats:?}");
        assert!(v.iter().all(|x| 3.0 * x * x - 1.0 > 0.0), "{v:?}");
        assert!(stats.iterations <= 12, "{stats:?}");
    }

    /// A potential that contradicts its residual (−Φ): steps that descend Φ raise it, the
    /// region shrinks until `max_backtracks` rejections in a row, and the solve fails with the
    /// typed error (after iteration 1 accepted an overshoot that the lie rewarded).
    #[test]
    fn a_lying_potential_fails_with_the_typed_error() {
        let mut p = Separable::new(8, 1.0, quartic, 3.0);
        p.lie = true;
        let (result, stats, _) = solve(&mut p, 0.0, Globalization::TrustRegion);
        match result {
            Err(NonlinearError::TrustRegionFailed { iteration, radius, residual }) => {
                assert!(iteration <= 3 && radius > 0.0 && residual > 1.0, "{iteration} {radius} {residual}");
            }
            other => panic!("{other:?}"),
        }
        assert!(stats.line_search_backtracks > newton_settings(Globalization::TrustRegion).max_backtracks);
    }

    /// Problems the trust region does not apply to run the merit line search instead.
    #[test]
    fn falls_back_to_the_line_search_without_a_potential() {
        struct NoPotential(Separable);
        impl NonlinearProblem for NoPotential {
            fn len(&self) -> usize {
                self.0.len()
            }
            fn weights(&self) -> &[f64] {
                self.0.weights()
            }
            fn residual(&mut self, v: &[f64], g: &mut [f64]) -> f64 {
                self.0.residual(v, g)
            }
            fn is_linear(&self) -> bool {
                false
            }
            fn is_symmetric(&self) -> bool {
                true
            }
            fn pattern(&mut self) -> MatrixPattern<'_> {
                self.0.pattern()
            }
            fn matrix_key(&self) -> MatrixKey {
                self.0.matrix_key()
            }
            fn write_matrix(&mut self, v: &[f64], project: bool, values: &mut [f64]) {
                self.0.write_matrix(v, project, values)
            }
        }
        let mut newton = Newton::new();
        let (mut a, mut b) = (SolveStats::default(), SolveStats::default());
        let mut p = NoPotential(Separable::new(10, 0.1, quartic, 2.0));
        newton.solve(&mut p, &[3.0; 10], &newton_settings(Globalization::TrustRegion), &mut a).unwrap();
        let trust = newton.solution().to_vec();
        newton.solve(&mut p, &[3.0; 10], &newton_settings(Globalization::Merit), &mut b).unwrap();
        assert_eq!(trust, newton.solution());
        assert_eq!((a.iterations, a.line_search_backtracks), (b.iterations, b.line_search_backtracks));
    }
}
