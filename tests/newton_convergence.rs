//! Newton on damped springs and the check of unconverged steps (issue 10).
//!
//! Oracles: Newton's local convergence is quadratic when the Jacobian is exact (successive
//! residuals r_{k+1} ≤ C·r_k²; Kelley 1995, Thm. 5.1.1 — with GMRES solves to the forcing
//! term η_k = min(10⁻², r_k/r_0), Thm. 6.1.4 gives r_{k+1} ≤ (C + 1/r_0)·r_k²); GMRES and LU
//! solve the same Newton systems, so their converged steps agree to the Newton tolerance; a
//! linearized step that blows up raises the incremental potential, and is refused with the
//! state bit-identical.

#[path = "../examples/newton_counts/scenes.rs"]
#[allow(dead_code)]
mod scenes;

use stiff::force::DampingJacobian;
use stiff::integrator::implicit::LinearSolverChoice;
use stiff::integrator::StepError;
use stiff::linsolve::LinearSolverKind;
use stiff::prelude::*;

/// Steps `sys` with backward Euler `steps` times and returns the last step's stats.
fn run(sys: &mut ParticleSystem<3>, be: &mut BackwardEuler, h: f64, steps: usize) -> StepStats {
    let mut last = StepStats::default();
    for s in 0..steps {
        last = sys.step(be, h).unwrap_or_else(|e| panic!("step {s}: {e}"));
    }
    last
}

/// Largest r_{k+1}/r_k² over the local phase of a residual history: pairs with r_k below
/// `local` (the quadratic regime) and r_{k+1} above `floor` (not yet rounding).
fn quadratic_constant(r: &[f64], local: f64, floor: f64) -> f64 {
    r.windows(2).filter(|w| w[0] < local && w[1] > floor).map(|w| w[1] / (w[0] * w[0])).fold(0.0, f64::max)
}

#[test]
fn exact_damper_jacobian_is_solved_by_gmres_and_newton_is_quadratic_on_a_moving_chain() {
    // Exact-direction dampers (`DampingJacobian::Full`, the default until session 5; the
    // default frozen dashpot is tested in tests/frozen_dashpot.rs): exact Jacobian, solved by
    // Cholesky-preconditioned GMRES.
    let mut sys = scenes::damped_chain(Some(DampingJacobian::Full));
    assert!(!sys.model().properties().symmetric, "the damper Jacobian is the exact one");
    let options = NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-13);
    let mut be = BackwardEuler::new(options);
    let h = 1.0 / 30.0;
    // Five steps into the fall the chain moves fast (|v| of order 1 m/s): the damper's
    // x-dependence matters, and the symmetric approximation converges only linearly.
    run(&mut sys, &mut be, h, 5);
    let stats = run(&mut sys, &mut be, h, 1);
    assert_eq!(stats.linear_solver, Some(LinearSolverKind::Gmres), "{stats}");
    assert_eq!(stats.krylov_fallbacks, 0, "{stats}");
    let r = stats.residuals.as_slice();
    // Quadratic: r_{k+1} ≤ C·r_k² in the local phase (r_k ≤ 1e-2·r₀, a few iterations from the
    // root). The constant ‖A⁻¹‖·‖g''‖/2 + 1/r₀ in m/s units of ‖g‖ was measured 49 here; 1e3
    // leaves margin, while linear convergence at rate q would give r_k·q/r_k² = q/r_k ≥ 1e6
    // at r_k ≤ 1e-6.
    let c = quadratic_constant(r, 1e-2 * r[0], 1e-12);
    assert!(c <= 1e3, "r_(k+1)/r_k² = {c:e}; residuals {r:?}");
    assert!(stats.newton_iterations <= 8, "{stats}; residuals {r:?}");

    // The symmetric approximation on the same state needs more iterations (linear rate:
    // measured 10 against 5).
    let mut sym = scenes::damped_chain(Some(DampingJacobian::Symmetric));
    let mut be_sym = BackwardEuler::new(options);
    run(&mut sym, &mut be_sym, h, 5);
    let stats_sym = run(&mut sym, &mut be_sym, h, 1);
    assert!(2 * stats_sym.newton_iterations >= 3 * stats.newton_iterations, "{stats_sym} vs {stats}");
}

#[test]
fn newton_is_quadratic_on_a_damped_moving_cloth_with_exact_direction_dampers() {
    let mut sys = scenes::damped_cloth(10, 1e4, Some(DampingJacobian::Full));
    let options = NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-13);
    let mut be = BackwardEuler::new(options);
    let h = 1.0 / 30.0;
    run(&mut sys, &mut be, h, 4);
    let stats = run(&mut sys, &mut be, h, 1);
    assert_eq!(stats.linear_solver, Some(LinearSolverKind::Gmres), "{stats}");
    let r = stats.residuals.as_slice();
    // Same bound and reason as for the chain (measured constant 31).
    let c = quadratic_constant(r, 1e-2 * r[0], 1e-12);
    assert!(c <= 1e3, "r_(k+1)/r_k² = {c:e}; residuals {r:?}");
}

