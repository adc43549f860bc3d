use std::sync::{Mutex, MutexGuard, PoisonError};

use super::math::{dot, identity_plus_outer, norm, sub};
use super::spring_kernel::{PackedSprings, PARALLEL_MIN_SPRINGS};
use super::{
    spring_parameters, EvalContext, Force, ForceError, ForceParameter, ForceProperties, Parallelism,
    ParameterDerivatives,
};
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
/// The damper f_i = −k_d((v_i − v_j)·d̂)d̂ depends on x through d̂; that part of ∂f/∂x,
/// −(k_d/ℓ)[(u·d̂)(I − d̂d̂ᵀ) + d̂uᵀ(I − d̂d̂ᵀ)] with u = v_i − v_j, is not symmetric.
///
/// `Full` (the default) writes it: Newton's Jacobian is exact and its local convergence
/// quadratic. The implicit solver then runs GMRES on the exact system, right-preconditioned
/// by the Cholesky factor of the definite (projected) matrix, which leaves this part out, and
/// reports `LinearSolverKind::Gmres` (LU when GMRES does not converge). Measured with
/// `cargo run --release --example newton_counts` (README, "Newton on damped springs"): on a
/// damped chain at h = 1/30 s 6.8 Newton iterations per step against 47 with `Symmetric`, on
/// a damped 16×16 cloth 8.5 against 92.
///
/// `Symmetric` drops it (Baraff & Witkin 1998 §5.2 do the same), keeping K symmetric so that
/// Cholesky applies directly and the scene stays variational (the line search can use the
/// incremental potential): Newton then converges only **linearly**, at a rate set by the
/// relative velocity of the springs' ends.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DampingJacobian {
    /// Exact ∂f/∂x including the damper's dependence on d̂ (non-symmetric; the default).
    #[default]
    Full,
    /// Symmetric approximation: the damper contributes to D only (linear convergence).
    Symmetric,
}

/// A set of Hookean springs with along-spring damping — the stiff spring of cloth and chains.
///
/// With ℓ = |x_i − x_j| and d̂ = (x_i − x_j)/ℓ:
/// f_i = −k(ℓ − L)d̂ − k_d((v_i − v_j)·d̂)d̂ = −f_j, U = ½k(ℓ − L)², R = ½k_d((v_i − v_j)·d̂)².
/// ∂f_i/∂x_i = −k[d̂d̂ᵀ + (1 − L/ℓ)(I − d̂d̂ᵀ)] (the cross term is negative under compression,
/// ℓ < L, and is clamped to zero when the integrator asks for a definite K);
/// ∂f_i/∂v_i = −k_d d̂d̂ᵀ. Nonlinear in x.
///
/// The force is evaluated by a packed kernel (see `spring_kernel.rs`: structure of arrays,
/// chunked so the square roots and divisions vectorize), on rayon's pool for sets of at least
/// 4 096 springs when the `rayon` feature is on and [`HookeanSprings::with_parallelism`] allows
/// it (the default); the parallel result is bitwise identical to the sequential one.
#[derive(Debug)]
pub struct HookeanSprings {
    springs: Vec<HookeanSpring>,
    damping_jacobian: DampingJacobian,
    parallelism: Parallelism,
    /// Springs from which evaluation goes parallel.
    parallel_min_springs: usize,
    /// The packed copy of `springs` for the force kernel, built on first use after a change.
    packed: Mutex<Option<PackedSprings>>,
}

impl Default for HookeanSprings {
    fn default() -> Self {
        Self {
            springs: Vec::new(),
            damping_jacobian: DampingJacobian::default(),
            parallelism: Parallelism::default(),
            parallel_min_springs: PARALLEL_MIN_SPRINGS,
            packed: Mutex::default(),
        }
    }
}

impl Clone for HookeanSprings {
    fn clone(&self) -> Self {
        Self {
            springs: self.springs.clone(),
            damping_jacobian: self.damping_jacobian,
            parallelism: self.parallelism,
            parallel_min_springs: self.parallel_min_springs,
            packed: Mutex::default(),
        }
    }
}

