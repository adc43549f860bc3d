//! All-pairs inverse-square forces: Newtonian gravitation and Coulomb electrostatics.
//!
//! Both share one Plummer-softened kernel. For a pair (i, j) with r = x_j − x_i and
//! s = |r|² + ε²: f_i = s_ij·r/s^{3/2} = −f_j, U_ij = −s_ij/√s, and
//! ∂f_i/∂x_i = −(s_ij/s^{3/2})(I − 3rrᵀ/s) = ∂f_j/∂x_j = −∂f_i/∂x_j (symmetric; Plummer 1911,
//! Aarseth, *Gravitational N-Body Simulations* §2). The cost is O(n²) per evaluation and the
//! declared Jacobian is dense among the participating particles.
//!
//! Forces and energies are summed in deterministic chunks (see [`Parallelism`]): with
//! [`Parallelism::Rayon`] they run on rayon's pool and the result is bitwise identical to
//! [`Parallelism::Sequential`]. Each pair is evaluated once per sum (both reactions).

use super::all_pairs::{self, PairScratch, Parallelism, Participants};
use super::math::{dot, identity_plus_outer, sub};
use super::{EvalContext, Force, ForceError, ForceProperties};
use crate::assembly::{BlockDeclarer, JacobianWriter};

/// r = x_j − x_i and s = |r|² + ε², or `None` for a coincident pair with ε = 0 (the direction
/// is undefined and the pair contributes nothing).
#[inline]
fn separation<const D: usize>(xi: &[f64; D], xj: &[f64; D], eps2: f64) -> Option<([f64; D], f64)> {
    let r = sub(xj, xi);
    let s = dot(&r, &r) + eps2;
    (s > 0.0).then_some((r, s))
}

/// ∂f_i/∂x_i = −c(I − 3rrᵀ/s), c = s_ij/s^{3/2}; the pair's other blocks follow from
/// [`JacobianWriter::add_pair_stiffness`].
#[inline]
fn pair_stiffness<const D: usize>(r: &[f64; D], s: f64, s_ij: f64) -> [[f64; D]; D] {
    let c = s_ij / (s * s.sqrt());
    identity_plus_outer(-c, 3.0 * c / s, r, r)
}

/// The particle of participant `a`: `list[a]`, or `a` itself.
#[inline]
fn particle_of(list: Option<&[usize]>, a: usize) -> usize {
    list.map_or(a, |l| l[a])
}

/// Declares the Jacobian of an all-pairs interaction among participants `0..count` (particle
/// `list[a]` or `a`) that `keep`: first one diagonal block (i, i) per kept participant, then the
/// blocks (i, j), (j, i) of every kept pair a < b. That is m + m(m − 1) blocks for m kept
/// participants, against 2m² for [`BlockDeclarer::pair`] on every pair (which repeats each
/// diagonal block m − 1 times).
fn declare_all_pairs(blocks: &mut BlockDeclarer, list: Option<&[usize]>, count: usize, keep: impl Fn(usize) -> bool) {
    for a in 0..count {
        let i = particle_of(list, a);
        if keep(i) {
            blocks.block(i, i);
        }
    }
    for a in 0..count {
        let i = particle_of(list, a);
        if !keep(i) {
            continue;
        }
        for b in a + 1..count {
            let j = particle_of(list, b);
            if keep(j) {
                blocks.block(i, j);
                blocks.block(j, i);
            }
        }
    }
}

/// Visits the kept pairs in the order of [`declare_all_pairs`] as (i, j, diagonal block of i,
/// diagonal block of j, block (i, j)); block (j, i) is the next one.
fn for_each_declared_pair(
    list: Option<&[usize]>,
    count: usize,
    keep: impl Fn(usize) -> bool,
    mut visit: impl FnMut(usize, usize, usize, usize, usize),
) {
    let kept = (0..count).filter(|&a| keep(particle_of(list, a))).count();
    let mut off = kept;
    let mut da = 0;
    for a in 0..count {
        let i = particle_of(list, a);
        if !keep(i) {
            continue;
        }
        let mut db = da + 1;
        for b in a + 1..count {
            let j = particle_of(list, b);
            if keep(j) {
                visit(i, j, da, db, off);
                off += 2;
                db += 1;
            }
        }
        da += 1;
    }
}

/// Adds a pair's stiffness block S = ∂f_i/∂x_i to its diagonal blocks and −S to its
/// off-diagonal ones (the blocks of [`declare_all_pairs`]), when either particle is free.
#[inline]
fn add_pair_blocks<const D: usize>(
    jac: &mut JacobianWriter<'_, D>,
    (di, dj, off): (usize, usize, usize),
    block: impl FnOnce() -> Option<[[f64; D]; D]>,
) {
    if !(jac.is_active(di) || jac.is_active(dj)) {
        return;
    }
    if let Some(k) = block() {
        let neg: [[f64; D]; D] = std::array::from_fn(|r| std::array::from_fn(|c| -k[r][c]));
        jac.add_stiffness(di, &k);
        jac.add_stiffness(dj, &k);
        jac.add_stiffness(off, &neg);
        jac.add_stiffness(off + 1, &neg);
    }
}

