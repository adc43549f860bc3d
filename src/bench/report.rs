//! The suite's results as plain data (serialized as JSON with every number).

use super::case::{ReferenceKind, Suite, SweepFamily};
use super::cost_growth::CostGrowth;
use super::energy_decay::EnergyDecay;
use super::reference::ReferenceSolution;
use super::stability::{StabilityResult, StableStep};
use super::work_precision::WorkPoint;

/// How a ratio of step limits is known.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bound {
    /// Both limits were bracketed.
    Measured,
    /// The true ratio is at least the value.
    AtLeast,
    /// The true ratio is at most the value.
    AtMost,
    /// Both limits are bounds in the same direction.
    Unknown,
}

/// h_limit / h_limit(forward Euler).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepRatio {
    /// The ratio of the two limits' values.
    pub value: f64,
    /// How it is known.
    pub bound: Bound,
}

impl StepRatio {
    /// The ratio of `a` to `b`.
    pub fn of(a: &StableStep, b: &StableStep) -> Self {
        use StableStep::*;
        let bound = match (a, b) {
            (NotMeasured, _) | (_, NotMeasured) => Bound::Unknown,
            (Between { .. }, Between { .. }) => Bound::Measured,
            (AtLeast { .. }, AtLeast { .. }) | (Below { .. }, Below { .. }) => Bound::Unknown,
            (AtLeast { .. }, _) | (_, Below { .. }) => Bound::AtLeast,
            (Below { .. }, _) | (_, AtLeast { .. }) => Bound::AtMost,
        };
        Self { value: a.value() / b.value(), bound }
    }

    /// "1234", "≥1234", "≤0.5", "?".
    pub fn display(&self) -> String {
        let v = if self.value >= 100.0 { format!("{:.0}", self.value) } else { format!("{:.3}", self.value) };
        match self.bound {
            Bound::Measured => v,
            Bound::AtLeast => format!("≥{v}"),
            Bound::AtMost => format!("≤{v}"),
            Bound::Unknown => "?".into(),
        }
    }
}

/// The linear-theory limit θ*/ω_max of an explicit scheme on the chain.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum AnalyticLimit {
    /// Stable for h ≤ `h`.
    Step {
        /// θ*/ω_max in s.
        h: f64,
        /// θ*, the scheme's imaginary-axis stability limit.
        theta: f64,
    },
    /// No limit on the imaginary axis (A-stable).
    Unbounded,
    /// Grows at every h on undamped modes (no stability interval on the imaginary axis).
    None,
}

/// How the reference was obtained.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceSummary {
    /// Exact or DOP853.
    pub kind: ReferenceKind,
    /// Accepted steps of the reference run.
    pub steps: Option<usize>,
    /// Estimate of its max position error (m): the distance to the check run.
    pub error_estimate: Option<f64>,
    /// Met the tolerance.
    pub converged: bool,
    /// Stopped by the suite's time budget (see [`ReferenceSolution::capped`]).
    #[serde(default)]
    pub capped: bool,
    /// Read from the cache.
    pub from_cache: bool,
    /// Wall time of the reference runs in s (0 when read from the cache).
    #[serde(default)]
    pub compute_time: f64,
}

impl From<&ReferenceSolution> for ReferenceSummary {
    fn from(r: &ReferenceSolution) -> Self {
        Self {
            kind: r.kind,
            steps: r.steps,
            error_estimate: r.error_estimate,
            converged: r.converged,
            capped: r.capped,
            from_cache: r.from_cache,
            compute_time: if r.from_cache { 0.0 } else { r.compute_time },
        }
    }
}

/// One integrator on one case.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IntegratorReport {
    /// The integrator's name.
    pub integrator: String,
    /// Solves a nonlinear system per step.
    pub implicit: bool,
    /// Order of accuracy.
    pub order: usize,
    /// The stability search.
    pub stability: StabilityResult,
    /// The limit over forward Euler's.
    pub ratio_to_forward_euler: Option<StepRatio>,
    /// θ*/ω_max from docs/oracles.md's chain frequencies (chain cases).
    pub analytic_limit: Option<AnalyticLimit>,
    /// The run at the case's default step.
    pub default_point: WorkPoint,
    /// The work-precision sweep.
    pub sweep: Vec<WorkPoint>,
    /// Energy history (energy cases).
    pub energy: Option<EnergyDecay>,
}

/// One error-controlled scheme's tolerance sweep on one case.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdaptiveReport {
    /// The scheme's name.
    pub integrator: String,
    /// Solves a nonlinear system per step.
    pub implicit: bool,
    /// Order of accuracy.
    pub order: usize,
    /// One point per tolerance (rtol = atol), loosest first.
    pub points: Vec<WorkPoint>,
}

/// One case.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CaseReport {
    /// Case name.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Horizon T (s).
    pub horizon: f64,
    /// Default step (s).
    pub default_h: f64,
    /// Largest step tried by the stability search (s).
    pub h_max: f64,
    /// Stiffness-sweep membership.
    pub sweep: Option<(SweepFamily, f64)>,
    /// Particles.
    pub particles: usize,
    /// The reference.
    pub reference: ReferenceSummary,
    /// 2/ω_max of the chain (docs/oracles.md, one end fixed).
    pub two_over_omega_max: Option<f64>,
    /// One entry per integrator.
    pub results: Vec<IntegratorReport>,
    /// Tolerance sweeps of the error-controlled schemes (cases with a sweep).
    #[serde(default)]
    pub adaptive: Vec<AdaptiveReport>,
}

/// One "must hold" property of the suite.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Check {
    /// What is claimed.
    pub claim: String,
    /// Held (`None`: could not be checked, e.g. the scheme is not registered).
    pub passed: Option<bool>,
    /// The numbers.
    pub detail: String,
}

/// Everything the suite measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SuiteReport {
    /// The suite run.
    pub suite: Suite,
    /// Crate version.
    pub version: String,
    /// The definitions used (error metric, stability criterion), in words.
    pub definitions: Vec<String>,
    /// Per case.
    pub cases: Vec<CaseReport>,
    /// Cost growth per implicit scheme.
    pub cost_growth: Vec<CostGrowth>,
    /// The "must hold" properties.
    pub checks: Vec<Check>,
    /// Wall time of the whole suite (s).
    pub wall_time: f64,
}
