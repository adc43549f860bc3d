//! Runs a suite: the references (in parallel), then case by case the stability searches (in
//! parallel), the work-precision sweeps and tolerance sweeps (timed, one at a time) and the
//! energy series (in parallel); then cost growth and the checks.
//!
//! **Reporting as it goes.** Every phase of every case is announced to a [`Progress`] (the
//! command line draws a bar on a terminal and prints plain lines otherwise) and every result is
//! appended to `results.jsonl` in the output directory as soon as it exists
//! ([`super::stream`]), so an interrupted suite keeps what it measured.
//!
//! **Caps.** Wall-time caps keep the full suite within its budget ([`SuiteOptions::new`] has
//! the numbers): the suite ([`SuiteOptions::time_budget`]), each case
//! ([`SuiteOptions::case_time_limit`], and never more than its share of what is left of the
//! budget: once a case has used its cap, its remaining runs are skipped), each timed run
//! ([`SuiteOptions::run_time_limit`], [`SuiteOptions::adaptive_time_limit`]), each stability
//! search ([`StabilityOptions::time_limit`], and never past the case's cap) and each
//! cost-growth integrator. A run stopped by a cap is marked `capped` (`WorkPoint::capped`,
//! `StabilityResult::capped`) and reported as such, never as failed: it says nothing about the
//! scheme. The references are not capped (a case without one has no errors); they are cached.
//!
//! **Parallelism.** [`SuiteOptions::jobs`] threads (rayon) run the untimed searches and
//! series; timed runs always go one at a time, so that they do not compete for the cores.

use crate::setters::chainable_setters;
use std::path::PathBuf;
use std::time::Instant;

use super::case::{all_cases, suite_cases, BenchCase, Suite};
use super::checks;
use super::cost_growth::{cost_growth, CostGrowth};
use super::energy_decay::{energy_decay, EnergyDecay};
use super::error::BenchError;
use super::reference::{
    reference_until, shipped_reference, ReferenceSolution, CHECK_TOLERANCE, FINE_TOLERANCE, REFERENCE_TOLERANCE,
};
use super::report::{AdaptiveReport, AnalyticLimit, CaseReport, IntegratorReport, StepRatio, SuiteReport};
use super::stability::{largest_stable_step, StabilityOptions, StabilityResult};
use super::stream::ResultStream;
use super::tolerance_sweep::{
    fixed_step_kinds, measure_adaptive, swept_kinds, AdaptiveLimits, FULL_TOLERANCES, QUICK_TOLERANCES,
};
use super::work_precision::{mark_pareto, measure, sweep_steps, TimingOptions, WorkPoint};
use crate::analysis::StabilityModel;
use crate::integrator::IntegratorKind;

/// Wall-time budget of the full suite in s (18 minutes; the target is 20 on two cores).
pub const FULL_SUITE_BUDGET: f64 = 18.0 * 60.0;

/// Share of [`SuiteOptions::time_budget`] the references may take (they are cached, so this
/// binds only on a machine's first run): a reference unfinished by then is marked capped.
pub const REFERENCE_SHARE: f64 = 0.3;

/// Share of [`SuiteOptions::time_budget`] kept for the cost-growth measurement.
pub const COST_GROWTH_SHARE: f64 = 0.1;

