//! Error-controlled adaptive stepping: schemes choose their own step to meet a tolerance.
//!
//! - [`ErrorNorm`]: the weighted RMS norm with rtol and separate position (m) and velocity
//!   (m/s) absolute tolerances;
//! - [`PiController`]: Gustafsson's PI step-size controller, rejections, failures;
//! - [`AdaptiveStepper`]: drives a [`crate::system::ParticleSystem`] with any
//!   [`EmbeddedScheme`], with a minimum step ([`AdaptiveError::StepTooSmall`]) and every
//!   decision counted in [`AdaptiveStats`]; [`AdaptiveStepper::run_with_output`] gives values at
//!   requested times by cubic Hermite interpolation ([`HermiteSegment`], order 3) without
//!   shortening steps;
//! - [`AdaptiveOde`]: the same for a plain [`crate::ode::OdeSystem`] with an explicit pair;
//! - [`explicit`]: Dormand–Prince 5(4) and 8(5,3);
//! - [`implicit`]: backward Euler and BDF2 with local error estimates, TR-BDF2 and
//!   ESDIRK3(2)4L\[2\]SA with one factorization per step for all stages, the variable-order
//!   BDF/NDF 1–5, and the Rosenbrock methods Rodas5P and ROS34PW2 (no Newton iteration);
//! - [`StepDoubling`]: a Richardson estimate for any one-step scheme, and [`embedded_scheme`]
//!   for the error-controlled form of every registry scheme;
//! - [`Auto`]: the automatic choice between an explicit pair and the variable-order BDF,
//!   switching when the explicit pair is limited by stability and BDF is measured cheaper.

mod auto;
mod controller;
mod dense;
mod driver;
mod error;
mod error_norm;
pub mod esdirk_tableau;
pub mod explicit;
pub mod implicit;
mod initial_step;
mod ode_driver;
mod options;
mod registry;
mod scheme;
mod stats;
mod step_doubling;

pub use auto::{Auto, AutoMode};
pub use controller::PiController;
pub use dense::HermiteSegment;
pub use driver::{reached, AdaptiveStepper, Frame};
pub use error::AdaptiveError;
pub use error_norm::ErrorNorm;
pub use initial_step::starting_step;
pub use ode_driver::{AdaptiveOde, EmbeddedRk};
pub use options::AdaptiveOptions;
pub use registry::embedded_scheme;
pub use scheme::EmbeddedScheme;
pub use stats::AdaptiveStats;
pub use step_doubling::StepDoubling;
