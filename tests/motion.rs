//! Zeroth-order motion: heart curve, closure curves and keyframes as kinematic trajectories.

use std::f64::consts::PI;
use std::sync::Arc;

use approx::assert_relative_eq;
use stiff::force::{ZeroLengthSpring, ZeroLengthSprings};
use stiff::motion::{check_derivative, heart_curve, CurvePath, Interpolation, Keyframes, MotionError, HEART_PERIOD};
use stiff::prelude::*;
use stiff::state::Trajectory;

// Derivative checks: central differences with δ = 1e-5 are accurate to ~1e-9 relative on these
// O(1..100) curves, so 1e-6 passes a right derivative and fails a wrong one by orders of magnitude.
const FD_TOL: f64 = 1e-6;

#[test]
fn heart_curve_known_points() {
    // s = 0: x = 0, y = 13 − 5 − 2 − 1 = 5; s = π/2: x = 16, y = 0 + 5 − 0 − 1 = 4;
    // s = π: x = 0, y = −13 − 5 + 2 − 1 = −17. Tolerance: a few ulps of 17.
    let p0: [f64; 2] = heart_curve(0.0);
    let p1: [f64; 2] = heart_curve(PI / 2.0);
    let p2: [f64; 2] = heart_curve(PI);
    assert_relative_eq!(p0[..], [0.0, 5.0][..], epsilon = 1e-13);
    assert_relative_eq!(p1[..], [16.0, 4.0][..], epsilon = 1e-13);
    assert_relative_eq!(p2[..], [0.0, -17.0][..], epsilon = 1e-13);
    // Closed: one period later the curve is back (to rounding of sin/cos at 2π).
    let p3: [f64; 3] = heart_curve(HEART_PERIOD + 0.3);
    let p4: [f64; 3] = heart_curve(0.3);
    assert_relative_eq!(p3[..], p4[..], epsilon = 1e-12);
    assert_eq!(p3[2], 0.0);
}

#[test]
fn heart_path_velocity_is_the_derivative() {
    let heart = CurvePath::<2, _, _>::heart()
        .with_rate(2.0 * PI / 3.0)
        .unwrap()
        .with_scale(0.05)
        .unwrap()
        .with_offset([1.0, -2.0])
        .unwrap()
        .with_start(0.4)
        .unwrap();
    check_derivative(&heart, 0.0, 3.0, 97, FD_TOL).unwrap();
    // Position applies start, rate, scale, offset in that order.
    let t = 0.7;
    let g: [f64; 2] = heart_curve(0.4 + 2.0 * PI / 3.0 * t);
    assert_eq!(heart.position(t), [1.0 + 0.05 * g[0], -2.0 + 0.05 * g[1]]);
}

#[test]
fn check_derivative_rejects_a_wrong_derivative() {
    // A helix whose z-derivative is off by a factor 2.
    let wrong = CurvePath::new(|s: f64| [s.cos(), s.sin(), s], |s: f64| [-s.sin(), s.cos(), 2.0]);
    let err = check_derivative(&wrong, 0.0, 1.0, 5, FD_TOL).unwrap_err();
    assert!(matches!(err, MotionError::DerivativeMismatch { component: 2, .. }), "{err}");
    let right = CurvePath::new(|s: f64| [s.cos(), s.sin(), s], |s: f64| [-s.sin(), s.cos(), 1.0]);
    check_derivative(&right, 0.0, 10.0, 50, FD_TOL).unwrap();
}

#[test]
fn curve_setters_reject_non_finite() {
    let c = CurvePath::<2, _, _>::heart();
    assert!(matches!(c.with_rate(f64::NAN), Err(MotionError::NonFinite { quantity: "rate", .. })));
    assert!(matches!(c.with_scale(f64::INFINITY), Err(MotionError::NonFinite { quantity: "scale", .. })));
    assert!(matches!(c.with_offset([0.0, f64::NAN]), Err(MotionError::NonFinite { index: 1, .. })));
}