/// What to run and how hard.
///
/// `#[non_exhaustive]`: start from `SuiteOptions::new(Suite::Quick)` and set fields with the chainable setters of
/// the same name, or assign them.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SuiteOptions {
    /// Which suite's cases (ignored when `case` is given).
    pub suite: Suite,
    /// Run only this case (any case of the full suite).
    pub case: Option<String>,
    /// Run only these integrators (default: [`super::tolerance_sweep::fixed_step_kinds`] of the
    /// suite for the fixed-step phases, [`super::tolerance_sweep::swept_kinds`] for the
    /// tolerance sweeps).
    pub integrators: Option<Vec<IntegratorKind>>,
    /// Output directory (reference cache under `cache/`).
    pub out_dir: PathBuf,
    /// Stability criterion and search.
    pub stability: StabilityOptions,
    /// Repeats of timed runs.
    pub timing: TimingOptions,
    /// Points of each work-precision sweep.
    pub sweep_points: usize,
    /// Most steps of one work-precision run.
    pub sweep_max_steps: usize,
    /// Cloth sizes n of the cost-growth measurement (empty: skip it).
    pub cost_sizes: Vec<usize>,
    /// Timed steps per cloth size.
    pub cost_steps: usize,
    /// Read and write the reference cache (and read the shipped references).
    pub use_cache: bool,
    /// Read-only directories of shipped references, searched before the cache (default: none;
    /// the command line passes the repository's `data/bench-references/` when it exists).
    pub shipped_references: Vec<PathBuf>,
    /// Tolerances (rtol = atol) of the error-controlled sweeps (empty: skip them).
    pub tolerances: Vec<f64>,
    /// Wall-time cap of one error-controlled run (s); a slower run is stopped and marked capped.
    pub adaptive_time_limit: f64,
    /// Wall-time cap of one fixed-step timed run (s); a slower run is stopped and marked capped.
    pub run_time_limit: f64,
    /// Wall-time cap of one case (s), every phase but its reference counted: once spent, the
    /// case's remaining runs are skipped and marked capped.
    pub case_time_limit: f64,
    /// Wall-time cap of one cost-growth size (s): larger sizes of that integrator are skipped.
    pub cost_time_limit: f64,
    /// Wall-time budget of the whole suite (s), references included: each case gets at most
    /// its share of what is left ([`COST_GROWTH_SHARE`] of the budget is kept for cost growth).
    pub time_budget: f64,
    /// Threads for the parallel phases (0: rayon's default, one per core).
    pub jobs: usize,
}

chainable_setters!(SuiteOptions {
    suite: Suite,
    case: Option<String>,
    integrators: Option<Vec<IntegratorKind>>,
    out_dir: PathBuf,
    stability: StabilityOptions,
    timing: TimingOptions,
    sweep_points: usize,
    sweep_max_steps: usize,
    cost_sizes: Vec<usize>,
    cost_steps: usize,
    use_cache: bool,
    shipped_references: Vec<PathBuf>,
    tolerances: Vec<f64>,
    adaptive_time_limit: f64,
    run_time_limit: f64,
    case_time_limit: f64,
    cost_time_limit: f64,
    time_budget: f64,
    jobs: usize,
});

impl SuiteOptions {
    /// The settings of the quick or the full suite, writing to `bench-out/`.
    ///
    /// Caps: quick — 0.5 s per error-controlled run, 30 s per fixed-step run and per stability
    /// search, no case cap, no budget; full — a budget of 18 minutes (the bound is 20 on
    /// two cores), 5 s per timed run, 20 s per stability search, 60 s per case but never more
    /// than its share of the budget left, 30 s per cost-growth size.
    pub fn new(suite: Suite) -> Self {
        let quick = suite == Suite::Quick;
        Self {
            suite,
            case: None,
            integrators: None,
            out_dir: PathBuf::from("bench-out"),
            stability: StabilityOptions {
                time_limit: Some(if quick { 30.0 } else { 20.0 }),
                ..StabilityOptions::default()
            },
            timing: TimingOptions { repeats: if quick { 3 } else { 5 }, time_budget: if quick { 0.2 } else { 2.0 } },
            sweep_points: if quick { 3 } else { 7 },
            sweep_max_steps: if quick { 20_000 } else { 200_000 },
            cost_sizes: if quick { vec![8, 16, 32] } else { vec![16, 32, 64, 128] },
            cost_steps: if quick { 3 } else { 5 },
            use_cache: true,
            shipped_references: Vec::new(),
            tolerances: if quick { QUICK_TOLERANCES.to_vec() } else { FULL_TOLERANCES.to_vec() },
            adaptive_time_limit: if quick { 0.5 } else { 5.0 },
            run_time_limit: if quick { 30.0 } else { 5.0 },
            case_time_limit: if quick { f64::INFINITY } else { 60.0 },
            cost_time_limit: if quick { f64::INFINITY } else { 30.0 },
            time_budget: if quick { f64::INFINITY } else { FULL_SUITE_BUDGET },
            jobs: 0,
        }
    }