/// Newtonian gravitation between all pairs of particles, Plummer-softened.
///
/// f_i = G m_i m_j (x_j − x_i)/(|x_j − x_i|² + ε²)^{3/2} (attractive), f_j = −f_i,
/// U = −G m_i m_j/√(|x_j − x_i|² + ε²); K is symmetric (see the module docs). The masses are the
/// system's particle masses: a pinned or kinematic source gets its mass from
/// [`crate::system::ParticleSystem::set_mass`] (such particles are created with 1 kg).
#[derive(Clone, Debug, PartialEq)]
pub struct Gravitation {
    /// Gravitational constant G in m³/(kg·s²) (SI: [`Gravitation::G_SI`]).
    pub g_constant: f64,
    /// Softening length ε in m (0 for the exact point-mass law).
    pub softening: f64,
    /// The participating particles; `None` means every particle of the system, including
    /// ones added after the force.
    pub particles: Option<Vec<usize>>,
    /// Threads for forces and energy (default [`Parallelism::Rayon`] with the `rayon` feature;
    /// the results do not depend on it).
    pub parallelism: Parallelism,
    scratch: PairScratch,
}

impl Gravitation {
    /// The Newtonian constant of gravitation, 6.674 30 × 10⁻¹¹ m³/(kg·s²) (CODATA 2018).
    pub const G_SI: f64 = 6.674_30e-11;

    /// Gravitation with constant `g_constant` and softening `softening` between all particles.
    pub fn new(g_constant: f64, softening: f64) -> Self {
        Self {
            g_constant,
            softening,
            particles: None,
            parallelism: Parallelism::default(),
            scratch: PairScratch::default(),
        }
    }

    /// Restricts the interaction to the listed particles (each listed once).
    pub fn among(mut self, particles: Vec<usize>) -> Self {
        self.particles = Some(particles);
        self
    }

    /// Sets how forces and energies are spread over threads.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    fn participants<'a>(&'a self, masses: &'a [f64]) -> Participants<'a> {
        let list = self.particles.as_deref();
        Participants {
            list,
            count: list.map_or(masses.len(), <[usize]>::len),
            weight: masses,
            coupling: self.g_constant,
            eps2: self.softening * self.softening,
        }
    }
}

const GRAVITATION: &str = "gravitation";

impl<const D: usize> Force<D> for Gravitation {
    fn name(&self) -> &str {
        GRAVITATION
    }

    // f_i = Σ_j G·m_i·m_j·r/s^{3/2}: masses cannot be gradient parameters with this force.
    fn mass_dependence(&self) -> super::MassDependence {
        super::MassDependence::NotDifferentiable
    }

    fn properties(&self) -> ForceProperties {
        ForceProperties { conservative: true, symmetric_jacobian: true, has_jacobian: true, ..Default::default() }
    }

    fn validate(&self, n: usize) -> Result<(), ForceError> {
        ForceError::check(GRAVITATION, 0, "g_constant", self.g_constant, self.g_constant >= 0.0, ">= 0")?;
        ForceError::check(GRAVITATION, 0, "softening", self.softening, self.softening >= 0.0, ">= 0")?;
        if let Some(list) = &self.particles {
            let mut seen = vec![false; n];
            for (e, &p) in list.iter().enumerate() {
                ForceError::check_particle(GRAVITATION, e, p, n)?;
                if std::mem::replace(&mut seen[p], true) {
                    return Err(ForceError::DuplicateParticle { force: GRAVITATION.into(), element: e, particle: p });
                }
            }
        }
        Ok(())
    }

    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        all_pairs::add_forces(&self.participants(ctx.masses), ctx.x, f, &self.scratch, self.parallelism);
    }

    fn potential_energy(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        Some(all_pairs::potential_energy(&self.participants(ctx.masses), ctx.x, self.parallelism))
    }

    fn declare_jacobian(&self, blocks: &mut BlockDeclarer) {
        let list = self.particles.as_deref();
        let count = list.map_or_else(|| blocks.n_particles(), <[usize]>::len);
        declare_all_pairs(blocks, list, count, |_| true);
    }

    fn add_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        let eps2 = self.softening * self.softening;
        let list = self.particles.as_deref();
        let count = list.map_or(ctx.x.len(), <[usize]>::len);
        for_each_declared_pair(
            list,
            count,
            |_| true,
            |i, j, di, dj, off| {
                add_pair_blocks(jac, (di, dj, off), || {
                    let (r, s) = separation(&ctx.x[i], &ctx.x[j], eps2)?;
                    Some(pair_stiffness(&r, s, self.g_constant * ctx.masses[i] * ctx.masses[j]))
                });
            },
        );
    }

    fn remap_particles(&mut self, new_index: &[Option<usize>]) {
        if let Some(list) = &mut self.particles {
            list.retain_mut(|p| match new_index[*p] {
                Some(q) => {
                    *p = q;
                    true
                }
                None => false,
            });
        }
    }
}

