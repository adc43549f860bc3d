//! Work the implicit solver skips when the scene does not need it, seen through StepStats.

mod common;

use std::sync::Arc;

use common::{cloth, linear_cloth, swinging_chain};
use stiff::force::DampingJacobian;
use stiff::integrator::implicit::LinearSolverChoice;
use stiff::integrator::implicit::PcgOptions;
use stiff::linsolve::{LinearSolverKind, Preconditioner};
use stiff::prelude::*;
use stiff::state::LinearPath;

#[test]
fn constant_jacobian_scene_factors_once_in_a_thousand_steps() {
    let mut sys = linear_cloth(8);
    assert!(sys.model().properties().linear);
    // Relative tolerances only: once the cloth settles, the default absolute tolerance would
    // accept v₀ outright (no solve at all), which is the other skip, tested below.
    let mut be = BackwardEuler::new(common::relative_only());
    // Fixed h (`run_until` would shorten the last step to land on t_end, a different h).
    let steps = |sys: &mut ParticleSystem<3>, be: &mut dyn Integrator<3>, h: f64, n: usize| {
        let mut total = StepStats::default();
        for _ in 0..n {
            total.accumulate(&sys.step(be, h).unwrap());
        }
        total
    };
    let total = steps(&mut sys, &mut be, 0.01, 1000);
    assert_eq!(total.steps, 1000);
    assert_eq!(total.factorizations, 1);
    assert_eq!(total.symbolic_analyses, 1);
    assert_eq!(total.jacobian_assemblies, 1);
    assert_eq!(total.factorization_reuses, 999);
    assert_eq!(total.newton_iterations, 1000, "one solve per step");
    // The first step checks the residual at v₀, at v = 0 and at v₁; each reused step only
    // evaluates g(0).
    assert_eq!(total.force_evaluations, 3 + 999);
    // A new h needs a new A: exactly one more factorization, reused afterwards.
    let more = steps(&mut sys, &mut be, 0.02, 50);
    assert_eq!((more.factorizations, more.factorization_reuses), (1, 49));
    // Masses are part of A even though they do not change the topology.
    sys.set_mass(3, 0.5).unwrap();
    let after = sys.step(&mut be, 0.02).unwrap();
    assert_eq!(after.factorizations, 1);
    // Opting out refactors every step (the benchmark's comparison).
    let mut every = BackwardEuler::new(common::relative_only().reuse_linear_factorization(false));
    let stats = steps(&mut sys, &mut every, 0.02, 10);
    assert_eq!(stats.factorizations, 10);
}

#[test]
fn velocity_independent_scene_never_assembles_damping() {
    let mut sys = cloth(8, 1e4, 0.0);
    assert!(!sys.model().properties().velocity_dependent);
    let mut be = BackwardEuler::default();
    let total = sys.run_until(&mut be, 1.0 / 30.0, 0.5, |_, _| {}).unwrap();
    assert!(total.jacobian_assemblies > 0);
    assert_eq!(total.damping_assemblies, 0);
    // With drag, every assembly includes D.
    let mut sys = cloth(8, 1e4, 0.01 * 64.0);
    let total = sys.run_until(&mut be, 1.0 / 30.0, 0.5, |_, _| {}).unwrap();
    assert_eq!(total.damping_assemblies, total.jacobian_assemblies);
}

#[test]
fn converged_initial_guess_needs_no_factorization() {
    // Springs at rest, no gravity, moving rigidly: f(x₀ + h·v₀, v₀) = 0, so v₁ = v₀ solves.
    let mut sys = ParticleSystem::<3>::new();
    let a = sys.add_particle([0.0, 0.0, 0.0], [0.3, -0.1, 0.2], 1.0).unwrap();
    let b = sys.add_particle([1.0, 0.0, 0.0], [0.3, -0.1, 0.2], 2.0).unwrap();
    let mut springs = HookeanSprings::new();
    springs.add(HookeanSpring { i: a, j: b, stiffness: 1e6, rest_length: 1.0, damping: 0.0 });
    sys.add_force(Box::new(springs)).unwrap();
    for integrator in [
        &mut BackwardEuler::default() as &mut dyn Integrator<3>,
        &mut ImplicitMidpoint::default(),
        &mut Bdf2::default(),
    ] {
        let stats = sys.step(integrator, 0.1).unwrap();
        assert_eq!(stats.factorizations, 0, "{}", integrator.name());
        assert_eq!(stats.jacobian_assemblies, 0);
        assert_eq!(stats.newton_iterations, 0);
        assert_eq!(stats.residuals.as_slice().len(), 1);
    }
    assert_eq!(sys.velocities()[b], [0.3, -0.1, 0.2]);
}

