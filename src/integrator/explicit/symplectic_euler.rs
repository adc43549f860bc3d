use super::fit;
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{Scheme, SchemeInfo, SchemeType, StabilityModel, StepError, StepStats};
use crate::model::Model;
use crate::ode::SecondOrderSystem;
use crate::state::State;

/// Symplectic Euler, velocity first: v₁ = v₀ + h·a(x₀, v₀, t₀), x₁ = x₀ + h·v₁. Order 1.
///
/// On x'' = −ω²x the one-step map has determinant 1 and trace 2 − θ² (θ = hω): bounded iff
/// 0 < θ < 2, conserving ½(v² + ω²x² − hω²xv) exactly (Hairer, Lubich & Wanner, GNI §VI.3).
///
/// ```
/// use stiff::prelude::*;
/// // x'' = −x: ½(v² + x² − h·x·v) is conserved exactly, for any number of steps.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let h = 0.5;
/// let modified = |s: &ParticleSystem<2>| {
///     let (x, v) = (s.positions()[0][0], s.velocities()[0][0]);
///     0.5 * (v * v + x * x - h * x * v)
/// };
/// let m0 = modified(&sys);
/// let mut scheme = SymplecticEuler::default();
/// for _ in 0..1000 {
///     sys.step(&mut scheme, h).unwrap();
/// }
/// assert!((modified(&sys) - m0).abs() < 1e-12);
/// ```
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
}

/// The step matrix in (x, h·v) on x'' + c·x' + ω²x = 0 (q = h²ω², s = h·c):
/// v⁺ = v + h(−ω²x − c·v), x⁺ = x + h·v⁺.
fn step_matrix(q: f64, s: f64) -> [[f64; 2]; 2] {
    [[1.0 - q, 1.0 - s], [-q, 1.0 - s]]
}

impl SchemeType for SymplecticEuler {
    const INFO: SchemeInfo =
        SchemeInfo::explicit("symplectic-euler", 1, Some(StabilityModel::Partitioned(step_matrix)));
    fn with_options(_: NewtonOptions) -> Self {
        Self::default()
    }
}

impl<const D: usize> Scheme<D> for SymplecticEuler {
    fn info(&self) -> SchemeInfo {
        Self::INFO
    }
    fn first_evaluation_at_start(&self) -> bool {
        true
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        _error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t = state.t;
        let (x, v) = state.split_mut();
        stats.force_evaluations += self.step_second_order(model, t, x, v, h);
        Ok(())
    }
}
