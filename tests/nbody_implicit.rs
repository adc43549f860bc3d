//! Implicit schemes on all-pairs gravitation: the Newton matrix M − h²K is dense, so the
//! direct solver switches to faer's dense factorization (reported as
//! `LinearSolverKind::Dense`), analyses the pattern once, and reproduces the sparse solver's
//! steps; implicit midpoint conserves linear momentum to the Newton tolerance.

use stiff::force::Gravitation;
use stiff::integrator::implicit::{BackwardEuler, ImplicitMidpoint, NewtonOptions};
use stiff::integrator::{Integrator, StepStats};
use stiff::linsolve::LinearSolverKind;
use stiff::nbody::ClusterOptions;
use stiff::system::ParticleSystem;

/// 40 bodies in 3D: 120 free DOFs (≥ DENSE_MIN_DIM = 64), every pair coupled, so the pattern
/// is 100% full.
fn cluster() -> ParticleSystem<3> {
    let bodies = ClusterOptions::default().n(40).speed(0.3).seed(4).bodies::<3>().unwrap();
    bodies.system(vec![Box::new(Gravitation::new(1.0, 0.1))]).unwrap()
}

fn run(integrator: &mut dyn Integrator<3>, steps: usize, h: f64) -> (ParticleSystem<3>, StepStats) {
    let mut sys = cluster();
    let mut total = StepStats::default();
    for _ in 0..steps {
        total.accumulate(&sys.step(integrator, h).unwrap());
    }
    (sys, total)
}

#[test]
fn dense_patterns_are_factorized_dense_and_match_the_sparse_solver() {
    let mut sys = cluster();
    let pattern = sys.model_mut().pattern();
    assert_eq!(pattern.nnz(), pattern.dim() * pattern.dim(), "all-pairs pattern is full");

    let tight = NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-13).update_rtol(1e-12);
    let (dense, stats) = run(&mut BackwardEuler::new(tight), 5, 0.05);
    assert_eq!(stats.linear_solver, Some(LinearSolverKind::Dense));
    assert_eq!(stats.symbolic_analyses, 1, "the dense storage is sized once for the pattern");
    assert!(stats.factorizations >= 5, "{stats:?}");

    let sparse_options = tight.dense_fraction(2.0);
    let (sparse, stats) = run(&mut BackwardEuler::new(sparse_options), 5, 0.05);
    assert!(matches!(
        stats.linear_solver,
        Some(LinearSolverKind::Cholesky | LinearSolverKind::Ldlt | LinearSolverKind::Lu)
    ));
    let max_diff = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        a.iter().zip(b).flat_map(|(p, q)| (0..3).map(move |r| (p[r] - q[r]).abs())).fold(0.0, f64::max)
    };
    let (dx, dv) = (max_diff(dense.positions(), sparse.positions()), max_diff(dense.velocities(), sparse.velocities()));
    println!("dense vs sparse: max |Δx| = {dx:.2e} m, max |Δv| = {dv:.2e} m/s");
    assert!(dv < 1e-10, "velocities differ by {dv:e}");
    for (p, q) in dense.positions().iter().zip(sparse.positions()) {
        for r in 0..3 {
            // Both solve every Newton system to round-off and stop on the same tests, so the
            // steps agree to the tight Newton tolerance (relative 1e-12) times a few steps
            // (measured: identical — Newton's last corrections are far below an ulp of v).
            assert!((p[r] - q[r]).abs() < 1e-10, "{p:?} vs {q:?}");
        }
    }
}

#[test]
fn implicit_midpoint_on_a_cluster_conserves_momentum_with_the_dense_solver() {
    let options = NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-13);
    let mut im = ImplicitMidpoint::new(options);
    let p0 = cluster().momentum();
    let (sys, stats) = run(&mut im, 20, 0.02);
    assert_eq!(stats.linear_solver, Some(LinearSolverKind::Dense));
    let p = sys.momentum();
    let scale: f64 = sys
        .velocities()
        .iter()
        .zip(sys.model().masses())
        .map(|(v, m)| m * v.iter().map(|c| c * c).sum::<f64>().sqrt())
        .sum();
    println!("ΔP = {:?}, Σm|v| = {scale:.3e}", (0..3).map(|r| p[r] - p0[r]).collect::<Vec<_>>());
    for r in 0..3 {
        // Σf = 0 makes every Newton update momentum-neutral up to the residual left, ≤ 1e-13
        // (mass-weighted m/s) per step, plus rounding: 1e-12 of Σ m|v| over 20 steps.
        assert!((p[r] - p0[r]).abs() < 1e-12 * scale, "ΔP = {:e} (scale {scale:e})", p[r] - p0[r]);
    }
}