    /// The cases selected.
    pub fn cases(&self) -> Result<Vec<BenchCase>, BenchError> {
        match &self.case {
            Some(name) => {
                let c: Vec<_> = all_cases().into_iter().filter(|c| &c.name == name).collect();
                if c.is_empty() {
                    return Err(BenchError::UnknownCase { name: name.clone() });
                }
                Ok(c)
            }
            None => Ok(suite_cases(self.suite)),
        }
    }

    /// The integrators of the fixed-step phases.
    pub fn kinds(&self) -> Vec<IntegratorKind> {
        self.integrators.clone().unwrap_or_else(|| fixed_step_kinds(self.suite))
    }

    /// The integrators swept under error control: the selected ones that the suite sweeps.
    pub fn adaptive_kinds(&self) -> Vec<IntegratorKind> {
        let swept = swept_kinds(self.suite);
        match &self.integrators {
            Some(k) => k.iter().copied().filter(|k| swept.contains(k)).collect(),
            None => swept,
        }
    }
}

/// Where a phase belongs: case `index` (0-based) of `count`, named `name`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CaseTag<'a> {
    /// Position of the case in the suite.
    pub index: usize,
    /// Cases in the suite.
    pub count: usize,
    /// The case's name.
    pub name: &'a str,
}

/// Receives progress of a running suite (the CLI draws a progress bar on stderr, or prints
/// plain lines when stderr is not a terminal).
pub trait Progress: Sync {
    /// A phase with `total` units of work begins (of one case, or of the whole suite).
    fn phase(&self, case: Option<CaseTag<'_>>, name: &str, total: usize);
    /// One unit of work finished.
    fn tick(&self, what: &str);
    /// The phase begun last ended after `elapsed` s; `capped` of its units were stopped or
    /// skipped by a cap.
    fn phase_done(&self, elapsed: f64, capped: usize) {
        let _ = (elapsed, capped);
    }
}

/// Reports nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn phase(&self, _case: Option<CaseTag<'_>>, _name: &str, _total: usize) {}
    fn tick(&self, _what: &str) {}
}

/// The words printed with every report: what the numbers mean.
pub fn definitions(opts: &SuiteOptions) -> Vec<String> {
    vec![
        "error: position error of the free particles at T in metres against the reference, \
         max = max_i |x_i - x_i_ref|, rms = sqrt(mean_i |x_i - x_i_ref|^2)"
            .into(),
        format!(
            "reference: exact closed form for linear scenes; else DOP853 at rtol = atol = {FINE_TOLERANCE:e}, \
             error estimate max_i |x_i - x_i_check| against a run at {CHECK_TOLERANCE:e}, converged when <= \
             {REFERENCE_TOLERANCE:e} m"
        ),
        format!(
            "stable: every step succeeds and (K+U)(t_n) - W(t_n) <= (K+U)(0) + {}*S for all n, \
             S = K(0) + sum_f |U_f(x0)|; bisection to {}% from h_max down, no h below T/{}",
            opts.stability.growth_factor,
            100.0 * opts.stability.rel_tol,
            opts.stability.max_steps
        ),
        format!(
            "time: median wall time of up to {} runs (budget {} s per point), scene construction excluded",
            opts.timing.repeats, opts.timing.time_budget
        ),
        "error-controlled: rtol = atol (m for positions, m/s for velocities), PI step control, \
         schemes with their own error estimate; h = T/accepted steps; rejected counts rejected and failed attempts"
            .into(),
        format!(
            "capped: stopped by a wall-time cap, not measured (not a failure): {} s per fixed-step run, {} s per \
             error-controlled run, {} per stability search, {} per case, suite budget {}",
            opts.run_time_limit,
            opts.adaptive_time_limit,
            opts.stability.time_limit.map_or("none".into(), |l| format!("{l} s")),
            if opts.case_time_limit.is_finite() { format!("{} s", opts.case_time_limit) } else { "none".into() },
            if opts.time_budget.is_finite() {
                format!("{} s (a case gets at most its share of what is left)", opts.time_budget)
            } else {
                "none".into()
            }
        ),
    ]
}

