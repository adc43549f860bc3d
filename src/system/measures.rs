//! Quantities users read off a particle system between steps: the bounding box, the largest
//! displacement from a reference configuration, and the kinetic energy of each particle.

use super::ParticleSystem;

impl<const D: usize> ParticleSystem<D> {
    /// The smallest axis-aligned box holding every particle, as (min, max) corners; `None` for
    /// an empty system.
    ///
    /// ```
    /// use stiff::prelude::*;
    ///
    /// let cloth = Cloth::new(5).build()?;
    /// assert_eq!(cloth.bounding_box(), Some(([0.0, 0.0, 0.0], [1.0, 1.0, 0.0])));
    /// # Ok::<(), stiff::scene::library::BuildError>(())
    /// ```
    pub fn bounding_box(&self) -> Option<([f64; D], [f64; D])> {
        let (first, rest) = self.positions().split_first()?;
        Some(rest.iter().fold((*first, *first), |(lo, hi), x| {
            (std::array::from_fn(|r| lo[r].min(x[r])), std::array::from_fn(|r| hi[r].max(x[r])))
        }))
    }

    /// The particle that moved farthest from `reference` (positions in the same order, e.g. a
    /// copy of [`ParticleSystem::positions`] taken earlier) and its Euclidean distance
    /// maxᵢ |xᵢ − refᵢ|; `None` when the system is empty or `reference` has another length
    /// (particles were added or removed since).
    ///
    /// ```
    /// use stiff::prelude::*;
    ///
    /// let mut cloth = Cloth::new(6).stiffness(1e3).build()?;
    /// let start = cloth.positions().to_vec();
    /// cloth.run_until(&mut BackwardEuler::default(), 0.01, 0.1, |_, _| {})?;
    /// let (particle, distance) = cloth.max_displacement(&start).unwrap();
    /// assert!(distance > 0.01 && cloth.model().kinds()[particle].is_free());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn max_displacement(&self, reference: &[[f64; D]]) -> Option<(usize, f64)> {
        if reference.len() != self.len() {
            return None;
        }
        let dist = |(a, b): (&[f64; D], &[f64; D])| a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt();
        self.positions().iter().zip(reference).map(dist).enumerate().max_by(|(_, a), (_, b)| a.total_cmp(b))
    }

    /// ½ mᵢ|vᵢ|² of every particle, in particle order, into `out` (cleared first; 0 for
    /// pinned and kinematic particles, whose motion is prescribed). The sum is
    /// [`EnergyReport::kinetic`](super::EnergyReport::kinetic).
    ///
    /// ```
    /// use stiff::prelude::*;
    ///
    /// let mut sys = ParticleSystem::<2>::new();
    /// sys.add_particle([0.0, 0.0], [3.0, 4.0], 2.0)?;
    /// sys.add_pinned([1.0, 0.0])?;
    /// let mut ke = Vec::new();
    /// sys.kinetic_energies(&mut ke);
    /// assert_eq!(ke, [25.0, 0.0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn kinetic_energies(&self, out: &mut Vec<f64>) {
        out.clear();
        let model = self.model();
        out.extend(self.velocities().iter().zip(model.kinds()).zip(model.masses()).map(|((v, kind), &m)| {
            if kind.is_free() {
                0.5 * m * v.iter().map(|c| c * c).sum::<f64>()
            } else {
                0.0
            }
        }));
    }
}
