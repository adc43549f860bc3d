//! The budgeted mode with a budget of 0 iterations and `budget_extensions` = N: a step the
//! energy guard refused was "continued" N times, each continuation 0 iterations from the same
//! iterate and each refused again by the same check — N checks for nothing, so
//! `budget_extensions(usize::MAX)` never returned. Root cause: `NewtonSolver::resume_step`
//! resumed a solve that could not move. A budget of 0 now has nothing to continue: the step is
//! refused after its one check, whatever N. Counted here by the potential evaluations (each
//! check evaluates U twice), so a regression shows as a count, not as a hang.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use stiff::force::{ForceProperties, UserForce};
use stiff::integrator::implicit::QuasiNewtonSettings;
use stiff::integrator::StepError;
use stiff::prelude::*;

/// A chain of k = 1e15 springs moving sideways (the guess x₀ + h·v₀ stretches them: the guard
/// refuses it) and a weak tether of particle 1 whose potential counts its evaluations.
fn chain(count: Arc<AtomicUsize>) -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    sys.add_pinned([0.0; 2]).unwrap();
    let mut springs = HookeanSprings::new();
    for i in 1..=4 {
        sys.add_particle([0.1 * i as f64, 0.0], [0.0, 0.1 * i as f64], 0.05).unwrap();
        springs.add(HookeanSpring { i: i - 1, j: i, stiffness: 1e15, rest_length: 0.1, damping: 0.0 });
    }
    sys.add_force(Box::new(springs)).unwrap();
    let tether = UserForce::<2>::new("counting tether", |ctx, f| {
        for (fr, xr) in f[1].iter_mut().zip(&ctx.x[1]) {
            *fr -= 1e-3 * xr;
        }
    })
    .with_properties(ForceProperties { symmetric_jacobian: true, ..Default::default() })
    .with_potential(move |ctx| {
        count.fetch_add(1, Ordering::Relaxed);
        0.5e-3 * (ctx.x[1][0].powi(2) + ctx.x[1][1].powi(2))
    });
    sys.add_force(Box::new(tether)).unwrap();
    sys
}

/// Potential evaluations of one refused step with `extensions` allowed.
fn evaluations(extensions: usize) -> usize {
    let count = Arc::new(AtomicUsize::new(0));
    let mut sys = chain(count.clone());
    let budget0 = QuasiNewtonSettings::default().max_iterations(0);
    let options = NewtonOptions::default()
        .solver(NonlinearSolverKind::QuasiNewton(budget0))
        .budget_extensions(extensions)
        .adaptive_halving(false);
    let before = sys.state().clone();
    count.store(0, Ordering::Relaxed);
    match sys.step(&mut BackwardEuler::new(options), 1.0 / 30.0) {
        Err(StepError::EnergyRise { .. }) => {}
        other => panic!("expected EnergyRise, got {other:?}"),
    }
    assert_eq!(sys.state(), &before);
    count.load(Ordering::Relaxed)
}

#[test]
fn a_budget_of_zero_is_refused_once_whatever_the_extensions() {
    let one = evaluations(1);
    assert!(one > 0);
    assert_eq!(evaluations(1000), one, "each extension of a budget of 0 checked the same iterate again");
}
