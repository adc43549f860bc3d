//! Fixed obstacles described by their signed distance φ(x) (positive outside).

use crate::force::math::{dot, norm, sub};

/// A fixed, smooth obstacle: a half-space bounded by a plane, or a ball (a disc in 2D).
///
/// Each gives its signed distance φ(x), its unit normal n = ∇φ and its curvature ∇²φ:
/// - plane n·x = c (n of unit length, pointing out of the solid): φ = n·x − c, ∇²φ = 0;
/// - sphere of centre c and radius R: with r = |x − c| and n̂ = (x − c)/r, φ = r − R,
///   ∇φ = n̂, ∇²φ = (I − n̂n̂ᵀ)/r.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Obstacle<const D: usize> {
    /// The solid half-space n·x < c (the ground: n = (0, 0, 1), c = height).
    Plane {
        /// Outward unit normal n.
        normal: [f64; D],
        /// Offset c: the surface is n·x = c.
        offset: f64,
    },
    /// The solid ball |x − c| < R.
    Sphere {
        /// Centre c.
        center: [f64; D],
        /// Radius R > 0.
        radius: f64,
    },
}

/// Where a point is relative to an obstacle: φ, n = ∇φ and the factor κ of the curvature
/// ∇²φ = κ·(I − n nᵀ) (0 for a plane, 1/r for a sphere).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity<const D: usize> {
    /// Signed distance φ in m (negative inside the solid).
    pub distance: f64,
    /// Outward unit normal n = ∇φ.
    pub normal: [f64; D],
    /// κ in ∇²φ = κ·(I − n nᵀ), in 1/m.
    pub curvature: f64,
}

impl<const D: usize> Obstacle<D> {
    /// The ground z = `height` (the last coordinate, so y = height in 2D), solid below.
    pub fn ground(height: f64) -> Self {
        let normal = std::array::from_fn(|r| if r + 1 == D { 1.0 } else { 0.0 });
        Self::Plane { normal, offset: height }
    }

    /// A plane through `point` with outward normal `normal` (normalized here; a zero normal
    /// gives a non-finite plane, which [`crate::force::Contact`] rejects when validated).
    pub fn plane(normal: [f64; D], point: [f64; D]) -> Self {
        let l = norm(&normal);
        let normal = std::array::from_fn(|r| normal[r] / l);
        Self::Plane { normal, offset: dot(&normal, &point) }
    }

    /// A ball of centre `center` and radius `radius`.
    pub fn sphere(center: [f64; D], radius: f64) -> Self {
        Self::Sphere { center, radius }
    }

    /// φ(x), n(x) and κ(x); `None` where the normal is undefined (the centre of a sphere).
    #[inline]
    pub fn proximity(&self, x: &[f64; D]) -> Option<Proximity<D>> {
        match *self {
            Self::Plane { normal, offset } => {
                Some(Proximity { distance: dot(&normal, x) - offset, normal, curvature: 0.0 })
            }
            Self::Sphere { center, radius } => {
                let d = sub(x, &center);
                let r = norm(&d);
                if r <= 1e-12 * radius {
                    return None;
                }
                Some(Proximity { distance: r - radius, normal: std::array::from_fn(|k| d[k] / r), curvature: 1.0 / r })
            }
        }
    }

    /// Signed distance φ(x) in m (`NaN` nowhere: the centre of a sphere is at −R).
    pub fn distance(&self, x: &[f64; D]) -> f64 {
        match *self {
            Self::Plane { normal, offset } => dot(&normal, x) - offset,
            Self::Sphere { center, radius } => norm(&sub(x, &center)) - radius,
        }
    }

    /// The obstacle's numbers, for validation: (what, value, must be positive).
    pub(crate) fn parameters(&self) -> impl Iterator<Item = (&'static str, f64, bool)> + '_ {
        let (vector, scalar): (&[f64; D], (&'static str, f64, bool)) = match self {
            Self::Plane { normal, offset } => (normal, ("offset", *offset, false)),
            Self::Sphere { center, radius } => (center, ("radius", *radius, true)),
        };
        let name = match self {
            Self::Plane { .. } => "normal",
            Self::Sphere { .. } => "center",
        };
        vector.iter().map(move |&c| (name, c, false)).chain(std::iter::once(scalar))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ground_and_sphere_distances() {
        let g = Obstacle::<3>::ground(-0.5);
        assert_eq!(g.distance(&[3.0, 1.0, 0.25]), 0.75);
        let s = Obstacle::sphere([0.0, 0.0, 1.0], 0.5);
        let p = s.proximity(&[0.0, 0.6, 1.8]).unwrap();
        assert!((p.distance - 0.5).abs() < 1e-15 && (p.curvature - 1.0).abs() < 1e-15);
        assert!((p.normal[1] - 0.6).abs() < 1e-15 && (p.normal[2] - 0.8).abs() < 1e-15);
        assert!(s.proximity(&[0.0, 0.0, 1.0]).is_none());
        let tilted = Obstacle::<2>::plane([3.0, 4.0], [1.0, 1.0]);
        assert!((tilted.distance(&[1.0, 1.0])).abs() < 1e-15);
        assert!((tilted.distance(&[1.6, 1.8]) - 1.0).abs() < 1e-15);
    }
}
