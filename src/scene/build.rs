//! Building a [`ParticleSystem`] from a [`SceneFile`], checking every value on the way.

use std::sync::Arc;

use super::contact::{ContactSpec, ObstacleSpec};
use super::echo;
use super::error::{SceneError, SceneErrorKind};
use super::file::{ParticleSpec, PathSpec, RunSpec, SceneFile};
use super::forces::{AnchorsSpec, DragSpec, ForceSpec, SpringsSpec, ZeroLengthSpringsSpec};
use super::path::JsonPath;
use crate::force::{
    AnchorSpring, AnchorSprings, Contact, ContactFriction, ContactPenalty, Drag, Force, Gravity, HookeanSpring,
    HookeanSprings, Obstacle, ZeroLengthSpring, ZeroLengthSprings,
};
use crate::integrator::IntegratorKind;
use crate::model::SystemError;
use crate::state::{LinearPath, NewParticle, OscillatingPath, Trajectory};
use crate::system::ParticleSystem;

/// The `run` section of a scene, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// The integrator.
    pub integrator: IntegratorKind,
    /// Step size h in s.
    pub dt: f64,
    /// End time in s.
    pub t_end: f64,
    /// Interval at which a run records energy and extent, if any.
    pub output_interval: Option<f64>,
}

/// A built scene whose dimension is known only at run time (from the file).
pub enum DynScene {
    /// A scene in the plane.
    Two(ParticleSystem<2>, RunSettings),
    /// A scene in space.
    Three(ParticleSystem<3>, RunSettings),
}

impl DynScene {
    /// The dimension, 2 or 3.
    pub fn dimension(&self) -> usize {
        match self {
            Self::Two(..) => 2,
            Self::Three(..) => 3,
        }
    }

    /// The run settings.
    pub fn run_settings(&self) -> &RunSettings {
        match self {
            Self::Two(_, r) | Self::Three(_, r) => r,
        }
    }
}

type Result<T> = std::result::Result<T, SceneError>;

/// A place in the file as a chain of borrowed segments: free to make, and turned into a
/// [`JsonPath`] only when an error needs one (a million particles would otherwise allocate a
/// few million paths that are never shown).
#[derive(Clone, Copy)]
enum At<'a> {
    Root,
    Key(&'a At<'a>, &'static str),
    Index(&'a At<'a>, usize),
}

impl<'a> At<'a> {
    fn key(&'a self, key: &'static str) -> At<'a> {
        At::Key(self, key)
    }

    fn index(&'a self, index: usize) -> At<'a> {
        At::Index(self, index)
    }

    fn path(&self) -> JsonPath {
        match self {
            At::Root => JsonPath::root(),
            At::Key(parent, key) => parent.path().key(key),
            At::Index(parent, index) => parent.path().index(*index),
        }
    }
}

fn err<T>(at: At<'_>, kind: SceneErrorKind) -> Result<T> {
    Err(SceneError::at(at.path(), kind))
}

fn finite(x: f64, path: At<'_>) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        err(path, SceneErrorKind::NonFinite { value: x })
    }
}

fn non_negative(x: f64, quantity: &'static str, path: At<'_>) -> Result<f64> {
    if finite(x, path)? >= 0.0 {
        Ok(x)
    } else {
        err(path, SceneErrorKind::Negative { quantity, value: x })
    }
}

fn positive(x: f64, quantity: &'static str, path: At<'_>) -> Result<f64> {
    if finite(x, path)? > 0.0 {
        Ok(x)
    } else {
        err(path, SceneErrorKind::NotPositive { quantity, value: x })
    }
}

fn vector<const D: usize>(v: &[f64], path: At<'_>) -> Result<[f64; D]> {
    if v.len() != D {
        return err(path, SceneErrorKind::DimensionMismatch { expected: D, found: v.len() });
    }
    for (k, &x) in v.iter().enumerate() {
        finite(x, path.index(k))?;
    }
    Ok(std::array::from_fn(|k| v[k]))
}

