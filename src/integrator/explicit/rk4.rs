use super::fit;
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{SchemeInfo, SchemeType, StabilityModel};
use crate::ode::OdeSystem;

/// Classical Runge–Kutta: y₁ = y₀ + h(k₁ + 2k₂ + 2k₃ + k₄)/6. Order 4.
///
/// R(z) = 1 + z + z²/2 + z³/6 + z⁴/24: stable on the negative real axis for hλ ≥ −2.7853
/// (the real root of z³ + 4z² + 12z + 24) and on the imaginary axis for hω ≤ 2√2, where the
/// oscillator energy factor is 1 − θ⁶/72 + θ⁸/576 (Hairer & Wanner, *Solving ODEs II*, §IV.2).
///
/// ```
/// use stiff::prelude::*;
/// // x'' = −x: the energy shrinks by exactly 1 − h⁶/72 + h⁸/576 per step.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let (h, e0) = (0.5, sys.energy().mechanical());
/// sys.step(&mut Rk4::default(), h).unwrap();
/// let exact = 1.0 - h.powi(6) / 72.0 + h.powi(8) / 576.0;
/// assert!((sys.energy().mechanical() / e0 - exact).abs() < 1e-14);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Rk4 {
    k: Vec<f64>,
    acc: Vec<f64>,
    stage: Vec<f64>,
}

impl Rk4 {
    /// One step of `sys` from (t, y) in place.
    pub fn step_ode(&mut self, sys: &mut impl OdeSystem, t: f64, y: &mut [f64], h: f64) {
        let n = y.len();
        fit(&mut self.k, n);
        fit(&mut self.acc, n);
        fit(&mut self.stage, n);
        // acc collects k₁ + 2k₂ + 2k₃ + k₄; stage holds the next stage's argument.
        sys.rhs(t, y, &mut self.k);
        self.acc.copy_from_slice(&self.k);
        for (c, w) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)] {
            for ((s, yi), ki) in self.stage.iter_mut().zip(y.iter()).zip(&self.k) {
                *s = yi + c * h * ki;
            }
            sys.rhs(t + c * h, &self.stage, &mut self.k);
            self.acc.iter_mut().zip(&self.k).for_each(|(a, ki)| *a += w * ki);
        }
        y.iter_mut().zip(&self.acc).for_each(|(yi, a)| *yi += h / 6.0 * a);
    }
}

impl SchemeType for Rk4 {
    const INFO: SchemeInfo = SchemeInfo::explicit(
        "rk4",
        4,
        Some(StabilityModel::Rational { numerator: &[1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0], denominator: &[1.0] }),
    );
    fn with_options(_: NewtonOptions) -> Self {
        Self::default()
    }
}

single_step_scheme!(Rk4, 4);
