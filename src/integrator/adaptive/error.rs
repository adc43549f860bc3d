use crate::integrator::StepError;

/// Why an error-controlled run stopped early. The state is that of the last accepted step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AdaptiveError {
    /// An option is out of range.
    #[error("adaptive option {field} = {value} is out of range")]
    InvalidOption {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The end time is not after the current time.
    #[error("end time {t_end} is not after the current time {t}")]
    InvalidEndTime {
        /// Current time.
        t: f64,
        /// The end time given.
        t_end: f64,
    },
    /// The tolerance could not be met even at the minimum step (or the scheme kept failing
    /// there): typically a tolerance below round-off, or a singularity.
    #[error(
        "step size fell to the minimum h_min = {h_min:.3e} s at t = {t} s without meeting the tolerance \
         (last error norm {error_norm:.3e}, 1 = tolerance; last failure: {last})"
    )]
    StepTooSmall {
        /// Time of the last accepted step (where the state is).
        t: f64,
        /// The minimum step in force there.
        h_min: f64,
        /// Error norm of the last attempt (NaN when the last attempt failed otherwise).
        error_norm: f64,
        /// What the last attempt at h_min reported.
        last: Box<StepError>,
    },
    /// The run needed more accepted steps than allowed.
    #[error("{steps} accepted steps reached max_steps before t_end (at t = {t} s, h = {h:.3e} s)")]
    TooManySteps {
        /// Accepted steps taken.
        steps: usize,
        /// Time reached.
        t: f64,
        /// Current step size.
        h: f64,
    },
    /// A failure that a smaller step cannot fix (e.g. an invalid system).
    #[error("at t = {t} s: {source}")]
    Step {
        /// Time of the last accepted step.
        t: f64,
        /// The failure.
        source: StepError,
    },
}