/// Coulomb electrostatics between all pairs of charged particles, Plummer-softened.
///
/// f_i = −k_e q_i q_j (x_j − x_i)/(|x_j − x_i|² + ε²)^{3/2} (like charges repel), f_j = −f_i,
/// U = k_e q_i q_j/√(|x_j − x_i|² + ε²); K is symmetric (see the module docs). Particles with
/// q = 0 take no part (and get no Jacobian blocks).
#[derive(Clone, Debug, PartialEq)]
pub struct Coulomb {
    /// Coulomb constant k_e = 1/(4πε₀) in N·m²/C² (SI: [`Coulomb::K_E_SI`]).
    pub k_e: f64,
    /// Softening length ε in m.
    pub softening: f64,
    /// Charge q_p of every particle p, in C; one entry per particle. Particles added after the
    /// force is added are neutral until the force is replaced.
    pub charges: Vec<f64>,
    /// Threads for forces and energy (default [`Parallelism::Rayon`] with the `rayon` feature;
    /// the results do not depend on it).
    pub parallelism: Parallelism,
    scratch: PairScratch,
}

impl Coulomb {
    /// The Coulomb constant 1/(4πε₀) = 8.987 551 792 3 × 10⁹ N·m²/C² (CODATA 2018).
    pub const K_E_SI: f64 = 8.987_551_792_3e9;

    /// Electrostatics with constant `k_e`, softening `softening` and one charge per particle.
    pub fn new(k_e: f64, softening: f64, charges: Vec<f64>) -> Self {
        Self { k_e, softening, charges, parallelism: Parallelism::default(), scratch: PairScratch::default() }
    }

    /// Sets how forces and energies are spread over threads.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// The charged particles among the first `n`, with s_ij = −k_e q_i q_j.
    fn participants(&self, n: usize) -> Participants<'_> {
        Participants {
            list: None,
            count: self.charges.len().min(n),
            weight: &self.charges,
            coupling: -self.k_e,
            eps2: self.softening * self.softening,
        }
    }
}

const COULOMB: &str = "coulomb";

impl<const D: usize> Force<D> for Coulomb {
    fn name(&self) -> &str {
        COULOMB
    }

    fn properties(&self) -> ForceProperties {
        ForceProperties { conservative: true, symmetric_jacobian: true, has_jacobian: true, ..Default::default() }
    }

    fn validate(&self, n: usize) -> Result<(), ForceError> {
        ForceError::check(COULOMB, 0, "k_e", self.k_e, self.k_e >= 0.0, ">= 0")?;
        ForceError::check(COULOMB, 0, "softening", self.softening, self.softening >= 0.0, ">= 0")?;
        if self.charges.len() != n {
            return Err(ForceError::CountMismatch {
                force: COULOMB.into(),
                quantity: "charges",
                expected: n,
                found: self.charges.len(),
            });
        }
        for (p, &q) in self.charges.iter().enumerate() {
            ForceError::check(COULOMB, p, "charge", q, true, "finite")?;
        }
        Ok(())
    }

    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        all_pairs::add_forces(&self.participants(ctx.x.len()), ctx.x, f, &self.scratch, self.parallelism);
    }

    fn potential_energy(&self, ctx: &EvalContext<'_, D>) -> Option<f64> {
        Some(all_pairs::potential_energy(&self.participants(ctx.x.len()), ctx.x, self.parallelism))
    }

    fn declare_jacobian(&self, blocks: &mut BlockDeclarer) {
        let count = self.charges.len().min(blocks.n_particles());
        declare_all_pairs(blocks, None, count, |p| self.charges[p] != 0.0);
    }

    fn add_jacobian(&self, ctx: &EvalContext<'_, D>, jac: &mut JacobianWriter<'_, D>) {
        let eps2 = self.softening * self.softening;
        let q = &self.charges;
        let count = q.len().min(ctx.x.len());
        for_each_declared_pair(
            None,
            count,
            |p| q[p] != 0.0,
            |i, j, di, dj, off| {
                add_pair_blocks(jac, (di, dj, off), || {
                    let (r, s) = separation(&ctx.x[i], &ctx.x[j], eps2)?;
                    Some(pair_stiffness(&r, s, -self.k_e * q[i] * q[j]))
                });
            },
        );
    }

    fn remap_particles(&mut self, new_index: &[Option<usize>]) {
        let mut p = 0;
        self.charges.retain(|_| {
            p += 1;
            new_index.get(p - 1).is_some_and(Option::is_some)
        });
    }
}
