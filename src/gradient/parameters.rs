//! Which quantities are differentiated: force parameter families, masses, initial positions
//! and velocities, each per element or as one scalar per set.

use super::GradientError;
use crate::force::{Force, MassDependence, ParameterSlots};
use crate::system::ParticleSystem;

/// What a [`Parameter`] is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// The family named `family` of force `force` (index in the system), e.g. the `stiffness`
    /// of a [`crate::force::HookeanSprings`] set (see [`Force::parameters`]).
    Force {
        /// Index of the force in the system.
        force: usize,
        /// Family name.
        family: String,
    },
    /// Masses of free particles (kg).
    Mass,
    /// Initial positions of free particles, D coordinates each (m).
    InitialPosition,
    /// Initial velocities of free particles, D coordinates each (m/s).
    InitialVelocity,
}

/// A differentiated quantity: which one, over which elements (springs of a set, particles),
/// and whether the elements share one scalar.
///
/// A **shared** parameter is one scalar p for the whole selection that keeps the elements'
/// ratios: element e takes r_e·p with r_e = p_e/p_ref fixed at declaration, p_ref the largest
/// |p_e| (all r_e = 1 when every p_e is 0). So "the stiffness of the cloth" is the structural
/// k, and the bend springs stay at 0.1·k. ∂L/∂p = Σ_e r_e·∂L/∂p_e.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// The quantity.
    pub quantity: Quantity,
    /// One scalar for the selection (default for force families and masses) rather than one
    /// per element; not allowed for initial positions and velocities.
    pub shared: bool,
    /// Selected elements (springs of the set, particles); `None`: all of them (for masses
    /// and initial states, every free particle).
    pub elements: Option<Vec<usize>>,
}

impl Parameter {
    /// The family `family` of force `force`, one scalar for all its elements.
    pub fn force(force: usize, family: &str) -> Self {
        Self { quantity: Quantity::Force { force, family: family.to_string() }, shared: true, elements: None }
    }

    /// The masses of the free particles, one scalar for all.
    pub fn mass() -> Self {
        Self { quantity: Quantity::Mass, shared: true, elements: None }
    }

    /// Every coordinate of the free particles' initial positions.
    pub fn initial_positions() -> Self {
        Self { quantity: Quantity::InitialPosition, shared: false, elements: None }
    }

    /// Every coordinate of the free particles' initial velocities.
    pub fn initial_velocities() -> Self {
        Self { quantity: Quantity::InitialVelocity, shared: false, elements: None }
    }

    /// One scalar per element instead of one shared.
    pub fn each(mut self) -> Self {
        self.shared = false;
        self
    }

    /// Restricts the parameter to `elements` (springs of the set, or particles).
    pub fn only(mut self, elements: Vec<usize>) -> Self {
        self.elements = Some(elements);
        self
    }

    /// Parses a parameter path against a system:
    /// - `LABEL.FAMILY` — a force family, shared (`springs.stiffness`, `drag.coefficient`,
    ///   `gravity.g`); LABEL is a force's name or its last word (`springs` for
    ///   "hookean springs"), `LABEL#k` the k-th force that matches (from 0) when several do;
    /// - `mass` — the free particles' masses, shared;
    /// - `x0`, `v0` — initial positions, velocities of every free particle;
    /// - a trailing `[]` makes a force family or the masses one scalar per element
    ///   (`springs.damping[]`, `mass[]`).
    pub fn parse<const D: usize>(path: &str, sys: &ParticleSystem<D>) -> Result<Self, GradientError> {
        let err = |reason| GradientError::Path { path: path.to_string(), reason };
        let trimmed = path.trim();
        let (body, each) = match trimmed.strip_suffix("[]") {
            Some(b) => (b, true),
            None => (trimmed, false),
        };
        let shared = |p: Parameter| if each { p.each() } else { p };
        match body {
            "mass" => return Ok(shared(Parameter::mass())),
            "x0" => return Ok(Parameter::initial_positions()),
            "v0" => return Ok(Parameter::initial_velocities()),
            _ => {}
        }
        let (label, family) = body.split_once('.').ok_or(err("expected LABEL.FAMILY, mass, x0 or v0"))?;
        if family.is_empty() || label.is_empty() {
            return Err(err("empty force label or family"));
        }
        let (label, which) = match label.split_once('#') {
            Some((l, k)) => (l, Some(k.parse::<usize>().map_err(|_| err("`#` must be followed by a number"))?)),
            None => (label, None),
        };
        let matches: Vec<usize> = sys
            .model()
            .forces()
            .iter()
            .enumerate()
            .filter(|(_, f)| f.name() == label || force_label(f.as_ref()) == label)
            .map(|(i, _)| i)
            .collect();
        let force = match (which, matches.len()) {
            (_, 0) => return Err(err("no force has this label")),
            (None, 1) => matches[0],
            (None, _) => return Err(err("several forces have this label: add #k")),
            (Some(k), n) if k < n => matches[k],
            (Some(_), _) => return Err(err("fewer forces have this label than #k asks")),
        };
        Ok(shared(Parameter::force(force, family)))
    }
}

