//! Time-dependent forces stepped by the implicit schemes (backward Euler, BDF2, implicit
//! midpoint): an oscillating anchor with damping and a gusting wind, against closed-form
//! solutions at the schemes' orders, against each scheme's exact discrete recurrence (which pins
//! the time at which the force is evaluated), and Newton's convergence with a time-dependent
//! Jacobian (beside a planted wrong-time Jacobian, to show that test can fail).
//!
//! `ode::Autonomous` is not used here: it wraps a first-order `OdeSystem`, which only the
//! explicit schemes step; the implicit integrators step a `Model`/`State` pair.

mod common;

use std::f64::consts::TAU;

use common::tight;
use stiff::assembly::{BlockDeclarer, JacobianWriter};
use stiff::force::ForceProperties;
use stiff::force::{EvalContext, ForceError, Gust, OscillatingAnchor, OscillatingAnchors, Wind, WindDrag};
use stiff::prelude::*;

/// Builds a fresh integrator.
type MakeIntegrator = fn(NewtonOptions) -> Box<dyn Integrator<3>>;

/// The three implicit schemes with their orders.
const SCHEMES: [(&str, MakeIntegrator, f64); 3] = [
    ("backward-euler", |o| Box::new(BackwardEuler::new(o)), 1.0),
    ("bdf2", |o| Box::new(Bdf2::new(o)), 2.0),
    ("implicit-midpoint", |o| Box::new(ImplicitMidpoint::new(o)), 2.0),
];

fn sci(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(", ")
}

/// log₂ of successive error ratios at halved step sizes.
fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect()
}

// ---------------------------------------------------------------------------------------------
// A damped particle on an oscillating anchor.

const MASS: f64 = 2.0;
const STIFFNESS: f64 = 8.0;
const DAMPING: f64 = 0.8;
const X0: [f64; 3] = [0.2, -0.1, 0.4];
const V0: [f64; 3] = [0.0, 0.5, -0.3];

fn anchor() -> OscillatingAnchor<3> {
    OscillatingAnchor {
        particle: 0,
        center: [0.5, 0.0, 0.0],
        amplitude: [0.3, 0.0, 0.1],
        frequency: 0.5,
        phase: 0.4,
        stiffness: STIFFNESS,
    }
}

/// One particle of mass m on a zero-length spring k to the anchor c(t) = c₀ + a·sin(2πf·t + φ),
/// with linear drag c in still air. Linear in (x, v), time-dependent through c(t).
fn anchored_particle() -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle(X0, V0, MASS).unwrap();
    sys.add_force(Box::new(OscillatingAnchors::from_anchors(vec![anchor()]))).unwrap();
    sys.add_force(Box::new(Drag::new(DAMPING))).unwrap();
    sys.set_energy_tracking(false);
    sys
}

/// The exact (x, v) of component `c` at t for [`anchored_particle`].
///
/// Per component, m·x'' = −k(x − c₀ − a·sin θ) − c·x' with θ = Ωt + φ, Ω = 2πf, i.e.
/// x'' + γx' + ω₀²x = ω₀²(c₀ + a·sin θ), ω₀² = k/m, γ = c/m. With α = ω₀² − Ω², β = γΩ:
/// - steady state x_p = c₀ + a(P sin θ + Q cos θ), P = ω₀²α/(α² + β²), Q = −ω₀²β/(α² + β²)
///   (substituting gives sin θ·(αP − βQ) + cos θ·(αQ + βP) = ω₀² sin θ);
/// - transient x_h = e^{−γt/2}(A cos ω_d t + B sin ω_d t), ω_d = √(ω₀² − γ²/4) (underdamped),
///   A = x₀ − x_p(0), B = (v₀ − x_p'(0) + γA/2)/ω_d.
fn anchored_exact(c: usize, t: f64) -> (f64, f64) {
    let an = anchor();
    let (w0_sq, gamma, big_w) = (STIFFNESS / MASS, DAMPING / MASS, TAU * an.frequency);
    let (alpha, beta) = (w0_sq - big_w * big_w, gamma * big_w);
    let den = alpha * alpha + beta * beta;
    let (p, q) = (w0_sq * alpha / den, -w0_sq * beta / den);
    let amp = an.amplitude[c];
    let steady = |t: f64| {
        let th = big_w * t + an.phase;
        let x = an.center[c] + amp * (p * th.sin() + q * th.cos());
        let v = amp * big_w * (p * th.cos() - q * th.sin());
        (x, v)
    };
    let wd = (w0_sq - 0.25 * gamma * gamma).sqrt();
    let (xp0, vp0) = steady(0.0);
    let a = X0[c] - xp0;
    let b = (V0[c] - vp0 + 0.5 * gamma * a) / wd;
    let (xs, vs) = steady(t);
    let decay = (-0.5 * gamma * t).exp();
    let (cos, sin) = ((wd * t).cos(), (wd * t).sin());
    let xh = decay * (a * cos + b * sin);
    let vh = decay * ((-0.5 * gamma * a + wd * b) * cos + (-0.5 * gamma * b - wd * a) * sin);
    (xs + xh, vs + vh)
}

