use super::{last_axis, BuildError, RunOptions};
use crate::scene::file::{ParticleSpec, RunSpec, SceneFile};
use crate::scene::forces::{DragSpec, ForceSpec, GravitySpec, SpringSpec, SpringsSpec};
use crate::scene::SceneSize;
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

/// Which particles of the [`hanging_cloth`] are pinned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ClothPins {
    /// The two corners of the edge y = 1 (particles n(n − 1) and n² − 1): the cloth hangs and
    /// swings (default).
    #[default]
    TwoCorners,
    /// Every particle of the edge y = 1: a curtain.
    TopEdge,
    /// None: the cloth falls freely.
    None,
}

/// Options of [`hanging_cloth`] and [`Cloth`].
///
/// `#[non_exhaustive]`: start from `ClothOptions::default()` and set fields with the chainable
/// setters of the same name, or assign them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ClothOptions {
    /// Particles per side n (default 32; values below 2 are taken as 2 by [`hanging_cloth`],
    /// and are an error of [`Cloth::build`]).
    pub n: usize,
    /// Stiffness k of structural and shear springs in N/m (default 1e4).
    pub stiffness: f64,
    /// Stiffness of the bend springs in N/m (default `None`: 0.1·k).
    pub bend_stiffness: Option<f64>,
    /// Along-spring damping k_d of every spring in N·s/m (default 0).
    pub damping: f64,
    /// Total drag coefficient in kg/s, spread evenly over the particles (default 0.1: light —
    /// a terminal speed of about 100 m/s for the 1 kg cloth).
    pub drag: f64,
    /// Total mass in kg, spread evenly over the n² particles (default 1).
    pub mass: f64,
    /// Gravitational acceleration along −z in m/s² (default 9.81).
    pub gravity: f64,
    /// Which particles are pinned (default [`ClothPins::TwoCorners`]).
    pub pins: ClothPins,
    /// Rest length of every spring as a multiple of its initial length (default 1: the flat
    /// cloth starts at rest; above 1 it starts compressed and buckles).
    pub rest_length_scale: f64,
    /// Run section of the scene file (default [`RunOptions::default`]: symplectic Euler at a
    /// stable step, 1 s).
    pub run: RunOptions,
}

chainable_setters!(ClothOptions {
    n: usize,
    stiffness: f64,
    bend_stiffness: Option<f64>,
    damping: f64,
    drag: f64,
    mass: f64,
    gravity: f64,
    pins: ClothPins,
    rest_length_scale: f64,
    run: RunOptions,
});

