use crate::setters::chainable_setters;
use std::cell::RefCell;

use argmin::core::{CostFunction, Executor, Gradient as ArgminGradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;

use super::{FitError, Transform};
use crate::gradient::{adjoint_gradient, GradientError, GradientRun, GradientStats, Parameters, TrajectoryLoss};
use crate::system::ParticleSystem;

/// Options of [`fit`]. Plain data; every field has a documented default.
///
/// `#[non_exhaustive]`: start from `FitOptions::default()` and set fields with the chainable setters of
/// the same name, or assign them.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct FitOptions {
    /// L-BFGS iterations at most (default 100).
    pub max_iterations: u64,
    /// L-BFGS memory m (default 7).
    pub memory: usize,
    /// Stop when ‖∇_θ(L/L₀)‖₂ falls below this (default 1e-9): the gradient of the loss
    /// relative to its starting value L₀, in the transformed θ (θ = ln(p/p₀) for a log
    /// transform, so 1e-9 is a relative change of p of that order per unit of L/L₀).
    pub gradient_tolerance: f64,
    /// Stop when L/L₀ changes by less than this between iterations (default 1e-15).
    pub cost_tolerance: f64,
    /// One transform per parameter; `None` (default): [`Transform::Log`] for the quantities that
    /// must stay positive ([`Parameters::positive`]), [`Transform::Identity`] for the others.
    pub transforms: Option<Vec<Transform>>,
}

chainable_setters!(FitOptions {
    max_iterations: u64,
    memory: usize,
    gradient_tolerance: f64,
    cost_tolerance: f64,
    transforms: Option<Vec<Transform>>,
});

impl Default for FitOptions {
    fn default() -> Self {
        Self { max_iterations: 100, memory: 7, gradient_tolerance: 1e-9, cost_tolerance: 1e-15, transforms: None }
    }
}

/// What a fit found.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// Parameter names, in order.
    pub names: Vec<String>,
    /// Starting values.
    pub initial: Vec<f64>,
    /// Fitted values (applied to the system).
    pub values: Vec<f64>,
    /// Loss at the start and at the fitted values.
    pub initial_loss: f64,
    /// Loss at the fitted values.
    pub loss: f64,
    /// dL/dp at the fitted values.
    pub gradient: Vec<f64>,
    /// L-BFGS iterations.
    pub iterations: u64,
    /// Gradient evaluations (each one forward run and one backward sweep); the line search's
    /// cost requests at the same point are answered from the same evaluation.
    pub evaluations: usize,
    /// Loss of every evaluation, in order.
    pub history: Vec<f64>,
    /// Why L-BFGS stopped (argmin's termination reason).
    pub termination: String,
    /// Work of all evaluations, summed.
    pub stats: GradientStats,
}

impl FitReport {
    /// |p/p_true − 1| for each parameter, against known true values.
    pub fn relative_errors(&self, truth: &[f64]) -> Vec<f64> {
        self.values.iter().zip(truth).map(|(p, t)| (p / t - 1.0).abs()).collect()
    }
}

impl std::fmt::Display for FitReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "loss {:.6e} -> {:.6e} in {} L-BFGS iterations ({} gradient evaluations; {})",
            self.initial_loss, self.loss, self.iterations, self.evaluations, self.termination
        )?;
        for ((name, p0), p) in self.names.iter().zip(&self.initial).zip(&self.values) {
            writeln!(f, "  {name:<24} {p0:>14.6e} -> {p:>14.6e}")?;
        }
        Ok(())
    }
}

/// Fits `params` of `sys` to minimize `loss` over `run` with argmin's L-BFGS (More–Thuente
/// line search, c₁ = 1e-4, c₂ = 0.9; Nocedal & Wright, *Numerical Optimization*, Alg. 7.5 and
/// §3.5), on the normalized cost L(p(θ))/L₀ with each parameter reparametrized by its
/// [`Transform`] (bounds and positivity become unconstrained θ). Each cost request runs the
/// forward simulation and the adjoint sweep ([`adjoint_gradient`]); the gradient request at the
/// same point reuses it.
///
/// On success the fitted values are applied to `sys`. A loss that is already zero returns at
/// once.
///
/// # Errors
/// [`FitError::Gradient`] when a simulation fails (at the start, or at a trial point the line
/// search asked for — the system then keeps the best values found so far), a transform that
/// cannot start from a value, argmin's own errors.
pub fn fit<const D: usize>(
    sys: &mut ParticleSystem<D>,
    params: &Parameters,
    run: &GradientRun,
    loss: &dyn TrajectoryLoss<D>,
    options: &FitOptions,
) -> Result<FitReport, FitError> {
    let names = params.names();
    let initial = params.values(sys);
    let transforms = match &options.transforms {
        Some(t) if t.len() != params.len() => {
            return Err(FitError::TransformCount { expected: params.len(), found: t.len() })
        }
        Some(t) => t.clone(),
        None => params.positive().iter().map(|&p| if p { Transform::Log } else { Transform::Identity }).collect(),
    };
    for ((t, &p0), name) in transforms.iter().zip(&initial).zip(&names) {
        t.check(p0).map_err(|reason| FitError::Transform { parameter: name.clone(), value: p0, reason })?;
    }
    let start = adjoint_gradient(sys, params, run, loss)?;
    let mut objective = Objective {
        sys,
        params,
        run,
        loss,
        transforms: &transforms,
        initial: &initial,
        scale: if start.loss > 0.0 { 1.0 / start.loss } else { 1.0 },
        cache: None,
        failure: None,
        history: vec![start.loss],
        stats: start.stats,
        evaluations: 1,
        best: (start.loss, initial.clone(), start.gradient.clone()),
    };
    let theta0 = vec![0.0; params.len()];
    let (iterations, termination) = if start.loss == 0.0 || params.is_empty() {
        (0, "the loss is zero at the start".to_string())
    } else {
        objective.cache = Some((theta0.clone(), 1.0, objective.chain(&theta0, &start.gradient)));
        let line_search = MoreThuenteLineSearch::new().with_c(1e-4, 0.9).map_err(solver_error)?;
        let solver = LBFGS::new(line_search, options.memory)
            .with_tolerance_grad(options.gradient_tolerance)
            .and_then(|s| s.with_tolerance_cost(options.cost_tolerance))
            .map_err(solver_error)?;
        let problem = ArgminObjective(RefCell::new(&mut objective));
        let result = Executor::new(problem, solver)
            .configure(|s| s.param(theta0).max_iters(options.max_iterations))
            .timer(false)
            .run()
            .map(|result| {
                let state = result.state();
                let reason = state.get_termination_reason().map_or("stopped".to_string(), |r| r.text().to_string());
                (state.get_iter(), reason)
            });
        if let Some(failure) = objective.failure.take() {
            let best = objective.best.1.clone();
            params.apply(objective.sys, &best)?;
            return Err(failure.into());
        }
        result.map_err(solver_error)?
    };
    let (best_loss, values, gradient) = objective.best.clone();
    params.apply(objective.sys, &values)?;
    Ok(FitReport {
        names,
        initial: initial.clone(),
        values,
        initial_loss: start.loss,
        loss: best_loss,
        gradient,
        iterations,
        evaluations: objective.evaluations,
        history: objective.history,
        termination,
        stats: objective.stats,
    })
}

