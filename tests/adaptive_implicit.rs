//! Error-controlled implicit schemes on particle systems: global error against the tolerance
//! on a nonlinear damped spring scene, a stiffness jump that forces rejections, one
//! factorization for all ESDIRK stages (and across steps), a tolerance below round-off, and
//! Newton failures handled as rejections.

mod common;

use common::pendulum_chain;
use stiff::analysis::fit_power_law;
use stiff::assembly::JacobianWriter;
use stiff::bench::case_scene::damped_oscillator;
use stiff::driver::AdaptiveStepper;
use stiff::force::{ForceProperties, UserForce};
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveError, AdaptiveOptions};
use stiff::integrator::implicit::{Esdirk, NewtonOptions};
use stiff::integrator::Scheme;
use stiff::prelude::*;

const T: f64 = 1.0;

/// A damped pendulum chain: 3 free particles of 0.2 kg on 0.4 m springs of 60 N/m with
/// along-spring damping 0.5 N·s/m, under gravity, released at 40°. Nonlinear (rest lengths,
/// rotation) and damped.
fn chain() -> ParticleSystem<2> {
    let mut sys = pendulum_chain::<2>(3, 0.2, 60.0, 0.4, 0.5);
    sys.set_energy_tracking(false);
    sys
}

fn stepper(scheme: Box<dyn Scheme<2>>, options: AdaptiveOptions) -> AdaptiveStepper<2> {
    AdaptiveStepper::new(scheme, options).unwrap()
}

fn max_position_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()).fold(0.0, f64::max)
}

/// Positions at T from DOP853 at rtol = atol = 1e-12 (its error is ~1e-11 m, far below the
/// errors measured here).
fn reference() -> Vec<[f64; 2]> {
    let mut sys = chain();
    let o = AdaptiveOptions::with_tolerances(1e-12, 1e-12);
    stepper(embedded_scheme(IntegratorKind::Dop853, &o), o).run_until(&mut sys, T, |_, _| {}).unwrap();
    sys.positions().to_vec()
}

/// Log-log slopes of the error at T over `tols` (rtol = atol): against the tolerance, and
/// against the number of accepted steps (the work).
fn error_slopes(kind: IntegratorKind, tols: &[f64], reference: &[[f64; 2]]) -> (f64, f64) {
    let runs: Vec<(f64, f64, f64)> = tols
        .iter()
        .map(|&tol| {
            let mut sys = chain();
            let o = AdaptiveOptions::with_tolerances(tol, tol);
            let mut s = stepper(embedded_scheme(kind, &o), o);
            s.run_until(&mut sys, T, |_, _| {}).unwrap();
            let e = max_position_error(sys.positions(), reference);
            let st = s.stats();
            eprintln!(
                "{kind}: tol {tol:.0e}: error {e:.3e}, {} accepted, {} rejected, {} Newton failures, {} factorizations, {} reuses",
                st.accepted,
                st.rejected,
                st.newton_failures,
                st.factorizations(),
                st.factorization_reuses()
            );
            (tol, st.accepted as f64, e)
        })
        .collect();
    let slope = |pts: Vec<(f64, f64)>| fit_power_law(&pts).unwrap().exponent;
    (slope(runs.iter().map(|r| (r.0, r.2)).collect()), slope(runs.iter().map(|r| (r.1, r.2)).collect()))
}

