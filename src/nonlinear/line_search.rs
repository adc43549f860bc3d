//! Globalization of Newton's method along the Newton direction.

use super::{NonlinearProblem, SolveStats};

/// Armijo sufficient-decrease constant c₁ (Nocedal & Wright 2006, §3.1: 1e-4 is customary).
pub(crate) const ARMIJO_C1: f64 = 1e-4;

/// Below this fraction of |Φ| a predicted decrease is rounding noise: differences of Φ cannot
/// resolve it, so the full Newton step is taken (the iteration is then in its local,
/// quadratically convergent regime).
const POTENTIAL_ROUNDOFF: f64 = 1e-12;

/// Energy slack of the approximate Armijo test of [`search_descent`], relative to |Φ(v)|: far
/// above the rounding of Φ, far below a real increase.
const ENERGY_SLACK: f64 = 1e-12;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Armijo line search on the potential Φ along `dir` from `v` (where the residual, i.e. ∇Φ,
/// is `g` and g·dir < 0). The full step is tested first without argmin (its residual is
/// `full_step` when the caller has it in `trial`/`g_trial` already); when it fails, a
/// backtracking search (ρ = ½, at most `max_backtracks` more trials of Φ, as argmin's
/// `BacktrackingLineSearch` did before it, without its copies of the parameters) continues
/// from step ½. On success the accepted point is in
/// `trial`, its residual in `g_trial`, and its norm is returned; `None` when no point
/// decreasing Φ was found, or when the predicted decrease is below what Φ can resolve (the
/// caller then searches on the residual norm).
#[allow(clippy::too_many_arguments)]
pub(crate) fn search_potential<P: NonlinearProblem>(
    problem: &mut P,
    v: &[f64],
    g: &[f64],
    dir: &[f64],
    full_step: Option<f64>,
    trial: &mut [f64],
    g_trial: &mut [f64],
    max_backtracks: usize,
    stats: &mut SolveStats,
) -> Option<f64> {
    let slope = dot(g, dir);
    let phi0 = problem.potential(v);
    if full_step.is_none() {
        for ((t, vk), dk) in trial.iter_mut().zip(v).zip(dir) {
            *t = vk + dk;
        }
    }
    let phi1 = problem.potential(trial);
    if -slope <= POTENTIAL_ROUNDOFF * (phi0.abs() + phi1.abs()) {
        return None;
    }
    if phi1 <= phi0 + ARMIJO_C1 * slope {
        return Some(match full_step {
            Some(r) => r,
            None => {
                stats.residual_evaluations += 1;
                problem.residual(trial, g_trial)
            }
        });
    }
    // Backtracking (ρ = ½) from step ½ on the caller's buffers: the first step that meets
    // Armijo is taken; if none does within the budget, the trial with the lowest Φ below Φ(v).
    let (mut alpha, mut best) = (1.0, (phi0, 0.0));
    for _ in 0..max_backtracks {
        alpha *= 0.5;
        for ((t, vk), dk) in trial.iter_mut().zip(v).zip(dir) {
            *t = vk + alpha * dk;
        }
        let phi = problem.potential(trial);
        stats.line_search_backtracks += 1;
        if phi <= phi0 + ARMIJO_C1 * alpha * slope {
            best = (phi, alpha);
            break;
        }
        if phi < best.0 {
            best = (phi, alpha);
        }
    }
    if best.1 == 0.0 {
        return None;
    }
    if best.1 != alpha {
        for ((t, vk), dk) in trial.iter_mut().zip(v).zip(dir) {
            *t = vk + best.1 * dk;
        }
    }
    stats.residual_evaluations += 1;
    Some(problem.residual(trial, g_trial))
}

/// Backtracking on the residual norm: halves the step along `dir` until
/// ‖g(v + s·dir)‖ ≤ (1 − c₁·s)·‖g(v)‖ (a sufficient decrease of ‖g‖, for which the exact Newton
/// direction is a descent direction). `full_step` is the residual of s = 1 when the caller has
/// evaluated it already. When no step qualifies, the trial with the smallest residual is taken
/// if it improved on `r0`, else the full step. The accepted point and its residual end up in
/// `trial` and `g_trial`; returns its norm.
#[allow(clippy::too_many_arguments)]
pub(crate) fn search_residual<P: NonlinearProblem>(
    problem: &mut P,
    v: &[f64],
    dir: &[f64],
    r0: f64,
    full_step: Option<f64>,
    trial: &mut [f64],
    g_trial: &mut [f64],
    max_backtracks: usize,
    stats: &mut SolveStats,
) -> f64 {
    let mut step = |s: f64, trial: &mut [f64], g_trial: &mut [f64], stats: &mut SolveStats| {
        for ((t, vk), dk) in trial.iter_mut().zip(v).zip(dir) {
            *t = vk + s * dk;
        }
        stats.residual_evaluations += 1;
        problem.residual(trial, g_trial)
    };
    let sufficient = |r: f64, s: f64| r <= (1.0 - ARMIJO_C1 * s) * r0;
    let (mut s, mut best) = (1.0, (f64::INFINITY, 1.0));
    if let Some(r) = full_step {
        if sufficient(r, 1.0) {
            return r;
        }
        best = (r, 1.0);
        s = 0.5;
        stats.line_search_backtracks += 1;
    }
    let tries = if full_step.is_some() { max_backtracks } else { max_backtracks + 1 };
    for b in 0..tries {
        let r = step(s, trial, g_trial, stats);
        if sufficient(r, s) {
            return r;
        }
        if r < best.0 {
            best = (r, s);
        }
        if b + 1 < tries {
            stats.line_search_backtracks += 1;
            s *= 0.5;
        }
    }
    let s = if best.0 < r0 { best.1 } else { 1.0 };
    step(s, trial, g_trial, stats)
}

/// What [`search_descent`] found.
pub(crate) enum Descent {
    /// A step was accepted: Φ and ‖g‖ there (the point in `trial`, its residual in `g_trial`).
    Accepted { phi: f64, residual: f64 },
    /// No step qualified; the last trial's Φ was not finite.
    NonFinite,
    /// No step qualified.
    Failed,
}

/// Backtracking (halving) on Φ along the descent direction `dir` from `v`, where Φ(v) = `phi`
/// and ∇Φ = `g`: a step α is accepted under the Armijo condition Φ(v + α·dir) ≤ Φ(v) +
/// c₁·α·g·dir, or — where Φ is flat to rounding, Φ(v + α·dir) ≤ Φ(v) + ε_Φ·|Φ(v)| — under the
/// approximate Armijo condition on the directional derivative, ∇Φ(v + α·dir)·dir ≤
/// (2c₁ − 1)·g·dir (Hager & Zhang 2005). Trials with a non-finite Φ are halved further.
#[allow(clippy::too_many_arguments)]
pub(crate) fn search_descent<P: NonlinearProblem>(
    problem: &mut P,
    v: &[f64],
    g: &[f64],
    dir: &[f64],
    phi: f64,
    trial: &mut [f64],
    g_trial: &mut [f64],
    max_backtracks: usize,
    stats: &mut SolveStats,
) -> Descent {
    let slope = dot(g, dir);
    let mut alpha = 1.0;
    let mut non_finite = false;
    for backtrack in 0..=max_backtracks {
        if backtrack > 0 {
            alpha *= 0.5;
            stats.line_search_backtracks += 1;
        }
        for ((t, vk), dk) in trial.iter_mut().zip(v).zip(dir) {
            *t = vk + alpha * dk;
        }
        let phi_t = problem.potential(trial);
        non_finite = !phi_t.is_finite();
        if non_finite {
            continue;
        }
        let armijo = phi_t <= phi + ARMIJO_C1 * alpha * slope;
        if armijo || phi_t <= phi + ENERGY_SLACK * phi.abs() {
            stats.residual_evaluations += 1;
            let residual = problem.residual(trial, g_trial);
            if armijo || !residual.is_finite() || dot(g_trial, dir) <= (2.0 * ARMIJO_C1 - 1.0) * slope {
                return Descent::Accepted { phi: phi_t, residual };
            }
        }
    }
    if non_finite {
        Descent::NonFinite
    } else {
        Descent::Failed
    }
}