fn solver_error(e: argmin::core::Error) -> FitError {
    FitError::Solver { message: e.to_string() }
}

/// The normalized cost c(θ) = L(p(θ))/L₀ and its gradient, with the last evaluation cached.
struct Objective<'s, 'a, const D: usize> {
    sys: &'s mut ParticleSystem<D>,
    params: &'a Parameters,
    run: &'a GradientRun,
    loss: &'a dyn TrajectoryLoss<D>,
    transforms: &'a [Transform],
    initial: &'a [f64],
    scale: f64,
    cache: Option<(Vec<f64>, f64, Vec<f64>)>,
    failure: Option<GradientError>,
    history: Vec<f64>,
    stats: GradientStats,
    evaluations: usize,
    /// The lowest loss seen, its parameters and dL/dp there.
    best: (f64, Vec<f64>, Vec<f64>),
}

impl<const D: usize> Objective<'_, '_, D> {
    fn physical(&self, theta: &[f64]) -> Vec<f64> {
        theta.iter().zip(self.transforms).zip(self.initial).map(|((&th, t), &p0)| t.apply(th, p0).0).collect()
    }

    /// ∇_θ c = (dL/dp ∘ dp/dθ)/L₀.
    fn chain(&self, theta: &[f64], grad_p: &[f64]) -> Vec<f64> {
        theta
            .iter()
            .zip(self.transforms)
            .zip(self.initial)
            .zip(grad_p)
            .map(|(((&th, t), &p0), &g)| self.scale * g * t.apply(th, p0).1)
            .collect()
    }

    fn evaluate(&mut self, theta: &[f64]) -> Result<(f64, Vec<f64>), GradientError> {
        if let Some((at, c, g)) = &self.cache {
            if at.as_slice() == theta {
                return Ok((*c, g.clone()));
            }
        }
        let p = self.physical(theta);
        self.params.apply(self.sys, &p)?;
        let g = adjoint_gradient(self.sys, self.params, self.run, self.loss)?;
        self.evaluations += 1;
        self.history.push(g.loss);
        self.stats.accumulate(&g.stats);
        if g.loss < self.best.0 {
            self.best = (g.loss, p, g.gradient.clone());
        }
        let c = self.scale * g.loss;
        let grad = self.chain(theta, &g.gradient);
        self.cache = Some((theta.to_vec(), c, grad.clone()));
        Ok((c, grad))
    }
}

/// argmin's view (it evaluates through `&self`; the objective mutates the system).
struct ArgminObjective<'o, 's, 'a, const D: usize>(RefCell<&'o mut Objective<'s, 'a, D>>);

impl<const D: usize> ArgminObjective<'_, '_, '_, D> {
    fn evaluate(&self, theta: &[f64]) -> Result<(f64, Vec<f64>), argmin::core::Error> {
        let mut o = self.0.borrow_mut();
        if !theta.iter().all(|t| t.is_finite()) {
            return Err(argmin::core::Error::msg("L-BFGS produced a non-finite iterate"));
        }
        o.evaluate(theta).map_err(|e| {
            let message = e.to_string();
            o.failure.get_or_insert(e);
            argmin::core::Error::msg(message)
        })
    }
}

impl<const D: usize> CostFunction for ArgminObjective<'_, '_, '_, D> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, theta: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.evaluate(theta)?.0)
    }
}

impl<const D: usize> ArgminGradient for ArgminObjective<'_, '_, '_, D> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, theta: &Self::Param) -> Result<Vec<f64>, argmin::core::Error> {
        Ok(self.evaluate(theta)?.1)
    }
}