#[test]
fn global_error_follows_the_tolerance_at_each_schemes_order() {
    let reference = reference();
    // Two readings of "the method's order p" from the same runs:
    // - against the tolerance: without local extrapolation the step is h ∝ tol^(1/k) for an
    //   estimate of order k and the global error ∝ h^p ∝ tol^(p/k); ESDIRK3 propagates its
    //   higher-order solution (p = k = 3);
    // - against the work: N accepted steps over [0, T] have a mean step ∝ 1/N, so the global
    //   error ∝ N^(−p) whatever the controller does, as long as the step-size profile keeps its
    //   shape across tolerances (a fixed fraction of the steps in each part of the run).
    // ±0.3 on both is the bound.
    let cases: [(IntegratorKind, f64, f64, &[f64]); 5] = [
        (IntegratorKind::BackwardEuler, 1.0 / 2.0, 1.0, &[1e-3, 1e-4, 1e-5, 1e-6]),
        (IntegratorKind::Bdf2, 2.0 / 3.0, 2.0, &[1e-3, 1e-4, 1e-5, 1e-6, 1e-7]),
        (IntegratorKind::ImplicitMidpoint, 2.0 / 3.0, 2.0, &[1e-3, 1e-4, 1e-5, 1e-6, 1e-7]),
        (IntegratorKind::TrBdf2, 2.0 / 3.0, 2.0, &[1e-3, 1e-4, 1e-5, 1e-6, 1e-7]),
        (IntegratorKind::Esdirk3, 1.0, 3.0, &[1e-3, 1e-4, 1e-5, 1e-6, 1e-7]),
    ];
    for (kind, expected, order, tols) in cases {
        let (slope, work_slope) = error_slopes(kind, tols, &reference);
        eprintln!(
            "{kind}: error ∝ tol^{slope:.3} (expected {expected:.3}), error ∝ steps^{work_slope:.3} (expected {:.0})",
            -order
        );
        assert!((slope - expected).abs() <= 0.3, "{kind}: error ∝ tol^{slope:.3}, expected {expected:.3}");
        assert!(
            (work_slope + order).abs() <= 0.3,
            "{kind}: error ∝ steps^{work_slope:.3}, expected order {order} (slope {})",
            -order
        );
    }
}

/// Unit mass on a spring to the origin whose stiffness jumps from K1 to K1·10⁴ at t = 0.5, with
/// linear damping C (a time-dependent user force with its exact Jacobian); motion along x.
const K1: f64 = 9.0;
const JUMP: f64 = 1e4;
const C: f64 = 0.4;

fn stiffness(t: f64) -> f64 {
    if t < 0.5 {
        K1
    } else {
        K1 * JUMP
    }
}

fn jump_scene() -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
    let force = UserForce::<2>::new("jumping spring", |ctx, f| {
        let k = stiffness(ctx.t);
        for ((fr, x), v) in f[0].iter_mut().zip(ctx.x[0]).zip(ctx.v[0]) {
            *fr -= k * x + C * v;
        }
    })
    .with_properties(ForceProperties {
        velocity_dependent: true,
        time_dependent: true,
        symmetric_jacobian: true,
        ..Default::default()
    })
    .with_jacobian(vec![(0, 0)], |ctx, jac: &mut JacobianWriter<'_, 2>| {
        let k = stiffness(ctx.t);
        jac.add_stiffness(0, &[[-k, 0.0], [0.0, -k]]);
        jac.add_damping(0, &[[-C, 0.0], [0.0, -C]]);
    });
    sys.add_force(Box::new(force)).unwrap();
    sys.set_energy_tracking(false);
    sys
}

/// The exact state at the jump: the damped oscillator with ω₁ = 3 from (1, 0).
fn at_jump() -> (f64, f64) {
    damped_oscillator(K1.sqrt(), C, 1.0, 0.0, 0.5)
}

/// Exact x(t) for t ≥ 0.5: the damped oscillator with ω₂ = 300 from the state at the jump.
fn jump_exact(t: f64) -> f64 {
    let (xm, vm) = at_jump();
    damped_oscillator((K1 * JUMP).sqrt(), C, xm, vm, t - 0.5).0
}

/// Error at T of the same scheme and tolerance started at the jump from the exact state: the
/// smooth problem of the same difficulty after the jump.
fn smooth_error(kind: IntegratorKind, o: &AdaptiveOptions) -> f64 {
    let mut sys = jump_scene();
    let (xm, vm) = at_jump();
    let st = sys.state_mut();
    st.t = 0.5;
    st.positions_mut()[0] = [xm, 0.0];
    st.velocities_mut()[0] = [vm, 0.0];
    stepper(embedded_scheme(kind, o), *o).run_until(&mut sys, T, |_, _| {}).unwrap();
    (sys.positions()[0][0] - jump_exact(T)).abs()
}

