//! Every registry scheme's [`SchemeInfo`] is checked against what the scheme does, so that the
//! facts on a type cannot lie: its measured global order, the measured order of the error
//! estimate the controller is told about, its implicitness in the work counts, and its
//! stability class on the linear test equation. The tests iterate over
//! [`IntegratorKind::ALL`]: a new registry line is covered without editing this file.
//!
//! Oracles (docs/oracles.md, *Scheme facts*):
//! - Richardson's ratio of three fixed-step runs at h, h/2, h/4 gives the global order
//!   p = log₂(‖y_h − y_{h/2}‖ / ‖y_{h/2} − y_{h/4}‖) without a reference solution; an
//!   error-controlled run's error falls as N^(−p) in its number of steps N (the work-precision
//!   slope) when it runs at order p.
//! - One attempt's error norm from the same state at h, h/2, h/4 falls as h^k, k the
//!   estimate order.
//! - On x'' + c·x' + ω²x = 0 (unit mass) with c = −(λ₁ + λ₂), ω² = λ₁λ₂, each mode
//!   w_k = (component of (x, v) along the eigenvector (1, λ_k) of J) is multiplied by R(hλ_k)
//!   per step for a one-step scheme and by the dominant root of the characteristic polynomial
//!   for a multistep one, exactly, since the schemes are linear on linear forces. The measured
//!   growth per step of w_k is |R(z)| at z = hλ_k.

use stiff::driver::AdaptiveStepper;
use stiff::force::{AnchorSpring, AnchorSprings, Drag, Gravity, HookeanSpring, HookeanSprings};
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions, ErrorNorm};
use stiff::integrator::implicit::NewtonOptions;
use stiff::integrator::{Implicitness, IntegratorKind, Scheme, Stability, StepStats};
use stiff::prelude::*;

/// Newton tolerances (1e-12 residual, 1e-10 update) far below the discretization errors measured here (the defaults, 1e-5
/// relative, would flatten an order measured at the finest step).
fn tight_newton() -> NewtonOptions {
    let mut o = NewtonOptions::default();
    o.residual_rtol = 1e-12;
    o.residual_atol = 1e-13;
    o.update_rtol = 1e-10;
    o.update_atol = 1e-12;
    o
}

/// Records a failure instead of stopping at the first scheme.
macro_rules! check {
    ($failures:ident, $cond:expr, $($arg:tt)*) => {{
        let holds: bool = $cond;
        if !holds {
            $failures.push(format!($($arg)*));
        }
    }};
}

/// Fails with every message collected (one run shows every scheme that lies).
fn report(failures: Vec<String>) {
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

/// A smooth nonlinear damped scene: a pendulum of two particles on springs of rest length 1
/// (the spring force is nonlinear in x through direction and length), stretched and swinging
/// under gravity, with drag. Its fastest mode has ω ≈ 12 rad/s.
fn pendulum() -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let top = sys.add_pinned([0.0, 0.0]).unwrap();
    let a = sys.add_particle([0.9, -0.6], [0.0, 0.5], 1.0).unwrap();
    let b = sys.add_particle([1.6, -1.5], [-0.8, 0.0], 0.5).unwrap();
    let mut springs = HookeanSprings::new();
    springs.add(HookeanSpring { i: top, j: a, stiffness: 40.0, rest_length: 1.0, damping: 0.0 });
    springs.add(HookeanSpring { i: a, j: b, stiffness: 20.0, rest_length: 1.0, damping: 0.0 });
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::new([0.0, -9.81]))).unwrap();
    sys.add_force(Box::new(Drag::<2>::new(0.3))).unwrap();
    sys.set_energy_tracking(false);
    sys
}

