//! The scene file format (JSON), as plain serde types.
//!
//! Vectors are `Vec<f64>` so that a file of either dimension parses; their lengths are checked
//! against `dimension` when the scene is built ([`SceneFile::build`]). Unknown fields are
//! rejected, so a typo such as `"masss"` is an error instead of a silently ignored value.

use std::path::Path;

use serde::{Deserialize, Deserializer, Serialize};

use super::error::SceneError;
use super::forces::ForceSpec;
use super::json_format;
use super::read::{read_scene_text, without_bom, DEFAULT_MAX_SCENE_BYTES};
use super::tagged::{self, unknown_type, Tagged};

/// A whole scene: particles, forces and how to run it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Dimension of the space, 2 or 3.
    pub dimension: usize,
    /// Free text describing the scene.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The particles; forces refer to them by their index in this list.
    pub particles: Vec<ParticleSpec>,
    /// The forces, in the order they are added to the system.
    #[serde(default)]
    pub forces: Vec<ForceSpec>,
    /// Integrator, step size and end time.
    pub run: RunSpec,
}

/// One particle.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Position at t = 0 (for a kinematic particle: the start of a linear path, the centre of
    /// an oscillating one).
    pub position: Vec<f64>,
    /// Velocity at t = 0 (default zero; not allowed on kinematic particles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Mass in kg; required and positive for a free particle, ignored for pinned and kinematic ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Held fixed at its position (default false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub pinned: bool,
    /// A prescribed motion instead of free motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kinematic: Option<PathSpec>,
}

/// A prescribed motion of a kinematic particle, relative to its `position` p.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum PathSpec {
    /// p(t) = p + u·t ([`crate::state::LinearPath`]).
    Linear {
        /// Velocity u.
        velocity: Vec<f64>,
    },
    /// p(t) = p + a·sin(2πf·t + φ) ([`crate::state::OscillatingPath`] centred on p).
    Oscillate {
        /// Amplitude vector a.
        amplitude: Vec<f64>,
        /// Frequency f in Hz.
        frequency: f64,
        /// Phase φ in radians (default 0).
        #[serde(default)]
        phase: f64,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinearFields {
    velocity: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OscillateFields {
    amplitude: Vec<f64>,
    frequency: f64,
    #[serde(default)]
    phase: f64,
}

impl Tagged for PathSpec {
    const WHAT: &'static str = "kinematic path type";
    const TYPES: &'static [&'static str] = &["linear", "oscillate"];

    fn from_fields<'de, D: Deserializer<'de>>(tag: &str, fields: D) -> Result<Self, D::Error> {
        Ok(match tag {
            "linear" => Self::Linear { velocity: LinearFields::deserialize(fields)?.velocity },
            "oscillate" => {
                let f = OscillateFields::deserialize(fields)?;
                Self::Oscillate { amplitude: f.amplitude, frequency: f.frequency, phase: f.phase }
            }
            other => return Err(unknown_type::<Self, _>(other)),
        })
    }
}

impl<'de> Deserialize<'de> for PathSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        tagged::deserialize(deserializer)
    }
}

/// How to run the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Integrator name as listed by [`crate::integrator::IntegratorKind`] (e.g. `"rk4"`).
    pub integrator: String,
    /// Step size h in s.
    pub dt: f64,
    /// End time in s (the run starts at t = 0).
    pub t_end: f64,
    /// Interval in s at which a run records energy and extent (none: only start and end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_interval: Option<f64>,
}

impl SceneFile {
    /// Parses a scene from JSON text (a leading byte-order mark is skipped). Errors name the
    /// path and the line and column.
    pub fn from_json_str(text: &str) -> Result<Self, SceneError> {
        let text = without_bom(text);
        serde_json::from_str(text).map_err(|e| SceneError::from_json(&e, text))
    }

    /// Reads and parses a scene file of at most [`DEFAULT_MAX_SCENE_BYTES`] (see
    /// [`super::read_scene_text`] for a different limit).
    pub fn from_path(file: &Path) -> Result<Self, SceneError> {
        Self::from_json_str(&read_scene_text(file, DEFAULT_MAX_SCENE_BYTES)?)
    }

    /// The scene as JSON: one line per particle, spring and force parameter set, so that line
    /// numbers in error messages point at one element.
    pub fn to_json_string(&self) -> String {
        json_format::to_string(self)
    }

    /// Number of particles.
    pub fn n_particles(&self) -> usize {
        self.particles.len()
    }

    /// Σ of the particles' masses (pinned and kinematic ones included when they have one).
    pub fn total_mass(&self) -> f64 {
        self.particles.iter().filter_map(|p| p.mass).sum()
    }
}
