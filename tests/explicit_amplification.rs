//! Amplification factors of the explicit Runge–Kutta schemes on the Dahlquist problem
//! y' = a·y (docs/oracles.md, "Amplification on y' = λy"): one step multiplies y by the scheme's
//! stability polynomial R(z), z = a·h, and the stability limits on the negative real axis are
//! where |R| crosses 1.

mod common;

use common::U;
use stiff::integrator::explicit::{ExplicitMidpoint, ForwardEuler, Rk4};
use stiff::ode::LinearScalar;

fn r_euler(z: f64) -> f64 {
    1.0 + z
}
fn r_midpoint(z: f64) -> f64 {
    1.0 + z + z * z / 2.0
}
fn r_rk4(z: f64) -> f64 {
    1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0
}

/// Which explicit RK scheme, stepped through its `step_ode`.
#[derive(Clone, Copy, Debug)]
enum Scheme {
    Euler,
    Midpoint,
    Rk4,
}

/// `steps` steps of `scheme` on y' = a·y from y0; returns y.
fn run(scheme: Scheme, a: f64, h: f64, y0: f64, steps: usize) -> f64 {
    let mut sys = LinearScalar { a };
    let mut y = [y0];
    let mut t = 0.0;
    let (mut fe, mut mp, mut rk) = (ForwardEuler::default(), ExplicitMidpoint::default(), Rk4::default());
    for _ in 0..steps {
        match scheme {
            Scheme::Euler => fe.step_ode(&mut sys, t, &mut y, h),
            Scheme::Midpoint => mp.step_ode(&mut sys, t, &mut y, h),
            Scheme::Rk4 => rk.step_ode(&mut sys, t, &mut y, h),
        }
        t += h;
    }
    y[0]
}

/// Σ_k |z|^k / k! up to degree `p`: the size of the largest intermediate the polynomial builds,
/// which scales the round-off of one step.
fn abs_poly(z: f64, p: i32) -> f64 {
    let mut term = 1.0;
    let mut s = 1.0;
    for k in 1..=p {
        term *= z.abs() / k as f64;
        s += term;
    }
    s
}

#[test]
fn forward_euler_multiplies_by_one_plus_z() {
    // Exactly representable cases (dyadic a, h, y0): every operation is exact, so is the result.
    for (a, h, y0) in [(-3.0, 0.125, 1.5), (2.0, 0.25, -0.75), (-1024.0, 1.0 / 512.0, 3.0)] {
        assert_eq!(run(Scheme::Euler, a, h, y0, 1), (1.0 + a * h) * y0, "a = {a}, h = {h}");
    }
    // General cases: y + h·(a·y) takes 3 roundings and (1 + a·h)·y0 another 3, each relative to
    // a quantity ≤ (1 + |z|)|y0|, so the two differ by at most 6u(1 + |z|)|y0| (+ O(u²)).
    for a in [-1000.0, -7.3, -1.0, 0.37, 2.9] {
        for z in [-2.5, -1.999, -1.0, -0.3, 0.01, 0.7] {
            let h = z / a;
            if h <= 0.0 {
                continue;
            }
            for y0 in [1.0, -0.7, 3.1e5] {
                let y1 = run(Scheme::Euler, a, h, y0, 1);
                let err = (y1 - r_euler(a * h) * y0).abs();
                assert!(err <= 6.0 * U * (1.0 + z.abs()) * y0.abs(), "a = {a}, z = {z}: error {err:e}");
            }
        }
    }
}

#[test]
fn midpoint_and_rk4_match_their_polynomials() {
    // Each stage of these schemes is ≤ 4 roundings on quantities bounded by Σ|z|^k/k!·|y0|;
    // midpoint has 2 stages + the polynomial's own ~6 roundings, RK4 4 stages + ~12: we allow
    // 16u (midpoint) and 48u (RK4) times that scale. Measured errors are a few u.
    let mut worst = [0.0f64; 2];
    for a in [-250.0, -3.0, -1.0, 1.5] {
        for i in 0..=80 {
            let z = -3.0 + 4.0 * i as f64 / 80.0;
            let h = z / a;
            if h <= 0.0 {
                continue;
            }
            let y0 = 1.3;
            let z = a * h;
            let e_mp = (run(Scheme::Midpoint, a, h, y0, 1) - r_midpoint(z) * y0).abs();
            let e_rk = (run(Scheme::Rk4, a, h, y0, 1) - r_rk4(z) * y0).abs();
            let (s2, s4) = (abs_poly(z, 2) * y0, abs_poly(z, 4) * y0);
            assert!(e_mp <= 16.0 * U * s2, "midpoint a = {a}, z = {z}: error {e_mp:e}");
            assert!(e_rk <= 48.0 * U * s4, "rk4 a = {a}, z = {z}: error {e_rk:e}");
            worst[0] = worst[0].max(e_mp / (U * s2));
            worst[1] = worst[1].max(e_rk / (U * s4));
        }
    }
    eprintln!("worst error in units of u·scale: midpoint {:.2}, rk4 {:.2}", worst[0], worst[1]);
}

