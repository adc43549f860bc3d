//! Gradients of trajectory losses through implicit steps (issue 15), checked against oracles:
//!
//! - **central finite differences** of the whole-trajectory loss, Richardson-extrapolated
//!   ((4·D(ε/2) − D(ε))/3, truncation O(ε⁴)), for every parameter kind (spring stiffness,
//!   damping and rest length, drag, gravity, masses, initial positions and velocities) and each
//!   of backward Euler, BDF2 and implicit midpoint, on a nonlinear damped chain (springs
//!   stretched and moving) and on a 4×4 damped hanging cloth at h·ω ≈ 2.5;
//! - **forward sensitivities** (one tangent solve per parameter and step) against the discrete
//!   adjoint (one adjoint solve per step): the same derivative by two independent recurrences;
//! - **checkpointing**: the gradient with `Every(c)` / `Sqrt` checkpoints equals the stored-tape
//!   gradient, with the documented number of recomputed steps.
//!
//! The springs are built with the default `DampingJacobian::Frozen` and the runs keep the
//! default `GradientRun::frozen_damping`: every step freezes the dampers' direction at the
//! scheme's reference point x̄ (x_n, x_n + ω(x_n − x_{n−1}), x_n + (h/2)v_n), as the integrators
//! do, so the checks above are of the frozen step's gradient — including the term of x̄'s
//! dependence on the history (`Force::add_damping_reference_jacobian`), without which the
//! chain's backward-Euler dL/dk is 1.5 % off. The exact-direction runs
//! (`with_frozen_damping(false)`) are checked the same way on the chain, and the two
//! trajectories are checked to differ (so neither check is of the other's).
//!
//! Tolerances: the 1e-6 relative against finite differences (ε = 1e-4·max(|p|, 0.01);
//! observed worst 2e-8 on the chain, 3e-7 on the cloth: the finite differences' own error). A derivative whose signal
//! L(p + ε) − L(p − ε) is below 1e-8·L is measured against that floor: the loss difference
//! carries round-off of ~1e-14·L (Newton converges each step to 1e-12 relative, and the sums
//! round), so 1e-6 relative is not resolvable below it (one cloth spring near a pin has
//! p·∂L/∂p ≈ 1.5e-6·L). Adjoint vs forward: 1e-9 relative with the same floor (both are exact
//! up to linear-solve round-off, observed ≤ 1e-12).

use stiff::gradient::*;
use stiff::prelude::*;

fn chain() -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let pin = sys.add_pinned([0.0, 0.0]).unwrap();
    let mut prev = pin;
    let mut springs = HookeanSprings::new();
    for i in 1..5 {
        let p =
            sys.add_particle([0.3 * i as f64, 0.05 * i as f64], [0.0, 0.1 * i as f64], 0.1 + 0.02 * i as f64).unwrap();
        springs.add(HookeanSpring { i: prev, j: p, stiffness: 200.0, rest_length: 0.28, damping: 0.8 });
        prev = p;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth_2d())).unwrap();
    sys.add_force(Box::new(Drag::new(0.05))).unwrap();
    sys
}

fn cloth() -> ParticleSystem<3> {
    Cloth::new(4).stiffness(1e3).damping(2.0).drag(0.5).build().unwrap()
}

/// Targets: the run's own states shifted (so the loss and its gradient are not zero), with
/// velocities weighted 0.1.
fn shifted_targets<const D: usize>(sys: &mut ParticleSystem<D>, run: &GradientRun) -> TrajectoryTargets<D> {
    let states = run_states(sys, run).unwrap();
    let frames = states
        .iter()
        .enumerate()
        .map(|(n, s)| TargetFrame {
            step: n,
            positions: s
                .positions()
                .iter()
                .map(|p| {
                    let mut q = *p;
                    q[0] += 0.01;
                    q[D - 1] -= 0.02;
                    q
                })
                .collect(),
            velocities: Some(s.velocities().to_vec()),
        })
        .collect();
    TrajectoryTargets::new(frames).with_velocity_weight(0.1)
}

