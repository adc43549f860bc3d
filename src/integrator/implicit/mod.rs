//! Implicit schemes solved by Newton's method on the end-of-step velocities of the free DOFs.
//!
//! Every scheme reduces its step (or each implicit stage) to a [`NewtonProblem`] — affine maps
//! x(v), u(v) and the residual g(v) = M(v − v_b) − h_f·f(x(v), u(v), t) — and the
//! scheme-agnostic [`NewtonSolver`] solves it with A = M − α·h·D − β·h²·K from the assembled
//! sparse Jacobians:
//!
//! | scheme | α | β | order | estimate order | stability |
//! |---|---|---|---|---|---|
//! | [`BackwardEuler`] | 1 | 1 | 1 | 2 | L-stable |
//! | [`LinearizedBackwardEuler`] (one iteration) | 1 | 1 | 1 | – | L-stable on linear scenes |
//! | [`ImplicitMidpoint`] | 1/2 | 1/4 | 2 | – (step doubling) | A-stable, symplectic |
//! | [`Bdf2`] (constant step) | 2/3 | 4/9 | 2 | 3 | L-stable |
//! | [`TrBdf2`] (both stages) | γ = 1 − √2/2 | γ² | 2 | 3 | L-stable |
//! | [`Esdirk3`] (all stages) | γ ≈ 0.43587 | γ² | 3 | 3 | L-stable |
//! | [`VariableBdf`] (NDF or BDF) | c = h/α_q | c² | 1–5, chosen per step | q + 1 | L-stable at q ≤ 2, A(α) above ([`bdf_stability`]) |
//! | [`Rodas5p`] (no Newton) | γ | γ² | 5 | 4 | L-stable |
//! | [`Ros34pw2`] (W-method, no Newton) | γ | γ² | 3 | 2 | L-stable |
//!
//! Under error control ([`crate::driver::AdaptiveStepper`]) the schemes with an estimate use it
//! and tie Newton's tolerances to the run's ([`adaptive_newton_options`]). Forces without a
//! Jacobian are treated as contributing nothing to K and D.

mod backward_euler;
mod bdf2;
// The Shampine–Reichelt difference history behind `VariableBdf` (not part of the API).
#[doc(hidden)]
pub mod bdf_history;
mod common;
mod damping_reference;
mod energy_guard;
mod esdirk;
mod esdirk3;
mod esdirk_tableau;
mod free_dofs;
mod implicit_midpoint;
mod jacobian;
mod linearized_backward_euler;
mod newton;
mod options;
mod predictor;
mod problem;
mod rosenbrock;
pub mod rosenbrock_tableau;
mod stiffness;
mod tr_bdf2;
mod vbdf;

pub use backward_euler::BackwardEuler;
pub use bdf2::{Bdf2, MAX_RATIO as BDF2_MAX_RATIO};
pub use common::{adaptive_newton_options, NEWTON_SHARE};
pub use energy_guard::{ResidualWork, StepEnergy, ENERGY_GUARD_ROUNDING, ENERGY_GUARD_RTOL};
pub use esdirk::{Esdirk, EsdirkMethod};
pub use esdirk3::{Esdirk3, Esdirk3Method, ESDIRK3};
pub use esdirk_tableau::{EsdirkTableau, MAX_STAGES};
pub use free_dofs::FreeDofs;
pub use implicit_midpoint::ImplicitMidpoint;
pub use linearized_backward_euler::LinearizedBackwardEuler;
pub use newton::NewtonSolver;
pub use options::{
    InitialHessian, LinearSolverChoice, NewtonOptions, NonlinearSolverKind, PcgOptions, QuasiNewtonSettings,
};
pub use predictor::Predictor;
pub use problem::NewtonProblem;
pub use rosenbrock::{Rodas5p, Rodas5pMethod, Ros34pw2, Ros34pw2Method, Rosenbrock, RosenbrockMethod, RuntimeTableau};
pub use stiffness::StiffnessEstimate;
pub use tr_bdf2::{TrBdf2, TrBdf2Method, TR_BDF2};
pub use vbdf::{bdf_stability, BdfFamily, VariableBdf};