fn endpoint(particle: usize, spring: usize, n_particles: usize, path: At<'_>) -> Result<usize> {
    if particle < n_particles {
        Ok(particle)
    } else {
        err(path, SceneErrorKind::SpringEndpoint { spring, particle, n_particles })
    }
}

impl SceneFile {
    /// Builds the particle system in dimension `D` and checks the run settings.
    ///
    /// Every number is checked (finite; masses of free particles at least [`MIN_MASS`], so that
    /// 1/m is finite; stiffness, damping and rest lengths not negative; dt and t_end positive,
    /// dt ≤ t_end), every vector has `D` components
    /// and every particle index exists; the first violation is returned with its path.
    pub fn build<const D: usize>(&self) -> Result<(ParticleSystem<D>, RunSettings)> {
        let dim_path = At::Root.key("dimension");
        if !matches!(self.dimension, 2 | 3) {
            return err(dim_path, SceneErrorKind::UnsupportedDimension { dimension: self.dimension });
        }
        if self.dimension != D {
            return err(dim_path, SceneErrorKind::WrongDimension { file: self.dimension, requested: D });
        }
        let mut sys = ParticleSystem::<D>::new();
        let particles = At::Root.key("particles");
        let mut batch = Vec::with_capacity(self.particles.len());
        for (p, spec) in self.particles.iter().enumerate() {
            batch.push(new_particle(p, spec, particles.index(p))?);
        }
        // One batch: adding particles one at a time re-lays out the state each time (O(n²)).
        sys.add_batch(batch).map_err(|e| {
            let at = match e {
                SystemError::InvalidMass { particle, .. }
                | SystemError::NonFinite { particle, .. }
                | SystemError::NoSuchParticle { particle, .. } => particles.index(particle).path(),
                SystemError::Force { .. } => particles.path(),
            };
            SceneError::at(at, e.into())
        })?;
        let forces = At::Root.key("forces");
        for (k, spec) in self.forces.iter().enumerate() {
            let path = forces.index(k);
            let force = build_force(&sys, spec, path)?;
            sys.add_force(force).map_err(|e| SceneError::at(path.path(), e.into()))?;
        }
        Ok((sys, self.run.settings()?))
    }

    /// Builds the scene in the dimension the file names.
    pub fn build_dyn(&self) -> Result<DynScene> {
        match self.dimension {
            2 => self.build::<2>().map(|(s, r)| DynScene::Two(s, r)),
            3 => self.build::<3>().map(|(s, r)| DynScene::Three(s, r)),
            dimension => err(At::Root.key("dimension"), SceneErrorKind::UnsupportedDimension { dimension }),
        }
    }
}

impl RunSpec {
    /// Checks the run section: a known integrator, positive dt, t_end and output interval, and
    /// dt ≤ t_end (a longer step would end the run after zero steps: a run's last step is
    /// shortened to land on t_end, never lengthened).
    pub fn settings(&self) -> Result<RunSettings> {
        let path = At::Root.key("run");
        let Some(integrator) = IntegratorKind::from_name(&self.integrator) else {
            let known: Vec<_> = IntegratorKind::ALL.iter().map(|k| k.name()).collect();
            return err(
                path.key("integrator"),
                SceneErrorKind::UnknownIntegrator { name: echo::literal(&self.integrator), known: known.join(", ") },
            );
        };
        let dt = positive(self.dt, "the step size dt", path.key("dt"))?;
        let t_end = positive(self.t_end, "the end time t_end", path.key("t_end"))?;
        if dt > t_end {
            return err(path.key("dt"), SceneErrorKind::StepLongerThanRun { dt, t_end });
        }
        let output_interval = match self.output_interval {
            Some(i) => Some(positive(i, "the output interval", path.key("output_interval"))?),
            None => None,
        };
        Ok(RunSettings { integrator, dt, t_end, output_interval })
    }
}

/// The smallest mass of a free particle: the smallest normal f64, so that 1/m is finite.
pub const MIN_MASS: f64 = f64::MIN_POSITIVE;

