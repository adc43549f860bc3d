//! Forward sensitivities: the tangent s_p = dy_n/dp of every state, carried along the run for
//! each parameter — the second path to dL/dp, costing one solve per step and parameter (the
//! adjoint costs one per step), and the Jacobian of the trajectory that least-squares
//! statistics need.
//!
//! Differentiating G(v₊) = M(v₊ − v_b) − h_f·f(x_e, u_e, t_e) = 0 along p (rule coefficients as
//! in [`super::StepRule`]; dots are d/dp):
//!
//! A·v̇₊ = M·v̇_b + h_f·(K·ẋ_e′ + D·u̇_e′) + h_f·∂f/∂p − (∂M/∂p)(v₊ − v_b),
//!
//! with ẋ_e′ = Σ a_j·ẋ_{n−j} + Σ b_j·v̇_{n−j}, u̇_e′ = Σ e_j·v̇_{n−j}, v̇_b = Σ g_j·v̇_{n−j}, then
//! ẋ₊ = Σ p_j·ẋ_{n−j} + r·(v̇₊ + Σ q_j·v̇_{n−j}); and dL/dp = Σ_n ∇ℓ_n·ẏ_n. With frozen dampers
//! (K, D, ∂f/∂p those of the force frozen at x̄) the right-hand side also has h_f·K̄·ẋ̄,
//! K̄ = ∂f/∂x̄ and ẋ̄ = Σ α_j·ẋ_{n−j} + Σ β_j·v̇_{n−j}.

use std::time::Instant;

use super::linearization::Linearization;
use super::loss::TrajectoryLoss;
use super::parameters::Parameters;
use super::rollout::{split, Rollout};
use super::rule::combine;
use super::run::{loss_term, prepare, Gradient, GradientRun, GradientStats};
use super::GradientError;
use crate::force::ParameterDerivatives;
use crate::state::State;
use crate::system::ParticleSystem;

/// The tangents of one state: for each parameter j, `x[j·n..(j+1)·n]` = dx/dp_j and the same
/// for `v`, over the free DOFs in the model's order (`full[k]` is DOF k's flat index in the
/// full state).
pub struct Tangents<'a, const D: usize> {
    /// State index (0: initial).
    pub step: usize,
    /// The full state.
    pub state: &'a State<D>,
    /// Flat full-state index of each free DOF.
    pub full: &'a [usize],
    /// dx/dp, parameter-major.
    pub x: &'a [f64],
    /// dv/dp, parameter-major.
    pub v: &'a [f64],
}

/// dL/dp of `loss` over `run` by forward sensitivities (one linear solve per step and
/// parameter, one factorization per step), the cross-check of
/// [`super::adjoint_gradient`].
pub fn forward_gradient<const D: usize>(
    sys: &mut ParticleSystem<D>,
    params: &Parameters,
    run: &GradientRun,
    loss: &dyn TrajectoryLoss<D>,
) -> Result<Gradient, GradientError> {
    forward_sensitivities(sys, params, run, loss, |_| {})
}