#[test]
fn scene_without_free_particles_does_no_solve() {
    let mut sys = ParticleSystem::<2>::new();
    let a = sys.add_pinned([0.0, 0.0]).unwrap();
    let b = sys.add_kinematic(Arc::new(LinearPath { origin: [1.0, 0.0], velocity: [0.5, 0.0] })).unwrap();
    let mut springs = HookeanSprings::new();
    springs.add(HookeanSpring { i: a, j: b, stiffness: 1e3, rest_length: 1.0, damping: 0.0 });
    sys.add_force(Box::new(springs)).unwrap();
    sys.set_energy_tracking(false);
    let mut be = BackwardEuler::default();
    let stats = sys.step(&mut be, 0.1).unwrap();
    assert_eq!(stats.force_evaluations, 0);
    assert_eq!(stats.factorizations + stats.newton_iterations + stats.jacobian_assemblies, 0);
    assert_eq!(sys.positions()[a], [0.0, 0.0]);
    assert_eq!(sys.positions()[b], [1.05, 0.0], "the wrapper snaps kinematic particles to their path");
}

#[test]
fn pinned_and_kinematic_particles_are_not_unknowns() {
    let mut sys = swinging_chain(4, 1e3, 0.1, 0.25, 0.0);
    let kinematic = sys.add_kinematic(Arc::new(LinearPath { origin: [0.0, 1.0], velocity: [0.2, 0.0] })).unwrap();
    let mut springs = HookeanSprings::new();
    springs.add(HookeanSpring { i: kinematic, j: 4, stiffness: 1e2, rest_length: 1.0, damping: 0.0 });
    sys.add_force(Box::new(springs)).unwrap();
    let mut be = BackwardEuler::default();
    sys.step(&mut be, 0.01).unwrap();
    // 4 free particles in 2-D: 8 unknowns, although the system has 6 particles.
    assert_eq!(be.newton().dofs().len(), 8);
    assert_eq!(be.newton().system_matrix().unwrap().dim(), 8);
    assert_eq!(sys.positions()[0], [0.0, 0.0]);
}

#[test]
fn modified_newton_reuses_factorizations_and_agrees_with_full_newton() {
    let run = |modified: bool| {
        let mut sys = swinging_chain(5, 1e4, 0.1, 0.25, 0.05);
        let options = NewtonOptions::default().modified_newton(modified).residual_rtol(1e-10);
        let mut be = BackwardEuler::new(options);
        let stats = sys.run_until(&mut be, 0.005, 0.5, |_, _| {}).unwrap();
        (sys.positions().to_vec(), stats)
    };
    let (full, full_stats) = run(false);
    let (modified, mod_stats) = run(true);
    println!(
        "full Newton: {} iterations, {} factorizations; modified: {} iterations, {} factorizations, {} reuses",
        full_stats.newton_iterations,
        full_stats.factorizations,
        mod_stats.newton_iterations,
        mod_stats.factorizations,
        mod_stats.factorization_reuses
    );
    assert_eq!(full_stats.factorization_reuses, 0);
    assert!(mod_stats.factorization_reuses > 0);
    assert!(mod_stats.factorizations < full_stats.factorizations / 2);
    // Both converge each step to a relative residual of 1e-10: positions agree to far below
    // the discretization error (the chain moves ~0.5 m).
    for (p, q) in full.iter().zip(&modified) {
        for r in 0..2 {
            assert!((p[r] - q[r]).abs() < 1e-7, "{p:?} vs {q:?}");
        }
    }
}

