use std::sync::Arc;

use nalgebra_sparse::CscMatrix;

use super::{EnergyLedger, EnergyReport};
use crate::force::Force;
use crate::integrator::{Integrator, StepError, StepStats};
use crate::model::{Model, SystemError};
use crate::state::{NewParticle, ParticleKind, State, Trajectory};

/// A particle system in R^D: the state, the model (masses, kinds, forces) and its energy ledger.
///
/// ```
/// use stiff::prelude::*;
/// let mut sys = ParticleSystem::<3>::new();
/// let a = sys.add_pinned([0.0, 0.0, 0.0]).unwrap();
/// let b = sys.add_particle([0.0, 0.0, -1.0], [0.0; 3], 1.0).unwrap();
/// let mut springs = HookeanSprings::new();
/// springs.add(HookeanSpring { i: a, j: b, stiffness: 1e4, rest_length: 1.0, damping: 0.0 });
/// sys.add_force(Box::new(springs)).unwrap();
/// sys.add_force(Box::new(Gravity::earth())).unwrap();
/// let mut rk4 = Rk4::default();
/// sys.step(&mut rk4, 1e-3).unwrap();
/// assert!(sys.positions()[1][2] < -1.0);
/// ```
pub struct ParticleSystem<const D: usize> {
    state: State<D>,
    model: Model<D>,
    ledger: EnergyLedger,
    /// A copy of `state` whenever `fresh`: the rollback of a failed step.
    backup: State<D>,
    /// Where a step's result is copied while its finiteness is checked; swapped with `backup`
    /// when the step succeeds, so a successful step copies the state once.
    spare: State<D>,
    /// `backup` holds the current state (nothing changed it since the last step).
    fresh: bool,
    /// The model's priming buffer holds a(t, x, v) at the current state (the ledger evaluated
    /// it at the end of the last step).
    accel_ready: bool,
    track_energy: bool,
    stepped_version: u64,
    /// Stable identity of each particle, increasing with the index (see `particle_ids`).
    ids: Vec<u64>,
    next_id: u64,
}

impl<const D: usize> Default for ParticleSystem<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize> ParticleSystem<D> {
    /// An empty system at t = 0 with energy tracking on.
    pub fn new() -> Self {
        Self {
            state: State::default(),
            model: Model::default(),
            ledger: EnergyLedger::default(),
            backup: State::default(),
            spare: State::default(),
            fresh: false,
            accel_ready: false,
            track_energy: true,
            stepped_version: 0,
            ids: Vec::new(),
            next_id: 0,
        }
    }

    /// Adds a free particle; its mass must be positive and finite. Each call re-lays out the
    /// state (O(n)): add many particles with [`ParticleSystem::add_batch`].
    pub fn add_particle(&mut self, x: [f64; D], v: [f64; D], mass: f64) -> Result<usize, SystemError> {
        let p = self.state.len();
        if !(mass.is_finite() && mass > 0.0) {
            return Err(SystemError::InvalidMass { particle: p, mass });
        }
        check_finite(p, "position", &x)?;
        check_finite(p, "velocity", &v)?;
        self.push(x, v, mass, ParticleKind::Free);
        Ok(p)
    }

    /// Adds a pinned particle, held fixed at `x` (its mass is irrelevant and set to 1 kg).
    pub fn add_pinned(&mut self, x: [f64; D]) -> Result<usize, SystemError> {
        let p = self.state.len();
        check_finite(p, "position", &x)?;
        self.push(x, [0.0; D], 1.0, ParticleKind::Pinned);
        Ok(p)
    }

    /// Adds a kinematic particle that follows `path` (its position and velocity at the current
    /// time are taken from the path, and must be finite).
    pub fn add_kinematic(&mut self, path: Arc<dyn Trajectory<D>>) -> Result<usize, SystemError> {
        let p = self.state.len();
        let t = self.state.t;
        let (x, v) = (path.position(t), path.velocity(t));
        check_finite(p, "position", &x)?;
        check_finite(p, "velocity", &v)?;
        self.push(x, v, 1.0, ParticleKind::Kinematic(path));
        Ok(p)
    }

