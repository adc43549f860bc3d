//! Where emitted particles appear, how fast they leave, and how long they live.

use super::EmitterError;
use crate::random::{Distributions, Rng};

/// Distribution of an emitted particle's initial position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PositionDistribution<const D: usize> {
    /// Always the same point.
    Point([f64; D]),
    /// Uniform in the axis-aligned box `min ≤ x ≤ max` (componentwise).
    Box {
        /// Lower corner.
        min: [f64; D],
        /// Upper corner.
        max: [f64; D],
    },
    /// Uniform on the sphere |x − c| = r (normalised Gaussian direction).
    SphereSurface {
        /// Centre c.
        center: [f64; D],
        /// Radius r ≥ 0.
        radius: f64,
    },
    /// Uniform in the ball |x − c| ≤ r (direction times r·U^(1/D)).
    SphereVolume {
        /// Centre c.
        center: [f64; D],
        /// Radius r ≥ 0.
        radius: f64,
    },
    /// Uniform on the flat disc through c orthogonal to n with radius r: the (D−1)-ball
    /// {x : (x − c)·n = 0, |x − c| ≤ r} (a segment in 2D). Radius r·U^(1/(D−1)) keeps the
    /// density uniform in area.
    Disc {
        /// Centre c.
        center: [f64; D],
        /// Normal n (any nonzero length).
        normal: [f64; D],
        /// Radius r ≥ 0.
        radius: f64,
    },
}

/// Distribution of an emitted particle's initial velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VelocityDistribution<const D: usize> {
    /// Always the same velocity.
    Fixed([f64; D]),
    /// Direction uniform (in solid angle) within `half_angle` of `axis`, speed uniform in
    /// `[min_speed, max_speed]`. The polar angle θ has density ∝ sin^(D−2) θ on [0, half_angle],
    /// sampled by rejection from a uniform θ (accepts ≥ 2/π of proposals in 3D, all in 2D).
    Cone {
        /// Cone axis (any nonzero length).
        axis: [f64; D],
        /// Half opening angle in radians, in [0, π] (π: every direction).
        half_angle: f64,
        /// Least speed in m/s, ≥ 0.
        min_speed: f64,
        /// Greatest speed in m/s, ≥ `min_speed`.
        max_speed: f64,
    },
    /// Uniform in the box `min ≤ v ≤ max` (componentwise).
    UniformBox {
        /// Lower corner.
        min: [f64; D],
        /// Upper corner.
        max: [f64; D],
    },
}

/// How long an emitted particle lives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Lifetime {
    /// Never removed.
    #[default]
    Forever,
    /// Removed this many seconds after its birth.
    Fixed(f64),
    /// Lifetime uniform in `[min, max]` seconds.
    Uniform {
        /// Shortest lifetime, > 0.
        min: f64,
        /// Longest lifetime, ≥ `min`.
        max: f64,
    },
}

fn norm<const D: usize>(a: &[f64; D]) -> f64 {
    a.iter().map(|c| c * c).sum::<f64>().sqrt()
}

fn check_box<const D: usize>(name: &'static str, min: &[f64; D], max: &[f64; D]) -> Result<(), EmitterError> {
    EmitterError::check_vector(name, "min", min)?;
    EmitterError::check_vector(name, "max", max)?;
    for (lo, hi) in min.iter().zip(max) {
        EmitterError::check(name, "max", *hi, hi >= lo, ">= min componentwise")?;
    }
    Ok(())
}

fn check_direction<const D: usize>(
    name: &'static str,
    parameter: &'static str,
    a: &[f64; D],
) -> Result<(), EmitterError> {
    EmitterError::check_vector(name, parameter, a)?;
    let n = norm(a);
    EmitterError::check(name, parameter, n, n > 0.0, "nonzero length")
}

/// An orthonormal basis of the hyperplane orthogonal to the unit vector `n`: Gram–Schmidt on
/// the coordinate axes, leaving out the one most aligned with `n`. Entries `0..D−1` are used.
fn hyperplane_basis<const D: usize>(n: &[f64; D]) -> [[f64; D]; D] {
    let skip = (0..D).max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs())).unwrap_or(0);
    let mut basis = [[0.0; D]; D];
    for (k, axis) in (0..D).filter(|&a| a != skip).enumerate() {
        let mut e = [0.0; D];
        e[axis] = 1.0;
        for b in std::iter::once(n).chain(&basis[..k]) {
            let d: f64 = (0..D).map(|r| e[r] * b[r]).sum();
            (0..D).for_each(|r| e[r] -= d * b[r]);
        }
        basis[k] = unit(&e);
    }
    basis
}

fn unit<const D: usize>(a: &[f64; D]) -> [f64; D] {
    let n = norm(a);
    a.map(|c| c / n)
}

