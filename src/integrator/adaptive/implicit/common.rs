use crate::integrator::adaptive::AdaptiveOptions;
use crate::integrator::implicit::{FreeDofs, NewtonOptions};
use crate::model::Model;
use crate::ode::SecondOrderSystem;
use crate::state::State;

/// Share of the local tolerance left to Newton's error: its tests are set to κ times the
/// error-control tolerances (CVODE uses 0.1 of its tolerance; a smaller share keeps Newton's
/// error out of the estimate at the price of an iteration now and then).
pub const NEWTON_SHARE: f64 = 0.05;

/// Relative reduction of the residual Newton must reach besides its absolute test (the update
/// test, tied to the tolerance, decides convergence).
const RESIDUAL_RTOL: f64 = 0.5;

/// Newton iterations per stage before the step is given up and retried smaller: a stage that
/// does not converge in this many is better solved with a smaller h (Hairer & Wanner's RADAU5
/// stops at 7).
const MAX_ITERATIONS: usize = 8;

/// The Newton options of an error-controlled implicit scheme, from `base`: modified Newton
/// (the factorization is reused across stages, iterations and steps while the contraction
/// stays ≤ 0.5 and h changes by at most 30 %, [`NewtonOptions::reuse_step_ratio`]), and
/// convergence tests at [`NEWTON_SHARE`] of the tolerances: the residual and the estimated
/// velocity error below κ·(atol_v + rtol·‖v‖) in m/s (mass-weighted RMS), which bounds the
/// velocity correction Newton leaves since ‖A⁻¹g‖_M ≤ ‖M⁻¹g‖_M when K and D are negative
/// semi-definite.
pub fn adaptive_newton_options(options: &AdaptiveOptions, base: NewtonOptions) -> NewtonOptions {
    let atol_v = options.velocity_atol();
    NewtonOptions {
        residual_atol: NEWTON_SHARE * atol_v,
        residual_rtol: RESIDUAL_RTOL,
        update_atol: NEWTON_SHARE * atol_v,
        update_rtol: NEWTON_SHARE * options.rtol,
        max_iterations: MAX_ITERATIONS,
        modified_newton: true,
        reuse_step_ratio: 0.3,
        adaptive_halving: false,
        ..base
    }
}

/// Work vectors over the free DOFs, sized on use.
pub(crate) fn fit<'a>(n: usize, bufs: impl IntoIterator<Item = &'a mut Vec<f64>>) {
    for b in bufs {
        if b.len() != n {
            b.resize(n, 0.0);
        }
    }
}

/// Accelerations M⁻¹f of the free DOFs at (t, state) into `out` (one force evaluation);
/// `full` is a work vector of length D·n.
pub(crate) fn free_accelerations<const D: usize>(
    model: &mut Model<D>,
    state: &State<D>,
    dofs: &FreeDofs,
    full: &mut Vec<f64>,
    out: &mut [f64],
) {
    full.resize(state.positions_flat().len(), 0.0);
    model.eval_accelerations(state.t, state.positions_flat(), state.velocities_flat(), full);
    dofs.gather(full, out);
}

/// Writes the free end values into `state` and the free parts of an error estimate into the
/// full-layout `error` (positions then velocities).
pub(crate) fn write_end<const D: usize>(
    state: &mut State<D>,
    dofs: &FreeDofs,
    (x1, v1): (&[f64], &[f64]),
    (e_x, e_v): (&[f64], &[f64]),
    error: &mut [f64],
) {
    let (x, v) = state.split_mut();
    dofs.scatter(x1, x);
    dofs.scatter(v1, v);
    let half = error.len() / 2;
    let (ex, ev) = error.split_at_mut(half);
    dofs.scatter(e_x, ex);
    dofs.scatter(e_v, ev);
}

/// y' = F(t₁, y₁) in the full layout at the candidate end `state` (time `t1`), from the free
/// accelerations `a1`: ẋ from the model (free: v; kinematic: the path's velocity; pinned: 0),
/// v̇ = a1 on free DOFs and 0 elsewhere.
pub(crate) fn end_derivative<const D: usize>(
    model: &mut Model<D>,
    state: &State<D>,
    t1: f64,
    dofs: &FreeDofs,
    a1: &[f64],
    out: &mut Vec<f64>,
) {
    let half = state.positions_flat().len();
    out.clear();
    out.resize(2 * half, 0.0);
    let (xdot, vdot) = out.split_at_mut(half);
    model.position_rate(t1, state.velocities_flat(), xdot);
    dofs.scatter(a1, vdot);
}

/// Whether an attempt starts where the last accepted step of this scheme ended (so that
/// values it computed there, such as the acceleration, still hold).
#[derive(Clone, Debug, Default)]
pub(crate) struct StartPoint {
    valid: bool,
    t: f64,
    x: Vec<f64>,
    v: Vec<f64>,
}

impl StartPoint {
    pub(crate) fn holds(&self, t: f64, x: &[f64], v: &[f64]) -> bool {
        self.valid && self.t == t && self.x == x && self.v == v
    }

    pub(crate) fn set(&mut self, t: f64, x: &[f64], v: &[f64]) {
        self.valid = true;
        self.t = t;
        self.x.clear();
        self.x.extend_from_slice(x);
        self.v.clear();
        self.v.extend_from_slice(v);
    }

    pub(crate) fn clear(&mut self) {
        self.valid = false;
    }
}
