//! Errors of reading and building scene files, each naming the place in the file.

use std::fmt;
use std::path::PathBuf;

use super::echo::{self, Num};
use super::locate;
use super::path::{JsonPath, Location};
use crate::model::SystemError;

/// A scene file that cannot be read, parsed or built.
///
/// Displayed as `path: what is wrong (line L, column C)`, e.g.
/// `particles[5].mass: particle 5 is free, so its mass must be positive and finite (got 0) (line 9, column 47)`.
/// Parse errors always have a [`Location`]; semantic errors found by the builder have one when
/// the scene came from text ([`SceneError::locate_in`] adds it). Boxed, so that `Result`s
/// carrying it stay one pointer wide.
#[derive(Debug)]
pub struct SceneError(Box<Inner>);

#[derive(Debug)]
struct Inner {
    path: JsonPath,
    location: Option<Location>,
    kind: SceneErrorKind,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.0.path.is_root() {
            write!(f, "{}: ", self.0.path)?;
        }
        write!(f, "{}", self.0.kind)?;
        if let Some(loc) = self.0.location {
            write!(f, " ({loc})")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.0.kind)
    }
}

/// What is wrong with a scene file.
///
/// Text quoted from the file (literals, keys, names, the parser's message) is elided in the
/// middle beyond [`super::MAX_ECHO_CHARS`] (messages: [`super::MAX_MESSAGE_CHARS`]) characters.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneErrorKind {
    /// The file could not be read.
    #[error("cannot read the scene file {}: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is larger than the limit on scene files.
    #[error("the scene file {} has {bytes} bytes or more, above the limit of {limit} bytes (raise it with --max-scene-bytes)", file.display())]
    TooLarge {
        /// The file.
        file: PathBuf,
        /// Its size, or how much was read before stopping.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// The text does not start like a JSON object (after an optional byte-order mark and
    /// white space): not a scene file at all, e.g. a binary file or a device.
    #[error("does not start with `{{` as a JSON scene does (first byte 0x{byte:02x} at offset {offset})")]
    NotJson {
        /// The first byte that is not white space.
        byte: u8,
        /// Its offset in bytes.
        offset: usize,
    },
    /// The text is not UTF-8 (JSON must be).
    #[error("the text is not valid UTF-8")]
    NotUtf8,
    /// Not valid JSON, or a value of the wrong type (serde_json's message).
    #[error("{message}")]
    Syntax {
        /// serde_json's description, without its position.
        message: String,
    },
    /// A required field is absent.
    #[error("missing field `{field}`")]
    MissingField {
        /// The field's name.
        field: String,
    },
    /// A field the format does not have (often a typo).
    #[error("{message}")]
    UnknownField {
        /// The field's name.
        field: String,
        /// serde_json's description, listing the expected fields.
        message: String,
    },
    /// A number too large for an f64 (it would be infinite), e.g. `1e999`.
    #[error("the number {literal} is out of range (it would be infinite)")]
    NumberOutOfRange {
        /// The literal as written.
        literal: String,
    },
    /// NaN or an infinity (possible in a scene built from Rust).
    #[error("{} is not a finite number", Num(*value))]
    NonFinite {
        /// The value.
        value: f64,
    },
    /// `dimension` is neither 2 nor 3.
    #[error("dimension {dimension} is not supported (2 or 3)")]
    UnsupportedDimension {
        /// The dimension in the file.
        dimension: usize,
    },
    /// The file's dimension differs from the one it is built in.
    #[error("the scene is {file}-dimensional but is being built as a {requested}-dimensional system")]
    WrongDimension {
        /// The dimension in the file.
        file: usize,
        /// The dimension asked for.
        requested: usize,
    },
    /// A vector with the wrong number of components.
    #[error("has {found} components, but the scene is {expected}-dimensional")]
    DimensionMismatch {
        /// The scene's dimension.
        expected: usize,
        /// Components given.
        found: usize,
    },
    /// A free particle with zero, negative or non-finite mass.
    #[error(
        "particle {particle} is free, so its mass must be positive and finite (got {}); pin it or give it a mass", Num(*mass)
    )]
    InvalidMass {
        /// Particle index.
        particle: usize,
        /// The mass given.
        mass: f64,
    },
    /// A free particle whose mass is positive but so small that 1/m overflows (a subnormal
    /// number: below [`super::MIN_MASS`]).
    #[error(
        "particle {particle} is free and its mass {mass:e} kg is below {:e} kg, the smallest normal number, so 1/m would overflow",
        super::MIN_MASS
    )]
    MassTooSmall {
        /// Particle index.
        particle: usize,
        /// The mass given.
        mass: f64,
    },
    /// The step size is longer than the run (the run would end after zero steps).
    #[error("the step size dt = {} s is longer than the run, t_end = {} s", Num(*dt), Num(*t_end))]
    StepLongerThanRun {
        /// The step size.
        dt: f64,
        /// The end time.
        t_end: f64,
    },
    /// A spring endpoint that is not a particle of the scene.
    #[error("spring {spring} refers to particle {particle}, but the scene has {n_particles} particles (0..={})", n_particles.saturating_sub(1))]
    SpringEndpoint {
        /// Spring index in its list.
        spring: usize,
        /// The endpoint given.
        particle: usize,
        /// Number of particles.
        n_particles: usize,
    },
    /// A spring from a particle to itself.
    #[error("spring {spring} connects particle {particle} to itself")]
    SelfSpring {
        /// Spring index in its list.
        spring: usize,
        /// The particle.
        particle: usize,
    },
    /// An anchor spring on a particle that does not exist.
    #[error("anchor {anchor} is attached to particle {particle}, but the scene has {n_particles} particles")]
    AnchorParticle {
        /// Anchor index in its list.
        anchor: usize,
        /// The particle given.
        particle: usize,
        /// Number of particles.
        n_particles: usize,
    },
    /// Settings of one particle that contradict each other.
    #[error("particle {particle}: {reason}")]
    Conflict {
        /// Particle index.
        particle: usize,
        /// What contradicts what.
        reason: &'static str,
    },
    /// A quantity that must be positive (time step, end time, frequency, …).
    #[error("{quantity} must be positive (got {})", Num(*value))]
    NotPositive {
        /// What it is.
        quantity: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that must not be negative (stiffness, damping, rest length, …).
    #[error("{quantity} must not be negative (got {})", Num(*value))]
    Negative {
        /// What it is.
        quantity: &'static str,
        /// The value given.
        value: f64,
    },
    /// An integrator name that is not in [`crate::integrator::IntegratorKind`].
    #[error("unknown integrator `{name}` (known: {known})")]
    UnknownIntegrator {
        /// The name given.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// The particle system refused the scene (a check the builder does not repeat).
    #[error(transparent)]
    System(#[from] SystemError),
}

impl SceneError {
    /// An error at `path` with no location yet.
    pub fn at(path: JsonPath, kind: SceneErrorKind) -> Self {
        Self(Box::new(Inner { path, location: None, kind }))
    }

    /// The error with its line and column set.
    pub(crate) fn with_location(mut self, location: Location) -> Self {
        self.0.location = Some(location);
        self
    }

    /// Where in the file (the root path for the whole file).
    pub fn path(&self) -> &JsonPath {
        &self.0.path
    }

    /// Line and column in the text, when known.
    pub fn location(&self) -> Option<Location> {
        self.0.location
    }

    /// What is wrong.
    pub fn kind(&self) -> &SceneErrorKind {
        &self.0.kind
    }

    /// Adds the line and column of [`SceneError::path`] in `text` (the text the scene was
    /// parsed from) when the error has none.
    pub fn locate_in(mut self, text: &str) -> Self {
        let text = super::read::without_bom(text);
        if self.0.location.is_none() && !self.0.path.is_root() {
            self.0.location = locate::location_of(text, &self.0.path);
        }
        self
    }

    /// Classifies a serde_json error on `text` and names its path.
    pub(crate) fn from_json(err: &serde_json::Error, text: &str) -> Self {
        let (line, column) = (err.line(), err.column());
        let location = (line > 0).then_some(Location { line, column });
        let path = locate::path_at(text, line, column);
        let full = err.to_string();
        let suffix = format!(" at line {line} column {column}");
        let message = full.strip_suffix(&suffix).unwrap_or(&full);
        let kind = if let Some(literal) =
            locate::number_before(text, line, column).filter(|l| l.parse::<f64>().is_ok_and(|x| x.is_infinite()))
        {
            SceneErrorKind::NumberOutOfRange { literal: echo::literal(literal) }
        } else if let Some(field) = backquoted_after(message, "missing field `") {
            SceneErrorKind::MissingField { field: echo::literal(field) }
        } else if let Some(field) = backquoted_after(message, "unknown field `") {
            SceneErrorKind::UnknownField { field: echo::literal(field), message: echo::message(message) }
        } else {
            SceneErrorKind::Syntax { message: echo::message(message) }
        };
        Self(Box::new(Inner { path, location, kind }))
    }

    /// The error for a file that cannot be read.
    pub(crate) fn read(file: PathBuf, source: std::io::Error) -> Self {
        Self::at(JsonPath::root(), SceneErrorKind::Read { file, source })
    }
}

/// `field` from messages of the form `{prefix}field` followed by a backquote (serde's wording
/// for missing and unknown fields).
fn backquoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = message.strip_prefix(prefix)?;
    rest.find('`').map(|end| &rest[..end])
}