/// Maps in parallel with rayon (feature `rayon`, on by default), else in order.
fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        items.par_iter().map(f).collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        items.iter().map(f).collect()
    }
}

/// Runs `f` on a pool of `jobs` threads (0: rayon's global pool).
fn with_jobs<R: Send>(jobs: usize, f: impl FnOnce() -> R + Send) -> R {
    #[cfg(feature = "rayon")]
    if jobs > 0 {
        if let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
            return pool.install(f);
        }
    }
    let _ = jobs;
    f()
}

/// The references phase: each case's reference, in parallel, from the shipped directories
/// ([`SuiteOptions::shipped_references`]), else the cache, else computed (and cached) — stopped,
/// and marked capped, once [`REFERENCE_SHARE`] of the budget counted from `start` is spent.
fn references_phase(
    opts: &SuiteOptions,
    cases: &[BenchCase],
    start: Instant,
    stream: &ResultStream,
    progress: &dyn Progress,
) -> Result<Vec<ReferenceSolution>, BenchError> {
    let cache = opts.use_cache.then(|| opts.out_dir.join("cache"));
    progress.phase(None, "references", cases.len());
    let phase_start = Instant::now();
    let deadline = opts
        .time_budget
        .is_finite()
        .then(|| start + std::time::Duration::from_secs_f64(REFERENCE_SHARE * opts.time_budget));
    let references: Vec<ReferenceSolution> = par_map(cases, |c| {
        let shipped = opts.use_cache.then(|| shipped_reference(c, &opts.shipped_references)).flatten();
        let r = shipped.map_or_else(|| reference_until(c, cache.as_deref(), deadline), Ok);
        if let Ok(r) = &r {
            let summary: super::report::ReferenceSummary = r.into();
            let _ = stream.record("reference", Some(&c.name), None, &summary);
        }
        progress.tick(&c.name);
        r
    })
    .into_iter()
    .collect::<Result<_, _>>()?;
    progress.phase_done(phase_start.elapsed().as_secs_f64(), references.iter().filter(|r| r.capped).count());
    Ok(references)
}

/// Only the references of the selected cases (what `stiff bench --references-only` runs, e.g.
/// to regenerate the shipped ones): each case's name with its reference, the results streamed
/// to `results.jsonl` in [`SuiteOptions::out_dir`] and new ones written to its `cache/`.
pub fn run_references(
    opts: &SuiteOptions,
    progress: &dyn Progress,
) -> Result<Vec<(String, ReferenceSolution)>, BenchError> {
    let cases = opts.cases()?;
    let stream = ResultStream::create(&opts.out_dir.join("results.jsonl"))?;
    let references = with_jobs(opts.jobs, || references_phase(opts, &cases, Instant::now(), &stream, progress))?;
    Ok(cases.into_iter().map(|c| c.name).zip(references).collect())
}

/// Runs the suite, streaming results to `results.jsonl` in [`SuiteOptions::out_dir`].
pub fn run_suite(opts: &SuiteOptions, progress: &dyn Progress) -> Result<SuiteReport, BenchError> {
    with_jobs(opts.jobs, || run(opts, progress))
}

/// What one case measured.
struct CaseResults {
    stability: Vec<StabilityResult>,
    points: Vec<(WorkPoint, Vec<WorkPoint>)>,
    adaptive: Vec<AdaptiveReport>,
    energy: Vec<Option<EnergyDecay>>,
}

/// A case's time cap: how much of it is left.
struct CaseClock {
    start: Instant,
    limit: f64,
}