/// Every parameter path [`Parameter::parse`] accepts for `sys`, in force order:
/// `LABEL.FAMILY` for each family of each force that has some (`LABEL#k.FAMILY` where several
/// forces share a label), then `mass` (unless a force reads the masses without a derivative),
/// `x0` and `v0`. A force family or `mass` with `[]` appended is one scalar per element.
pub fn parameter_paths<const D: usize>(sys: &ParticleSystem<D>) -> Vec<String> {
    let forces = sys.model().forces();
    let mut out = Vec::new();
    for (i, f) in forces.iter().enumerate() {
        let label = force_label(f.as_ref());
        let same: Vec<usize> = (0..forces.len()).filter(|&j| force_label(forces[j].as_ref()) == label).collect();
        let label = match same.iter().position(|&j| j == i) {
            Some(k) if same.len() > 1 => format!("{label}#{k}"),
            _ => label.to_string(),
        };
        out.extend(f.parameters().iter().map(|q| format!("{label}.{}", q.name)));
    }
    if forces.iter().all(|f| f.mass_dependence() != MassDependence::NotDifferentiable) {
        out.push("mass".into());
    }
    out.extend(["x0".to_string(), "v0".to_string()]);
    out
}

/// The short label of a force in parameter paths: the last word of its name.
pub fn force_label<const D: usize>(force: &dyn Force<D>) -> &str {
    force.name().rsplit(' ').next().unwrap_or("")
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Target {
    Force { force: usize, family: usize },
    Mass,
    Position,
    Velocity,
}

/// One declared parameter, resolved against the system.
#[derive(Clone, Debug)]
struct Entry {
    target: Target,
    label: String,
    unit: &'static str,
    shared: bool,
    offset: usize,
    /// Selected elements (springs, particles) in order.
    elements: Vec<usize>,
    /// r_e of each element (1 when not shared).
    ratios: Vec<f64>,
    /// The element whose ratio is ±1 (a shared parameter's value is its value over that).
    reference: usize,
    /// Scalars per element: D for initial states, 1 otherwise.
    dims: usize,
}

impl Entry {
    fn len(&self) -> usize {
        if self.shared {
            1
        } else {
            self.dims * self.elements.len()
        }
    }
}

/// The parameters of a gradient, resolved against one system: their order in the gradient
/// vector, names, current values, and where each force family's derivatives go.
///
/// ```
/// use stiff::gradient::{Parameter, Parameters};
/// use stiff::prelude::*;
/// let chain: ParticleSystem<2> = Chain::new(5).stiffness(1e3).build()?;
/// let params = Parameters::new(&chain, &[
///     Parameter::parse("springs.stiffness", &chain)?,
///     Parameter::parse("mass[]", &chain)?,
/// ])?;
/// assert_eq!(params.len(), 1 + 4); // one shared k, four free masses
/// assert_eq!(params.values(&chain)[0], 1e3);
/// assert_eq!(params.names()[1], "mass[1]");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct Parameters {
    entries: Vec<Entry>,
    len: usize,
    /// Merged slots per force family, per particle (masses) and per coordinate (initial state).
    families: Vec<(usize, usize, ParameterSlots)>,
    mass: Option<ParameterSlots>,
    position: Option<ParameterSlots>,
    velocity: Option<ParameterSlots>,
}

