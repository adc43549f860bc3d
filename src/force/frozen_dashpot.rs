//! The frozen dashpot: a spring damper whose direction is taken at a reference position x̄ of
//! the step instead of the current x (see [`super::DampingJacobian::Frozen`]).
//!
//! With n̄ = (x̄_i − x̄_j)/|x̄_i − x̄_j| (zero for coincident endpoints) and u = v_i − v_j:
//! f_i = −k(ℓ − L)d̂ − k_d(n̄·u)n̄ = −f_j, R(v) = ½k_d(n̄·u)², ∂f_d/∂x = 0, ∂f_i/∂v_i = −k_d n̄n̄ᵀ.
//! The damper is then linear in v and independent of x, so K (the elastic part only) and D are
//! symmetric, D is negative semi-definite, and R does not depend on x: the implicit step is the
//! minimization of an incremental potential whose gradient is exactly the residual.
//!
//! Every path reads the same n̄: the force, its non-conservative part (the ledger's), the
//! Rayleigh function and the Jacobian blocks. The directions are stored flat, D per spring, in
//! a buffer sized once (no allocation per step), with 1/ℓ̄ = 1/|x̄_i − x̄_j| for the derivative
//! with respect to x̄ that gradients need: ∂n̄/∂x̄_i = (I − n̄n̄ᵀ)/ℓ̄, so
//! ∂f_d,i/∂x̄_i = −(k_d/ℓ̄)[(u·n̄)(I − n̄n̄ᵀ) + n̄uᵀ(I − n̄n̄ᵀ)] = −∂f_d,i/∂x̄_j — the damper's
//! x-derivative of `DampingJacobian::Full` taken at (x̄, u).

use super::math::{dot, identity_plus_outer, sub};
use super::{EvalContext, HookeanSpring, ParameterDerivatives};
use crate::assembly::JacobianWriter;

/// The frozen directions of a spring set, and whether they are in use.
#[derive(Clone, Debug, Default)]
pub(crate) struct FrozenDirections {
    /// n̄ of each spring (D numbers a spring), valid while `active`.
    directions: Vec<f64>,
    /// 1/ℓ̄ of each spring (0 for coincident reference endpoints).
    inv_lengths: Vec<f64>,
    active: bool,
}

impl FrozenDirections {
    /// True while the damper reads the frozen directions.
    pub(crate) fn active(&self) -> bool {
        self.active
    }

    /// Freezes every spring's direction at `x_ref` (all particles).
    pub(crate) fn freeze<const D: usize>(&mut self, springs: &[HookeanSpring], x_ref: &[[f64; D]]) {
        self.directions.resize(D * springs.len(), 0.0);
        self.inv_lengths.resize(springs.len(), 0.0);
        for (e, s) in springs.iter().enumerate() {
            let d = sub(&x_ref[s.i], &x_ref[s.j]);
            let l = dot(&d, &d).sqrt();
            let inv = if l > 0.0 { 1.0 / l } else { 0.0 };
            self.inv_lengths[e] = inv;
            for (n, dr) in self.directions[D * e..D * (e + 1)].iter_mut().zip(d) {
                *n = dr * inv;
            }
        }
        self.active = true;
    }

    /// Back to the current direction.
    pub(crate) fn thaw(&mut self) {
        self.active = false;
    }

    /// n̄ of spring `e`.
    #[inline]
    fn direction<const D: usize>(&self, e: usize) -> [f64; D] {
        std::array::from_fn(|r| self.directions[D * e + r])
    }

    /// Adds the springs' force (elastic part along the current direction, damper along n̄) to
    /// `f`, and the damper's to `f_nc` when given; term for term the same in both.
    pub(crate) fn add_forces<const D: usize>(
        &self,
        springs: &[HookeanSpring],
        ctx: &EvalContext<'_, D>,
        f: &mut [[f64; D]],
        mut f_nc: Option<&mut [[f64; D]]>,
    ) {
        for (e, s) in springs.iter().enumerate() {
            let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
            let l2 = dot(&d, &d);
            let elastic = if l2 > 0.0 {
                let l = l2.sqrt();
                s.stiffness * (l - s.rest_length) / l
            } else {
                0.0
            };
            let n: [f64; D] = self.direction(e);
            let damper = if s.damping != 0.0 { s.damping * dot(&sub(&ctx.v[s.i], &ctx.v[s.j]), &n) } else { 0.0 };
            for r in 0..D {
                let w = elastic * d[r] + damper * n[r];
                f[s.i][r] -= w;
                f[s.j][r] += w;
            }
            if let Some(nc) = f_nc.as_deref_mut() {
                for r in 0..D {
                    nc[s.i][r] -= damper * n[r];
                    nc[s.j][r] += damper * n[r];
                }
            }
        }
    }

