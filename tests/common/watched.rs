//! A scheme wrapper for the tests of steps that are checked by the energy guard (linearized
//! backward Euler, the budgeted quasi-Newton mode): it measures the balance of every accepted
//! attempt independently of the guard's code, from the model's kinetic and potential energy and
//! its power at the step's end — ΔB = ΔK + ΔU + h·P_d(end) − h·P_e(end), against
//! `ENERGY_GUARD_RTOL`·S + `ENERGY_GUARD_ROUNDING`·(K₀ + K₁ + |U₀| + |U₁|),
//! S = |ΔK| + |ΔU| + h·|P_d| + h·|P_e| (docs/oracles.md, "The energy guard") — and checks that
//! every failed attempt left the state bit-identical (what halving retries from).
//!
//! BDF2's budgeted steps are guarded by the work of their residual in BDF2's own balance
//! (`ResidualWork`), not by backward Euler's ΔB, which converged BDF2 does not keep:
//! [`Watched::bdf2`] measures W = v₊ᵀg(v₊)/γ instead, with g = M(v₊ − v̄) − γh·f(x₊, v₊)
//! rebuilt here from the accepted states the wrapper saw (y_{n−1}, y_n, h_{n−1}; a backward-Euler
//! start when the attempt does not continue the last accepted step, or when the scheme says it
//! retried the step as one, `StepStats::budget_restarts`), the spring dampers frozen
//! at x̄ = x_n + ω(x_n − x_{n−1}) as a fixed BDF2 step freezes them, and checks that the accepted
//! positions are BDF2's x₊ = x̄ + γh·v₊ (so that the rebuilt history is the scheme's).

use stiff::integrator::implicit::{ENERGY_GUARD_ROUNDING, ENERGY_GUARD_RTOL};
use stiff::integrator::{Scheme, SchemeInfo, StepError, StepStats};
use stiff::model::Model;
use stiff::state::State;

/// Rebuilt BDF2 history (free DOFs).
#[derive(Clone, Debug, Default)]
struct Bdf2History {
    valid: bool,
    x_prev: Vec<f64>,
    v_prev: Vec<f64>,
    h_prev: f64,
    /// Where the last accepted step ended.
    t: f64,
    x: Vec<f64>,
    v: Vec<f64>,
}

/// The balance terms of one step, measured by the test.
#[derive(Clone, Copy, Debug, Default)]
pub struct Measured {
    pub k0: f64,
    pub u0: f64,
    pub k1: f64,
    pub u1: f64,
    pub diss: f64,
    pub ext: f64,
    /// BDF2: the residual's work W, the rise counted instead of ΔB.
    pub work: Option<f64>,
}