impl<const D: usize> PositionDistribution<D> {
    /// Checks that every parameter is finite and in range.
    pub fn validate(&self) -> Result<(), EmitterError> {
        match self {
            Self::Point(p) => EmitterError::check_vector("point", "position", p),
            Self::Box { min, max } => check_box("box", min, max),
            Self::SphereSurface { center, radius } | Self::SphereVolume { center, radius } => {
                let name = if matches!(self, Self::SphereSurface { .. }) { "sphere surface" } else { "sphere volume" };
                EmitterError::check_vector(name, "center", center)?;
                EmitterError::check(name, "radius", *radius, *radius >= 0.0, ">= 0")
            }
            Self::Disc { center, normal, radius } => {
                EmitterError::check_vector("disc", "center", center)?;
                check_direction("disc", "normal", normal)?;
                EmitterError::check("disc", "radius", *radius, *radius >= 0.0, ">= 0")
            }
        }
    }

    /// Draws one position.
    pub fn sample(&self, rng: &mut Rng) -> [f64; D] {
        match self {
            Self::Point(p) => *p,
            Self::Box { min, max } => std::array::from_fn(|r| rng.uniform_in(min[r], max[r])),
            Self::SphereSurface { center, radius } => {
                let u = rng.unit_vector::<D>();
                std::array::from_fn(|r| center[r] + radius * u[r])
            }
            Self::SphereVolume { center, radius } => {
                let u = rng.in_unit_ball::<D>();
                std::array::from_fn(|r| center[r] + radius * u[r])
            }
            Self::Disc { center, normal, radius } => {
                if D < 2 {
                    return *center;
                }
                let basis = hyperplane_basis(&unit(normal));
                // A uniform direction in the (D−1)-dimensional plane (Gaussian coefficients on
                // its orthonormal basis, normalised) and the radius for uniform area.
                let mut g = [0.0; D];
                let gn = loop {
                    g[..D - 1].iter_mut().for_each(|c| *c = rng.normal());
                    let gn = norm(&g);
                    if gn > 1e-100 {
                        break gn;
                    }
                };
                let rho = radius * rng.uniform().powf(1.0 / (D - 1) as f64);
                let mut x = *center;
                for (e, gk) in basis.iter().zip(&g[..D - 1]) {
                    (0..D).for_each(|r| x[r] += rho * gk / gn * e[r]);
                }
                x
            }
        }
    }
}

impl<const D: usize> VelocityDistribution<D> {
    /// Checks that every parameter is finite and in range.
    pub fn validate(&self) -> Result<(), EmitterError> {
        match self {
            Self::Fixed(v) => EmitterError::check_vector("fixed velocity", "velocity", v),
            Self::UniformBox { min, max } => check_box("velocity box", min, max),
            Self::Cone { axis, half_angle, min_speed, max_speed } => {
                check_direction("cone", "axis", axis)?;
                let a = *half_angle;
                EmitterError::check("cone", "half_angle", a, (0.0..=std::f64::consts::PI).contains(&a), "in [0, π]")?;
                EmitterError::check("cone", "min_speed", *min_speed, *min_speed >= 0.0, ">= 0")?;
                EmitterError::check("cone", "max_speed", *max_speed, max_speed >= min_speed, ">= min_speed")
            }
        }
    }

    /// Draws one velocity.
    pub fn sample(&self, rng: &mut Rng) -> [f64; D] {
        match self {
            Self::Fixed(v) => *v,
            Self::UniformBox { min, max } => std::array::from_fn(|r| rng.uniform_in(min[r], max[r])),
            Self::Cone { axis, half_angle, min_speed, max_speed } => {
                let a = unit(axis);
                let speed = rng.uniform_in(*min_speed, *max_speed);
                if D < 2 {
                    return a.map(|c| speed * c);
                }
                let sin_max = if *half_angle >= std::f64::consts::FRAC_PI_2 { 1.0 } else { half_angle.sin() };
                let theta = loop {
                    let theta = half_angle * rng.uniform();
                    let accept = (theta.sin() / sin_max).powi(D as i32 - 2);
                    // half_angle = 0 gives θ = 0 at once (and would divide by zero).
                    if sin_max == 0.0 || rng.uniform() < accept {
                        break theta;
                    }
                };
                // A uniform unit vector orthogonal to the axis.
                let w = loop {
                    let g = rng.unit_vector::<D>();
                    let d: f64 = (0..D).map(|r| g[r] * a[r]).sum();
                    let p: [f64; D] = std::array::from_fn(|r| g[r] - d * a[r]);
                    if norm(&p) > 1e-6 {
                        break unit(&p);
                    }
                };
                let (s, c) = theta.sin_cos();
                std::array::from_fn(|r| speed * (c * a[r] + s * w[r]))
            }
        }
    }
}

impl Lifetime {
    /// Checks that the lifetime is positive and finite.
    pub fn validate(&self) -> Result<(), EmitterError> {
        match *self {
            Self::Forever => Ok(()),
            Self::Fixed(l) => EmitterError::check("lifetime", "seconds", l, l > 0.0, "> 0"),
            Self::Uniform { min, max } => {
                EmitterError::check("lifetime", "min", min, min > 0.0, "> 0")?;
                EmitterError::check("lifetime", "max", max, max >= min, ">= min")
            }
        }
    }

    /// Draws one lifetime in seconds (infinite for [`Lifetime::Forever`]).
    pub fn sample(&self, rng: &mut Rng) -> f64 {
        match *self {
            Self::Forever => f64::INFINITY,
            Self::Fixed(l) => l,
            Self::Uniform { min, max } => rng.uniform_in(min, max),
        }
    }
}
