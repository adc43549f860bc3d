//! Largest stable step by bisection on h.
//!
//! **Definition.** A run of a scene with step h over [0, T] is *stable* when every step
//! succeeds (no step error, no NaN or infinity) and the energy never rises by more than γ
//! times the energy scale:
//!
//! (K + U)(tₙ) − W(tₙ) ≤ (K + U)(0) + γ·S   for every step n,
//!
//! K kinetic and U potential energy (U_f per force), W the external work done on the system up
//! to tₙ (zero for scenes without kinematic particles or driving forces), S the energy scale
//! S = K(0) + Σ_f |U_f(x₀)| + Σ_{uniform f} Σ_i |f_i|·L (at least 10⁻¹² J), where the last
//! term is the work uniform fields (gravity: conservative forces constant in x) do when every
//! free particle moves by L, the diameter of the initial positions' bounding box — so that S
//! does not depend on where the potential of gravity is zero — and γ =
//! [`StabilityOptions::growth_factor`] (default 1: the energy may at most double its scale).
//! Dissipation only lowers the left side. Exponential blow-up crosses any such bound within a
//! few steps of the threshold, so for schemes with a sharp limit (symplectic, RK4, A-stable)
//! the result does not depend on γ; for schemes that grow at every h on undamped modes
//! (forward Euler, explicit midpoint) the measured limit is where the growth over T reaches γ·S.
//!
//! **Search.** Try h_max; while unstable divide h by [`StabilityOptions::shrink`]; then bisect
//! geometrically between the largest stable and the smallest unstable h until their ratio is
//! below 1 + [`StabilityOptions::rel_tol`]. Steps below T / [`StabilityOptions::max_steps`] are
//! not tried. The search assumes stability is monotone in h.

use super::error::BenchError;
use crate::assembly::BlockDeclarer;
use crate::force::EvalContext;
use crate::integrator::IntegratorKind;
use crate::setters::chainable_setters;
use crate::state::as_points;
use crate::system::ParticleSystem;

/// Options of the stability criterion and search.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct StabilityOptions {
    /// γ: the allowed energy rise as a multiple of the energy scale S (default 1).
    pub growth_factor: f64,
    /// Bisection stops when h_unstable / h_stable < 1 + rel_tol (default 0.01).
    pub rel_tol: f64,
    /// Factor h is divided by while unstable (default 4).
    pub shrink: f64,
    /// Largest number of steps of one trial run (default 200 000).
    pub max_steps: usize,
    /// Wall-time cap of one search in s (default none). A trial still running when the cap is
    /// reached is abandoned and the search reports the bracket found so far (nothing,
    /// [`StableStep::NotMeasured`], if it was the first), marked [`StabilityResult::capped`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit: Option<f64>,
}

chainable_setters!(StabilityOptions { growth_factor: f64, rel_tol: f64, shrink: f64, max_steps: usize, time_limit: Option<f64> });

impl Default for StabilityOptions {
    fn default() -> Self {
        Self { growth_factor: 1.0, rel_tol: 0.01, shrink: 4.0, max_steps: 200_000, time_limit: None }
    }
}

/// The energy scale S = K(0) + Σ_f |U_f(x₀)| + Σ_{uniform f} Σ_{free i} |f_i(x₀)|·L (at least
/// 10⁻¹² J); see the module docs.
pub fn energy_scale<const D: usize>(sys: &mut ParticleSystem<D>) -> f64 {
    let kinetic = sys.energy().kinetic;
    let (model, state) = sys.parts_mut();
    let (t, x, v) = (state.t, state.positions_flat(), state.velocities_flat());
    let potential: f64 = model.potential_energy_per_force(t, x, v).into_iter().flatten().map(f64::abs).sum();
    let points = state.positions();
    let diameter = (0..D)
        .map(|c| {
            let (lo, hi) =
                points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[c]), hi.max(p[c])));
            if points.is_empty() {
                0.0
            } else {
                (hi - lo).powi(2)
            }
        })
        .sum::<f64>()
        .sqrt();
    let ctx = EvalContext { t, x: as_points(x), v: as_points(v), masses: model.masses() };
    let mut f = vec![[0.0; D]; points.len()];
    let mut uniform_work = 0.0;
    for force in model.forces() {
        let p = force.properties();
        let mut blocks = BlockDeclarer::default();
        force.declare_jacobian(&mut blocks);
        // Conservative, affine, no declared Jacobian blocks: the force does not depend on x.
        if p.conservative && p.linear && !p.velocity_dependent && p.has_jacobian && blocks.is_empty() {
            f.iter_mut().for_each(|fi| *fi = [0.0; D]);
            force.add_force(&ctx, &mut f);
            let free = model.kinds().iter().map(|k| k.is_free());
            uniform_work +=
                f.iter().zip(free).filter(|(_, free)| *free).map(|(fi, _)| norm(fi)).sum::<f64>() * diameter;
        }
    }
    (kinetic + potential + uniform_work).max(1e-12)
}

