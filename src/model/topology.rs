//! Which particles the forces couple, the free-DOF numbering, and the Jacobian pattern, kept
//! up to date as particles and forces come and go.
//!
//! The pattern has a coupled prefix (the particles some declared Jacobian block touches) and a
//! diagonal tail (every other free particle; see [`JacobianPattern`]). Changes are classified
//! by what they can affect:
//! - appending a particle, or changing the kind of one no block touches, leaves the coupled
//!   prefix alone: only the tail is re-laid ([`JacobianPattern::update_tail`], O(nnz) copy);
//! - removing particles, adding or editing forces, or changing the kind of a touched particle
//!   re-runs the forces' declarations (O(blocks)) and checks them against the prefix; the prefix
//!   is rebuilt — and the Jacobian topology version bumped — only when the declared block
//!   structure really changed ([`JacobianPattern::refresh_declarations`]).

use crate::assembly::{BlockDeclarer, JacobianPattern};
use crate::force::Force;
use crate::state::{DofMap, ParticleKind};

/// What has to be redone before the pattern can be used again.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Stale {
    Fresh,
    Tail,
    Declarations,
}

pub(crate) struct Topology<const D: usize> {
    dofs: DofMap,
    /// `touched[p]`: some declared Jacobian block names particle p.
    touched: Vec<bool>,
    /// Set by `forces_changed`: `touched` (hence the DOF order) may be out of date.
    touched_stale: bool,
    /// Declarations of the current forces, when known (consumed by the next refresh).
    declared: Option<Vec<Vec<(usize, usize)>>>,
    /// Some force's declarations read the particle count (e.g. gravitation among all
    /// particles), so an appended particle may be coupled.
    count_dependent: bool,
    pattern: Option<JacobianPattern<D>>,
    stale: Stale,
    pattern_builds: usize,
    pattern_updates: usize,
    topology_version: u64,
    jacobian_version: u64,
}

impl<const D: usize> Default for Topology<D> {
    fn default() -> Self {
        Self {
            dofs: DofMap::default(),
            touched: Vec::new(),
            touched_stale: false,
            declared: Some(Vec::new()),
            count_dependent: false,
            pattern: None,
            stale: Stale::Declarations,
            pattern_builds: 0,
            pattern_updates: 0,
            topology_version: 0,
            jacobian_version: 0,
        }
    }
}

/// A force's declared blocks for a system of `n` particles, and whether they depend on `n`.
fn declare<const D: usize>(force: &dyn Force<D>, n: usize) -> (Vec<(usize, usize)>, bool) {
    let mut decl = BlockDeclarer::new(n);
    if force.properties().has_jacobian {
        force.declare_jacobian(&mut decl);
    }
    let reads_n = decl.read_n_particles();
    (decl.blocks, reads_n)
}

/// Every force's declared blocks, and whether any depends on the particle count.
fn declare_all<const D: usize>(forces: &[Box<dyn Force<D>>], n: usize) -> (Vec<Vec<(usize, usize)>>, bool) {
    let mut any = false;
    let declared = forces
        .iter()
        .map(|f| {
            let (blocks, reads_n) = declare(f.as_ref(), n);
            any |= reads_n;
            blocks
        })
        .collect();
    (declared, any)
}

/// Particles named by some declared block (out-of-range names are ignored here; forces
/// validate them).
fn touched_by(declared: &[Vec<(usize, usize)>], n: usize) -> Vec<bool> {
    let mut touched = vec![false; n];
    for &(i, j) in declared.iter().flatten() {
        for p in [i, j] {
            if let Some(t) = touched.get_mut(p) {
                *t = true;
            }
        }
    }
    touched
}

fn is_free<const D: usize>(kinds: &[ParticleKind<D>]) -> Vec<bool> {
    kinds.iter().map(ParticleKind::is_free).collect()
}

impl<const D: usize> Topology<D> {
    pub(crate) fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    pub(crate) fn topology_version(&self) -> u64 {
        self.topology_version
    }

    pub(crate) fn pattern_builds(&self) -> usize {
        self.pattern_builds
    }

    pub(crate) fn pattern_updates(&self) -> usize {
        self.pattern_updates
    }

    /// The pattern as last refreshed (call [`Topology::refresh`] first).
    pub(crate) fn current_pattern(&self) -> Option<&JacobianPattern<D>> {
        self.pattern.as_ref()
    }

    fn changed(&mut self, stale: Stale) {
        self.stale = self.stale.max(stale);
        self.topology_version += 1;
    }

    /// Sets `touched` from declarations and renumbers the DOFs when the coupled set moved.
    fn set_touched(&mut self, declared: &[Vec<(usize, usize)>], kinds: &[ParticleKind<D>]) {
        let touched = touched_by(declared, kinds.len());
        let renumber = touched != self.touched || self.dofs.n_particles() != kinds.len();
        self.touched = touched;
        if renumber {
            self.dofs = DofMap::coupled_first(&is_free(kinds), &self.touched);
        }
    }