impl Default for ClothOptions {
    fn default() -> Self {
        Self {
            n: 32,
            stiffness: 1e4,
            bend_stiffness: None,
            damping: 0.0,
            drag: 0.1,
            mass: 1.0,
            gravity: 9.81,
            pins: ClothPins::TwoCorners,
            rest_length_scale: 1.0,
            run: RunOptions::default(),
        }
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
/// particle (row j, column i) has index j·n + i and sits at (i, j, 0)/(n − 1). The pins are
/// [`ClothOptions::pins`] (by default the corners of the edge y = 1, particles n(n − 1) and
/// n² − 1). Springs, with rest lengths equal to the initial distances (times
/// [`ClothOptions::rest_length_scale`]), in one `springs` force, cell by cell (j, then i): to
/// the right and upper neighbours (structural, k), both diagonals of the cell (shear, k), and
/// two apart along the row and the column (bend, 0.1·k unless
/// [`ClothOptions::bend_stiffness`] says otherwise) — 2n(n−1) + 2(n−1)² + 2n(n−2) springs.
/// Then gravity (0, 0, −g) and, unless it is zero, drag. The cloth falls and swings about the
/// pinned edge.
pub fn hanging_cloth(opts: &ClothOptions) -> SceneFile {
    let n = opts.n.max(2);
    let dx = 1.0 / (n - 1) as f64;
    let m = opts.mass / (n * n) as f64;
    let index = |i: usize, j: usize| j * n + i;
    let pinned = |i: usize, j: usize| match opts.pins {
        ClothPins::TwoCorners => j == n - 1 && (i == 0 || i == n - 1),
        ClothPins::TopEdge => j == n - 1,
        ClothPins::None => false,
    };
    let mut particles = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let position = vec![i as f64 * dx, j as f64 * dx, 0.0];
            // Pinned particles carry their share of the mass too (unused while pinned), so the
            // file's total mass is the cloth's.
            particles.push(ParticleSpec { position, mass: Some(m), pinned: pinned(i, j), ..ParticleSpec::default() });
        }
    }
    let (k, kd, scale) = (opts.stiffness, opts.damping, opts.rest_length_scale);
    let kb = opts.bend_stiffness.unwrap_or(0.1 * k);
    let at = |p: usize| &particles[p].position;
    let spring = |a: usize, b: usize, stiffness: f64| {
        // The scene loader takes a missing rest length as the initial distance, computed the
        // same way; an explicit one is written only for a scaled cloth.
        let rest_length = (scale != 1.0).then(|| {
            let (pa, pb) = (at(a), at(b));
            scale * ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2)).sqrt()
        });
        SpringSpec { i: a, j: b, stiffness, rest_length, damping: kd }
    };
    let mut springs = Vec::with_capacity(2 * n * (n - 1) + 2 * (n - 1) * (n - 1) + 2 * n * n.saturating_sub(2));
    for j in 0..n {
        for i in 0..n {
            if i + 1 < n {
                springs.push(spring(index(i, j), index(i + 1, j), k));
            }
            if j + 1 < n {
                springs.push(spring(index(i, j), index(i, j + 1), k));
            }
            if i + 1 < n && j + 1 < n {
                springs.push(spring(index(i, j), index(i + 1, j + 1), k));
                springs.push(spring(index(i + 1, j), index(i, j + 1), k));
            }
            if i + 2 < n {
                springs.push(spring(index(i, j), index(i + 2, j), kb));
            }
            if j + 2 < n {
                springs.push(spring(index(i, j), index(i, j + 2), kb));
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
    let pins = match opts.pins {
        ClothPins::TwoCorners => "pinned at two corners",
        ClothPins::TopEdge => "pinned along one edge",
        ClothPins::None => "free",
    };
    let mut scene = SceneFile {
        dimension: 3,
        description: Some(format!(
            "hanging cloth: {n}x{n} particles, 1 m square, {} kg, {pins}; k = {k} N/m (bend {kb} N/m), damping {kd} N s/m, total drag {} kg/s",
            opts.mass, opts.drag
        )),
        particles,
        forces,
        run: RunSpec { integrator: String::new(), dt: 0.0, t_end: 0.0, output_interval: None },
    };
    scene.run = opts.run.spec_for(&scene);
    scene
}

/// Builder of the [`hanging_cloth`] as a [`ParticleSystem`].
///
/// ```
/// use stiff::prelude::*;
///
/// let cloth = Cloth::new(8).stiffness(1e6).damping(0.5).pinned_corners().build()?;
/// assert_eq!(cloth.len(), 64);
/// # Ok::<(), stiff::scene::library::BuildError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct Cloth {
    opts: ClothOptions,
}

impl Cloth {
    /// An n×n cloth with the defaults of [`ClothOptions`].
    pub fn new(n: usize) -> Self {
        Self { opts: ClothOptions { n, ..ClothOptions::default() } }
    }

    /// A builder starting from `opts`.
    pub fn with_options(opts: ClothOptions) -> Self {
        Self { opts }
    }

    /// Stiffness k of the structural and shear springs in N/m (bend springs follow at 0.1·k
    /// unless [`Cloth::bend_stiffness`] is set).
    pub fn stiffness(mut self, k: f64) -> Self {
        self.opts.stiffness = k;
        self
    }

    /// Stiffness of the bend springs in N/m.
    pub fn bend_stiffness(mut self, k: f64) -> Self {
        self.opts.bend_stiffness = Some(k);
        self
    }

    /// Along-spring damping k_d of every spring in N·s/m.
    pub fn damping(mut self, kd: f64) -> Self {
        self.opts.damping = kd;
        self
    }

    /// Total drag coefficient in kg/s (0 for none).
    pub fn drag(mut self, c: f64) -> Self {
        self.opts.drag = c;
        self
    }

    /// Total mass in kg.
    pub fn mass(mut self, kg: f64) -> Self {
        self.opts.mass = kg;
        self
    }

    /// Gravitational acceleration along −z in m/s² (0 for none).
    pub fn gravity(mut self, g: f64) -> Self {
        self.opts.gravity = g;
        self
    }

    /// Pins the two corners of the edge y = 1 (the default).
    pub fn pinned_corners(mut self) -> Self {
        self.opts.pins = ClothPins::TwoCorners;
        self
    }

    /// Pins the whole edge y = 1.
    pub fn pinned_edge(mut self) -> Self {
        self.opts.pins = ClothPins::TopEdge;
        self
    }

    /// Pins nothing.
    pub fn unpinned(mut self) -> Self {
        self.opts.pins = ClothPins::None;
        self
    }

    /// Rest lengths as a multiple of the initial lengths (above 1: starts compressed).
    pub fn rest_length_scale(mut self, scale: f64) -> Self {
        self.opts.rest_length_scale = scale;
        self
    }

    /// The options this builder holds.
    pub fn options(&self) -> &ClothOptions {
        &self.opts
    }

    /// The cloth as a scene file (`stiff scene cloth`).
    pub fn scene(&self) -> SceneFile {
        hanging_cloth(&self.opts)
    }

    /// Builds the particle system.
    ///
    /// # Errors
    /// [`BuildError::Size`] when n is below 2 or n² above [`super::MAX_PARTICLES`];
    /// [`BuildError::Scene`] for a negative or non-finite stiffness, damping or drag, or a
    /// mass that is not positive.
    pub fn build(&self) -> Result<ParticleSystem<3>, BuildError> {
        BuildError::check_size("cloth", "n", self.opts.n, 2, super::MAX_PARTICLES.isqrt())?;
        Ok(self.scene().build::<3>()?.0)
    }
}