#[test]
fn conjugate_gradients_solve_without_factorization() {
    let h = 1.0 / 30.0;
    let direct = {
        let mut sys = cloth(8, 1e3, 0.01 * 64.0);
        let mut be = BackwardEuler::new(NewtonOptions::default().residual_rtol(1e-10));
        sys.run_until(&mut be, h, 0.2, |_, _| {}).unwrap();
        sys.positions().to_vec()
    };
    for preconditioner in [Preconditioner::Jacobi, Preconditioner::BlockJacobi] {
        let mut sys = cloth(8, 1e3, 0.01 * 64.0);
        let pcg = LinearSolverChoice::Pcg(PcgOptions::default().preconditioner(preconditioner));
        let options = NewtonOptions::default().linear_solver(pcg).project_definite(true).residual_rtol(1e-10);
        let mut be = BackwardEuler::new(options);
        let stats = sys.run_until(&mut be, h, 0.2, |_, _| {}).unwrap();
        println!(
            "{preconditioner:?}: {} Newton iterations, {} CG iterations",
            stats.newton_iterations, stats.cg_iterations
        );
        assert_eq!(stats.factorizations, 0);
        assert!(stats.cg_iterations > 0);
        assert_eq!(stats.linear_solver, Some(LinearSolverKind::Pcg));
        // Same steps solved to a relative residual of 1e-10.
        for (p, q) in direct.iter().zip(sys.positions()) {
            for r in 0..3 {
                assert!((p[r] - q[r]).abs() < 1e-6, "{p:?} vs {q:?}");
            }
        }
    }
}

#[test]
fn non_symmetric_jacobian_uses_preconditioned_gmres_or_lu() {
    let build = || {
        let mut sys = ParticleSystem::<2>::new();
        let a = sys.add_pinned([0.0, 0.0]).unwrap();
        let b = sys.add_particle([1.0, 0.0], [0.0, 1.0], 1.0).unwrap();
        let c = sys.add_particle([2.0, 0.0], [0.0, -1.0], 1.0).unwrap();
        let mut springs = HookeanSprings::new().with_damping_jacobian(DampingJacobian::Full);
        springs.add(HookeanSpring { i: a, j: b, stiffness: 1e3, rest_length: 1.0, damping: 5.0 });
        springs.add(HookeanSpring { i: b, j: c, stiffness: 1e3, rest_length: 1.0, damping: 5.0 });
        sys.add_force(Box::new(springs)).unwrap();
        (sys, [a, b, c])
    };
    let (mut sys, [a, b, c]) = build();
    assert!(!sys.model().properties().symmetric);
    let mut be = BackwardEuler::default();
    let stats = sys.step(&mut be, 0.05).unwrap();
    // GMRES on the exact matrix, preconditioned by the Cholesky factor of its symmetric part.
    assert_eq!(stats.linear_solver, Some(LinearSolverKind::Gmres));
    assert_eq!(stats.indefinite_fallbacks, 0);
    assert_eq!(stats.krylov_fallbacks, 0);
    // The exact (non-symmetric) Jacobian keeps Newton quadratic: few iterations.
    assert!(stats.newton_iterations <= 6, "{} iterations", stats.newton_iterations);
    // LU on request, with the same Newton iterations to within one (both solve the exact
    // system; GMRES to its forcing tolerance η ≤ 1e-2, which may move the last convergence
    // test by an iteration: measured 2 with GMRES, 3 with LU).
    let (mut lu_sys, _) = build();
    let mut be_lu = BackwardEuler::new(NewtonOptions::default().linear_solver(LinearSolverChoice::Lu));
    let s_lu = lu_sys.step(&mut be_lu, 0.05).unwrap();
    assert_eq!(s_lu.linear_solver, Some(LinearSolverKind::Lu));
    assert!(
        s_lu.newton_iterations.abs_diff(stats.newton_iterations) <= 1,
        "LU {} vs GMRES {} iterations",
        s_lu.newton_iterations,
        stats.newton_iterations
    );

    // Swapping the springs for symmetric ones through `forces_mut` brings Cholesky back at the
    // next step, and swapping back brings GMRES back: the properties follow the forces.
    let rebuilt = |jacobian| {
        let mut springs = HookeanSprings::new().with_damping_jacobian(jacobian);
        springs.add(HookeanSpring { i: a, j: b, stiffness: 1e3, rest_length: 1.0, damping: 5.0 });
        springs.add(HookeanSpring { i: b, j: c, stiffness: 1e3, rest_length: 1.0, damping: 5.0 });
        Box::new(springs)
    };
    sys.forces_mut()[0] = rebuilt(DampingJacobian::Symmetric);
    let stats = sys.step(&mut be, 0.05).unwrap();
    assert!(sys.model().properties().symmetric);
    assert_eq!(stats.linear_solver, Some(LinearSolverKind::Cholesky));
    sys.forces_mut()[0] = rebuilt(DampingJacobian::Full);
    let stats = sys.step(&mut be, 0.05).unwrap();
    assert!(!sys.model().properties().symmetric);
    assert_eq!(stats.linear_solver, Some(LinearSolverKind::Gmres));
}