#[test]
fn closed_form_of_the_anchored_particle_solves_its_ode() {
    // A wrong closed form would make the order test below meaningless: check x(0), v(0) and the
    // ODE residual by central differences with δ = 1e-4 (truncation δ²/12·|x''''| ≈ 2e-7 with
    // |x''''| ≲ Ω⁴·|a·P| ≈ 20, rounding ε·|x|/δ² ≈ 1e-8 for the second difference: 1e-6 is
    // above both and far below the terms of the ODE, which are O(1)).
    let an = anchor();
    let (w0_sq, gamma) = (STIFFNESS / MASS, DAMPING / MASS);
    for c in 0..3 {
        let (x, v) = anchored_exact(c, 0.0);
        assert!((x - X0[c]).abs() < 1e-14 && (v - V0[c]).abs() < 1e-14, "component {c}: ({x}, {v}) at t = 0");
        for t in [0.3, 1.1, 2.7] {
            let d = 1e-4;
            let (xm, _) = anchored_exact(c, t - d);
            let (x, v) = anchored_exact(c, t);
            let (xp, _) = anchored_exact(c, t + d);
            let acc = (xp - 2.0 * x + xm) / (d * d);
            let vel = (xp - xm) / (2.0 * d);
            let residual = acc + gamma * v + w0_sq * (x - an.anchor(t)[c]);
            assert!((vel - v).abs() < 1e-6, "component {c}, t = {t}: v = {v} vs dx/dt ≈ {vel}");
            assert!(residual.abs() < 1e-6, "component {c}, t = {t}: ODE residual {residual:e}");
        }
    }
}

/// Max error in x (m) and v (m/s) at T = 3 s of `integrator` at step `h`, and the run's stats.
fn anchored_error(integrator: &mut dyn Integrator<3>, h: f64) -> (f64, StepStats) {
    let mut sys = anchored_particle();
    let stats = sys
        .run_until(integrator, h, 3.0, |sys, st| {
            // Documented on `NewtonSolver`: on a linear scene with a direct solver one Newton
            // step, taken from v = 0, solves the step exactly.
            assert_eq!(st.newton_iterations, 1, "step ending at t = {}: {st:?}", sys.time());
        })
        .unwrap();
    let t = sys.time();
    let err = (0..3)
        .map(|c| {
            let (x, v) = anchored_exact(c, t);
            (sys.positions()[0][c] - x).abs().max((sys.velocities()[0][c] - v).abs())
        })
        .fold(0.0, f64::max);
    (err, stats)
}

