use super::topology::FrameTopology;
use crate::state::ParticleKind;
use crate::system::ParticleSystem;

/// [`Frame::kinds`] code of a free particle.
pub const KIND_FREE: u8 = 0;
/// [`Frame::kinds`] code of a pinned particle.
pub const KIND_PINNED: u8 = 1;
/// [`Frame::kinds`] code of a kinematic particle.
pub const KIND_KINEMATIC: u8 = 2;

/// One frame: the particles at one time, in 3D (2D systems get z = 0), with the strain of
/// every edge of the topology.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Simulated time in s.
    pub time: f64,
    /// Positions in m.
    pub positions: Vec<[f64; 3]>,
    /// Velocities in m/s.
    pub velocities: Vec<[f64; 3]>,
    /// Kinetic energy ½m|v|² of each particle in J (0 for pinned and kinematic ones, which
    /// the energy ledger does not count either).
    pub kinetic_energy: Vec<f64>,
    /// [`KIND_FREE`], [`KIND_PINNED`] or [`KIND_KINEMATIC`] per particle.
    pub kinds: Vec<u8>,
    /// Strain (ℓ − L)/L of each edge of the topology (0 where L = 0 or an endpoint is missing).
    pub strain: Vec<f64>,
}

fn lift<const D: usize>(p: &[f64; D]) -> [f64; 3] {
    std::array::from_fn(|r| if r < D { p[r] } else { 0.0 })
}

impl Frame {
    /// The frame of `sys` now, with strains of `topology`'s edges.
    pub fn of_system<const D: usize>(sys: &ParticleSystem<D>, topology: &FrameTopology) -> Self {
        let positions: Vec<[f64; 3]> = sys.positions().iter().map(lift).collect();
        let velocities: Vec<[f64; 3]> = sys.velocities().iter().map(lift).collect();
        let model = sys.model();
        let kinds = model
            .kinds()
            .iter()
            .map(|k| match k {
                ParticleKind::Free => KIND_FREE,
                ParticleKind::Pinned => KIND_PINNED,
                ParticleKind::Kinematic(_) => KIND_KINEMATIC,
            })
            .collect::<Vec<_>>();
        let kinetic_energy = velocities
            .iter()
            .zip(model.masses())
            .zip(&kinds)
            .map(|((v, &m), &k)| if k == KIND_FREE { 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) } else { 0.0 })
            .collect();
        let strain = topology.strains(&positions);
        Self { time: sys.time(), positions, velocities, kinetic_energy, kinds, strain }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True without particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// True when every coordinate is finite.
    pub fn is_finite(&self) -> bool {
        self.positions.iter().flatten().all(|c| c.is_finite())
    }
}
