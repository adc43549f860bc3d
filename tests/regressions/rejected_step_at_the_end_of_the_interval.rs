//! An adaptive step rejected when less than 1.01·h_min of the interval was left was retried
//! forever: the retry was clamped up to h_min and then clipped back to the remainder, the very
//! step just rejected, so the "h reached h_min" test never fired (a mutated scene file hung the
//! fuzz test in `AdaptiveStepper::step` for 25 minutes). A retry must now be smaller than the
//! rejected step, otherwise the step fails with `StepTooSmall`.

use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{AdaptiveError, AdaptiveOptions};
use stiff::integrator::explicit::Dopri5;
use stiff::prelude::*;

#[test]
fn a_rejected_last_step_shorter_than_the_minimum_window_fails_instead_of_repeating() {
    // 10 particles, k = 1e4: h·ω ≈ 0.6 at h = 1e-3, so DOPRI5's error is far above rtol 1e-12.
    let mut sys: ParticleSystem<2> = Chain::new(10).stiffness(1e4).build().unwrap();
    // Alternating kicks stretch every spring, so the error estimate is far from zero.
    for (i, v) in sys.state_mut().velocities_mut().iter_mut().enumerate().skip(1) {
        v[1] = if i % 2 == 0 { 1.0 } else { -1.0 };
    }
    let before = sys.state().clone();
    let h_min = 1e-3;
    let opts = AdaptiveOptions::with_tolerances(1e-12, 1e-12).min_step(h_min).initial_step(Some(h_min));
    let mut stepper = AdaptiveStepper::new(Box::new(Dopri5::default()), opts).unwrap();
    // The interval is 1.005·h_min: every retry lands on the same remainder.
    let err = stepper.step(&mut sys, 1.005 * h_min).unwrap_err();
    assert!(matches!(err, AdaptiveError::StepTooSmall { h_min: m, .. } if m == h_min), "{err}");
    assert_eq!(sys.state(), &before, "the state is left as before the step");
}