#[test]
fn damped_oscillator_on_an_oscillating_anchor_converges_at_orders_one_two_two() {
    // ω₀ = 2 rad/s, Ω = π rad/s, γ = 0.4 /s: at h ≤ 0.02 s, hΩ ≤ 0.063, so the next term of
    // the error expansion is a few % of the leading one and shifts log₂ of an error ratio by
    // ≲ 0.1; ±0.15 keeps that margin. A force evaluated at the wrong time (t₀ instead of t₀ + h
    // for BDF2, anything but t₀ + h/2 for the midpoint rule) makes the local error O(h²) and the
    // order 1, which this bound rejects.
    let hs = [0.02, 0.01, 0.005];
    for (name, make, order) in SCHEMES {
        let runs: Vec<(f64, StepStats)> =
            hs.iter().map(|&h| anchored_error(make(NewtonOptions::default()).as_mut(), h)).collect();
        let errors: Vec<f64> = runs.iter().map(|r| r.0).collect();
        let orders = observed_orders(&errors);
        eprintln!("{name}: errors {}, observed orders {orders:.3?}", sci(&errors));
        for p in &orders {
            assert!((p - order).abs() <= 0.15, "{name}: observed order {p:.3}, expected {order}");
        }
        for (&h, (_, st)) in hs.iter().zip(&runs) {
            // One system matrix per step. The anchor moves the right-hand side with t, not K or
            // D, so the scene is linear and A is factored once per coefficient set: once for
            // backward Euler and the midpoint rule, twice for BDF2 (its backward-Euler start).
            let steps = (3.0 / h).round() as usize;
            assert_eq!(st.steps, steps, "{name}, h = {h}");
            assert_eq!(st.newton_iterations, steps, "{name}, h = {h}: one Newton iteration per step");
            assert_eq!(st.factorizations + st.factorization_reuses, steps, "{name}, h = {h}: {st:?}");
            assert!(st.factorizations <= 2, "{name}, h = {h}: {} factorizations", st.factorizations);
            eprintln!("{name}, h = {h}: {} factorizations, {} reuses", st.factorizations, st.factorization_reuses);
        }
    }
}

/// A 2×2 linear solve (Cramer's rule).
fn solve2(a: [[f64; 2]; 2], b: [f64; 2]) -> [f64; 2] {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [(b[0] * a[1][1] - a[0][1] * b[1]) / det, (a[0][0] * b[1] - b[0] * a[1][0]) / det]
}

/// The schemes' recurrences on the anchored particle, written out per component as the linear
/// ODE y' = A·y + b(t), y = (x, v), A = [[0, 1], [−ω₀², −γ]], b = (0, ω₀²·c(t)). `shift` is
/// added to the time at which b is evaluated (0 for the schemes as documented).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Recurrence {
    /// (I − hA)·y₁ = y₀ + h·b(t₀ + h).
    BackwardEuler,
    /// (I − ⅔hA)·y_{n+1} = ⁴⁄₃y_n − ⅓y_{n−1} + ⅔h·b(t_{n+1}), started by one backward-Euler step.
    Bdf2,
    /// (I − ½hA)·y₁ = (I + ½hA)·y₀ + h·b(t₀ + h/2).
    Midpoint,
}

/// (x, v) of every component after `steps` steps of `h` from t = 0 by `scheme`, with b
/// evaluated at the scheme's time plus `shift`.
fn recurrence(scheme: Recurrence, h: f64, steps: usize, shift: f64) -> Vec<[f64; 2]> {
    let an = anchor();
    let (w0_sq, gamma) = (STIFFNESS / MASS, DAMPING / MASS);
    let a = [[0.0, 1.0], [-w0_sq, -gamma]];
    let lhs = |s: f64| [[1.0, -s * a[0][1]], [-s * a[1][0], 1.0 - s * a[1][1]]];
    (0..3)
        .map(|c| {
            let b = |t: f64| w0_sq * an.anchor(t + shift)[c];
            let mut y = [X0[c], V0[c]];
            let mut y_prev = y;
            // The particle system's t is a running sum; summing alike keeps the same times.
            let mut t = 0.0;
            for n in 0..steps {
                let next = match scheme {
                    Recurrence::BackwardEuler => solve2(lhs(h), [y[0], y[1] + h * b(t + h)]),
                    Recurrence::Bdf2 if n == 0 => solve2(lhs(h), [y[0], y[1] + h * b(t + h)]),
                    Recurrence::Bdf2 => {
                        let rhs = |k: usize| (4.0 * y[k] - y_prev[k]) / 3.0;
                        solve2(lhs(2.0 / 3.0 * h), [rhs(0), rhs(1) + 2.0 / 3.0 * h * b(t + h)])
                    }
                    Recurrence::Midpoint => {
                        let half = 0.5 * h;
                        let ay = [a[0][0] * y[0] + a[0][1] * y[1], a[1][0] * y[0] + a[1][1] * y[1]];
                        solve2(lhs(half), [y[0] + half * ay[0], y[1] + half * ay[1] + h * b(t + half)])
                    }
                };
                y_prev = y;
                y = next;
                t += h;
            }
            y
        })
        .collect()
}