fn norm<const D: usize>(a: &[f64; D]) -> f64 {
    a.iter().map(|c| c * c).sum::<f64>().sqrt()
}

/// How one trial run ended.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "outcome", rename_all = "kebab-case")]
pub enum TrialOutcome {
    /// Stable over [0, T]; the largest energy rise seen, in units of S.
    Stable {
        /// max_n [(K + U − W)(tₙ) − (K + U)(0)] / S.
        max_rise: f64,
    },
    /// The energy rose by more than γ·S.
    EnergyGrowth {
        /// Time of the first violation.
        t: f64,
        /// The rise in units of S.
        rise: f64,
    },
    /// A step failed (non-finite state, Newton failure, …).
    StepFailed {
        /// Start time of the failed step.
        t: f64,
        /// The step error.
        message: String,
    },
}

impl std::fmt::Display for TrialOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Stable { max_rise } => write!(f, "stable (largest energy rise {max_rise:.3e} S)"),
            Self::EnergyGrowth { t, rise } => write!(f, "energy rose by {rise:.3e} S at t = {t:.4e} s"),
            Self::StepFailed { t, message } => write!(f, "step failed at t = {t:.4e} s: {message}"),
        }
    }
}

impl TrialOutcome {
    /// True for [`TrialOutcome::Stable`].
    pub fn is_stable(&self) -> bool {
        matches!(self, Self::Stable { .. })
    }
}

/// One trial of the search.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trial {
    /// Step size tried.
    pub h: f64,
    /// Steps taken.
    pub steps: usize,
    /// How it ended.
    pub outcome: TrialOutcome,
}

/// What the search established about the largest stable step.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum StableStep {
    /// Stable at the largest step tried.
    AtLeast {
        /// h_max.
        h: f64,
    },
    /// Stable at `stable`, unstable at `unstable` (ratio below 1 + rel_tol).
    Between {
        /// Largest stable h found.
        stable: f64,
        /// Smallest unstable h found.
        unstable: f64,
    },
    /// Unstable down to the smallest step tried.
    Below {
        /// Smallest h tried (unstable).
        h: f64,
    },
    /// Nothing established: the search's time cap ran out before its first trial finished
    /// (always with [`StabilityResult::capped`]).
    NotMeasured,
}

impl StableStep {
    /// The best estimate of the limit: h_max, the stable end of the bracket, or the floor.
    pub fn value(&self) -> f64 {
        match *self {
            Self::AtLeast { h } | Self::Below { h } => h,
            Self::Between { stable, .. } => stable,
            Self::NotMeasured => f64::NAN,
        }
    }

    /// The largest step known to be stable, if any.
    pub fn stable(&self) -> Option<f64> {
        match *self {
            Self::AtLeast { h } => Some(h),
            Self::Between { stable, .. } => Some(stable),
            Self::Below { .. } | Self::NotMeasured => None,
        }
    }

    /// Short text: "≥ 0.1", "3.41e-4", "< 5e-6".
    pub fn display(&self) -> String {
        match *self {
            Self::AtLeast { h } => format!("≥{h:.3}"),
            Self::Between { stable, .. } => format!("{stable:.3e}"),
            Self::Below { h } => format!("<{h:.1e}"),
            Self::NotMeasured => "capped".into(),
        }
    }
}

/// The result of a search.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StabilityResult {
    /// The limit found.
    pub limit: StableStep,
    /// Every trial in order.
    pub trials: Vec<Trial>,
    /// The energy scale S in J.
    pub energy_scale: f64,
    /// The search was stopped by its time cap ([`StabilityOptions::time_limit`]): `limit` is
    /// the bracket known by then (wider than the requested tolerance).
    #[serde(default)]
    pub capped: bool,
}

impl StabilityResult {
    /// A search skipped by a time cap: [`StableStep::NotMeasured`], no trials, marked capped
    /// (the energy scale, never computed, is 0).
    pub fn not_measured() -> Self {
        Self { limit: StableStep::NotMeasured, trials: Vec::new(), energy_scale: 0.0, capped: true }
    }
}