#[test]
fn registry_builds_the_implicit_schemes() {
    for (name, order) in
        [("backward-euler", 1), ("implicit-midpoint", 2), ("bdf2", 2), ("linearized-backward-euler", 1)]
    {
        let kind = IntegratorKind::from_name(name).unwrap();
        assert!(kind.is_implicit());
        assert_eq!(kind.order(), order);
        let options = NewtonOptions::default().max_iterations(7);
        let mut integrator = kind.build_with::<2>(options);
        assert_eq!(integrator.name(), name);
        let mut sys = swinging_chain(2, 1e3, 0.1, 0.25, 0.0);
        sys.step(&mut *integrator, 0.01).unwrap();
    }
    assert!(!IntegratorKind::Rk4.is_implicit());
    assert_eq!("lu".parse::<LinearSolverChoice>(), Ok(LinearSolverChoice::Lu));
}

#[test]
fn uncoupled_particles_join_without_a_new_symbolic_analysis() {
    let (h, c) = (1.0 / 30.0, 0.01);
    let mut sys = cloth(6, 1e4, c * 36.0);
    let mut be = BackwardEuler::default();
    let first = sys.step(&mut be, h).unwrap();
    assert_eq!(first.symbolic_analyses, 1);
    // A free particle no spring touches lands in the pattern's diagonal tail.
    let (m, v0) = (0.3, [0.5, -0.2, 1.0]);
    let p = sys.add_particle([3.0, 0.0, 0.0], v0, m).unwrap();
    let stats = sys.step(&mut be, h).unwrap();
    assert_eq!(stats.symbolic_analyses, 0, "the coupled prefix kept its analysis");
    assert!(stats.factorizations > 0);
    // Backward Euler on m·v' = m·g − c·v, exactly: v₁ = (m·v₀ + h·m·g)/(m + h·c).
    let g = [0.0, 0.0, -9.81];
    for r in 0..3 {
        let expected = (m * v0[r] + h * m * g[r]) / (m + h * c);
        // A 3×3 block solve plus the Newton update: a few ulps of |v₀| (1e-15 absolute).
        assert!((sys.velocities()[p][r] - expected).abs() < 1e-14, "{} vs {expected}", sys.velocities()[p][r]);
    }
}

#[test]
fn reused_linear_steps_match_checked_steps() {
    // Reused steps skip the residual check at the result; refactoring every step checks each
    // one. Both solve the same linear system with factorizations of the same A.
    let mut reused = linear_cloth(8);
    let mut checked = linear_cloth(8);
    let mut a = BackwardEuler::new(common::relative_only());
    let mut b = BackwardEuler::new(common::relative_only().reuse_linear_factorization(false));
    for step in 0..200 {
        let sa = reused.step(&mut a, 0.01).unwrap();
        let sb = checked.step(&mut b, 0.01).unwrap();
        assert_eq!(sb.factorizations, 1);
        // Recorded residuals: ‖g(v₀)‖ and ‖g(v₁)‖ when checked, ‖g(0)‖ alone when reused.
        assert_eq!(sb.residuals.as_slice().len(), 2);
        assert_eq!(sa.residuals.as_slice().len(), if step == 0 { 2 } else { 1 });
        assert_eq!(sa.force_evaluations, if step == 0 { 3 } else { 1 });
    }
    let scale = checked.positions().iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    for (p, q) in reused.positions().iter().flatten().zip(checked.positions().iter().flatten()) {
        // Bitwise-equal factorizations and right-hand sides; only the order of evaluation in
        // the first step differs, so the two runs agree to rounding over 200 steps.
        assert!((p - q).abs() <= 1e-12 * scale, "{p} vs {q}");
    }
}