/// As [`forward_gradient`], handing every state's [`Tangents`] to `observe`.
pub fn forward_sensitivities<const D: usize>(
    sys: &mut ParticleSystem<D>,
    params: &Parameters,
    run: &GradientRun,
    loss: &dyn TrajectoryLoss<D>,
    mut observe: impl FnMut(&Tangents<'_, D>),
) -> Result<Gradient, GradientError> {
    let (initial, full) = prepare(sys, run)?;
    let model = sys.model_mut();
    let start = Instant::now();
    let n = full.len();
    let np = params.len();
    let n_particles = initial.len();
    let mut lin = Linearization::new(model, &full, initial.positions_flat(), initial.velocities_flat())?;
    let mut rollout = Rollout::new(model, &initial, run.newton, run.frozen_damping);
    // Tangents of y_{n+1}, y_n, y_{n−1}: x then v, parameter-major.
    let mut s_next = vec![0.0; 2 * n * np];
    let mut s_cur = vec![0.0; 2 * n * np];
    let mut s_prev = vec![0.0; 2 * n * np];
    for (slots, offset) in [(params.position_slots(), 0), (params.velocity_slots(), n * np)] {
        let Some(slots) = slots else { continue };
        for (k, &i) in full.iter().enumerate() {
            if let Some((slot, w)) = slots.get(i) {
                s_cur[offset + slot * n + k] = w;
            }
        }
    }
    let len = D * n_particles;
    let (mut gx, mut gv, mut g_free) = (vec![0.0; len], vec![0.0; len], vec![0.0; 2 * n]);
    let mut grad = vec![0.0; np];
    let mut value = 0.0;
    let mut add_term = |step: usize, state: &State<D>, s: &[f64], grad: &mut [f64]| -> Result<f64, GradientError> {
        g_free.fill(0.0);
        let v = loss_term(loss, step, state, &full, Some((&mut gx, &mut gv, &mut g_free)))?;
        let (gxf, gvf) = g_free.split_at(n);
        let (sx, sv) = s.split_at(n * np);
        for (j, gj) in grad.iter_mut().enumerate() {
            let dot = |g: &[f64], t: &[f64]| g.iter().zip(&t[j * n..(j + 1) * n]).map(|(a, b)| a * b).sum::<f64>();
            *gj += dot(gxf, sx) + dot(gvf, sv);
        }
        Ok(v)
    };
    value += add_term(0, rollout.state(), &s_cur, &mut grad)?;
    observe(&Tangents { step: 0, state: rollout.state(), full: &full, x: &s_cur[..n * np], v: &s_cur[n * np..] });
    let (mut y_cur, mut y_prev) = (rollout.current.clone(), rollout.previous.clone());
    let mut columns = vec![0.0; np * len];
    let (mut x_hat, mut u_hat, mut v_base) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut ex, mut eu, mut rhs, mut tmp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut eref = vec![0.0; n];
    let mut stats = GradientStats::default();
    for step in 0..run.steps {
        let rule = rollout.rule(run.scheme, run.h);
        y_cur.copy_from_slice(&rollout.current);
        y_prev.copy_from_slice(&rollout.previous);
        rollout.advance(model, run.scheme, run.h)?;
        let ((x0, v0), (xp, vp), (_, v1)) = (split(&y_cur), split(&y_prev), split(&rollout.current));
        rule.history_terms([x0, xp], [v0, vp], &mut x_hat, &mut u_hat, &mut v_base);
        let uh = rule.has_u_history().then_some(&u_hat[..]);
        lin.set_point(model, &rule, &full, (&x_hat, uh), v1);
        if run.frozen_damping {
            lin.freeze(model, &rule, &full, [x0, xp], [v0, vp]);
        }
        // The dampers stay frozen at x̄ for the linearization, then thaw whatever the outcome.
        let model_ref: &crate::model::Model<D> = model;
        let result = (|| -> Result<(), GradientError> {
            let model = model_ref;
            lin.assemble(model, &rule);
            lin.factor(false, step)?;
            columns.fill(0.0);
            {
                let ctx = lin.context(model);
                let forces = model.forces();
                for (force, family, slots) in params.families() {
                    let mut out = ParameterDerivatives::columns(slots, &mut columns, n_particles);
                    forces[*force].add_parameter_derivatives(*family, &ctx, &mut out);
                }
                if let Some(slots) = params.mass_slots() {
                    for force in forces {
                        let mut out = ParameterDerivatives::columns(slots, &mut columns, n_particles);
                        force.add_mass_derivatives(&ctx, &mut out);
                    }
                }
            }
            let d = rule.depth;
            let hf = rule.force_scale;
            for j in 0..np {
                // Parameter j's column of the x part (0) or the v part (1) of a tangent.
                let col = |part: usize| part * n * np + j * n..part * n * np + (j + 1) * n;
                let (sxs, svs): ([&[f64]; 2], [&[f64]; 2]) =
                    ([&s_cur[col(0)], &s_prev[col(0)]], [&s_cur[col(1)], &s_prev[col(1)]]);
                combine(&[(&rule.x_from_x[..d], &sxs[..d]), (&rule.x_from_v[..d], &svs[..d])], &mut ex);
                combine(&[(&rule.u_from_v[..d], &svs[..d])], &mut eu);
                combine(&[(&rule.base_from_v[..d], &svs[..d])], &mut rhs);
                for (r, m) in rhs.iter_mut().zip(&lin.mass) {
                    *r *= m;
                }
                lin.k_mul(&ex, &mut tmp, false);
                for (r, t) in rhs.iter_mut().zip(&tmp) {
                    *r += hf * t;
                }
                if lin.frozen() {
                    // Frozen dampers: + h_f·K̄·ẋ̄ with ẋ̄ = Σ α_j·ẋ_{n−j} + Σ β_j·v̇_{n−j}.
                    combine(&[(&rule.ref_from_x[..d], &sxs[..d]), (&rule.ref_from_v[..d], &svs[..d])], &mut eref);
                    lin.kbar_mul(&eref, &mut tmp, false);
                    for (r, t) in rhs.iter_mut().zip(&tmp) {
                        *r += hf * t;
                    }
                }
                lin.d_mul(&eu, &mut tmp, false);
                for (k, &i) in full.iter().enumerate() {
                    rhs[k] += hf * (tmp[k] + columns[j * len + i]);
                }
                if let Some(slots) = params.mass_slots() {
                    for (k, &i) in full.iter().enumerate() {
                        if let Some((slot, w)) = slots.get(i / D) {
                            if slot == j {
                                rhs[k] -= w * (v1[k] - v_base[k]);
                            }
                        }
                    }
                }
                lin.solve(&mut rhs, step)?;
                let (nx, nv) = s_next.split_at_mut(n * np);
                let (nx, nv) = (&mut nx[j * n..(j + 1) * n], &mut nv[j * n..(j + 1) * n]);
                nv.copy_from_slice(&rhs);
                rule.end_position(sxs, svs, nv, nx);
            }
            Ok(())
        })();
        lin.thaw(model);
        result?;
        std::mem::swap(&mut s_prev, &mut s_cur);
        std::mem::swap(&mut s_cur, &mut s_next);
        value += add_term(step + 1, rollout.state(), &s_cur, &mut grad)?;
        observe(&Tangents {
            step: step + 1,
            state: rollout.state(),
            full: &full,
            x: &s_cur[..n * np],
            v: &s_cur[n * np..],
        });
    }
    stats.steps = run.steps;
    stats.newton_iterations = rollout.stats.newton_iterations;
    stats.forward_factorizations = rollout.stats.factorizations;
    stats.backward = lin.stats;
    stats.time_forward = start.elapsed();
    Ok(Gradient { loss: value, gradient: grad, stats })
}
