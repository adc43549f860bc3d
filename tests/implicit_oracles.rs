//! Implicit schemes against the exact oracles of docs/oracles.md.

mod common;

use approx::assert_relative_eq;
use common::oscillator;
use stiff::force::{ZeroLengthSpring, ZeroLengthSprings};
use stiff::prelude::*;

/// y' = a·y as a particle of mass m under linear drag c: m·v' = −c·v, a = −c/m.
fn drag_particle(a: f64) -> ParticleSystem<1> {
    let mut sys = ParticleSystem::<1>::new();
    sys.add_particle([0.0], [1.0], 1.0).unwrap();
    sys.add_force(Box::new(Drag::<1>::new(-a))).unwrap();
    sys
}

fn velocity_after_one_step(integrator: &mut dyn Integrator<1>, a: f64, h: f64) -> f64 {
    let mut sys = drag_particle(a);
    sys.step(integrator, h).unwrap();
    sys.velocities()[0][0]
}

#[test]
fn stiff_decay_amplification_factors_are_exact() {
    let (a, h) = (-1e6, 1.0);
    let z = a * h;
    // Exact up to a few roundings of the 1×1 solve: 4 ulps.
    let ulps = 4.0 * f64::EPSILON;
    let be = velocity_after_one_step(&mut BackwardEuler::default(), a, h);
    assert_relative_eq!(be, 1.0 / (1.0 - z), max_relative = ulps);
    let mid = velocity_after_one_step(&mut ImplicitMidpoint::default(), a, h);
    assert_relative_eq!(mid, (1.0 + z / 2.0) / (1.0 - z / 2.0), max_relative = ulps);
    let lin = velocity_after_one_step(&mut LinearizedBackwardEuler::default(), a, h);
    assert_relative_eq!(lin, 1.0 / (1.0 - z), max_relative = ulps);
    // Far past any explicit limit (forward Euler needs |z| ≤ 2): decays, never grows.
    assert!(be > 0.0 && be < 1e-5);
}

#[test]
fn bdf2_on_stiff_decay_follows_its_recurrence() {
    // After the backward-Euler starter, (3/2 − z)·y_{n+1} = 2·y_n − y_{n−1}/2 on y' = a·y.
    let (a, h) = (-1e6, 1.0);
    let z = a * h;
    let mut sys = drag_particle(a);
    let mut bdf2 = Bdf2::default();
    let mut ys = vec![1.0];
    for _ in 0..4 {
        sys.step(&mut bdf2, h).unwrap();
        ys.push(sys.velocities()[0][0]);
    }
    assert_relative_eq!(ys[1], 1.0 / (1.0 - z), max_relative = 4.0 * f64::EPSILON);
    for n in 1..4 {
        let expected = (2.0 * ys[n] - 0.5 * ys[n - 1]) / (1.5 - z);
        // Each step is one 1×1 solve from exact inputs: a few ulps.
        assert_relative_eq!(ys[n + 1], expected, max_relative = 8.0 * f64::EPSILON);
    }
}

fn oscillator_energy(sys: &ParticleSystem<1>, k: f64, m: f64) -> f64 {
    let (x, v) = (sys.positions()[0][0], sys.velocities()[0][0]);
    0.5 * m * v * v + 0.5 * k * x * x
}

#[test]
fn backward_euler_energy_decays_by_exactly_one_over_one_plus_theta_squared() {
    let (k, m) = (400.0, 1.0); // ω = 20
    for theta in [0.1, 1.0, 10.0] {
        let h = theta / 20.0;
        let mut sys = oscillator(k, m, 1.0, 0.5);
        // A purely relative tolerance: the energy falls by 1e-40 over the run, below any
        // absolute tolerance in m/s.
        let mut be = BackwardEuler::new(common::relative_only());
        let mut e = oscillator_energy(&sys, k, m);
        for _ in 0..20 {
            sys.step(&mut be, h).unwrap();
            let e1 = oscillator_energy(&sys, k, m);
            // One linear solve per step: rounding of a few operations, 1e-13 relative.
            assert_relative_eq!(e1 / e, 1.0 / (1.0 + theta * theta), max_relative = 1e-13);
            e = e1;
        }
    }
}

