//! What a gradient differentiates (scheme, step size, number of steps, Newton options,
//! checkpointing), what it returns, and the forward pass they share.

use std::time::{Duration, Instant};

use super::linearization::LinearizationStats;
use super::loss::{Gradients, TrajectoryLoss};
use super::rollout::Rollout;
use super::rule::GradientScheme;
use super::tape::{Checkpointing, Tape};
use super::GradientError;
use crate::integrator::implicit::NewtonOptions;
use crate::model::Model;
use crate::state::{as_points, as_points_mut, State};
use crate::system::ParticleSystem;

/// A run to differentiate: `steps` steps of size `h` with `scheme` from the system's current
/// state, each solved by Newton with `newton` (step halving is never used: each step of the run
/// is one step of the scheme).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientRun {
    /// The scheme.
    pub scheme: GradientScheme,
    /// Step size in s.
    pub h: f64,
    /// Number of steps N; the loss has terms at states 0..=N.
    pub steps: usize,
    /// Newton options (default [`GradientRun::newton_options`]).
    pub newton: NewtonOptions,
    /// How the backward pass gets the states (default [`Checkpointing::All`]).
    pub checkpointing: Checkpointing,
    /// Whether each step freezes the direction of
    /// [`crate::force::DampingJacobian::Frozen`] spring dampers at the scheme's reference point,
    /// as the fixed-step integrators do by default (default true: the run is
    /// [`GradientScheme::integrator`]'s trajectory, and the gradients are those of that
    /// trajectory). With false, every step sees the exact damper force: the trajectory of the
    /// integrators' `with_frozen_damping(false)` ([`GradientScheme::integrator_with`]).
    pub frozen_damping: bool,
}

impl GradientRun {
    /// `steps` steps of `h` with `scheme`, tight Newton tolerances, every state stored.
    pub fn new(scheme: GradientScheme, h: f64, steps: usize) -> Self {
        Self {
            scheme,
            h,
            steps,
            newton: Self::newton_options(),
            checkpointing: Checkpointing::All,
            frozen_damping: true,
        }
    }

    /// Newton options for gradients: the adjoint is exact at the converged solution, so the
    /// forward run should converge to round-off — residual tolerances 1e-12 relative and
    /// 1e-13 m/s absolute (the residual's round-off floor, see [`NewtonOptions`], still ends
    /// the iteration where round-off is larger), update tolerances 1e-12 relative and 1e-14
    /// m/s, 60 iterations; otherwise the defaults.
    pub fn newton_options() -> NewtonOptions {
        NewtonOptions {
            residual_rtol: 1e-12,
            residual_atol: 1e-13,
            update_rtol: 1e-12,
            update_atol: 1e-14,
            max_iterations: 60,
            adaptive_halving: false,
            ..NewtonOptions::default()
        }
    }

    /// With other Newton options.
    pub fn with_newton(mut self, newton: NewtonOptions) -> Self {
        self.newton = newton;
        self
    }

    /// With another checkpointing policy.
    pub fn with_checkpointing(mut self, checkpointing: Checkpointing) -> Self {
        self.checkpointing = checkpointing;
        self
    }

    /// With the dampers frozen within each step (true, the default) or not (see
    /// [`GradientRun::frozen_damping`]).
    pub fn with_frozen_damping(mut self, frozen: bool) -> Self {
        self.frozen_damping = frozen;
        self
    }

    /// The integrator whose trajectory this run differentiates (its scheme, Newton options
    /// and damper freezing).
    pub fn integrator<const D: usize>(&self) -> Box<dyn crate::integrator::Integrator<D>> {
        self.scheme.integrator_with(self.newton, self.frozen_damping)
    }

    pub(crate) fn check(&self) -> Result<(), GradientError> {
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(GradientError::InvalidRun { reason: "step size must be positive and finite", value: self.h });
        }
        Ok(())
    }
}

/// Counts and times of one gradient computation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GradientStats {
    /// Steps of the forward run.
    pub steps: usize,
    /// Steps recomputed from checkpoints in the backward pass.
    pub recomputed_steps: usize,
    /// Newton iterations of the forward run and recomputations.
    pub newton_iterations: usize,
    /// Factorizations of the forward run and recomputations.
    pub forward_factorizations: usize,
    /// The backward (or sensitivity) pass's linear algebra.
    pub backward: LinearizationStats,
    /// Most states held at once (a checkpoint counts two).
    pub peak_states: usize,
    /// Wall time of the forward run.
    pub time_forward: Duration,
    /// Wall time of the backward pass (recomputation included).
    pub time_backward: Duration,
}

impl GradientStats {
    /// Adds `other` (peak memory: the larger one).
    pub fn accumulate(&mut self, other: &Self) {
        self.steps += other.steps;
        self.recomputed_steps += other.recomputed_steps;
        self.newton_iterations += other.newton_iterations;
        self.forward_factorizations += other.forward_factorizations;
        self.backward.accumulate(&other.backward);
        self.peak_states = self.peak_states.max(other.peak_states);
        self.time_forward += other.time_forward;
        self.time_backward += other.time_backward;
    }
}

/// The loss of a run and its gradient with respect to the parameters, in their order.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradient {
    /// L = Σ_n ℓ_n.
    pub loss: f64,
    /// dL/dp.
    pub gradient: Vec<f64>,
    /// What it cost.
    pub stats: GradientStats,
}