fn parse<const D: usize>(sys: &ParticleSystem<D>, paths: &[&str]) -> Vec<Parameter> {
    paths.iter().map(|p| Parameter::parse(p, sys).unwrap()).collect()
}

/// Adjoint vs finite differences and vs forward sensitivities; returns the worst FD relative
/// error.
fn check<const D: usize>(
    sys: &mut ParticleSystem<D>,
    list: &[Parameter],
    run: &GradientRun,
    targets: &TrajectoryTargets<D>,
) -> f64 {
    let params = Parameters::new(sys, list).unwrap();
    let names = params.names();
    let before = sys.state().clone();
    let adj = adjoint_gradient(sys, &params, run, targets).unwrap();
    assert_eq!(sys.state(), &before, "the adjoint leaves the system's state as it was");
    let fwd = forward_gradient(sys, &params, run, targets).unwrap();
    assert!((adj.loss - fwd.loss).abs() <= 1e-14 * adj.loss, "same forward run");
    let p0 = params.values(sys);
    let eps_of = |p: f64| 1e-4 * p.abs().max(1e-2);
    let fd: Vec<f64> = (0..params.len())
        .map(|j| {
            let eps = eps_of(p0[j]);
            let mut at = |d: f64| {
                let mut p = p0.clone();
                p[j] += d;
                params.apply(sys, &p).unwrap();
                let l = run_loss(sys, run, targets).unwrap();
                params.apply(sys, &p0).unwrap();
                l
            };
            let d1 = (at(eps) - at(-eps)) / (2.0 * eps);
            let d2 = (at(0.5 * eps) - at(-0.5 * eps)) / eps;
            (4.0 * d2 - d1) / 3.0
        })
        .collect();
    let mut worst: f64 = 0.0;
    for j in 0..params.len() {
        let floor = 1e-8 * adj.loss / (2.0 * eps_of(p0[j]));
        let rel = (adj.gradient[j] - fd[j]).abs() / fd[j].abs().max(floor).max(f64::MIN_POSITIVE);
        assert!(
            rel <= 1e-6,
            "{} {}: adjoint {:e} vs finite differences {:e}: relative {rel:e}",
            run.scheme,
            names[j],
            adj.gradient[j],
            fd[j]
        );
        let relf = (fwd.gradient[j] - adj.gradient[j]).abs() / adj.gradient[j].abs().max(floor).max(f64::MIN_POSITIVE);
        assert!(
            relf <= 1e-9,
            "{} {}: forward {:e} vs adjoint {:e}",
            run.scheme,
            names[j],
            fwd.gradient[j],
            adj.gradient[j]
        );
        worst = worst.max(rel);
    }
    worst
}

#[test]
fn chain_gradients_match_finite_differences_for_every_parameter_kind_and_scheme() {
    // The default (frozen dampers) and the exact-direction trajectory, each with its own gradient.
    for frozen in [true, false] {
        for scheme in GradientScheme::ALL {
            let mut sys = chain();
            let run = GradientRun::new(scheme, 0.02, 20).with_frozen_damping(frozen);
            let targets = shifted_targets(&mut sys, &run);
            let list = parse(
                &sys,
                &[
                    "springs.stiffness",
                    "springs.damping",
                    "springs.rest_length[]",
                    "drag.coefficient",
                    "gravity.g",
                    "mass[]",
                    "x0",
                    "v0",
                ],
            );
            let worst = check(&mut sys, &list, &run, &targets);
            println!("chain {scheme} (frozen {frozen}): worst relative error vs finite differences {worst:.2e}");
        }
    }
}