#[test]
fn implicit_steps_match_their_discrete_recurrence_at_the_schemes_time() {
    // The orders above cannot see backward Euler evaluating the force at t₀ instead of t₀ + h
    // (both are first order). Each scheme's exact discrete map can: on this linear scene one
    // Newton step from v = 0 computes it exactly, so the integrator and the recurrence agree to
    // rounding. Tolerance: 60 steps of a contractive map (|eigenvalues| < 1) on O(1) values,
    // each step a few ulps: well below 1e-12. The same recurrence with b evaluated one step
    // off must disagree by orders of magnitude more (else this test could not fail).
    let (h, steps) = (0.05, 60);
    let recurrences = [Recurrence::BackwardEuler, Recurrence::Bdf2, Recurrence::Midpoint];
    for ((name, make, _), scheme) in SCHEMES.into_iter().zip(recurrences) {
        let mut sys = anchored_particle();
        let mut integrator = make(NewtonOptions::default());
        for _ in 0..steps {
            sys.step(integrator.as_mut(), h).unwrap();
        }
        let distance = |r: &[[f64; 2]]| {
            (0..3)
                .map(|c| (sys.positions()[0][c] - r[c][0]).abs().max((sys.velocities()[0][c] - r[c][1]).abs()))
                .fold(0.0, f64::max)
        };
        let right = distance(&recurrence(scheme, h, steps, 0.0));
        // The likeliest slips: the step's start time t₀, or its end for the midpoint rule.
        let wrong_shift = if scheme == Recurrence::Midpoint { 0.5 * h } else { -h };
        let wrong = distance(&recurrence(scheme, h, steps, wrong_shift));
        eprintln!("{name}: |integrator − recurrence| = {right:.2e}, with the force time off: {wrong:.2e}");
        assert!(right < 1e-12, "{name}: differs from its recurrence by {right:e}");
        assert!(wrong > 1e-6, "{name}: a wrong force time changes the result by only {wrong:e}");
    }
}

// ---------------------------------------------------------------------------------------------
// A particle in a gusting wind.

const WIND_MASS: f64 = 0.5;
const C1: f64 = 1.5;
const WIND_V0: [f64; 3] = [0.0, -1.0, 3.0];
const GUST: Gust<3> = Gust { amplitude: [0.0, 2.0, 0.5], frequency: 0.8, phase: 0.2 };

fn one_gust() -> Wind<3> {
    Wind { mean: [1.0, 0.0, -0.2], gusts: vec![GUST] }
}

/// One particle from the origin with velocity v₀ under drag −(c₁ + c₂|u|)·u, u = v − w(t).
fn particle_in_wind(quadratic: f64, wind: Wind<3>) -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle([0.0; 3], WIND_V0, WIND_MASS).unwrap();
    sys.add_force(Box::new(WindDrag::new(vec![0], C1, quadratic, wind))).unwrap();
    sys.set_energy_tracking(false);
    sys
}

