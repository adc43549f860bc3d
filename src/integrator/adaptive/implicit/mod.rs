//! Error-controlled implicit schemes: local error estimates for backward Euler and BDF2, and
//! ESDIRK schemes with embedded estimates (TR-BDF2, ESDIRK3(2)4L\[2\]SA), all solved by the
//! velocity-level Newton of [`crate::integrator::implicit`]. Implicit midpoint gets its
//! estimate by [`super::StepDoubling`].
//!
//! | scheme | order | estimate | k | Newton matrix per step |
//! |---|---|---|---|---|
//! | [`AdaptiveBackwardEuler`] | 1 | (h/2)(F₁ − F₀) | 2 | M − h·D − h²·K |
//! | [`AdaptiveBdf2`] | 2 | (1+ω)/(2+3ω)·(y₁ − predictor) | 3 | M − γh·D − γ²h²·K, γ = (1+ω)/(1+2ω) |
//! | [`Esdirk`] TR-BDF2 | 2 | embedded 3rd order | 3 | one for all stages, γ = 1 − √2/2 |
//! | [`Esdirk`] ESDIRK3 | 3 | embedded 2nd order | 3 | one for all stages, γ ≈ 0.43587 |
//! | implicit midpoint (step doubling) | 2 | (y_{h/2} − y_h)/3 | 3 | two sizes per step |

mod backward_euler;
mod bdf2;
mod common;
mod esdirk;

pub use backward_euler::AdaptiveBackwardEuler;
pub use bdf2::{AdaptiveBdf2, MAX_RATIO as BDF2_MAX_RATIO};
pub use common::{adaptive_newton_options, NEWTON_SHARE};
pub use esdirk::Esdirk;
