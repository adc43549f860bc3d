use std::sync::{Mutex, MutexGuard, PoisonError};

use super::frozen_dashpot::FrozenDirections;
use super::math::{dot, identity_plus_outer, norm, sub};
use super::spring_kernel::{PackedSprings, PARALLEL_MIN_SPRINGS};
use super::tension_reference::TensionReference;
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
/// `Frozen` (the default since session 6; see its variant) takes the damper's direction at a reference point
/// of the step while a fixed-step implicit scheme solves it, so that no such part exists there:
/// the Jacobian is exact *and* symmetric, Cholesky (LDLᵀ when indefinite) solves it, Newton
/// converges quadratically and the line search minimizes the exact incremental potential.
/// Measured with `cargo run --release --example newton_counts -- all frozen,gmres`
/// (docs/newton-counts.txt, README "Newton on damped springs"), backward Euler over 1 s: the
/// damped chain 6.40 / 4.67 / 3.19 Newton iterations per step at h = 0.1 / 1/30 / 0.01
/// against 9.70 / 5.53 / 3.60 with `Full`; the damped 16×16 cloth 5.73 against 8.10 (0.32 s
/// against 0.98 s), the 32×32 one 9.50 against 17.87 (3.9 s against 14.4 s). Outside those
/// solves (explicit and error-controlled schemes) it is `Full`; [`crate::gradient`]
/// differentiates the frozen step (with the dependence of the frozen direction on the previous
/// states, [`Force::add_damping_reference_jacobian`]).
///
/// `Full` (the default until session 5) writes it: Newton's Jacobian is exact and its local convergence
/// quadratic. The implicit solver then runs GMRES on the exact system, right-preconditioned
/// by the Cholesky factor of its symmetric part, and reports `LinearSolverKind::Gmres` (LU when
/// GMRES does not converge): 10–15 GMRES iterations per Newton iteration, and a line search on
/// an incremental potential whose gradient is not the residual.
///
/// `Symmetric` drops it (Baraff & Witkin 1998 §5.2 do the same), keeping K symmetric so that
/// Cholesky applies directly and the scene stays variational (the line search can use the
/// incremental potential): Newton then converges only **linearly**, at a rate set by the
/// relative velocity of the springs' ends.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DampingJacobian {
    /// Exact ∂f/∂x including the damper's dependence on d̂ (non-symmetric) in every step;
    /// fixed implicit steps then solve with GMRES (see above).
    Full,
    /// Symmetric approximation: the damper contributes to D only (linear convergence).
    Symmetric,
    /// The frozen dashpot (the default): while a fixed-step implicit scheme solves its step, the damper's
    /// direction is taken at a reference position x̄ of that step,
    /// f_i = −k(ℓ − L)d̂ − k_d(d̂(x̄)·(v_i − v_j))d̂(x̄), so the damper is linear in v and
    /// independent of x: ∂f_d/∂x = 0, ∂f_d/∂v = −k_d d̂(x̄)d̂(x̄)ᵀ (symmetric, negative
    /// semi-definite), R = ½k_d(d̂(x̄)·(v_i − v_j))² does not depend on x. The step is then the
    /// minimization of the incremental potential with an exact, symmetric Hessian (Cholesky,
    /// LDLᵀ when indefinite; quadratic Newton; a line search whose merit's gradient is the
    /// residual). The schemes set x̄ ([`crate::force::Force::freeze_damping_direction`]) so that
    /// the direction error d̂(x̄) − d̂(x_eval) is O(h) for first-order schemes and O(h²) for
    /// second-order ones, which keeps each scheme's order: backward Euler and linearized
    /// backward Euler x̄ = x_n; BDF2 x̄ = x_n + ω(x_n − x_{n−1}) (= 2x_n − x_{n−1} at constant
    /// step); implicit midpoint x̄ = x_n + (h/2)v_n (which costs it its exact symmetry and
    /// symplecticity when damped). It is the damper of Baraff & Witkin's linearized step
    /// (*Large steps in cloth simulation*, SIGGRAPH 1998, §2.3 and §5.2) made a force: their
    /// step evaluates D = −k_d d̂d̂ᵀ at the start of the step and drops the damper's
    /// x-derivative, which is exactly the Jacobian of this frozen force; here the force is
    /// frozen too, so that Newton's Jacobian is exact for it.
    ///
    /// Everywhere else — explicit and error-controlled schemes, the energy ledger between
    /// steps, `Force::add_force` outside a step — the force and its Jacobian are exactly
    /// [`DampingJacobian::Full`]'s.
    ///
    /// The default since session 6: [`crate::gradient`] differentiates the frozen step the
    /// schemes take (x̄'s dependence on the previous states included, through
    /// [`Force::add_damping_reference_jacobian`]), so `stiff fit` on frames recorded by
    /// `stiff run` fits the model that made them (the CLI's chain fit recovers k_d = 2 within
    /// 1 %; with session 5's exact-direction gradients it gave 1.26). A scheme's
    /// `with_frozen_damping(false)` turns the freezing off (and
    /// `GradientRun::with_frozen_damping(false)` differentiates that trajectory).
    #[default]
    Frozen,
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
    /// The damper's directions while a step freezes them ([`DampingJacobian::Frozen`]).
    frozen: FrozenDirections,
    /// The geometric stiffness's reference directions while a solve linearizes the tension.
    tension: TensionReference,
}

