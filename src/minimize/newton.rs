use super::{MinimizeError, Progress, StaticEnergy};
use crate::linsolve::{LinearSolveError, DEFAULT_DENSE_FRACTION};
use crate::nonlinear::{
    self, AssembledMatrix, Globalization, LinearSolverChoice, MatrixKey, MatrixPattern, NonFiniteQuantity,
    NonlinearError, NonlinearProblem, SolveStats,
};

/// Multiple of ε·max_k Σ_j |H_kj|·|p_j| below which a gradient is rounding noise (the size of
/// the terms the force is summed from, estimated with the assembled Hessian).
const ROUNDOFF_FACTOR: f64 = 16.0;

/// Φ(p) = E(p) + ½σ|p − a|²: the energy itself (σ = 0), or the proximal energy whose minimiser
/// is one backward-Euler step of the gradient flow with τ = 1/σ from a.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Proximal<'a> {
    pub(crate) shift: f64,
    pub(crate) anchor: &'a [f64],
}

/// Stopping and globalization settings of one Newton solve.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NewtonSettings {
    pub(crate) method: &'static str,
    pub(crate) tolerance: f64,
    pub(crate) max_iterations: usize,
    pub(crate) max_backtracks: usize,
}

/// The nonlinear driver and the work vectors of Newton's method on an energy, kept between
/// solves so that the pattern's symbolic analysis runs once per topology.
#[derive(Default)]
pub(crate) struct NewtonWorkspace {
    newton: nonlinear::Newton,
    ones: Vec<f64>,
    terms: Vec<f64>,
}

/// Φ (see [`Proximal`]) as a [`NonlinearProblem`]: the residual is ∇Φ measured in the max-norm
/// (newtons), the system matrix the Hessian ∇²Φ = −K (+ σI) on the Jacobian pattern, factorized
/// whole (no diagonal tail), and the potential Φ itself.
struct EnergyProblem<'w, 'e, 'a, const D: usize> {
    energy: &'w mut StaticEnergy<'e, D>,
    prox: Option<Proximal<'a>>,
    ones: &'w [f64],
    terms: &'w mut [f64],
    /// The first particle whose force was not finite in the last gradient evaluation.
    failed: Option<usize>,
}

impl<const D: usize> NonlinearProblem for EnergyProblem<'_, '_, '_, D> {
    fn len(&self) -> usize {
        self.ones.len()
    }

    fn weights(&self) -> &[f64] {
        self.ones
    }

    fn residual(&mut self, p: &[f64], g: &mut [f64]) -> f64 {
        if let Err(q) = self.energy.gradient(p, g) {
            self.failed = Some(q);
            return f64::NAN;
        }
        if let Some(x) = self.prox {
            for ((gk, pk), ak) in g.iter_mut().zip(p).zip(x.anchor) {
                *gk += x.shift * (pk - ak);
            }
        }
        g.iter().fold(0.0, |m: f64, c| m.max(c.abs()))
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

    fn potential(&mut self, p: &[f64]) -> f64 {
        let mut phi = self.energy.energy(p);
        if let Some(x) = self.prox {
            phi += 0.5 * x.shift * p.iter().zip(x.anchor).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        }
        phi
    }

    fn pattern(&mut self) -> MatrixPattern<'_> {
        let model = self.energy.model();
        let version = model.topology_version();
        let pattern = model.pattern();
        MatrixPattern {
            layout_version: version,
            symbolic_version: version,
            dim: pattern.dim(),
            coupled_dim: pattern.dim(),
            coupled_nnz: pattern.nnz(),
            block: D,
            col_offsets: pattern.col_offsets(),
            row_indices: pattern.row_indices(),
            diagonal: pattern.diagonal_slots(),
        }
    }

    fn matrix_key(&self) -> MatrixKey {
        let shift = self.prox.map_or(0.0, |x| x.shift);
        MatrixKey { structure: self.energy.model_ref().topology_version(), parameters: [shift, 0.0] }
    }

    fn write_matrix(&mut self, p: &[f64], project: bool, values: &mut [f64]) {
        self.energy.hessian(p, values, project);
        if let Some(x) = self.prox {
            for &s in self.energy.model().pattern().diagonal_slots() {
                values[s] += x.shift;
            }
        }
    }

    /// ROUNDOFF_FACTOR·ε·max_k Σ_j |H_kj|·|p_j| with the last assembled H (+ σI): the level
    /// below which ∇Φ cannot be resolved, since the forces are sums of terms of that size.
    fn roundoff_floor(&mut self, p: &[f64], _g: &[f64], h: AssembledMatrix<'_>) -> f64 {
        let (cp, ri, values) = (h.matrix.col_offsets(), h.matrix.row_indices(), h.matrix.values());
        self.terms.fill(0.0);
        for (j, &pj) in p.iter().enumerate() {
            for k in cp[j]..cp[j + 1] {
                self.terms[ri[k]] += values[k].abs() * pj.abs();
            }
        }
        ROUNDOFF_FACTOR * f64::EPSILON * self.terms.iter().fold(0.0, |m: f64, &t| m.max(t))
    }
}