    /// Adds free particles `(x, v, mass)` at once (one re-layout of the state, so emitting k
    /// particles into n costs O(n + k)). Returns the range of their indices. Nothing is added
    /// unless every particle is valid.
    pub fn add_particles(
        &mut self,
        particles: impl IntoIterator<Item = ([f64; D], [f64; D], f64)>,
    ) -> Result<std::ops::Range<usize>, SystemError> {
        self.add_batch(particles.into_iter().map(|(x, v, mass)| NewParticle::free(x, v, mass)))
    }

    /// Adds particles of any kind at once, checked as by the single `add_*` methods: one
    /// re-layout of the state, so adding k particles to n costs O(n + k) where k calls of
    /// [`ParticleSystem::add_particle`] cost O(k·(n + k)). Returns the range of their indices.
    /// Nothing is added unless every particle is valid.
    pub fn add_batch(
        &mut self,
        particles: impl IntoIterator<Item = NewParticle<D>>,
    ) -> Result<std::ops::Range<usize>, SystemError> {
        let first = self.state.len();
        let t = self.state.t;
        let particles: Vec<NewParticle<D>> = particles.into_iter().collect();
        let mut xv = Vec::with_capacity(particles.len());
        for (k, new) in particles.iter().enumerate() {
            let p = first + k;
            let (x, v) = match &new.kind {
                ParticleKind::Free => {
                    if !(new.mass.is_finite() && new.mass > 0.0) {
                        return Err(SystemError::InvalidMass { particle: p, mass: new.mass });
                    }
                    (new.position, new.velocity)
                }
                ParticleKind::Pinned => (new.position, [0.0; D]),
                ParticleKind::Kinematic(path) => (path.position(t), path.velocity(t)),
            };
            check_finite(p, "position", &x)?;
            check_finite(p, "velocity", &v)?;
            xv.push((x, v));
        }
        self.state.extend(&xv);
        for new in particles {
            let mass = if new.kind.is_free() { new.mass } else { 1.0 };
            self.model.push_particle(mass, new.kind);
            self.ids.push(self.next_id);
            self.next_id += 1;
        }
        self.invalidate();
        Ok(first..self.state.len())
    }

    /// The state or the model changed between steps: the ledger's power, the rollback copy and
    /// the reusable accelerations no longer describe it.
    fn invalidate(&mut self) {
        self.ledger.power = None;
        self.fresh = false;
        self.accel_ready = false;
    }

    fn push(&mut self, x: [f64; D], v: [f64; D], mass: f64, kind: ParticleKind<D>) {
        self.state.push(x, v);
        self.model.push_particle(mass, kind);
        self.ids.push(self.next_id);
        self.next_id += 1;
        self.invalidate();
    }

    /// A stable identity for every particle, in index order: ids are assigned 0, 1, 2, … as
    /// particles are added and never reused, and removing particles keeps the others' ids, so
    /// the list stays strictly increasing. Use them to follow particles across removals.
    pub fn particle_ids(&self) -> &[u64] {
        &self.ids
    }

    /// Current index of the particle with identity `id`, or `None` once it has been removed
    /// (binary search: O(log n)).
    pub fn index_of(&self, id: u64) -> Option<usize> {
        self.ids.binary_search(&id).ok()
    }

    /// Pins or frees particle `p`, or makes it kinematic. Freeing needs a positive mass
    /// ([`ParticleSystem::set_mass`] first).
    pub fn set_kind(&mut self, p: usize, kind: ParticleKind<D>) -> Result<(), SystemError> {
        self.check_index(p)?;
        if kind.is_free() {
            let mass = self.model.masses()[p];
            if !(mass.is_finite() && mass > 0.0) {
                return Err(SystemError::InvalidMass { particle: p, mass });
            }
        }
        if let ParticleKind::Kinematic(path) = &kind {
            let t = self.state.t;
            self.state.positions_mut()[p] = path.position(t);
            self.state.velocities_mut()[p] = path.velocity(t);
        }
        if matches!(kind, ParticleKind::Pinned) {
            self.state.velocities_mut()[p] = [0.0; D];
        }
        self.model.set_kind(p, kind);
        self.invalidate();
        Ok(())
    }

