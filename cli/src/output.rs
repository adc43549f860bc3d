//! What a run produced, in the form written by `--output` and printed by the summary.

use serde::Serialize;
use stiff::integrator::adaptive::{AdaptiveOptions, AdaptiveStats};
use stiff::integrator::StepStats;
use stiff::system::{EnergyReport, ParticleSystem};

/// Energy terms in J, with the balance kinetic + potential + dissipated − external work.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Energy {
    pub kinetic: f64,
    pub potential: f64,
    pub dissipated: f64,
    pub external_work: f64,
    pub balance: f64,
}

impl From<EnergyReport> for Energy {
    fn from(e: EnergyReport) -> Self {
        Self {
            kinetic: e.kinetic,
            potential: e.potential,
            dissipated: e.dissipated,
            external_work: e.external_work,
            balance: e.balance(),
        }
    }
}

/// Energy and extent at one time.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sample {
    pub t: f64,
    pub energy: Energy,
    /// max over particles of |x_i| in m.
    pub max_abs_x: f64,
}

impl From<stiff::scene::Sample> for Sample {
    fn from(s: stiff::scene::Sample) -> Self {
        Self { t: s.t, energy: s.energy.into(), max_abs_x: s.max_abs_x }
    }
}

/// Counters of the whole run (from the accumulated [`StepStats`]) and its wall time.
#[derive(Clone, Debug, Serialize)]
pub struct Stats {
    pub steps: usize,
    pub wall_time_s: f64,
    pub force_evaluations: usize,
    pub jacobian_assemblies: usize,
    pub damping_assemblies: usize,
    pub newton_iterations: usize,
    pub newton_iterations_per_step: f64,
    pub factorizations: usize,
    pub factorization_reuses: usize,
    pub symbolic_analyses: usize,
    pub linear_solver: Option<String>,
    /// The Jacobian the last Newton solve iterated with (e.g. "exact, frozen dampers").
    pub newton_jacobian: Option<String>,
    pub indefinite_fallbacks: usize,
    pub cg_iterations: usize,
    pub line_search_backtracks: usize,
    pub step_halvings: usize,
    pub time_assembly_s: f64,
    pub time_factorization_s: f64,
    pub time_solve_s: f64,
    /// Nonlinear solves that stopped at their budget (`--solver quasi-newton`).
    pub unconverged_solves: usize,
    /// Budgeted steps refused by the energy guard that continued for another budget.
    pub budget_extensions: usize,
    /// Budgeted BDF2 steps refused by the energy guard that were retried as backward Euler.
    pub budget_restarts: usize,
    /// The residual the last solve reached and its tolerance (m/s).
    pub last_residual: f64,
    pub last_residual_tolerance: f64,
}

impl Stats {
    pub fn new(s: &StepStats, wall_time_s: f64) -> Self {
        Self {
            steps: s.steps,
            wall_time_s,
            force_evaluations: s.force_evaluations,
            jacobian_assemblies: s.jacobian_assemblies,
            damping_assemblies: s.damping_assemblies,
            newton_iterations: s.newton_iterations,
            newton_iterations_per_step: if s.steps > 0 { s.newton_iterations as f64 / s.steps as f64 } else { 0.0 },
            factorizations: s.factorizations,
            factorization_reuses: s.factorization_reuses,
            symbolic_analyses: s.symbolic_analyses,
            linear_solver: s.linear_solver.map(|k| k.to_string()),
            newton_jacobian: s.newton_jacobian.map(|j| j.to_string()),
            indefinite_fallbacks: s.indefinite_fallbacks,
            cg_iterations: s.cg_iterations,
            line_search_backtracks: s.line_search_backtracks,
            step_halvings: s.step_halvings,
            time_assembly_s: s.time_assembly.as_secs_f64(),
            time_factorization_s: s.time_factorization.as_secs_f64(),
            time_solve_s: s.time_solve.as_secs_f64(),
            unconverged_solves: s.unconverged_solves,
            budget_extensions: s.budget_extensions,
            budget_restarts: s.budget_restarts,
            last_residual: s.residual,
            last_residual_tolerance: s.residual_tolerance,
        }
    }
}

/// The particles of a scene by kind.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Counts {
    pub particles: usize,
    pub free: usize,
    pub pinned: usize,
    pub kinematic: usize,
    pub forces: usize,
}

impl Counts {
    pub fn of<const D: usize>(sys: &ParticleSystem<D>) -> Self {
        use stiff::state::ParticleKind;
        let kinds = sys.model().kinds();
        let count = |f: fn(&ParticleKind<D>) -> bool| kinds.iter().filter(|k| f(k)).count();
        Self {
            particles: kinds.len(),
            free: count(|k| matches!(k, ParticleKind::Free)),
            pinned: count(|k| matches!(k, ParticleKind::Pinned)),
            kinematic: count(|k| matches!(k, ParticleKind::Kinematic(_))),
            forces: sys.model().forces().len(),
        }
    }
}

/// Whether a run reached its end time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// It reached t_end and passed every check.
    Complete,
    /// It stopped early (see `error`); the state is the last one that passed the checks.
    Failed,
}

/// Everything `--output` writes: the final state, energy at start and end, statistics and
/// (with an output interval) the energy history. A failed run writes the last state that
/// passed the checks, with `partial` true and the reason in `error`.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    pub status: Status,
    pub partial: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    pub scene: String,
    pub dimension: usize,
    pub counts: Counts,
    pub integrator: String,
    /// The fixed step (none for an error-controlled run).
    pub dt: Option<f64>,
    pub t_end: f64,
    pub t: f64,
    pub positions: Vec<Vec<f64>>,
    pub velocities: Vec<Vec<f64>>,
    pub energy: Energy,
    pub energy_start: Energy,
    pub max_abs_x: f64,
    pub stats: Stats,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub history: Vec<Sample>,
    /// Tolerances and decisions of an error-controlled run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<AdaptiveSummary>,
}

/// What an error-controlled run asked for and decided.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AdaptiveSummary {
    pub rtol: f64,
    pub atol: f64,
    pub accepted: usize,
    pub rejected: usize,
    pub newton_failures: usize,
    pub non_finite_failures: usize,
    pub smallest_step: f64,
    pub largest_step: f64,
    /// The first step tried (given with --dt, or chosen from the derivatives at the start).
    pub initial_step: f64,
}

impl AdaptiveSummary {
    pub fn new(o: &AdaptiveOptions, s: &AdaptiveStats) -> Self {
        Self {
            rtol: o.rtol,
            atol: o.atol,
            accepted: s.accepted,
            rejected: s.rejected,
            newton_failures: s.newton_failures,
            non_finite_failures: s.non_finite_failures,
            smallest_step: s.smallest_step,
            largest_step: s.largest_step,
            initial_step: s.initial_step,
        }
    }
}

pub fn points<const D: usize>(x: &[[f64; D]]) -> Vec<Vec<f64>> {
    x.iter().map(|p| p.to_vec()).collect()
}
