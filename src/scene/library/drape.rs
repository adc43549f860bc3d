use super::{hanging_cloth, BuildError, ClothOptions, ClothPins, RunOptions};
use crate::integrator::IntegratorKind;
use crate::scene::contact::{ContactSpec, ObstacleSpec, PlaneSpec, SphereSpec};
use crate::scene::file::SceneFile;
use crate::scene::forces::ForceSpec;
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

/// Options of [`cloth_drape`].
///
/// `#[non_exhaustive]`: start from `DrapeOptions::default()` and set fields with the chainable
/// setters of the same name, or assign them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct DrapeOptions {
    /// Particles per side n (default 16: 256 particles, a drape of seconds in a release build).
    pub n: usize,
    /// Stiffness k of structural and shear springs in N/m (default 1e4); bend springs get 0.1·k.
    pub stiffness: f64,
    /// Along-spring damping k_d in N·s/m (default 0).
    pub damping: f64,
    /// Total drag coefficient in kg/s (default 0.1).
    pub drag: f64,
    /// Total mass in kg (default 1).
    pub mass: f64,
    /// Height of the flat cloth above the ground at t = 0 in m (default 0.7).
    pub height: f64,
    /// Radius of the sphere resting on the ground under the cloth's centre in m (default 0.25;
    /// 0: ground only).
    pub sphere_radius: f64,
    /// Contact penalty stiffness k_c in N/m (default 1e4).
    pub contact_stiffness: f64,
    /// Contact layer thickness δ in m (default 0.005).
    pub contact_thickness: f64,
    /// Friction coefficient μ of cloth on the sphere and the ground (default 0.5; 0:
    /// frictionless, and the cloth slides off the sphere).
    pub friction: f64,
    /// Run section (default backward Euler, h = 1/30 s, 4 s, energy every 1/30 s).
    pub run: RunOptions,
}

chainable_setters!(DrapeOptions {
    n: usize,
    stiffness: f64,
    damping: f64,
    drag: f64,
    mass: f64,
    height: f64,
    sphere_radius: f64,
    contact_stiffness: f64,
    contact_thickness: f64,
    friction: f64,
    run: RunOptions
});

impl Default for DrapeOptions {
    fn default() -> Self {
        Self {
            n: 16,
            stiffness: 1e4,
            damping: 0.0,
            drag: 0.1,
            mass: 1.0,
            height: 0.7,
            sphere_radius: 0.25,
            contact_stiffness: 1e4,
            contact_thickness: 0.005,
            friction: 0.5,
            run: RunOptions {
                integrator: IntegratorKind::BackwardEuler,
                dt: Some(1.0 / 30.0),
                t_end: 4.0,
                output_interval: Some(1.0 / 30.0),
            },
        }
    }
}

/// A square cloth, 1 m on a side, dropped flat onto a sphere lying on the ground.
///
/// The cloth of [`hanging_cloth`] (same particles, springs, gravity along −z and drag) with no
/// pinned corner, lifted to z = `height`; a `contact` force ([`crate::force::Contact`]) with
/// the ground z = 0 and, when `sphere_radius` R > 0, the sphere of radius R centred at
/// (½, ½, R) under the cloth's centre. The cloth falls, drapes over the sphere and its edges
/// settle on the ground.
pub fn cloth_drape(opts: &DrapeOptions) -> SceneFile {
    let cloth = ClothOptions {
        n: opts.n,
        stiffness: opts.stiffness,
        damping: opts.damping,
        drag: opts.drag,
        mass: opts.mass,
        pins: ClothPins::None,
        run: opts.run,
        ..ClothOptions::default()
    };
    let mut scene = hanging_cloth(&cloth);
    for p in &mut scene.particles {
        p.position[2] = opts.height;
    }
    let mut obstacles =
        vec![ObstacleSpec::Plane(PlaneSpec { normal: vec![0.0, 0.0, 1.0], point: Some(vec![0.0, 0.0, 0.0]) })];
    let r = opts.sphere_radius;
    if r > 0.0 {
        obstacles.push(ObstacleSpec::Sphere(SphereSpec { center: vec![0.5, 0.5, r], radius: r }));
    }
    scene.forces.push(ForceSpec::Contact(ContactSpec {
        stiffness: opts.contact_stiffness,
        thickness: opts.contact_thickness,
        obstacles,
        friction: opts.friction,
        slip_speed: None,
    }));
    let n = opts.n.max(2);
    scene.description = Some(format!(
        "cloth drape: {n}x{n} cloth, 1 m square, {} kg, k = {} N/m, dropped from z = {} m onto {}the ground; contact k = {} N/m within {} m, friction {}",
        opts.mass,
        opts.stiffness,
        opts.height,
        if r > 0.0 { format!("a sphere of radius {r} m on ") } else { String::new() },
        opts.contact_stiffness,
        opts.contact_thickness,
        opts.friction
    ));
    scene.run = opts.run.spec_for(&scene);
    scene
}

/// Builder of the [`cloth_drape`] scene: a system, or its scene file.
///
/// ```
/// use stiff::prelude::*;
/// use stiff::scene::library::Drape;
/// let mut sys = Drape::new(8).sphere_radius(0.3).friction(0.8).build()?;
/// let mut be = BackwardEuler::default();
/// sys.run_until(&mut be, 1.0 / 30.0, 0.5, |_, _| {})?;
/// assert!(sys.positions().iter().all(|x| x[2] > 0.0), "nothing falls through the ground");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct Drape {
    opts: DrapeOptions,
}

impl Drape {
    /// An n×n cloth over the sphere, with the defaults of [`DrapeOptions`].
    pub fn new(n: usize) -> Self {
        Self { opts: DrapeOptions { n, ..DrapeOptions::default() } }
    }

    /// A builder starting from `opts`.
    pub fn with_options(opts: DrapeOptions) -> Self {
        Self { opts }
    }

    /// Stiffness of the structural and shear springs in N/m.
    pub fn stiffness(mut self, k: f64) -> Self {
        self.opts.stiffness = k;
        self
    }

    /// Radius of the sphere in m (0: the ground only).
    pub fn sphere_radius(mut self, r: f64) -> Self {
        self.opts.sphere_radius = r;
        self
    }

    /// Height of the cloth above the ground at t = 0 in m.
    pub fn height(mut self, z: f64) -> Self {
        self.opts.height = z;
        self
    }

    /// Contact penalty stiffness in N/m and layer thickness in m.
    pub fn contact(mut self, stiffness: f64, thickness: f64) -> Self {
        self.opts.contact_stiffness = stiffness;
        self.opts.contact_thickness = thickness;
        self
    }

    /// Friction coefficient (0: frictionless).
    pub fn friction(mut self, mu: f64) -> Self {
        self.opts.friction = mu;
        self
    }

    /// The options this builder holds.
    pub fn options(&self) -> &DrapeOptions {
        &self.opts
    }

    /// The scene file (`stiff scene drape`).
    pub fn scene(&self) -> SceneFile {
        cloth_drape(&self.opts)
    }

    /// Builds the particle system.
    ///
    /// # Errors
    /// [`BuildError::Size`] when n is below 2 or n² above [`super::MAX_PARTICLES`];
    /// [`BuildError::Scene`] for a value the scene's checked construction rejects (a negative
    /// stiffness or friction, a thickness or radius that is negative or not finite).
    pub fn build(&self) -> Result<ParticleSystem<3>, BuildError> {
        BuildError::check_size("drape", "n", self.opts.n, 2, super::MAX_PARTICLES.isqrt())?;
        Ok(self.scene().build::<3>()?.0)
    }
}
