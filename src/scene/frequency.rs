//! An upper bound on a scene's highest frequency, for choosing stable explicit step sizes.

use super::file::SceneFile;
use super::forces::ForceSpec;

impl SceneFile {
    /// Upper bound ω̄ on the highest angular frequency (rad/s) of the springs, from the block
    /// Gershgorin theorem on M⁻¹K (Feingold & Varga 1962): ω_max² ≤ max over free i of
    /// (Σ_{springs at i} k + Σ_{anchors at i} k + Σ_{springs from i to a free j} k) / m_i, with
    /// contact counted as an anchor of stiffness k per obstacle (its normal stiffness ψ″ ≤ k).
    ///
    /// Exact for spring blocks of spectral norm ≤ k: Hookean springs between rest length and
    /// twice it (‖∂f/∂x‖ = k·max(1, |1 − L/ℓ|)), zero-length and anchor springs always. Damping,
    /// drag and gravity are not included. 0 when no free particle is attached to a spring;
    /// invalid indices and masses are skipped (the builder reports them).
    pub fn frequency_bound(&self) -> f64 {
        let n = self.particles.len();
        let free: Vec<bool> = self.particles.iter().map(|p| !p.pinned && p.kinematic.is_none()).collect();
        let mut row = vec![0.0; n];
        let mut add = |i: usize, j: Option<usize>, k: f64| {
            if i < n && free[i] {
                row[i] += k;
                if j.is_some_and(|j| j < n && free[j]) {
                    row[i] += k;
                }
            }
        };
        for force in &self.forces {
            match force {
                ForceSpec::Springs(s) => s.springs.iter().for_each(|s| {
                    add(s.i, Some(s.j), s.stiffness);
                    add(s.j, Some(s.i), s.stiffness);
                }),
                ForceSpec::ZeroLengthSprings(s) => s.springs.iter().for_each(|s| {
                    add(s.i, Some(s.j), s.stiffness);
                    add(s.j, Some(s.i), s.stiffness);
                }),
                ForceSpec::Anchors(a) => a.anchors.iter().for_each(|a| add(a.particle, None, a.stiffness)),
                // A particle may press on every obstacle at once, each with normal stiffness ≤ k.
                ForceSpec::Contact(c) => {
                    let k = c.stiffness * c.obstacles.len() as f64;
                    (0..n).for_each(|i| add(i, None, k));
                }
                ForceSpec::Gravity(_) | ForceSpec::Drag(_) => {}
            }
        }
        let max_ratio = self
            .particles
            .iter()
            .zip(&row)
            .filter_map(|(p, &r)| p.mass.filter(|&m| m > 0.0 && r > 0.0).map(|m| r / m))
            .fold(0.0, f64::max);
        max_ratio.sqrt()
    }
}
