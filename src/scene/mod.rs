//! Scene files: JSON descriptions of particle systems, their checked construction, and the
//! standard scenes ([`library`]).
//!
//! A scene names its `dimension` (2 or 3), its `particles`, its `forces` (tagged by `"type"`)
//! and a `run` section:
//!
//! ```json
//! {
//!   "dimension": 3,
//!   "particles": [
//!     {"position": [0.0, 0.0, 0.0], "pinned": true},
//!     {"position": [0.1, 0.0, 0.0], "velocity": [0.0, 0.0, 1.0], "mass": 0.01},
//!     {"position": [0.0, 0.5, 0.0], "kinematic": {"type": "oscillate", "amplitude": [0.0, 0.0, 0.1], "frequency": 2.0}}
//!   ],
//!   "forces": [
//!     {"type": "springs", "springs": [{"i": 0, "j": 1, "stiffness": 1e4, "damping": 0.1}]},
//!     {"type": "zero-length-springs", "springs": [{"i": 1, "j": 2, "stiffness": 10.0}]},
//!     {"type": "anchors", "anchors": [{"particle": 1, "anchor": [0.0, 0.0, -1.0], "stiffness": 5.0}]},
//!     {"type": "gravity", "g": [0.0, 0.0, -9.81]},
//!     {"type": "drag", "coefficient": 0.01, "wind": [1.0, 0.0, 0.0]},
//!     {"type": "contact", "stiffness": 1e4, "thickness": 0.005,
//!      "obstacles": [{"type": "plane", "normal": [0.0, 0.0, 1.0], "point": [0.0, 0.0, -2.0]}]}
//!   ],
//!   "run": {"integrator": "symplectic-euler", "dt": 1e-4, "t_end": 1.0, "output_interval": 0.1}
//! }
//! ```
//!
//! Defaults: `velocity` zero, `pinned` false, spring `rest_length` the initial distance,
//! `damping` 0, drag `wind` zero, oscillation `phase` 0, no `output_interval`. Kinematic paths
//! are `{"type": "linear", "velocity": u}` (p + u·t) and `{"type": "oscillate", "amplitude": a,
//! "frequency": f, "phase": φ}` (p + a·sin(2πf·t + φ)), relative to the particle's `position`.
//! Integrator names are those of [`crate::integrator::IntegratorKind`].
//!
//! Every error ([`SceneError`]) names the JSON path (`forces[0].springs[17].j`) and the line
//! and column. Not covered: the remaining forces of the library (user closures cannot be
//! written in JSON).
//!
//! Limits, each with its own error: files of at most [`DEFAULT_MAX_SCENE_BYTES`] (or the limit
//! given to [`read_scene_text`]); a leading byte-order mark is skipped; text from the file
//! quoted in an error is elided beyond [`MAX_ECHO_CHARS`]; free masses of at least
//! [`MIN_MASS`]; `dt ≤ t_end`. [`run_scene`] runs the `run` section with [`RunLimits`] (steps,
//! samples, the energy check) and is what `stiff run` does; the standard scenes report their
//! size before they are generated ([`SceneSize`]).
//!
//! ```
//! use stiff::scene::{SceneFile, library};
//! let text = library::hanging_cloth(&library::ClothOptions::default().n(4)).to_json_string();
//! let (mut cloth, run) = SceneFile::from_json_str(&text).unwrap().build::<3>().unwrap();
//! assert_eq!(cloth.len(), 16);
//! let mut integrator = run.integrator.build::<3>();
//! cloth.run_until(integrator.as_mut(), run.dt, 0.01, |_, _| {}).unwrap();
//! ```

mod build;
pub mod contact;
mod echo;
mod error;
mod file;
mod forces;
mod frequency;
mod json_format;
pub mod library;
mod locate;
mod path;
mod read;
mod runner;
mod size;
mod tagged;

pub use build::{DynScene, RunSettings, MIN_MASS};
pub use echo::{MAX_ECHO_CHARS, MAX_MESSAGE_CHARS};
// Formatting of numbers in messages, shared with the command line (not part of the API).
#[doc(hidden)]
pub use echo::{elide, Num};
pub use error::{SceneError, SceneErrorKind};
pub use file::{ParticleSpec, PathSpec, RunSpec, SceneFile};
pub use forces::{
    AnchorSpec, AnchorsSpec, DragSpec, ForceSpec, GravitySpec, SpringSpec, SpringsSpec, ZeroLengthSpringSpec,
    ZeroLengthSpringsSpec,
};
pub use json_format::{to_string_pretty, write_pretty};
pub use path::{JsonPath, Location, PathSegment};
pub use read::{read_scene_text, DEFAULT_MAX_SCENE_BYTES};
pub use runner::{
    check_limits, energy_check, energy_scale, run_scene, RunError, RunFailure, RunLimits, RunObserver, RunRecord,
    Sample, Stepping,
};
pub use size::{available_memory, SceneSize, SizeError, BYTES_PER_PARTICLE, BYTES_PER_SPRING};

use std::path::Path;

/// Parses and builds a scene from JSON text; every error carries its path and line/column.
pub fn load_str(text: &str) -> Result<DynScene, SceneError> {
    SceneFile::from_json_str(text)?.build_dyn().map_err(|e| e.locate_in(text))
}

/// Reads (at most [`DEFAULT_MAX_SCENE_BYTES`]), parses and builds a scene file.
pub fn load_file(file: &Path) -> Result<DynScene, SceneError> {
    load_str(&read_scene_text(file, DEFAULT_MAX_SCENE_BYTES)?)
}