fn sample_keys() -> (Vec<f64>, Vec<[f64; 2]>) {
    // Unevenly spaced, with a turn, so that Catmull–Rom tangents differ from segment slopes.
    (vec![-1.0, 0.0, 0.5, 2.0, 2.25], vec![[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [2.0, -1.0], [0.0, 0.5]])
}

#[test]
fn keyframes_pass_through_every_key() {
    let (times, points) = sample_keys();
    for interp in [Interpolation::Linear, Interpolation::CatmullRom] {
        let k = Keyframes::new(times.clone(), points.clone(), interp).unwrap();
        for (t, p) in times.iter().zip(&points) {
            // Exact: at s = 0 (and s = 1 for the last key) the basis weights are exactly 0 and 1.
            assert_eq!(k.position(*t), *p, "{interp:?} at t = {t}");
        }
        // Held outside the range, at rest.
        assert_eq!(k.position(-5.0), points[0]);
        assert_eq!(k.velocity(-5.0), [0.0; 2]);
        assert_eq!(k.position(9.0), points[4]);
        assert_eq!(k.velocity(9.0), [0.0; 2]);
    }
}

#[test]
fn keyframe_velocity_is_the_derivative_between_keys() {
    let (times, points) = sample_keys();
    for interp in [Interpolation::Linear, Interpolation::CatmullRom] {
        let k = Keyframes::new(times.clone(), points.clone(), interp).unwrap();
        for w in times.windows(2) {
            // Samples strictly inside each segment (kinks of linear keys are at the keys).
            check_derivative(&k, w[0] + 1e-3, w[1] - 1e-3, 7, FD_TOL).unwrap();
        }
    }
}

/// Largest jump of the velocity across the interior keys, relative to its size.
fn velocity_jump_at_keys(k: &Keyframes<2>) -> f64 {
    let times = k.times();
    let mut worst: f64 = 0.0;
    for &t in &times[1..times.len() - 1] {
        let eps = 1e-9;
        let (before, after) = (k.velocity(t - eps), k.velocity(t));
        for c in 0..2 {
            worst = worst.max((before[c] - after[c]).abs() / (1.0 + after[c].abs()));
        }
    }
    worst
}

#[test]
fn catmull_rom_is_c1_and_linear_is_not() {
    let (times, points) = sample_keys();
    let cr = Keyframes::new(times.clone(), points.clone(), Interpolation::CatmullRom).unwrap();
    // 1e-9 before the key the velocity differs by |p''|·1e-9 ≲ 1e-7 (|p''| ≲ 100 here): 1e-6 is C¹.
    assert!(velocity_jump_at_keys(&cr) < 1e-6, "jump {}", velocity_jump_at_keys(&cr));
    // At each key the velocity equals the Catmull–Rom tangent (p_{i+1} − p_{i−1})/(t_{i+1} − t_{i−1}).
    let m2 = [(2.0 - 1.0) / 2.0, (-1.0 - 2.0) / 2.0];
    assert_relative_eq!(cr.velocity(0.5)[..], m2[..], max_relative = 1e-14);
    let lin = Keyframes::new(times, points, Interpolation::Linear).unwrap();
    // Linear keys turn by O(1) at every key: the same check sees the jump.
    assert!(velocity_jump_at_keys(&lin) > 0.1);
}

#[test]
fn catmull_rom_reproduces_uniform_motion() {
    // Keys sampled from p(t) = a + u·t at uneven times: every tangent is u, so the Hermite
    // cubic is exactly the line (to rounding of the weights, ~1e-15 relative).
    let (a, u) = ([0.5, -1.0, 2.0], [0.3, 0.7, -1.1]);
    let times = vec![0.0, 0.3, 1.0, 1.1, 2.5];
    let pts = times.iter().map(|&t| std::array::from_fn(|c| a[c] + u[c] * t)).collect();
    let k = Keyframes::<3>::new(times, pts, Interpolation::CatmullRom).unwrap();
    for i in 0..=50 {
        let t = 2.5 * i as f64 / 50.0;
        let exact: [f64; 3] = std::array::from_fn(|c| a[c] + u[c] * t);
        assert_relative_eq!(k.position(t)[..], exact[..], epsilon = 1e-14);
        assert_relative_eq!(k.velocity(t)[..], u[..], epsilon = 1e-13);
    }
}

#[test]
fn keyframe_errors() {
    let lin = Interpolation::Linear;
    assert_eq!(Keyframes::<1>::new(vec![0.0], vec![[1.0]], lin), Err(MotionError::TooFewKeys { count: 1 }));
    assert_eq!(
        Keyframes::<1>::new(vec![0.0, 1.0], vec![[1.0]], lin),
        Err(MotionError::LengthMismatch { times: 2, positions: 1 })
    );
    assert_eq!(
        Keyframes::<1>::new(vec![0.0, 2.0, 1.0], vec![[0.0], [1.0], [2.0]], lin),
        Err(MotionError::NotIncreasing { index: 2, previous: 2.0, time: 1.0 })
    );
    // Equal times are not strictly increasing either.
    assert!(matches!(
        Keyframes::<1>::new(vec![0.0, 1.0, 1.0], vec![[0.0], [1.0], [2.0]], lin),
        Err(MotionError::NotIncreasing { index: 2, .. })
    ));
    assert!(matches!(
        Keyframes::<1>::new(vec![0.0, f64::NAN], vec![[0.0], [1.0]], lin),
        Err(MotionError::NonFinite { index: 1, quantity: "time", .. })
    ));
    assert!(matches!(
        Keyframes::<2>::new(vec![0.0, 1.0], vec![[0.0, 0.0], [1.0, f64::INFINITY]], lin),
        Err(MotionError::NonFinite { index: 1, quantity: "position", .. })
    ));
    // The message names the key.
    let e = Keyframes::<1>::new(vec![0.0, 2.0, 1.0], vec![[0.0], [1.0], [2.0]], lin).unwrap_err();
    assert_eq!(e.to_string(), "key 2 has time 1, not after key 1 at time 2");
}

/// A unit mass on a zero-length spring (k) to a kinematic particle moving on keyframes sampled
/// from p(t) = p₀ + u·t. Relative to the driver the mass is a harmonic oscillator:
/// x(t) = p₀ + u·t + d·cos ωt + ((v₀ − u)/ω)·sin ωt with ω = √k, d = x₀ − p₀.
fn keyframe_driven_spring(h: f64, t_end: f64) -> (f64, [f64; 3], [f64; 3]) {
    let (p0, u, k) = ([0.0, 1.0, 0.0], [0.5, 0.0, -0.25], 4.0);
    // The keys run past t_end: the step's accumulated time may overshoot t_end by an ulp, and
    // past the last key the driver would be held at rest.
    let times = vec![0.0, 0.4, 1.0, 1.7, 2.6];
    let pts = times.iter().map(|&t| std::array::from_fn(|c| p0[c] + u[c] * t)).collect();
    let keys = Keyframes::new(times, pts, Interpolation::CatmullRom).unwrap();
    let mut sys = ParticleSystem::<3>::new();
    let driver = sys.add_kinematic(Arc::new(keys)).unwrap();
    let (x0, v0) = ([0.2, 1.0, 0.1], [0.0, 0.3, 0.0]);
    let mass = sys.add_particle(x0, v0, 1.0).unwrap();
    sys.add_force(Box::new(ZeroLengthSprings::from_springs(vec![ZeroLengthSpring {
        i: driver,
        j: mass,
        stiffness: k,
    }])))
    .unwrap();
    let mut rk4 = Rk4::default();
    sys.run_until(&mut rk4, h, t_end, |_, _| {}).unwrap();
    let w = k.sqrt();
    let exact: [f64; 3] = std::array::from_fn(|c| {
        p0[c] + u[c] * t_end + (x0[c] - p0[c]) * (w * t_end).cos() + (v0[c] - u[c]) / w * (w * t_end).sin()
    });
    // The kinematic particle sits on its path with its exact velocity.
    // (Tangents are difference quotients of sampled keys: equal to u up to rounding.)
    assert_relative_eq!(sys.velocities()[driver][..], u[..], epsilon = 1e-14);
    let err = (0..3).map(|c| (sys.positions()[mass][c] - exact[c]).abs()).fold(0.0, f64::max);
    (err, sys.positions()[driver], exact)
}

#[test]
fn spring_driven_by_keyframes_matches_the_exact_solution_at_rk4_order() {
    let (e1, driver, _) = keyframe_driven_spring(0.02, 2.0);
    let (e2, _, _) = keyframe_driven_spring(0.01, 2.0);
    // The driver is on its straight path p₀ + u·t.
    assert_relative_eq!(driver[..], [1.0, 1.0, -0.5][..], epsilon = 1e-14);
    // RK4 global error ~ θ⁴·ω·t·|d|/120 (θ = hω = 0.04, phase error of the oscillation):
    // ≈ 2e-8 here (measured 2.7e-8); 1e-7 fails on any lost order.
    assert!(e1 < 1e-7, "error {e1}");
    let order = (e1 / e2).log2();
    // Halving h divides the error by 2⁴; 3.7..4.3 allows for the O(h⁵) part at these step sizes.
    assert!((3.7..4.3).contains(&order), "measured order {order} ({e1:e} → {e2:e})");
}
