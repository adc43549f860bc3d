use super::fit;
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{Scheme, SchemeInfo, SchemeType, StabilityModel, StepError, StepStats};
use crate::model::Model;
use crate::ode::SecondOrderSystem;
use crate::state::State;

/// Velocity Verlet (Störmer–Verlet, kick-drift-kick). Order 2.
///
/// v½ = v₀ + ½h·a(x₀, v₀, t₀), x₁ = x₀ + h·v½, v₁ = v½ + ½h·a(x₁, ṽ, t₀ + h), with ṽ = v½ for
/// velocity-independent forces (the symplectic scheme; one evaluation per step, the last
/// acceleration is reused) and the predictor ṽ = v₀ + h·a₀ when forces depend on v (keeps
/// order 2). On x'' = −ω²x: bounded iff θ = hω < 2, conserving ½(v² + ω²x²(1 − θ²/4))
/// (Hairer, Lubich & Wanner, GNI §I.1.4 and §VI.3).
///
/// The reuse of the last acceleration assumes the same system is stepped again from exactly
/// the (t, x) the accepted step ended at; [`crate::system::ParticleSystem::step`] calls `reset`
/// when the model changes.
///
/// ```
/// use stiff::prelude::*;
/// // x'' = −x: ½(v² + x²(1 − h²/4)) is conserved exactly, at one force evaluation per step.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let h = 0.5;
/// let modified = |s: &ParticleSystem<2>| {
///     let (x, v) = (s.positions()[0][0], s.velocities()[0][0]);
///     0.5 * (v * v + x * x * (1.0 - h * h / 4.0))
/// };
/// let m0 = modified(&sys);
/// let mut scheme = VelocityVerlet::default();
/// let mut evaluations = 0;
/// for _ in 0..1000 {
///     evaluations += sys.step(&mut scheme, h).unwrap().force_evaluations;
/// }
/// assert!((modified(&sys) - m0).abs() < 1e-12);
/// assert_eq!(evaluations, 1001);
/// ```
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
    /// acceleration is reused, else 2). The acceleration at the end is kept for the next
    /// step, which reuses it when it starts from exactly the (t, x) this step ended at.
    pub fn step_second_order(
        &mut self,
        sys: &mut impl SecondOrderSystem,
        t: f64,
        x: &mut [f64],
        v: &mut [f64],
        h: f64,
    ) -> usize {
        let evals = self.kick_drift_kick(sys, t, x, v, h);
        self.keep_acceleration(t + h, x);
        evals
    }

    fn kick_drift_kick(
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
        // `a` is overwritten below: until the step is kept, nothing may be reused.
        self.cached_t = None;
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
        evals
    }

    /// `a` is the acceleration at (t, x): the next step from there reuses it.
    fn keep_acceleration(&mut self, t: f64, x: &[f64]) {
        fit(&mut self.cached_x, x.len());
        self.cached_x.copy_from_slice(x);
        self.cached_t = Some(t);
    }
}

/// The step matrix in (x, h·v) on x'' + c·x' + ω²x = 0 (q = h²ω², s = h·c): kick-drift-kick
/// with the predictor ṽ = v + h·a₀ in the second kick.
fn step_matrix(q: f64, s: f64) -> [[f64; 2]; 2] {
    let col = |x: f64, u: f64| {
        let ha0 = -q * x - s * u;
        let u_pred = u + ha0;
        let u_half = u + 0.5 * ha0;
        let x1 = x + u_half;
        let u1 = u_half + 0.5 * (-q * x1 - s * u_pred);
        [x1, u1]
    };
    let (c0, c1) = (col(1.0, 0.0), col(0.0, 1.0));
    [[c0[0], c1[0]], [c0[1], c1[1]]]
}

impl SchemeType for VelocityVerlet {
    const INFO: SchemeInfo = SchemeInfo::explicit("velocity-verlet", 2, Some(StabilityModel::Partitioned(step_matrix)));
    fn with_options(_: NewtonOptions) -> Self {
        Self::default()
    }
}

impl<const D: usize> Scheme<D> for VelocityVerlet {
    fn info(&self) -> SchemeInfo {
        Self::INFO
    }
    // With velocity-dependent forces (or nothing to reuse) the first evaluation is a(t₀, x₀, v₀).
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
        stats.force_evaluations += self.kick_drift_kick(model, t, x, v, h);
        Ok(())
    }
    fn accept(&mut self, state: &State<D>) {
        self.keep_acceleration(state.t, state.positions_flat());
    }
    fn reset(&mut self) {
        self.cached_t = None;
    }
}
