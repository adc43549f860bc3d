use super::{fit, second_order_integrator};
use crate::ode::SecondOrderSystem;

/// Velocity Verlet (Störmer–Verlet, kick-drift-kick). Order 2.
///
/// v½ = v₀ + ½h·a(x₀, v₀, t₀), x₁ = x₀ + h·v½, v₁ = v½ + ½h·a(x₁, ṽ, t₀ + h), with ṽ = v½ for
/// velocity-independent forces (the symplectic scheme; one evaluation per step, the last
/// acceleration is reused) and the predictor ṽ = v₀ + h·a₀ when forces depend on v (keeps
/// order 2). On x'' = −ω²x: bounded iff θ = hω < 2, conserving ½(v² + ω²x²(1 − θ²/4))
/// (Hairer, Lubich & Wanner, GNI §I.1.4 and §VI.3).
///
/// The reuse of the last acceleration assumes the same system is stepped again from exactly
/// the (t, x) it ended at; [`crate::system::ParticleSystem::step`] calls `reset` when the model
/// changes.
#[derive(Clone, Debug, Default)]
pub struct VelocityVerlet {
    a: Vec<f64>,
    xdot: Vec<f64>,
    vpred: Vec<f64>,
    /// Time at which `a` was last evaluated (None: nothing to reuse), and the positions there,
    /// kept in a buffer of its own so that neither stepping nor `reset` reallocates.
    cached_t: Option<f64>,
    cached_x: Vec<f64>,
}

impl VelocityVerlet {
    /// One step in place; returns the number of force evaluations (1 when the previous step's
    /// acceleration is reused, else 2).
    pub fn step_second_order(
        &mut self,
        sys: &mut impl SecondOrderSystem,
        t: f64,
        x: &mut [f64],
        v: &mut [f64],
        h: f64,
    ) -> usize {
        let n = x.len();
        fit(&mut self.a, n);
        fit(&mut self.xdot, n);
        let v_dep = sys.velocity_dependent();
        // a(x, t) is reused only for velocity-independent forces, at exactly the (t, x) it was
        // evaluated at (a state changed between steps is re-evaluated).
        let reuse = !v_dep && self.cached_t == Some(t) && self.cached_x.as_slice() == &*x;
        let mut evals = 0;
        if !reuse {
            sys.acceleration(t, x, v, &mut self.a);
            evals += 1;
        }
        if v_dep {
            fit(&mut self.vpred, n);
            for ((p, vi), ai) in self.vpred.iter_mut().zip(v.iter()).zip(&self.a) {
                *p = vi + h * ai;
            }
        }
        v.iter_mut().zip(&self.a).for_each(|(vi, ai)| *vi += 0.5 * h * ai);
        sys.position_rate(t + 0.5 * h, v, &mut self.xdot);
        x.iter_mut().zip(&self.xdot).for_each(|(xi, di)| *xi += h * di);
        let vel: &[f64] = if v_dep { &self.vpred } else { v };
        sys.acceleration(t + h, x, vel, &mut self.a);
        evals += 1;
        v.iter_mut().zip(&self.a).for_each(|(vi, ai)| *vi += 0.5 * h * ai);
        fit(&mut self.cached_x, n);
        self.cached_x.copy_from_slice(x);
        self.cached_t = Some(t + h);
        evals
    }

    fn forget(&mut self) {
        self.cached_t = None;
    }
}

// With velocity-dependent forces (or an empty cache) the first evaluation is a(t₀, x₀, v₀).
second_order_integrator!(VelocityVerlet, "velocity-verlet", true);