/// Exact (x, v) of component `c` at t under linear drag (c₂ = 0) in [`one_gust`].
///
/// v' = −γ(v − w(t)), γ = c₁/m, w = w₀ + a·sin θ, θ = Ωt + φ:
/// v = w₀ + s(t) + C·e^{−γt} with s = aγ/(γ² + Ω²)·(γ sin θ − Ω cos θ), C = v₀ − w₀ − s(0);
/// x = w₀t + S(t) − S(0) + C(1 − e^{−γt})/γ with S = aγ/(γ² + Ω²)·(−(γ/Ω) cos θ − sin θ), S' = s.
fn wind_exact(c: usize, t: f64) -> (f64, f64) {
    let wind = one_gust();
    let (gamma, big_w) = (C1 / WIND_MASS, TAU * GUST.frequency);
    let k = GUST.amplitude[c] * gamma / (gamma * gamma + big_w * big_w);
    let s = |t: f64| {
        let th = big_w * t + GUST.phase;
        k * (gamma * th.sin() - big_w * th.cos())
    };
    let big_s = |t: f64| {
        let th = big_w * t + GUST.phase;
        k * (-gamma / big_w * th.cos() - th.sin())
    };
    let w0 = wind.mean[c];
    let cst = WIND_V0[c] - w0 - s(0.0);
    let decay = (-gamma * t).exp();
    let v = w0 + s(t) + cst * decay;
    let x = w0 * t + big_s(t) - big_s(0.0) + cst * (1.0 - decay) / gamma;
    (x, v)
}