#[test]
fn frozen_and_exact_direction_runs_are_different_trajectories() {
    for scheme in GradientScheme::ALL {
        let run = GradientRun::new(scheme, 0.02, 20);
        let frozen = run_states(&mut chain(), &run).unwrap();
        let exact = run_states(&mut chain(), &run.with_frozen_damping(false)).unwrap();
        let diff = frozen
            .last()
            .unwrap()
            .positions()
            .iter()
            .flatten()
            .zip(exact.last().unwrap().positions().iter().flatten())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // The direction error is O(h) per step (O(h²) for BDF2 and midpoint): far above the
        // runs' 1e-12 convergence, far below the motion (0.1–1 m).
        assert!(diff > 1e-8 && diff < 1e-1, "{scheme}: frozen − exact after 20 steps = {diff:e} m");
    }
}

#[test]
fn cloth_gradients_match_finite_differences_for_every_parameter_kind_and_scheme() {
    for scheme in GradientScheme::ALL {
        let mut sys = cloth();
        let run = GradientRun::new(scheme, 0.02, 12);
        let targets = shifted_targets(&mut sys, &run);
        let mut list =
            parse(&sys, &["springs.stiffness", "springs.rest_length", "drag.coefficient", "gravity.g", "mass"]);
        list.push(Parameter::parse("springs.damping[]", &sys).unwrap().only(vec![0, 7, 30]));
        list.push(Parameter::initial_positions().only(vec![1, 6]));
        list.push(Parameter::initial_velocities().only(vec![2, 9]));
        let worst = check(&mut sys, &list, &run, &targets);
        println!("cloth {scheme}: worst relative error vs finite differences {worst:.2e}");
    }
}

#[test]
fn checkpointed_gradients_equal_the_stored_tape() {
    for scheme in GradientScheme::ALL {
        let mut sys = chain();
        let run = GradientRun::new(scheme, 0.02, 20);
        let targets = shifted_targets(&mut sys, &run);
        let params =
            Parameters::new(&sys, &parse(&sys, &["springs.stiffness", "springs.damping", "mass[]", "v0"])).unwrap();
        let all = adjoint_gradient(&mut sys, &params, &run, &targets).unwrap();
        assert_eq!(all.stats.recomputed_steps, 0);
        assert_eq!(all.stats.peak_states, 21 + 2, "every state plus the one checkpoint");
        for (policy, interval) in [(Checkpointing::Every(3), 3), (Checkpointing::Sqrt, 5), (Checkpointing::Every(1), 1)]
        {
            let g = adjoint_gradient(&mut sys, &params, &run.with_checkpointing(policy), &targets).unwrap();
            // Recomputation replays the same steps with the same arithmetic: bitwise equal.
            assert_eq!(g.gradient, all.gradient, "{scheme} {policy:?}");
            assert_eq!(g.loss, all.loss);
            let last_segment = 20 - (19 / interval) * interval;
            assert_eq!(g.stats.recomputed_steps, 20 - last_segment, "{scheme} {policy:?}");
            let segments = 20_usize.div_ceil(interval);
            assert!(g.stats.peak_states <= 2 * segments + interval + 1, "{policy:?}: {}", g.stats.peak_states);
        }
    }
}

#[test]
fn adjoint_cost_does_not_grow_with_the_number_of_parameters() {
    let mut sys = cloth();
    let run = GradientRun::new(GradientScheme::BackwardEuler, 0.02, 10);
    let targets = shifted_targets(&mut sys, &run);
    let one = Parameters::new(&sys, &parse(&sys, &["springs.stiffness"])).unwrap();
    let many = Parameters::new(&sys, &parse(&sys, &["springs.stiffness[]", "springs.damping[]", "mass[]", "x0", "v0"]))
        .unwrap();
    assert!(many.len() > 200, "{}", many.len());
    let g1 = adjoint_gradient(&mut sys, &one, &run, &targets).unwrap();
    let gm = adjoint_gradient(&mut sys, &many, &run, &targets).unwrap();
    // One adjoint solve per step whatever the number of parameters.
    assert_eq!(g1.stats.backward.solves, 10);
    assert_eq!(gm.stats.backward, g1.stats.backward);
    assert_eq!(gm.loss, g1.loss);
}

