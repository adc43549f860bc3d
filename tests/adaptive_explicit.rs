//! Explicit embedded pairs (Dormand–Prince 5(4) and 8(5,3)): exact checks of the embedded
//! estimates on quadrature problems and on y' = λy, and the global error against the tolerance
//! on the Kepler problem (smooth, nonlinear, exact solution after one period).

use stiff::analysis::fit_power_law;
use stiff::integrator::adaptive::{AdaptiveError, AdaptiveOde, AdaptiveOptions, ErrorNorm};
use stiff::integrator::explicit::{Dop853, Dopri5};
use stiff::ode::{LinearScalar, OdeSystem};

/// y' = t^q.
struct Monomial(i32);

impl OdeSystem for Monomial {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dydt: &mut [f64]) {
        dydt[0] = t.powi(self.0);
    }
}

/// Nodes of Dormand–Prince 5(4), its weights b and its embedded fourth-order weights b̂ as
/// printed in the paper (Hairer, Nørsett & Wanner, *Solving ODEs I*, Table II.5.2) — independent of the
/// difference coefficients the scheme uses.
const DP5_C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const DP5_B: [f64; 7] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0];
const DP5_BHAT: [f64; 7] =
    [5179.0 / 57600.0, 0.0, 7571.0 / 16695.0, 393.0 / 640.0, -92097.0 / 339200.0, 187.0 / 2100.0, 1.0 / 40.0];

#[test]
fn dopri5_quadrature_is_exact_to_order_five_and_estimate_matches_the_embedded_weights() {
    let h = 1.0;
    for q in 0..=6 {
        let mut s = Dopri5::default();
        let (mut y, mut e) = ([0.0], [0.0]);
        s.attempt_ode(&mut Monomial(q), 0.0, &mut y, h, Some(&mut e));
        let exact = h.powi(q + 1) / (q + 1) as f64;
        if q <= 4 {
            // Order 5: degree ≤ 4 integrated exactly; only rounding of ~7 terms of size ≤ 3.
            assert!((y[0] - exact).abs() <= 1e-15, "q = {q}: {} vs {exact}", y[0]);
        }
        let b: f64 = DP5_C.iter().zip(DP5_B).map(|(c, b)| b * c.powi(q)).sum();
        let bhat: f64 = DP5_C.iter().zip(DP5_BHAT).map(|(c, b)| b * c.powi(q)).sum();
        let expected = h.powi(q + 1) * (b - bhat);
        // e = y₅ − y₄ = h^(q+1)·Σ(bᵢ − b̂ᵢ)cᵢ^q: zero for q ≤ 3, 2.6e-4 for q = 4 (exact
        // rationals), up to rounding of 7 terms of size ≤ 3.
        assert!((e[0] - expected).abs() <= 1e-15, "q = {q}: estimate {} vs {expected}", e[0]);
        if q == 4 {
            assert!(expected.abs() > 2e-4, "the embedded rule is not exact for t⁴");
        }
    }
}

#[test]
fn dop853_quadrature_orders_of_the_solution_and_both_estimates() {
    let h = 0.5;
    for q in 0..=7 {
        let mut s = Dop853::default();
        let mut y = [0.0];
        s.attempt_ode(&mut Monomial(q), 0.0, &mut y, h, None);
        let exact = h.powi(q + 1) / (q + 1) as f64;
        // Order 8: degree ≤ 7 exactly; coefficients with ~30 digits rounded to f64 and 12
        // terms of size up to 40·h^(q+1): a few 1e-15.
        assert!((y[0] - exact).abs() <= 1e-14, "q = {q}: {} vs {exact}", y[0]);
        let (e5, e3) = s.estimates();
        // Fifth-order estimate vanishes for degree ≤ 4, third-order for degree ≤ 2 (the
        // 30-digit coefficients sum to zero to about 1e-15 relative to their size ~5).
        if q <= 4 {
            assert!(e5[0].abs() <= 1e-13, "q = {q}: e5 {}", e5[0]);
        }
        if q == 5 {
            assert!(e5[0].abs() > 1e-5, "q = 5: e5 {}", e5[0]);
        }
        if q <= 2 {
            assert!(e3[0].abs() <= 1e-13, "q = {q}: e3 {}", e3[0]);
        }
        if q == 3 {
            assert!(e3[0].abs() > 1e-5, "q = 3: e3 {}", e3[0]);
        }
    }
}

