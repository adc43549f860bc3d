//! The variable-order BDF/NDF (`vbdf`): each fixed order 1…5 converges at its order on a
//! nonlinear damped chain, the variable-order run's error follows the tolerance and climbs to
//! high orders, and factorizations are kept across steps (CVODE's rules) — far fewer than
//! steps on the suite's damped chain.

mod common;

use common::{pendulum_chain, tight};
use stiff::analysis::fit_power_law;
use stiff::bench::find_case;
use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::integrator::implicit::{BdfFamily, VariableBdf};
use stiff::prelude::*;

const T: f64 = 1.0;

/// The damped pendulum chain of the implicit tests: 3 free particles of 0.2 kg on 0.4 m
/// springs of 60 N/m with damping 0.5 N·s/m, gravity, released at 40°.
fn chain() -> ParticleSystem<2> {
    let mut sys = pendulum_chain::<2>(3, 0.2, 60.0, 0.4, 0.5);
    sys.set_energy_tracking(false);
    sys
}

/// Flat positions and velocities of the chain at each of `times` (ascending), from DOP853 at
/// rtol = atol = 1e-12 stepping exactly onto each time (error ~1e-11, far below those measured).
fn reference_at(times: &[f64]) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut sys = chain();
    let o = AdaptiveOptions::with_tolerances(1e-12, 1e-12);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Dop853, &o), o).unwrap();
    times
        .iter()
        .map(|&t| {
            if t > sys.time() {
                s.run_until(&mut sys, t, |_, _| {}).unwrap();
            }
            (sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec())
        })
        .collect()
}

fn max_error(a: &[[f64; 2]], b: &[f64]) -> f64 {
    a.iter().enumerate().map(|(p, x)| (x[0] - b[2 * p]).hypot(x[1] - b[2 * p + 1])).fold(0.0, f64::max)
}

/// The error at T of fixed-order, fixed-step BDF of order q with n steps, started at t = q·h
/// from the exact values at 0, h, …, q·h (so that no starting error hides the order).
fn fixed_order_error(q: usize, n: usize) -> f64 {
    let h = T / n as f64;
    let times: Vec<f64> = (0..=q).map(|i| i as f64 * h).chain([T]).collect();
    let exact = reference_at(&times);
    let mut sys = chain();
    // The first step of a system resets its integrator (the topology is new to it): take it
    // with a throwaway scheme, so that the seeded history survives, then set the exact state.
    sys.step(&mut ForwardEuler::default(), 1e-300).unwrap();
    {
        let (x, v) = &exact[q];
        let st = sys.state_mut();
        st.t = q as f64 * h;
        let (xs, vs) = st.split_mut();
        xs.copy_from_slice(x);
        vs.copy_from_slice(v);
    }
    // Free DOFs: particle 0 is pinned, the others follow in order.
    let past: Vec<(Vec<f64>, Vec<f64>)> =
        (0..q).rev().map(|i| (exact[i].0[2..].to_vec(), exact[i].1[2..].to_vec())).collect();
    let past_refs: Vec<(&[f64], &[f64])> = past.iter().map(|(x, v)| (&x[..], &v[..])).collect();
    let mut bdf = VariableBdf::new(BdfFamily::Bdf, tight()).with_orders(q, q);
    let (model, state) = sys.parts_mut();
    bdf.seed_history(model, state, h, &past_refs);
    for _ in q..n {
        sys.step(&mut bdf, h).unwrap();
        assert_eq!(bdf.current_order(), q);
    }
    assert!((sys.time() - T).abs() < 1e-12);
    max_error(sys.positions(), &exact[q + 1].0)
}

#[test]
fn each_fixed_order_converges_at_its_order() {
    // h = 1/80 … 1/320 (h·ω ≤ 0.4 for the chain's fastest mode, inside every order's
    // stability region); errors from ~1e-3 (order 1) down to ~1e-10 (order 5).
    for q in 1..=5 {
        let points: Vec<(f64, f64)> = [80, 160, 320].iter().map(|&n| (T / n as f64, fixed_order_error(q, n))).collect();
        let order = fit_power_law(&points).unwrap().exponent;
        eprintln!("BDF{q}: errors {points:?}, order {order:.2}");
        assert!((order - q as f64).abs() <= 0.3, "BDF{q}: measured order {order:.2}");
    }
}

#[test]
fn variable_order_error_follows_the_tolerance_and_climbs_to_high_orders() {
    let tols = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];
    let exact = reference_at(&[T]);
    let mut points = Vec::new();
    for &tol in &tols {
        let mut sys = chain();
        let o = AdaptiveOptions::with_tolerances(tol, tol);
        let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Vbdf, &o), o).unwrap();
        let mut highest = 0;
        while sys.time() < T {
            s.step(&mut sys, T).unwrap();
            highest = highest.max(s.scheme().info().order);
        }
        let e = max_error(sys.positions(), &exact[0].0);
        let st = s.stats();
        eprintln!(
            "vbdf tol {tol:.0e}: error {e:.3e}, {} accepted, {} rejected, highest order {highest}, {} factorizations",
            st.accepted,
            st.rejected,
            st.factorizations()
        );
        if tol <= 1e-6 {
            assert!(highest >= 4, "tol {tol:e}: the order only reached {highest}");
        }
        points.push((tol, e));
    }
    // A local-error controller of order q + 1 with a propagated order q gives error ∝ tol^(q/(q+1)):
    // 0.5 at order 1 … 0.83 at order 5; the variable-order run mixes them.
    let slope = fit_power_law(&points).unwrap().exponent;
    eprintln!("vbdf: error ∝ tol^{slope:.2}");
    assert!((0.5..=1.1).contains(&slope), "error ∝ tol^{slope:.2}");
}

