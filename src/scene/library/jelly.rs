use super::{last_axis, BuildError, RunOptions};
use crate::scene::file::{ParticleSpec, RunSpec, SceneFile};
use crate::scene::forces::{ForceSpec, GravitySpec, SpringSpec, SpringsSpec};
use crate::scene::SceneSize;
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

/// Options of [`jelly_cube`].
///
/// `#[non_exhaustive]`: start from `JellyOptions::default()` and set fields with the chainable
/// setters of the same name, or assign them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct JellyOptions {
    /// Particles per edge m (default 5; below 2 is taken as 2).
    pub m: usize,
    /// Edge length in m (default 1).
    pub side: f64,
    /// Total mass in kg, spread evenly (default 1).
    pub mass: f64,
    /// Stiffness of every spring in N/m (default 1e3).
    pub stiffness: f64,
    /// Along-spring damping of every spring in N·s/m (default 0.1: a few percent of critical
    /// for the fastest springs, so the wobble dies out over seconds).
    pub damping: f64,
    /// Initial angular velocity Ω in rad/s about the centre (default (1, 2, 4)); particles start
    /// at v = Ω × (x − centre), so the cube stretches and wobbles as it spins.
    pub spin: [f64; 3],
    /// Gravitational acceleration along −z in m/s² (default 9.81).
    pub gravity: f64,
    /// Run section (default [`RunOptions::default`]).
    pub run: RunOptions,
}

chainable_setters!(JellyOptions {
    m: usize,
    side: f64,
    mass: f64,
    stiffness: f64,
    damping: f64,
    spin: [f64; 3],
    gravity: f64,
    run: RunOptions
});

impl Default for JellyOptions {
    fn default() -> Self {
        Self {
            m: 5,
            side: 1.0,
            mass: 1.0,
            stiffness: 1e3,
            damping: 0.1,
            spin: [1.0, 2.0, 4.0],
            gravity: 9.81,
            run: RunOptions::default(),
        }
    }
}

impl JellyOptions {
    /// Particles m³ and springs 3m²(m−1) + 6m(m−1)² + 4(m−1)³ of [`jelly_cube`] with these
    /// options, or `None` when they overflow `usize`.
    pub fn size(&self) -> Option<SceneSize> {
        let m = self.m.max(2);
        let particles = m.checked_mul(m)?.checked_mul(m)?;
        let edges = m.checked_mul(m)?.checked_mul(m - 1)?.checked_mul(3)?;
        let faces = m.checked_mul(m - 1)?.checked_mul(m - 1)?.checked_mul(6)?;
        let bodies = (m - 1).checked_mul(m - 1)?.checked_mul(m - 1)?.checked_mul(4)?;
        Some(SceneSize { particles, springs: edges.checked_add(faces)?.checked_add(bodies)? })
    }
}