#[test]
fn a_stiffness_jump_forces_rejections_and_smaller_steps_and_the_run_stays_accurate() {
    // The requested accuracy: the error of the same scheme and tolerance on the smooth problem
    // after the jump (started there from the exact state); the discontinuity may cost
    // rejections, not accuracy. Factor 2 and + tol: the part of the error made before the jump.
    let runs = [
        (IntegratorKind::BackwardEuler, 1e-5),
        (IntegratorKind::Bdf2, 1e-6),
        (IntegratorKind::TrBdf2, 1e-6),
        (IntegratorKind::Esdirk3, 1e-6),
        (IntegratorKind::Dopri5, 1e-6),
    ];
    for (kind, tol) in runs {
        let mut sys = jump_scene();
        let o = AdaptiveOptions::with_tolerances(tol, tol);
        let mut s = stepper(embedded_scheme(kind, &o), o);
        // Steps ending in [0.1, 0.5) and in [0.6, 1]: away from the start and from the jump.
        let (mut before, mut after) = (0usize, 0usize);
        s.run_until(&mut sys, T, |sys, _| {
            let t = sys.time();
            if (0.1..0.5).contains(&t) {
                before += 1;
            } else if t >= 0.6 {
                after += 1;
            }
        })
        .unwrap();
        let (mean_before, mean_after) = (0.4 / before as f64, 0.4 / after as f64);
        let st = *s.stats();
        let error = (sys.positions()[0][0] - jump_exact(T)).abs();
        let allowed = 2.0 * smooth_error(kind, &o) + tol;
        eprintln!(
            "{kind}: tol {tol:.0e}: error {error:.3e} (allowed {allowed:.3e}), {} accepted, {} rejected, \
             {} Newton failures; mean step before the jump {mean_before:.3e}, after {mean_after:.3e}",
            st.accepted, st.rejected, st.newton_failures
        );
        assert!((sys.time() - T).abs() < 1e-12, "{kind}: stopped at {}", sys.time());
        assert!(st.rejected + st.newton_failures >= 1, "{kind}: the jump must reject a step");
        // ω grows 100×: the same accuracy needs steps ≥ 10× smaller after the jump.
        assert!(mean_after < 0.1 * mean_before, "{kind}: mean step {mean_after:.3e} after vs {mean_before:.3e} before");
        assert!(error <= allowed, "{kind}: error {error:.3e} > {allowed:.3e}");
    }
}

#[test]
fn esdirk_stages_share_one_factorization_and_steps_keep_it_while_h_changes_little() {
    for tableau in ["tr-bdf2", "esdirk3"] {
        let kind: IntegratorKind = tableau.parse().unwrap();
        let o = AdaptiveOptions::with_tolerances(1e-5, 1e-5);
        // One step: the first implicit stage factorizes, every later Newton iteration of every
        // stage reuses it (a later stage may also converge at its extrapolated guess, with no
        // iteration at all).
        let mut sys = chain();
        let mut s = stepper(embedded_scheme(kind, &o), o);
        s.step(&mut sys, T).unwrap();
        let st = *s.stats();
        eprintln!(
            "{tableau}: first step: {} factorizations, {} reuses, {} Newton iterations",
            st.factorizations(),
            st.factorization_reuses(),
            st.work.newton_iterations
        );
        assert_eq!(st.factorizations(), st.attempts(), "{tableau}: one factorization per attempt");
        assert_eq!(st.factorizations() + st.factorization_reuses(), st.work.newton_iterations);
        // A whole run: far fewer factorizations than steps (kept while |h/h₀ − 1| ≤ 0.3 and
        // Newton contracts).
        s.run_until(&mut sys, T, |_, _| {}).unwrap();
        let st = *s.stats();
        eprintln!(
            "{tableau}: run: {} accepted, {} factorizations, {} reuses",
            st.accepted,
            st.factorizations(),
            st.factorization_reuses()
        );
        assert!(st.factorizations() * 4 < st.accepted, "{tableau}: {st:?}");
        assert!(st.factorization_reuses() > st.accepted, "{tableau}: stages share factorizations: {st:?}");
    }
}

