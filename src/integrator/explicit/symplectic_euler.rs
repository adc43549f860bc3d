use super::{fit, second_order_integrator};
use crate::ode::SecondOrderSystem;

/// Symplectic Euler, velocity first: v₁ = v₀ + h·a(x₀, v₀, t₀), x₁ = x₀ + h·v₁. Order 1.
///
/// On x'' = −ω²x the one-step map has determinant 1 and trace 2 − θ² (θ = hω): bounded iff
/// 0 < θ < 2, conserving ½(v² + ω²x² − hω²xv) exactly (Hairer, Lubich & Wanner, GNI §VI.3).
#[derive(Clone, Debug, Default)]
pub struct SymplecticEuler {
    a: Vec<f64>,
    xdot: Vec<f64>,
}

impl SymplecticEuler {
    /// One step in place; returns the number of force evaluations (1).
    pub fn step_second_order(
        &mut self,
        sys: &mut impl SecondOrderSystem,
        t: f64,
        x: &mut [f64],
        v: &mut [f64],
        h: f64,
    ) -> usize {
        fit(&mut self.a, x.len());
        fit(&mut self.xdot, x.len());
        sys.acceleration(t, x, v, &mut self.a);
        v.iter_mut().zip(&self.a).for_each(|(vi, ai)| *vi += h * ai);
        sys.position_rate(t + h, v, &mut self.xdot);
        x.iter_mut().zip(&self.xdot).for_each(|(xi, di)| *xi += h * di);
        1
    }

    fn forget(&mut self) {}
}

/// Symplectic Euler, position first (the adjoint): x₁ = x₀ + h·v₀, v₁ = v₀ + h·a(x₁, v₀, t₀ + h).
/// Order 1; same map determinant (1), trace (2 − θ²) and stability (0 < θ < 2) as
/// [`SymplecticEuler`], conserving ½(v² + ω²x² + hω²xv) (GNI §VI.3).
#[derive(Clone, Debug, Default)]
pub struct SymplecticEulerAdjoint {
    a: Vec<f64>,
    xdot: Vec<f64>,
}

impl SymplecticEulerAdjoint {
    /// One step in place; returns the number of force evaluations (1).
    pub fn step_second_order(
        &mut self,
        sys: &mut impl SecondOrderSystem,
        t: f64,
        x: &mut [f64],
        v: &mut [f64],
        h: f64,
    ) -> usize {
        fit(&mut self.a, x.len());
        fit(&mut self.xdot, x.len());
        sys.position_rate(t, v, &mut self.xdot);
        x.iter_mut().zip(&self.xdot).for_each(|(xi, di)| *xi += h * di);
        sys.acceleration(t + h, x, v, &mut self.a);
        v.iter_mut().zip(&self.a).for_each(|(vi, ai)| *vi += h * ai);
        1
    }

    fn forget(&mut self) {}
}

second_order_integrator!(SymplecticEuler, "symplectic-euler", true);
// Its only evaluation is at (t₀ + h, x₁, v₀).
second_order_integrator!(SymplecticEulerAdjoint, "symplectic-euler-adjoint", false);