impl Measured {
    pub fn rise(&self) -> f64 {
        self.work.unwrap_or((self.k1 - self.k0) + (self.u1 - self.u0) + self.diss - self.ext)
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
    /// `Some` in the BDF2 mode: the rebuilt history, and its copy for a halved step's undo.
    bdf2: Option<(Bdf2History, Bdf2History)>,
    /// The attempt's start (free DOFs), kept for the rebuilt history, its h and the free
    /// DOFs' flat indices.
    free: (Vec<f64>, Vec<f64>),
    pending_h: f64,
    free_idx: Vec<usize>,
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
            bdf2: None,
            free: (Vec::new(), Vec::new()),
            pending_h: 0.0,
            free_idx: Vec::new(),
        }
    }

    /// Wraps a [`stiff::integrator::implicit::Bdf2`] (with its default frozen dampers): accepted
    /// attempts are measured by the residual's work W in BDF2's balance.
    pub fn bdf2(inner: S) -> Self {
        Self { bdf2: Some(Default::default()), ..Self::new(inner) }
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

impl<S> Watched<S> {
    /// W = v₊ᵀg(v₊)/γ of the accepted BDF2 attempt from (t, y_n = the attempt's start) of size
    /// h that ended in `state`, rebuilt from the history this wrapper saw.
    fn bdf2_work<const D: usize>(
        &self,
        model: &mut Model<D>,
        state: &State<D>,
        t: f64,
        h: f64,
        error_controlled: bool,
        restarted: bool,
    ) -> f64 {
        let (hist, _) = self.bdf2.as_ref().expect("BDF2 mode");
        let (xn, vn) = (&self.free.0, &self.free.1);
        let n = xn.len();
        let continues =
            !restarted && hist.valid && hist.t == t && hist.x == *xn && hist.v == *vn && hist.x_prev.len() == n;
        // x̄, v̄, c, x_ref: BDF2 with ω = h/h₋, or the backward-Euler start.
        let (mut x_bar, mut v_bar, mut x_ref) = (xn.clone(), vn.clone(), xn.clone());
        let mut c = h;
        if continues {
            let w = h / hist.h_prev;
            let (a0, a1) = ((1.0 + w) * (1.0 + w) / (1.0 + 2.0 * w), -w * w / (1.0 + 2.0 * w));
            for k in 0..n {
                x_bar[k] = a0 * xn[k] + a1 * hist.x_prev[k];
                v_bar[k] = a0 * vn[k] + a1 * hist.v_prev[k];
                x_ref[k] = xn[k] + w * (xn[k] - hist.x_prev[k]);
            }
            c = (1.0 + w) / (1.0 + 2.0 * w) * h;
        }
        let (x, v) = (state.positions_flat(), state.velocities_flat());
        for (k, &i) in self.free_idx.iter().enumerate() {
            let expected = x_bar[k] + c * v[i];
            assert!(
                (x[i] - expected).abs() <= 1e-9 * (1.0 + expected.abs()),
                "the rebuilt BDF2 history is not the scheme's: x₊ {} vs x̄ + γh·v₊ {expected}",
                x[i]
            );
        }
        let mut full = x.to_vec();
        for (k, &i) in self.free_idx.iter().enumerate() {
            full[i] = x_ref[k];
        }
        // A fixed BDF2 step freezes the spring dampers at x̄; error-controlled ones do not.
        let frozen = !error_controlled && model.freeze_damping_directions(t + h, Some(&full));
        let mut f = vec![0.0; x.len()];
        model.eval_forces(t + h, x, v, &mut f);
        if frozen {
            model.freeze_damping_directions(t + h, None);
        }
        let masses = model.masses();
        let mut work = 0.0;
        for (k, &i) in self.free_idx.iter().enumerate() {
            let g = masses[i / D] * (v[i] - v_bar[k]) - c * f[i];
            work += v[i] * g;
        }
        work * h / c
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
        let error_controlled = error.is_some();
        if self.bdf2.is_some() {
            self.free_idx =
                model.dofs().free_particles().iter().flat_map(|&p| (0..D).map(move |r| D * p + r)).collect();
            self.free = (
                self.free_idx.iter().map(|&i| self.x0[i]).collect(),
                self.free_idx.iter().map(|&i| self.v0[i]).collect(),
            );
            self.pending_h = h;
        }
        let restarts = stats.budget_restarts;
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
                if self.bdf2.is_some() {
                    let restarted = stats.budget_restarts > restarts;
                    self.pending.work = Some(self.bdf2_work(model, state, t, h, error_controlled, restarted));
                }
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
        if let Some((hist, _)) = &mut self.bdf2 {
            // y_{n−1} ← y_n (the attempt's start), y_n ← the accepted end.
            hist.valid = true;
            hist.x_prev.clone_from(&self.free.0);
            hist.v_prev.clone_from(&self.free.1);
            hist.h_prev = self.pending_h;
            hist.t = state.t;
            hist.x = self.free_idx.iter().map(|&i| state.positions_flat()[i]).collect();
            hist.v = self.free_idx.iter().map(|&i| state.velocities_flat()[i]).collect();
        }
        self.inner.accept(state);
    }
    fn reject(&mut self) {
        self.inner.reject();
    }
    fn reset(&mut self) {
        if let Some((hist, _)) = &mut self.bdf2 {
            hist.valid = false;
        }
        Scheme::<D>::reset(&mut self.inner);
    }
    fn halving(&self) -> Option<usize> {
        Scheme::<D>::halving(&self.inner)
    }
    fn save_history(&mut self) {
        if let Some((hist, saved)) = &mut self.bdf2 {
            saved.clone_from(hist);
        }
        Scheme::<D>::save_history(&mut self.inner);
    }
    fn restore_history(&mut self) {
        if let Some((hist, saved)) = &mut self.bdf2 {
            hist.clone_from(saved);
        }
        Scheme::<D>::restore_history(&mut self.inner);
    }
}