impl Parameters {
    /// Resolves `list` against `sys`.
    ///
    /// # Errors
    /// A force, family or element that does not exist, a particle that is not free, an empty
    /// or repeated selection, two parameters covering the same scalar, shared initial states,
    /// and masses in a scene with a force that reads them without a derivative
    /// ([`MassDependence::NotDifferentiable`]).
    pub fn new<const D: usize>(sys: &ParticleSystem<D>, list: &[Parameter]) -> Result<Self, GradientError> {
        let model = sys.model();
        let forces = model.forces();
        let free: Vec<bool> = model.kinds().iter().map(|k| k.is_free()).collect();
        let mut entries: Vec<Entry> = Vec::with_capacity(list.len());
        let mut offset = 0;
        for p in list {
            let (target, label, unit, count, values): (Target, String, &'static str, usize, Vec<f64>) = match &p
                .quantity
            {
                Quantity::Force { force, family } => {
                    let f = forces.get(*force).ok_or_else(|| GradientError::UnknownForce {
                        parameter: format!("force {force}.{family}"),
                        force: *force,
                        n_forces: forces.len(),
                    })?;
                    let families = f.parameters();
                    let label = format!("{}.{family}", force_label(f.as_ref()));
                    let kind =
                        families.iter().position(|q| q.name == family).ok_or_else(|| GradientError::UnknownFamily {
                            parameter: label.clone(),
                            force: *force,
                            force_name: f.name().to_string(),
                            family: family.clone(),
                            available: families.iter().map(|q| q.name).collect::<Vec<_>>().join(", "),
                        })?;
                    let q = families[kind];
                    let values = (0..q.count).map(|i| f.parameter(kind, i).unwrap_or(0.0)).collect();
                    (Target::Force { force: *force, family: kind }, label, q.unit, q.count, values)
                }
                Quantity::Mass => {
                    if let Some((i, f)) = forces
                        .iter()
                        .enumerate()
                        .find(|(_, f)| f.mass_dependence() == MassDependence::NotDifferentiable)
                    {
                        return Err(GradientError::MassNotDifferentiable { force: i, name: f.name().to_string() });
                    }
                    (Target::Mass, "mass".into(), "kg", free.len(), model.masses().to_vec())
                }
                Quantity::InitialPosition => (Target::Position, "x0".into(), "m", free.len(), Vec::new()),
                Quantity::InitialVelocity => (Target::Velocity, "v0".into(), "m/s", free.len(), Vec::new()),
            };
            let per_particle = !matches!(target, Target::Force { .. });
            let elements = match &p.elements {
                Some(e) => e.clone(),
                None if per_particle => (0..count).filter(|&i| free[i]).collect(),
                None => (0..count).collect(),
            };
            let selection = |reason| GradientError::Selection { parameter: label.clone(), reason };
            if elements.is_empty() {
                return Err(selection("selects no element"));
            }
            let mut seen = vec![false; count];
            for &e in &elements {
                if e >= count {
                    return Err(GradientError::ElementOutOfRange { parameter: label.clone(), element: e, count });
                }
                if std::mem::replace(&mut seen[e], true) {
                    return Err(selection("selects an element twice"));
                }
                if per_particle && !free[e] {
                    return Err(GradientError::NotFree { parameter: label.clone(), particle: e });
                }
            }
            if p.shared && matches!(target, Target::Position | Target::Velocity) {
                return Err(selection("initial positions and velocities cannot be shared"));
            }
            for other in &entries {
                if other.target == target && other.elements.iter().any(|e| seen[*e]) {
                    return Err(GradientError::Overlap { first: other.label.clone(), second: label });
                }
            }
            let (ratios, reference) = if p.shared {
                shared_ratios(&elements.iter().map(|&e| values[e]).collect::<Vec<_>>())
            } else {
                (vec![1.0; elements.len()], 0)
            };
            let dims = if per_particle && !matches!(target, Target::Mass) { D } else { 1 };
            let entry = Entry { target, label, unit, shared: p.shared, offset, elements, ratios, reference, dims };
            offset += entry.len();
            entries.push(entry);
        }
        if u32::try_from(offset).is_err() {
            return Err(GradientError::Selection {
                parameter: "all".into(), reason: "more than 2³² − 1 parameters"
            });
        }
        let mut this = Self { entries, len: offset, families: Vec::new(), mass: None, position: None, velocity: None };
        this.build_slots::<D>(sys);
        Ok(this)
    }

    fn build_slots<const D: usize>(&mut self, sys: &ParticleSystem<D>) {
        let n_particles = sys.len();
        for e in &self.entries {
            let slots = match e.target {
                Target::Force { force, family } => {
                    let count = sys.model().forces()[force].parameters()[family].count;
                    let i = match self.families.iter().position(|(f, k, _)| (*f, *k) == (force, family)) {
                        Some(i) => i,
                        None => {
                            self.families.push((force, family, ParameterSlots::none(count)));
                            self.families.len() - 1
                        }
                    };
                    &mut self.families[i].2
                }
                Target::Mass => self.mass.get_or_insert_with(|| ParameterSlots::none(n_particles)),
                Target::Position => self.position.get_or_insert_with(|| ParameterSlots::none(D * n_particles)),
                Target::Velocity => self.velocity.get_or_insert_with(|| ParameterSlots::none(D * n_particles)),
            };
            for (k, (&el, &ratio)) in e.elements.iter().zip(&e.ratios).enumerate() {
                match (e.target, e.shared) {
                    (Target::Position | Target::Velocity, _) => {
                        for r in 0..D {
                            slots.set(D * el + r, e.offset + D * k + r, 1.0);
                        }
                    }
                    (_, true) => slots.set(el, e.offset, ratio),
                    (_, false) => slots.set(el, e.offset + k, 1.0),
                }
            }
        }
    }

    /// Number of scalar parameters (the length of the gradient).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is differentiated.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The name of every scalar: `springs.stiffness` (shared), `springs.stiffness[12]`,
    /// `mass[3]`, `x0[3].y`.
    pub fn names(&self) -> Vec<String> {
        const AXES: [&str; 3] = ["x", "y", "z"];
        let mut out = Vec::with_capacity(self.len);
        for e in &self.entries {
            match (e.target, e.shared) {
                (_, true) => out.push(e.label.clone()),
                (Target::Position | Target::Velocity, _) => {
                    for &p in &e.elements {
                        for r in 0..e.dims {
                            out.push(format!("{}[{p}].{}", e.label, AXES.get(r).copied().unwrap_or("?")));
                        }
                    }
                }
                _ => out.extend(e.elements.iter().map(|el| format!("{}[{el}]", e.label))),
            }
        }
        out
    }

    /// The SI unit of every scalar.
    pub fn units(&self) -> Vec<&'static str> {
        let mut out = Vec::with_capacity(self.len);
        for e in &self.entries {
            out.extend(std::iter::repeat_n(e.unit, e.len()));
        }
        out
    }

