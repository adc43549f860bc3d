use super::{last_axis, BuildError, RunOptions};
use crate::scene::file::{ParticleSpec, RunSpec, SceneFile};
use crate::scene::forces::{ForceSpec, GravitySpec, SpringSpec, SpringsSpec};
use crate::scene::SceneSize;
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

/// Options of [`stiff_chain`].
///
/// `#[non_exhaustive]`: start from `ChainOptions::default()` and set fields with the chainable
/// setters of the same name, or assign them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ChainOptions {
    /// Number of particles N, the pinned one included (default 100; below 2 is taken as 2).
    pub n: usize,
    /// Total length in m (default 1).
    pub length: f64,
    /// Total mass in kg, spread evenly over the N particles (default 1).
    pub mass: f64,
    /// Spring stiffness k in N/m (default 1e4).
    pub stiffness: f64,
    /// Along-spring damping in N·s/m (default 0).
    pub damping: f64,
    /// Dimension of the space, 2 or 3 (default 3).
    pub dimension: usize,
    /// Gravitational acceleration along the last axis, downwards, in m/s² (default 9.81).
    pub gravity: f64,
    /// Run section (default [`RunOptions::default`]).
    pub run: RunOptions,
}

chainable_setters!(ChainOptions {
    n: usize,
    length: f64,
    mass: f64,
    stiffness: f64,
    damping: f64,
    dimension: usize,
    gravity: f64,
    run: RunOptions
});

impl Default for ChainOptions {
    fn default() -> Self {
        Self {
            n: 100,
            length: 1.0,
            mass: 1.0,
            stiffness: 1e4,
            damping: 0.0,
            dimension: 3,
            gravity: 9.81,
            run: RunOptions::default(),
        }
    }
}

impl ChainOptions {
    /// Particles N and springs N − 1 of [`stiff_chain`] with these options.
    pub fn size(&self) -> Option<SceneSize> {
        let n = self.n.max(2);
        Some(SceneSize { particles: n, springs: n - 1 })
    }
}

/// A straight chain of N equal masses along +x, particle 0 pinned at the origin, consecutive
/// particles joined by springs at rest, under gravity: a stiff pendulum.
///
/// Particle i sits at (i·ℓ/(N − 1), 0, …) with mass m = M/N. About the straight rest state its
/// longitudinal spectrum is that of N − 1 masses fixed at one end and free at the other; see
/// [`chain_highest_frequency`].
pub fn stiff_chain(opts: &ChainOptions) -> SceneFile {
    let n = opts.n.max(2);
    let d = opts.dimension;
    let spacing = opts.length / (n - 1) as f64;
    let m = opts.mass / n as f64;
    let particles = (0..n)
        .map(|i| ParticleSpec {
            position: (0..d).map(|r| if r == 0 { i as f64 * spacing } else { 0.0 }).collect(),
            mass: Some(m),
            pinned: i == 0,
            ..ParticleSpec::default()
        })
        .collect();
    let springs = (0..n - 1)
        .map(|i| SpringSpec { i, j: i + 1, stiffness: opts.stiffness, rest_length: None, damping: opts.damping })
        .collect();
    let mut scene = SceneFile {
        dimension: d,
        description: Some(format!(
            "stiff chain: {n} particles over {} m, {} kg, first pinned; k = {} N/m; highest frequency {:.6e} rad/s",
            opts.length,
            opts.mass,
            opts.stiffness,
            chain_highest_frequency(opts)
        )),
        particles,
        forces: vec![
            ForceSpec::Springs(SpringsSpec { springs }),
            ForceSpec::Gravity(GravitySpec { g: last_axis(d, -opts.gravity) }),
        ],
        run: RunSpec { integrator: String::new(), dt: 0.0, t_end: 0.0, output_interval: None },
    };
    scene.run = opts.run.spec_for(&scene);
    scene
}

/// Highest angular frequency of the chain's linear oscillations about its straight rest state:
/// ω_max = 2√(k/m)·sin((2F − 1)π / (2(2F + 1))) with F = N − 1 free masses, fixed at one end and
/// free at the other (the longitudinal modes; transverse ones are slower, zero at rest length).
/// Explicit symplectic schemes need h < 2/ω_max.
pub fn chain_highest_frequency(opts: &ChainOptions) -> f64 {
    let n = opts.n.max(2);
    let f = (n - 1) as f64;
    let m = opts.mass / n as f64;
    2.0 * (opts.stiffness / m).sqrt() * ((2.0 * f - 1.0) * std::f64::consts::PI / (2.0 * (2.0 * f + 1.0))).sin()
}

/// Builder of the [`stiff_chain`] as a [`ParticleSystem`] in 2 or 3 dimensions.
///
/// ```
/// use stiff::prelude::*;
///
/// let chain: ParticleSystem<2> = Chain::new(20).stiffness(1e6).build()?;
/// assert_eq!(chain.len(), 20);
/// # Ok::<(), stiff::scene::library::BuildError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct Chain {
    opts: ChainOptions,
}

impl Chain {
    /// A chain of `n` particles (the pinned one included) with the defaults of [`ChainOptions`].
    pub fn new(n: usize) -> Self {
        Self { opts: ChainOptions { n, ..ChainOptions::default() } }
    }

    /// A builder starting from `opts`.
    pub fn with_options(opts: ChainOptions) -> Self {
        Self { opts }
    }

    /// Spring stiffness k in N/m.
    pub fn stiffness(mut self, k: f64) -> Self {
        self.opts.stiffness = k;
        self
    }

    /// Along-spring damping in N·s/m.
    pub fn damping(mut self, kd: f64) -> Self {
        self.opts.damping = kd;
        self
    }

    /// Total length in m.
    pub fn length(mut self, metres: f64) -> Self {
        self.opts.length = metres;
        self
    }

    /// Total mass in kg.
    pub fn mass(mut self, kg: f64) -> Self {
        self.opts.mass = kg;
        self
    }

    /// Gravitational acceleration along the last axis, downwards, in m/s².
    pub fn gravity(mut self, g: f64) -> Self {
        self.opts.gravity = g;
        self
    }

    /// The options this builder holds ([`chain_highest_frequency`] takes them).
    pub fn options(&self) -> &ChainOptions {
        &self.opts
    }

    /// Highest angular frequency of the chain's linear oscillations ([`chain_highest_frequency`]).
    pub fn highest_frequency(&self) -> f64 {
        chain_highest_frequency(&self.opts)
    }

    /// The chain as a scene file in `dimension` 2 or 3 (`stiff scene chain`).
    pub fn scene(&self, dimension: usize) -> SceneFile {
        stiff_chain(&ChainOptions { dimension, ..self.opts })
    }

    /// Builds the particle system in D = 2 or 3 dimensions.
    ///
    /// # Errors
    /// [`BuildError::Size`] when n is below 2 or above [`super::MAX_PARTICLES`];
    /// [`BuildError::Scene`] for a bad number (negative stiffness, non-positive mass, …) or a
    /// dimension other than 2 or 3.
    pub fn build<const D: usize>(&self) -> Result<ParticleSystem<D>, BuildError> {
        BuildError::check_size("chain", "n", self.opts.n, 2, super::MAX_PARTICLES)?;
        Ok(self.scene(D).build::<D>()?.0)
    }
}
