//! The discrete adjoint: dL/dp by one backward sweep over the converged steps.
//!
//! For step n with rule coefficients (see [`super::StepRule`]) and the complete adjoint
//! (x̄₊, v̄₊) = (∂L/∂x_{n+1}, ∂L/∂v_{n+1}) of its result:
//!
//! 1. w = v̄₊ + r·x̄₊ (x₊ depends on v₊ through r);
//! 2. Aᵀμ = w with A = ∂G/∂v₊ = M − h_f·c_v·D − h_f·c_x·K at the converged point;
//! 3. ξ = h_f·Kᵀμ, ζ = h_f·Dᵀμ, and for each history state j:
//!    x̄_{n−j} += p_j·x̄₊ + a_j·ξ, v̄_{n−j} += r·q_j·x̄₊ + b_j·ξ + e_j·ζ + g_j·M·μ;
//!    with frozen dampers (K, D, A the frozen force's, A symmetric) also ξ̄ = h_f·K̄ᵀμ,
//!    K̄ = ∂f/∂x̄, and x̄_{n−j} += α_j·ξ̄, v̄_{n−j} += β_j·ξ̄ (x̄'s coefficients, see
//!    [`super::StepRule`]);
//! 4. dL/dp += h_f·μᵀ·∂f/∂p − μᵀ·(∂M/∂p)·(v₊ − v_b),
//!
//! then ∂ℓ_n/∂y_n is added to the adjoint of y_n, which is then complete (only steps n and
//! n + 1 read y_n). At the end (x̄₀, v̄₀) = dL/d(x₀, v₀).

use std::time::Instant;

use super::linearization::Linearization;
use super::loss::TrajectoryLoss;
use super::parameters::Parameters;
use super::rollout::split;
use super::rule::StepRule;
use super::run::{forward_pass, full_state, loss_term, prepare, Gradient, GradientRun, GradientStats};
use super::tape::Tape;
use super::GradientError;
use crate::force::ParameterDerivatives;
use crate::model::Model;
use crate::state::{as_points, State};
use crate::system::ParticleSystem;

/// dL/dp of `loss` over `run` from the system's current state and parameters, by the discrete
/// adjoint (one backward sweep: cost independent of the number of parameters).
///
/// The system is not changed (its state stays the initial state).
///
/// # Errors
/// See [`GradientError`]: a step that fails, a force without Jacobian, a failed solve of the
/// backward recurrence, a non-finite loss.
pub fn adjoint_gradient<const D: usize>(
    sys: &mut ParticleSystem<D>,
    params: &Parameters,
    run: &GradientRun,
    loss: &dyn TrajectoryLoss<D>,
) -> Result<Gradient, GradientError> {
    let (initial, full) = prepare(sys, run)?;
    let model = sys.model_mut();
    let n = full.len();
    let interval = run.checkpointing.interval(run.steps);
    let mut tape = Tape::new(2 * n, interval);
    let mut stats = GradientStats::default();
    let (value, mut rollout) = forward_pass(model, &initial, run, loss, Some(&mut tape), &mut stats)?;
    let forward_iterations = rollout.stats.newton_iterations;
    let forward_factorizations = rollout.stats.factorizations;

    let start = Instant::now();
    let mut sweep = Sweep::new(model, &initial, full, params.len())?;
    // The adjoint of y_N: its loss term.
    let (y_n, t_n) = tape.state(run.steps);
    sweep.add_loss(model, loss, run.steps, y_n, t_n, &initial)?;
    sweep.rotate();
    let segments = tape.checkpoints.len();
    for s in (0..segments).rev() {
        if tape.start != tape.checkpoints[s].index {
            // Recompute segment s from its checkpoint (the last one is still on the tape).
            let c = tape.checkpoints[s].clone();
            let end = (c.index + interval).min(run.steps);
            rollout.restart(model, c.index, c.t, &c.y, &c.y_prev, c.h_prev);
            tape.begin_segment(c.index);
            tape.push(c.t, &c.y);
            for _ in c.index..end {
                rollout.advance(model, run.scheme, run.h)?;
                tape.push(rollout.state().t, &rollout.current);
            }
            stats.recomputed_steps += end - c.index;
        }
        let first = tape.start;
        for step in (first..tape.end()).rev() {
            let (y0, t0) = tape.state(step);
            let (y1, _) = tape.state(step + 1);
            let y_prev = if step > first { tape.state(step - 1).0 } else { &tape.checkpoints[s].y_prev[..] };
            let h_prev = if step > 0 { run.h } else { 0.0 };
            let rule = run.scheme.rule(step, t0, run.h, h_prev);
            sweep.step(model, params, &rule, step, (y0, y_prev, y1), run.frozen_damping)?;
            sweep.add_loss(model, loss, step, y0, t0, &initial)?;
            sweep.rotate();
        }
    }
    sweep.initial_state(params);
    stats.newton_iterations += rollout.stats.newton_iterations - forward_iterations;
    stats.forward_factorizations += rollout.stats.factorizations - forward_factorizations;
    stats.backward = sweep.lin.stats;
    stats.peak_states = tape.peak_states;
    stats.time_backward = start.elapsed();
    Ok(Gradient { loss: value, gradient: sweep.grad, stats })
}