    /// A particle was appended (`kinds` already holds it). Forces with an explicit particle
    /// list cannot name it (they were validated against fewer particles), so it joins the
    /// uncoupled tail. A force acting on all particles (one that reads the particle count)
    /// may couple it: it is then taken as coupled, and the next refresh re-runs declarations.
    pub(crate) fn push_particle(&mut self, kinds: &[ParticleKind<D>]) {
        let free = kinds.last().expect("a particle was pushed").is_free();
        if self.count_dependent {
            self.touched.push(true);
            self.dofs = DofMap::coupled_first(&is_free(kinds), &self.touched);
            self.declared = None;
            self.changed(Stale::Declarations);
        } else {
            self.touched.push(false);
            self.dofs.push_uncoupled(free);
            self.changed(Stale::Tail);
        }
    }

    /// A mass changed: nothing structural, but mass-dependent caches are stale.
    pub(crate) fn masses_changed(&mut self) {
        self.topology_version += 1;
    }

    /// Particle `p`'s kind changed (`kinds` is already updated).
    pub(crate) fn set_kind(&mut self, p: usize, kinds: &[ParticleKind<D>]) {
        self.dofs = DofMap::coupled_first(&is_free(kinds), &self.touched);
        self.changed(if self.touched[p] { Stale::Declarations } else { Stale::Tail });
    }

    /// A force was appended (`forces` already holds it).
    pub(crate) fn push_force(&mut self, forces: &[Box<dyn Force<D>>], kinds: &[ParticleKind<D>]) {
        let (blocks, reads_n) = declare(forces.last().expect("a force was pushed").as_ref(), kinds.len());
        self.count_dependent |= reads_n;
        let new = touched_by(std::slice::from_ref(&blocks), kinds.len());
        if let Some(declared) = &mut self.declared {
            // Moved, not cloned: all-pairs forces declare O(n²) blocks.
            declared.push(blocks);
        }
        if new.iter().zip(&self.touched).any(|(&n, &t)| n && !t) {
            self.touched.iter_mut().zip(&new).for_each(|(t, &n)| *t |= n);
            self.dofs = DofMap::coupled_first(&is_free(kinds), &self.touched);
        }
        self.changed(Stale::Declarations);
    }

    /// Forces may have been edited in any way: declarations are re-run on the next refresh.
    pub(crate) fn forces_changed(&mut self) {
        self.declared = None;
        self.touched_stale = true;
        self.changed(Stale::Declarations);
    }

    /// Particles were removed; the forces are already remapped and `kinds` is the new list.
    pub(crate) fn retain(&mut self, forces: &[Box<dyn Force<D>>], kinds: &[ParticleKind<D>]) {
        // Remapping may have dropped interactions, so declarations are re-run now: the DOF order
        // is then exact immediately, and the refresh reuses them.
        let (declared, count_dependent) = declare_all(forces, kinds.len());
        self.count_dependent = count_dependent;
        self.touched = touched_by(&declared, kinds.len());
        self.dofs = DofMap::coupled_first(&is_free(kinds), &self.touched);
        self.declared = Some(declared);
        self.touched_stale = false;
        self.changed(Stale::Declarations);
    }

    /// Brings `touched` and the DOF order up to date after [`Topology::forces_changed`].
    pub(crate) fn refresh_dofs(&mut self, forces: &[Box<dyn Force<D>>], kinds: &[ParticleKind<D>]) {
        if self.touched_stale || (self.count_dependent && self.declared.is_none()) {
            let (declared, count_dependent) = declare_all(forces, kinds.len());
            self.count_dependent = count_dependent;
            self.set_touched(&declared, kinds);
            self.declared = Some(declared);
            self.touched_stale = false;
        }
    }

    /// Brings the pattern up to date, as cheaply as the pending changes allow.
    pub(crate) fn refresh(&mut self, forces: &[Box<dyn Force<D>>], kinds: &[ParticleKind<D>]) -> &JacobianPattern<D> {
        self.refresh_dofs(forces, kinds);
        let stale = std::mem::replace(&mut self.stale, Stale::Fresh);
        let reused = match (&mut self.pattern, stale) {
            (Some(_), Stale::Fresh) => true,
            (Some(p), Stale::Tail) => p.update_tail(&self.dofs),
            (Some(p), Stale::Declarations) => {
                let declared = self.declared.get_or_insert_with(|| declare_all(forces, kinds.len()).0);
                p.refresh_declarations(&self.dofs, declared)
            }
            (None, _) => false,
        };
        if reused {
            if stale != Stale::Fresh {
                self.pattern_updates += 1;
            }
        } else {
            let declared = self.declared.get_or_insert_with(|| declare_all(forces, kinds.len()).0);
            let built = JacobianPattern::build(&self.dofs, declared);
            if !self.pattern.as_ref().is_some_and(|old| old.same_coupled_prefix(&built)) {
                self.jacobian_version += 1;
            }
            self.pattern = Some(built);
            self.pattern_builds += 1;
        }
        self.pattern.as_ref().expect("refreshed above")
    }

    /// Version of the coupled prefix's structure (see `Model::jacobian_topology_version`).
    pub(crate) fn jacobian_version(&mut self, forces: &[Box<dyn Force<D>>], kinds: &[ParticleKind<D>]) -> u64 {
        self.refresh(forces, kinds);
        self.jacobian_version
    }
}