    /// Sets the mass of particle `p`.
    pub fn set_mass(&mut self, p: usize, mass: f64) -> Result<(), SystemError> {
        self.check_index(p)?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(SystemError::InvalidMass { particle: p, mass });
        }
        self.model.set_mass(p, mass);
        Ok(())
    }

    /// Removes particles (between steps). Interactions with removed particles are dropped and
    /// the remaining particles are renumbered in order.
    pub fn remove_particles(&mut self, particles: &[usize]) -> Result<(), SystemError> {
        let n = self.state.len();
        let mut keep = vec![true; n];
        for &p in particles {
            self.check_index(p)?;
            keep[p] = false;
        }
        self.state.retain(&keep);
        self.model.retain_particles(&keep);
        let mut i = 0;
        self.ids.retain(|_| (keep[i], i += 1).0);
        self.invalidate();
        // A force whose `remap_particles` does not renumber would now point past the end; say so
        // here (stepping refuses such a system too, see `step`).
        self.validate_forces()
    }

    fn validate_forces(&self) -> Result<(), SystemError> {
        for (index, f) in self.model.forces().iter().enumerate() {
            f.validate(self.state.len()).map_err(|source| SystemError::Force { index, source })?;
        }
        Ok(())
    }

    /// Adds a force after checking it against the current particles. Returns its index.
    pub fn add_force(&mut self, force: Box<dyn Force<D>>) -> Result<usize, SystemError> {
        let index = self.model.forces().len();
        force.validate(self.state.len()).map_err(|source| SystemError::Force { index, source })?;
        self.model.push_force(force);
        self.invalidate();
        Ok(index)
    }

    /// Mutable access to the forces. The forces' Jacobian declarations are re-run on next use;
    /// the pattern's coupled prefix is rebuilt only if the declared blocks changed.
    pub fn forces_mut(&mut self) -> &mut [Box<dyn Force<D>>] {
        self.invalidate();
        self.model.forces_mut()
    }

    fn check_index(&self, p: usize) -> Result<(), SystemError> {
        if p < self.state.len() {
            Ok(())
        } else {
            Err(SystemError::NoSuchParticle { particle: p, n_particles: self.state.len() })
        }
    }

    /// Checks every particle's mass and state and every force against the particles.
    pub fn validate(&self) -> Result<(), SystemError> {
        for (p, (kind, &mass)) in self.model.kinds().iter().zip(self.model.masses()).enumerate() {
            if kind.is_free() && !(mass.is_finite() && mass > 0.0) {
                return Err(SystemError::InvalidMass { particle: p, mass });
            }
            check_finite(p, "position", &self.state.positions()[p])?;
            check_finite(p, "velocity", &self.state.velocities()[p])?;
        }
        self.validate_forces()
    }

    /// Turns energy tracking on or off. It costs no force evaluation in a scene where every force
    /// is conservative and no particle is kinematic (the powers are zero), and one evaluation per
    /// step otherwise — which the next step reuses as its first evaluation when its scheme starts
    /// at the start state ([`Integrator::first_evaluation_at_start`]: symplectic Euler, velocity
    /// Verlet, the Runge–Kutta schemes), so that a step costs what the scheme alone costs.
    pub fn set_energy_tracking(&mut self, on: bool) {
        self.track_energy = on;
        self.invalidate();
    }

    /// Advances by one step of size `h` with `integrator`.
    ///
    /// On any error the state (time, positions, velocities) and the energy ledger are exactly
    /// as before the call. A step whose result is non-finite is an error naming the first such
    /// particle; with energy tracking on in a scene where some force does work (one that is not
    /// conservative, or a kinematic particle), so is a step whose end state has a non-finite
    /// force (its power would poison the ledger, and the next step would fail anyway).
    ///
    /// What a step costs beyond the scheme (see `benches/step.rs`): one pass over the state that
    /// checks its finiteness while copying it into the rollback buffer (a failed step restores
    /// from it; a successful one swaps it in); with energy tracking, the ledger's evaluation of
    /// the end state, fused with the accelerations there, which the next step's scheme takes
    /// instead of evaluating them again.
    pub fn step(&mut self, integrator: &mut dyn Integrator<D>, h: f64) -> Result<StepStats, StepError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::InvalidStepSize { h });
        }
        let t0 = self.state.t;
        self.model.refresh_dofs();
        if self.model.topology_version() != self.stepped_version {
            // Forces were checked when added, but a removal may have left one pointing past the
            // end (see `remove_particles`): checking once per change keeps indexing panic-free.
            self.validate_forces()?;
            // Cached accelerations, factorizations and multistep history describe another model.
            integrator.reset();
            self.invalidate();
            self.stepped_version = self.model.topology_version();
        }
        if !self.fresh {
            self.backup.copy_from(&self.state);
            self.fresh = true;
        }
        let reuse = integrator.first_evaluation_at_start();
        if self.track_energy {
            if self.model.power_is_zero() {
                self.ledger.power = Some((0.0, 0.0));
            } else if self.ledger.power.is_none() || (reuse && !self.accel_ready) {
                let p0 = self.ledger_power(t0, reuse).map_err(|particle| StepError::NonFinite {
                    particle,
                    quantity: "force",
                    t: t0,
                })?;
                self.ledger.power = Some(p0);
            }
            if reuse && self.accel_ready {
                let (x, v) = (self.state.positions_flat(), self.state.velocities_flat());
                self.model.prime_accelerations(t0, x, v);
            }
        }
        self.accel_ready = false;
        self.model.take_non_finite_force();
        let result = integrator.step(&mut self.model, &mut self.state, h);
        self.model.clear_primed();
        let stats = match result {
            Ok(stats) => stats,
            Err(e) => {
                self.state.copy_from(&self.backup);
                return Err(e);
            }
        };
        self.state.t = t0 + h;
        let t1 = self.state.t;
        let (x, v) = self.state.split_mut();
        self.model.snap_kinematic(t1, x, v);
        if !copy_if_finite(&self.state, &mut self.spare) {
            let err = first_non_finite(&self.state, t1);
            self.state.copy_from(&self.backup);
            // Blame the particle whose force went non-finite first, when one did: stages spread
            // a NaN through springs to neighbours with lower indices.
            return Err(match self.model.take_non_finite_force() {
                Some(particle) => StepError::NonFinite { particle, quantity: "force", t: t1 },
                None => err,
            });
        }
        if self.track_energy {
            let p1 = if self.model.power_is_zero() { Ok((0.0, 0.0)) } else { self.ledger_power(t1, reuse) };
            let p1 = match p1 {
                Ok(p1) => p1,
                Err(particle) => {
                    self.accel_ready = false;
                    self.state.copy_from(&self.backup);
                    return Err(StepError::NonFinite { particle, quantity: "force", t: t1 });
                }
            };
            let p0 = self.ledger.power.unwrap_or(p1);
            self.ledger.dissipated += 0.5 * h * (p0.0 + p1.0);
            self.ledger.external_work += 0.5 * h * (p0.1 + p1.1);
            self.ledger.power = Some(p1);
        }
        std::mem::swap(&mut self.backup, &mut self.spare);
        Ok(stats)
    }

    /// The ledger's power at the current state (time `t`); with `with_accelerations`, fused
    /// with the accelerations there, kept for the next step (`accel_ready`).
    fn ledger_power(&mut self, t: f64, with_accelerations: bool) -> Result<(f64, f64), usize> {
        let (x, v) = (self.state.positions_flat(), self.state.velocities_flat());
        if with_accelerations {
            let p = self.model.accelerations_and_power(t, x, v);
            self.accel_ready = p.is_ok();
            p
        } else {
            self.model.power_checked(t, x, v)
        }
    }

    /// Steps with `h` until `t_end` (the last step is shortened to land on it exactly), calling
    /// `observe` after every step. Returns the accumulated statistics.
    pub fn run_until(
        &mut self,
        integrator: &mut dyn Integrator<D>,
        h: f64,
        t_end: f64,
        mut observe: impl FnMut(&Self, &StepStats),
    ) -> Result<StepStats, StepError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::InvalidStepSize { h });
        }
        let mut total = StepStats::default();
        // t is a running sum, so after k steps it is off by about k·ε·t: a slack of 1e-6·h keeps
        // t_end = n·h at n steps. Steps within the slack of h use h itself, so implicit schemes
        // see one constant h (and keep their factorization) up to the end.
        let slack = 1e-6 * h;
        while self.state.t < t_end - slack {
            let left = t_end - self.state.t;
            let step = if left > h + slack || (left - h).abs() <= slack { h } else { left };
            let stats = self.step(integrator, step)?;
            total.accumulate(&stats);
            observe(self, &stats);
        }
        Ok(total)
    }

    /// Current time.
    pub fn time(&self) -> f64 {
        self.state.t
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.state.len()
    }

    /// True when there is no particle.
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }

    /// Positions as points (zero-copy).
    pub fn positions(&self) -> &[[f64; D]] {
        self.state.positions()
    }

    /// Velocities (zero-copy).
    pub fn velocities(&self) -> &[[f64; D]] {
        self.state.velocities()
    }

    /// The state.
    pub fn state(&self) -> &State<D> {
        &self.state
    }

    /// Mutable state (e.g. to set velocities); the energy ledger's cached power is dropped.
    pub fn state_mut(&mut self) -> &mut State<D> {
        self.invalidate();
        &mut self.state
    }

    /// The model (masses, kinds, forces, pattern).
    pub fn model(&self) -> &Model<D> {
        &self.model
    }

    /// Mutable model, for integrators driven by hand and for analysis code.
    pub fn model_mut(&mut self) -> &mut Model<D> {
        &mut self.model
    }

    /// The model and the state at once (what [`Integrator::step`] takes).
    pub fn parts_mut(&mut self) -> (&mut Model<D>, &mut State<D>) {
        self.invalidate();
        (&mut self.model, &mut self.state)
    }

    /// Energy now: kinetic, potential, and the ledger of dissipated and external work.
    pub fn energy(&mut self) -> EnergyReport {
        let (t, x, v) = (self.state.t, self.state.positions_flat(), self.state.velocities_flat());
        EnergyReport {
            kinetic: self.model.kinetic_energy(v),
            potential: self.model.potential_energy(t, x, v),
            dissipated: self.ledger.dissipated,
            external_work: self.ledger.external_work,
        }
    }

    /// Total linear momentum Σ m_i v_i of free particles.
    pub fn momentum(&self) -> [f64; D] {
        let mut p = [0.0; D];
        for ((v, &m), k) in self.velocities().iter().zip(self.model.masses()).zip(self.model.kinds()) {
            if k.is_free() {
                (0..D).for_each(|r| p[r] += m * v[r]);
            }
        }
        p
    }

    /// K = ∂f/∂x and D = ∂f/∂v at the current state over the free DOFs (rows and columns in
    /// [`crate::state::DofMap`] order, `D` consecutive coordinates per free particle).
    pub fn jacobians(&mut self) -> (CscMatrix<f64>, CscMatrix<f64>) {
        let nnz = self.model.pattern().nnz();
        let (mut k, mut d) = (vec![0.0; nnz], vec![0.0; nnz]);
        let (t, x, v) = (self.state.t, self.state.positions_flat(), self.state.velocities_flat());
        self.model.assemble_jacobians(t, x, v, &mut k, Some(&mut d), false);
        let pattern = self.model.pattern();
        (pattern.to_csc(&k), pattern.to_csc(&d))
    }
}