#[test]
fn implicit_midpoint_conserves_linear_spring_energy_over_ten_thousand_steps() {
    // A chain of 4 particles on zero-length springs, ends anchored: linear, several modes.
    let mut sys = ParticleSystem::<2>::new();
    let mut ps = Vec::new();
    for i in 0..4 {
        ps.push(sys.add_particle([i as f64, 0.3 * i as f64], [0.1 * i as f64, -0.2], 1.0 + 0.5 * i as f64).unwrap());
    }
    let k = 100.0;
    let mut springs = ZeroLengthSprings::default();
    for w in ps.windows(2) {
        springs.add(ZeroLengthSpring { i: w[0], j: w[1], stiffness: k });
    }
    let mut anchors = AnchorSprings::default();
    anchors.add(AnchorSpring { particle: ps[0], anchor: [-1.0, 0.0], stiffness: k });
    anchors.add(AnchorSpring { particle: ps[3], anchor: [5.0, 0.0], stiffness: 2.0 * k });
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(anchors)).unwrap();
    // hω = 10 for the fastest mode: ω_max² ≤ λ_max(M⁻¹K); estimate it by power iteration on the
    // assembled K. A bound from Gershgorin: ω_max² ≤ max_i Σ_j |K_ij| / m_i.
    let (kmat, _) = sys.jacobians();
    let masses: Vec<f64> = sys.model().masses().to_vec();
    let n = kmat.nrows();
    let mut x = vec![1.0; n];
    let mut lambda = 0.0;
    for _ in 0..500 {
        let mut y = vec![0.0; n];
        for (row, col, val) in kmat.triplet_iter() {
            y[row] -= val * x[col] / masses[row / 2];
        }
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        lambda = norm / x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x = y.iter().map(|v| v / norm).collect();
    }
    let h = 10.0 / lambda.sqrt();
    let mut mid = ImplicitMidpoint::default();
    let e0 = sys.energy().mechanical();
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        sys.step(&mut mid, h).unwrap();
        worst = worst.max((sys.energy().mechanical() / e0 - 1.0).abs());
    }
    println!("implicit midpoint, hω_max = 10, 10⁴ steps: max relative energy drift {worst:.2e}");
    // The requirement: 1e-10 relative (round-off random walk over 10⁴ steps is ~1e-13).
    assert!(worst < 1e-10, "relative energy drift {worst:e}");
}

/// Dominant root modulus squared |ξ₁|² of (3/2 − z)ξ² − 2ξ + 1/2 = 0 at z = iθ, by complex
/// arithmetic on ξ = (2 ± √(1 + 2z))/(3 − 2z).
fn bdf2_dominant_modulus_squared(theta: f64) -> f64 {
    let (re, im) = (1.0, 2.0 * theta); // 1 + 2z
    let r = (re * re + im * im).sqrt();
    let (sr, si) = (((r + re) / 2.0).sqrt(), (((r - re) / 2.0).sqrt()).copysign(im));
    let den2 = 9.0 + 4.0 * theta * theta; // |3 − 2iθ|²
    let plus = ((2.0 + sr).powi(2) + si * si) / den2;
    let minus = ((2.0 - sr).powi(2) + si * si) / den2;
    plus.max(minus)
}

#[test]
fn bdf2_energy_ratio_matches_dominant_root() {
    // docs/oracles.md: dominant |ξ|² per step on the undamped oscillator.
    let table = [(0.1, 0.999951), (0.5, 0.980895), (1.0, 0.871088), (2.0, 0.581002), (10.0, 0.090450)];
    for (theta, tabulated) in table {
        // ω = 1: E = ½(v² + x²) = ½|v − i·x|², and v − i·x is one complex mode that BDF2 steps
        // with the scalar recurrence at z = −iθ: E_{n+1}/E_n → |ξ₁|² once the subdominant root
        // has died out (|ξ₂/ξ₁|⁸⁰ < 1e-20 for every θ here).
        let mut sys = oscillator(1.0, 1.0, 1.0, 0.0);
        // The energy falls to 1e-84 at θ = 10: relative tolerances only.
        let mut bdf2 = Bdf2::new(common::relative_only());
        let mut e = sys.energy().mechanical();
        let mut ratio = 0.0;
        for _ in 0..80 {
            sys.step(&mut bdf2, theta).unwrap();
            let e1 = sys.energy().mechanical();
            ratio = e1 / e;
            e = e1;
        }
        let exact = bdf2_dominant_modulus_squared(theta);
        println!("BDF2 θ = {theta}: E ratio {ratio:.9}, |ξ₁|² = {exact:.9}, docs/oracles.md {tabulated}");
        // Linear scene, one exact solve per step: only rounding, amplified by nothing.
        assert_relative_eq!(ratio, exact, max_relative = 1e-10);
        // The table has six significant digits.
        assert_relative_eq!(ratio, tabulated, max_relative = 1e-5);
    }
}
