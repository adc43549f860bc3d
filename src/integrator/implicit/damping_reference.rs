//! The reference point at which the fixed-step implicit schemes freeze the spring dampers'
//! direction for their Newton solve ([`crate::force::DampingJacobian::Frozen`]).
//!
//! A scheme whose force is evaluated at x_e (the end point, or the midpoint) freezes the damper
//! along d̂(x̄): the force changes by O(k_d·|u|·|x̄ − x_e|/ℓ). With |x̄ − x_e| = O(h) the step's
//! local error stays O(h²) (first-order schemes); with O(h²) it stays O(h³) (second-order ones).
//! Measured in `tests/frozen_dashpot.rs` (slopes of backward Euler, BDF2 and implicit midpoint
//! on a damped nonlinear chain). Error-controlled steps never freeze: their estimates assume the
//! true force.

use super::{FreeDofs, NewtonProblem, NewtonSolver};
use crate::integrator::{StepError, StepStats};
use crate::model::Model;
use crate::state::State;

/// A solve of [`NewtonSolver`] (Newton alone, by the options' solver kind, or the continuation
/// of a budgeted solve), returning `T`.
type SolveFn<const D: usize, T> =
    fn(&mut NewtonSolver, &mut Model<D>, &NewtonProblem<'_>, &[f64], &mut StepStats) -> Result<T, StepError>;

/// x̄ over all particles and over the free DOFs, sized once, and whether the scheme freezes.
#[derive(Clone, Debug)]
pub(crate) struct DampingReference {
    free: Vec<f64>,
    full: Vec<f64>,
    /// The scheme freezes (default true; `with_frozen_damping(false)` turns it off).
    pub(crate) enabled: bool,
}

impl Default for DampingReference {
    fn default() -> Self {
        Self { free: Vec::new(), full: Vec::new(), enabled: true }
    }
}

impl DampingReference {
    /// Solves `problem` by `solve` ([`NewtonSolver::solve`], or [`NewtonSolver::solve_step`]
    /// where the options' solver kind applies: backward Euler and BDF2) with the dampers frozen
    /// at x̄ (free DOFs: `x_ref(k)`, the others at their position at the problem's evaluation
    /// time), then thaws them, whatever the outcome. With `freeze` false, or freezing disabled,
    /// this is the plain solve. (`solve` may also be [`NewtonSolver::resume_step`], which
    /// continues a budgeted solve under the same frozen dampers.)
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve<const D: usize, T>(
        &mut self,
        solve: SolveFn<D, T>,
        freeze: bool,
        x_ref: impl Fn(usize) -> f64,
        newton: &mut NewtonSolver,
        model: &mut Model<D>,
        state: &State<D>,
        problem: &NewtonProblem<'_>,
        guess: &[f64],
        stats: &mut StepStats,
    ) -> Result<T, StepError> {
        let frozen = freeze && self.enabled && self.freeze(model, state, newton.dofs(), problem.t_eval, x_ref);
        let result = solve(newton, model, problem, guess, stats);
        if frozen {
            model.freeze_damping_directions(problem.t_eval, None);
        }
        result
    }

    /// Freezes the dampers at x̄; true when some force froze.
    fn freeze<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &State<D>,
        dofs: &FreeDofs,
        t_eval: f64,
        x_ref: impl Fn(usize) -> f64,
    ) -> bool {
        let n = dofs.len();
        self.free.resize(n, 0.0);
        for (k, x) in self.free.iter_mut().enumerate() {
            *x = x_ref(k);
        }
        self.full.clear();
        self.full.extend_from_slice(state.positions_flat());
        dofs.scatter(&self.free, &mut self.full);
        model.freeze_damping_directions(t_eval, Some(&self.full))
    }
}