fn flat(sys: &ParticleSystem<2>) -> Vec<f64> {
    sys.state().y().to_vec()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

/// A fresh scheme of `kind` with tight Newton and estimate tolerances (the variable-order
/// schemes take their Newton tolerance from rtol).
fn scheme<const D: usize>(kind: IntegratorKind) -> Box<dyn Scheme<D>> {
    scheme_with(kind, tight_newton())
}

fn scheme_with<const D: usize>(kind: IntegratorKind, newton: NewtonOptions) -> Box<dyn Scheme<D>> {
    let mut s = kind.build_scheme::<D>(newton);
    s.set_tolerances(&AdaptiveOptions::with_tolerances(1e-12, 1e-12));
    s
}

/// End state of `n` fixed steps of `kind` to T = 1 and the work.
fn fixed_run(kind: IntegratorKind, n: usize) -> (Vec<f64>, StepStats) {
    let mut sys = pendulum();
    let mut s = scheme::<2>(kind);
    let h = 1.0 / n as f64;
    let mut stats = StepStats::default();
    for _ in 0..n {
        stats.accumulate(&sys.step(&mut s, h).unwrap_or_else(|e| panic!("{kind}: {e}")));
    }
    (flat(&sys), stats)
}

/// A scheme whose facts change during a run (the variable-order NDF starts at order 1, `auto`
/// reports its active partner): its `Scheme::info` at the start differs from its type's.
fn chooses_its_order(kind: IntegratorKind) -> bool {
    scheme::<2>(kind).info().order != kind.info().order
}

#[test]
fn fixed_order_schemes_converge_at_their_stated_order() {
    let mut failures = Vec::new();
    let mut checked = 0;
    for &kind in IntegratorKind::ALL {
        if chooses_its_order(kind) {
            continue;
        }
        let p_info = kind.info().order as f64;
        // hω ≈ 1.2 at the coarsest step for p = 8 (the finest run's error ≈ C·h^p stays far
        // above round-off), 0.6 for p = 5, 0.15 for p = 2–4, 0.08 for p = 1 (the O(h) term of
        // the ratio is largest there).
        let n = match kind.info().order {
            1 => 160,
            2..=4 => 80,
            5..=7 => 20,
            _ => 10,
        };
        let (y1, _) = fixed_run(kind, n);
        let (y2, _) = fixed_run(kind, 2 * n);
        let (y4, _) = fixed_run(kind, 4 * n);
        let p = (max_diff(&y1, &y2) / max_diff(&y2, &y4)).log2();
        // ±0.3: the ratio's O(h) pre-asymptotic drift at these steps (measured: every scheme
        // within 0.2 of its order).
        check!(failures, (p - p_info).abs() < 0.3, "{kind}: measured order {p:.2}, info says {p_info}");
        checked += 1;
    }
    check!(failures, checked >= 15, "only {checked} schemes have a fixed order");
    report(failures);
}

#[test]
fn variable_order_schemes_reach_their_stated_order_at_tight_tolerances() {
    let mut failures = Vec::new();
    // Reference: DOP853 at 4000 fixed steps (error ≈ (hω)⁸ ≈ 1e-13).
    let reference = fixed_run(IntegratorKind::Dop853, 4000).0;
    for &kind in IntegratorKind::ALL {
        if !chooses_its_order(kind) {
            continue;
        }
        let p_info = kind.info().order;
        let mut points = Vec::new();
        let mut highest = 0;
        for tol in [1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
            let mut sys = pendulum();
            let options = AdaptiveOptions::with_tolerances(tol, tol);
            let mut stepper = AdaptiveStepper::new(embedded_scheme::<2>(kind, &options), options).unwrap();
            while sys.time() < 1.0 {
                if let Err(e) = stepper.step(&mut sys, 1.0) {
                    failures.push(format!("{kind} at tol {tol:e}: {e}"));
                    break;
                }
                highest = highest.max(stepper.scheme().info().order);
            }
            points.push((stepper.stats().accepted as f64, max_diff(&flat(&sys), &reference)));
        }
        // The work-precision slope: error ∝ N^(−p) → p = −Δlog e / Δlog N over the sweep.
        let (n0, e0) = points[0];
        let (n1, e1) = points[points.len() - 1];
        let p = -(e1 / e0).ln() / (n1 / n0).ln();
        let composite = scheme::<2>(kind).active_scheme() != kind.name();
        if composite {
            // `auto` states the least of its partners' highest orders: a lower bound (on this
            // smooth scene it runs DOP853, order 8). 0.7: as below.
            check!(failures, p > p_info as f64 - 0.7, "{kind}: slope {p:.2} ({points:?}), info says order ≥ {p_info}");
        } else {
            // The NDF climbs to its highest order at tight tolerances and never beyond it.
            check!(failures, highest == p_info, "{kind}: highest order used {highest}, info says {p_info}");
            // Some steps run at lower orders after order changes, and the share at the highest
            // grows as the tolerance tightens (which steepens the slope): measured 5.5 for the
            // NDF; ±0.7 holds a scheme of the neighbouring orders out.
            check!(
                failures,
                (p - p_info as f64).abs() < 0.7,
                "{kind}: work-precision slope {p:.2} ({points:?}), info says order {p_info}"
            );
        }
    }
    report(failures);
}

#[test]
fn the_estimate_order_the_controller_uses_is_the_measured_one() {
    let mut failures = Vec::new();
    for &kind in IntegratorKind::ALL {
        // The error-controlled form: the scheme's own estimate, or step doubling.
        let options = AdaptiveOptions::with_tolerances(1e-12, 1e-12);
        let mut norms = Vec::new();
        let mut stated = Vec::new();
        // Estimates of order 2 at h = 0.01, 0.005, 0.0025 (the O(h) drift of the ratio, from
        // the start moving with the warm-up, is largest there), higher ones at 0.04, 0.02, 0.01
        // (the finest stays far above round-off for k = 8).
        let k0 = embedded_scheme::<2>(kind, &options).info().estimate_order.unwrap_or_default();
        let h0 = if k0 <= 2 { 0.01 } else { 0.04 };
        for h in [h0, h0 / 2.0, h0 / 4.0] {
            let mut sys = pendulum();
            let mut s = embedded_scheme::<2>(kind, &options);
            let (model, state) = sys.parts_mut();
            // Three accepted steps first: multistep estimates need a history (BDF2's first
            // step is backward Euler's); for one-step schemes this moves the start by O(h),
            // which changes the ratio by O(h).
            let mut stats = StepStats::default();
            let mut error = vec![0.0; state.y().len()];
            for _ in 0..3 {
                s.attempt(model, state, h, Some(&mut error), &mut stats).unwrap();
                state.t += h;
                s.accept(state);
            }
            stated.push(s.info().estimate_order.unwrap_or_default());
            let y0 = state.y().to_vec();
            s.attempt(model, state, h, Some(&mut error), &mut stats).unwrap();
            // The controller's norm with every scale 1: the estimate itself.
            let norm = ErrorNorm::uniform(y0.len(), 0.0, 1.0);
            norms.push(s.error_norm(&norm, &error, &y0, state.y()));
        }
        check!(failures, stated.iter().all(|&k| k == stated[0] && k > 0), "{kind}: stated {stated:?}");
        let k = stated[0] as f64;
        let measured = (norms[1] / norms[2]).log2();
        // ±0.35: the O(h) drift of the ratio at the two finer steps.
        check!(
            failures,
            (measured - k).abs() < 0.35,
            "{kind}: estimate order {measured:.2} (norms {norms:?} at h = {h0}, /2, /4), info says {k}"
        );
    }
    report(failures);
}

fn rank(i: Implicitness) -> u8 {
    match i {
        Implicitness::Explicit => 0,
        Implicitness::LinearlyImplicit => 1,
        Implicitness::Implicit => 2,
    }
}

#[test]
fn implicitness_matches_the_work_counts_of_every_step() {
    let mut failures = Vec::new();
    for &kind in IntegratorKind::ALL {
        // h = 0.05 (hω ≈ 0.6). `auto` runs its explicit pair here; its implicit partners'
        // steps on stiff scenes are counted in tests/auto_switching.rs (here the NDF's first
        // fixed step fails Newton at the stiffer springs and larger steps tried).
        let h = 0.05;
        let mut sys = pendulum();
        // Default Newton options, as set for rtol = 1e-6 (tighter, backward Euler's Newton
        // stalls near a turning point at h = 0.05: its update test relative to a tiny ‖v‖).
        let mut s = kind.build_scheme::<2>(NewtonOptions::default());
        s.set_tolerances(&AdaptiveOptions::with_tolerances(1e-6, 1e-6));
        let (mut iterations, mut implicit_steps) = (0, 0);
        for _ in 0..20 {
            let st = match sys.step(&mut s, h) {
                Ok(st) => st,
                Err(e) => {
                    failures.push(format!("{kind}: {e}"));
                    break;
                }
            };
            // What the scheme says about the step it just took (auto: its partner).
            let said = s.info().implicitness;
            check!(failures, rank(said) <= rank(kind.info().implicitness), "{kind}: step {said:?}, type says less");
            let solves = st.newton_iterations + st.factorizations + st.factorization_reuses;
            match said {
                // A stiffness test (auto) may assemble the Jacobian, nothing more.
                Implicitness::Explicit => {
                    check!(failures, solves == 0, "{kind} claims to be explicit: {st:?}")
                }
                // One linear solve with a (fresh or kept) factorization, no iteration: the
                // linearized step counts its solve as one Newton iteration.
                Implicitness::LinearlyImplicit => check!(
                    failures,
                    st.factorizations + st.factorization_reuses >= 1 && st.newton_iterations <= 1,
                    "{kind} claims to be linearly implicit: {st:?}"
                ),
                // At least one Newton iteration per step (and more than one on some
                // steps of the run, below).
                Implicitness::Implicit => {
                    check!(failures, st.newton_iterations >= 1, "{kind} claims to be implicit: {st:?}");
                    iterations += st.newton_iterations;
                    implicit_steps += 1;
                }
            }
        }
        // A nonlinear scene: a scheme that solves to a tolerance iterates more than once on
        // some steps; one that never does is linearly implicit.
        check!(
            failures,
            implicit_steps == 0 || iterations > implicit_steps,
            "{kind}: {iterations} Newton iterations in {implicit_steps} implicit steps"
        );
    }
    report(failures);
}

/// A unit-mass 1-D oscillator with J = [[0, 1], [−ω², −c]] whose eigenvalues are λ₁, λ₂
/// (a complex pair (re, ±im), or two reals when `im` is 0 and `re2` is given).
struct TestEquation {
    l1: (f64, f64),
    l2: (f64, f64),
}

impl TestEquation {
    fn complex(re: f64, im: f64) -> Self {
        Self { l1: (re, im), l2: (re, -im) }
    }
    fn real(l1: f64, l2: f64) -> Self {
        Self { l1: (l1, 0.0), l2: (l2, 0.0) }
    }
    fn system(&self) -> ParticleSystem<1> {
        let c = -(self.l1.0 + self.l2.0);
        // λ₁λ₂: |λ|² for a complex pair.
        let omega2 = self.l1.0 * self.l2.0 - self.l1.1 * self.l2.1;
        let mut sys = ParticleSystem::<1>::new();
        let p = sys.add_particle([1.0], [0.0], 1.0).unwrap();
        let mut anchors = AnchorSprings::default();
        anchors.add(AnchorSpring { particle: p, anchor: [0.0], stiffness: omega2 });
        sys.add_force(Box::new(anchors)).unwrap();
        if c > 0.0 {
            sys.add_force(Box::new(Drag::<1>::new(c))).unwrap();
        }
        sys.set_energy_tracking(false);
        sys
    }
    /// |w₁|: (x, v) = w₁(1, λ₁) + w₂(1, λ₂) → w₁ = (λ₂x − v)/(λ₂ − λ₁).
    fn mode(&self, x: f64, v: f64) -> f64 {
        let (a, b) = self.l2;
        let num = ((a * x - v).powi(2) + (b * x).powi(2)).sqrt();
        let den = ((a - self.l1.0).powi(2) + (b - self.l1.1).powi(2)).sqrt();
        num / den
    }
}

/// Growth per step of mode 1 of `eq` under `kind` at step h: the ratio of the largest |w₁| in
/// the last quarter of the run to that in the second quarter, per step (a window covers the
/// beat of two roots of similar modulus). ∞ when the run overflows or fails.
fn growth(kind: IntegratorKind, eq: &TestEquation, h: f64, steps: usize) -> f64 {
    let mut sys = eq.system();
    // Relative Newton tolerances only: the state decays far below any absolute tolerance,
    // where a scheme may stop solving (the linearized step then drifts by h·v per step).
    let mut newton = tight_newton();
    newton.residual_atol = 0.0;
    newton.update_atol = 0.0;
    let mut s = scheme_with::<1>(kind, newton);
    let w0 = eq.mode(1.0, 0.0);
    let mut w = vec![w0];
    for _ in 0..steps {
        if sys.step(&mut s, h).is_err() {
            return f64::INFINITY;
        }
        let wn = eq.mode(sys.positions()[0][0], sys.velocities()[0][0]);
        if !wn.is_finite() || wn > 1e150 * w0 {
            return f64::INFINITY;
        }
        w.push(wn);
        if wn < 1e-20 * w0 {
            // Decayed: measured on what was recorded (far below, solvers stop at floors of
            // their own: the linearized step stops solving at ~1e-28 here).
            break;
        }
    }
    let n = w.len() - 1;
    let window = |a: usize, b: usize| w[a..b].iter().copied().fold(0.0, f64::max);
    let (early, late) = (window(n / 4, n / 2), window(3 * n / 4, n + 1));
    (late / early).powf(1.0 / (n / 2) as f64)
}

/// Sample points z = r·e^{i(π − φ)}, φ the angle from the negative real axis, in degrees.
fn sector(max_angle: f64) -> Vec<(f64, f64)> {
    let mut z = Vec::new();
    for r in [0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 100.0, 1e4] {
        for k in 0..=6 {
            let phi = max_angle * k as f64 / 6.0;
            z.push((r, phi));
        }
    }
    z
}

/// |R(z)| at z = r·e^{i(π − φ)}: h = 1, λ = z (with its conjugate as the second mode).
fn growth_at(kind: IntegratorKind, r: f64, phi_degrees: f64) -> f64 {
    let (s, c) = phi_degrees.to_radians().sin_cos();
    let (re, im) = (-r * c, r * s);
    let eq = if im.abs() < 1e-12 * r { TestEquation::real(re, 2.0 * re) } else { TestEquation::complex(re, im) };
    growth(kind, &eq, 1.0, 200)
}

#[test]
fn stability_class_holds_on_the_test_equation() {
    let mut failures = Vec::new();
    for &kind in IntegratorKind::ALL {
        let info = kind.info();
        let mut stable_on = |max_angle: f64| {
            for (r, phi) in sector(max_angle) {
                let g = growth_at(kind, r, phi);
                // 2e-3: the window estimate's error on a root of modulus 1 (one-step maps are
                // measured exactly; BDF roots beat over 200 steps).
                check!(
                    failures,
                    g <= 1.0 + 2e-3,
                    "{kind} ({:?}): |R| = {g:.4} at z = {r}·e^(i(180° − {phi}°))",
                    info.stability
                );
            }
        };
        let unstable_somewhere = || sector(90.0).into_iter().any(|(r, phi)| growth_at(kind, r, phi) > 1.0 + 1e-3);
        // z ≈ −1e6 (two real modes at −1e6 and −2e6, h = 1).
        let at_infinity = growth(kind, &TestEquation::real(-1e6, -2e6), 1.0, 8);
        match info.stability {
            Stability::Conditional => {
                // Not A-stable: some z in the left half-plane grows (an explicit scheme at
                // z = −1e4 overflows; symplectic ones leave the imaginary-axis interval θ < 2).
                check!(failures, unstable_somewhere(), "{kind}: conditionally stable, yet stable on every sample");
            }
            Stability::AStable => {
                stable_on(90.0);
                check!(
                    failures,
                    at_infinity > 0.5,
                    "{kind} claims A- but not L-stability: |R(−1e6)| = {at_infinity:e}"
                );
            }
            Stability::LStable => {
                stable_on(90.0);
                // BDF2's roots shrink like |z|^(−1/2): 7e-4 at z = −1e6.
                check!(failures, at_infinity < 1e-2, "{kind}: |R(−1e6)| = {at_infinity:e}, not L-stable");
            }
            Stability::AAlpha { degrees } => {
                stable_on(f64::from(degrees));
                // Not A-stable, or the class would say so (BDF5 = NDF5: |ξ| = 1.37 at z = 2i).
                check!(
                    failures,
                    unstable_somewhere(),
                    "{kind}: A({degrees}°), yet stable on the whole left half-plane"
                );
            }
        }
    }
    report(failures);
}