    /// True for the scalars that must stay positive (stiffness, damping, masses, rest lengths,
    /// drag: every force family except gravity's g, which may have either sign), for choosing
    /// a log reparametrization.
    pub fn positive(&self) -> Vec<bool> {
        let mut out = Vec::with_capacity(self.len);
        for e in &self.entries {
            let n = e.len();
            let positive = match e.target {
                Target::Mass => true,
                Target::Force { .. } => !e.label.ends_with(".g"),
                Target::Position | Target::Velocity => false,
            };
            out.extend(std::iter::repeat_n(positive, n));
        }
        out
    }

    /// Current values in `sys`.
    pub fn values<const D: usize>(&self, sys: &ParticleSystem<D>) -> Vec<f64> {
        let model = sys.model();
        let mut out = vec![0.0; self.len];
        for e in &self.entries {
            let value = |el: usize| match e.target {
                Target::Force { force, family } => model.forces()[force].parameter(family, el).unwrap_or(0.0),
                Target::Mass => model.masses()[el],
                _ => 0.0,
            };
            match (e.target, e.shared) {
                (Target::Position | Target::Velocity, _) => {
                    let state = if e.target == Target::Position { sys.positions() } else { sys.velocities() };
                    for (k, &p) in e.elements.iter().enumerate() {
                        out[e.offset + D * k..][..D].copy_from_slice(&state[p]);
                    }
                }
                (_, true) => out[e.offset] = value(e.elements[e.reference]) / e.ratios[e.reference],
                (_, false) => {
                    for (k, &el) in e.elements.iter().enumerate() {
                        out[e.offset + k] = value(el);
                    }
                }
            }
        }
        out
    }

