use crate::linsolve::LinearSolveError;
use crate::model::SystemError;

/// A step that could not be taken. The state is left as it was before the step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// The step size is not a positive finite number.
    #[error("step size h = {h} must be positive and finite")]
    InvalidStepSize {
        /// The step size given.
        h: f64,
    },
    /// The step produced NaN or infinity.
    #[error("at t = {t} the {quantity} of particle {particle} is non-finite")]
    NonFinite {
        /// First particle with a non-finite component.
        particle: usize,
        /// "position", "velocity" or "force" (the force, or its power, at the start or end state).
        quantity: &'static str,
        /// When: the end time of the failed step (its start for a non-finite starting force).
        t: f64,
    },
    /// The system cannot be stepped as it is (e.g. a force refers to a removed particle).
    #[error(transparent)]
    System(#[from] SystemError),
    /// Newton's method did not reach its tolerance.
    #[error("Newton did not converge in {iterations} iterations at t = {t}: residual {residual:.3e} > tolerance {tolerance:.3e}")]
    NewtonNotConverged {
        /// Iterations done.
        iterations: usize,
        /// Last residual (mass-scaled norm).
        residual: f64,
        /// The tolerance it had to reach.
        tolerance: f64,
        /// Start time of the step.
        t: f64,
    },
    /// Newton's residual reached its tolerance but its update test did not (the estimated
    /// error θ/(1 − θ)·‖Δv‖ stayed above update_atol + update_rtol·‖v‖).
    #[error(
        "Newton did not converge in {iterations} iterations at t = {t}: residual {residual:.3e} passed, \
         but the estimated update error {update:.3e} > update tolerance {update_tolerance:.3e}"
    )]
    NewtonUpdateNotConverged {
        /// Iterations done.
        iterations: usize,
        /// Last residual (mass-scaled norm), within its tolerance.
        residual: f64,
        /// The estimated error left after the last update (velocity units).
        update: f64,
        /// What it had to reach.
        update_tolerance: f64,
        /// Start time of the step.
        t: f64,
    },
    /// Step halving reached its limit without a converged step.
    #[error("step at t = {t} failed after {halvings} halvings down to h = {h:.3e}: {last}")]
    HalvingLimit {
        /// Start time of the step.
        t: f64,
        /// Number of halvings tried.
        halvings: usize,
        /// Smallest step tried.
        h: f64,
        /// The last failure.
        last: Box<StepError>,
    },
    /// The local error estimate of an error-controlled step exceeded its tolerance: the step is
    /// rejected (and retried smaller by [`crate::driver::AdaptiveStepper`]).
    #[error("local error {error_norm:.3e} (weighted RMS, 1 = tolerance) of the step from t = {t} with h = {h:.3e} exceeds the tolerance")]
    LocalErrorTooLarge {
        /// Start time of the step.
        t: f64,
        /// Step size tried.
        h: f64,
        /// Weighted RMS norm of the estimate (see [`crate::integrator::adaptive::ErrorNorm`]).
        error_norm: f64,
    },
    /// A step that is not converged by construction (linearized backward Euler: one Newton
    /// iteration) raised the quantity its check watches — the incremental potential of a
    /// variational scene, else the residual norm — beyond the documented tolerance
    /// (`stiff::nonlinear::STEP_CHECK_RTOL`), or made it non-finite: its end state is not
    /// trusted. With `NewtonOptions::adaptive_halving` the step is retried in halves first.
    #[error("the unconverged step from t = {t} with h = {h:.3e} raised the {quantity} from {before:.6e} to {after:.6e} (by {:.3e})", after - before)]
    StepCheckFailed {
        /// Start time of the step.
        t: f64,
        /// Step size tried.
        h: f64,
        /// "incremental potential" (Φ = ½‖v − v₀‖²_M + U + h·R, in J) or "residual norm" (m/s).
        quantity: &'static str,
        /// Its value at the start of the step (the initial guess v₀).
        before: f64,
        /// Its value at the end of the step.
        after: f64,
    },
    /// A step that is not converged by construction (linearized backward Euler) raised its
    /// energy balance K + U + dissipated − external work (dissipation and external work over
    /// the step taken at its end, backward Euler's quadrature) beyond the energy guard's
    /// tolerance (`stiff::integrator::implicit::ENERGY_GUARD_RTOL` of the energy the step
    /// exchanged), or made it non-finite: the step created energy and its end state is not
    /// trusted. With `NewtonOptions::adaptive_halving` the step is retried in halves first.
    #[error("the unconverged step from t = {t} with h = {h:.3e} raised the energy balance K + U + dissipated − external work from {before:.6e} J to {after:.6e} J (rose by {:.3e} J; allowed up to {allowed:.6e} J)", after - before)]
    EnergyRise {
        /// Start time of the step.
        t: f64,
        /// Step size tried.
        h: f64,
        /// K₀ + U₀ at the start of the step, in J.
        before: f64,
        /// K₁ + U₁ + dissipated − external work over the step, in J (a budgeted BDF2 step:
        /// K₀ + U₀ + the residual's work, `implicit::ResidualWork`).
        after: f64,
        /// The largest `after` the guard accepts, in J.
        allowed: f64,
    },
    /// The linear solve inside the step failed.
    #[error(transparent)]
    LinearSolve(#[from] LinearSolveError),
}
