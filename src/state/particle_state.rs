use super::{as_points, as_points_mut};

/// The dynamic state of a particle system: time, positions and velocities.
///
/// Stored as one flat vector `y = (x, v)` of length `2·D·n` so that first-order integrators
/// step it in place; [`State::positions`] and [`State::velocities`] are zero-copy typed views.
#[derive(Clone, Debug, PartialEq)]
pub struct State<const D: usize> {
    /// Current time in seconds.
    pub t: f64,
    y: Vec<f64>,
}

impl<const D: usize> Default for State<D> {
    fn default() -> Self {
        Self { t: 0.0, y: Vec::new() }
    }
}

impl<const D: usize> State<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.y.len() / (2 * D)
    }

    /// True when the state holds no particle.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// The whole first-order state `(x, v)`.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Mutable first-order state `(x, v)`.
    pub fn y_mut(&mut self) -> &mut [f64] {
        &mut self.y
    }

    /// Flat positions `[x0, y0, (z0), x1, …]`.
    pub fn positions_flat(&self) -> &[f64] {
        &self.y[..self.y.len() / 2]
    }

    /// Flat velocities.
    pub fn velocities_flat(&self) -> &[f64] {
        &self.y[self.y.len() / 2..]
    }

    /// Positions as points.
    pub fn positions(&self) -> &[[f64; D]] {
        as_points(self.positions_flat())
    }

    /// Velocities as vectors.
    pub fn velocities(&self) -> &[[f64; D]] {
        as_points(self.velocities_flat())
    }

    /// Mutable positions and velocities at once, as flat slices.
    pub fn split_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        let half = self.y.len() / 2;
        self.y.split_at_mut(half)
    }

    /// Mutable positions as points.
    pub fn positions_mut(&mut self) -> &mut [[f64; D]] {
        as_points_mut(self.split_mut().0)
    }

    /// Mutable velocities as vectors.
    pub fn velocities_mut(&mut self) -> &mut [[f64; D]] {
        as_points_mut(self.split_mut().1)
    }

    /// Appends one particle (re-lays out the flat vector; call between steps only).
    pub(crate) fn push(&mut self, x: [f64; D], v: [f64; D]) {
        let n = self.len();
        let mut y = Vec::with_capacity(2 * D * (n + 1));
        y.extend_from_slice(self.positions_flat());
        y.extend_from_slice(&x);
        y.extend_from_slice(self.velocities_flat());
        y.extend_from_slice(&v);
        self.y = y;
    }

    /// Appends particles `(x, v)` in one re-layout (call between steps only).
    pub(crate) fn extend(&mut self, new: &[([f64; D], [f64; D])]) {
        let n = self.len() + new.len();
        let mut y = Vec::with_capacity(2 * D * n);
        y.extend_from_slice(self.positions_flat());
        new.iter().for_each(|(x, _)| y.extend_from_slice(x));
        y.extend_from_slice(self.velocities_flat());
        new.iter().for_each(|(_, v)| y.extend_from_slice(v));
        self.y = y;
    }

    /// Keeps only the particles for which `keep[i]` is true, in order.
    pub(crate) fn retain(&mut self, keep: &[bool]) {
        let (x, v) = (self.positions(), self.velocities());
        let kept = keep.iter().filter(|&&k| k).count();
        let mut y = Vec::with_capacity(2 * D * kept);
        for (i, p) in x.iter().enumerate() {
            if keep[i] {
                y.extend_from_slice(p);
            }
        }
        for (i, p) in v.iter().enumerate() {
            if keep[i] {
                y.extend_from_slice(p);
            }
        }
        self.y = y;
    }

    /// The flat `(x, v)` resized to `len` coordinates (new ones zero; allocates only when the
    /// length grows past the capacity), for a caller that overwrites all of it.
    pub(crate) fn resize_y(&mut self, len: usize) -> &mut [f64] {
        self.y.resize(len, 0.0);
        &mut self.y
    }

    /// Copies `other` into `self` without reallocating when the sizes agree.
    pub(crate) fn copy_from(&mut self, other: &Self) {
        self.t = other.t;
        self.y.clear();
        self.y.extend_from_slice(&other.y);
    }
}
