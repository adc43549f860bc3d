//! Reference positions at the horizon T.
//!
//! Exact for linear scenes with a closed form. Otherwise a pair of error-controlled DOP853 runs
//! (Dormand & Prince's 8th-order explicit Runge–Kutta; Hairer, Nørsett & Wanner, *Solving ODEs
//! I*, §II.10) to T: the reference at rtol = atol = [`FINE_TOLERANCE`], checked by a run at
//! [`CHECK_TOLERANCE`]. The estimate is the distance between the two,
//! max_i |x_i^{fine} − x_i^{check}|: it measures the looser run's error (the global error of a
//! tolerance-proportional method scales with the tolerance, so the fine run's is about
//! 100× smaller), which makes it an upper bound of the reference's error. The reference is
//! *converged* when the estimate is at most [`REFERENCE_TOLERANCE`]; it is used and reported
//! with its estimate either way.
//!
//! Why DOP853 and not small-step RK4 (the suite's reference before): RK4 at θ = h·ω_max = 0.5,
//! doubled until its Richardson estimate met 10⁻⁸ m, took 92 s for the undamped 16×16 cloth
//! (four doublings), where DOP853 at 1e-10 took 4.9 s (one run each, load ≈ 11, release). On the
//! chain at k = 10² N/m, the damped chain, the 8×8 cloth at k = 10⁴ N/m and the 5×5×5 jelly,
//! the DOP853 run at 1e-12 lies from the RK4 reference at the distance RK4's own estimate
//! predicts (6.2e-9 and 6.2e-9, 5.1e-9 and 4.9e-9, 6.0e-11 and 6.1e-11, 3.5e-10 and 3.5e-10 m).
//! Where the steps are held by stability alone (the chain at k = 10⁸ N/m) RK4 was cheaper:
//! 21.6 s against 15 s + 24 s for the pair. Scenes that are chaotic over T (the undamped chain
//! released horizontally, the undamped 32×32 cloth) are not converged by either method: their
//! estimate is reported with the tables.
//!
//! Results are cached as JSON under `<cache_dir>/ref-<key>.json`, keyed by a hash of the crate
//! version, the scene JSON, T and [`METHOD`] ([`super::cache_key`]), so the suite computes each
//! reference once per machine and version. The repository ships the full suite's references in
//! `data/bench-references/` (read-only, searched by [`shipped_reference`] before the cache;
//! regenerated with `stiff bench --suite full --references-only --out DIR` and a copy of
//! `DIR/cache/ref-*.json`), so a first run does not spend its budget on them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::cache_key::reference_key;
use super::case::{BenchCase, ReferenceKind};
use super::error::BenchError;
use crate::driver::AdaptiveStepper;
use crate::integrator::adaptive::{embedded_scheme, reached, AdaptiveOptions};
use crate::integrator::IntegratorKind;

/// Largest accepted estimate of the reference's position error, in metres: below the smallest
/// errors the suite reports meaningfully (the tolerance sweeps end at 10⁻⁸).
pub const REFERENCE_TOLERANCE: f64 = 1e-8;

/// rtol = atol of the reference run (positions in m, velocities in m/s).
pub const FINE_TOLERANCE: f64 = 1e-12;

/// rtol = atol of the check run.
pub const CHECK_TOLERANCE: f64 = 1e-10;

/// Most accepted steps of one reference run (the stiffest case, the 8×8 cloth at k = 10⁸ N/m,
/// needs about 10⁵).
pub const MAX_REFERENCE_STEPS: usize = 20_000_000;

/// The method's description, part of the cache key: a change of method recomputes the cache.
pub const METHOD: &str = "dop853-pair-1e-12-1e-10-v2";

/// Positions of every particle at T, with how they were obtained.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceSolution {
    /// Exact or numerical.
    pub kind: ReferenceKind,
    /// The horizon T.
    pub horizon: f64,
    /// Positions of every particle at T.
    pub positions: Vec<[f64; 3]>,
    /// Accepted steps of the reference run (numerical references).
    pub steps: Option<usize>,
    /// Estimate of the max position error (m): the distance to the check run (numerical
    /// references).
    pub error_estimate: Option<f64>,
    /// The estimate met [`REFERENCE_TOLERANCE`] (always true for exact references).
    pub converged: bool,
    /// Stopped by the suite's time budget: without `positions` (empty) when the reference run
    /// was stopped, without `error_estimate` when the check run was. Never cached.
    #[serde(default)]
    pub capped: bool,
    /// Wall time of both runs in s when computed (not read from the cache).
    #[serde(default)]
    pub compute_time: f64,
    /// Cache key (numerical references).
    pub key: Option<String>,
    /// Read from the cache rather than computed in this run.
    #[serde(skip)]
    pub from_cache: bool,
}

/// Positions at T and accepted steps of one run.
type RunEnd = (Vec<[f64; 3]>, usize);

/// Positions at T and accepted steps of one DOP853 run at rtol = atol = `tol`; `None` when
/// stopped at `deadline`.
fn dop853_positions(case: &BenchCase, tol: f64, deadline: Option<Instant>) -> Result<Option<RunEnd>, BenchError> {
    let mut sys = case.scene.build().map_err(|source| BenchError::Scene { case: case.name.clone(), source })?;
    sys.set_energy_tracking(false);
    let mut options = AdaptiveOptions::with_tolerances(tol, tol);
    options.max_steps = MAX_REFERENCE_STEPS;
    let adaptive = |source| BenchError::Adaptive { case: case.name.clone(), source };
    let mut stepper =
        AdaptiveStepper::new(embedded_scheme::<3>(IntegratorKind::Dop853, &options), options).map_err(adaptive)?;
    while !reached(sys.time(), case.horizon) {
        if deadline.is_some_and(|d| Instant::now() > d) {
            return Ok(None);
        }
        stepper.step(&mut sys, case.horizon).map_err(adaptive)?;
    }
    Ok(Some((sys.positions().to_vec(), stepper.stats().accepted)))
}

