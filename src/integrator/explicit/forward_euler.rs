use super::fit;
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{SchemeInfo, SchemeType, StabilityModel};
use crate::ode::OdeSystem;

/// Forward Euler: y₁ = y₀ + h·F(y₀, t₀). Order 1.
///
/// Amplification R(z) = 1 + z on y' = λy: stable for |1 + hλ| ≤ 1 (h ≤ 2/|λ| on the negative
/// real axis); on an undamped oscillator energy grows by exactly 1 + h²ω² per step, so it is
/// unstable there for every h > 0 (Hairer & Wanner, *Solving ODEs II*, §IV.2).
///
/// ```
/// use stiff::prelude::*;
/// // x'' = −x (unit mass, unit spring): the energy grows by exactly 1 + h² per step.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let (h, e0) = (0.1, sys.energy().mechanical());
/// sys.step(&mut ForwardEuler::default(), h).unwrap();
/// assert!((sys.energy().mechanical() / e0 - (1.0 + h * h)).abs() < 1e-14);
/// ```
#[derive(Clone, Debug, Default)]
pub struct ForwardEuler {
    k: Vec<f64>,
}

impl ForwardEuler {
    /// One step of `sys` from (t, y) in place.
    pub fn step_ode(&mut self, sys: &mut impl OdeSystem, t: f64, y: &mut [f64], h: f64) {
        fit(&mut self.k, y.len());
        sys.rhs(t, y, &mut self.k);
        y.iter_mut().zip(&self.k).for_each(|(yi, ki)| *yi += h * ki);
    }
}

impl SchemeType for ForwardEuler {
    const INFO: SchemeInfo = SchemeInfo::explicit(
        "forward-euler",
        1,
        Some(StabilityModel::Rational { numerator: &[1.0, 1.0], denominator: &[1.0] }),
    );
    fn with_options(_: NewtonOptions) -> Self {
        Self::default()
    }
}

single_step_scheme!(ForwardEuler, 1);