/// A jelly cube: an m×m×m lattice centred at the origin, falling and spinning in empty space
/// (no pins, so total momentum changes only by gravity's impulse).
///
/// Particle (a, b, c) has index (a·m + b)·m + c and sits at ((c, b, a)/(m − 1) − ½)·side.
/// Every pair of lattice neighbours that differ by at most one step along each axis is joined
/// by a spring at rest: 13 directions, i.e. edges, face diagonals and body diagonals —
/// 3m²(m−1) + 6m(m−1)² + 4(m−1)³ springs.
pub fn jelly_cube(opts: &JellyOptions) -> SceneFile {
    let m = opts.m.max(2);
    let s = opts.side / (m - 1) as f64;
    let index = |p: [usize; 3]| (p[2] * m + p[1]) * m + p[0];
    let mass = opts.mass / (m * m * m) as f64;
    let w = opts.spin;
    let mut particles = Vec::with_capacity(m * m * m);
    for a in 0..m {
        for b in 0..m {
            for c in 0..m {
                let x: [f64; 3] = [c, b, a].map(|k| k as f64 * s - 0.5 * opts.side);
                let v = vec![w[1] * x[2] - w[2] * x[1], w[2] * x[0] - w[0] * x[2], w[0] * x[1] - w[1] * x[0]];
                particles.push(ParticleSpec {
                    position: x.to_vec(),
                    velocity: Some(v),
                    mass: Some(mass),
                    ..Default::default()
                });
            }
        }
    }
    // The 13 neighbour offsets whose first nonzero component is +1 (each pair once).
    let offsets: Vec<[i64; 3]> = (0..27)
        .map(|k| [k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1])
        .filter(|o| o.iter().find(|&&c| c != 0) == Some(&1))
        .collect();
    let mut springs = Vec::new();
    for a in 0..m {
        for b in 0..m {
            for c in 0..m {
                let p = [c, b, a];
                for o in &offsets {
                    let q: Vec<i64> = (0..3).map(|r| p[r] as i64 + o[r]).collect();
                    if q.iter().all(|&qr| (0..m as i64).contains(&qr)) {
                        let q = [q[0] as usize, q[1] as usize, q[2] as usize];
                        springs.push(SpringSpec {
                            i: index(p),
                            j: index(q),
                            stiffness: opts.stiffness,
                            rest_length: None,
                            damping: opts.damping,
                        });
                    }
                }
            }
        }
    }
    let mut scene = SceneFile {
        dimension: 3,
        description: Some(format!(
            "jelly cube: {m}x{m}x{m} lattice, {} m, {} kg, free; k = {} N/m, damping {} N s/m, spin {:?} rad/s",
            opts.side, opts.mass, opts.stiffness, opts.damping, opts.spin
        )),
        particles,
        forces: vec![
            ForceSpec::Springs(SpringsSpec { springs }),
            ForceSpec::Gravity(GravitySpec { g: last_axis(3, -opts.gravity) }),
        ],
        run: RunSpec { integrator: String::new(), dt: 0.0, t_end: 0.0, output_interval: None },
    };
    scene.run = opts.run.spec_for(&scene);
    scene
}

/// Builder of the [`jelly_cube`] as a [`ParticleSystem`].
///
/// ```
/// use stiff::prelude::*;
///
/// let jelly = Jelly::new(4).stiffness(1e4).spin([0.0, 0.0, 2.0]).build()?;
/// assert_eq!(jelly.len(), 64);
/// # Ok::<(), stiff::scene::library::BuildError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct Jelly {
    opts: JellyOptions,
}

impl Jelly {
    /// An m×m×m cube with the defaults of [`JellyOptions`].
    pub fn new(m: usize) -> Self {
        Self { opts: JellyOptions { m, ..JellyOptions::default() } }
    }

    /// A builder starting from `opts`.
    pub fn with_options(opts: JellyOptions) -> Self {
        Self { opts }
    }

    /// Stiffness of every spring in N/m.
    pub fn stiffness(mut self, k: f64) -> Self {
        self.opts.stiffness = k;
        self
    }

    /// Along-spring damping of every spring in N·s/m.
    pub fn damping(mut self, kd: f64) -> Self {
        self.opts.damping = kd;
        self
    }

    /// Edge length in m.
    pub fn side(mut self, metres: f64) -> Self {
        self.opts.side = metres;
        self
    }

    /// Total mass in kg.
    pub fn mass(mut self, kg: f64) -> Self {
        self.opts.mass = kg;
        self
    }

    /// Initial angular velocity Ω in rad/s about the centre.
    pub fn spin(mut self, omega: [f64; 3]) -> Self {
        self.opts.spin = omega;
        self
    }

    /// Gravitational acceleration along −z in m/s².
    pub fn gravity(mut self, g: f64) -> Self {
        self.opts.gravity = g;
        self
    }

    /// The options this builder holds.
    pub fn options(&self) -> &JellyOptions {
        &self.opts
    }

    /// The cube as a scene file (`stiff scene jelly`).
    pub fn scene(&self) -> SceneFile {
        jelly_cube(&self.opts)
    }

    /// Builds the particle system.
    ///
    /// # Errors
    /// [`BuildError::Size`] when m is below 2 or m³ above [`super::MAX_PARTICLES`];
    /// [`BuildError::Scene`] for a bad number.
    pub fn build(&self) -> Result<ParticleSystem<3>, BuildError> {
        // 100³ = MAX_PARTICLES.
        BuildError::check_size("jelly", "m", self.opts.m, 2, 100)?;
        Ok(self.scene().build::<3>()?.0)
    }
}