/// Steps `n` times at z and checks |y_n| against |R(z)|^n. One step is within c·u·Σ|z|^k/k!
/// of R(z)·y (the bounds above: c = 6, 16, 48 for Euler, midpoint, RK4), a relative error of
/// c·u·Σ|z|^k/k!/|R(z)|; n steps add these up in ln|y|.
fn assert_growth(scheme: Scheme, a: f64, z: f64, n: usize) -> f64 {
    let (r, c, p): (fn(f64) -> f64, f64, i32) = match scheme {
        Scheme::Euler => (r_euler, 6.0, 1),
        Scheme::Midpoint => (r_midpoint, 16.0, 2),
        Scheme::Rk4 => (r_rk4, 48.0, 4),
    };
    let y = run(scheme, a, z / a, 1.0, n);
    let measured = y.abs().ln();
    let expected = n as f64 * r(z).abs().ln();
    let tol = n as f64 * c * U * abs_poly(z, p) / r(z).abs();
    assert!(
        (measured - expected).abs() <= tol,
        "{scheme:?} z = {z}: ln|y_n| = {measured}, n·ln|R| = {expected}, tolerance {tol:e}"
    );
    measured
}

#[test]
fn forward_euler_stable_just_below_two_over_a() {
    // h = (2 ∓ δ)/|a| with δ = 1e-4: |R| = 1 − δ (stable) or 1 + δ (unstable); 10⁶ steps make
    // that e^{∓100}.
    let a = -1000.0;
    let (delta, n) = (1e-4, 1_000_000);
    let below = assert_growth(Scheme::Euler, a, -(2.0 - delta), n);
    let above = assert_growth(Scheme::Euler, a, -(2.0 + delta), n);
    assert!(below < -90.0, "ln|y| = {below}: should decay like e^-100");
    assert!(above > 90.0, "ln|y| = {above}: should grow like e^100");
}

#[test]
fn midpoint_stable_just_inside_minus_two() {
    // R(−2) = 1 and R'(−2) = −1, so |R(−2 ± δ)| = 1 ∓ δ + O(δ²); δ = 1e-4, 10⁶ steps: e^{∓100}.
    let a = -40.0;
    let (delta, n) = (1e-4, 1_000_000);
    assert!(assert_growth(Scheme::Midpoint, a, -2.0 + delta, n) < -90.0);
    assert!(assert_growth(Scheme::Midpoint, a, -2.0 - delta, n) > 90.0);
}

#[test]
fn rk4_real_axis_limit() {
    // On the real axis R > 0, so the limit is R(z*) = 1, i.e. z³ + 4z² + 12z + 24 = 0. Solve it
    // by Newton and compare with the quoted constant (10 significant digits: |Δ| ≤ 5e-10).
    let mut zs = -2.8f64;
    for _ in 0..50 {
        zs -= (zs.powi(3) + 4.0 * zs * zs + 12.0 * zs + 24.0) / (3.0 * zs * zs + 8.0 * zs + 12.0);
    }
    assert!((zs - -2.785293563).abs() <= 5e-10, "root {zs}");

    // One RK4 step at z* itself multiplies by 1 to round-off (48u·Σ|z|^k/k!, see above).
    let a = -1.0;
    let y1 = run(Scheme::Rk4, a, zs / a, 1.0, 1);
    assert!((y1 - 1.0).abs() <= 48.0 * U * abs_poly(zs, 4), "R(z*) − 1 = {:e}", y1 - 1.0);

    // Just inside / outside: R'(z*) ≈ −1.507, so |R(z* ± δ)| = 1 ∓ 1.507δ; δ = 1e-5 and
    // 2·10⁶ steps give e^{∓30}.
    let (delta, n) = (1e-5, 2_000_000);
    let inside = assert_growth(Scheme::Rk4, a, zs + delta, n);
    let outside = assert_growth(Scheme::Rk4, a, zs - delta, n);
    assert!(inside < -25.0, "ln|y| = {inside}: should decay like e^-30");
    assert!(outside > 25.0, "ln|y| = {outside}: should grow like e^30");
}
