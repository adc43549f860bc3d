//! The `contact` force entry of a scene file: obstacles (planes, spheres) and their penalty.
//!
//! ```json
//! {"type": "contact", "stiffness": 1e4, "thickness": 0.005,
//!  "obstacles": [{"type": "plane", "normal": [0, 0, 1], "point": [0, 0, 0]},
//!                {"type": "sphere", "center": [0.5, 0.5, 0.3], "radius": 0.25}]}
//! ```
//! Builds a [`crate::force::Contact`]: every particle against every obstacle, with the C²
//! penalty [`crate::force::ContactPenalty`] of stiffness k (N/m) acting within `thickness` δ
//! (m) of each surface. A plane's `normal` points out of the solid and need not have unit
//! length (it is normalized); `point` defaults to the origin. `"friction": μ` adds smoothed
//! Coulomb friction ([`crate::force::ContactFriction`]), viscous below `"slip_speed"` (m/s,
//! default 0.01).

use serde::{Deserialize, Deserializer, Serialize};

use super::tagged::{self, unknown_type, Tagged};

/// `{"type": "contact", "stiffness": k, "thickness": δ, "obstacles": [...]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Penalty stiffness k in N/m.
    pub stiffness: f64,
    /// Thickness δ of the contact layer in m (> 0).
    pub thickness: f64,
    /// The obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// Friction coefficient μ (default 0: frictionless).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub friction: f64,
    /// Slip speed v_ε in m/s below which friction is viscous (default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slip_speed: Option<f64>,
}

/// Default [`ContactSpec::slip_speed`] in m/s.
pub const DEFAULT_SLIP_SPEED: f64 = 0.01;

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// One obstacle, tagged by `"type"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum ObstacleSpec {
    /// The half-space behind a plane ([`crate::force::Obstacle::Plane`]).
    Plane(PlaneSpec),
    /// A ball ([`crate::force::Obstacle::Sphere`]).
    Sphere(SphereSpec),
}

/// `{"type": "plane", "normal": [0, 0, 1], "point": [0, 0, 0]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Outward normal (any non-zero length).
    pub normal: Vec<f64>,
    /// A point of the plane (default: the origin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<Vec<f64>>,
}

/// `{"type": "sphere", "center": [0, 0, 0], "radius": 0.25}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Centre.
    pub center: Vec<f64>,
    /// Radius in m (> 0).
    pub radius: f64,
}

const TYPES: &[&str] = &["plane", "sphere"];

impl Tagged for ObstacleSpec {
    const WHAT: &'static str = "obstacle type";
    const TYPES: &'static [&'static str] = TYPES;

    fn from_fields<'de, D: Deserializer<'de>>(tag: &str, fields: D) -> Result<Self, D::Error> {
        Ok(match tag {
            "plane" => Self::Plane(PlaneSpec::deserialize(fields)?),
            "sphere" => Self::Sphere(SphereSpec::deserialize(fields)?),
            other => return Err(unknown_type::<Self, _>(other)),
        })
    }
}

impl<'de> Deserialize<'de> for ObstacleSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        tagged::deserialize(deserializer)
    }
}