#[test]
fn invalid_declarations_and_runs_are_typed_errors() {
    let mut sys = chain();
    for bad in ["springs", "nosuch.stiffness", "springs.", "springs#3.stiffness", "springs#x.k"] {
        assert!(matches!(Parameter::parse(bad, &sys), Err(GradientError::Path { .. })), "{bad}");
    }
    assert!(Parameters::new(&sys, &parse(&sys, &["springs.nosuch"])).is_err());
    let params = Parameters::new(&sys, &parse(&sys, &["springs.stiffness"])).unwrap();
    let run = GradientRun::new(GradientScheme::BackwardEuler, 0.02, 5);
    let targets = shifted_targets(&mut sys, &run);
    for h in [0.0, -1.0, f64::NAN] {
        let bad = GradientRun { h, ..run };
        assert!(matches!(adjoint_gradient(&mut sys, &params, &bad, &targets), Err(GradientError::InvalidRun { .. })));
    }
    let values = params.values(&sys);
    assert!(params.apply(&mut sys, &[-1.0]).is_err(), "negative stiffness is refused");
    assert_eq!(params.values(&sys), values, "a refused value leaves the system as it was");
    assert!(params.apply(&mut sys, &[f64::NAN]).is_err());
    assert!(params.apply(&mut sys, &[1.0, 2.0]).is_err(), "wrong length");
}

#[test]
fn the_differentiated_run_is_the_integrators_trajectory() {
    for (scheme, frozen) in GradientScheme::ALL.into_iter().flat_map(|s| [(s, true), (s, false)]) {
        let mut sys = chain();
        let run = GradientRun::new(scheme, 0.02, 15).with_frozen_damping(frozen);
        let states = run_states(&mut sys, &run).unwrap();
        let mut integrator = if frozen { scheme.integrator::<2>(run.newton) } else { run.integrator::<2>() };
        for (n, expected) in states.iter().enumerate().skip(1) {
            sys.step(integrator.as_mut(), run.h).unwrap();
            for (a, b) in sys.state().positions().iter().flatten().zip(expected.positions().iter().flatten()) {
                // Same Newton problem and iteration: equal up to the last Newton update (1e-12).
                assert!((a - b).abs() <= 1e-11, "{scheme} step {n}: {a} vs {b}");
            }
        }
    }
}

/// The 16×16 cloth hanging from two corners folds at t ≈ 0.35 s; session 2's differentiated
/// run failed there at h = 1/30 s (a step whose Newton did not reach the gradients' 1e-12
/// tolerance, `GradientError::Step`). Since the Newton changes of session 3 (Krylov forcing
/// without a floor at the tolerance, line search) every step of the fold converges (measured:
/// 6–8 iterations, at most 8 of the 60 allowed). A fixed-step adjoint over the fold must work.
#[test]
fn cloth_hanging_from_two_corners_differentiates_through_its_fold() {
    let build = || -> ParticleSystem<3> { Cloth::new(16).stiffness(1e3).damping(1.0).build().unwrap() };
    let run = GradientRun::new(GradientScheme::BackwardEuler, 1.0 / 30.0, 18);
    let targets = TrajectoryTargets::new(
        run_states(&mut build(), &run)
            .unwrap()
            .iter()
            .enumerate()
            .map(|(step, s)| TargetFrame { step, positions: s.positions().to_vec(), velocities: None })
            .collect(),
    );
    let mut sys = Cloth::new(16).stiffness(1.2e3).damping(1.0).build().unwrap();
    let params = Parameters::new(&sys, &parse(&sys, &["springs.stiffness"])).unwrap();
    let g = adjoint_gradient(&mut sys, &params, &run, &targets).unwrap();
    assert_eq!(g.stats.steps, 18);
    // Stiffer than the record: the loss falls as k decreases toward the truth.
    assert!(g.loss > 0.0 && g.gradient[0] > 0.0, "loss {}, dL/dk {}", g.loss, g.gradient[0]);
}
