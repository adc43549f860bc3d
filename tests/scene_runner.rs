//! `scene::run_scene`: the limits, the energy check (against the exact energy factor of
//! forward Euler) and the state handed back by a failed run.

use stiff::force::{AnchorSpring, AnchorSprings};
use stiff::integrator::explicit::ForwardEuler;
use stiff::prelude::*;
use stiff::scene::library::{oscillator_bank, BankOptions};
use stiff::scene::{check_limits, run_scene, RunError, RunLimits, RunSettings, Stepping};

/// One particle of mass 1 on an anchor spring of stiffness ω² = 1: E = ½(v² + x²).
fn oscillator() -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    sys.add_particle([1.0, 0.0], [0.0, 0.5], 1.0).unwrap();
    sys.add_force(Box::new(AnchorSprings::from_springs(vec![AnchorSpring {
        particle: 0,
        anchor: [0.0; 2],
        stiffness: 1.0,
    }])))
    .unwrap();
    sys
}

fn settings(kind: IntegratorKind, dt: f64, t_end: f64, output_interval: Option<f64>) -> RunSettings {
    RunSettings { integrator: kind, dt, t_end, output_interval }
}

#[test]
fn limits_count_steps_and_samples() {
    let limits = RunLimits::default().max_steps(10).max_samples(11);
    let run = settings(IntegratorKind::Rk4, 0.1, 1.0, Some(0.1));
    assert!(check_limits(&run, true, &limits).is_ok());
    let tight = limits.max_steps(9);
    assert!(matches!(check_limits(&run, true, &tight), Err(RunError::TooManySteps { limit: 9, .. })));
    // Adaptive runs are stopped while running instead.
    assert!(check_limits(&run, false, &tight).is_ok());
    let few = limits.max_samples(10);
    assert!(matches!(check_limits(&run, true, &few), Err(RunError::TooManySamples { limit: 10, .. })));
    // Absurd ratios stay floats and are refused, not wrapped.
    let absurd = settings(IntegratorKind::Rk4, 1e-300, 1e300, Some(1e-300));
    assert!(
        matches!(check_limits(&absurd, true, &limits), Err(RunError::TooManySteps { needed, .. }) if needed.is_infinite())
    );
}

#[test]
fn a_complete_run_samples_every_interval_and_lands_on_t_end() {
    let scene = oscillator_bank(&BankOptions::default().n(4));
    let (mut sys, _) = scene.build::<3>().unwrap();
    let run = settings(IntegratorKind::Rk4, 1e-3, 0.05, Some(0.01));
    let mut stepping = Stepping::Fixed(run.integrator.build::<3>());
    let record = run_scene(&mut sys, &run, &mut stepping, &RunLimits::default(), &mut ()).unwrap();
    assert_eq!(record.steps, 50);
    assert_eq!(record.history.len(), 6);
    assert_eq!(sys.time(), 0.05);
    assert_eq!(record.end.unwrap().t, sys.time());
}

#[test]
fn forward_euler_fails_the_energy_check_at_the_predicted_step() {
    // Forward Euler multiplies E by exactly 1 + θ² per step (θ = hω, ω = 1): after n steps the
    // rise over the scale (the largest E, now) is 1 − (1 + θ²)^(−n), so with the check after
    // every step the first failure at tolerance τ is at n* = ⌈ln(1/(1 − τ)) / ln(1 + θ²)⌉.
    let (h, tolerance): (f64, f64) = (0.1, 0.25);
    let n_star = ((1.0 / (1.0 - tolerance)).ln() / (1.0 + h * h).ln()).ceil() as u64;
    assert_eq!(n_star, 29);
    let limits = RunLimits::default().energy_tolerance(tolerance).check_interval(1);
    let run = settings(IntegratorKind::ForwardEuler, h, 10.0, None);
    let mut sys = oscillator();
    let mut stepping = Stepping::Fixed(run.integrator.build::<2>());
    let failure = run_scene(&mut sys, &run, &mut stepping, &limits, &mut ()).unwrap_err();
    let RunError::EnergyRose { t, rise, scale, .. } = failure.error else { panic!("{}", failure.error) };
    assert!((t - n_star as f64 * h).abs() < 1e-12, "failed at t = {t}");
    // Round-off in E only: rise/scale is within 1e-12 of the closed form.
    let expected = 1.0 - (1.0 + h * h).powi(-(n_star as i32));
    assert!((rise / scale - expected).abs() < 1e-12, "{} vs {expected}", rise / scale);
    assert!(failure.started);
    assert_eq!(failure.record.steps, n_star);

    // The last good state is the state after n* − 1 steps, bit for bit.
    let mut fresh = oscillator();
    let mut euler = ForwardEuler::default();
    for _ in 0..n_star - 1 {
        fresh.step(&mut euler, h).unwrap();
    }
    assert_eq!(failure.last_good.t.to_bits(), fresh.time().to_bits());
    assert_eq!(failure.last_good.y(), fresh.state().y());
    assert_eq!(failure.record.end.unwrap().t, fresh.time());
}

#[test]
fn refused_runs_do_not_start() {
    let mut sys = oscillator();
    sys.state_mut().velocities_mut()[0] = [1e300, 0.0];
    let run = settings(IntegratorKind::Rk4, 0.1, 1.0, None);
    let mut stepping = Stepping::Fixed(run.integrator.build::<2>());
    let failure = run_scene(&mut sys, &run, &mut stepping, &RunLimits::default(), &mut ()).unwrap_err();
    assert!(matches!(failure.error, RunError::NonFiniteEnergy { quantity: "kinetic energy", .. }), "{}", failure.error);
    assert!(!failure.started);
    assert_eq!(sys.time(), 0.0);
}