fn check_finite<const D: usize>(particle: usize, quantity: &'static str, x: &[f64; D]) -> Result<(), SystemError> {
    match x.iter().find(|c| !c.is_finite()) {
        Some(&value) => Err(SystemError::NonFinite { particle, quantity, value }),
        None => Ok(()),
    }
}

/// The first particle with a non-finite position, else velocity (called once a check failed).
fn first_non_finite<const D: usize>(state: &State<D>, t: f64) -> StepError {
    for (quantity, points) in [("position", state.positions()), ("velocity", state.velocities())] {
        if let Some(particle) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return StepError::NonFinite { particle, quantity, t };
        }
    }
    StepError::NonFinite { particle: 0, quantity: "position", t }
}

/// Copies `src` into `dst` (reallocating only when the length changes) and returns whether
/// every coordinate is finite: one pass that reads the state once for both.
fn copy_if_finite<const D: usize>(src: &State<D>, dst: &mut State<D>) -> bool {
    dst.t = src.t;
    let (from, to) = (src.y(), dst.resize_y(src.y().len()));
    // c·0 is NaN exactly when c is ±∞ or NaN; eight lanes so that the loop vectorizes.
    let mut probe = [0.0f64; 8];
    let (f8, f_rest) = from.as_chunks::<8>();
    let (t8, t_rest) = to.as_chunks_mut::<8>();
    for (tc, fc) in t8.iter_mut().zip(f8) {
        *tc = *fc;
        for l in 0..8 {
            probe[l] += fc[l] * 0.0;
        }
    }
    for (tc, fc) in t_rest.iter_mut().zip(f_rest) {
        *tc = *fc;
        probe[0] += fc * 0.0;
    }
    probe.iter().sum::<f64>().is_finite()
}