impl CaseClock {
    /// The clock of a case started now, capped at `case_cap` s and at an equal share of what is
    /// left of the budget (`left` s) among `cases_left` cases (this one included).
    fn new(case_cap: f64, left: f64, cases_left: usize) -> Self {
        Self { start: Instant::now(), limit: case_cap.min(left.max(0.0) / cases_left.max(1) as f64) }
    }
    fn spent(&self) -> bool {
        self.start.elapsed().as_secs_f64() > self.limit
    }
    /// The cap for the next run: the run cap, or what is left of the case's.
    fn run_limit(&self, run_cap: f64) -> f64 {
        run_cap.min(self.limit - self.start.elapsed().as_secs_f64()).max(0.0)
    }
}

fn run(opts: &SuiteOptions, progress: &dyn Progress) -> Result<SuiteReport, BenchError> {
    let start = Instant::now();
    let cases = opts.cases()?;
    let kinds = opts.kinds();
    let stream = ResultStream::create(&opts.out_dir.join("results.jsonl"))?;
    let references = references_phase(opts, &cases, start, &stream, progress)?;

    let adaptive_kinds = opts.adaptive_kinds();
    let growth_runs = !opts.cost_sizes.is_empty() && opts.case.is_none();
    let cases_budget = opts.time_budget * if growth_runs { 1.0 - COST_GROWTH_SHARE } else { 1.0 };
    let mut measured = Vec::with_capacity(cases.len());
    for (i, c) in cases.iter().enumerate() {
        let tag = CaseTag { index: i, count: cases.len(), name: &c.name };
        let left = cases_budget - start.elapsed().as_secs_f64();
        let mut clock = CaseClock::new(opts.case_time_limit, left, cases.len() - i);
        if references[i].positions.is_empty() {
            // No reference within the budget: no errors to measure, every run is skipped.
            clock.limit = 0.0;
        }
        measured.push(run_case(opts, c, tag, &kinds, &adaptive_kinds, &references[i], &clock, &stream, progress)?);
    }

    let implicit: Vec<IntegratorKind> = kinds.iter().copied().filter(|k| k.is_implicit()).collect();
    let mut growth: Vec<CostGrowth> = Vec::new();
    if growth_runs {
        progress.phase(None, "cost growth", implicit.len());
        let phase_start = Instant::now();
        for (i, &kind) in implicit.iter().enumerate() {
            // An equal share of what is left of the budget per integrator, split over its sizes.
            let left = (opts.time_budget - start.elapsed().as_secs_f64()).max(0.0);
            let share = left / ((implicit.len() - i) * opts.cost_sizes.len()) as f64;
            let g = cost_growth(kind, &opts.cost_sizes, 1e-2, 2, opts.cost_steps, opts.cost_time_limit.min(share))?;
            stream.record("cost-growth", None, Some(kind.name()), &g)?;
            growth.push(g);
            progress.tick(kind.name());
        }
        let capped = growth.iter().flat_map(|g| &g.points).filter(|p| p.capped).count();
        progress.phase_done(phase_start.elapsed().as_secs_f64(), capped);
    }

    let reports =
        cases.iter().zip(measured).zip(&references).map(|((c, m), r)| case_report(c, &kinds, m, r)).collect::<Vec<_>>();
    let checks = checks::evaluate(&reports);
    let wall_time = start.elapsed().as_secs_f64();
    stream.record("suite", None, None, &serde_json::json!({ "wall_time": wall_time, "cases": reports.len() }))?;
    Ok(SuiteReport {
        suite: opts.suite,
        version: env!("CARGO_PKG_VERSION").into(),
        definitions: definitions(opts),
        cases: reports,
        cost_growth: growth,
        checks,
        wall_time,
    })
}

