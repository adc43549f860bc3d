use super::math::{dot, identity_plus_outer, norm, sub};
use super::{EvalContext, Force, ForceError, ForceProperties};
use crate::assembly::{BlockDeclarer, JacobianWriter};

/// One Hookean spring between particles `i` and `j`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HookeanSpring {
    /// First endpoint.
    pub i: usize,
    /// Second endpoint.
    pub j: usize,
    /// Stiffness k in N/m.
    pub stiffness: f64,
    /// Rest length L in m.
    pub rest_length: f64,
    /// Along-spring damping coefficient k_d in N·s/m.
    pub damping: f64,
}

/// How much of the damping force's Jacobian goes into K.
///
/// The damper f_i = −k_d((v_i − v_j)·d̂)d̂ depends on x through d̂; that part of ∂f/∂x is not
/// symmetric. `Full` writes it (exact Newton, needs an LU solve); `Symmetric` drops it
/// (Baraff & Witkin 1998 §5.2 do the same), keeping K symmetric so Cholesky applies: Newton
/// then converges linearly at a rate set by the relative velocity, not quadratically.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DampingJacobian {
    /// Exact ∂f/∂x including the damper's dependence on d̂ (non-symmetric).
    Full,
    /// Symmetric approximation: the damper contributes to D only.
    #[default]
    Symmetric,
}

/// A set of Hookean springs with along-spring damping — the stiff spring of cloth and chains.
///
/// With ℓ = |x_i − x_j| and d̂ = (x_i − x_j)/ℓ:
/// f_i = −k(ℓ − L)d̂ − k_d((v_i − v_j)·d̂)d̂ = −f_j, U = ½k(ℓ − L)², R = ½k_d((v_i − v_j)·d̂)².
/// ∂f_i/∂x_i = −k[d̂d̂ᵀ + (1 − L/ℓ)(I − d̂d̂ᵀ)] (the cross term is negative under compression,
/// ℓ < L, and is clamped to zero when the integrator asks for a definite K);
/// ∂f_i/∂v_i = −k_d d̂d̂ᵀ. Nonlinear in x.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HookeanSprings {
    springs: Vec<HookeanSpring>,
    damping_jacobian: DampingJacobian,
}

impl HookeanSprings {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// A set from a list of springs.
    pub fn from_springs(springs: Vec<HookeanSpring>) -> Self {
        Self { springs, ..Self::default() }
    }

    /// Adds a spring; returns its index.
    pub fn add(&mut self, spring: HookeanSpring) -> usize {
        self.springs.push(spring);
        self.springs.len() - 1
    }

    /// Chooses how the damper's x-dependence enters K (default [`DampingJacobian::Symmetric`]).
    pub fn with_damping_jacobian(mut self, mode: DampingJacobian) -> Self {
        self.damping_jacobian = mode;
        self
    }

    /// The springs.
    pub fn springs(&self) -> &[HookeanSpring] {
        &self.springs
    }

    /// Mutable springs (stiffness, damping and rest length may change between steps; endpoint
    /// changes need a pattern rebuild through the system).
    pub fn springs_mut(&mut self) -> &mut [HookeanSpring] {
        &mut self.springs
    }

    fn has_damping(&self) -> bool {
        self.springs.iter().any(|s| s.damping != 0.0)
    }
}

impl<const D: usize> Force<D> for HookeanSprings {
    fn name(&self) -> &str {
        "hookean springs"
    }

    fn properties(&self) -> ForceProperties {
        let damped = self.has_damping();
        ForceProperties {
            velocity_dependent: damped,
            time_dependent: false,
            linear: false,
            conservative: !damped,
            symmetric_jacobian: !(damped && self.damping_jacobian == DampingJacobian::Full),
            has_jacobian: true,
        }
    }

