//! The standard scenes against what is known about them exactly: the oscillator bank's
//! closed-form solution, the chain's spectrum, pinned corners that stay put, total masses,
//! momentum of the free jelly, and stability of the run sections the generators write.

use nalgebra_sparse::CscMatrix;
use stiff::prelude::*;
use stiff::scene::library::{
    chain_highest_frequency, hanging_cloth, jelly_cube, stiff_chain, BankOptions, ChainOptions, ClothOptions,
    JellyOptions, OscillatorBank, StandardScene,
};
use stiff::scene::SceneFile;

/// Largest eigenvalue of the symmetric positive semi-definite `a` by power iteration, as the
/// Rayleigh quotient of the final iterate.
fn largest_eigenvalue(a: &CscMatrix<f64>, iterations: usize) -> f64 {
    let n = a.nrows();
    let mut x: Vec<f64> = (0..n).map(|k| if k % 2 == 0 { 1.0 } else { -1.0 } + 0.3 * (k as f64).sin()).collect();
    let mut y = vec![0.0; n];
    let apply = |x: &[f64], y: &mut [f64]| {
        y.fill(0.0);
        for (i, j, v) in a.triplet_iter() {
            y[i] += v * x[j];
        }
    };
    for _ in 0..iterations {
        apply(&x, &mut y);
        let norm = y.iter().map(|c| c * c).sum::<f64>().sqrt();
        x.iter_mut().zip(&y).for_each(|(xi, yi)| *xi = yi / norm);
    }
    apply(&x, &mut y);
    x.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>() / x.iter().map(|c| c * c).sum::<f64>()
}

/// ω_max = √λ_max(M⁻¹(−K)) for a scene whose free particles all have mass `m`.
fn highest_frequency(sys: &mut ParticleSystem<3>, m: f64) -> f64 {
    let (k, _) = sys.jacobians();
    let minus_k = -k;
    (largest_eigenvalue(&minus_k, 2000) / m).sqrt()
}

#[test]
fn oscillator_bank_matches_its_exact_solution_with_rk4() {
    for (dimension, t_end) in [(3, 0.2), (2, 0.1)] {
        let bank = OscillatorBank::new(&BankOptions::default().dimension(dimension));
        let scene = bank.scene();
        let h = 1e-5;
        let err_x;
        let err_v;
        if dimension == 3 {
            let (mut sys, _) = scene.build::<3>().unwrap();
            sys.run_until(&mut Rk4::default(), h, t_end, |_, _| {}).unwrap();
            (err_x, err_v) = max_errors(&bank, sys.time(), sys.state().positions_flat(), sys.state().velocities_flat());
        } else {
            let (mut sys, _) = scene.build::<2>().unwrap();
            sys.run_until(&mut Rk4::default(), h, t_end, |_, _| {}).unwrap();
            (err_x, err_v) = max_errors(&bank, sys.time(), sys.state().positions_flat(), sys.state().velocities_flat());
        }
        // RK4's global phase error on an oscillator is ω·T·(hω)⁴/120 relative to the amplitude;
        // for ω = 1000 rad/s, h = 1e-5, T = 0.2 that is 1.7e-8 of the velocity amplitude 0.1 m/s
        // (1.7e-9 m/s) and of the displacement amplitude 1e-4 m; the issue asks for 1e-8.
        assert!(err_x < 1e-8, "{dimension}D position error {err_x:e}");
        assert!(err_v < 1e-8, "{dimension}D velocity error {err_v:e}");
    }
}

fn max_errors(bank: &OscillatorBank, t: f64, x: &[f64], v: &[f64]) -> (f64, f64) {
    let (xe, ve) = bank.exact(t);
    let max_diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    (max_diff(x, &xe), max_diff(v, &ve))
}

#[test]
fn oscillator_bank_exact_solution_starts_at_the_scene_and_spans_the_frequencies() {
    let bank = OscillatorBank::new(&BankOptions::default());
    let scene = bank.scene();
    let (x0, v0) = bank.exact(0.0);
    let flat = |f: fn(&stiff::scene::ParticleSpec) -> Vec<f64>| scene.particles.iter().flat_map(f).collect::<Vec<_>>();
    assert_eq!(x0, flat(|p| p.position.clone()));
    assert_eq!(v0, flat(|p| p.velocity.clone().unwrap()));
    let w = bank.omegas();
    assert_eq!(w.len(), 16);
    // Log-spaced from 1 to 1000 rad/s (powf rounding: a few ulps).
    assert!((w[0] - 1.0).abs() < 1e-12 && (w[15] - 1000.0).abs() < 1e-9, "{w:?}");
    // Each oscillator is alone on its anchor, so the frequency bound is exact.
    assert!((scene.frequency_bound() - 1000.0).abs() < 1e-9);
}