#[allow(clippy::too_many_arguments)]
fn run_case(
    opts: &SuiteOptions,
    c: &BenchCase,
    tag: CaseTag<'_>,
    kinds: &[IntegratorKind],
    adaptive_kinds: &[IntegratorKind],
    reference: &ReferenceSolution,
    clock: &CaseClock,
    stream: &ResultStream,
    progress: &dyn Progress,
) -> Result<CaseResults, BenchError> {
    let record = |phase: &str, kind: IntegratorKind, value: &dyn erased::Record| {
        value.record(stream, phase, &c.name, kind.name())
    };

    progress.phase(Some(tag), "largest stable step", kinds.len());
    let phase_start = Instant::now();
    let stability: Vec<StabilityResult> = par_map(kinds, |&kind| {
        if clock.spent() {
            // Not even a first trial: one implicit step of a large cloth can take seconds.
            return Ok(StabilityResult::not_measured());
        }
        let build = || c.scene.build().map_err(|source| BenchError::Scene { case: c.name.clone(), source });
        let mut stability = opts.stability;
        stability.time_limit = Some(clock.run_limit(stability.time_limit.unwrap_or(f64::INFINITY)));
        let r = largest_stable_step::<3>(&build, kind, c.horizon, c.h_max, &stability);
        if let Ok(r) = &r {
            let _ = record("stability", kind, r);
        }
        progress.tick(kind.name());
        r
    })
    .into_iter()
    .collect::<Result<_, _>>()?;
    progress.phase_done(phase_start.elapsed().as_secs_f64(), stability.iter().filter(|s| s.capped).count());

    progress.phase(Some(tag), "work-precision", kinds.len());
    let phase_start = Instant::now();
    let mut points: Vec<(WorkPoint, Vec<WorkPoint>)> = Vec::with_capacity(kinds.len());
    let mut capped = 0;
    for (k, &kind) in kinds.iter().enumerate() {
        let mut run = |h: f64| -> Result<WorkPoint, BenchError> {
            let p = if clock.spent() {
                WorkPoint::skipped(kind.name(), h, None)
            } else {
                measure(c, kind, h, reference, &opts.timing, clock.run_limit(opts.run_time_limit))?
            };
            capped += usize::from(p.capped);
            record("work-precision", kind, &p)?;
            Ok(p)
        };
        let default = run(c.default_h)?;
        let hs = sweep_steps(c, stability[k].limit.stable(), opts.sweep_points, opts.sweep_max_steps);
        // A sweep point at the default step is the default run itself.
        let sweep = hs
            .iter()
            .map(|&h| if (h / c.default_h - 1.0).abs() < 1e-12 { Ok(default.clone()) } else { run(h) })
            .collect::<Result<_, _>>()?;
        points.push((default, sweep));
        progress.tick(kind.name());
    }
    progress.phase_done(phase_start.elapsed().as_secs_f64(), capped);

    let mut adaptive = Vec::new();
    if c.tolerance_sweep && !opts.tolerances.is_empty() && !adaptive_kinds.is_empty() {
        progress.phase(Some(tag), "tolerance sweeps", adaptive_kinds.len());
        let phase_start = Instant::now();
        let mut capped = 0;
        for &kind in adaptive_kinds {
            let mut pts = Vec::with_capacity(opts.tolerances.len());
            for &rtol in &opts.tolerances {
                let p = if clock.spent() {
                    WorkPoint::skipped(kind.name(), f64::NAN, Some(rtol))
                } else {
                    let max_time = clock.run_limit(opts.adaptive_time_limit);
                    let limits = AdaptiveLimits { max_steps: opts.sweep_max_steps, max_time };
                    measure_adaptive(c, kind, rtol, &limits, reference, &opts.timing)?
                };
                capped += usize::from(p.capped);
                record("tolerance-sweep", kind, &p)?;
                pts.push(p);
            }
            adaptive.push(AdaptiveReport {
                integrator: kind.name().into(),
                implicit: kind.is_implicit(),
                order: kind.order(),
                points: pts,
            });
            progress.tick(kind.name());
        }
        progress.phase_done(phase_start.elapsed().as_secs_f64(), capped);
    }

    let mut energy: Vec<Option<EnergyDecay>> = vec![None; kinds.len()];
    if c.energy_series {
        progress.phase(Some(tag), "energy", kinds.len());
        let phase_start = Instant::now();
        let skip = clock.spent();
        let series: Vec<Option<EnergyDecay>> = par_map(kinds, |&kind| {
            let e = (!skip).then(|| energy_decay(c, kind)).transpose();
            if let Ok(Some(e)) = &e {
                let _ = record("energy", kind, e);
            }
            progress.tick(kind.name());
            e
        })
        .into_iter()
        .collect::<Result<_, _>>()?;
        energy = series;
        progress.phase_done(phase_start.elapsed().as_secs_f64(), if skip { kinds.len() } else { 0 });
    }
    Ok(CaseResults { stability, points, adaptive, energy })
}

