use crate::model::Model;

/// The unknowns of implicit solves: the coordinates of free particles, in
/// [`crate::state::DofMap`] order, with their masses and the mass-weighted norms of
/// [`super::NewtonOptions`].
#[derive(Clone, Debug, Default)]
pub struct FreeDofs {
    version: Option<u64>,
    full: Vec<usize>,
    mass: Vec<f64>,
    total_mass: f64,
}

impl FreeDofs {
    /// Refreshes the layout for `model` (rebuilt when its topology changed; masses are
    /// re-read every time since they can change without a topology change). Returns true when
    /// the layout was rebuilt.
    pub fn update<const D: usize>(&mut self, model: &Model<D>) -> bool {
        let version = model.topology_version();
        let rebuilt = self.version != Some(version);
        if rebuilt {
            let dofs = model.dofs();
            self.full.clear();
            for &p in dofs.free_particles() {
                self.full.extend((0..D).map(|r| D * p + r));
            }
            self.mass.resize(self.full.len(), 0.0);
            self.version = Some(version);
        }
        for (k, m) in self.mass.iter_mut().enumerate() {
            *m = model.dof_mass(k);
        }
        self.total_mass = self.mass.iter().sum();
        rebuilt
    }

    /// Number of free DOFs (D·n_free).
    pub fn len(&self) -> usize {
        self.full.len()
    }

    /// True when no particle is free.
    pub fn is_empty(&self) -> bool {
        self.full.is_empty()
    }

    /// Index in the flat all-particle arrays of each free DOF.
    pub fn full_indices(&self) -> &[usize] {
        &self.full
    }

    /// Mass of each free DOF.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// Sum of the free particles' masses counted once per coordinate, Σ_k m_k.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Copies the free entries of a flat all-particle array into `out`.
    pub fn gather(&self, full: &[f64], out: &mut [f64]) {
        for (o, &i) in out.iter_mut().zip(&self.full) {
            *o = full[i];
        }
    }

    /// Writes `free` into the free entries of a flat all-particle array.
    pub fn scatter(&self, free: &[f64], full: &mut [f64]) {
        for (&f, &i) in free.iter().zip(&self.full) {
            full[i] = f;
        }
    }

    /// Residual norm √(Σ g_k²/m_k / M_tot), in m/s for a residual in kg·m/s.
    pub fn residual_norm(&self, g: &[f64]) -> f64 {
        let s: f64 = g.iter().zip(&self.mass).map(|(gk, mk)| gk * gk / mk).sum();
        (s / self.total_mass).sqrt()
    }

    /// Velocity norm √(Σ m_k u_k² / M_tot), in m/s.
    pub fn velocity_norm(&self, u: &[f64]) -> f64 {
        let s: f64 = u.iter().zip(&self.mass).map(|(uk, mk)| mk * uk * uk).sum();
        (s / self.total_mass).sqrt()
    }
}
