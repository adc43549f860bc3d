//! A fixed step of h = 0.01 s at t = 1e13 s that needed 4 halvings looped forever: its
//! sub-steps of 6e-4 s are below half an ulp of t (2e-3 s), so each accepted sub-step left t
//! where it was. And with `max_halvings` = usize::MAX, a failure no smaller step repairs (a
//! NaN Jacobian with the residual tolerances at 0) halved down to h = 0 and on without end.
//! Root cause: `fixed_step` halved and stepped without checking that t moves. A halving whose
//! half step is lost in t's rounding now ends the step with `StepError::HalvingLimit` (the last
//! failure inside), the state as before. Each case counts its force evaluations and panics past
//! a bound, so a regression fails instead of hanging.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use stiff::assembly::JacobianWriter;
use stiff::force::{ForceProperties, UserForce};
use stiff::integrator::StepError;
use stiff::prelude::*;

/// Most force evaluations a case may make (a loop without end would make more).
const BOUND: usize = 100_000;

/// A tether of particle 1 (5 N/m) that counts its evaluations and panics past [`BOUND`]; its
/// Jacobian is NaN when `nan_jacobian`.
fn tether(count: Arc<AtomicUsize>, nan_jacobian: bool) -> UserForce<2> {
    UserForce::<2>::new("counting tether", move |ctx, f| {
        assert!(count.fetch_add(1, Ordering::Relaxed) < BOUND, "the step does not end");
        for (fr, xr) in f[1].iter_mut().zip(&ctx.x[1]) {
            *fr -= 5.0 * xr;
        }
    })
    .with_properties(ForceProperties { symmetric_jacobian: true, ..Default::default() })
    .with_potential(|ctx| 2.5 * (ctx.x[1][0].powi(2) + ctx.x[1][1].powi(2)))
    .with_jacobian(vec![(1, 1)], move |_ctx, jac: &mut JacobianWriter<'_, 2>| {
        let k = if nan_jacobian { f64::NAN } else { -5.0 };
        jac.add_stiffness(0, &[[k, 0.0], [0.0, k]]);
    })
}

/// Pinned top, 4 particles of 0.05 kg on 1e6 N/m springs moving sideways at 1 m/s, the tether.
fn chain(count: Arc<AtomicUsize>, nan_jacobian: bool, t: f64) -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    sys.add_pinned([0.0; 2]).unwrap();
    let mut springs = HookeanSprings::new();
    for i in 1..=4 {
        sys.add_particle([0.1 * i as f64, 0.0], [0.0, 1.0], 0.05).unwrap();
        springs.add(HookeanSpring { i: i - 1, j: i, stiffness: 1e6, rest_length: 0.1, damping: 0.0 });
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(tether(count, nan_jacobian))).unwrap();
    // The first step of a system resets its integrator: take it, then set the time.
    sys.step(&mut ForwardEuler::default(), 1e-300).unwrap();
    sys.state_mut().t = t;
    sys
}

fn expect_halving_limit(sys: &mut ParticleSystem<2>, options: NewtonOptions, h: f64) -> StepError {
    let before = sys.state().clone();
    match sys.step(&mut BackwardEuler::new(options), h) {
        Err(StepError::HalvingLimit { t, last, .. }) => {
            assert_eq!(t, before.t);
            assert_eq!(sys.state(), &before);
            *last
        }
        other => panic!("expected HalvingLimit, got {other:?}"),
    }
}

#[test]
fn sub_steps_below_the_rounding_of_t_end_the_step() {
    let one_iteration = NewtonOptions::default().max_iterations(1).line_search(false);
    let last = expect_halving_limit(&mut chain(Arc::default(), false, 1e13), one_iteration, 0.01);
    assert!(matches!(last, StepError::NewtonNotConverged { .. }), "{last:?}");
    // At t = 0 the same step halves to its end.
    let mut sys = chain(Arc::default(), false, 0.0);
    let stats = sys.step(&mut BackwardEuler::new(one_iteration), 0.01).unwrap();
    assert!(stats.step_halvings > 0 && sys.time() == 0.01, "{stats}");
}

#[test]
fn unlimited_halvings_of_a_failure_no_step_repairs_end() {
    let unlimited = NewtonOptions::default().max_halvings(usize::MAX).residual_rtol(0.0).residual_atol(0.0);
    let last = expect_halving_limit(&mut chain(Arc::default(), true, 1.0), unlimited, 0.01);
    assert!(matches!(last, StepError::LinearSolve(_)), "{last:?}");
}
