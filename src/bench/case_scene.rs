//! The scene of a benchmark case: a [`SceneFile`] (from [`crate::scene::library`] where the
//! library has it) with what the suite knows about it exactly.
//!
//! The only scene built here is the single oscillator, x'' + c·x' + ω²x = 0 for a unit mass on
//! a zero-length anchor spring (k = ω²) with linear drag c, which the library does not have.

use crate::scene::library::{chain_highest_frequency, ChainOptions, OscillatorBank};
use crate::scene::{AnchorSpec, AnchorsSpec, DragSpec, ForceSpec, ParticleSpec, RunSpec, SceneError, SceneFile};
use crate::system::ParticleSystem;

/// A closed-form solution of a linear scene.
#[derive(Clone, Debug, PartialEq)]
pub enum ExactSolution {
    /// The scene of [`OscillatorBank::scene`].
    Bank(OscillatorBank),
    /// The single oscillator of [`oscillator_scene`] (motion along x).
    Oscillator {
        /// ω in rad/s.
        omega: f64,
        /// Drag c in 1/s (unit mass).
        drag: f64,
        /// x(0) in m.
        x0: f64,
    },
}

impl ExactSolution {
    /// Exact positions of every particle at t.
    pub fn positions(&self, t: f64) -> Vec<[f64; 3]> {
        match self {
            Self::Bank(bank) => bank.exact(t).0.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
            &Self::Oscillator { omega, drag, x0 } => vec![[damped_oscillator(omega, drag, x0, 0.0, t).0, 0.0, 0.0]],
        }
    }
}

/// A case's scene.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseScene {
    /// The scene file (3-D).
    pub file: SceneFile,
    /// Its closed-form solution, when it is linear with one.
    pub exact: Option<ExactSolution>,
    /// The chain's options, for docs/oracles.md's top frequency.
    pub chain: Option<ChainOptions>,
    /// The single oscillator (ω, c), for exact energy factors.
    pub oscillator: Option<(f64, f64)>,
}

impl CaseScene {
    /// A scene without closed forms.
    pub fn plain(file: SceneFile) -> Self {
        Self { file, exact: None, chain: None, oscillator: None }
    }

    /// The scene's JSON (what the reference cache key hashes).
    pub fn to_json(&self) -> String {
        self.file.to_json_string()
    }

    /// Builds the particle system.
    pub fn build(&self) -> Result<ParticleSystem<3>, SceneError> {
        self.file.build::<3>().map(|(sys, _)| sys)
    }

    /// Exact positions at t, when known.
    pub fn exact_positions(&self, t: f64) -> Option<Vec<[f64; 3]>> {
        self.exact.as_ref().map(|e| e.positions(t))
    }

    /// Top angular frequency of the chain (docs/oracles.md, one end fixed):
    /// ω_max = 2√(k/m)·sin((2N − 1)π / (2(2N + 1))) with N free particles.
    pub fn chain_omega_max(&self) -> Option<f64> {
        self.chain.as_ref().map(chain_highest_frequency)
    }

    /// Number of particles (free and pinned).
    pub fn n_particles(&self) -> usize {
        self.file.n_particles()
    }
}

/// One unit mass at (x₀, 0, 0) on a zero-length anchor spring at the origin with k = ω², and
/// linear drag c when c > 0.
pub fn oscillator_scene(omega: f64, drag: f64, x0: f64) -> CaseScene {
    let mut forces = vec![ForceSpec::Anchors(AnchorsSpec {
        anchors: vec![AnchorSpec { particle: 0, anchor: vec![0.0; 3], stiffness: omega * omega }],
    })];
    if drag > 0.0 {
        forces.push(ForceSpec::Drag(DragSpec { coefficient: drag, wind: None }));
    }
    let file = SceneFile {
        dimension: 3,
        description: Some(format!("oscillator x'' + {drag}x' + {}x = 0, x(0) = {x0}", omega * omega)),
        particles: vec![ParticleSpec { position: vec![x0, 0.0, 0.0], mass: Some(1.0), ..ParticleSpec::default() }],
        forces,
        run: RunSpec { integrator: "rk4".into(), dt: 0.01 / omega, t_end: 20.0 / omega, output_interval: None },
    };
    CaseScene {
        file,
        exact: Some(ExactSolution::Oscillator { omega, drag, x0 }),
        chain: None,
        oscillator: Some((omega, drag)),
    }
}

/// Exact solution (x(t), v(t)) of x'' + c·x' + ω²x = 0 from (x₀, v₀): underdamped,
/// critically damped or overdamped.
pub fn damped_oscillator(omega: f64, c: f64, x0: f64, v0: f64, t: f64) -> (f64, f64) {
    let a = c / 2.0;
    let disc = omega * omega - a * a;
    let decay = (-a * t).exp();
    if disc > 0.0 {
        let wd = disc.sqrt();
        let (s, co) = (wd * t).sin_cos();
        let b = (v0 + a * x0) / wd;
        let x = decay * (x0 * co + b * s);
        let v = decay * ((b * wd - a * x0) * co - (x0 * wd + a * b) * s);
        (x, v)
    } else if disc == 0.0 {
        let b = v0 + a * x0;
        (decay * (x0 + b * t), decay * (b - a * (x0 + b * t)))
    } else {
        let r = (-disc).sqrt();
        let (l1, l2) = (-a + r, -a - r);
        // x = p·e^{l1 t} + q·e^{l2 t} with p + q = x0, l1 p + l2 q = v0.
        let p = (v0 - l2 * x0) / (l1 - l2);
        let q = x0 - p;
        ((l1 * t).exp() * p + (l2 * t).exp() * q, l1 * (l1 * t).exp() * p + l2 * (l2 * t).exp() * q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damped_oscillator_solves_the_ode() {
        // Central differences of the closed form (amplitude ≤ 1): truncation δ²/6·ω³ for x' and
        // δ²/12·ω⁴ for x''; rounding ≈ 4·1.1e-16/δ² ≈ 5e-8 for x''.
        let d = 1e-4;
        for (w, c) in [(1.0f64, 0.4), (1.0, 2.0), (1.0, 3.0), (5.0, 0.0)] {
            for t in [0.3, 1.7] {
                let x = |t| damped_oscillator(w, c, 0.7, -0.2, t).0;
                let xdd = (x(t + d) - 2.0 * x(t) + x(t - d)) / (d * d);
                let v = damped_oscillator(w, c, 0.7, -0.2, t).1;
                let xd = (x(t + d) - x(t - d)) / (2.0 * d);
                assert!((xdd + c * v + w * w * x(t)).abs() < 1e-9 * w.powi(4) + 1e-7, "w={w} c={c}");
                assert!((xd - v).abs() < 2e-9 * w.powi(3) + 1e-11, "w={w} c={c}");
            }
            assert_eq!(damped_oscillator(w, c, 0.7, -0.2, 0.0).0, 0.7);
        }
    }

    #[test]
    fn oscillator_scene_builds() {
        let s = oscillator_scene(1.0, 0.4, 1.0);
        let sys = s.build().unwrap();
        assert_eq!(sys.len(), 1);
        assert_eq!(s.exact_positions(0.0).unwrap(), vec![[1.0, 0.0, 0.0]]);
    }
}
