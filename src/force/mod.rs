//! Forces f(x, v, t) with their Jacobians K = ∂f/∂x and D = ∂f/∂v.
//!
//! Every force implements [`Force`]: it accumulates into a per-particle buffer, reports its
//! potential energy when it has one, declares the D×D blocks its Jacobian touches once, and
//! writes their values through a [`JacobianWriter`] on every assembly.

mod all_pairs;
mod anchor_spring;
mod contact;
mod drag;
mod error;
mod frozen_dashpot;
mod gravity;
mod hookean_spring;
mod math;
mod oscillating_anchor;
mod pairwise;
mod parameter;
pub(crate) mod serde_array;
mod spring_kernel;
mod spring_parameters;
mod tension_reference;
mod user;
mod wind;
mod zero_length_spring;

pub use all_pairs::Parallelism;
pub use anchor_spring::{AnchorSpring, AnchorSprings};
pub use contact::{Contact, ContactFriction, ContactPenalty, Obstacle, Proximity};
pub use drag::Drag;
pub use error::ForceError;
pub use gravity::Gravity;
pub use hookean_spring::{DampingJacobian, HookeanSpring, HookeanSprings};
pub use oscillating_anchor::{OscillatingAnchor, OscillatingAnchors};
pub use pairwise::{Coulomb, Gravitation};
pub use parameter::{ForceParameter, MassDependence, ParameterDerivatives, ParameterSlots};
pub use user::UserForce;
pub use wind::{Gust, Wind, WindDrag};
pub use zero_length_spring::{ZeroLengthSpring, ZeroLengthSprings};

use crate::assembly::{BlockDeclarer, JacobianWriter};

/// What a force depends on, so integrators can skip what a scene does not need.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ForceProperties {
    /// f depends on v (D = ∂f/∂v is nonzero).
    pub velocity_dependent: bool,
    /// f depends explicitly on t.
    pub time_dependent: bool,
    /// f is affine in (x, v) and K and D are constant, also in t (an explicitly time-dependent
    /// affine force only shifts f(·, ·, t)): implicit schemes then factor A once and reuse it.
    pub linear: bool,
    /// f = −∇U(x) for the energy reported by [`Force::potential_energy`].
    pub conservative: bool,
    /// K and D are symmetric (so Cholesky applies to M − a·h·D − b·h²·K).
    pub symmetric_jacobian: bool,
    /// The force writes its Jacobian ([`Force::add_jacobian`]); a force without one is
    /// treated explicitly inside Newton (its contribution to K and D is taken as zero).
    pub has_jacobian: bool,
}

/// Where a force is evaluated: time, positions, velocities and masses of all particles.
#[derive(Clone, Copy, Debug)]
pub struct EvalContext<'a, const D: usize> {
    /// Time.
    pub t: f64,
    /// Positions of every particle (kinematic ones on their path at `t`).
    pub x: &'a [[f64; D]],
    /// Velocities of every particle.
    pub v: &'a [[f64; D]],
    /// Mass of every particle.
    pub masses: &'a [f64],
}

/// A force acting on a particle system.
///
/// Conventions: `f` and the Jacobian blocks are indexed by particle; block `(i, j)` holds
/// ∂f_i/∂x_j (K) or ∂f_i/∂v_j (D) with `block[r][c]` = `∂f_i[r]/∂x_j[c]`. A force writes only the
/// blocks it declared in [`Force::declare_jacobian`], in the same numbering.
pub trait Force<const D: usize>: Send + Sync {
    /// A short name for messages and statistics.
    fn name(&self) -> &str;

    /// What the force depends on.
    fn properties(&self) -> ForceProperties;

    /// Checks particle indices and parameters against a system of `n_particles`.
    fn validate(&self, n_particles: usize) -> Result<(), ForceError> {
        let _ = n_particles;
        Ok(())
    }

