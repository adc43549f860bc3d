//! Error control: what decides whether an attempt is accepted and how large the next one is.
//!
//! - [`ErrorNorm`]: the weighted RMS norm with rtol and separate position (m) and velocity
//!   (m/s) absolute tolerances;
//! - [`PiController`]: Gustafsson's PI step-size controller, rejections, failures;
//! - [`AdaptiveOptions`], [`AdaptiveStats`], [`AdaptiveError`]: what a run may do, did, and why
//!   it stopped; [`HermiteSegment`]: dense output (cubic Hermite, order 3);
//! - [`StepDoubling`]: a Richardson estimate for any one-step scheme, and [`embedded_scheme`]
//!   for the error-controlled form of every registry scheme;
//! - [`AdaptiveOde`]: error-controlled integration of a plain [`crate::ode::OdeSystem`] with an
//!   explicit pair.
//!
//! The schemes themselves (with their estimates) are in [`super::explicit`] and
//! [`super::implicit`]; the driver of a particle system is [`crate::driver::AdaptiveStepper`].

mod controller;
mod dense;
mod error;
mod error_norm;
mod initial_step;
mod ode_driver;
mod options;
mod registry;
mod stats;
mod step_doubling;
pub(crate) mod stepping;

pub use controller::PiController;
pub use dense::HermiteSegment;
pub use error::AdaptiveError;
pub use error_norm::ErrorNorm;
pub use initial_step::starting_step;
pub use ode_driver::{AdaptiveOde, EmbeddedRk};
pub use options::AdaptiveOptions;
pub use registry::embedded_scheme;
pub use stats::AdaptiveStats;
pub use step_doubling::StepDoubling;
pub use stepping::reached;
