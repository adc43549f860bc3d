use crate::force::ForceError;
use crate::integrator::StepError;
use crate::linsolve::LinearSolveError;
use crate::model::SystemError;

/// Why a gradient, a sensitivity or a parameter declaration could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GradientError {
    /// A parameter path that does not parse (`springs.stiffness`, `drag.coefficient[]`, `mass`).
    #[error("parameter path `{path}`: {reason}")]
    Path {
        /// The path given.
        path: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A parameter names a force the system does not have.
    #[error("parameter `{parameter}`: no force {force} (the system has {n_forces})")]
    UnknownForce {
        /// The parameter, as written.
        parameter: String,
        /// The force index.
        force: usize,
        /// Number of forces in the system.
        n_forces: usize,
    },
    /// A parameter names a family its force does not have.
    #[error("parameter `{parameter}`: force {force} ({force_name}) has no parameter `{family}` (it has: {available})")]
    UnknownFamily {
        /// The parameter, as written.
        parameter: String,
        /// The force index.
        force: usize,
        /// The force's name.
        force_name: String,
        /// The family asked for.
        family: String,
        /// The families the force has, comma-separated (empty: none).
        available: String,
    },
    /// A selected element (spring, particle) does not exist.
    #[error("parameter `{parameter}`: element {element} does not exist (there are {count})")]
    ElementOutOfRange {
        /// The parameter.
        parameter: String,
        /// The element index.
        element: usize,
        /// Number of elements.
        count: usize,
    },
    /// A mass or initial-state parameter of a particle that is not free.
    #[error("parameter `{parameter}`: particle {particle} is not free")]
    NotFree {
        /// The parameter.
        parameter: String,
        /// The particle.
        particle: usize,
    },
    /// An element selected twice, or a selection that is empty.
    #[error("parameter `{parameter}`: {reason}")]
    Selection {
        /// The parameter.
        parameter: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// The same scalar declared by two parameters.
    #[error("parameters `{first}` and `{second}` overlap")]
    Overlap {
        /// The first declaration.
        first: String,
        /// The second one.
        second: String,
    },
    /// A value vector of the wrong length.
    #[error("{expected} parameter values expected, {found} given")]
    ValueCount {
        /// Number of parameters.
        expected: usize,
        /// Number of values given.
        found: usize,
    },
    /// A parameter value out of its force's range (a negative stiffness) or non-finite.
    #[error("parameter `{parameter}` = {value}: {source}")]
    InvalidValue {
        /// The parameter's name.
        parameter: String,
        /// The value.
        value: f64,
        /// What the force said.
        #[source]
        source: ForceError,
    },
    /// A mass or initial state value the system refuses.
    #[error("parameter `{parameter}`: {source}")]
    InvalidState {
        /// The parameter's name.
        parameter: String,
        /// What the system said.
        #[source]
        source: SystemError,
    },
    /// The system is not consistent (a force pointing past the particles).
    #[error(transparent)]
    System(#[from] SystemError),
    /// A force without a Jacobian: its derivative with respect to the state is unknown.
    #[error("force {force} ({name}) writes no Jacobian, so the step cannot be differentiated")]
    NoJacobian {
        /// The force index.
        force: usize,
        /// Its name.
        name: String,
    },
    /// Masses are differentiated in a scene with a force that reads them without a derivative.
    #[error("force {force} ({name}) depends on the masses and provides no ∂f/∂m")]
    MassNotDifferentiable {
        /// The force index.
        force: usize,
        /// Its name.
        name: String,
    },
    /// The run's shape is not usable.
    #[error("invalid run: {reason} ({value})")]
    InvalidRun {
        /// What is wrong ("step size must be positive and finite", …).
        reason: &'static str,
        /// The offending number.
        value: f64,
    },
    /// A step of the forward run failed (Newton did not converge, a non-finite state).
    #[error("step {step} (from t = {t}): {source}")]
    Step {
        /// Index of the step (0: the first).
        step: usize,
        /// Its start time.
        t: f64,
        /// What failed.
        #[source]
        source: StepError,
    },
    /// A linear solve of the backward (or sensitivity) recurrence failed.
    #[error("step {step}: adjoint solve: {source}")]
    LinearSolve {
        /// The step whose matrix failed.
        step: usize,
        /// What failed.
        #[source]
        source: LinearSolveError,
    },
    /// The loss came out non-finite.
    #[error("loss term of frame {step} is {value}")]
    NonFiniteLoss {
        /// The state index (0: the initial state).
        step: usize,
        /// The value.
        value: f64,
    },
}
