//! Fitting physical parameters to a motion: minimize a trajectory loss over [`Parameters`]
//! with argmin's L-BFGS, gradients by the discrete adjoint ([`crate::gradient`]).
//!
//! [`fit`] searches each parameter through a [`Transform`] (log-stiffness: p = p₀·e^θ keeps a
//! stiffness positive without a bound constraint), on the loss relative to its starting value.
//! [`standard_errors`] gives the Gauss–Newton covariance of a least-squares fit from forward
//! sensitivities: with Gaussian noise of σ on the observed coordinates, the fitted values lie
//! within a few standard errors of the truth, which is the bound the noisy fits are tested
//! against.
//!
//! [`RecordedMotion`] reads the frames of a recorded run (`stiff run --frames DIR`, PLY) as the
//! targets of a fit, which is what `stiff fit SCENE --target DIR --params …` does.
//!
//! [`Parameters`]: crate::gradient::Parameters

mod error;
mod minimize;
mod statistics;
mod target;
mod transform;

pub use error::{FitError, TargetError};
pub use minimize::{fit, FitOptions, FitReport};
pub use statistics::{standard_errors, Uncertainty};
pub use target::{RecordedFrame, RecordedMotion, TargetLimits};
pub use transform::Transform;
