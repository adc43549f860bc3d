use super::{Emitter, LifecycleError, Spawn};
use crate::integrator::{Integrator, StepStats};
use crate::system::ParticleSystem;

/// What one [`Lifecycle::update`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LifecycleReport {
    /// Particles born by the emitters during the interval.
    pub born: usize,
    /// Of those, how many were added (the others expired within the interval).
    pub added: usize,
    /// Particles removed because their lifetime ended.
    pub expired: usize,
}

/// Emitters and lifetimes applied to a [`ParticleSystem`] between steps.
///
/// Lifetimes are kept by particle identity ([`ParticleSystem::particle_ids`]), so particles
/// removed or added by other code never confuse them. Emitted particles are free and attached
/// to no force that declares Jacobian blocks, so they join the pattern's diagonal tail: emitting
/// and expiring them leaves [`crate::model::Model::jacobian_topology_version`] (and any
/// symbolic factorization keyed on it) unchanged.
///
/// ```
/// use stiff::lifecycle::{Emitter, Lifecycle, Lifetime, PositionDistribution, VelocityDistribution};
/// use stiff::prelude::*;
/// let mut sys = ParticleSystem::<3>::new();
/// sys.add_force(Box::new(Gravity::earth())).unwrap();
/// let jet = Emitter::new(50.0, PositionDistribution::Point([0.0; 3]),
///     VelocityDistribution::Fixed([0.0, 0.0, 5.0]), 0.01).unwrap()
///     .with_lifetime(Lifetime::Fixed(0.5)).unwrap();
/// let mut life = Lifecycle::new();
/// life.add_emitter(jet);
/// let mut scheme = SymplecticEuler::default();
/// for _ in 0..120 {
///     life.step(&mut sys, &mut scheme, 1.0 / 120.0).unwrap();
/// }
/// // 50 particles/s living 0.5 s: 25 alive in steady state.
/// assert!((sys.len() as i64 - 25).abs() <= 1);
/// ```
#[derive(Clone, Debug)]
pub struct Lifecycle<const D: usize> {
    emitters: Vec<Emitter<D>>,
    /// (particle id, death time), sorted by id.
    deaths: Vec<(u64, f64)>,
    spawns: Vec<Spawn<D>>,
    doomed: Vec<usize>,
}

impl<const D: usize> Default for Lifecycle<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize> Lifecycle<D> {
    /// No emitters, no lifetimes.
    pub fn new() -> Self {
        Self { emitters: Vec::new(), deaths: Vec::new(), spawns: Vec::new(), doomed: Vec::new() }
    }

    /// Adds an emitter; returns its index.
    pub fn add_emitter(&mut self, emitter: Emitter<D>) -> usize {
        self.emitters.push(emitter);
        self.emitters.len() - 1
    }

    /// The emitters.
    pub fn emitters(&self) -> &[Emitter<D>] {
        &self.emitters
    }

    /// The emitters, e.g. to change a rate.
    pub fn emitters_mut(&mut self) -> &mut [Emitter<D>] {
        &mut self.emitters
    }

    /// Gives particle `particle` of `sys` a remaining lifetime of `lifetime` seconds from now
    /// (replacing any it had).
    pub fn set_lifetime(
        &mut self,
        sys: &ParticleSystem<D>,
        particle: usize,
        lifetime: f64,
    ) -> Result<(), LifecycleError> {
        let Some(&id) = sys.particle_ids().get(particle) else {
            return Err(crate::model::SystemError::NoSuchParticle { particle, n_particles: sys.len() }.into());
        };
        if !(lifetime.is_finite() && lifetime > 0.0) {
            return Err(LifecycleError::InvalidLifetime { particle, lifetime });
        }
        let death = sys.time() + lifetime;
        match self.deaths.binary_search_by_key(&id, |&(i, _)| i) {
            Ok(k) => self.deaths[k].1 = death,
            Err(k) => self.deaths.insert(k, (id, death)),
        }
        Ok(())
    }

    /// When particle `particle` of `sys` expires (`None`: it lives forever).
    pub fn death_time(&self, sys: &ParticleSystem<D>, particle: usize) -> Option<f64> {
        let id = *sys.particle_ids().get(particle)?;
        self.deaths.binary_search_by_key(&id, |&(i, _)| i).ok().map(|k| self.deaths[k].1)
    }

    /// Number of particles with a finite lifetime still alive.
    pub fn mortal(&self) -> usize {
        self.deaths.len()
    }

    /// Applies the interval `(t − dt, t]` ending at the system's current time: the emitters add
    /// the particles born in it, then every particle whose death time is ≤ t is removed.
    /// Call it after each step of length `dt` (or use [`Lifecycle::step`]).
    ///
    /// # Errors
    /// A negative or non-finite `dt`, or a particle the system refuses (the system is then
    /// unchanged; the emitters' random streams have moved on).
    pub fn update(&mut self, sys: &mut ParticleSystem<D>, dt: f64) -> Result<LifecycleReport, LifecycleError> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(LifecycleError::InvalidInterval { dt });
        }
        let t = sys.time();
        let mut report = LifecycleReport::default();
        self.spawns.clear();
        for e in &mut self.emitters {
            report.born += e.emit(t, dt, &mut self.spawns);
        }
        if !self.spawns.is_empty() {
            let added = sys.add_particles(self.spawns.iter().map(|s| (s.position, s.velocity, s.mass)))?;
            report.added = added.len();
            let ids = sys.particle_ids();
            for (p, s) in added.zip(&self.spawns) {
                if s.death_time.is_finite() {
                    // New ids are the largest so far, so pushing keeps `deaths` sorted.
                    self.deaths.push((ids[p], s.death_time));
                }
            }
        }
        // Both lists are sorted by id: one merge pass finds the expired particles' indices and
        // drops entries of particles removed by other code.
        self.doomed.clear();
        let ids = sys.particle_ids();
        let mut p = 0;
        self.deaths.retain(|&(id, death)| {
            while p < ids.len() && ids[p] < id {
                p += 1;
            }
            if p == ids.len() || ids[p] != id {
                return false;
            }
            if death <= t {
                self.doomed.push(p);
                return false;
            }
            true
        });
        report.expired = self.doomed.len();
        if !self.doomed.is_empty() {
            sys.remove_particles(&self.doomed)?;
        }
        Ok(report)
    }

    /// One step of `sys` with `integrator`, then [`Lifecycle::update`] over it.
    pub fn step(
        &mut self,
        sys: &mut ParticleSystem<D>,
        integrator: &mut dyn Integrator<D>,
        h: f64,
    ) -> Result<(StepStats, LifecycleReport), LifecycleError> {
        let stats = sys.step(integrator, h)?;
        let report = self.update(sys, h)?;
        Ok((stats, report))
    }
}
