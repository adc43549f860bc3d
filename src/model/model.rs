use std::sync::Arc;

use super::topology::Topology;
use crate::assembly::JacobianPattern;
use crate::force::{EvalContext, Force};
use crate::ode::SecondOrderSystem;
use crate::state::{as_points, as_points_mut, DofMap, ParticleKind, Trajectory};

/// What the scene as a whole depends on; integrators read it to skip work.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneProperties {
    /// Some force depends on v, so D = ∂f/∂v must be assembled.
    pub velocity_dependent: bool,
    /// Some force depends on t, or a kinematic particle moves.
    pub time_dependent: bool,
    /// Every force is affine in (x, v) with constant K and D. Time may still move the
    /// right-hand side (an oscillating anchor, a gust, a kinematic particle), not the Jacobian.
    pub linear: bool,
    /// Every force is −∇U plus a Rayleigh damper, so implicit steps minimise an energy.
    pub variational: bool,
    /// K and D are symmetric.
    pub symmetric: bool,
    /// Every force writes its exact Jacobian: none is treated explicitly inside Newton (a force
    /// without [`crate::force::Force::add_jacobian`]) and none approximates it
    /// ([`crate::force::Force::approximates_jacobian`]).
    pub exact_jacobian: bool,
    /// At least one particle is kinematic.
    pub has_kinematic: bool,
}

/// The dynamics of a particle system: masses, particle kinds, forces and the Jacobian pattern.
///
/// Kept apart from the [`crate::state::State`] so that integrators borrow the model and the
/// state at once. Vectors are flat over all particles (`D·n`); the Jacobian is over free DOFs.
pub struct Model<const D: usize> {
    pub(super) masses: Vec<f64>,
    pub(super) kinds: Vec<ParticleKind<D>>,
    pub(super) forces: Vec<Box<dyn Force<D>>>,
    n_kinematic: usize,
    pub(super) topo: Topology<D>,
    pub(super) properties: SceneProperties,
    /// Forces were handed out mutably since `properties` was computed.
    properties_stale: bool,
    /// Some force's damper direction is frozen ([`Model::freeze_damping_directions`]).
    dampers_frozen: bool,
    /// Every force is conservative and no particle is kinematic: the ledger's powers are zero
    /// at every state (see [`Model::power_is_zero`]).
    pub(super) power_free: bool,
    pub(super) x_eff: Vec<f64>,
    pub(super) v_eff: Vec<f64>,
    pub(super) buf_total: Vec<f64>,
    pub(super) buf_dissipative: Vec<f64>,
    pub(super) buf_external: Vec<f64>,
    /// 1/m of each free particle's coordinates (`D·n`), 0 for held ones: a = f/m as one flat,
    /// vectorizable product, the held particles then zeroed from `held`.
    inv_mass: Vec<f64>,
    /// Pinned and kinematic particles, in index order.
    held: Vec<usize>,
    /// a(t, x, v) handed over by [`Model::prime_accelerations`] for the evaluation keyed by
    /// `primed_key` = (t's bits, address of x, address of v); consumed by the next evaluation.
    pub(super) primed: Vec<f64>,
    primed_key: Option<(u64, usize, usize)>,
    pub(super) force_evaluations: u64,
    /// First free particle whose acceleration came out non-finite since the last
    /// [`Model::take_non_finite_force`]: the origin of a NaN, before integrator stages spread it.
    pub(super) non_finite_force: Option<usize>,
}

impl<const D: usize> Default for Model<D> {
    fn default() -> Self {
        let mut m = Self {
            masses: Vec::new(),
            kinds: Vec::new(),
            forces: Vec::new(),
            n_kinematic: 0,
            topo: Topology::default(),
            properties: SceneProperties::default(),
            properties_stale: false,
            dampers_frozen: false,
            power_free: true,
            x_eff: Vec::new(),
            v_eff: Vec::new(),
            buf_total: Vec::new(),
            buf_dissipative: Vec::new(),
            buf_external: Vec::new(),
            inv_mass: Vec::new(),
            held: Vec::new(),
            primed: Vec::new(),
            primed_key: None,
            force_evaluations: 0,
            non_finite_force: None,
        };
        m.update_properties();
        m
    }
}

