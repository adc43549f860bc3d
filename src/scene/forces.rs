//! Force entries of a scene file, tagged by `"type"` (`{"type": "springs", "springs": [...]}`;
//! read by [`super::tagged`] so that errors keep their position).

use serde::{Deserialize, Deserializer, Serialize};

use super::tagged::{self, unknown_type, Tagged};

/// One force of a scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum ForceSpec {
    /// Uniform gravity m·g ([`crate::force::Gravity`]).
    Gravity(GravitySpec),
    /// Linear drag −c(v − w) ([`crate::force::Drag`]).
    Drag(DragSpec),
    /// Hookean springs with along-spring damping ([`crate::force::HookeanSprings`]).
    Springs(SpringsSpec),
    /// Zero-rest-length springs between particles ([`crate::force::ZeroLengthSprings`]).
    ZeroLengthSprings(ZeroLengthSpringsSpec),
    /// Zero-rest-length springs to fixed points ([`crate::force::AnchorSprings`]).
    Anchors(AnchorsSpec),
    /// Smooth contact with planes and spheres ([`crate::force::Contact`], [`super::contact`]).
    Contact(super::contact::ContactSpec),
}

/// `{"type": "gravity", "g": [0, 0, -9.81]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// Acceleration g in m/s².
    pub g: Vec<f64>,
}

/// `{"type": "drag", "coefficient": 0.01, "wind": [1, 0, 0]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragSpec {
    /// Drag coefficient c in kg/s, applied to every particle.
    pub coefficient: f64,
    /// Wind velocity w (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<Vec<f64>>,
}

/// `{"type": "springs", "springs": [{"i": 0, "j": 1, "stiffness": 1e4}, ...]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringsSpec {
    /// The springs.
    pub springs: Vec<SpringSpec>,
}

/// One Hookean spring.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// First endpoint (particle index).
    pub i: usize,
    /// Second endpoint.
    pub j: usize,
    /// Stiffness k in N/m.
    pub stiffness: f64,
    /// Rest length L in m (default: the distance between the endpoints at t = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_length: Option<f64>,
    /// Along-spring damping k_d in N·s/m (default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub damping: f64,
}

/// `{"type": "zero-length-springs", "springs": [{"i": 0, "j": 1, "stiffness": 10}]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZeroLengthSpringsSpec {
    /// The springs.
    pub springs: Vec<ZeroLengthSpringSpec>,
}

/// One zero-rest-length spring between two particles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZeroLengthSpringSpec {
    /// First endpoint.
    pub i: usize,
    /// Second endpoint.
    pub j: usize,
    /// Stiffness k in N/m.
    pub stiffness: f64,
}

/// `{"type": "anchors", "anchors": [{"particle": 0, "anchor": [0, 0, 0], "stiffness": 1}]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnchorsSpec {
    /// The anchor springs.
    pub anchors: Vec<AnchorSpec>,
}

/// One zero-rest-length spring from a particle to a fixed point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnchorSpec {
    /// The particle.
    pub particle: usize,
    /// The fixed point c.
    pub anchor: Vec<f64>,
    /// Stiffness k in N/m.
    pub stiffness: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

const TYPES: &[&str] = &["gravity", "drag", "springs", "zero-length-springs", "anchors", "contact"];

impl ForceSpec {
    /// The `"type"` tag of this force.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Gravity(_) => TYPES[0],
            Self::Drag(_) => TYPES[1],
            Self::Springs(_) => TYPES[2],
            Self::ZeroLengthSprings(_) => TYPES[3],
            Self::Anchors(_) => TYPES[4],
            Self::Contact(_) => TYPES[5],
        }
    }
}

impl Tagged for ForceSpec {
    const WHAT: &'static str = "force type";
    const TYPES: &'static [&'static str] = TYPES;

    fn from_fields<'de, D: Deserializer<'de>>(tag: &str, fields: D) -> Result<Self, D::Error> {
        Ok(match tag {
            "gravity" => Self::Gravity(GravitySpec::deserialize(fields)?),
            "drag" => Self::Drag(DragSpec::deserialize(fields)?),
            "springs" => Self::Springs(SpringsSpec::deserialize(fields)?),
            "zero-length-springs" => Self::ZeroLengthSprings(ZeroLengthSpringsSpec::deserialize(fields)?),
            "anchors" => Self::Anchors(AnchorsSpec::deserialize(fields)?),
            "contact" => Self::Contact(super::contact::ContactSpec::deserialize(fields)?),
            other => return Err(unknown_type::<Self, _>(other)),
        })
    }
}

impl<'de> Deserialize<'de> for ForceSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        tagged::deserialize(deserializer)
    }
}