    /// Adds the dampers' force alone, −k_d(n̄·u)n̄ (the ledger's non-conservative part).
    pub(crate) fn add_dampers<const D: usize>(
        &self,
        springs: &[HookeanSpring],
        ctx: &EvalContext<'_, D>,
        f: &mut [[f64; D]],
    ) {
        for (e, s) in springs.iter().enumerate().filter(|(_, s)| s.damping != 0.0) {
            let n: [f64; D] = self.direction(e);
            let damper = s.damping * dot(&sub(&ctx.v[s.i], &ctx.v[s.j]), &n);
            for r in 0..D {
                f[s.i][r] -= damper * n[r];
                f[s.j][r] += damper * n[r];
            }
        }
    }

    /// R = Σ ½k_d(n̄·u)².
    pub(crate) fn dissipation<const D: usize>(&self, springs: &[HookeanSpring], ctx: &EvalContext<'_, D>) -> f64 {
        let mut r = 0.0;
        for (e, s) in springs.iter().enumerate().filter(|(_, s)| s.damping != 0.0) {
            let un = dot(&sub(&ctx.v[s.i], &ctx.v[s.j]), &self.direction::<D>(e));
            r += 0.5 * s.damping * un * un;
        }
        r
    }

    /// The D block −k_d n̄n̄ᵀ of spring `e` (the K block is the elastic spring's alone).
    #[inline]
    pub(crate) fn add_pair<const D: usize>(
        &self,
        e: usize,
        s: &HookeanSpring,
        first: usize,
        k_block: &[[f64; D]; D],
        jac: &mut JacobianWriter<'_, D>,
    ) {
        let n: [f64; D] = self.direction(e);
        let d = (jac.wants_damping() && s.damping != 0.0).then(|| identity_plus_outer(0.0, -s.damping, &n, &n));
        jac.add_pair(first, k_block, d.as_ref());
    }

    /// ∂f/∂x̄ of every damped spring at the evaluation velocities `ctx.v` into the K slots of
    /// `jac` (block (i, i) = ∂f_i/∂x̄_i, see the module docs; the elastic part and D do not
    /// depend on x̄). A spring frozen with coincident endpoints has n̄ = 0 held fixed: nothing.
    pub(crate) fn add_reference_jacobian<const D: usize>(
        &self,
        springs: &[HookeanSpring],
        ctx: &EvalContext<'_, D>,
        jac: &mut JacobianWriter<'_, D>,
    ) {
        for (e, s) in springs.iter().enumerate() {
            let inv_l = self.inv_lengths[e];
            if s.damping == 0.0 || inv_l == 0.0 {
                continue;
            }
            let n: [f64; D] = self.direction(e);
            let u = sub(&ctx.v[s.i], &ctx.v[s.j]);
            let un = dot(&u, &n);
            let up: [f64; D] = std::array::from_fn(|c| u[c] - un * n[c]);
            let a = s.damping * inv_l;
            let block: [[f64; D]; D] = std::array::from_fn(|r| {
                std::array::from_fn(|c| {
                    let p = if r == c { 1.0 } else { 0.0 } - n[r] * n[c];
                    -a * (un * p + n[r] * up[c])
                })
            });
            jac.add_pair_stiffness(4 * e, &block);
        }
    }

    /// ∂f/∂k_d of each selected spring along n̄: ∂f_i/∂k_d = −(n̄·u)n̄ = −∂f_j/∂k_d.
    pub(crate) fn add_damping_derivatives<const D: usize>(
        &self,
        springs: &[HookeanSpring],
        ctx: &EvalContext<'_, D>,
        out: &mut ParameterDerivatives<'_, D>,
    ) {
        for (e, s) in springs.iter().enumerate() {
            if !out.wants(e) {
                continue;
            }
            let n: [f64; D] = self.direction(e);
            let un = dot(&sub(&ctx.v[s.i], &ctx.v[s.j]), &n);
            out.add_pair(e, s.i, s.j, &std::array::from_fn(|r| -un * n[r]));
        }
    }
}