    fn validate(&self, n: usize) -> Result<(), ForceError> {
        let name = "hookean springs";
        for (e, s) in self.springs.iter().enumerate() {
            ForceError::check_particle(name, e, s.i, n)?;
            ForceError::check_particle(name, e, s.j, n)?;
            if s.i == s.j {
                return Err(ForceError::SelfInteraction { force: name.into(), element: e, particle: s.i });
            }
            ForceError::check(name, e, "stiffness", s.stiffness, s.stiffness >= 0.0, ">= 0")?;
            ForceError::check(name, e, "rest_length", s.rest_length, s.rest_length >= 0.0, ">= 0")?;
            ForceError::check(name, e, "damping", s.damping, s.damping >= 0.0, ">= 0")?;
        }
        Ok(())
    }

    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        for s in &self.springs {
            let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
            let l = norm(&d);
            if l == 0.0 {
                // Coincident endpoints: the direction is undefined and the force is taken as 0.
                continue;
            }
            let u = sub(&ctx.v[s.i], &ctx.v[s.j]);
            let mag = s.stiffness * (l - s.rest_length) + s.damping * dot(&u, &d) / l;
            let scale = mag / l;
            for r in 0..D {
                f[s.i][r] -= scale * d[r];
                f[s.j][r] += scale * d[r];
            }
        }
    }

    fn potential_energy(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        Some(spring_energy(&self.springs, ctx))
    }

    fn add_nonconservative_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        for s in self.springs.iter().filter(|s| s.damping != 0.0) {
            let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
            let l2 = dot(&d, &d);
            if l2 == 0.0 {
                continue;
            }
            let u = sub(&ctx.v[s.i], &ctx.v[s.j]);
            let scale = s.damping * dot(&u, &d) / l2;
            for r in 0..D {
                f[s.i][r] -= scale * d[r];
                f[s.j][r] += scale * d[r];
            }
        }
    }

    fn add_force_and_nonconservative(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]], f_nc: &mut [[f64; D]]) {
        for s in &self.springs {
            let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
            let l2 = dot(&d, &d);
            let l = l2.sqrt();
            if l == 0.0 {
                continue;
            }
            let u = sub(&ctx.v[s.i], &ctx.v[s.j]);
            let ud = dot(&u, &d);
            // Term for term what `add_force` and `add_nonconservative_force` compute.
            let scale = (s.stiffness * (l - s.rest_length) + s.damping * ud / l) / l;
            for r in 0..D {
                f[s.i][r] -= scale * d[r];
                f[s.j][r] += scale * d[r];
            }
            if s.damping != 0.0 {
                let scale_nc = s.damping * ud / l2;
                for r in 0..D {
                    f_nc[s.i][r] -= scale_nc * d[r];
                    f_nc[s.j][r] += scale_nc * d[r];
                }
            }
        }
    }

    fn has_rayleigh_dissipation(&self) -> bool {
        true
    }

    fn rayleigh_dissipation(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        let mut r = 0.0;
        for s in &self.springs {
            let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
            let l = norm(&d);
            if l > 0.0 {
                let u = sub(&ctx.v[s.i], &ctx.v[s.j]);
                r += 0.5 * s.damping * (dot(&u, &d) / l).powi(2);
            }
        }
        Some(r)
    }

    fn declare_jacobian(&self, blocks: &mut BlockDeclarer) {
        for s in &self.springs {
            blocks.pair(s.i, s.j);
        }
    }

    fn add_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        let project = jac.project_definite();
        let want_d = jac.wants_damping();
        for (e, s) in self.springs.iter().enumerate() {
            let first = 4 * e;
            let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
            let l = norm(&d);
            if l == 0.0 {
                continue;
            }
            let inv_l = 1.0 / l;
            let n: [f64; D] = std::array::from_fn(|r| d[r] * inv_l);
            let mut cross = 1.0 - s.rest_length * inv_l;
            if project && cross < 0.0 {
                cross = 0.0;
            }
            // K = −k[(1 − c)·n̂n̂ᵀ + c·I] with c = 1 − L/ℓ; D = −k_d·n̂n̂ᵀ.
            let k_part = (-s.stiffness * cross, -s.stiffness * (1.0 - cross));
            let d_part = (0.0, if want_d { -s.damping } else { 0.0 });
            if s.damping == 0.0 || self.damping_jacobian == DampingJacobian::Symmetric {
                jac.add_pair_central(first, &n, k_part, d_part);
                continue;
            }
            // ∂/∂x_i of −k_d(u·n̂)n̂ = −(k_d/ℓ)[(u·n̂)(I − n̂n̂ᵀ) + n̂ uᵀ(I − n̂n̂ᵀ)]: not central.
            let mut kii = identity_plus_outer(k_part.0, k_part.1, &n, &n);
            let u = sub(&ctx.v[s.i], &ctx.v[s.j]);
            let un = dot(&u, &n);
            let up: [f64; D] = std::array::from_fn(|c| u[c] - un * n[c]);
            let a = s.damping * inv_l;
            for (r, row) in kii.iter_mut().enumerate() {
                for (c, e) in row.iter_mut().enumerate() {
                    let p = if r == c { 1.0 } else { 0.0 } - n[r] * n[c];
                    *e -= a * (un * p + n[r] * up[c]);
                }
            }
            let dii = want_d.then(|| identity_plus_outer(0.0, -s.damping, &n, &n));
            jac.add_pair(first, &kii, dii.as_ref());
        }
    }

    fn remap_particles(&mut self, new_index: &[Option<usize>]) {
        self.springs.retain_mut(|s| match (new_index[s.i], new_index[s.j]) {
            (Some(i), Some(j)) => {
                s.i = i;
                s.j = j;
                true
            }
            _ => false,
        });
    }
}

fn spring_energy<const D: usize>(springs: &[HookeanSpring], ctx: &EvalContext<'_, D>) -> f64 {
    springs
        .iter()
        .map(|s| {
            let l = norm(&sub(&ctx.x[s.i], &ctx.x[s.j]));
            0.5 * s.stiffness * (l - s.rest_length).powi(2)
        })
        .sum()
}
