//! The step wrapper's energy ledger reuses its end-of-step evaluation as the next step's first
//! one (`Integrator::first_evaluation_at_start`), skips it where every power is zero, and
//! checks finiteness while copying the state for rollback. Oracles: trajectories with and
//! without energy tracking agree bitwise (the hand-over is a copy of the same floating-point
//! result); the ledger equals the trapezoidal rule of `Model::power` (evaluated separately, in
//! its own pass) at the step ends, bitwise; force evaluations are counted exactly.

use stiff::integrator::{Integrator, IntegratorKind};
use stiff::scene::library::{hanging_cloth, stiff_chain, ChainOptions, ClothOptions};
use stiff::system::ParticleSystem;

fn damped_cloth() -> ParticleSystem<3> {
    let opts = ClothOptions::default().n(8).damping(0.5);
    let mut sys = hanging_cloth(&opts).build::<3>().unwrap().0;
    // Moving, so that dampers and drag do work from the first step on.
    for (i, v) in sys.state_mut().velocities_mut().iter_mut().enumerate() {
        v[2] = 0.01 * (i % 5) as f64;
    }
    sys
}

fn explicit_kinds() -> impl Iterator<Item = IntegratorKind> {
    IntegratorKind::ALL.iter().copied().filter(|k| !k.is_implicit())
}

#[test]
fn energy_tracking_does_not_change_the_trajectory() {
    for kind in explicit_kinds() {
        let mut runs = Vec::new();
        for track in [false, true] {
            let mut sys = damped_cloth();
            sys.set_energy_tracking(track);
            let mut integ = kind.build::<3>();
            for _ in 0..30 {
                sys.step(integ.as_mut(), 1e-4).unwrap();
            }
            runs.push(sys.state().y().to_vec());
        }
        // Bitwise: the reused acceleration is the same computation, copied.
        assert!(runs[0] == runs[1], "{kind}: trajectory depends on energy tracking");
    }
}

#[test]
fn the_ledger_is_the_trapezoidal_rule_of_the_power_at_step_ends() {
    for kind in explicit_kinds() {
        let mut sys = damped_cloth();
        let mut integ = kind.build::<3>();
        let (mut dissipated, mut external) = (0.0, 0.0);
        let h = 1e-4;
        let power = |sys: &mut ParticleSystem<3>| {
            let (t, x, v) = (sys.time(), sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
            sys.model_mut().power(t, &x, &v)
        };
        let mut p0 = power(&mut sys);
        for _ in 0..20 {
            sys.step(integ.as_mut(), h).unwrap();
            let p1 = power(&mut sys);
            dissipated += 0.5 * h * (p0.0 + p1.0);
            external += 0.5 * h * (p0.1 + p1.1);
            p0 = p1;
        }
        let e = sys.energy();
        assert!(dissipated > 0.0, "{kind}: the scene dissipates");
        assert_eq!(e.dissipated, dissipated, "{kind}");
        assert_eq!(e.external_work, external, "{kind}");
    }
}

/// Force evaluations per step in steady state (after two steps).
fn evaluations_per_step(sys: &mut ParticleSystem<3>, integ: &mut dyn Integrator<3>) -> u64 {
    sys.step(integ, 1e-5).unwrap();
    sys.step(integ, 1e-5).unwrap();
    let before = sys.model().force_evaluations();
    for _ in 0..10 {
        sys.step(integ, 1e-5).unwrap();
    }
    let n = sys.model().force_evaluations() - before;
    assert_eq!(n % 10, 0);
    n / 10
}

#[test]
fn the_ledger_costs_no_evaluation_where_the_next_step_reuses_it() {
    // (scheme, evaluations per step with energy tracking off, on) on the damped cloth, whose
    // forces depend on v: the ledger's end-of-step evaluation is the next step's first one for
    // every scheme that starts at its start state; the adjoint symplectic Euler does not.
    let expected = [
        (IntegratorKind::ForwardEuler, 1, 1),
        (IntegratorKind::SymplecticEuler, 1, 1),
        (IntegratorKind::SymplecticEulerAdjoint, 1, 2),
        (IntegratorKind::ExplicitMidpoint, 2, 2),
        (IntegratorKind::Rk4, 4, 4),
        (IntegratorKind::VelocityVerlet, 2, 2),
    ];
    for (kind, off, on) in expected {
        for (track, want) in [(false, off), (true, on)] {
            let mut sys = damped_cloth();
            sys.set_energy_tracking(track);
            let mut integ = kind.build::<3>();
            assert_eq!(evaluations_per_step(&mut sys, integ.as_mut()), want, "{kind}, energy tracking {track}");
        }
    }
}

#[test]
fn a_conservative_scene_tracks_energy_without_evaluating() {
    // The undamped chain under gravity: every power is zero, so the ledger evaluates nothing
    // and velocity Verlet keeps its one evaluation per step.
    for (kind, want) in [(IntegratorKind::SymplecticEuler, 1), (IntegratorKind::VelocityVerlet, 1)] {
        let mut sys = stiff_chain(&ChainOptions::default().n(20)).build::<3>().unwrap().0;
        assert!(sys.model().power_is_zero());
        let mut integ = kind.build::<3>();
        assert_eq!(evaluations_per_step(&mut sys, integ.as_mut()), want, "{kind}");
        let e = sys.energy();
        assert_eq!((e.dissipated, e.external_work), (0.0, 0.0));
    }
}

#[test]
fn a_state_changed_between_steps_is_evaluated_again() {
    // After `state_mut` the handed-over acceleration describes another state: the next step
    // must evaluate, and give what a fresh system at that state gives.
    let kind = IntegratorKind::SymplecticEuler;
    let mut a = damped_cloth();
    let mut ia = kind.build::<3>();
    for _ in 0..3 {
        a.step(ia.as_mut(), 1e-4).unwrap();
    }
    a.state_mut().velocities_mut()[10][0] += 0.5;
    let mut b = damped_cloth();
    b.set_energy_tracking(false);
    b.state_mut().clone_from(a.state());
    let mut ib = kind.build::<3>();
    a.step(ia.as_mut(), 1e-4).unwrap();
    b.step(ib.as_mut(), 1e-4).unwrap();
    assert!(a.state().y() == b.state().y());
}