/// Builds the evaluation context, substituting kinematic particles' prescribed motion at `t`.
#[allow(clippy::too_many_arguments)]
pub(super) fn context<'a, const D: usize>(
    kinds: &[ParticleKind<D>],
    masses: &'a [f64],
    has_kinematic: bool,
    x_eff: &'a mut Vec<f64>,
    v_eff: &'a mut Vec<f64>,
    t: f64,
    x: &'a [f64],
    v: &'a [f64],
) -> EvalContext<'a, D> {
    if !has_kinematic {
        return EvalContext { t, x: as_points(x), v: as_points(v), masses };
    }
    x_eff.clear();
    x_eff.extend_from_slice(x);
    v_eff.clear();
    v_eff.extend_from_slice(v);
    let (xe, ve) = (as_points_mut::<D>(x_eff), as_points_mut::<D>(v_eff));
    for (p, kind) in kinds.iter().enumerate() {
        if let ParticleKind::Kinematic(path) = kind {
            xe[p] = path.position(t);
            ve[p] = path.velocity(t);
        }
    }
    EvalContext { t, x: as_points(x_eff), v: as_points(v_eff), masses }
}

/// The evaluation context of a model at (t, x, v) (kinematic particles on their paths).
macro_rules! ctx {
    ($self:ident, $t:expr, $x:expr, $v:expr) => {
        context(
            &$self.kinds,
            &$self.masses,
            $self.properties.has_kinematic,
            &mut $self.x_eff,
            &mut $self.v_eff,
            $t,
            $x,
            $v,
        )
    };
}
pub(super) use ctx;

impl<const D: usize> Model<D> {
    /// Number of particles.
    pub fn n_particles(&self) -> usize {
        self.masses.len()
    }

    /// Per-particle masses.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Per-particle kinds.
    pub fn kinds(&self) -> &[ParticleKind<D>] {
        &self.kinds
    }

    /// The forces, in the order they were added.
    pub fn forces(&self) -> &[Box<dyn Force<D>>] {
        &self.forces
    }

    /// Map from particles to free DOFs: coupled particles first, then the uncoupled ones
    /// (see [`DofMap`]). Exact after every change except [`crate::system::ParticleSystem::forces_mut`],
    /// whose effect on the order is applied by the next [`Model::pattern`] or
    /// [`Model::refresh_dofs`] (done by every [`crate::system::ParticleSystem::step`]).
    pub fn dofs(&self) -> &DofMap {
        self.topo.dofs()
    }

    /// What the scene depends on. Exact after every change except
    /// [`crate::system::ParticleSystem::forces_mut`], whose edits are applied by the next
    /// [`Model::refresh_dofs`] (done by every [`crate::system::ParticleSystem::step`]) or
    /// [`Model::pattern`].
    pub fn properties(&self) -> SceneProperties {
        self.properties
    }

    /// Increases whenever particles, kinds, masses or forces change. Everything sized or indexed
    /// by particles or free DOFs (state-length buffers, cached accelerations, multistep history,
    /// the DOF order, a factorization of M − a·h·D − b·h²·K over the *whole* pattern) must be
    /// re-derived when it moves.
    pub fn topology_version(&self) -> u64 {
        self.topo.topology_version()
    }

    /// Version of the coupled prefix of the Jacobian pattern (its dimension, column offsets and
    /// row indices; see [`JacobianPattern`]). It moves only when the block structure the forces
    /// declare changes — a spring attached to a new particle, a particle with springs removed —
    /// and not when uncoupled particles are emitted or removed.
    ///
    /// **Implicit integrators key the symbolic factorization of the coupled prefix on this
    /// counter** (and solve the diagonal tail with [`JacobianPattern::solve_tail`]); buffers
    /// sized by the number of DOFs follow [`Model::topology_version`]. Refreshes the pattern.
    pub fn jacobian_topology_version(&mut self) -> u64 {
        self.topo.jacobian_version(&self.forces, &self.kinds)
    }

