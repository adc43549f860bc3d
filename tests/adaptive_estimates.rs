//! Local error estimates of the implicit schemes on the harmonic oscillator x'' = −ω²x: from
//! the exact state at t₀ (and, for BDF2, the exact state one step earlier) one attempt of size
//! h; the estimate must track the true local error y(t₀ + h) − y₁ within a factor of 2 for
//! hω from 0.01 to 0.3 (backward Euler, BDF2 at step ratios ½, 1, 2, implicit midpoint by step
//! doubling, TR-BDF2). ESDIRK3 propagates its higher-order solution, so its estimate is checked
//! against the embedded solution's error (see the test).

use stiff::integrator::adaptive::StepDoubling;
use stiff::integrator::implicit::{Esdirk, ImplicitMidpoint, NewtonOptions};
use stiff::integrator::{Scheme, StepStats};
use stiff::prelude::*;

const OMEGA: f64 = 3.0;
const MASS: f64 = 0.5;
const T0: f64 = 0.3;

/// Exact (x, v) of x(t) = cos(ωt) (unit amplitude, along the first axis).
fn exact(t: f64) -> (f64, f64) {
    ((OMEGA * t).cos(), -OMEGA * (OMEGA * t).sin())
}

/// One particle on an anchor spring at the origin with k = mω², at the exact state at `t`.
fn oscillator(t: f64) -> ParticleSystem<2> {
    let (x, v) = exact(t);
    let mut sys = ParticleSystem::<2>::new();
    let p = sys.add_particle([x, 0.0], [v, 0.0], MASS).unwrap();
    let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: MASS * OMEGA * OMEGA };
    sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
    sys.state_mut().t = t;
    sys
}

/// (|estimate|, |true local error|) over (x, v) for one attempt of `scheme` of size h.
fn one_attempt(scheme: &mut dyn Scheme<2>, sys: &mut ParticleSystem<2>, h: f64) -> (f64, f64) {
    let (estimate, truth, _) = attempt_with_embedded(scheme, sys, h);
    (estimate, truth)
}

/// (|e|, |y(t₀+h) − y₁|, |y(t₀+h) − (y₁ − e)|): the last is the local error of the embedded
/// solution y₁ − e, which e estimates when y₁ is the more accurate one (local extrapolation).
fn attempt_with_embedded(scheme: &mut dyn Scheme<2>, sys: &mut ParticleSystem<2>, h: f64) -> (f64, f64, f64) {
    let (model, state) = sys.parts_mut();
    let mut error = vec![0.0; state.y().len()];
    let mut stats = StepStats::default();
    scheme.attempt(model, state, h, Some(&mut error), &mut stats).unwrap();
    let (x, v) = exact(T0 + h);
    let (x1, v1) = (state.positions()[0][0], state.velocities()[0][0]);
    let truth = ((x - x1).powi(2) + (v - v1).powi(2)).sqrt();
    // Free particle 0's first coordinate: index 0 among positions, 2 among velocities.
    let (ex, ev) = (error[0], error[2]);
    let estimate = (ex * ex + ev * ev).sqrt();
    let embedded = ((x - (x1 - ex)).powi(2) + (v - (v1 - ev)).powi(2)).sqrt();
    (estimate, truth, embedded)
}

fn check(name: &str, mut attempt: impl FnMut(f64) -> (f64, f64)) {
    for theta in [0.01, 0.03, 0.1, 0.2, 0.3] {
        let h = theta / OMEGA;
        let (estimate, truth) = attempt(h);
        let ratio = estimate / truth;
        eprintln!("{name}: hω = {theta}: estimate {estimate:.3e}, true {truth:.3e}, ratio {ratio:.3}");
        assert!((0.5..=2.0).contains(&ratio), "{name}: hω = {theta}: estimate/true = {ratio:.3}");
    }
}

#[test]
fn backward_euler_estimate_tracks_the_local_error() {
    check("backward-euler", |h| one_attempt(&mut BackwardEuler::default(), &mut oscillator(T0), h));
}

#[test]
fn bdf2_estimate_tracks_the_local_error() {
    for omega_ratio in [1.0, 0.5, 2.0] {
        check(&format!("bdf2 (ω = {omega_ratio})"), |h| {
            let mut sys = oscillator(T0);
            let mut s = Bdf2::default();
            // Exact y_{n−1} one step of h/ω_ratio earlier: the step ratio is ω_ratio.
            let h_prev = h / omega_ratio;
            let (xp, vp) = exact(T0 - h_prev);
            let (model, state) = sys.parts_mut();
            s.seed_history(model, state, h_prev, &[xp, 0.0], &[vp, 0.0]);
            one_attempt(&mut s, &mut sys, h)
        });
    }
}

#[test]
fn implicit_midpoint_step_doubling_estimate_tracks_the_local_error() {
    check("implicit-midpoint", |h| {
        let mut s = StepDoubling::new(ImplicitMidpoint::default());
        one_attempt(&mut s, &mut oscillator(T0), h)
    });
}

#[test]
fn esdirk_estimates_track_the_local_error() {
    // TR-BDF2 propagates its second-order solution: e estimates y₁'s error.
    check("tr-bdf2", |h| one_attempt(&mut Esdirk::tr_bdf2(NewtonOptions::default()), &mut oscillator(T0), h));
    // ESDIRK3 propagates its third-order solution: e estimates the embedded second-order
    // solution's error, O(h³) with a small constant (≈ 0.004·(hω)³·|y|), while y₁'s is O(h⁴)
    // with a larger one (≈ 0.02·(hω)⁴·|y|): e tracks the embedded error as h → 0, and y₁'s
    // error overtakes e near hω ≈ 0.15. Measured: e/embedded = 0.96, 0.88, 0.65, 0.42, 0.28 and
    // e/y₁ = 19, 6.2, 1.6, 0.64, 0.34 at hω = 0.01 … 0.3.
    for theta in [0.01, 0.03, 0.1, 0.2, 0.3] {
        let h = theta / OMEGA;
        let mut s = Esdirk::esdirk3(NewtonOptions::default());
        let (e, truth, embedded) = attempt_with_embedded(&mut s, &mut oscillator(T0), h);
        eprintln!("esdirk3: hω = {theta}: e {e:.3e}, y₁ error {truth:.3e}, embedded error {embedded:.3e}");
        if theta <= 0.03 {
            assert!((0.8..=1.25).contains(&(e / embedded)), "hω = {theta}: e/embedded = {:.3}", e / embedded);
        }
        // Within a factor 4 of y₁'s own error over the whole range (the controller's margin).
        assert!(e >= 0.25 * truth, "hω = {theta}: e {e:.3e} vs y₁ error {truth:.3e}");
    }
}