#[test]
fn dopri5_estimate_is_the_embedded_solutions_local_error_on_the_test_equation() {
    // y' = λy from y₀ = 1: the embedded fourth-order value is y₁ − e; its error against e^z is
    // z⁵/120·(1 − 120·Σb̂ᵢ·(cᵢ… )) + O(z⁶) while y₁'s error is O(z⁶), so e / (e^z − (y₁ − e)) → 1
    // as z → 0, with deviation O(z).
    let mut ratios = Vec::new();
    let mut estimates = Vec::new();
    for j in 0..5 {
        let h = 0.2 / 2f64.powi(j);
        let mut sys = LinearScalar { a: -1.5 };
        let mut s = Dopri5::default();
        let (mut y, mut e) = ([1.0], [0.0]);
        s.attempt_ode(&mut sys, 0.0, &mut y, h, Some(&mut e));
        let true_error = (-1.5 * h).exp() - (y[0] - e[0]);
        ratios.push(e[0] / true_error);
        estimates.push((h, e[0].abs()));
    }
    // z = 0.3 … 0.019: the deviation is O(z) (measured ≈ 0.4·z): below 0.15, then 0.01.
    assert!((ratios[0] - 1.0).abs() < 0.15, "{ratios:?}");
    assert!((ratios[4] - 1.0).abs() < 0.01, "{ratios:?}");
    let fit = fit_power_law(&estimates).unwrap();
    // The estimate is O(h⁵).
    assert!((fit.exponent - 5.0).abs() < 0.1, "slope {}", fit.exponent);
}

/// Kepler's problem x'' = −x/|x|³ with eccentricity 0.5 from perihelion (semi-major axis 1,
/// period 2π), with its exact solution from Kepler's equation.
struct Kepler;

const ECC: f64 = 0.5;

impl OdeSystem for Kepler {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        let r3 = (y[0] * y[0] + y[1] * y[1]).powf(1.5);
        dydt[0] = y[2];
        dydt[1] = y[3];
        dydt[2] = -y[0] / r3;
        dydt[3] = -y[1] / r3;
    }
}

/// (x, y, vx, vy) at t: E − e·sin E = t, x = cos E − e, y = √(1−e²)·sin E, Ė = 1/(1 − e·cos E).
fn kepler_exact_e(t: f64, ecc: f64) -> [f64; 4] {
    let mut ea = t;
    for _ in 0..50 {
        let step = (ea - ecc * ea.sin() - t) / (1.0 - ecc * ea.cos());
        ea -= step;
        if step.abs() < 1e-16 {
            break;
        }
    }
    let b = (1.0 - ecc * ecc).sqrt();
    let rate = 1.0 / (1.0 - ecc * ea.cos());
    [ea.cos() - ecc, b * ea.sin(), -ea.sin() * rate, b * ea.cos() * rate]
}

fn kepler_exact(t: f64) -> [f64; 4] {
    kepler_exact_e(t, ECC)
}

const PERIODS: f64 = 2.0;

/// (rtol, max error over all accepted steps, accepted steps) for `scheme` with atol = rtol.
fn kepler_run<R: stiff::integrator::adaptive::EmbeddedRk>(scheme: R, rtol: f64) -> (f64, f64, usize) {
    let opts = AdaptiveOptions::with_tolerances(rtol, rtol);
    let mut ode = AdaptiveOde::new(scheme, opts, ErrorNorm::second_order(2, rtol, rtol, rtol)).unwrap();
    let mut y = kepler_exact(0.0).to_vec();
    let mut err: f64 = 0.0;
    let t_end = PERIODS * 2.0 * std::f64::consts::PI;
    let stats = ode
        .run(&mut Kepler, 0.0, &mut y, t_end, |t, y| {
            let exact = kepler_exact(t);
            err = y.iter().zip(exact).map(|(a, b)| (a - b).abs()).fold(err, f64::max);
        })
        .unwrap();
    (rtol, err, stats.accepted)
}

/// Log-log slopes of the max error over `runs`: against rtol, and against the accepted steps.
fn error_slopes(name: &str, runs: &[(f64, f64, usize)]) -> (f64, f64) {
    for r in runs {
        eprintln!("{name}: rtol {:.0e}: max error {:.3e}, {} steps", r.0, r.1, r.2);
    }
    let slope = |pts: Vec<(f64, f64)>| fit_power_law(&pts).unwrap().exponent;
    let (tol, work) =
        (slope(runs.iter().map(|r| (r.0, r.1)).collect()), slope(runs.iter().map(|r| (r.2 as f64, r.1)).collect()));
    eprintln!("{name}: error ∝ tol^{tol:.3}, error ∝ steps^{work:.3}");
    (tol, work)
}

// With an estimate of order k = p and local extrapolation, h ∝ tol^(1/p), the propagated local
// error is O(h^(p+1)) and the global error ∝ h^p ∝ tol: slope 1 against the tolerance. Against
// the work the same runs read the order itself: N accepted steps have a mean step ∝ 1/N, so the
// error ∝ N^(−p) while the step-size profile along the orbit keeps its shape. The work slope is
// p times as sensitive to a bend in the error-tolerance curve, so its range must be asymptotic.
// ±0.3 is the bound.