    /// How many times the Jacobian pattern's coupled prefix has been built from scratch (sorted
    /// from the forces' declarations).
    pub fn pattern_builds(&self) -> usize {
        self.topo.pattern_builds()
    }

    /// How many times the pattern was brought up to date cheaply, keeping its coupled prefix
    /// (diagonal tail re-laid, force slots re-resolved).
    pub fn pattern_updates(&self) -> usize {
        self.topo.pattern_updates()
    }

    /// The Jacobian pattern over free DOFs, refreshed on first use after a topology change.
    pub fn pattern(&mut self) -> &JacobianPattern<D> {
        self.refresh_properties();
        self.topo.refresh(&self.forces, &self.kinds)
    }

    /// Applies pending force edits to the DOF order and the scene properties (cheap when
    /// nothing is pending).
    pub fn refresh_dofs(&mut self) {
        self.refresh_properties();
        self.topo.refresh_dofs(&self.forces, &self.kinds);
    }

    /// Mass of free DOF `k` (the diagonal of the lumped M over free DOFs).
    #[inline]
    pub fn dof_mass(&self, k: usize) -> f64 {
        self.masses[self.topo.dofs().particle(k / D)]
    }

    pub(crate) fn push_particle(&mut self, mass: f64, kind: ParticleKind<D>) {
        self.n_kinematic += usize::from(matches!(kind, ParticleKind::Kinematic(_)));
        let inv = if kind.is_free() { 1.0 / mass } else { 0.0 };
        if !kind.is_free() {
            self.held.push(self.masses.len());
        }
        self.inv_mass.extend([inv; D]);
        self.masses.push(mass);
        self.kinds.push(kind);
        self.topo.push_particle(&self.kinds);
        self.update_properties();
    }

    pub(crate) fn set_kind(&mut self, p: usize, kind: ParticleKind<D>) {
        self.kinds[p] = kind;
        self.n_kinematic = self.kinds.iter().filter(|k| matches!(k, ParticleKind::Kinematic(_))).count();
        self.topo.set_kind(p, &self.kinds);
        self.update_mass_cache();
        self.update_properties();
    }

    pub(crate) fn set_mass(&mut self, p: usize, mass: f64) {
        self.masses[p] = mass;
        self.update_mass_cache();
        // The pattern does not depend on masses, but cached a = f/m and factorizations of
        // M − a·h·D − b·h²·K do.
        self.topo.masses_changed();
    }

    pub(crate) fn push_force(&mut self, force: Box<dyn Force<D>>) {
        self.forces.push(force);
        self.topo.push_force(&self.forces, &self.kinds);
        self.update_properties();
    }

    pub(crate) fn forces_mut(&mut self) -> &mut [Box<dyn Force<D>>] {
        // Parameters may change, endpoints too: declarations are re-run and checked on next use;
        // so are the scene properties (a replaced force may, e.g., make K non-symmetric).
        self.topo.forces_changed();
        self.properties_stale = true;
        &mut self.forces
    }