    /// Adds f(x, v, t) to `f`.
    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]);

    /// Potential energy U(x) of the force's conservative part f_c = −∇U, when it has one.
    fn potential_energy(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        let _ = ctx;
        None
    }

    /// Adds the part of f that is not −∇U (dampers, drag, driving forces) — the part whose
    /// work the energy ledger integrates. The default is all of f for a force that is not
    /// [`ForceProperties::conservative`], and nothing for one that is.
    fn add_nonconservative_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        if !self.properties().conservative {
            self.add_force(ctx, f);
        }
    }

    /// Adds f to `f` and its non-conservative part to `f_nc` in one call: what
    /// [`Force::add_force`] and [`Force::add_nonconservative_force`] add, for the energy
    /// ledger's evaluation of the end of a step, which the next step reuses as its first force
    /// evaluation. What goes into `f` must be bitwise what [`Force::add_force`] adds (so that a
    /// trajectory does not depend on whether energy is tracked). The default calls the two;
    /// override it when one pass over the elements is cheaper.
    fn add_force_and_nonconservative(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]], f_nc: &mut [[f64; D]]) {
        self.add_force(ctx, f);
        self.add_nonconservative_force(ctx, f_nc);
    }

    /// Rayleigh dissipation function R(x, v) with f_v = −∂R/∂v, for velocity-linear damping
    /// (drag, along-spring dampers). Implicit solves use it in the incremental potential.
    fn rayleigh_dissipation(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        let _ = ctx;
        None
    }

    /// True when [`Force::rayleigh_dissipation`] gives the whole velocity-dependent part of
    /// the force (f_v = −∂R/∂v). Only then does a velocity-dependent force keep a scene
    /// variational ([`crate::model::SceneProperties::variational`]).
    fn has_rayleigh_dissipation(&self) -> bool {
        false
    }

    /// Declares the Jacobian blocks this force writes.
    fn declare_jacobian(&self, blocks: &mut BlockDeclarer) {
        let _ = blocks;
    }

    /// Adds this force's K (and D, when requested) into its declared blocks.
    fn add_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        let _ = (ctx, jac);
    }

    /// Renumbers particles after removals: `new_index[old]` is the new index, or `None` when
    /// the particle was removed (interactions with it must be dropped).
    fn remap_particles(&mut self, new_index: &[Option<usize>]) {
        let _ = new_index;
    }

    /// Adds the exact K = ∂f/∂x and D = ∂f/∂v, without the approximations
    /// [`Force::add_jacobian`] may make for Newton's sake (a dropped non-symmetric term); the
    /// writer never asks for a definite K. Gradients ([`crate::gradient`]) differentiate the
    /// scheme through it, so it must be the derivative of [`Force::add_force`] to round-off.
    /// The default writes [`Force::add_jacobian`], for forces whose Jacobian is exact.
    fn add_exact_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        self.add_jacobian(ctx, jac);
    }

    /// The differentiable parameter families of this force, numbered by their position (see
    /// [`ForceParameter`]); none by default.
    fn parameters(&self) -> Vec<ForceParameter> {
        Vec::new()
    }

    /// Value of index `index` of parameter family `kind`, or `None` when there is no such
    /// parameter.
    fn parameter(&self, kind: usize, index: usize) -> Option<f64> {
        let _ = (kind, index);
        None
    }

    /// Sets index `index` of parameter family `kind` to `value`, checked as
    /// [`Force::validate`] checks it.
    fn set_parameter(&mut self, kind: usize, index: usize, value: f64) -> Result<(), ForceError> {
        let _ = value;
        Err(ForceError::UnknownParameter { force: self.name().to_string(), kind, index })
    }

    /// Writes ∂f/∂p for every selected index of parameter family `kind` at `ctx`
    /// (block `(index, particle)` = ∂f_particle/∂p_index).
    fn add_parameter_derivatives(&self, kind: usize, ctx: &EvalContext<'_, D>, out: &mut ParameterDerivatives<'_, D>) {
        let _ = (kind, ctx, out);
    }

    /// Whether f reads the context's masses, and whether it can differentiate them.
    fn mass_dependence(&self) -> MassDependence {
        MassDependence::None
    }

    /// Writes ∂f/∂m_p (parameter index = particle p) when
    /// [`Force::mass_dependence`] is [`MassDependence::Differentiable`].
    fn add_mass_derivatives(&self, ctx: &EvalContext<'_, D>, out: &mut ParameterDerivatives<'_, D>) {
        let _ = (ctx, out);
    }

    /// Freezes the direction of a damper whose direction depends on x (a spring's along-spring
    /// damper) at the reference positions `x_ref` of all particles, or thaws it (`None`).
    /// Returns true when the force honors it (its [`Force::properties`] may then change, e.g.
    /// become symmetric); the default does nothing and returns false.
    ///
    /// The fixed-step implicit schemes freeze before their Newton solve and thaw right after it
    /// (see [`crate::force::DampingJacobian::Frozen`] for the math and the reference point each
    /// one uses), so explicit and error-controlled schemes, which never call it, and every
    /// evaluation outside such a solve see the true force. While frozen, every path — the
    /// force, its non-conservative part, the Rayleigh function, both Jacobians — must use the
    /// frozen direction.
    fn freeze_damping_direction(&mut self, x_ref: Option<&[[f64; D]]>) -> bool {
        let _ = x_ref;
        false
    }

    /// True when [`Force::add_jacobian`] writes an approximation of ∂f/∂x and ∂f/∂v (such as
    /// springs with [`crate::force::DampingJacobian::Symmetric`], which drop the damper's
    /// x-derivative): Newton then converges only linearly, and the implicit schemes report
    /// [`crate::integrator::NewtonJacobian::Approximate`]. The default is false (the Jacobian
    /// written is the force's exact one).
    fn approximates_jacobian(&self) -> bool {
        false
    }

    /// Adds a constant stand-in for K and D — one that depends on nothing that changes during
    /// a run (not on x, v or t) and keeps M − c_D·D − c_K·K positive definite — into the
    /// declared blocks, and returns true; or writes nothing and returns false (the default),
    /// when the force has none. The quasi-Newton mode of the implicit schemes factorizes the
    /// matrix it builds once per step size and topology, as its initial Hessian; forces
    /// without one contribute their definite Jacobian at the first solve's guess. Springs write
    /// Liu et al. 2013's K = −k·(A_i A_iᵀ ⊗ I), D = −k_d·(A_i A_iᵀ ⊗ I) (Liu, Bouaziz, Eisemann
    /// & Kavan, *Fast Simulation of Mass-Spring Systems*, ACM TOG 32(6), 2013; Liu, Bouaziz &
    /// Kavan, *Quasi-Newton Methods for Real-Time Simulation of Hyperelastic Materials*, ACM
    /// TOG 36(3), 2017).
    fn add_constant_jacobian(&self, jac: &mut JacobianWriter<'_, D>) -> bool {
        let _ = jac;
        false
    }

    /// While [`Force::freeze_damping_direction`] holds a reference x̄, adds ∂f/∂x̄ — the
    /// derivative of the force with respect to the reference positions its frozen damper
    /// direction was taken at, at the evaluation point `ctx` — into the K slots of the declared
    /// blocks (block (i, j) = ∂f_i/∂x̄_j), and returns true; writes nothing and returns false
    /// (the default) when the force has no frozen part. Gradients ([`crate::gradient`]) need
    /// it: a frozen step's force f(x_e, u_e; x̄) depends on the history through x̄ as well as
    /// through the evaluation point, while [`Force::add_exact_jacobian`] gives ∂f/∂x and ∂f/∂v
    /// with x̄ held. For a spring's frozen damper f_d,i = −k_d(n̄·u)n̄ with n̄ = d̂(x̄), u the
    /// evaluation's relative velocity, it is the damper's x-derivative of
    /// [`crate::force::DampingJacobian::Full`] taken at (x̄, u):
    /// −(k_d/ℓ̄)[(u·n̄)(I − n̄n̄ᵀ) + n̄uᵀ(I − n̄n̄ᵀ)] (not symmetric). While frozen,
    /// [`Force::add_parameter_derivatives`] must also differentiate the frozen force (∂f/∂k_d
    /// along n̄).
    fn add_damping_reference_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) -> bool {
        let _ = (ctx, jac);
        false
    }

    /// Takes the tension of the force's geometric stiffness — the term of K that a stretched
    /// spring's tension τ contributes across its direction, (τ/ℓ)(I − n̂n̂ᵀ) — linearized from
    /// the reference positions `x_ref` of all particles (the previous Newton iterate), or back
    /// at the current point (`None`); returns true when the force honors it. The default does
    /// nothing and returns false. Only [`Force::add_jacobian`] changes (the force, energy and
    /// [`Force::add_exact_jacobian`] do not): Newton with it is the mixed (primal–dual) Newton
    /// of nearly inextensible springs, whose tension is not inflated by the second-order stretch
    /// a transverse move causes (see [`crate::integrator::implicit::NewtonOptions::linearized_tension`]).
    /// The fixed-step implicit schemes set it between Newton iterations and clear it after the
    /// solve.
    fn set_tension_reference(&mut self, x_ref: Option<&[[f64; D]]>) -> bool {
        let _ = x_ref;
        false
    }
}