/// Newton's method on Φ (see [`Proximal`]) from `p`, run by the crate's nonlinear driver
/// ([`crate::nonlinear::Newton`]) in its definite mode: each iteration assembles the sparse
/// Hessian ∇²Φ = −K (+ σI) on the Jacobian pattern, factorizes it with the direct solver
/// (Cholesky; faer's dense kernels when the pattern is dense) and takes d = −H⁻¹∇Φ.
/// When H is not positive definite (compressed springs), the forces' projected Jacobians are
/// used instead, then a diagonal shift, so that d always descends. A backtracking line search
/// on Φ accepts a step under the Armijo condition or, where Φ is flat to rounding, the
/// approximate Armijo condition on the directional derivative (Hager & Zhang 2005). Converged
/// when max|∇Φ| ≤ tolerance, or below the rounding level of ∇Φ once a Hessian is known (so a
/// tolerance below round-off cannot make a solved problem fail); quadratic near a
/// non-degenerate minimum (Nocedal & Wright, *Numerical Optimization*, §3.3 and §3.4). From a
/// far start (the flat cloth) the line search damps the first tens of steps. On success `p`
/// holds the minimiser; on an error it is unchanged.
pub(crate) fn minimize<const D: usize>(
    ws: &mut NewtonWorkspace,
    energy: &mut StaticEnergy<'_, D>,
    p: &mut [f64],
    prox: Option<Proximal<'_>>,
    settings: &NewtonSettings,
) -> Result<Progress, MinimizeError> {
    let n = energy.dim();
    ws.ones.clear();
    ws.ones.resize(n, 1.0);
    ws.terms.resize(n, 0.0);
    let driver = nonlinear::NewtonSettings {
        residual_rtol: 0.0,
        residual_atol: settings.tolerance,
        update_test: false,
        update_rtol: 0.0,
        update_atol: 0.0,
        max_iterations: settings.max_iterations,
        single_iteration: false,
        globalization: Globalization::Descent,
        max_backtracks: settings.max_backtracks,
        modified_newton: false,
        modified_newton_contraction: 0.5,
        reuse_step_ratio: 0.0,
        project_definite: false,
        definite: true,
        linear_solver: LinearSolverChoice::Direct,
        dense_fraction: DEFAULT_DENSE_FRACTION,
        reuse_linear_factorization: false,
        predicted_convergence: false,
        stall_limit: 0,
    };
    let mut problem = EnergyProblem { energy, prox, ones: &ws.ones, terms: &mut ws.terms, failed: None };
    let mut stats = SolveStats::default();
    let result = ws.newton.solve(&mut problem, p, &driver, &mut stats);
    let method = settings.method;
    let failed = problem.failed;
    match result {
        Ok(()) => {
            p.copy_from_slice(ws.newton.solution());
            Ok(Progress {
                iterations: stats.iterations,
                residual: stats.residual,
                hessian_assemblies: stats.matrix_assemblies,
                factorizations: stats.factorizations,
                projected: stats.projected_iterations,
                line_search_backtracks: stats.line_search_backtracks,
                restarts: 0,
                linear_solver: stats.linear_solver,
            })
        }
        Err(e) => Err(match e {
            NonlinearError::NotConverged { iterations, residual, .. }
            | NonlinearError::UpdateNotConverged { iterations, residual, .. } => {
                MinimizeError::NotConverged { method, iterations, residual, tolerance: settings.tolerance }
            }
            NonlinearError::NonFinite { quantity: NonFiniteQuantity::Residual, iteration, .. } => {
                MinimizeError::NonFinite { quantity: "force", particle: failed, iteration }
            }
            NonlinearError::NonFinite { iteration, .. } => {
                MinimizeError::NonFinite { quantity: "energy", particle: None, iteration }
            }
            // Minimization searches (Descent) and never runs the trust region.
            NonlinearError::LineSearchFailed { iteration, residual }
            | NonlinearError::TrustRegionFailed { iteration, residual, .. } => {
                MinimizeError::LineSearchFailed { method, iteration, residual }
            }
            NonlinearError::Indefinite { iteration, shift } => MinimizeError::IndefiniteHessian { iteration, shift },
            NonlinearError::LinearSolve { source: LinearSolveError::NonFinite, iteration } => {
                MinimizeError::NonFinite { quantity: "Hessian", particle: None, iteration }
            }
            NonlinearError::LinearSolve { source, .. } => MinimizeError::LinearSolve(source),
            // Minimization never takes an unchecked single iteration.
            NonlinearError::StepCheckFailed { after, .. } => {
                MinimizeError::LineSearchFailed { method, iteration: 1, residual: after }
            }
        }),
    }
}
