//! Helpers shared by the integration tests: scenes, snapshots, a small deterministic RNG and
//! dense linear algebra for one-step maps.
// Each test binary uses a different subset of these helpers.
#![allow(dead_code)]

use stiff::force::{ZeroLengthSpring, ZeroLengthSprings};
use stiff::prelude::*;

/// Unit round-off of f64 (half the machine epsilon).
pub const U: f64 = f64::EPSILON / 2.0;

/// Gravity of 9.81 m/s² along −(last axis).
pub fn down<const D: usize>() -> [f64; D] {
    let mut g = [0.0; D];
    g[D - 1] = -9.81;
    g
}

/// splitmix64: a tiny deterministic generator so tests need no RNG crate and never flake.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Determinant by Gaussian elimination with partial pivoting.
pub fn det(mut a: Vec<Vec<f64>>) -> f64 {
    let n = a.len();
    let mut d = 1.0;
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap();
        if a[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            a.swap(p, c);
            d = -d;
        }
        d *= a[c][c];
        let (upper, lower) = a.split_at_mut(c + 1);
        let pivot = &upper[c];
        for row in lower {
            let f = row[c] / pivot[c];
            for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
        }
    }
    d
}

/// The exact bits of a system's time and flat state, for "left exactly as before" checks.
pub fn snapshot<const D: usize>(sys: &ParticleSystem<D>) -> (u64, Vec<u64>) {
    (sys.time().to_bits(), sys.state().y().iter().map(|c| c.to_bits()).collect())
}

/// A hanging chain: particle 0 pinned at the origin, `n` free particles of mass `m` joined by
/// Hookean springs (stiffness `k`, rest length `rest`, damping `kd`), gravity along −(last
/// axis). The chain starts straight at 40° from the vertical, in the plane of axes 0 and D−1,
/// at rest length, with a small out-of-plane velocity in 3D so the motion is not planar.
pub fn pendulum_chain<const D: usize>(n: usize, m: f64, k: f64, rest: f64, kd: f64) -> ParticleSystem<D> {
    let mut sys = ParticleSystem::<D>::new();
    let top = sys.add_pinned([0.0; D]).unwrap();
    let (s, c) = 40f64.to_radians().sin_cos();
    let mut springs = HookeanSprings::new();
    let mut prev = top;
    for i in 1..=n {
        let mut x = [0.0; D];
        x[0] = i as f64 * rest * s;
        x[D - 1] = -(i as f64) * rest * c;
        let mut v = [0.0; D];
        if D == 3 {
            v[1] = 0.3 * i as f64;
        }
        let p = sys.add_particle(x, v, m).unwrap();
        springs.add(HookeanSpring { i: prev, j: p, stiffness: k, rest_length: rest, damping: kd });
        prev = p;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::new(down::<D>()))).unwrap();
    sys
}

/// Max-norm distance between two flat states.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

mod random_scenes;
pub mod watched;
// Not every test binary uses the random scenes.
#[allow(unused_imports)]
pub use random_scenes::*;

// ---- Scenes of the implicit-integrator tests, benchmark and example. ----

/// The hanging cloth of the implicit tests, the implicit benchmark and the README's implicit
/// figures: [`Cloth`] with structural, shear **and bend** springs all of stiffness `k`
/// (the library's default bend stiffness is 0.1·k), total drag `drag` kg/s, two corners of
/// the y = 1 edge pinned, 1 kg, gravity along −z.
pub fn cloth(n: usize, k: f64, drag: f64) -> ParticleSystem<3> {
    cloth_scaled(n, k, drag, 1.0)
}

/// [`cloth`] with every spring's rest length multiplied by `rest_scale` (> 1: compressed).
pub fn cloth_scaled(n: usize, k: f64, drag: f64, rest_scale: f64) -> ParticleSystem<3> {
    Cloth::new(n).stiffness(k).bend_stiffness(k).drag(drag).rest_length_scale(rest_scale).build().unwrap()
}

/// Linear 3-D cloth: zero-length springs between grid neighbours, two corners on anchors,
/// gravity and drag. K and D are constant.
pub fn linear_cloth(n: usize) -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    let dx = 1.0 / (n - 1) as f64;
    let m = 1.0 / (n * n) as f64;
    for j in 0..n {
        for i in 0..n {
            sys.add_particle([i as f64 * dx, j as f64 * dx, 0.0], [0.0; 3], m).unwrap();
        }
    }
    let mut springs = ZeroLengthSprings::default();
    for j in 0..n {
        for i in 0..n {
            if i + 1 < n {
                springs.add(ZeroLengthSpring { i: j * n + i, j: j * n + i + 1, stiffness: 1e3 });
            }
            if j + 1 < n {
                springs.add(ZeroLengthSpring { i: j * n + i, j: (j + 1) * n + i, stiffness: 1e3 });
            }
        }
    }
    let mut anchors = AnchorSprings::default();
    anchors.add(AnchorSpring { particle: n * (n - 1), anchor: [0.0, 1.0, 0.0], stiffness: 1e4 });
    anchors.add(AnchorSpring { particle: n * n - 1, anchor: [1.0, 1.0, 0.0], stiffness: 1e4 });
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(anchors)).unwrap();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    sys.add_force(Box::new(Drag::new(0.01))).unwrap();
    sys
}

/// A 2-D chain of `n` particles of mass `m` hanging from a pinned point by Hookean springs of
/// stiffness `k` and rest length `l`, released horizontally (so it swings and stretches:
/// nonlinear), under gravity, with optional drag.
pub fn swinging_chain(n: usize, k: f64, m: f64, l: f64, drag: f64) -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let top = sys.add_pinned([0.0, 0.0]).unwrap();
    let mut springs = HookeanSprings::new();
    let mut prev = top;
    for i in 1..=n {
        let p = sys.add_particle([i as f64 * l, 0.0], [0.0; 2], m).unwrap();
        springs.add(HookeanSpring { i: prev, j: p, stiffness: k, rest_length: l, damping: 0.0 });
        prev = p;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth_2d())).unwrap();
    if drag > 0.0 {
        sys.add_force(Box::new(Drag::new(drag))).unwrap();
    }
    sys
}

/// One particle of mass `m` on an anchor spring of stiffness `k` at the origin: the harmonic
/// oscillator ω = √(k/m), in 1-D (D = 1).
pub fn oscillator(k: f64, m: f64, x0: f64, v0: f64) -> ParticleSystem<1> {
    let mut sys = ParticleSystem::<1>::new();
    let p = sys.add_particle([x0], [v0], m).unwrap();
    let mut anchors = AnchorSprings::default();
    anchors.add(AnchorSpring { particle: p, anchor: [0.0], stiffness: k });
    sys.add_force(Box::new(anchors)).unwrap();
    sys
}

/// Newton options with tight tolerances for accuracy tests.
pub fn tight() -> NewtonOptions {
    NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-13).update_rtol(1e-10).update_atol(1e-12)
}

/// Default Newton options with the absolute tolerances at zero, for runs whose state decays
/// below any fixed absolute tolerance (the relative tests still apply).
pub fn relative_only() -> NewtonOptions {
    NewtonOptions::default().residual_atol(0.0).update_atol(0.0)
}
