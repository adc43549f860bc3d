//! Gradients of trajectory losses with respect to physical parameters, through implicit steps.
//!
//! A run of N steps of backward Euler, BDF2 or implicit midpoint ([`GradientScheme`]) from
//! y₀ = (x₀, v₀) produces states y₁ … y_N; a loss L = Σ_n ℓ_n(x_n, v_n) ([`TrajectoryLoss`],
//! e.g. [`TrajectoryTargets`]: weighted squared distances to recorded frames) is differentiated
//! with respect to parameters p ([`Parameters`]: spring stiffness, damping and rest length,
//! drag, gravity, masses, initial positions and velocities; any [`crate::force::Force`] that
//! implements [`crate::force::Force::parameters`]).
//!
//! Every step is written as data ([`StepRule`]): the unknown end velocity v₊ solves
//!
//! G(v₊, y_n, y_{n−1}, p) = M(v₊ − v_b) − h_f·f(x_e, u_e, t_e; p) = 0,
//!
//! with the evaluation point x_e, u_e, the base v_b and the end position x₊ affine in the
//! history and v₊. The forward run ([`run_states`]) solves each G = 0 by the integrators' own
//! Newton solver to round-off, as the schemes step by default: spring dampers
//! ([`crate::force::DampingJacobian::Frozen`], the default) frozen along their direction at the
//! step's reference point x̄ = Σ α_j·x_{n−j} + Σ β_j·v_{n−j} — the trajectory of
//! [`GradientScheme::integrator`] ([`GradientRun::frozen_damping`]; with false, the
//! exact-direction trajectory of the schemes' `with_frozen_damping(false)`). At the converged v₊
//! the implicit function theorem gives ∂v₊/∂(·) = −A⁻¹·∂G/∂(·) with
//! A = ∂G/∂v₊ = M − h_f·c_v·D − h_f·c_x·K, the Newton matrix with the **exact** K = ∂f/∂x,
//! D = ∂f/∂v of the force the step solved ([`crate::force::Force::add_exact_jacobian`], the
//! forces frozen at x̄ while the step is linearized: A is then symmetric) and, with frozen
//! dampers, the extra history term −h_f·K̄·∂x̄/∂y_{n−j}, K̄ = ∂f/∂x̄
//! ([`crate::force::Force::add_damping_reference_jacobian`]).
//!
//! - **Discrete adjoint** ([`adjoint_gradient`]): sweeping n = N−1 … 0 with the completed
//!   adjoint ȳ_{n+1} = dL/dy_{n+1}, one solve Aᵀμ = v̄₊ + r·x̄₊ per step propagates
//!   ȳ_n += (∂y₊/∂y_n)ᵀ·ȳ₊ (through μ, h_f·Kᵀμ, h_f·Dᵀμ and h_f·K̄ᵀμ) and accumulates
//!   dL/dp += h_f·μᵀ·∂f/∂p − μᵀ·(∂M/∂p)(v₊ − v_b); dL/d(x₀, v₀) = ȳ₀. It is the exact gradient
//!   of the discrete scheme (not a discretized continuous adjoint), and costs one extra
//!   assembly, factorization and solve per step whatever the number of parameters. The states
//!   come from a tape or from checkpoints ([`Checkpointing`]: memory vs recomputation).
//! - **Forward sensitivities** ([`forward_gradient`], [`forward_sensitivities`]): the tangent
//!   dy_n/dp carried along, one solve per step and parameter; the cross-check of the adjoint
//!   and the Jacobian that least-squares statistics need ([`crate::fit::standard_errors`]).
//!
//! Sources: the discrete adjoint of implicit one-step and multistep methods as in Hager,
//! "Runge–Kutta methods in optimal control and the transformed adjoint system", *Numer. Math.*
//! 87 (2000), and Sandu, "On the properties of Runge–Kutta discrete adjoints", ICCS 2006;
//! CVODES (Serban & Hindmarsh, "CVODES: the sensitivity-enabled ODE solver in SUNDIALS",
//! 2005) for forward sensitivities and checkpointed adjoints; for cloth, Liang, Lin & Koltun,
//! "Differentiable cloth simulation for inverse problems", NeurIPS 2019 (the adjoint of a
//! backward-Euler step as one solve with the step's matrix). Tested against central finite
//! differences and forward-vs-adjoint agreement in `tests/gradients.rs`, and every ∂f/∂p in
//! `tests/parameter_derivatives_fd.rs` (see docs/oracles.md).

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
pub use parameters::{force_label, parameter_paths, Parameter, Parameters, Quantity};
pub use rule::{GradientScheme, StepRule};
pub use run::{run_loss, run_states, Gradient, GradientRun, GradientStats};
pub use tape::Checkpointing;