/// The backward sweep's buffers.
struct Sweep<const D: usize> {
    lin: Linearization<D>,
    full: Vec<usize>,
    /// Adjoints (x̄, v̄) of y_{n+1} (complete), y_n and y_{n−1} (partial).
    next: Vec<f64>,
    current: Vec<f64>,
    previous: Vec<f64>,
    x_hat: Vec<f64>,
    u_hat: Vec<f64>,
    v_base: Vec<f64>,
    mu: Vec<f64>,
    xi: Vec<f64>,
    zeta: Vec<f64>,
    /// h_f·K̄ᵀμ (frozen dampers).
    xi_ref: Vec<f64>,
    /// h_f·μ over all particles (zero at non-free ones), for the ∂f/∂p contraction.
    lambda: Vec<f64>,
    grad: Vec<f64>,
    /// Full-state scratch for the loss.
    state: State<D>,
    gx: Vec<f64>,
    gv: Vec<f64>,
}

impl<const D: usize> Sweep<D> {
    fn new(model: &mut Model<D>, initial: &State<D>, full: Vec<usize>, n_params: usize) -> Result<Self, GradientError> {
        let lin = Linearization::new(model, &full, initial.positions_flat(), initial.velocities_flat())?;
        let n = full.len();
        let len = initial.positions_flat().len();
        Ok(Self {
            lin,
            full,
            next: vec![0.0; 2 * n],
            current: vec![0.0; 2 * n],
            previous: vec![0.0; 2 * n],
            x_hat: vec![0.0; n],
            u_hat: vec![0.0; n],
            v_base: vec![0.0; n],
            mu: vec![0.0; n],
            xi: vec![0.0; n],
            zeta: vec![0.0; n],
            xi_ref: vec![0.0; n],
            lambda: vec![0.0; len],
            grad: vec![0.0; n_params],
            state: initial.clone(),
            gx: vec![0.0; len],
            gv: vec![0.0; len],
        })
    }

    /// Adds ∂ℓ_n/∂y_n to the adjoint of y_n (`current`).
    fn add_loss(
        &mut self,
        model: &Model<D>,
        loss: &dyn TrajectoryLoss<D>,
        n: usize,
        y: &[f64],
        t: f64,
        template: &State<D>,
    ) -> Result<(), GradientError> {
        full_state(model, &self.full, y, t, template, &mut self.state);
        loss_term(loss, n, &self.state, &self.full, Some((&mut self.gx, &mut self.gv, &mut self.current)))?;
        Ok(())
    }

    /// y_n's adjoint is complete: it becomes `next`, y_{n−1}'s becomes `current`.
    fn rotate(&mut self) {
        std::mem::swap(&mut self.next, &mut self.current);
        std::mem::swap(&mut self.current, &mut self.previous);
        self.previous.fill(0.0);
    }

    /// One step of the backward recurrence (module docs), from `next` into `current` and
    /// `previous`, and into the parameter gradient; the dampers frozen at the step's x̄ for
    /// it (and thawed after it, whatever the outcome) as the forward solve froze them.
    fn step(
        &mut self,
        model: &mut Model<D>,
        params: &Parameters,
        rule: &StepRule,
        step: usize,
        (y0, y_prev, y1): (&[f64], &[f64], &[f64]),
        frozen_damping: bool,
    ) -> Result<(), GradientError> {
        let ((x0, v0), (xp, vp), (_, v1)) = (split(y0), split(y_prev), split(y1));
        rule.history_terms([x0, xp], [v0, vp], &mut self.x_hat, &mut self.u_hat, &mut self.v_base);
        let u_hat = rule.has_u_history().then_some(&self.u_hat[..]);
        self.lin.set_point(model, rule, &self.full, (&self.x_hat, u_hat), v1);
        if frozen_damping {
            self.lin.freeze(model, rule, &self.full, [x0, xp], [v0, vp]);
        }
        let result = self.frozen_step(model, params, rule, step, v1);
        self.lin.thaw(model);
        result
    }