/// Max error in x and v at T of a run of `integrator` at step `h` against `exact`.
fn wind_error(
    mut sys: ParticleSystem<3>,
    integrator: &mut dyn Integrator<3>,
    h: f64,
    t_end: f64,
    exact: &[(f64, f64)],
) -> f64 {
    sys.run_until(integrator, h, t_end, |_, _| {}).unwrap();
    (0..3)
        .map(|c| (sys.positions()[0][c] - exact[c].0).abs().max((sys.velocities()[0][c] - exact[c].1).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn linear_gusting_wind_drag_converges_at_each_schemes_order() {
    // γ = 3 /s, Ω = 1.6π ≈ 5 rad/s: at h ≤ 0.01 s, h·max(γ, Ω) ≤ 0.05, so the next-order term
    // shifts log₂ of an error ratio by ≲ 0.1: ±0.15 (as for the anchor).
    let t_end = 2.0;
    let exact: Vec<(f64, f64)> = (0..3).map(|c| wind_exact(c, t_end)).collect();
    let hs = [0.01, 0.005, 0.0025];
    for (name, make, order) in SCHEMES {
        let errors: Vec<f64> = hs
            .iter()
            .map(|&h| {
                let sys = particle_in_wind(0.0, one_gust());
                wind_error(sys, make(NewtonOptions::default()).as_mut(), h, t_end, &exact)
            })
            .collect();
        let orders = observed_orders(&errors);
        eprintln!("{name} (linear wind drag): errors {}, observed orders {orders:.3?}", sci(&errors));
        for p in &orders {
            assert!((p - order).abs() <= 0.15, "{name}: observed order {p:.3}, expected {order}");
        }
    }
}

#[test]
fn quadratic_gusting_wind_drag_converges_at_each_schemes_order() {
    // Nonlinear and time-dependent: D = −c₁I − c₂(|u|I + uuᵀ/|u|) moves with w(t). Reference:
    // RK4 at h = 2e-4 s; the drag rate (c₁ + 2c₂|u|)/m stays below ~15 /s, so hλ ≤ 3e-3 and its
    // error ~ (hλ)⁴ ≈ 1e-10 relative, far below the 1e-6 and more measured here. Newton runs
    // to tight tolerances so that its residual error does not blur the orders.
    let t_end = 2.0;
    let wind = one_gust().with_gust([0.4, 0.0, 0.0], 2.3, -1.0);
    let mut reference = particle_in_wind(0.7, wind.clone());
    reference.run_until(&mut Rk4::default(), 2e-4, t_end, |_, _| {}).unwrap();
    let exact: Vec<(f64, f64)> = (0..3).map(|c| (reference.positions()[0][c], reference.velocities()[0][c])).collect();
    // As for the linear wind; the drag rate is higher (up to ~15 /s), so h starts at 5e-3 s.
    let hs = [0.005, 0.0025, 0.00125];
    for (name, make, order) in SCHEMES {
        let errors: Vec<f64> = hs
            .iter()
            .map(|&h| wind_error(particle_in_wind(0.7, wind.clone()), make(tight()).as_mut(), h, t_end, &exact))
            .collect();
        let orders = observed_orders(&errors);
        eprintln!("{name} (quadratic wind drag): errors {}, observed orders {orders:.3?}", sci(&errors));
        for p in &orders {
            assert!((p - order).abs() <= 0.15, "{name}: observed order {p:.3}, expected {order}");
        }
    }
}

/// Wind drag whose Jacobian is evaluated `lag` seconds before the time it is asked for: the
/// bug the next test must catch, planted in the force instead of the integrator.
struct LaggedJacobian {
    drag: WindDrag<3>,
    lag: f64,
}

impl Force<3> for LaggedJacobian {
    fn name(&self) -> &str {
        "wind drag with a lagged Jacobian"
    }
    fn properties(&self) -> ForceProperties {
        self.drag.properties()
    }
    fn validate(&self, n: usize) -> Result<(), ForceError> {
        self.drag.validate(n)
    }
    fn add_force(&self, ctx: &EvalContext<'_, 3>, f: &mut [[f64; 3]]) {
        self.drag.add_force(ctx, f)
    }
    fn declare_jacobian(&self, blocks: &mut BlockDeclarer) {
        self.drag.declare_jacobian(blocks)
    }
    fn add_jacobian(&self, ctx: &EvalContext<'_, 3>, jac: &mut JacobianWriter<'_, 3>) {
        self.drag.add_jacobian(&EvalContext { t: ctx.t - self.lag, ..*ctx }, jac)
    }
}

/// Newton's order estimates log(r_{k+1}/r_k)/log(r_k/r_{k−1}) over the second step of `h` (the
/// first BDF2 step is backward Euler), from the first full Newton step on (r₀ → r₁ is the global
/// phase) and down to round-off; and the residuals.
fn newton_orders(make: MakeIntegrator, force: Box<dyn Force<3>>, h: f64) -> (Vec<f64>, Vec<f64>) {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle([0.0; 3], WIND_V0, WIND_MASS).unwrap();
    sys.add_force(force).unwrap();
    let mut integrator = make(tight().line_search(false));
    sys.step(integrator.as_mut(), h).unwrap();
    let stats = sys.step(integrator.as_mut(), h).unwrap();
    let r = stats.residuals.as_slice().to_vec();
    let live: Vec<f64> = r.iter().skip(1).copied().filter(|&x| x > 1e-12 * r[0]).collect();
    (live.windows(3).map(|w| (w[2] / w[1]).ln() / (w[1] / w[0]).ln()).collect(), r)
}

#[test]
fn newton_converges_quadratically_with_a_time_dependent_jacobian() {
    // A large step (h = 0.1 s) through a fast, strong gust: w changes by several m/s within the
    // step, so D evaluated at another time than the residual's would be off by O(c₂·Δ|u|) and
    // Newton would converge only linearly. With the exact Jacobian at the scheme's time the
    // residuals fall quadratically.
    let h = 0.1;
    let wind = Wind::steady([1.0, 0.0, 0.0]).with_gust([0.0, 4.0, 2.0], 3.0, 0.0);
    let drag = || WindDrag::new(vec![0], C1, 2.0, wind.clone());
    for (name, make, _) in SCHEMES {
        let (orders, r) = newton_orders(make, Box::new(drag()), h);
        eprintln!("{name}: residuals {}, order estimates {orders:.3?}", sci(&r));
        assert!(!orders.is_empty(), "{name}: too few iterations above round-off to see the rate: {r:?}");
        // 2 in the limit; 1.6 leaves room for the pre-asymptotic iterations (as in
        // implicit_convergence.rs); linear convergence gives ≈ 1.
        assert!(orders.iter().all(|&p| p > 1.6), "{name}: order estimates {orders:?}");
        // The planted bug (the Jacobian one step late) is visible at this h.
        let (lagged, r) = newton_orders(make, Box::new(LaggedJacobian { drag: drag(), lag: h }), h);
        eprintln!("{name} with the Jacobian lagged by h: residuals {}, order estimates {lagged:.3?}", sci(&r));
        assert!(lagged.iter().any(|&p| p < 1.3), "{name}: lagged Jacobian still gives orders {lagged:?}");
    }
}
