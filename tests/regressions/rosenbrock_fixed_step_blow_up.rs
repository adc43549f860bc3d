//! A fixed step of Rodas5P or ROS34PW2 (`sys.step(&mut Rodas5p::rodas5p(), h)`, or `stiff run
//! --integrator rodas5p` without `--rtol`) on a chain of k = 1e15 N/m springs swinging down at
//! h = 1/30 s returned `Ok` with K + U at 4e172 J (ROS34PW2: 6e81 J), from 1.25 mJ. Root cause:
//! a Rosenbrock step is one linearization at the start, not converged by construction — like
//! linearized backward Euler, which has been checked by the energy guard since session 5 — but
//! its fixed step ignored its estimate and checked nothing. A fixed step on a nonlinear scene is
//! now checked by the same guard (`StepEnergy`): retried in halves (`adaptive_halving`, default
//! on), else it fails with `StepError::EnergyRise`, the state as before the step;
//! error-controlled steps (the estimate decides) are unchanged.

use super::scenes::line_chain;
use stiff::integrator::implicit::{Rodas5p, Ros34pw2};
use stiff::integrator::{SchemeType, StepError};
use stiff::prelude::*;

/// The line chain with undamped springs of stiffness `k`: it swings down.
fn chain(k: f64) -> ParticleSystem<2> {
    line_chain(k, 0.0, [0.0; 2])
}

fn bits(sys: &ParticleSystem<2>) -> (u64, Vec<u64>) {
    (sys.time().to_bits(), sys.state().y().iter().map(|c| c.to_bits()).collect())
}

/// Rodas5P and ROS34PW2 with `options` (halving on or off).
fn schemes(options: NewtonOptions) -> [Box<dyn Integrator<2>>; 2] {
    [Box::new(Rodas5p::with_options(options)), Box::new(Ros34pw2::with_options(options))]
}

#[test]
fn a_fixed_rosenbrock_step_that_creates_energy_fails_with_the_state_unchanged() {
    for mut scheme in schemes(NewtonOptions::default().adaptive_halving(false)) {
        let mut sys = chain(1e15);
        let before = bits(&sys);
        match sys.step(scheme.as_mut(), 1.0 / 30.0) {
            Err(StepError::EnergyRise { t, h, before, after, allowed }) => {
                assert_eq!((t, h), (0.0, 1.0 / 30.0));
                assert!(after > allowed && allowed >= before, "{before} {after} {allowed}");
            }
            other => panic!("{}: expected EnergyRise, got {other:?}", scheme.name()),
        }
        assert_eq!(bits(&sys), before, "{}", scheme.name());
    }
}

#[test]
fn with_halving_a_refused_fixed_step_is_retried_in_halves() {
    // The default options halve (up to 10 times): each accepted sub-step passed the guard.
    for mut scheme in schemes(NewtonOptions::default()) {
        let mut sys = chain(1e15);
        let before = bits(&sys);
        let e0 = sys.energy().mechanical();
        match sys.step(scheme.as_mut(), 1.0 / 30.0) {
            Ok(stats) => {
                assert!(stats.step_halvings > 0 && sys.time() == 1.0 / 30.0, "{stats}");
                assert!(sys.state().y().iter().all(|c| c.is_finite()));
                let e = sys.energy().mechanical();
                assert!(e <= e0 + 0.05 * (e - e0).abs().max(e0.abs()), "{}: {e0} -> {e}", scheme.name());
            }
            Err(StepError::HalvingLimit { halvings, last, .. }) => {
                assert_eq!(halvings, 10);
                assert!(matches!(*last, StepError::EnergyRise { .. }), "{last:?}");
                assert_eq!(bits(&sys), before, "{}", scheme.name());
            }
            other => panic!("{}: expected Ok or HalvingLimit, got {other:?}", scheme.name()),
        }
    }
}

#[test]
fn fixed_rosenbrock_steps_within_the_linearizations_reach_are_taken() {
    // The same chain with k = 1e3 N/m at h = 1 ms: 200 steps pass the guard, and K + U stays at
    // its start value to the methods' accuracy (the chain is undamped).
    for mut scheme in schemes(NewtonOptions::default()) {
        let mut sys = chain(1e3);
        let e0 = sys.energy().mechanical();
        for s in 0..200 {
            let stats = sys.step(scheme.as_mut(), 1e-3).unwrap_or_else(|e| panic!("{} step {s}: {e}", scheme.name()));
            assert_eq!(stats.step_halvings, 0, "{}", scheme.name());
        }
        let e = sys.energy().mechanical();
        assert!((e - e0).abs() <= 1e-3 * e0.abs().max(1e-3), "{}: {e0} -> {e}", scheme.name());
    }
}
