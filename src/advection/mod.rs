//! First-order dynamics: advection of massless particles (tracers) by a velocity field,
//! ṗ = V(p, t).
//!
//! A [`VelocityField`] gives V and, optionally, its D×D Jacobian ∂V/∂p. Built-ins:
//! [`UniformFlow`], [`RigidVortex`], [`RankineVortex`] and the time-dependent [`DoubleGyre`]
//! (Shadden, Lekien & Marsden 2005); [`FieldFn`] wraps a user closure, with
//! [`FieldFn::with_jacobian`] for an exact Jacobian. [`Tracers`] store the particles flat
//! (`D·n` numbers) and an [`Advector`] steps them with [`AdvectionScheme::ForwardEuler`],
//! [`AdvectionScheme::ExplicitMidpoint`], [`AdvectionScheme::Rk4`] or
//! [`AdvectionScheme::BackwardEuler`].
//!
//! The particles do not interact, so every scheme works particle by particle: each stage stays
//! in registers and backward Euler needs only each particle's own D×D Newton block, solved
//! directly ([`crate::small_dense::solve`]) — never a global system. Steps run in parallel over particles
//! with rayon ([`Parallelism::Rayon`], cargo feature `rayon`, on by default); the result is
//! bitwise identical to [`Parallelism::Sequential`]. A step writes into a buffer owned by the
//! advector and swaps it in only when every particle succeeded, so a failed step leaves the
//! tracers untouched, and a step allocates nothing once the buffer is sized.
//!
//! Not covered: interpolated (gridded) fields, adaptive step sizes, inertial particles.

mod advector;
mod error;
mod field;
mod fields;
mod scheme;
mod tracers;

pub use advector::{AdvectionOptions, AdvectionStats, Advector, NewtonOptions, Parallelism};
pub use error::AdvectionError;
pub use field::{FieldFn, FieldFnWithJacobian, VelocityField};
pub use fields::{DoubleGyre, RankineVortex, RigidVortex, UniformFlow};
pub use scheme::AdvectionScheme;
pub use tracers::Tracers;
