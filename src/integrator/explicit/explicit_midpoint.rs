use super::fit;
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{SchemeInfo, SchemeType, StabilityModel};
use crate::ode::OdeSystem;

/// Explicit midpoint (RK2): k₁ = F(y₀, t₀), y₁ = y₀ + h·F(y₀ + ½h·k₁, t₀ + ½h). Order 2.
///
/// R(z) = 1 + z + z²/2: stable for h ≤ 2/|λ| on the negative real axis; not stable on the
/// imaginary axis (an undamped oscillator's energy grows by 1 + θ⁴/4 per step, θ = hω)
/// (Hairer & Wanner, *Solving ODEs II*, §IV.2).
///
/// ```
/// use stiff::integrator::explicit::ExplicitMidpoint;
/// use stiff::prelude::*;
/// // x'' = −x: the energy grows by exactly 1 + h⁴/4 per step.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let (h, e0) = (0.5, sys.energy().mechanical());
/// sys.step(&mut ExplicitMidpoint::default(), h).unwrap();
/// assert!((sys.energy().mechanical() / e0 - (1.0 + h.powi(4) / 4.0)).abs() < 1e-14);
/// ```
#[derive(Clone, Debug, Default)]
pub struct ExplicitMidpoint {
    k: Vec<f64>,
    mid: Vec<f64>,
}

impl ExplicitMidpoint {
    /// One step of `sys` from (t, y) in place.
    pub fn step_ode(&mut self, sys: &mut impl OdeSystem, t: f64, y: &mut [f64], h: f64) {
        fit(&mut self.k, y.len());
        fit(&mut self.mid, y.len());
        sys.rhs(t, y, &mut self.k);
        for ((m, yi), ki) in self.mid.iter_mut().zip(y.iter()).zip(&self.k) {
            *m = yi + 0.5 * h * ki;
        }
        sys.rhs(t + 0.5 * h, &self.mid, &mut self.k);
        y.iter_mut().zip(&self.k).for_each(|(yi, ki)| *yi += h * ki);
    }
}

impl SchemeType for ExplicitMidpoint {
    const INFO: SchemeInfo = SchemeInfo::explicit(
        "explicit-midpoint",
        2,
        Some(StabilityModel::Rational { numerator: &[1.0, 1.0, 0.5], denominator: &[1.0] }),
    );
    fn with_options(_: NewtonOptions) -> Self {
        Self::default()
    }
}

single_step_scheme!(ExplicitMidpoint, 2);