/// max_i |a_i − b_i| (Euclidean per particle).
pub fn max_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

/// The file a numerical reference with cache key `key` is stored in (in a cache or a shipped
/// directory).
pub fn file_name(key: &str) -> String {
    format!("ref-{key}.json")
}

/// The cache key of `case`'s numerical reference; `None` when the case has an exact solution.
pub fn cache_key(case: &BenchCase) -> Option<String> {
    case.scene
        .exact_positions(case.horizon)
        .is_none()
        .then(|| reference_key(&case.scene.to_json(), case.horizon, METHOD))
}

/// The stored reference of `case` in `dir` (a cache or a directory of shipped references), when
/// a file with `key` is there, parses, carries that key and has one position per particle; an
/// unreadable, stale or foreign file is `None` (recomputed, never trusted).
fn read_stored(case: &BenchCase, key: &str, dir: &Path) -> Option<ReferenceSolution> {
    let text = std::fs::read_to_string(dir.join(file_name(key))).ok()?;
    let mut r = serde_json::from_str::<ReferenceSolution>(&text).ok()?;
    let valid = r.key.as_deref() == Some(key)
        && r.positions.len() == case.scene.n_particles()
        && r.positions.iter().flatten().all(|c| c.is_finite())
        && !r.capped;
    r.from_cache = true;
    valid.then_some(r)
}

/// The reference of `case` read from the first of `dirs` (directories of shipped references,
/// e.g. the repository's `data/bench-references/`) that holds a valid one; `None` when none
/// does or the case has an exact solution (which is never stored).
pub fn shipped_reference(case: &BenchCase, dirs: &[PathBuf]) -> Option<ReferenceSolution> {
    let key = cache_key(case)?;
    dirs.iter().find_map(|d| read_stored(case, &key, d))
}

/// The reference of `case`, from the cache in `cache_dir` when present (and written there
/// after computing it).
pub fn reference(case: &BenchCase, cache_dir: Option<&Path>) -> Result<ReferenceSolution, BenchError> {
    reference_until(case, cache_dir, None)
}

/// [`reference()`], its runs stopped at `deadline` (the result is then marked
/// [`ReferenceSolution::capped`] and not cached).
pub fn reference_until(
    case: &BenchCase,
    cache_dir: Option<&Path>,
    deadline: Option<Instant>,
) -> Result<ReferenceSolution, BenchError> {
    if let Some(positions) = case.scene.exact_positions(case.horizon) {
        return Ok(ReferenceSolution {
            kind: ReferenceKind::Exact,
            horizon: case.horizon,
            positions,
            steps: None,
            error_estimate: None,
            converged: true,
            capped: false,
            compute_time: 0.0,
            key: None,
            from_cache: false,
        });
    }
    let key = reference_key(&case.scene.to_json(), case.horizon, METHOD);
    if let Some(r) = cache_dir.and_then(|d| read_stored(case, &key, d)) {
        return Ok(r);
    }
    let path = cache_dir.map(|d| d.join(file_name(&key)));
    let r = dop853_pair(case, deadline)?;
    if let (Some(path), false) = (&path, r.capped) {
        let r = ReferenceSolution { key: Some(key), ..r.clone() };
        let io = |source| BenchError::Io { path: path.clone(), source };
        std::fs::create_dir_all(path.parent().expect("joined to a directory")).map_err(io)?;
        std::fs::write(path, serde_json::to_string(&r).expect("plain data serializes")).map_err(io)?;
        return Ok(r);
    }
    Ok(ReferenceSolution { key: (!r.capped).then_some(key), ..r })
}

/// The DOP853 pair of the module docs for `case` (also for a case with an exact solution: the
/// tests check the pair against it), its runs stopped at `deadline`; not cached, no key.
pub fn dop853_pair(case: &BenchCase, deadline: Option<Instant>) -> Result<ReferenceSolution, BenchError> {
    let start = Instant::now();
    let capped = |positions: Vec<[f64; 3]>, steps: Option<usize>| ReferenceSolution {
        kind: ReferenceKind::Dop853Pair,
        horizon: case.horizon,
        positions,
        steps,
        error_estimate: None,
        converged: false,
        capped: true,
        compute_time: start.elapsed().as_secs_f64(),
        key: None,
        from_cache: false,
    };
    let Some((positions, steps)) = dop853_positions(case, FINE_TOLERANCE, deadline)? else {
        return Ok(capped(Vec::new(), None));
    };
    let Some((check, _)) = dop853_positions(case, CHECK_TOLERANCE, deadline)? else {
        return Ok(capped(positions, Some(steps)));
    };
    let estimate = max_distance(&positions, &check);
    Ok(ReferenceSolution {
        kind: ReferenceKind::Dop853Pair,
        horizon: case.horizon,
        positions,
        steps: Some(steps),
        error_estimate: Some(estimate),
        converged: estimate <= REFERENCE_TOLERANCE,
        capped: false,
        compute_time: start.elapsed().as_secs_f64(),
        key: None,
        from_cache: false,
    })
}