#[test]
fn factorizations_are_kept_across_steps_on_the_damped_chain() {
    // The suite's chain: 100 particles, k = 1e4 N/m, along-spring damping ζ = 0.1.
    let case = find_case("chain-100-damped").unwrap();
    let mut sys = case.scene.build().unwrap();
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(1e-5, 1e-5);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Vbdf, &o), o).unwrap();
    s.run_until(&mut sys, case.horizon, |_, _| {}).unwrap();
    let st = *s.stats();
    let per_step = st.work.newton_iterations as f64 / st.attempts() as f64;
    eprintln!(
        "vbdf on chain-100-damped: {} accepted, {} rejected, {} Newton failures, {} factorizations, \
         {} reuses, {per_step:.2} Newton iterations per attempt",
        st.accepted,
        st.rejected,
        st.newton_failures,
        st.factorizations(),
        st.factorization_reuses()
    );
    // CVODE's rules keep a factorization for up to 20 steps while c = h/α_q moves by ≤ 30 %.
    assert!(st.factorizations() * 8 < st.accepted, "{} factorizations for {} steps", st.factorizations(), st.accepted);
    assert!(per_step < 2.0, "{per_step} Newton iterations per attempt");
    // CVODE's carried-rate test ends most solves after one update without a residual at it:
    // about one force evaluation per attempt (two, a residual at the guess and one at the
    // update, without it: 1 788 steps, 5 023 evaluations at 1e-5 before).
    let evals = st.force_evaluations() as f64 / st.attempts() as f64;
    eprintln!("{} predicted convergences, {evals:.2} force evaluations per attempt", st.work.predicted_convergences);
    assert!(st.work.predicted_convergences * 10 > st.accepted * 7, "{} predicted", st.work.predicted_convergences);
    assert!(evals < 1.5, "{evals:.2} force evaluations per attempt");
}

#[test]
fn the_carried_rate_test_saves_residuals_without_moving_the_result() {
    // On the pendulum chain at rtol = atol = 1e-7: with and without CVODE's carried-rate test
    // the runs reach T within the same error of the reference (each well inside the error the
    // tolerance allows, ~1e-6 here), and with it Newton evaluates fewer residuals.
    let exact = reference_at(&[T]);
    let run = |predicted: bool| {
        let mut sys = chain();
        let o = AdaptiveOptions::with_tolerances(1e-7, 1e-7);
        let scheme = VariableBdf::ndf().with_predicted_convergence(predicted);
        let mut s = AdaptiveStepper::new(Box::new(scheme), o).unwrap();
        let st = s.run_until(&mut sys, T, |_, _| {}).unwrap();
        (max_error(sys.positions(), &exact[0].0), st)
    };
    let (e_on, on) = run(true);
    let (e_off, off) = run(false);
    eprintln!(
        "carried rate: error {e_on:.3e}, {} steps, {} evaluations, {} predicted; \
         measured: error {e_off:.3e}, {} steps, {} evaluations",
        on.accepted,
        on.force_evaluations(),
        on.work.predicted_convergences,
        off.accepted,
        off.force_evaluations()
    );
    assert_eq!(off.work.predicted_convergences, 0);
    assert!(
        on.work.predicted_convergences * 2 > on.accepted,
        "{} predicted of {}",
        on.work.predicted_convergences,
        on.accepted
    );
    assert!(
        on.force_evaluations() * 4 < off.force_evaluations() * 3,
        "{} vs {}",
        on.force_evaluations(),
        off.force_evaluations()
    );
    assert!(e_on < 3.0 * e_off.max(1e-7), "error {e_on:e} with the carried rate, {e_off:e} without");
}

#[test]
fn a_linear_scene_keeps_one_factorization_while_the_step_stays() {
    // The oscillator bank (linear, 16 frequencies up to 1000 rad/s): the step settles, and
    // with it c; a factorization serves many steps.
    let case = find_case("oscillator-bank").unwrap();
    let mut sys = case.scene.build().unwrap();
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(1e-6, 1e-6);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Vbdf, &o), o).unwrap();
    s.run_until(&mut sys, case.horizon, |_, _| {}).unwrap();
    let st = *s.stats();
    eprintln!("vbdf on the bank: {} accepted, {} factorizations", st.accepted, st.factorizations());
    assert!(st.factorizations() * 10 < st.accepted, "{st:?}");
}