/// Particle `p` checked, ready for [`ParticleSystem::add_batch`].
fn new_particle<const D: usize>(p: usize, spec: &ParticleSpec, path: At<'_>) -> Result<NewParticle<D>> {
    let x = vector::<D>(&spec.position, path.key("position"))?;
    let v = spec.velocity.as_deref().map(|v| vector::<D>(v, path.key("velocity"))).transpose()?;
    let mass = spec.mass.map(|m| finite(m, path.key("mass"))).transpose()?;
    let conflict = |at: At<'_>, reason| err(at, SceneErrorKind::Conflict { particle: p, reason });
    match (spec.pinned, &spec.kinematic) {
        (true, Some(_)) => conflict(path, "it cannot be both pinned and kinematic"),
        (true, None) => {
            if v.is_some_and(|v| v.iter().any(|&c| c != 0.0)) {
                return conflict(path.key("velocity"), "a pinned particle cannot have a velocity");
            }
            Ok(NewParticle::pinned(x))
        }
        (false, Some(kinematic)) => {
            if v.is_some() {
                return conflict(path.key("velocity"), "a kinematic particle's velocity comes from its path");
            }
            Ok(NewParticle::kinematic(trajectory(kinematic, x, path.key("kinematic"))?))
        }
        (false, None) => {
            let Some(mass) = mass else {
                return err(path, SceneErrorKind::MissingField { field: "mass".into() });
            };
            if mass <= 0.0 {
                return err(path.key("mass"), SceneErrorKind::InvalidMass { particle: p, mass });
            }
            if mass < MIN_MASS {
                return err(path.key("mass"), SceneErrorKind::MassTooSmall { particle: p, mass });
            }
            Ok(NewParticle::free(x, v.unwrap_or([0.0; D]), mass))
        }
    }
}

fn trajectory<const D: usize>(spec: &PathSpec, x: [f64; D], path: At<'_>) -> Result<Arc<dyn Trajectory<D>>> {
    Ok(match spec {
        PathSpec::Linear { velocity } => {
            Arc::new(LinearPath { origin: x, velocity: vector(velocity, path.key("velocity"))? })
        }
        PathSpec::Oscillate { amplitude, frequency, phase } => Arc::new(OscillatingPath {
            center: x,
            amplitude: vector(amplitude, path.key("amplitude"))?,
            frequency: non_negative(*frequency, "the frequency", path.key("frequency"))?,
            phase: finite(*phase, path.key("phase"))?,
        }),
    })
}

fn build_force<const D: usize>(sys: &ParticleSystem<D>, spec: &ForceSpec, path: At<'_>) -> Result<Box<dyn Force<D>>> {
    Ok(match spec {
        ForceSpec::Gravity(g) => Box::new(Gravity::new(vector(&g.g, path.key("g"))?)),
        ForceSpec::Drag(d) => Box::new(drag(d, path)?),
        ForceSpec::Springs(s) => Box::new(springs(sys, s, path)?),
        ForceSpec::ZeroLengthSprings(s) => Box::new(zero_length_springs(sys.len(), s, path)?),
        ForceSpec::Anchors(a) => Box::new(anchors(sys.len(), a, path)?),
        ForceSpec::Contact(c) => Box::new(contact(c, path)?),
    })
}

fn drag<const D: usize>(d: &DragSpec, path: At<'_>) -> Result<Drag<D>> {
    let c = non_negative(d.coefficient, "the drag coefficient", path.key("coefficient"))?;
    let wind = d.wind.as_deref().map(|w| vector(w, path.key("wind"))).transpose()?;
    Ok(Drag::new(c).with_wind(wind.unwrap_or([0.0; D])))
}

