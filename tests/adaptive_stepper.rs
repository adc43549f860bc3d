//! The adaptive stepper on particle systems: dense output against the exact damped
//! oscillator, frames that do not change the steps, kinematic particles in frames, a tolerance
//! below round-off ending at the minimum step with the last accepted state, and step doubling
//! around fixed-step schemes.

use std::sync::Arc;

use stiff::bench::case_scene::{damped_oscillator, oscillator_scene};
use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveError, AdaptiveOptions};
use stiff::integrator::explicit::{Dop853, Dopri5};
use stiff::integrator::Scheme;
use stiff::prelude::*;
use stiff::state::{OscillatingPath, Trajectory};

const OMEGA: f64 = 3.0;
const DRAG: f64 = 0.4;

fn oscillator() -> ParticleSystem<3> {
    let mut sys = oscillator_scene(OMEGA, DRAG, 1.0).build().unwrap();
    sys.set_energy_tracking(false);
    sys
}

fn stepper(scheme: Box<dyn Scheme<3>>, rtol: f64, atol: f64) -> AdaptiveStepper<3> {
    AdaptiveStepper::new(scheme, AdaptiveOptions::with_tolerances(rtol, atol)).unwrap()
}

#[test]
fn dense_output_follows_the_exact_solution_and_does_not_change_the_steps() {
    let t_end = 3.0;
    // Without frames: the step ends and the largest step.
    let mut sys = oscillator();
    let mut plain = stepper(Box::new(Dopri5::default()), 1e-7, 1e-9);
    let mut step_error: f64 = 0.0;
    let mut ends = Vec::new();
    plain
        .run_until(&mut sys, t_end, |s, _| {
            let x = s.positions()[0][0];
            step_error = step_error.max((x - damped_oscillator(OMEGA, DRAG, 1.0, 0.0, s.time()).0).abs());
            ends.push(s.time());
        })
        .unwrap();
    let h_max = plain.stats().largest_step;
    let final_plain = sys.state().y().to_vec();

    let frames: Vec<f64> = (1..=300).map(|j| j as f64 * 0.01).collect();
    let mut sys = oscillator();
    let mut dense = stepper(Box::new(Dopri5::default()), 1e-7, 1e-9);
    let mut got = Vec::new();
    dense.run_with_output(&mut sys, &frames, |f| got.push((f.t, f.positions[0][0], f.velocities[0][0]))).unwrap();
    assert_eq!(dense.stats().accepted, plain.stats().accepted, "frames must not shorten steps");
    assert_eq!(sys.state().y(), &final_plain[..]);
    assert_eq!(got.len(), frames.len());
    // The end derivative comes from the first-same-as-last stage: one extra evaluation (at
    // the start) beyond the starting-step heuristic's two.
    assert_eq!(dense.stats().extra_force_evaluations, 3);
    // Hermite error with exact end data is ≤ h⁴·max|x⁽⁴⁾|/384 with |x⁽⁴⁾| ≤ ω⁴ + (terms in c)
    // ≤ (ω² + c·ω)² ≈ 104 for |x|, |v| ≤ 1; inexact end data add at most about twice the
    // error at the step ends (the weights of y₀, y₁ sum to 1, those of h·F are ≤ 4/27).
    let bound = h_max.powi(4) * (OMEGA * OMEGA + DRAG * OMEGA).powi(2) / 384.0 + 2.0 * step_error + 1e-12;
    let mut worst: f64 = 0.0;
    for &(t, x, v) in &got {
        let (xe, ve) = damped_oscillator(OMEGA, DRAG, 1.0, 0.0, t);
        worst = worst.max((x - xe).abs()).max((v - ve).abs() / (OMEGA * 1.5));
    }
    eprintln!("h_max {h_max:.3e}, step-end error {step_error:.3e}, frame error {worst:.3e}, bound {bound:.3e}");
    assert!(worst <= bound, "frame error {worst:.3e} > {bound:.3e}");
    // Frames that coincide with a step end are that state exactly.
    assert_eq!(got.last().unwrap().0, t_end);
    assert_eq!(got.last().unwrap().1, sys.positions()[0][0]);
    assert!(ends.len() < frames.len() / 3, "the steps are longer than the frame interval");
}

