/// Map between particles and the free degrees of freedom (DOFs) of implicit solves.
///
/// Only free particles have DOFs; free particle `p` owns DOFs `D·k .. D·k + D` where
/// `k = free_index(p)`. Pinned and kinematic particles never enter the unknowns.
///
/// Free indices come in two runs, each in particle order: first the `n_coupled` *coupled*
/// particles (those some force's Jacobian block touches), then the uncoupled ones, whose
/// Jacobian is a lone diagonal block. Keeping the uncoupled particles last lets particles be
/// emitted and removed without renumbering the coupled part (see
/// [`crate::model::Model::jacobian_topology_version`]). [`DofMap::new`] treats every free
/// particle as coupled, i.e. plain particle order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DofMap {
    free_of_particle: Vec<Option<usize>>,
    particle_of_free: Vec<usize>,
    n_coupled: usize,
}

impl DofMap {
    /// Builds the map from a per-particle "is free" flag, in particle order (all coupled).
    pub fn new(is_free: impl IntoIterator<Item = bool>) -> Self {
        let mut free_of_particle = Vec::new();
        let mut particle_of_free = Vec::new();
        for (p, free) in is_free.into_iter().enumerate() {
            if free {
                free_of_particle.push(Some(particle_of_free.len()));
                particle_of_free.push(p);
            } else {
                free_of_particle.push(None);
            }
        }
        let n_coupled = particle_of_free.len();
        Self { free_of_particle, particle_of_free, n_coupled }
    }

    /// Builds the map with coupled free particles first: `is_free[p] && coupled[p]` particles in
    /// particle order, then the other free particles in particle order.
    ///
    /// # Panics
    /// When the slices differ in length (a bug in the caller).
    pub fn coupled_first(is_free: &[bool], coupled: &[bool]) -> Self {
        assert_eq!(is_free.len(), coupled.len(), "one coupling flag per particle");
        let mut free_of_particle = vec![None; is_free.len()];
        let mut particle_of_free = Vec::with_capacity(is_free.len());
        let mut n_coupled = 0;
        for pass_coupled in [true, false] {
            for (p, (&free, &c)) in is_free.iter().zip(coupled).enumerate() {
                if free && c == pass_coupled {
                    free_of_particle[p] = Some(particle_of_free.len());
                    particle_of_free.push(p);
                }
            }
            if pass_coupled {
                n_coupled = particle_of_free.len();
            }
        }
        Self { free_of_particle, particle_of_free, n_coupled }
    }

    /// Appends a particle that no Jacobian block touches: a free one gets the next free index,
    /// at the end of the uncoupled run. O(1) amortised.
    pub fn push_uncoupled(&mut self, free: bool) {
        let p = self.free_of_particle.len();
        if free {
            self.free_of_particle.push(Some(self.particle_of_free.len()));
            self.particle_of_free.push(p);
        } else {
            self.free_of_particle.push(None);
        }
    }

    /// Number of coupled free particles; they own free indices `0..n_coupled()`.
    pub fn n_coupled(&self) -> usize {
        self.n_coupled
    }

    /// Free index of particle `p`, or `None` when it is pinned, kinematic or out of range.
    #[inline]
    pub fn free_index(&self, p: usize) -> Option<usize> {
        self.free_of_particle.get(p).copied().flatten()
    }

    /// Particle that owns free index `k`.
    #[inline]
    pub fn particle(&self, k: usize) -> usize {
        self.particle_of_free[k]
    }

    /// Free particles in order of their free index.
    pub fn free_particles(&self) -> &[usize] {
        &self.particle_of_free
    }

    /// Number of free particles.
    pub fn n_free(&self) -> usize {
        self.particle_of_free.len()
    }

    /// Number of particles of every kind.
    pub fn n_particles(&self) -> usize {
        self.free_of_particle.len()
    }
}