    pub(crate) fn retain_particles(&mut self, keep: &[bool]) {
        let mut next = 0;
        let new_index: Vec<Option<usize>> = keep
            .iter()
            .map(|&k| {
                k.then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        let mut i = 0;
        self.masses.retain(|_| (keep[i], i += 1).0);
        let mut i = 0;
        self.kinds.retain(|_| (keep[i], i += 1).0);
        for f in &mut self.forces {
            f.remap_particles(&new_index);
        }
        self.n_kinematic = self.kinds.iter().filter(|k| matches!(k, ParticleKind::Kinematic(_))).count();
        self.topo.retain(&self.forces, &self.kinds);
        self.update_mass_cache();
        self.update_properties();
    }

    /// Recomputes the inverse masses and the list of held particles (O(n), between steps).
    fn update_mass_cache(&mut self) {
        self.inv_mass.clear();
        self.held.clear();
        for (p, (kind, &m)) in self.kinds.iter().zip(&self.masses).enumerate() {
            let inv = if kind.is_free() { 1.0 / m } else { 0.0 };
            self.inv_mass.extend([inv; D]);
            if !kind.is_free() {
                self.held.push(p);
            }
        }
    }

    /// Applies edits made through [`Model::forces_mut`] to the scene properties.
    fn refresh_properties(&mut self) {
        if self.properties_stale {
            self.update_properties();
        }
    }

    /// Freezes the direction of the forces' x-dependent dampers at the reference positions
    /// `x_ref` (flat, `D·n`; kinematic particles are put on their path at `t`), or thaws them
    /// (`None`), through [`Force::freeze_damping_direction`]; the scene properties follow
    /// (a frozen spring damper makes K and D symmetric and the scene variational). Implicit
    /// schemes call it around their Newton solve; O(springs), no allocation once sized.
    /// Returns true when some force froze or thawed.
    pub fn freeze_damping_directions(&mut self, t: f64, x_ref: Option<&[f64]>) -> bool {
        let mut changed = false;
        match x_ref {
            Some(x) => {
                let ctx = ctx!(self, t, x, x);
                for force in &mut self.forces {
                    changed |= force.freeze_damping_direction(Some(ctx.x));
                }
            }
            None => {
                for force in &mut self.forces {
                    changed |= force.freeze_damping_direction(None);
                }
            }
        }
        self.dampers_frozen = x_ref.is_some() && changed;
        if changed {
            self.properties = self.scene_properties();
            // A handed-over acceleration was computed with the other direction.
            self.primed_key = None;
        }
        changed
    }

    /// True while some force's damper direction is frozen by [`Model::freeze_damping_directions`].
    pub fn dampers_frozen(&self) -> bool {
        self.dampers_frozen
    }

    /// Makes the forces' geometric stiffness take its tension linearized from the reference
    /// positions `x_ref` (flat, `D·n`; kinematic particles are put on their path at `t`), or
    /// the tension at the current point again (`None`), through
    /// [`Force::set_tension_reference`]. Only the Jacobians written for the system matrix
    /// change; O(springs), no allocation once sized. Returns true when some force honors it.
    pub fn set_tension_reference(&mut self, t: f64, x_ref: Option<&[f64]>) -> bool {
        let ctx = x_ref.map(|x| ctx!(self, t, x, x));
        let x = ctx.as_ref().map(|c| c.x);
        let mut honored = false;
        for force in &mut self.forces {
            honored |= force.set_tension_reference(x);
        }
        honored
    }

    /// Recomputes the scene properties (O(number of forces)) and sizes the work buffers.
    fn update_properties(&mut self) {
        self.properties = self.scene_properties();
        self.properties_stale = false;
        let n = D * self.masses.len();
        for b in [&mut self.buf_total, &mut self.buf_dissipative, &mut self.buf_external, &mut self.primed] {
            b.resize(n, 0.0);
        }
        self.primed_key = None;
    }

    /// The scene properties from the forces' (and the power-free flag as a side effect).
    fn scene_properties(&mut self) -> SceneProperties {
        let mut p = SceneProperties {
            linear: true,
            variational: true,
            symmetric: true,
            exact_jacobian: true,
            ..SceneProperties::default()
        };
        p.has_kinematic = self.n_kinematic > 0;
        p.time_dependent = p.has_kinematic;
        self.power_free = !p.has_kinematic;
        for f in &self.forces {
            let fp = f.properties();
            self.power_free &= fp.conservative && !fp.velocity_dependent;
            p.velocity_dependent |= fp.velocity_dependent;
            p.time_dependent |= fp.time_dependent;
            p.linear &= fp.linear;
            // A velocity-dependent force is variational only as a Rayleigh damper; any other
            // force only when it is −∇U.
            let potential_or_damper =
                if fp.velocity_dependent { f.has_rayleigh_dissipation() } else { fp.conservative };
            p.variational &= !fp.time_dependent && potential_or_damper && fp.symmetric_jacobian;
            p.symmetric &= fp.symmetric_jacobian;
            p.exact_jacobian &= fp.has_jacobian && !f.approximates_jacobian();
        }
        p
    }

    /// Writes the total force f(x, v, t) on every particle into `f` (flat, `D·n`).
    pub fn eval_forces(&mut self, t: f64, x: &[f64], v: &[f64], f: &mut [f64]) {
        self.force_evaluations += 1;
        f.fill(0.0);
        let ctx = ctx!(self, t, x, v);
        let fp = as_points_mut::<D>(f);
        for force in &self.forces {
            force.add_force(&ctx, fp);
        }
    }

    /// How many times the forces have been evaluated at a state ([`Model::eval_forces`],
    /// [`Model::eval_accelerations`] and the energy ledger's evaluations; an acceleration handed
    /// over by [`crate::system::ParticleSystem::step`] is not an evaluation). A count of work
    /// that does not depend on the machine.
    pub fn force_evaluations(&self) -> u64 {
        self.force_evaluations
    }

    /// Writes accelerations f/m of free particles into `a`, zero for others. The first free
    /// particle with a non-finite acceleration is remembered (see
    /// [`Model::take_non_finite_force`]).
    ///
    /// When the step wrapper has handed over a(t, x, v) for exactly these `t`, `x` and `v`
    /// buffers ([`crate::integrator::Integrator::first_evaluation_at_start`]), it is copied
    /// instead of evaluated, bitwise the same.
    pub fn eval_accelerations(&mut self, t: f64, x: &[f64], v: &[f64], a: &mut [f64]) {
        if let Some(key) = self.primed_key.take() {
            if key == (t.to_bits(), x.as_ptr() as usize, v.as_ptr() as usize) && a.len() == self.primed.len() {
                a.copy_from_slice(&self.primed);
                return;
            }
        }
        self.eval_forces(t, x, v, a);
        self.forces_to_accelerations(a);
    }

    /// Turns forces into accelerations in place: a = f/m for free particles, 0 for held ones;
    /// returns the first free particle whose acceleration is not finite (also remembered for
    /// [`Model::take_non_finite_force`]).
    pub(super) fn forces_to_accelerations(&mut self, a: &mut [f64]) -> Option<usize> {
        // Eight independent lanes, so the product and the NaN/∞ probe (c·0 is NaN exactly when c
        // is not finite) vectorize.
        let mut probe = [0.0f64; 8];
        let (a8, a_rest) = a.as_chunks_mut::<8>();
        let (m8, m_rest) = self.inv_mass.as_chunks::<8>();
        for (ac, mc) in a8.iter_mut().zip(m8) {
            for l in 0..8 {
                ac[l] *= mc[l];
                probe[l] += ac[l] * 0.0;
            }
        }
        for (ac, mc) in a_rest.iter_mut().zip(m_rest) {
            *ac *= mc;
            probe[0] += *ac * 0.0;
        }
        let points = as_points_mut::<D>(a);
        for &p in &self.held {
            points[p] = [0.0; D];
        }
        if probe.iter().sum::<f64>().is_finite() {
            return None;
        }
        // Held particles' forces may be what was not finite (0·∞): look at free ones only.
        let first = points.iter().position(|ap| !ap.iter().all(|c| c.is_finite()))?;
        if self.non_finite_force.is_none() {
            self.non_finite_force = Some(first);
        }
        Some(first)
    }

    /// Hands a(t, x, v), already in the priming buffer, to the next [`Model::eval_accelerations`]
    /// at exactly `t` and these `x`, `v` buffers (any other evaluation first drops it).
    pub(crate) fn prime_accelerations(&mut self, t: f64, x: &[f64], v: &[f64]) {
        self.primed_key = Some((t.to_bits(), x.as_ptr() as usize, v.as_ptr() as usize));
    }

    /// Drops a handed-over acceleration that was not used.
    pub(crate) fn clear_primed(&mut self) {
        self.primed_key = None;
    }

    /// The first free particle whose acceleration was non-finite in an evaluation since the
    /// last call, and forgets it. The step wrapper uses it to name the particle a NaN came from
    /// rather than the first one it spread to.
    pub fn take_non_finite_force(&mut self) -> Option<usize> {
        self.non_finite_force.take()
    }

    /// Σ ½ m_i |v_i|² over free particles.
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        as_points::<D>(v)
            .iter()
            .zip(&self.kinds)
            .zip(&self.masses)
            .filter(|((_, k), _)| k.is_free())
            .map(|((vi, _), &m)| 0.5 * m * vi.iter().map(|c| c * c).sum::<f64>())
            .sum()
    }

    /// Σ of the forces' potential energies at (x, t).
    pub fn potential_energy(&mut self, t: f64, x: &[f64], v: &[f64]) -> f64 {
        let ctx = ctx!(self, t, x, v);
        self.forces.iter().filter_map(|f| f.potential_energy(&ctx)).sum()
    }

    /// Potential energy of each force (`None` for forces without one).
    pub fn potential_energy_per_force(&mut self, t: f64, x: &[f64], v: &[f64]) -> Vec<Option<f64>> {
        let ctx = ctx!(self, t, x, v);
        self.forces.iter().map(|f| f.potential_energy(&ctx)).collect()
    }

    /// Σ of the forces' Rayleigh dissipation functions R(x, v).
    pub fn rayleigh_dissipation(&mut self, t: f64, x: &[f64], v: &[f64]) -> f64 {
        let ctx = ctx!(self, t, x, v);
        self.forces.iter().filter_map(|f| f.rayleigh_dissipation(&ctx)).sum()
    }

    /// Moves kinematic particles to their prescribed state at `t`.
    pub(crate) fn snap_kinematic(&self, t: f64, x: &mut [f64], v: &mut [f64]) {
        if !self.properties.has_kinematic {
            return;
        }
        let (xp, vp) = (as_points_mut::<D>(x), as_points_mut::<D>(v));
        for (p, kind) in self.kinds.iter().enumerate() {
            if let ParticleKind::Kinematic(path) = kind {
                xp[p] = path.position(t);
                vp[p] = path.velocity(t);
            }
        }
    }

    /// The kinematic trajectory of particle `p`, if it has one.
    pub fn trajectory(&self, p: usize) -> Option<&Arc<dyn Trajectory<D>>> {
        match &self.kinds[p] {
            ParticleKind::Kinematic(path) => Some(path),
            _ => None,
        }
    }
}

/// The particle model as x'' = a(x, v, t) over all `D·n` coordinates: free particles follow
/// their forces, pinned ones have ẋ = 0, kinematic ones follow their path (forces always see
/// the path, and the step wrapper snaps them onto it after every step).
impl<const D: usize> SecondOrderSystem for Model<D> {
    fn len(&self) -> usize {
        D * self.masses.len()
    }

    fn acceleration(&mut self, t: f64, x: &[f64], v: &[f64], a: &mut [f64]) {
        self.eval_accelerations(t, x, v, a);
    }

    fn position_rate(&mut self, t: f64, v: &[f64], xdot: &mut [f64]) {
        xdot.copy_from_slice(v);
        let xd = as_points_mut::<D>(xdot);
        for &p in &self.held {
            xd[p] = match &self.kinds[p] {
                ParticleKind::Kinematic(path) => path.velocity(t),
                _ => [0.0; D],
            };
        }
    }

    fn velocity_dependent(&self) -> bool {
        self.properties.velocity_dependent
    }
}