#[test]
fn dopri5_global_error_follows_the_tolerance() {
    // From rtol 1e-9 (≥ 270 steps for the two orbits): looser, the error/tol ratio still moves
    // by 10× between 1e-7 and 1e-8 (measured 700 → 66) while N ∝ tol^(−1/5) already holds, so
    // 1e-6..1e-12 read error ∝ N^(−5.7). The error at 1e-13 (1.2e-11) is still 50× the
    // round-off accumulated over its ~1700 steps (~N·ε ≈ 2e-13).
    let runs: Vec<_> = [1e-9, 1e-10, 1e-11, 1e-12, 1e-13].iter().map(|&r| kepler_run(Dopri5::default(), r)).collect();
    let (slope, work) = error_slopes("dopri5", &runs);
    assert!((slope - 1.0).abs() <= 0.3, "dopri5: error ∝ tol^{slope:.2}");
    assert!((work + 5.0).abs() <= 0.3, "dopri5: error ∝ steps^{work:.2}, expected order 5");
}

#[test]
fn dop853_global_error_follows_the_tolerance() {
    let runs: Vec<_> =
        [1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13].iter().map(|&r| kepler_run(Dop853::default(), r)).collect();
    let (slope, work) = error_slopes("dop853", &runs);
    assert!((slope - 1.0).abs() <= 0.3, "dop853: error ∝ tol^{slope:.2}");
    // Not −8 ± 0.3 here: every run of ≥ 4 tolerances in 1e-6..1e-13 (errors above ~6e-12) reads −9.4 to −10.3
    // (measured −9.7 on this one). The runs are pre-asymptotic for the controller: N grows only
    // as tol^(−1/8.8) instead of tol^(−1/8) (DOP853's composite estimate err₅²/√(err₅² + 0.01·err₃²)
    // follows its h⁸ law only asymptotically), so the step profile changes shape with the tolerance
    // and the error falls faster than N⁻⁸; by rtol 1e-13 the error is ~6e-12, at round-off, before
    // the asymptotic range. One-sided: the work still shows at least order 8 − 0.3, which a lost
    // order (a wrong coefficient) would not.
    assert!(work <= -8.0 + 0.3, "dop853: error ∝ steps^{work:.2}, expected order ≥ 8");
}

/// Max error at the end of one period of the orbit with eccentricity 0.1 (smooth enough to be
/// asymptotic at a few dozen steps) with `steps` fixed steps of the pair's solution.
fn kepler_fixed(steps: usize, mut attempt: impl FnMut(f64, &mut [f64], f64)) -> f64 {
    let t_end = 2.0 * std::f64::consts::PI;
    let h = t_end / steps as f64;
    let mut y = kepler_exact_e(0.0, 0.1).to_vec();
    for n in 0..steps {
        attempt(n as f64 * h, &mut y, h);
    }
    y.iter().zip(kepler_exact_e(t_end, 0.1)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

#[test]
fn fixed_step_orders_are_five_and_eight() {
    let mut dp5 = Dopri5::default();
    let pts5: Vec<_> = [100, 200, 400, 800]
        .iter()
        .map(|&n| {
            let e = kepler_fixed(n, |t, y, h| {
                dp5.attempt_ode(&mut Kepler, t, y, h, None);
                dp5.commit(t + h, y);
            });
            (1.0 / n as f64, e)
        })
        .collect();
    let mut dp8 = Dop853::default();
    let pts8: Vec<_> = [24, 34, 48, 68, 96]
        .iter()
        .map(|&n| {
            let e = kepler_fixed(n, |t, y, h| {
                dp8.attempt_ode(&mut Kepler, t, y, h, None);
            });
            (1.0 / n as f64, e)
        })
        .collect();
    eprintln!("dopri5 {pts5:?}\ndop853 {pts8:?}");
    let (s5, s8) = (fit_power_law(&pts5).unwrap().exponent, fit_power_law(&pts8).unwrap().exponent);
    // Classical orders; errors stay well above round-off (≥ 1e-11) at these step counts.
    assert!((s5 - 5.0).abs() <= 0.3, "dopri5 order {s5:.2}");
    assert!((s8 - 8.0).abs() <= 0.3, "dop853 order {s8:.2}");
}

#[test]
fn tolerance_below_roundoff_ends_at_the_minimum_step() {
    let opts = AdaptiveOptions::with_tolerances(1e-16, 1e-16).min_step(1e-9);
    let mut ode = AdaptiveOde::new(Dopri5::default(), opts, ErrorNorm::second_order(2, 1e-16, 1e-16, 1e-16)).unwrap();
    let start = kepler_exact(0.0).to_vec();
    let mut y = start.clone();
    let err = ode.run(&mut Kepler, 0.0, &mut y, 1.0, |_, _| {}).unwrap_err();
    match err {
        AdaptiveError::StepTooSmall { t, h_min, error_norm, .. } => {
            assert_eq!(h_min, 1e-9);
            assert_eq!(t, 0.0);
            // The round-off floor ε/1e-16 ≈ 2.2 at every component of size ≈ 1.
            assert!(error_norm > 1.0);
            assert_eq!(y, start, "the state is the last accepted one");
        }
        e => panic!("expected StepTooSmall, got {e}"),
    }
    assert_eq!(ode.stats().accepted, 0);
    // Rejected at the round-off floor, retried once at h_min.
    assert_eq!(ode.stats().rejected, 2);
}
