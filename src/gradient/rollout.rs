//! The forward run the gradients differentiate: the scheme's steps solved by the same
//! [`NewtonSolver`] the integrators use, with the step rules of [`super::rule`], and (by
//! default) the spring dampers frozen at the rule's reference point x̄ for each solve, as the
//! fixed-step integrators freeze them.

use super::rule::{GradientScheme, StepRule};
use super::GradientError;
use crate::integrator::implicit::{NewtonOptions, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// Free-DOF states of a run: `x` then `v`, each `n` long, in the model's DOF order.
pub(crate) fn split(y: &[f64]) -> (&[f64], &[f64]) {
    y.split_at(y.len() / 2)
}

/// Steps a copy of the system's state with one scheme, keeping the current and the previous
/// free-DOF state (BDF2's history) and the full state (non-free particles, time).
pub(crate) struct Rollout<const D: usize> {
    newton: NewtonSolver,
    /// Full state after the last step; its non-free coordinates feed the Newton problem.
    state: State<D>,
    /// Full indices of the free DOFs.
    pub(crate) full: Vec<usize>,
    /// y_n and y_{n−1} (x then v), and scratch for y_{n+1}.
    pub(crate) current: Vec<f64>,
    pub(crate) previous: Vec<f64>,
    next: Vec<f64>,
    x_hat: Vec<f64>,
    u_hat: Vec<f64>,
    v_base: Vec<f64>,
    /// Whether each solve freezes the dampers, and x̄ over the free DOFs and over all particles.
    frozen: bool,
    x_ref: Vec<f64>,
    x_ref_full: Vec<f64>,
    /// Index of the current state (0: the initial one) and the size of the step that led to it.
    pub(crate) index: usize,
    pub(crate) h_prev: f64,
    /// Statistics of every step taken.
    pub(crate) stats: StepStats,
}

impl<const D: usize> Rollout<D> {
    /// A run of `model` from `initial` with Newton `options` (halving off: each step of the run
    /// is one step of the scheme), freezing the dampers in each solve when `frozen`.
    pub(crate) fn new(model: &Model<D>, initial: &State<D>, options: NewtonOptions, frozen: bool) -> Self {
        let full: Vec<usize> =
            model.dofs().free_particles().iter().flat_map(|&p| (0..D).map(move |r| D * p + r)).collect();
        let n = full.len();
        let mut current = vec![0.0; 2 * n];
        let (x, v) = current.split_at_mut(n);
        for (k, &i) in full.iter().enumerate() {
            x[k] = initial.positions_flat()[i];
            v[k] = initial.velocities_flat()[i];
        }
        let options = NewtonOptions { adaptive_halving: false, ..options };
        Self {
            newton: NewtonSolver::new(options),
            state: initial.clone(),
            full,
            previous: current.clone(),
            next: current.clone(),
            current,
            x_hat: vec![0.0; n],
            u_hat: vec![0.0; n],
            v_base: vec![0.0; n],
            frozen,
            x_ref: vec![0.0; n],
            x_ref_full: initial.positions_flat().to_vec(),
            index: 0,
            h_prev: 0.0,
            stats: StepStats::default(),
        }
    }

    /// Number of free DOFs.
    pub(crate) fn n(&self) -> usize {
        self.full.len()
    }

    /// The full state at the current index.
    pub(crate) fn state(&self) -> &State<D> {
        &self.state
    }

    /// Restarts at state `index` (time `t`) from the free-DOF state `current`, with `previous`
    /// and `h_prev` as the history (used by BDF2 from its second step on). Non-free particles:
    /// pinned ones stay, kinematic ones are put on their path at `t`.
    pub(crate) fn restart(
        &mut self,
        model: &Model<D>,
        index: usize,
        t: f64,
        current: &[f64],
        previous: &[f64],
        h_prev: f64,
    ) {
        self.index = index;
        self.h_prev = h_prev;
        self.current.copy_from_slice(current);
        self.previous.copy_from_slice(previous);
        self.write_full(model, t);
    }

    /// The scheme's rule for the next step of size `h`.
    pub(crate) fn rule(&self, scheme: GradientScheme, h: f64) -> StepRule {
        scheme.rule(self.index, self.state.t, h, self.h_prev)
    }

    /// Takes one step of size `h`: y_{n+1} becomes the current state.
    pub(crate) fn advance(
        &mut self,
        model: &mut Model<D>,
        scheme: GradientScheme,
        h: f64,
    ) -> Result<(), GradientError> {
        let rule = self.rule(scheme, h);
        let (step, t) = (self.index, self.state.t);
        let wrap = |source| GradientError::Step { step, t, source };
        let n = self.n();
        self.newton.prepare(model, &self.state);
        // The model does not change during a run (its DOFs were refreshed before it started).
        debug_assert_eq!(self.newton.dofs().full_indices(), &self.full[..]);
        {
            let (xc, vc) = split(&self.current);
            let (xp, vp) = split(&self.previous);
            rule.history_terms([xc, xp], [vc, vp], &mut self.x_hat, &mut self.u_hat, &mut self.v_base);
        }
        let u_hat = rule.has_u_history().then_some(&self.u_hat[..]);
        let problem = rule.problem(&self.x_hat, u_hat, &self.v_base);
        let guess = &self.current[n..];
        self.stats.steps += 1;
        if n > 0 {
            // As the fixed-step integrators (`DampingReference`): freeze at x̄, solve, thaw.
            let frozen = self.frozen && {
                let (xc, vc) = split(&self.current);
                let (xp, vp) = split(&self.previous);
                rule.reference_point([xc, xp], [vc, vp], &mut self.x_ref);
                self.x_ref_full.copy_from_slice(self.state.positions_flat());
                for (k, &i) in self.full.iter().enumerate() {
                    self.x_ref_full[i] = self.x_ref[k];
                }
                model.freeze_damping_directions(rule.t_eval, Some(&self.x_ref_full))
            };
            let result = self.newton.solve(model, &problem, guess, &mut self.stats);
            if frozen {
                model.freeze_damping_directions(rule.t_eval, None);
            }
            result.map_err(wrap)?;
        }
        {
            let (xc, vc) = split(&self.current);
            let (xp, vp) = split(&self.previous);
            let (xn, vn) = self.next.split_at_mut(n);
            vn.copy_from_slice(if n > 0 { self.newton.solution() } else { &[] });
            rule.end_position([xc, xp], [vc, vp], vn, xn);
        }
        if let Some(k) = self.next.iter().position(|c| !c.is_finite()) {
            let quantity = if k < n { "position" } else { "velocity" };
            let particle = self.full[k % n.max(1)] / D;
            return Err(wrap(StepError::NonFinite { particle, quantity, t: rule.t_end }));
        }
        // y_{n−1} ← y_n ← y_{n+1}, without copying.
        std::mem::swap(&mut self.previous, &mut self.current);
        std::mem::swap(&mut self.current, &mut self.next);
        self.index += 1;
        self.h_prev = h;
        // As `ParticleSystem::step`: t = t₀ + h, kinematic particles snapped onto their path.
        self.write_full(model, t + h);
        Ok(())
    }

    /// Writes the current free state into the full state at time `t`.
    fn write_full(&mut self, model: &Model<D>, t: f64) {
        let n = self.n();
        self.state.t = t;
        let (x, v) = self.state.split_mut();
        for (k, &i) in self.full.iter().enumerate() {
            x[i] = self.current[k];
            v[i] = self.current[n + k];
        }
        model.snap_kinematic(t, x, v);
    }
}