impl Default for HookeanSprings {
    fn default() -> Self {
        Self {
            springs: Vec::new(),
            damping_jacobian: DampingJacobian::default(),
            parallelism: Parallelism::default(),
            parallel_min_springs: PARALLEL_MIN_SPRINGS,
            packed: Mutex::default(),
            frozen: FrozenDirections::default(),
            tension: TensionReference::default(),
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
            frozen: self.frozen.clone(),
            tension: self.tension.clone(),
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
        self.tension.clear();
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
        if self.frozen.active() {
            return self.frozen.add_forces(&self.springs, ctx, f, f_nc);
        }
        let guard = self.packed(ctx.x.len());
        match guard.as_ref() {
            Some(packed) => packed.add_forces(ctx, f, f_nc, self.parallelism == Parallelism::Rayon),
            None => add_unpacked(&self.springs, ctx, f, f_nc),
        }
    }

    /// Chooses how the damper's x-dependence enters K (default [`DampingJacobian::Frozen`]).
    /// Unfreezes the directions.
    pub fn with_damping_jacobian(mut self, mode: DampingJacobian) -> Self {
        self.damping_jacobian = mode;
        self.frozen.thaw();
        self
    }

    /// How the damper's x-dependence enters K.
    pub fn damping_jacobian(&self) -> DampingJacobian {
        self.damping_jacobian
    }

    /// True while the damper's directions are frozen at a step's reference point
    /// ([`DampingJacobian::Frozen`]).
    pub fn damping_frozen(&self) -> bool {
        self.frozen.active()
    }

    /// The springs.
    pub fn springs(&self) -> &[HookeanSpring] {
        &self.springs
    }

    /// Mutable springs (stiffness, damping and rest length may change between steps; endpoint
    /// changes need a pattern rebuild through the system).
    pub fn springs_mut(&mut self) -> &mut [HookeanSpring] {
        *self.packed.get_mut().unwrap_or_else(PoisonError::into_inner) = None;
        self.frozen.thaw();
        self.tension.clear();
        &mut self.springs
    }

    fn has_damping(&self) -> bool {
        self.springs.iter().any(|s| s.damping != 0.0)
    }

    /// Whether the damper's Jacobian as [`Force::add_jacobian`] writes it is symmetric.
    fn exact_damper_symmetric(&self) -> bool {
        match self.damping_jacobian {
            DampingJacobian::Full => false,
            DampingJacobian::Symmetric => true,
            DampingJacobian::Frozen => self.frozen.active(),
        }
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
            symmetric_jacobian: !damped || self.exact_damper_symmetric(),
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
        if self.frozen.active() {
            return self.frozen.add_dampers(&self.springs, ctx, f);
        }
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
        if self.frozen.active() {
            return Some(self.frozen.dissipation(&self.springs, ctx));
        }
        let mut r = 0.0;
        // An undamped spring adds exactly 0 (the sum is unchanged bit for bit); skipping it
        // saves a square root per spring of an undamped cloth in every line-search trial.
        for s in self.springs.iter().filter(|s| s.damping != 0.0) {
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
        self.write_jacobian(ctx, jac, self.damping_jacobian != DampingJacobian::Symmetric, false);
    }

    /// The damper's dependence on d̂ included, whatever [`DampingJacobian`] says (none while
    /// the directions are frozen: the frozen force does not have it).
    fn add_exact_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        self.write_jacobian(ctx, jac, true, true);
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

    /// While frozen, ∂f/∂k_d is taken along the frozen direction (the force the step solved).
    fn add_parameter_derivatives(&self, kind: usize, ctx: &EvalContext<'_, D>, out: &mut ParameterDerivatives<'_, D>) {
        if kind == 1 && self.frozen.active() {
            return self.frozen.add_damping_derivatives(&self.springs, ctx, out);
        }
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
        self.frozen.thaw();
        self.tension.clear();
        self.springs.retain_mut(|s| match (new_index[s.i], new_index[s.j]) {
            (Some(i), Some(j)) => {
                s.i = i;
                s.j = j;
                true
            }
            _ => false,
        });
    }

    /// Damped springs with [`DampingJacobian::Symmetric`] drop the damper's x-derivative.
    fn approximates_jacobian(&self) -> bool {
        self.damping_jacobian == DampingJacobian::Symmetric && self.has_damping()
    }

    /// With [`DampingJacobian::Frozen`] and some damping, freezes the damper's directions at
    /// `x_ref` (or thaws them, `None`) and returns true; otherwise does nothing.
    fn freeze_damping_direction(&mut self, x_ref: Option<&[[f64; D]]>) -> bool {
        if self.damping_jacobian != DampingJacobian::Frozen {
            return false;
        }
        match x_ref {
            None => {
                let was = self.frozen.active();
                self.frozen.thaw();
                was
            }
            Some(_) if !self.has_damping() => false,
            Some(x) => {
                self.frozen.freeze(&self.springs, x);
                true
            }
        }
    }

    /// The geometric term of [`Force::add_jacobian`] takes the tension linearized from `x_ref`,
    /// k(n̄·d − L) with n̄ the direction there (`tension_reference.rs`), or the current one.
    fn set_tension_reference(&mut self, x_ref: Option<&[[f64; D]]>) -> bool {
        match x_ref {
            Some(x) => self.tension.set(&self.springs, x),
            None => self.tension.clear(),
        }
        true
    }

    /// ∂f/∂x̄ of the frozen dampers, −(k_d/ℓ̄)[(u·n̄)(I − n̄n̄ᵀ) + n̄uᵀ(I − n̄n̄ᵀ)] per spring;
    /// nothing when not frozen.
    fn add_damping_reference_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) -> bool {
        if !self.frozen.active() {
            return false;
        }
        self.frozen.add_reference_jacobian(&self.springs, ctx, jac);
        true
    }
}

impl HookeanSprings {
    /// K (and D) into `jac`; `full_damping` includes the damper's non-symmetric ∂f/∂x;
    /// `exact_tension` ignores a held tension reference.
    fn write_jacobian<const D: usize>(
        &self,
        ctx: &EvalContext<'_, D>,
        jac: &mut JacobianWriter<'_, D>,
        full_damping: bool,
        exact_tension: bool,
    ) {
        let project = jac.project_definite();
        let want_d = jac.wants_damping();
        let frozen = self.frozen.active();
        for (e, s) in self.springs.iter().enumerate() {
            let first = 4 * e;
            let d = sub(&ctx.x[s.i], &ctx.x[s.j]);
            let l = norm(&d);
            if l == 0.0 {
                if frozen {
                    // The frozen damper acts whatever the current length; the elastic force is 0.
                    self.frozen.add_pair(e, s, first, &[[0.0; D]; D], jac);
                }
                continue;
            }
            let inv_l = 1.0 / l;
            let n: [f64; D] = std::array::from_fn(|r| d[r] * inv_l);
            let mut cross =
                if exact_tension { 1.0 - s.rest_length * inv_l } else { self.tension.cross(e, s, &d, inv_l) };
            if project && cross < 0.0 {
                cross = 0.0;
            }
            // K = −k[(1 − c)·n̂n̂ᵀ + c·I] with c = 1 − L/ℓ; D = −k_d·n̂n̂ᵀ.
            let k_part = (-s.stiffness * cross, -s.stiffness * (1.0 - cross));
            if frozen {
                // Elastic K along the current direction, D = −k_d n̄n̄ᵀ along the frozen one.
                let kii = identity_plus_outer(k_part.0, k_part.1, &n, &n);
                self.frozen.add_pair(e, s, first, &kii, jac);
                continue;
            }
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
