use super::{last_axis, RunOptions};
use crate::scene::file::{ParticleSpec, RunSpec, SceneFile};
use crate::scene::forces::{DragSpec, ForceSpec, GravitySpec, SpringSpec, SpringsSpec};
use crate::scene::SceneSize;

/// Options of [`hanging_cloth`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClothOptions {
    /// Particles per side n (default 32; values below 2 are taken as 2).
    pub n: usize,
    /// Stiffness k of structural and shear springs in N/m (default 1e4); bend springs get 0.1·k.
    pub stiffness: f64,
    /// Along-spring damping k_d of every spring in N·s/m (default 0).
    pub damping: f64,
    /// Total drag coefficient in kg/s, spread evenly over the particles (default 0.1: light —
    /// a terminal speed of about 100 m/s for the 1 kg cloth).
    pub drag: f64,
    /// Total mass in kg, spread evenly over the n² particles (default 1).
    pub mass: f64,
    /// Gravitational acceleration along −z in m/s² (default 9.81).
    pub gravity: f64,
    /// Run section (default [`RunOptions::default`]: symplectic Euler at a stable step, 1 s).
    pub run: RunOptions,
}

impl Default for ClothOptions {
    fn default() -> Self {
        Self { n: 32, stiffness: 1e4, damping: 0.0, drag: 0.1, mass: 1.0, gravity: 9.81, run: RunOptions::default() }
    }
}

impl ClothOptions {
    /// Particles n² and springs 2n(n−1) + 2(n−1)² + 2n(n−2) of [`hanging_cloth`] with these
    /// options, or `None` when they overflow `usize` (check before generating a large cloth).
    pub fn size(&self) -> Option<SceneSize> {
        let n = self.n.max(2);
        let particles = n.checked_mul(n)?;
        let structural = n.checked_mul(n - 1)?.checked_mul(2)?;
        let shear = (n - 1).checked_mul(n - 1)?.checked_mul(2)?;
        let bend = n.checked_mul(n - 2)?.checked_mul(2)?;
        let springs = structural.checked_add(shear)?.checked_add(bend)?;
        Some(SceneSize { particles, springs })
    }
}

/// A square cloth, 1 m on a side, hanging from two corners.
///
/// n×n particles on a grid in the horizontal xy-plane at z = 0 with spacing 1/(n − 1);
/// particle (row r, column c) has index r·n + c and sits at (c, r, 0)/(n − 1). The corners of
/// the edge r = 0 (particles 0 and n − 1) are pinned. Springs, with rest lengths equal to the
/// initial distances: structural (to the right and below neighbours, k), shear (both
/// diagonals of every cell, k) and bend (two apart along rows and columns, 0.1·k), in that
/// order in one `springs` force — 2n(n−1) + 2(n−1)² + 2n(n−2) springs. Then gravity (0, 0, −g)
/// and drag. The cloth falls and swings about the pinned edge.
pub fn hanging_cloth(opts: &ClothOptions) -> SceneFile {
    let n = opts.n.max(2);
    let s = 1.0 / (n - 1) as f64;
    let m = opts.mass / (n * n) as f64;
    let index = |r: usize, c: usize| r * n + c;
    let mut particles = Vec::with_capacity(n * n);
    for r in 0..n {
        for c in 0..n {
            let pinned = r == 0 && (c == 0 || c == n - 1);
            particles.push(ParticleSpec {
                position: vec![c as f64 * s, r as f64 * s, 0.0],
                mass: Some(m),
                pinned,
                ..ParticleSpec::default()
            });
        }
    }
    let (k, kd) = (opts.stiffness, opts.damping);
    let spring = |i, j, stiffness| SpringSpec { i, j, stiffness, rest_length: None, damping: kd };
    let mut springs = Vec::new();
    for r in 0..n {
        for c in 0..n {
            if c + 1 < n {
                springs.push(spring(index(r, c), index(r, c + 1), k));
            }
            if r + 1 < n {
                springs.push(spring(index(r, c), index(r + 1, c), k));
            }
        }
    }
    for r in 0..n - 1 {
        for c in 0..n - 1 {
            springs.push(spring(index(r, c), index(r + 1, c + 1), k));
            springs.push(spring(index(r, c + 1), index(r + 1, c), k));
        }
    }
    for r in 0..n {
        for c in 0..n {
            if c + 2 < n {
                springs.push(spring(index(r, c), index(r, c + 2), 0.1 * k));
            }
            if r + 2 < n {
                springs.push(spring(index(r, c), index(r + 2, c), 0.1 * k));
            }
        }
    }
    let mut forces = vec![
        ForceSpec::Springs(SpringsSpec { springs }),
        ForceSpec::Gravity(GravitySpec { g: last_axis(3, -opts.gravity) }),
    ];
    if opts.drag != 0.0 {
        forces.push(ForceSpec::Drag(DragSpec { coefficient: opts.drag / (n * n) as f64, wind: None }));
    }
    let mut scene = SceneFile {
        dimension: 3,
        description: Some(format!(
            "hanging cloth: {n}x{n} particles, 1 m square, {} kg, pinned at two corners; k = {k} N/m (bend {} N/m), damping {kd} N s/m, total drag {} kg/s",
            opts.mass,
            0.1 * k,
            opts.drag
        )),
        particles,
        forces,
        run: RunSpec { integrator: String::new(), dt: 0.0, t_end: 0.0, output_interval: None },
    };
    scene.run = opts.run.spec_for(&scene);
    scene
}
