//! A Newton solve that cannot converge: the error, the untouched state, the adaptive retry.

mod common;

use common::swinging_chain;
use stiff::prelude::*;

/// At most one Newton iteration, no line search, no retry: a 2-second step of a stiff swinging chain
/// (hω ≈ 400) is far outside Newton's one-step reach.
fn impossible() -> NewtonOptions {
    NewtonOptions::default().max_iterations(1).line_search(false).adaptive_halving(false)
}

#[test]
fn impossible_solve_returns_the_error_and_leaves_the_state_unchanged() {
    let mut sys = swinging_chain(4, 1e4, 0.1, 0.25, 0.01);
    let mut warmup = BackwardEuler::default();
    sys.step(&mut warmup, 0.01).unwrap();
    let before = sys.state().clone();
    let energy_before = sys.energy();
    for integrator in [
        &mut BackwardEuler::new(impossible()) as &mut dyn Integrator<2>,
        &mut ImplicitMidpoint::new(impossible()),
        &mut Bdf2::new(impossible()),
    ] {
        let err = sys.step(integrator, 2.0).unwrap_err();
        println!("{}: {err}", integrator.name());
        match err {
            StepError::NewtonNotConverged { iterations, residual, tolerance, t } => {
                assert_eq!(iterations, 1);
                assert!(residual > tolerance, "{residual} <= {tolerance}");
                assert_eq!(t, before.t);
            }
            other => panic!("expected NewtonNotConverged, got {other:?}"),
        }
        assert_eq!(sys.state(), &before, "{} changed the state", integrator.name());
        assert_eq!(sys.energy(), energy_before);
    }
}

#[test]
fn bdf2_history_survives_a_failed_step() {
    // Two runs of BDF2 with h = 5 ms; one is interrupted by a failed step in between. The
    // failed step must not advance the two-step history: the runs stay bit-for-bit equal.
    let run = |interrupt: bool| {
        let mut sys = swinging_chain(3, 1e3, 0.1, 0.25, 0.0);
        let mut bdf2 = Bdf2::default();
        for i in 0..20 {
            if interrupt && i == 10 {
                bdf2.set_options(impossible());
                assert!(sys.step(&mut bdf2, 2.0).is_err());
                bdf2.set_options(NewtonOptions::default());
            }
            sys.step(&mut bdf2, 0.005).unwrap();
        }
        sys.state().clone()
    };
    assert_eq!(run(false), run(true));
}

#[test]
fn adaptive_halving_reaches_the_end_time() {
    // The same 2-second steps; Newton may now take a few iterations per (sub-)step, and the
    // adaptive mode halves until they suffice.
    let mut sys = swinging_chain(4, 1e4, 0.1, 0.25, 0.01);
    let options = impossible().adaptive_halving(true).max_iterations(4);
    let mut be = BackwardEuler::new(options);
    let stats = sys.run_until(&mut be, 2.0, 4.0, |_, _| {}).unwrap();
    println!(
        "adaptive: {} steps, {} halvings, {} Newton iterations, t = {}",
        stats.steps,
        stats.step_halvings,
        stats.newton_iterations,
        sys.time()
    );
    assert_eq!(sys.time(), 4.0);
    assert_eq!(stats.steps, 2);
    assert!(stats.step_halvings > 0);
    assert!(sys.positions().iter().all(|p| p.iter().all(|c| c.is_finite())));

    // Too few halvings allowed: the step fails with the halving limit and the state is kept.
    let mut sys = swinging_chain(4, 1e4, 0.1, 0.25, 0.01);
    let before = sys.state().clone();
    let mut be = BackwardEuler::new(impossible().adaptive_halving(true).max_halvings(2));
    match sys.step(&mut be, 2.0).unwrap_err() {
        StepError::HalvingLimit { halvings, h, last, .. } => {
            assert_eq!(halvings, 2);
            assert_eq!(h, 0.5);
            assert!(matches!(*last, StepError::NewtonNotConverged { .. }));
        }
        other => panic!("expected HalvingLimit, got {other:?}"),
    }
    assert_eq!(sys.state(), &before);
}
