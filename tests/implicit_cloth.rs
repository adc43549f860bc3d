//! Backward Euler on the stiff hanging cloth: stability, energy, pins, indefinite systems.

mod common;

use common::{cloth, cloth_scaled};
use stiff::linsolve::LinearSolverKind;
use stiff::prelude::*;
use stiff::state::ParticleKind;

#[test]
fn hanging_cloth_backward_euler_is_stable_dissipative_and_keeps_pins() {
    let (n, k, h): (usize, f64, f64) = (32, 1e6, 1.0 / 30.0);
    let mut sys = cloth(n, k, 0.1);
    let pinned: Vec<usize> =
        (0..sys.len()).filter(|&p| matches!(sys.model().kinds()[p], ParticleKind::Pinned)).collect();
    assert_eq!(pinned.len(), 2);
    let pin_positions: Vec<[f64; 3]> = pinned.iter().map(|&p| sys.positions()[p]).collect();
    // Some steps near the end (cloth nearly at rest, compressed bend springs) sit close to a
    // buckling bifurcation where Newton converges slowly; the (default) adaptive mode halves them.
    let mut be = BackwardEuler::default();
    let e0 = sys.energy().balance();
    // Round-off of energies summed over ~6000 springs and ~1000 particles of order 1 J.
    let roundoff = 1e-9;
    let mut total = StepStats::default();
    let mut worst_rise = f64::NEG_INFINITY;
    let steps = (10.0 / h).round() as usize;
    for _ in 0..steps {
        let stats = sys.step(&mut be, h).unwrap();
        total.accumulate(&stats);
        let e = sys.energy();
        assert!(e.kinetic.is_finite() && e.potential.is_finite());
        worst_rise = worst_rise.max(e.balance() - e0);
        assert!(e.balance() <= e0 + roundoff, "t = {}: balance rose by {:e} J", sys.time(), e.balance() - e0);
        for (&p, x) in pinned.iter().zip(&pin_positions) {
            assert_eq!(&sys.positions()[p], x, "pinned particle {p} moved");
            assert_eq!(sys.velocities()[p], [0.0; 3]);
        }
    }
    let e = sys.energy();
    println!(
        "cloth n = {n}, k = {k:e}, h = 1/30, {steps} steps: {:.2} Newton iterations/step, {} factorizations, \
         {} indefinite fallbacks, {} halvings, {} backtracks; balance change {:.3e} J (max {:.3e}), \
         kinetic {:.3e} J, dissipated {:.3e} J",
        total.newton_iterations as f64 / steps as f64,
        total.factorizations,
        total.indefinite_fallbacks,
        total.step_halvings,
        total.line_search_backtracks,
        e.balance() - e0,
        worst_rise,
        e.kinetic,
        e.dissipated,
    );
    assert!((sys.time() - 10.0).abs() < 1e-9);
    // The cloth fell: gravity's potential went down (z < 0), which BE and drag dissipated.
    assert!(e.potential < e0 - 1.0);
    assert_eq!(total.damping_assemblies, total.jacobian_assemblies, "drag makes the scene velocity dependent");
}

#[test]
fn compressed_cloth_takes_the_indefinite_path_and_converges() {
    // Every spring's rest length is longer than its current length (0.2 %): compressed, so the
    // cross term −k(1 − L/ℓ)(I − d̂d̂ᵀ) makes A = M − h²K indefinite once h²k(L/ℓ − 1) exceeds
    // m (docs/oracles.md): here 1111·0.002 ≫ 1/256.
    let (n, k, h): (usize, f64, f64) = (16, 1e6, 1.0 / 30.0);
    let mut sys = cloth_scaled(n, k, 0.1, 1.002);
    let mut be = BackwardEuler::default();
    let mut total = StepStats::default();
    for _ in 0..3 {
        let stats = sys.step(&mut be, h).unwrap();
        total.accumulate(&stats);
    }
    println!(
        "compressed cloth: {} iterations, {} factorizations, {} indefinite fallbacks, last solver {:?}, {} halvings",
        total.newton_iterations,
        total.factorizations,
        total.indefinite_fallbacks,
        total.linear_solver,
        total.step_halvings
    );
    assert!(total.indefinite_fallbacks > 0, "Cholesky never failed on a compressed cloth");
    assert!(sys.positions().iter().all(|p| p.iter().all(|c| c.is_finite())));

    // Projected spring Jacobians keep A definite: Cholesky always applies.
    let mut sys = cloth_scaled(n, k, 0.1, 1.002);
    let options = NewtonOptions::default().project_definite(true);
    let mut be = BackwardEuler::new(options);
    for _ in 0..3 {
        let stats = sys.step(&mut be, h).unwrap();
        assert_eq!(stats.indefinite_fallbacks, 0);
        assert!(stats.factorizations > 0);
        assert_eq!(stats.linear_solver, Some(LinearSolverKind::Cholesky));
    }
}
