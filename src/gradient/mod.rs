//! Gradients of trajectory losses with respect to physical parameters, through implicit steps.
//!
//! TODO: module documentation (the equations).

mod adjoint;
mod error;
mod forward;
mod linearization;
mod loss;
mod parameters;
mod rollout;
mod rule;
mod run;
mod tape;

pub use adjoint::adjoint_gradient;
pub use error::GradientError;
pub use forward::{forward_gradient, forward_sensitivities, Tangents};
pub use linearization::LinearizationStats;
pub use loss::{Gradients, TargetFrame, TrajectoryLoss, TrajectoryTargets};
pub use parameters::{force_label, Parameter, Parameters, Quantity};
pub use rule::{GradientScheme, StepRule};
pub use run::{run_loss, run_states, Gradient, GradientRun, GradientStats};
pub use tape::Checkpointing;