/// Type-erased recording, so one closure records every kind of result.
mod erased {
    use super::ResultStream;
    use crate::bench::BenchError;

    pub trait Record {
        fn record(&self, stream: &ResultStream, phase: &str, case: &str, integrator: &str) -> Result<(), BenchError>;
    }

    impl<T: serde::Serialize> Record for T {
        fn record(&self, stream: &ResultStream, phase: &str, case: &str, integrator: &str) -> Result<(), BenchError> {
            stream.record(phase, Some(case), Some(integrator), self)
        }
    }
}

/// The case's report: results per integrator, the ratios to forward Euler, one Pareto front
/// over every point of the case.
fn case_report(c: &BenchCase, kinds: &[IntegratorKind], m: CaseResults, reference: &ReferenceSolution) -> CaseReport {
    let two_over_omega_max = c.scene.chain_omega_max().map(|w| 2.0 / w);
    let CaseResults { stability, points, mut adaptive, energy } = m;
    let mut results: Vec<IntegratorReport> = kinds
        .iter()
        .zip(stability)
        .zip(points)
        .zip(energy)
        .map(|(((&kind, stab), (default_point, sweep)), energy)| {
            // θ*/ω_max is the limit on the imaginary axis: an oracle for the undamped chain only
            // (dashpots move its spectrum into the left half-plane, where the limits differ).
            let undamped = c.scene.chain.as_ref().is_some_and(|o| o.damping == 0.0);
            let analytic_limit = c.scene.chain_omega_max().filter(|_| undamped).and_then(|w| {
                StabilityModel::for_kind(kind).map(|m| match m.imaginary_axis_limit() {
                    Some(theta) if theta > 0.0 => AnalyticLimit::Step { h: theta / w, theta },
                    Some(_) => AnalyticLimit::None,
                    None => AnalyticLimit::Unbounded,
                })
            });
            IntegratorReport {
                integrator: kind.name().into(),
                implicit: kind.is_implicit(),
                order: kind.order(),
                stability: stab,
                ratio_to_forward_euler: None,
                analytic_limit,
                default_point,
                sweep,
                energy,
            }
        })
        .collect();
    if let Some(fe) = results.iter().find(|r| r.integrator == "forward-euler").map(|r| r.stability.limit) {
        for r in &mut results {
            r.ratio_to_forward_euler = Some(StepRatio::of(&r.stability.limit, &fe));
        }
    }
    // One front per case over every integrator's points, fixed-step and error-controlled.
    let mut all: Vec<WorkPoint> = results
        .iter()
        .flat_map(|r| std::iter::once(r.default_point.clone()).chain(r.sweep.clone()))
        .chain(adaptive.iter().flat_map(|a| a.points.clone()))
        .collect();
    mark_pareto(&mut all);
    let mut it = all.into_iter();
    for r in &mut results {
        r.default_point = it.next().expect("same order");
        for s in &mut r.sweep {
            *s = it.next().expect("same order");
        }
    }
    for a in &mut adaptive {
        for p in &mut a.points {
            *p = it.next().expect("same order");
        }
    }
    CaseReport {
        name: c.name.clone(),
        description: c.description.clone(),
        horizon: c.horizon,
        default_h: c.default_h,
        h_max: c.h_max,
        sweep: c.sweep,
        particles: c.scene.n_particles(),
        reference: reference.into(),
        two_over_omega_max,
        results,
        adaptive,
    }
}
