//! A scheme wrapper for the tests of steps that are checked by the energy guard (linearized
//! backward Euler, the budgeted quasi-Newton mode): it measures the balance of every accepted
//! attempt independently of the guard's code, from the model's kinetic and potential energy and
//! its power at the step's end — ΔB = ΔK + ΔU + h·P_d(end) − h·P_e(end), against
//! `ENERGY_GUARD_RTOL`·S + `ENERGY_GUARD_ROUNDING`·(K₀ + K₁ + |U₀| + |U₁|),
//! S = |ΔK| + |ΔU| + h·|P_d| + h·|P_e| (docs/oracles.md, "The energy guard") — and checks that
//! every failed attempt left the state bit-identical (what halving retries from).

use stiff::integrator::implicit::{ENERGY_GUARD_ROUNDING, ENERGY_GUARD_RTOL};
use stiff::integrator::{Scheme, SchemeInfo, StepError, StepStats};
use stiff::model::Model;
use stiff::state::State;

/// The balance terms of one step, measured by the test.
#[derive(Clone, Copy, Debug, Default)]
pub struct Measured {
    pub k0: f64,
    pub u0: f64,
    pub k1: f64,
    pub u1: f64,
    pub diss: f64,
    pub ext: f64,
}

impl Measured {
    pub fn rise(&self) -> f64 {
        (self.k1 - self.k0) + (self.u1 - self.u0) + self.diss - self.ext
    }
    pub fn allowed(&self) -> f64 {
        let s = (self.k1 - self.k0).abs() + (self.u1 - self.u0).abs() + self.diss.abs() + self.ext.abs();
        ENERGY_GUARD_RTOL * s + ENERGY_GUARD_ROUNDING * (self.k0 + self.k1 + self.u0.abs() + self.u1.abs())
    }
}

/// Wraps a scheme: measures every accepted attempt, checks that every failed attempt left the
/// state bit-identical, and counts the failures by kind (an `EnergyRise` is also checked
/// against the attempt's t, h and starting energy).
pub struct Watched<S> {
    pub inner: S,
    start: Measured,
    x0: Vec<f64>,
    v0: Vec<f64>,
    pending: Measured,
    pub accepted: Vec<Measured>,
    pub energy_rises: usize,
    pub potential_rises: usize,
    /// Failed attempts of any other kind (e.g. a Newton solve that did not converge).
    pub other_failures: usize,
}

impl<S> Watched<S> {
    pub fn new(inner: S) -> Self {
        Self {
            inner,
            start: Measured::default(),
            x0: Vec::new(),
            v0: Vec::new(),
            pending: Measured::default(),
            accepted: Vec::new(),
            energy_rises: 0,
            potential_rises: 0,
            other_failures: 0,
        }
    }

    /// The largest rise ÷ allowed rise over the accepted attempts (−∞ before any).
    pub fn worst_ratio(&self) -> f64 {
        self.accepted
            .iter()
            .filter(|m| m.allowed() > 0.0)
            .map(|m| m.rise() / m.allowed())
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

impl<const D: usize, S: Scheme<D>> Scheme<D> for Watched<S> {
    fn info(&self) -> SchemeInfo {
        self.inner.info()
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t = state.t;
        let (x, v) = (state.positions_flat(), state.velocities_flat());
        self.start =
            Measured { k0: model.kinetic_energy(v), u0: model.potential_energy(t, x, v), ..Measured::default() };
        self.x0 = x.to_vec();
        self.v0 = v.to_vec();
        match self.inner.attempt(model, state, h, error, stats) {
            Ok(()) => {
                let (x, v) = (state.positions_flat(), state.velocities_flat());
                let (p_d, p_e) = model.power(t + h, x, v);
                self.pending = Measured {
                    k1: model.kinetic_energy(v),
                    u1: model.potential_energy(t + h, x, v),
                    diss: h * p_d,
                    ext: h * p_e,
                    ..self.start
                };
                Ok(())
            }
            Err(e) => {
                assert_eq!(state.positions_flat(), &self.x0[..], "a failed attempt moved the positions: {e}");
                assert_eq!(state.velocities_flat(), &self.v0[..], "a failed attempt changed the velocities: {e}");
                match &e {
                    StepError::EnergyRise { t: te, h: he, before, after, allowed } => {
                        assert_eq!((*te, *he), (t, h));
                        assert!(after > allowed && allowed >= before, "{e}");
                        // `before` is K₀ + U₀ of the state the attempt started from.
                        let b = self.start.k0 + self.start.u0;
                        assert!(
                            (before - b).abs() <= 1e-12 * (self.start.k0 + self.start.u0.abs()) + 1e-300,
                            "{before} vs {b}"
                        );
                        self.energy_rises += 1;
                    }
                    StepError::StepCheckFailed { .. } => self.potential_rises += 1,
                    _ => self.other_failures += 1,
                }
                Err(e)
            }
        }
    }
    fn accept(&mut self, state: &State<D>) {
        self.accepted.push(self.pending);
        self.inner.accept(state);
    }
    fn reject(&mut self) {
        self.inner.reject();
    }
    fn reset(&mut self) {
        Scheme::<D>::reset(&mut self.inner);
    }
    fn halving(&self) -> Option<usize> {
        Scheme::<D>::halving(&self.inner)
    }
    fn save_history(&mut self) {
        Scheme::<D>::save_history(&mut self.inner);
    }
    fn restore_history(&mut self) {
        Scheme::<D>::restore_history(&mut self.inner);
    }
}