/// Runs one trial: a fresh scene from `build`, a fresh `kind` integrator, steps of h over T.
pub fn trial<const D: usize>(
    build: &dyn Fn() -> Result<ParticleSystem<D>, BenchError>,
    kind: IntegratorKind,
    horizon: f64,
    h: f64,
    growth_factor: f64,
) -> Result<(Trial, f64), BenchError> {
    Ok(trial_until(build, kind, horizon, h, growth_factor, None)?.0)
}

/// [`trial`] abandoned at the wall-clock `deadline`, if given; the flag says it was.
fn trial_until<const D: usize>(
    build: &dyn Fn() -> Result<ParticleSystem<D>, BenchError>,
    kind: IntegratorKind,
    horizon: f64,
    h: f64,
    growth_factor: f64,
    deadline: Option<std::time::Instant>,
) -> Result<((Trial, f64), bool), BenchError> {
    let mut sys = build()?;
    sys.set_energy_tracking(true);
    let scale = energy_scale(&mut sys);
    let e0 = sys.energy().mechanical();
    let mut integrator = kind.build::<D>();
    let (mut steps, mut max_rise) = (0usize, f64::NEG_INFINITY);
    let slack = 1e-9 * h;
    while sys.time() < horizon - slack {
        let t = sys.time();
        let step = if horizon - t - h < slack { horizon - t } else { h };
        if let Err(e) = sys.step(integrator.as_mut(), step) {
            let outcome = TrialOutcome::StepFailed { t, message: e.to_string() };
            return Ok(((Trial { h, steps, outcome }, scale), false));
        }
        if deadline.is_some_and(|d| std::time::Instant::now() > d) {
            let outcome = TrialOutcome::Stable { max_rise };
            return Ok(((Trial { h, steps, outcome }, scale), true));
        }
        steps += 1;
        let e = sys.energy();
        let rise = (e.mechanical() - e.external_work - e0) / scale;
        if !rise.is_finite() || rise > growth_factor {
            let outcome = TrialOutcome::EnergyGrowth { t: sys.time(), rise };
            return Ok(((Trial { h, steps, outcome }, scale), false));
        }
        max_rise = max_rise.max(rise);
    }
    Ok(((Trial { h, steps, outcome: TrialOutcome::Stable { max_rise } }, scale), false))
}

/// The largest stable step of `kind` on the scene made by `build`, over [0, T], searching
/// downward from `h_max` (see the module docs for the definition and the search).
pub fn largest_stable_step<const D: usize>(
    build: &dyn Fn() -> Result<ParticleSystem<D>, BenchError>,
    kind: IntegratorKind,
    horizon: f64,
    h_max: f64,
    opts: &StabilityOptions,
) -> Result<StabilityResult, BenchError> {
    let floor = horizon / opts.max_steps as f64;
    let mut trials = Vec::new();
    let mut scale = 0.0;
    let start = std::time::Instant::now();
    let deadline = opts.time_limit.map(|l| start + std::time::Duration::from_secs_f64(l.clamp(0.0, 1e9)));
    // Some(stable?) for a finished trial, None for one abandoned at the deadline.
    let mut run = |h: f64, trials: &mut Vec<Trial>| -> Result<Option<bool>, BenchError> {
        let ((t, s), abandoned) = trial_until(build, kind, horizon, h, opts.growth_factor, deadline)?;
        scale = s;
        if abandoned {
            return Ok(None);
        }
        let ok = t.outcome.is_stable();
        trials.push(t);
        Ok(Some(ok))
    };
    let (limit, capped) = 'search: {
        let mut hi = h_max;
        match run(hi, &mut trials)? {
            Some(true) => break 'search (StableStep::AtLeast { h: h_max }, false),
            Some(false) => {}
            None => break 'search (StableStep::NotMeasured, true),
        }
        let mut lo = loop {
            let h = hi / opts.shrink;
            if h < floor {
                break 'search (StableStep::Below { h: hi }, false);
            }
            match run(h, &mut trials)? {
                Some(true) => break h,
                Some(false) => hi = h,
                // Unstable at hi, not known below it.
                None => break 'search (StableStep::Below { h: hi }, true),
            }
        };
        while hi / lo > 1.0 + opts.rel_tol {
            let mid = (lo * hi).sqrt();
            match run(mid, &mut trials)? {
                Some(true) => lo = mid,
                Some(false) => hi = mid,
                None => break 'search (StableStep::Between { stable: lo, unstable: hi }, true),
            }
        }
        (StableStep::Between { stable: lo, unstable: hi }, false)
    };
    Ok(StabilityResult { limit, trials, energy_scale: scale, capped })
}