/// Writes the full state of free-DOF state `y` at time `t`: `template` gives the non-free
/// particles, kinematic ones go on their path.
pub(crate) fn full_state<const D: usize>(
    model: &Model<D>,
    full: &[usize],
    y: &[f64],
    t: f64,
    template: &State<D>,
    out: &mut State<D>,
) {
    out.copy_from(template);
    out.t = t;
    let n = full.len();
    let (x, v) = out.split_mut();
    for (k, &i) in full.iter().enumerate() {
        x[i] = y[k];
        v[i] = y[n + k];
    }
    model.snap_kinematic(t, x, v);
}

/// ℓ_n at a full state, with its gradient gathered onto the free DOFs when `grad` is given
/// (`gx`, `gv` are scratch of the full length).
pub(crate) fn loss_term<const D: usize>(
    loss: &dyn TrajectoryLoss<D>,
    n: usize,
    state: &State<D>,
    full: &[usize],
    grad: Option<(&mut [f64], &mut [f64], &mut [f64])>,
) -> Result<f64, GradientError> {
    let (x, v) = (state.positions(), state.velocities());
    let value = match grad {
        None => loss.term(n, state.t, x, v, None),
        Some((gx, gv, out)) => {
            gx.fill(0.0);
            gv.fill(0.0);
            let value =
                loss.term(n, state.t, x, v, Some(Gradients { x: as_points_mut::<D>(gx), v: as_points_mut::<D>(gv) }));
            let m = full.len();
            let (ox, ov) = out.split_at_mut(m);
            let (gxp, gvp) = (as_points::<D>(gx), as_points::<D>(gv));
            for (k, &i) in full.iter().enumerate() {
                ox[k] += gxp[i / D][i % D];
                ov[k] += gvp[i / D][i % D];
            }
            value
        }
    };
    if !value.is_finite() {
        return Err(GradientError::NonFiniteLoss { step: n, value });
    }
    Ok(value)
}

/// The system prepared for a run: checked, DOFs refreshed; returns the model and a copy of
/// the initial state.
pub(crate) fn prepare<const D: usize>(
    sys: &mut ParticleSystem<D>,
    run: &GradientRun,
) -> Result<(State<D>, Vec<usize>), GradientError> {
    run.check()?;
    sys.validate()?;
    let model = sys.model_mut();
    model.refresh_dofs();
    let full: Vec<usize> = model.dofs().free_particles().iter().flat_map(|&p| (0..D).map(move |r| D * p + r)).collect();
    Ok((sys.state().clone(), full))
}

/// The forward pass: runs, sums the loss, records the tape.
pub(crate) fn forward_pass<const D: usize>(
    model: &mut Model<D>,
    initial: &State<D>,
    run: &GradientRun,
    loss: &dyn TrajectoryLoss<D>,
    tape: Option<&mut Tape>,
    stats: &mut GradientStats,
) -> Result<(f64, Rollout<D>), GradientError> {
    let start = Instant::now();
    let mut rollout = Rollout::new(model, initial, run.newton, run.frozen_damping);
    let full = rollout.full.clone();
    let mut total = loss_term(loss, 0, rollout.state(), &full, None)?;
    let mut tape = tape;
    if let Some(tape) = tape.as_deref_mut() {
        tape.checkpoint(0, initial.t, 0.0, &rollout.current, &rollout.previous);
    }
    for n in 0..run.steps {
        rollout.advance(model, run.scheme, run.h)?;
        total += loss_term(loss, n + 1, rollout.state(), &full, None)?;
        if let Some(tape) = tape.as_deref_mut() {
            let index = n + 1;
            let t = rollout.state().t;
            if index % tape.interval == 0 && index < run.steps {
                tape.checkpoint(index, t, rollout.h_prev, &rollout.current, &rollout.previous);
            } else {
                tape.push(t, &rollout.current);
            }
        }
    }
    stats.steps += run.steps;
    stats.newton_iterations += rollout.stats.newton_iterations;
    stats.forward_factorizations += rollout.stats.factorizations;
    stats.time_forward += start.elapsed();
    Ok((total, rollout))
}

/// The loss of a run, without gradient: the cost of the forward run alone.
pub fn run_loss<const D: usize>(
    sys: &mut ParticleSystem<D>,
    run: &GradientRun,
    loss: &dyn TrajectoryLoss<D>,
) -> Result<f64, GradientError> {
    let (initial, _) = prepare(sys, run)?;
    let mut stats = GradientStats::default();
    Ok(forward_pass(sys.model_mut(), &initial, run, loss, None, &mut stats)?.0)
}

/// The free-DOF trajectory of a run: the full state after each of the run's steps
/// (index 0: the initial state), as [`ParticleSystem::step`] with the scheme's integrator
/// would produce them.
pub fn run_states<const D: usize>(
    sys: &mut ParticleSystem<D>,
    run: &GradientRun,
) -> Result<Vec<State<D>>, GradientError> {
    let (initial, _) = prepare(sys, run)?;
    let model = sys.model_mut();
    let mut rollout = Rollout::new(model, &initial, run.newton, run.frozen_damping);
    let mut out = Vec::with_capacity(run.steps + 1);
    out.push(rollout.state().clone());
    for _ in 0..run.steps {
        rollout.advance(model, run.scheme, run.h)?;
        out.push(rollout.state().clone());
    }
    Ok(out)
}