    fn frozen_step(
        &mut self,
        model: &Model<D>,
        params: &Parameters,
        rule: &StepRule,
        step: usize,
        v1: &[f64],
    ) -> Result<(), GradientError> {
        let n = self.full.len();
        self.lin.assemble(model, rule);
        self.lin.factor(true, step)?;
        let (xbar1, vbar1) = self.next.split_at(n);
        let r = rule.end_scale;
        for k in 0..n {
            self.mu[k] = vbar1[k] + r * xbar1[k];
        }
        self.lin.solve(&mut self.mu, step)?;
        let hf = rule.force_scale;
        self.lin.k_mul(&self.mu, &mut self.xi, true);
        self.lin.d_mul(&self.mu, &mut self.zeta, true);
        let frozen = self.lin.frozen();
        if frozen {
            self.lin.kbar_mul(&self.mu, &mut self.xi_ref, true);
        }
        for k in 0..n {
            self.xi[k] *= hf;
            self.zeta[k] *= hf;
            self.xi_ref[k] *= hf;
        }
        for j in 0..rule.depth {
            let target = if j == 0 { &mut self.current } else { &mut self.previous };
            let (tx, tv) = target.split_at_mut(n);
            let (p, a) = (rule.end_from_x[j], rule.x_from_x[j]);
            let (rq, b, e, g) = (r * rule.end_from_v[j], rule.x_from_v[j], rule.u_from_v[j], rule.base_from_v[j]);
            for k in 0..n {
                tx[k] += p * xbar1[k] + a * self.xi[k];
                tv[k] += rq * xbar1[k] + b * self.xi[k] + e * self.zeta[k] + g * self.lin.mass[k] * self.mu[k];
            }
            if frozen {
                // x̄ = Σ α_j·x_{n−j} + Σ β_j·v_{n−j}: ȳ_{n−j} += (α_j, β_j)·h_f·K̄ᵀμ.
                let (alpha, beta) = (rule.ref_from_x[j], rule.ref_from_v[j]);
                for k in 0..n {
                    tx[k] += alpha * self.xi_ref[k];
                    tv[k] += beta * self.xi_ref[k];
                }
            }
        }
        self.parameter_terms(model, params, rule, v1);
        Ok(())
    }

    /// dL/dp += h_f·μᵀ·∂f/∂p − μᵀ·(∂M/∂p)·(v₊ − v_b).
    fn parameter_terms(&mut self, model: &Model<D>, params: &Parameters, rule: &StepRule, v1: &[f64]) {
        let hf = rule.force_scale;
        self.lambda.fill(0.0);
        for (k, &i) in self.full.iter().enumerate() {
            self.lambda[i] = hf * self.mu[k];
        }
        let ctx = self.lin.context(model);
        let lambda = as_points::<D>(&self.lambda);
        let forces = model.forces();
        for (force, family, slots) in params.families() {
            let mut out = ParameterDerivatives::contract(slots, lambda, &mut self.grad);
            forces[*force].add_parameter_derivatives(*family, &ctx, &mut out);
        }
        if let Some(slots) = params.mass_slots() {
            for force in forces {
                let mut out = ParameterDerivatives::contract(slots, lambda, &mut self.grad);
                force.add_mass_derivatives(&ctx, &mut out);
            }
            for (k, &i) in self.full.iter().enumerate() {
                if let Some((slot, w)) = slots.get(i / D) {
                    self.grad[slot] -= w * self.mu[k] * (v1[k] - self.v_base[k]);
                }
            }
        }
    }

    /// dL/d(x₀, v₀) from the completed adjoint of y₀ (now in `next`).
    fn initial_state(&mut self, params: &Parameters) {
        let n = self.full.len();
        for (slots, offset) in [(params.position_slots(), 0), (params.velocity_slots(), n)] {
            let Some(slots) = slots else { continue };
            for (k, &i) in self.full.iter().enumerate() {
                if let Some((slot, w)) = slots.get(i) {
                    self.grad[slot] += w * self.next[offset + k];
                }
            }
        }
    }
}