#[test]
fn gmres_and_lu_take_the_same_step() {
    let options = NewtonOptions::default().residual_rtol(1e-10).residual_atol(1e-12);
    let lu = options.linear_solver(LinearSolverChoice::Lu);
    let h = 1.0 / 30.0;
    let mut a = scenes::damped_cloth(8, 1e4, Some(DampingJacobian::Full));
    let mut b = scenes::damped_cloth(8, 1e4, Some(DampingJacobian::Full));
    let (mut be_a, mut be_b) = (BackwardEuler::new(options), BackwardEuler::new(lu));
    for _ in 0..6 {
        let sa = a.step(&mut be_a, h).unwrap();
        let sb = b.step(&mut be_b, h).unwrap();
        assert_eq!(sa.linear_solver, Some(LinearSolverKind::Gmres));
        assert_eq!(sb.linear_solver, Some(LinearSolverKind::Lu));
    }
    // Both converge each step to ‖g‖ ≤ 1e-10·‖g₀‖ + 1e-12 m/s; velocities then differ by about
    // ‖A⁻¹M‖ times that (A ⪰ M: at most the residual itself), positions by h times it, summed
    // over 6 steps. 1e-8 m/s and 1e-9 m are well above that and far below a wrong step.
    for (va, vb) in a.velocities().iter().zip(b.velocities()) {
        for (x, y) in va.iter().zip(vb) {
            assert!((x - y).abs() <= 1e-8, "{x} vs {y}");
        }
    }
    for (pa, pb) in a.positions().iter().zip(b.positions()) {
        for (x, y) in pa.iter().zip(pb) {
            assert!((x - y).abs() <= 1e-9, "{x} vs {y}");
        }
    }
}

/// The planted blow-up of issue 10: a 16×16 cloth with k = 1e12 N/m, one linearized step of
/// h = 1/30 s raises the incremental potential by orders of magnitude.
fn stiff_cloth() -> ParticleSystem<3> {
    let mut sys = Cloth::new(16).stiffness(1e12).bend_stiffness(1e10).build().unwrap();
    sys.set_energy_tracking(false);
    sys
}

#[test]
fn a_linearized_step_that_raises_the_potential_is_refused_with_the_state_unchanged() {
    let h = 1.0 / 30.0;
    let mut sys = stiff_cloth();
    let options = NewtonOptions::default().adaptive_halving(false);
    let mut lbe = LinearizedBackwardEuler::new(options);
    let mut failed = None;
    for s in 0..30 {
        let (x0, v0, t0) = (sys.positions().to_vec(), sys.velocities().to_vec(), sys.time());
        match sys.step(&mut lbe, h) {
            Ok(_) => {}
            Err(e) => {
                assert_eq!(sys.positions(), &x0[..], "positions changed by the failed step {s}");
                assert_eq!(sys.velocities(), &v0[..], "velocities changed by the failed step {s}");
                assert_eq!(sys.time(), t0);
                failed = Some(e);
                break;
            }
        }
    }
    match failed {
        Some(StepError::StepCheckFailed { quantity, before, after, h: h_err, .. }) => {
            assert_eq!(quantity, "incremental potential");
            assert!(after > before, "{before} → {after}");
            assert_eq!(h_err, h);
        }
        other => panic!("expected StepCheckFailed, got {other:?}"),
    }
}

#[test]
fn with_halving_a_refused_linearized_step_is_retried_smaller_or_fails_typed() {
    let h = 1.0 / 30.0;
    let mut sys = stiff_cloth();
    let mut lbe = LinearizedBackwardEuler::default();
    for s in 0..10 {
        let (x0, v0) = (sys.positions().to_vec(), sys.velocities().to_vec());
        match sys.step(&mut lbe, h) {
            Ok(stats) => assert!(stats.steps == 1, "{stats}"),
            Err(e) => {
                assert!(matches!(e, StepError::HalvingLimit { .. }), "step {s}: {e}");
                assert!(
                    matches!(&e, StepError::HalvingLimit { last, .. } if matches!(**last, StepError::StepCheckFailed { .. }))
                );
                assert_eq!(sys.positions(), &x0[..]);
                assert_eq!(sys.velocities(), &v0[..]);
                return;
            }
        }
    }
}