impl PartialEq for HookeanSprings {
    fn eq(&self, other: &Self) -> bool {
        self.springs == other.springs
            && self.damping_jacobian == other.damping_jacobian
            && self.parallelism == other.parallelism
            && self.parallel_min_springs == other.parallel_min_springs
    }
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
        *self.packed.get_mut().unwrap_or_else(PoisonError::into_inner) = None;
        self.springs.push(spring);
        self.springs.len() - 1
    }

    /// Whether the force evaluation may run on rayon's pool (default [`Parallelism::Rayon`]
    /// with the `rayon` feature: it does for sets of at least 4 096 springs when the pool has
    /// more than one thread). The result is the same bitwise either way.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// Sets the number of springs from which a [`Parallelism::Rayon`] set is evaluated on
    /// rayon's pool (default 4 096, measured on 2 cores: below it a join costs more than it
    /// saves; see `cargo bench --bench step -- parallel`).
    pub fn with_parallel_threshold(mut self, min_springs: usize) -> Self {
        self.parallel_min_springs = min_springs;
        self
    }

    /// The packed springs for a system of `n` particles, (re)built when the springs, the
    /// particle count or the pool changed since the last evaluation.
    fn packed(&self, n: usize) -> MutexGuard<'_, Option<PackedSprings>> {
        let parallel = self.parallelism == Parallelism::Rayon && self.springs.len() >= self.parallel_min_springs;
        let blocks = if parallel { pool_threads() } else { 1 };
        let mut guard = self.packed.lock().unwrap_or_else(PoisonError::into_inner);
        if !guard.as_ref().is_some_and(|p| p.fits(n, blocks)) {
            *guard = PackedSprings::new(&self.springs, n, blocks);
        }
        guard
    }

    fn add_packed<const D: usize>(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]], f_nc: Option<&mut [[f64; D]]>) {
        let guard = self.packed(ctx.x.len());
        match guard.as_ref() {
            Some(packed) => packed.add_forces(ctx, f, f_nc, self.parallelism == Parallelism::Rayon),
            None => add_unpacked(&self.springs, ctx, f, f_nc),
        }
    }

    /// Chooses how the damper's x-dependence enters K (default [`DampingJacobian::Full`]).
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
        *self.packed.get_mut().unwrap_or_else(PoisonError::into_inner) = None;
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
        self.add_packed(ctx, f, None);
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
        self.add_packed(ctx, f, Some(f_nc));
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
        self.write_jacobian(ctx, jac, self.damping_jacobian == DampingJacobian::Full);
    }

    /// The damper's dependence on d̂ included, whatever [`DampingJacobian`] says.
    fn add_exact_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        self.write_jacobian(ctx, jac, true);
    }

    fn parameters(&self) -> Vec<ForceParameter> {
        spring_parameters::families(self.springs.len())
    }

    fn parameter(&self, kind: usize, index: usize) -> Option<f64> {
        spring_parameters::get(self.springs.get(index)?, kind)
    }

    fn set_parameter(&mut self, kind: usize, index: usize, value: f64) -> Result<(), ForceError> {
        let spring = self.springs_mut().get_mut(index);
        spring_parameters::set(spring, kind, index, value)
    }

    fn add_parameter_derivatives(&self, kind: usize, ctx: &EvalContext<'_, D>, out: &mut ParameterDerivatives<'_, D>) {
        spring_parameters::add_derivatives(&self.springs, kind, ctx, out);
    }

    /// Liu et al. 2013's constant matrix: each spring as k·(A_i A_iᵀ ⊗ I) (and its damper as
    /// k_d·(A_i A_iᵀ ⊗ I)), A_i the spring's incidence vector — the Hessian of ½k‖d − d*‖² for
    /// a target d* of length L, independent of the rest length and of the direction. Since
    /// −∂f/∂x = k[(L/ℓ)·n̂n̂ᵀ + (1 − L/ℓ)·I] ⪯ k·I on stretched springs and k_d·n̂n̂ᵀ ⪯ k_d·I,
    /// the matrix bounds the stretched system matrix from above.
    fn add_constant_jacobian(&self, jac: &mut JacobianWriter<'_, D>) -> bool {
        let want_d = jac.wants_damping();
        let n = [0.0; D];
        for (e, s) in self.springs.iter().enumerate() {
            let d_iso = if want_d { -s.damping } else { 0.0 };
            jac.add_pair_central(4 * e, &n, (-s.stiffness, 0.0), (d_iso, 0.0));
        }
        true
    }

    fn remap_particles(&mut self, new_index: &[Option<usize>]) {
        *self.packed.get_mut().unwrap_or_else(PoisonError::into_inner) = None;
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

impl HookeanSprings {
    /// K (and D) into `jac`; `full_damping` includes the damper's non-symmetric ∂f/∂x.
    fn write_jacobian<const D: usize>(
        &self,
        ctx: &EvalContext<'_, D>,
        jac: &mut JacobianWriter<'_, D>,
        full_damping: bool,
    ) {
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
            // The definite (projected) Jacobian leaves the damper's non-symmetric part out: it
            // is the symmetric preconditioner of the exact Newton system (Krylov mode).
            if s.damping == 0.0 || !full_damping || project {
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

/// The force of `springs` without the packed copy (for more than 2³² particles), term for
/// term the packed kernel's.
fn add_unpacked<const D: usize>(
    springs: &[HookeanSpring],
    ctx: &EvalContext<'_, D>,
    f: &mut [[f64; D]],
    mut f_nc: Option<&mut [[f64; D]]>,
) {
    for s in springs {
        let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
        let l2 = dot(&d, &d);
        if l2 == 0.0 {
            continue;
        }
        let u = sub(&ctx.v[s.i], &ctx.v[s.j]);
        let ud = dot(&u, &d);
        let l = l2.sqrt();
        let inv = 1.0 / l;
        let scale = (s.stiffness * (l - s.rest_length) + s.damping * ud * inv) * inv;
        for r in 0..D {
            f[s.i][r] -= scale * d[r];
            f[s.j][r] += scale * d[r];
        }
        if let Some(nc) = f_nc.as_deref_mut() {
            let scale_nc = s.damping * ud * inv * inv;
            for r in 0..D {
                nc[s.i][r] -= scale_nc * d[r];
                nc[s.j][r] += scale_nc * d[r];
            }
        }
    }
}

/// Threads of rayon's pool (1 without the `rayon` feature).
fn pool_threads() -> usize {
    #[cfg(feature = "rayon")]
    return rayon::current_num_threads();
    #[cfg(not(feature = "rayon"))]
    1
}
