/// An advection step or set-up that failed. A failed step leaves the tracers as they were.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AdvectionError {
    /// The step size is NaN or infinite.
    #[error("step size h = {h} must be finite")]
    InvalidStepSize {
        /// The step size given.
        h: f64,
    },
    /// A flat position list whose length is not a multiple of D.
    #[error("{len} coordinates do not split into points of dimension {dim}")]
    InvalidLength {
        /// Length of the flat list.
        len: usize,
        /// The dimension D.
        dim: usize,
    },
    /// A starting position or time is NaN or infinite.
    #[error("particle {particle}: initial position has a non-finite coordinate ({value})")]
    NonFinitePosition {
        /// Particle index.
        particle: usize,
        /// The offending value.
        value: f64,
    },
    /// The start time is NaN or infinite.
    #[error("start time {t} is not finite")]
    NonFiniteTime {
        /// The time given.
        t: f64,
    },
    /// The field returned a NaN or infinite velocity.
    #[error("particle {particle}: the field's velocity at t = {t}, position {position:?} is not finite")]
    NonFiniteVelocity {
        /// Particle index.
        particle: usize,
        /// Stage time at which the field was evaluated.
        t: f64,
        /// Stage position at which the field was evaluated.
        position: Vec<f64>,
    },
    /// The new position overflowed although every velocity was finite (h·V too large).
    #[error("particle {particle}: the step to t = {t} gave a non-finite position")]
    NonFiniteResult {
        /// Particle index.
        particle: usize,
        /// End time of the step.
        t: f64,
    },
    /// The field returned a NaN or infinite Jacobian.
    #[error("particle {particle}: the field's Jacobian at t = {t}, position {position:?} is not finite")]
    NonFiniteJacobian {
        /// Particle index.
        particle: usize,
        /// Time of the evaluation.
        t: f64,
        /// Position of the evaluation.
        position: Vec<f64>,
    },
    /// Backward Euler needs the field's Jacobian and the field has none.
    #[error("particle {particle}: backward Euler needs the field's Jacobian, but the field provides none")]
    NoJacobian {
        /// The first particle that asked for it.
        particle: usize,
    },
    /// The Newton block I − h·∂V/∂p of a particle is singular.
    #[error("particle {particle}: Newton block I − h·∂V/∂p is singular at iteration {iteration} (t = {t})")]
    SingularBlock {
        /// Particle index.
        particle: usize,
        /// Newton iteration (1-based).
        iteration: usize,
        /// End time of the step.
        t: f64,
    },
    /// A particle's Newton iteration did not converge.
    #[error("particle {particle}: Newton did not converge in {iterations} iterations (last update {update:.3e} > tolerance {tolerance:.3e})")]
    NewtonNotConverged {
        /// Particle index.
        particle: usize,
        /// Iterations done.
        iterations: usize,
        /// Max-norm of the last Newton update.
        update: f64,
        /// What the update had to fall below.
        tolerance: f64,
    },
    /// Newton options out of range.
    #[error("Newton options: tolerance {tolerance} must be positive and finite and max_iterations {max_iterations} at least 1")]
    InvalidNewtonOptions {
        /// The tolerance given.
        tolerance: f64,
        /// The iteration limit given.
        max_iterations: usize,
    },
    /// A built-in field's parameter is out of range.
    #[error("{field}: {parameter} = {value} is invalid ({requirement})")]
    InvalidParameter {
        /// Field name.
        field: &'static str,
        /// Parameter name.
        parameter: &'static str,
        /// The offending value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

impl AdvectionError {
    /// The particle the error is about, if any.
    pub fn particle(&self) -> Option<usize> {
        match self {
            Self::NonFinitePosition { particle, .. }
            | Self::NonFiniteVelocity { particle, .. }
            | Self::NonFiniteResult { particle, .. }
            | Self::NonFiniteJacobian { particle, .. }
            | Self::NoJacobian { particle }
            | Self::SingularBlock { particle, .. }
            | Self::NewtonNotConverged { particle, .. } => Some(*particle),
            _ => None,
        }
    }

    pub(crate) fn check(
        field: &'static str,
        parameter: &'static str,
        value: f64,
        ok: bool,
        requirement: &'static str,
    ) -> Result<(), Self> {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(Self::InvalidParameter { field, parameter, value, requirement })
        }
    }
}