#[test]
fn cloth_pinned_corners_never_move() {
    let n = 8;
    let scene = hanging_cloth(&ClothOptions::default().n(n));
    for kind in [IntegratorKind::SymplecticEuler, IntegratorKind::Rk4, IntegratorKind::VelocityVerlet] {
        let (mut sys, run) = scene.build::<3>().unwrap();
        // The corners of the edge y = 1.
        let (a, b) = (n * (n - 1), n * n - 1);
        let corners = [sys.positions()[a], sys.positions()[b]];
        let mut integrator = kind.build::<3>();
        sys.run_until(integrator.as_mut(), run.dt, 0.05, |s, _| {
            // Pinned particles have ẋ = 0 in every scheme: their coordinates are never changed.
            assert_eq!([s.positions()[a], s.positions()[b]], corners, "{kind}");
            assert_eq!([s.velocities()[a], s.velocities()[b]], [[0.0; 3]; 2], "{kind}");
        })
        .unwrap();
        assert!(sys.positions()[0][2] < -1e-3, "{kind}: the free edge falls");
    }
}

#[test]
fn generated_scenes_weigh_one_kilogram() {
    let scenes: Vec<(String, SceneFile)> = StandardScene::ALL
        .iter()
        .flat_map(|&s| [None, Some(3), Some(7)].map(|size| (format!("{} {size:?}", s.name()), s.scene(size))))
        .collect();
    for (name, scene) in scenes {
        // Sum of N equal shares 1/N: N roundings of relative size 2⁻⁵³.
        assert!((scene.total_mass() - 1.0).abs() < 1e-12, "{name}: {}", scene.total_mass());
    }
}

#[test]
fn chain_highest_frequency_matches_its_stiffness_matrix() {
    let opts = ChainOptions::default().n(12);
    let (mut sys, _) = stiff_chain(&opts).build::<3>().unwrap();
    let measured = highest_frequency(&mut sys, opts.mass / opts.n as f64);
    let formula = chain_highest_frequency(&opts);
    // Power iteration with 2000 steps at eigenvalue ratio 0.9 is converged to round-off.
    assert!((measured - formula).abs() < 1e-9 * formula, "measured {measured}, formula {formula}");
    let bound = stiff_chain(&opts).frequency_bound();
    assert!(bound >= formula && bound < 1.01 * formula, "bound {bound}, exact {formula}");
}

#[test]
fn frequency_bound_bounds_the_cloth_spectrum() {
    let opts = ClothOptions::default().n(6);
    let scene = hanging_cloth(&opts);
    let (mut sys, run) = scene.build::<3>().unwrap();
    let measured = highest_frequency(&mut sys, opts.mass / 36.0);
    let bound = scene.frequency_bound();
    assert!(measured <= bound, "ω_max {measured} above the bound {bound}");
    // The generated step keeps h·ω_max ≤ 1, inside the symplectic schemes' limit of 2.
    assert!(run.dt * measured <= 1.0, "h ω_max = {}", run.dt * measured);
}

#[test]
fn jelly_momentum_changes_only_by_gravity() {
    let opts = JellyOptions::default().m(3);
    let (mut sys, run) = jelly_cube(&opts).build::<3>().unwrap();
    assert!(sys.momentum().iter().all(|p| p.abs() < 1e-15));
    let mut integrator = run.integrator.build::<3>();
    sys.run_until(integrator.as_mut(), run.dt, 0.1, |_, _| {}).unwrap();
    let p = sys.momentum();
    let expected = [0.0, 0.0, -opts.gravity * opts.mass * sys.time()];
    // Spring forces cancel pairwise; what is left is rounding of ~10³ terms per step over
    // ~10² steps, far below 1e-12 kg·m/s.
    for r in 0..3 {
        assert!((p[r] - expected[r]).abs() < 1e-12, "momentum {p:?}, expected {expected:?}");
    }
    // It wobbles: the springs are no longer at rest.
    assert!(sys.energy().potential > 0.0 || sys.positions().iter().any(|x| x[2] < -0.5));
}

#[test]
fn generated_run_sections_are_stable() {
    for &kind in StandardScene::ALL {
        let scene = kind.scene(Some(4));
        let (mut sys, run) = scene.build::<3>().unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
        let e0 = sys.energy();
        let mut integrator = run.integrator.build::<3>();
        sys.run_until(integrator.as_mut(), run.dt, run.t_end.min(0.3), |_, _| {})
            .unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
        let e1 = sys.energy();
        let scale = [e0, e1].iter().map(|e| e.kinetic.abs() + e.potential.abs()).fold(0.0, f64::max);
        // At hω ≤ 1 the schemes' energy errors are bounded fractions of the energy; an
        // unstable step would grow it by orders of magnitude within the run.
        assert!((e1.balance() - e0.balance()).abs() <= 0.5 * scale, "{}: {e0:?} -> {e1:?}", kind.name());
    }
}