fn springs<const D: usize>(sys: &ParticleSystem<D>, spec: &SpringsSpec, path: At<'_>) -> Result<HookeanSprings> {
    let (n, x) = (sys.len(), sys.positions());
    let list = path.key("springs");
    let mut out = Vec::with_capacity(spec.springs.len());
    for (e, s) in spec.springs.iter().enumerate() {
        let at = list.index(e);
        let i = endpoint(s.i, e, n, at.key("i"))?;
        let j = endpoint(s.j, e, n, at.key("j"))?;
        if i == j {
            return err(at, SceneErrorKind::SelfSpring { spring: e, particle: i });
        }
        let stiffness = non_negative(s.stiffness, "the stiffness", at.key("stiffness"))?;
        let damping = non_negative(s.damping, "the damping", at.key("damping"))?;
        let rest_length = match s.rest_length {
            Some(l) => non_negative(l, "the rest length", at.key("rest_length"))?,
            None => (0..D).map(|r| (x[i][r] - x[j][r]).powi(2)).sum::<f64>().sqrt(),
        };
        out.push(HookeanSpring { i, j, stiffness, rest_length, damping });
    }
    Ok(HookeanSprings::from_springs(out))
}

fn zero_length_springs(n: usize, spec: &ZeroLengthSpringsSpec, path: At<'_>) -> Result<ZeroLengthSprings> {
    let list = path.key("springs");
    let mut out = Vec::with_capacity(spec.springs.len());
    for (e, s) in spec.springs.iter().enumerate() {
        let at = list.index(e);
        let i = endpoint(s.i, e, n, at.key("i"))?;
        let j = endpoint(s.j, e, n, at.key("j"))?;
        if i == j {
            return err(at, SceneErrorKind::SelfSpring { spring: e, particle: i });
        }
        let stiffness = non_negative(s.stiffness, "the stiffness", at.key("stiffness"))?;
        out.push(ZeroLengthSpring { i, j, stiffness });
    }
    Ok(ZeroLengthSprings::from_springs(out))
}

fn anchors<const D: usize>(n: usize, spec: &AnchorsSpec, path: At<'_>) -> Result<AnchorSprings<D>> {
    let list = path.key("anchors");
    let mut out = Vec::with_capacity(spec.anchors.len());
    for (e, a) in spec.anchors.iter().enumerate() {
        let at = list.index(e);
        if a.particle >= n {
            return err(
                at.key("particle"),
                SceneErrorKind::AnchorParticle { anchor: e, particle: a.particle, n_particles: n },
            );
        }
        let anchor = vector(&a.anchor, at.key("anchor"))?;
        let stiffness = non_negative(a.stiffness, "the stiffness", at.key("stiffness"))?;
        out.push(AnchorSpring { particle: a.particle, anchor, stiffness });
    }
    Ok(AnchorSprings::from_springs(out))
}

fn contact<const D: usize>(spec: &ContactSpec, path: At<'_>) -> Result<Contact<D>> {
    let stiffness = non_negative(spec.stiffness, "the contact stiffness", path.key("stiffness"))?;
    let thickness = positive(spec.thickness, "the contact thickness", path.key("thickness"))?;
    let mut contact = Contact::new(ContactPenalty::new(stiffness, thickness));
    let mu = non_negative(spec.friction, "the friction coefficient", path.key("friction"))?;
    if mu > 0.0 {
        let slip = spec.slip_speed.unwrap_or(super::contact::DEFAULT_SLIP_SPEED);
        let slip = positive(slip, "the slip speed", path.key("slip_speed"))?;
        contact = contact.with_friction(ContactFriction::new(mu, slip));
    }
    let list = path.key("obstacles");
    for (e, o) in spec.obstacles.iter().enumerate() {
        let at = list.index(e);
        contact.add(match o {
            ObstacleSpec::Plane(p) => {
                let normal = vector::<D>(&p.normal, at.key("normal"))?;
                let point = p.point.as_deref().map(|x| vector::<D>(x, at.key("point"))).transpose()?;
                let length = normal.iter().map(|c| c * c).sum::<f64>().sqrt();
                positive(length, "the length of the plane's normal", at.key("normal"))?;
                Obstacle::plane(normal, point.unwrap_or([0.0; D]))
            }
            ObstacleSpec::Sphere(s) => Obstacle::sphere(
                vector::<D>(&s.center, at.key("center"))?,
                positive(s.radius, "the sphere's radius", at.key("radius"))?,
            ),
        });
    }
    Ok(contact)
}
