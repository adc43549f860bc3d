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
//! | [`VariableBdf`] (NDF or BDF) | 1–5, chosen per step | C_q·(y₁ − predictor) | q + 1 | M − c·D − c²·K, c = h/α_q, kept across steps |
//! | [`Rosenbrock`] Rodas5P | 5 | embedded 4th order | 5 | one factorization, 8 solves, no Newton |
//! | [`Rosenbrock`] ROS34PW2 | 3 (W-method) | embedded 2nd order | 3 | one factorization, 4 solves, no Newton |

mod backward_euler;
mod bdf2;
pub mod bdf_history;
mod common;
mod esdirk;
mod jacobian;
mod rosenbrock;
pub mod rosenbrock_tableau;
mod stiffness;
mod vbdf;

pub use backward_euler::AdaptiveBackwardEuler;
pub use bdf2::{AdaptiveBdf2, MAX_RATIO as BDF2_MAX_RATIO};
pub use common::{adaptive_newton_options, NEWTON_SHARE};
pub use esdirk::Esdirk;
pub use rosenbrock::Rosenbrock;
pub use stiffness::StiffnessEstimate;
pub use vbdf::{BdfFamily, VariableBdf};