#[test]
fn frames_put_kinematic_particles_on_their_path() {
    let mut sys = oscillator();
    let path =
        Arc::new(OscillatingPath { center: [0.0, 1.0, 0.0], amplitude: [0.2, 0.0, 0.0], frequency: 1.5, phase: 0.1 });
    let k = sys.add_kinematic(path.clone()).unwrap();
    let mut springs = HookeanSprings::new();
    springs.add(HookeanSpring { i: 0, j: k, stiffness: 5.0, rest_length: 1.0, damping: 0.0 });
    sys.add_force(Box::new(springs)).unwrap();
    let mut s = stepper(Box::new(Dop853::default()), 1e-6, 1e-8);
    let frames = [0.013, 0.25, 0.5, 0.77];
    let mut seen = 0;
    s.run_with_output(&mut sys, &frames, |f| {
        assert_eq!(f.positions[k], path.position(f.t));
        assert_eq!(f.velocities[k], path.velocity(f.t));
        seen += 1;
    })
    .unwrap();
    assert_eq!(seen, 4);
    // DOP853 has no free end derivative: one evaluation per accepted step for the frames.
    assert_eq!(s.stats().extra_force_evaluations, 2 + 1 + s.stats().accepted);
}

#[test]
fn tolerance_below_roundoff_stops_at_the_minimum_step_with_the_last_accepted_state() {
    let mut sys = oscillator();
    stepper(Box::new(Dopri5::default()), 1e-6, 1e-8).run_until(&mut sys, 0.5, |_, _| {}).unwrap();
    let before = sys.state().clone();
    let opts = AdaptiveOptions::with_tolerances(1e-16, 1e-16).min_step(1e-10);
    let mut strict = AdaptiveStepper::new(Box::new(Dopri5::default()), opts).unwrap();
    let err = strict.run_until(&mut sys, 1.0, |_, _| {}).unwrap_err();
    match &err {
        AdaptiveError::StepTooSmall { t, h_min, .. } => {
            assert_eq!(*t, before.t);
            assert_eq!(*h_min, 1e-10);
        }
        e => panic!("expected StepTooSmall, got {e}"),
    }
    let message = err.to_string();
    assert!(message.contains("h_min = 1.000e-10") && message.contains("t = 0.5"), "{message}");
    assert_eq!(sys.state(), &before);
    // The first rejection is at the round-off floor (ε/1e-16 > 1), so the retry is at h_min
    // and the run ends there: two attempts.
    let st = strict.stats();
    assert_eq!(st.rejected, 2, "{st:?}");
    assert_eq!(st.accepted, 0);
}

#[test]
fn step_doubling_gives_every_fixed_step_scheme_error_control() {
    // Global error at T = 2 s against the exact solution, at two tolerances: the error must
    // meet 100·tol (the tolerance bounds local errors; a few hundred steps accumulate) and
    // shrink with the tolerance.
    for kind in [IntegratorKind::Rk4, IntegratorKind::ExplicitMidpoint, IntegratorKind::VelocityVerlet] {
        let mut errors = Vec::new();
        for tol in [1e-4, 1e-6] {
            let mut sys = oscillator();
            let mut s = stepper(embedded_scheme::<3>(kind, &AdaptiveOptions::with_tolerances(tol, tol)), tol, tol);
            s.run_until(&mut sys, 2.0, |_, _| {}).unwrap();
            let e = (sys.positions()[0][0] - damped_oscillator(OMEGA, DRAG, 1.0, 0.0, 2.0).0).abs();
            eprintln!("{kind}: tol {tol:.0e}: error {e:.3e}, {:?}", s.stats().accepted);
            assert!(e <= 100.0 * tol, "{kind}: error {e:.3e} at tol {tol:.0e}");
            errors.push(e);
        }
        assert!(errors[1] < 0.1 * errors[0], "{kind}: {errors:?}");
    }
}
