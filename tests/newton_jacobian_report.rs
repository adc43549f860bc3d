//! `StepStats::newton_jacobian` (issue 10 item 1: the damper treatment is chosen automatically
//! and reported): which Jacobian each step's Newton solve iterated with, for every way a scene
//! and a scheme can choose it, and what that choice means for the convergence rate.

use stiff::force::{DampingJacobian, HookeanSpring, HookeanSprings};
use stiff::integrator::implicit::Esdirk;
use stiff::integrator::NewtonJacobian;
use stiff::prelude::*;

/// A moving 3-D chain of 6 particles (the first pinned) under gravity, springs with along-spring
/// damping `damping` (N·s/m) built with `mode`.
fn chain(damping: f64, mode: DampingJacobian) -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    for p in 0..6 {
        let x = [0.2 * p as f64, 0.05 * (p as f64).sin(), 0.0];
        let v = [0.0, 0.3 * (p as f64).cos(), -0.2 * p as f64];
        if p == 0 {
            sys.add_pinned(x).unwrap();
        } else {
            sys.add_particle(x, v, 0.05).unwrap();
        }
    }
    let springs = (0..5).map(|i| HookeanSpring { i, j: i + 1, stiffness: 2e3, rest_length: 0.18, damping }).collect();
    sys.add_force(Box::new(HookeanSprings::from_springs(springs).with_damping_jacobian(mode))).unwrap();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    sys
}

fn reported(sys: &mut ParticleSystem<3>, scheme: &mut dyn Integrator<3>, h: f64) -> Option<NewtonJacobian> {
    let stats = sys.step(scheme, h).expect("the step converges");
    stats.newton_jacobian
}

#[test]
fn fixed_step_schemes_report_frozen_dampers_by_default() {
    let h = 0.01;
    let frozen = Some(NewtonJacobian::FrozenDampers);
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Frozen), &mut BackwardEuler::default(), h), frozen);
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Frozen), &mut Bdf2::default(), h), frozen);
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Frozen), &mut ImplicitMidpoint::default(), h), frozen);
    let mut sys = chain(5.0, DampingJacobian::Frozen);
    let stats = sys.step(&mut BackwardEuler::default(), h).unwrap();
    assert!(stats.to_string().contains("exact, frozen dampers Jacobian"), "{stats}");
}

#[test]
fn the_true_damped_force_reports_the_exact_non_symmetric_jacobian() {
    let h = 0.01;
    let exact = Some(NewtonJacobian::ExactNonSymmetric);
    // Freezing turned off, springs that never freeze, and an error-controlled scheme.
    let mut be = BackwardEuler::default().with_frozen_damping(false);
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Frozen), &mut be, h), exact);
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Full), &mut BackwardEuler::default(), h), exact);
    let mut esdirk = Esdirk::esdirk3(NewtonOptions::default());
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Frozen), &mut esdirk, h), exact);
}

#[test]
fn undamped_springs_report_the_exact_symmetric_jacobian() {
    let exact = Some(NewtonJacobian::ExactSymmetric);
    assert_eq!(reported(&mut chain(0.0, DampingJacobian::Frozen), &mut BackwardEuler::default(), 0.01), exact);
    // A Symmetric spring set without damping drops nothing.
    assert_eq!(reported(&mut chain(0.0, DampingJacobian::Symmetric), &mut BackwardEuler::default(), 0.01), exact);
}

#[test]
fn approximate_jacobians_are_named_and_converge_linearly() {
    let h = 0.02;
    let approximate = Some(NewtonJacobian::Approximate);
    let mut sym = chain(5.0, DampingJacobian::Symmetric);
    let tight = NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-14).update_rtol(1e-10);
    let stats = sym.step(&mut BackwardEuler::new(tight), h).unwrap();
    assert_eq!(stats.newton_jacobian, approximate);
    let mut frozen = chain(5.0, DampingJacobian::Frozen);
    let exact = frozen.step(&mut BackwardEuler::new(tight), h).unwrap();
    assert_eq!(exact.newton_jacobian, Some(NewtonJacobian::FrozenDampers));
    // The report is what the counts say: the approximate Jacobian needs more iterations to
    // the same tight tolerance than the exact one.
    assert!(
        stats.newton_iterations > exact.newton_iterations,
        "symmetric {} vs frozen {} iterations",
        stats.newton_iterations,
        exact.newton_iterations
    );
    let projected = NewtonOptions::default().project_definite(true);
    assert_eq!(reported(&mut chain(0.0, DampingJacobian::Frozen), &mut BackwardEuler::new(projected), h), approximate);
}

#[test]
fn steps_without_a_newton_solve_report_none() {
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Frozen), &mut SymplecticEuler::default(), 1e-4), None);
    let budgeted = NewtonOptions::default().solver(NonlinearSolverKind::quasi_newton(50));
    assert_eq!(reported(&mut chain(5.0, DampingJacobian::Frozen), &mut BackwardEuler::new(budgeted), 0.01), None);
}