#[test]
fn tolerance_below_roundoff_ends_with_the_minimum_step_and_the_last_accepted_state() {
    let mut sys = chain();
    let o = AdaptiveOptions::with_tolerances(1e-4, 1e-4);
    stepper(embedded_scheme(IntegratorKind::TrBdf2, &o), o).run_until(&mut sys, 0.3, |_, _| {}).unwrap();
    let before = sys.state().clone();
    let o = AdaptiveOptions::with_tolerances(1e-16, 1e-16);
    let mut s = stepper(Box::new(Esdirk::tr_bdf2(NewtonOptions::default())), o);
    let err = s.run_until(&mut sys, T, |_, _| {}).unwrap_err();
    let message = err.to_string();
    match err {
        AdaptiveError::StepTooSmall { t, h_min, .. } => {
            assert_eq!(t, before.t);
            assert_eq!(h_min, o.min_step);
            assert!(message.contains("h_min = 1.000e-12"), "{message}");
        }
        e => panic!("expected StepTooSmall, got {e}"),
    }
    assert_eq!(sys.state(), &before);
    assert_eq!(s.stats().accepted, 0);
    assert!(s.stats().attempts() <= 3, "{:?}", s.stats());
}

#[test]
fn newton_failures_are_rejections_and_the_run_recovers() {
    // A stiff anchor spring without a Jacobian: Newton iterates with A = M, a fixed-point
    // iteration that diverges once h²k/m > 1, i.e. h > 0.01 s here.
    let mut sys = ParticleSystem::<2>::new();
    sys.add_particle([0.1, 0.0], [0.0; 2], 1.0).unwrap();
    let spring = UserForce::<2>::new("spring without Jacobian", |ctx, f| {
        for (fr, x) in f[0].iter_mut().zip(ctx.x[0]) {
            *fr -= 1e4 * x;
        }
    })
    .with_properties(ForceProperties { linear: true, symmetric_jacobian: true, ..Default::default() });
    sys.add_force(Box::new(spring)).unwrap();
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(1e-3, 1e-3).initial_step(Some(0.1));
    let mut s = stepper(embedded_scheme(IntegratorKind::BackwardEuler, &o), o);
    s.run_until(&mut sys, 0.05, |_, _| {}).unwrap();
    let st = s.stats();
    eprintln!("{st:?}");
    assert!(st.newton_failures >= 1, "{st:?}");
    assert!((sys.time() - 0.05).abs() < 1e-12);
    assert!(st.largest_step < 0.01, "converged steps satisfy h²k/m < 1");
}

#[test]
fn esdirk_stage_guesses_keep_newton_short() {
    // Newton starts each stage from the previous stages' extrapolated accelerations: measured
    // 1.18 (TR-BDF2) and 1.36 (ESDIRK3) iterations per implicit stage here, against 2.01 and
    // 2.53 when each stage starts from the previous stage's velocity. The bounds sit between.
    for (tableau, implicit_stages, bound) in [("tr-bdf2", 2.0, 1.6), ("esdirk3", 3.0, 1.9)] {
        let kind: IntegratorKind = tableau.parse().unwrap();
        let o = AdaptiveOptions::with_tolerances(1e-7, 1e-7);
        let mut sys = chain();
        let mut s = stepper(embedded_scheme(kind, &o), o);
        s.run_until(&mut sys, T, |_, _| {}).unwrap();
        let st = s.stats();
        let per_stage = st.work.newton_iterations as f64 / (st.attempts() as f64 * implicit_stages);
        eprintln!("{tableau}: {per_stage:.2} Newton iterations per implicit stage ({} attempts)", st.attempts());
        assert!(per_stage <= bound, "{tableau}: {per_stage:.2} Newton iterations per stage");
    }
}
