use super::AdaptiveError;
use crate::setters::chainable_setters;

/// Options of error-controlled stepping. Plain data; every field has a documented default.
/// The struct is `#[non_exhaustive]`: start from [`AdaptiveOptions::default()`] or
/// [`AdaptiveOptions::with_tolerances`] and set fields with the chainable setters of the same name
/// (`AdaptiveOptions::with_tolerances(1e-6, 1e-8).max_step(0.1)`), or assign them.
///
///
/// **Tolerances.** A step is accepted when the weighted RMS norm of its local error estimate e,
/// `√(1/N · Σ_i (e_i / sc_i)²)` with `sc_i = atol_i + rtol·max(|y0_i|, |y1_i|)` over the N
/// position and velocity components of the free particles, is at most 1 (see
/// [`super::ErrorNorm`]). Positions use `atol` (metres) and velocities `atol_velocity` (m/s):
/// the two have different units, so one absolute tolerance cannot serve both.
///
/// **Step-size control** (see [`super::PiController`]): after an accepted step
/// h_new = h·safety·err_n^(−0.7/k)·err_{n−1}^(0.4/k), after a rejected one
/// h_new = h·max(fac_min, safety·err^(−1/k)), with k the order of the local error estimate;
/// the factor is clamped to [`fac_min`, `fac_max`], and to at most 1 right after a rejection.
/// A step whose Newton iteration fails (or whose result is non-finite) is retried with
/// h·`failure_shrink`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct AdaptiveOptions {
    /// Relative tolerance (default 1e-4).
    pub rtol: f64,
    /// Absolute tolerance of positions in m (default 1e-6).
    pub atol: f64,
    /// Absolute tolerance of velocities in m/s (default `None`: the same number as `atol`,
    /// i.e. a velocity scale of 1 m per s).
    pub atol_velocity: Option<f64>,
    /// First step size; `None` (default) chooses it from the derivatives at the start
    /// (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4, starting step size).
    pub initial_step: Option<f64>,
    /// Smallest step in s (default 1e-12). A step that fails at this size ends the run with
    /// [`AdaptiveError::StepTooSmall`]; the effective minimum is never below 16·ε·|t|.
    pub min_step: f64,
    /// Largest step in s (default ∞).
    pub max_step: f64,
    /// Safety factor of the controller (default 0.9).
    pub safety: f64,
    /// Smallest step-size ratio per decision (default 0.2).
    pub fac_min: f64,
    /// Largest step-size ratio per decision (default 5).
    pub fac_max: f64,
    /// Step-size ratio after a Newton failure or a non-finite trial (default 0.25, as CVODE).
    pub failure_shrink: f64,
    /// Use the PI controller (default true); false uses the elementary controller
    /// h·safety·err^(−1/k) after accepted steps too.
    pub pi_control: bool,
    /// Accepted steps per run before [`AdaptiveError::TooManySteps`] (default 1 000 000).
    pub max_steps: usize,
}

chainable_setters!(AdaptiveOptions {
    rtol: f64,
    atol: f64,
    atol_velocity: Option<f64>,
    initial_step: Option<f64>,
    min_step: f64,
    max_step: f64,
    safety: f64,
    fac_min: f64,
    fac_max: f64,
    failure_shrink: f64,
    pi_control: bool,
    max_steps: usize,
});

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-4,
            atol: 1e-6,
            atol_velocity: None,
            initial_step: None,
            min_step: 1e-12,
            max_step: f64::INFINITY,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 5.0,
            failure_shrink: 0.25,
            pi_control: true,
            max_steps: 1_000_000,
        }
    }
}

impl AdaptiveOptions {
    /// The options with `rtol` and `atol` (positions; velocities get the same number in m/s).
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self { rtol, atol, ..Self::default() }
    }

    /// The absolute velocity tolerance in m/s.
    pub fn velocity_atol(&self) -> f64 {
        self.atol_velocity.unwrap_or(self.atol)
    }

    /// Checks every field; the first bad one is named in the error.
    pub fn validate(&self) -> Result<(), AdaptiveError> {
        let bad = |field: &'static str, value: f64| Err(AdaptiveError::InvalidOption { field, value });
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !(self.rtol.is_finite() && self.rtol >= 0.0) {
            return bad("rtol", self.rtol);
        }
        if !positive(self.atol) {
            return bad("atol", self.atol);
        }
        if !positive(self.velocity_atol()) {
            return bad("atol_velocity", self.velocity_atol());
        }
        if let Some(h) = self.initial_step {
            if !positive(h) {
                return bad("initial_step", h);
            }
        }
        if !positive(self.min_step) {
            return bad("min_step", self.min_step);
        }
        if !(self.max_step > 0.0 && self.max_step >= self.min_step) {
            return bad("max_step", self.max_step);
        }
        if !(self.safety > 0.0 && self.safety <= 1.0) {
            return bad("safety", self.safety);
        }
        if !(self.fac_min > 0.0 && self.fac_min < 1.0) {
            return bad("fac_min", self.fac_min);
        }
        if !(self.fac_max.is_finite() && self.fac_max > 1.0) {
            return bad("fac_max", self.fac_max);
        }
        if !(self.failure_shrink > 0.0 && self.failure_shrink < 1.0) {
            return bad("failure_shrink", self.failure_shrink);
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0);
        }
        Ok(())
    }
}