    /// Sets the parameters of `sys` to `values` (shared ones keep their elements' ratios).
    ///
    /// # Errors
    /// A wrong number of values; a value the force or the system refuses (a negative
    /// stiffness, a zero mass, a non-finite position). Values before the failing one are set.
    pub fn apply<const D: usize>(&self, sys: &mut ParticleSystem<D>, values: &[f64]) -> Result<(), GradientError> {
        if values.len() != self.len {
            return Err(GradientError::ValueCount { expected: self.len, found: values.len() });
        }
        let names = self.names();
        if self.entries.iter().any(|e| matches!(e.target, Target::Force { .. })) {
            let forces = sys.forces_mut();
            for e in &self.entries {
                let Target::Force { force, family } = e.target else { continue };
                for (k, (&el, &ratio)) in e.elements.iter().zip(&e.ratios).enumerate() {
                    let slot = e.offset + if e.shared { 0 } else { k };
                    let value = if e.shared { ratio * values[slot] } else { values[slot] };
                    forces[force].set_parameter(family, el, value).map_err(|source| GradientError::InvalidValue {
                        parameter: names[slot].clone(),
                        value,
                        source,
                    })?;
                }
            }
        }
        for e in &self.entries {
            match e.target {
                Target::Force { .. } => {}
                Target::Mass => {
                    for (k, (&p, &ratio)) in e.elements.iter().zip(&e.ratios).enumerate() {
                        let slot = e.offset + if e.shared { 0 } else { k };
                        let value = if e.shared { ratio * values[slot] } else { values[slot] };
                        sys.set_mass(p, value)
                            .map_err(|source| GradientError::InvalidState { parameter: names[slot].clone(), source })?;
                    }
                }
                Target::Position | Target::Velocity => {
                    let position = e.target == Target::Position;
                    for (k, &p) in e.elements.iter().enumerate() {
                        let v: [f64; D] = std::array::from_fn(|r| values[e.offset + D * k + r]);
                        if let Some(r) = v.iter().position(|c| !c.is_finite()) {
                            return Err(GradientError::InvalidState {
                                parameter: names[e.offset + D * k + r].clone(),
                                source: crate::model::SystemError::NonFinite {
                                    particle: p,
                                    quantity: if position { "position" } else { "velocity" },
                                    value: v[r],
                                },
                            });
                        }
                        let state = sys.state_mut();
                        if position {
                            state.positions_mut()[p] = v;
                        } else {
                            state.velocities_mut()[p] = v;
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The selected force families: (force, family, slots).
    pub(crate) fn families(&self) -> &[(usize, usize, ParameterSlots)] {
        &self.families
    }

    /// Slots of the masses, by particle.
    pub(crate) fn mass_slots(&self) -> Option<&ParameterSlots> {
        self.mass.as_ref()
    }

    /// Slots of the initial positions, by flat coordinate D·p + r.
    pub(crate) fn position_slots(&self) -> Option<&ParameterSlots> {
        self.position.as_ref()
    }

    /// Slots of the initial velocities, by flat coordinate.
    pub(crate) fn velocity_slots(&self) -> Option<&ParameterSlots> {
        self.velocity.as_ref()
    }
}

/// r_e = p_e/p_ref with p_ref the largest |p_e| (all 1 when every p_e is 0), and the index of
/// an element with r = 1.
fn shared_ratios(values: &[f64]) -> (Vec<f64>, usize) {
    let (reference, p_ref) =
        values.iter().enumerate().fold((0, 0.0f64), |best, (i, v)| if v.abs() > best.1 { (i, v.abs()) } else { best });
    if p_ref == 0.0 || !p_ref.is_finite() {
        return (vec![1.0; values.len()], 0);
    }
    (values.iter().map(|v| v / p_ref).collect(), reference)
}
