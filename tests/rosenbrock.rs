//! Rosenbrock methods (Rodas5P, ROS34PW2) on particle systems: one step on a linear scene is
//! the tableau's stability function of hJ (the closed form from the original tableau, at
//! z = hλ from smooth to very stiff), one step's error against the exact matrix exponential
//! falls at the order p + 1, global orders at fixed steps on a nonlinear damped chain (with the
//! exact Jacobian; ROS34PW2 also with the symmetric approximation, being a W-method), and
//! error-controlled runs with one factorization and no Newton iteration per attempt.

mod common;

use common::{down, pendulum_chain};
use stiff::analysis::fit_power_law;
use stiff::bench::case_scene::damped_oscillator;
use stiff::driver::AdaptiveStepper;
use stiff::force::{AnchorSpring, AnchorSprings, DampingJacobian, Drag, Gravity, HookeanSpring, HookeanSprings};
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::integrator::implicit::rosenbrock_tableau::{RosenbrockTableau, RODAS5P, ROS34PW2};
use stiff::integrator::implicit::Rosenbrock;
use stiff::prelude::*;

/// x'' = −ω²x − c·x' (unit mass, anchor spring ω², drag c) in 1-D, from (x0, v0).
fn damped(omega: f64, c: f64, x0: f64, v0: f64) -> ParticleSystem<1> {
    let mut sys = ParticleSystem::<1>::new();
    let p = sys.add_particle([x0], [v0], 1.0).unwrap();
    let mut anchors = AnchorSprings::default();
    anchors.add(AnchorSpring { particle: p, anchor: [0.0], stiffness: omega * omega });
    sys.add_force(Box::new(anchors)).unwrap();
    if c > 0.0 {
        sys.add_force(Box::new(Drag::new(c))).unwrap();
    }
    sys.set_energy_tracking(false);
    sys
}

/// y₁ = R(hJ)·y₀ for the 2×2 J = [[0, 1], [−ω², −c]], from the original tableau: the stages
/// k = (I − B⊗Z)⁻¹(𝟙⊗Z)y₀ with Z = hJ, B = α + Γ, then y₁ = y₀ + Σ b_i k_i — a dense
/// 2s×2s solve, independent of the transformed form and the velocity-level reduction the
/// solver runs.
fn stability_oracle(tab: &RosenbrockTableau, z: [[f64; 2]; 2], y0: [f64; 2]) -> [f64; 2] {
    let s = tab.stages;
    let (alpha, gamma, b, _) = tab.original();
    let n = 2 * s;
    // Row-major augmented system [I − B⊗Z | 𝟙⊗Z·y₀].
    let mut m = vec![vec![0.0; n + 1]; n];
    let zy = [z[0][0] * y0[0] + z[0][1] * y0[1], z[1][0] * y0[0] + z[1][1] * y0[1]];
    for i in 0..s {
        for r in 0..2 {
            let row = 2 * i + r;
            m[row][row] += 1.0;
            for j in 0..=i {
                let bij = alpha[i][j] + gamma[i][j];
                for c in 0..2 {
                    m[row][2 * j + c] -= bij * z[r][c];
                }
            }
            m[row][n] = zy[r];
        }
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..n {
        let p = (col..n).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs())).unwrap();
        m.swap(col, p);
        let pivot = m[col].clone();
        for (row, r) in m.iter_mut().enumerate() {
            if row != col {
                let f = r[col] / pivot[col];
                for (x, p) in r[col..].iter_mut().zip(&pivot[col..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let mut y1 = y0;
    for i in 0..s {
        for r in 0..2 {
            y1[r] += b[i] * m[2 * i + r][n] / m[2 * i + r][2 * i + r];
        }
    }
    y1
}

fn one_step(tab: RosenbrockTableau, omega: f64, c: f64, h: f64, y0: [f64; 2]) -> [f64; 2] {
    let mut sys = damped(omega, c, y0[0], y0[1]);
    let mut scheme = Rosenbrock::new(tab);
    let stats = sys.step(&mut scheme, h).unwrap();
    assert_eq!(stats.newton_iterations, 0, "{}: no Newton iteration", tab.name);
    assert_eq!(stats.factorizations, 1, "{}: one factorization per step", tab.name);
    assert_eq!(stats.force_evaluations, tab.stages, "{}: one evaluation per stage", tab.name);
    [sys.positions()[0][0], sys.velocities()[0][0]]
}

#[test]
fn one_step_on_a_linear_scene_is_the_stability_function_of_hj() {
    // z = hλ from smooth (h·ω = 0.1) to very stiff (10⁴), undamped (on the imaginary axis),
    // underdamped, critically and heavily overdamped (λ up to −h·c on the real axis).
    let y0 = [0.7, -1.3];
    for tab in [RODAS5P, ROS34PW2] {
        for (omega, c) in [(1.0, 0.0), (3.0, 1.0), (2.0, 4.0), (1.0, 50.0)] {
            for h in [0.1, 1.0, 10.0, 1e3, 1e4] {
                let z = [[0.0, h], [-h * omega * omega, -h * c]];
                let expected = stability_oracle(&tab, z, y0);
                let got = one_step(tab, omega, c, h, y0);
                // The reduction to A = M − γhD − γ²h²K is exact; what is left is rounding in
                // the factorization and the stage sums (coefficients up to ~150 for Rodas5P):
                // 1e-11 relative to the size of the state.
                let scale = expected[0].abs().max(expected[1].abs()).max(1.0);
                for r in 0..2 {
                    assert!(
                        (got[r] - expected[r]).abs() <= 1e-11 * scale,
                        "{} ω = {omega}, c = {c}, h = {h}: component {r} {} vs R(hJ)y₀ {}",
                        tab.name,
                        got[r],
                        expected[r]
                    );
                }
            }
        }
        // L-stable: R(z) → 0 as z → −∞ (ω = 1, c = 3: λ = −0.38, −2.6; at h = 10⁸ both hλ are
        // ≤ −3.8·10⁷ and y₁ vanishes to rounding), and A-stable: |R| ≤ 1 on the imaginary axis
        // (the undamped oscillator's energy never grows).
        let stiff = stability_oracle(&tab, [[0.0, 1e8], [-1e8, -3e8]], y0);
        assert!(stiff[0].abs().max(stiff[1].abs()) < 1e-6, "{}: R(−∞) = {stiff:?}", tab.name);
        let got = one_step(tab, 1.0, 3.0, 1e8, y0);
        assert!(got[0].abs().max(got[1].abs()) < 1e-6, "{}: step at h = 1e8: {got:?}", tab.name);
        for h in [0.3, 1.0, 3.0, 30.0, 300.0] {
            let y1 = stability_oracle(&tab, [[0.0, h], [-h, 0.0]], y0);
            let (e0, e1) = (y0[0].powi(2) + y0[1].powi(2), y1[0].powi(2) + y1[1].powi(2));
            assert!(e1 <= e0 * (1.0 + 1e-12), "{}: energy grows at hω = {h}: {e0} → {e1}", tab.name);
        }
    }
}

#[test]
fn one_step_matches_the_exact_matrix_exponential_to_the_methods_order() {
    // Local error of one step against exp(hJ)y₀ (the exact damped oscillator) is O(h^(p+1)):
    // the log-log slope over h = 0.2 … 0.025 is at least p + 1 − 0.3. (Rodas5P's stability
    // function agrees with e^z one order beyond the method, bᵀB⁵𝟙 = 1/6! as the tableau tests
    // assert, and its z⁷ term is small: its slope here is ≈ 7.)
    let (omega, c, y0) = (3.0, 0.8, [1.0, 0.5]);
    for tab in [RODAS5P, ROS34PW2] {
        let points: Vec<(f64, f64)> = [0.2, 0.1, 0.05, 0.025]
            .iter()
            .map(|&h| {
                let got = one_step(tab, omega, c, h, y0);
                let (x, v) = damped_oscillator(omega, c, y0[0], y0[1], h);
                (h, (got[0] - x).abs().max((got[1] - v).abs()))
            })
            .collect();
        let slope = fit_power_law(&points).unwrap().exponent;
        eprintln!("{}: local error {points:?}, slope {slope:.2}", tab.name);
        assert!(slope >= (tab.order + 1) as f64 - 0.3, "{}: local error ∝ h^{slope:.2}", tab.name);
        assert!(
            slope <= (tab.order + 3) as f64,
            "{}: local error ∝ h^{slope:.2}: not in the asymptotic range",
            tab.name
        );
    }
}

/// The damped pendulum chain of the implicit tests (3 free particles of 0.2 kg, 60 N/m springs
/// of 0.4 m with damping 0.5 N·s/m, gravity, released at 40°), with the springs' damping
/// Jacobian `mode`.
fn chain(mode: DampingJacobian) -> ParticleSystem<2> {
    let base = pendulum_chain::<2>(3, 0.2, 60.0, 0.4, 0.5);
    let mut sys = ParticleSystem::<2>::new();
    let top = sys.add_pinned(base.positions()[0]).unwrap();
    let mut springs = HookeanSprings::new().with_damping_jacobian(mode);
    let mut prev = top;
    for p in 1..base.len() {
        let q = sys.add_particle(base.positions()[p], base.velocities()[p], 0.2).unwrap();
        springs.add(HookeanSpring { i: prev, j: q, stiffness: 60.0, rest_length: 0.4, damping: 0.5 });
        prev = q;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::new(down::<2>()))).unwrap();
    sys.set_energy_tracking(false);
    sys
}

const T: f64 = 1.0;

fn reference() -> Vec<[f64; 2]> {
    let mut sys = chain(DampingJacobian::Full);
    let o = AdaptiveOptions::with_tolerances(1e-12, 1e-12);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Dop853, &o), o).unwrap();
    s.run_until(&mut sys, T, |_, _| {}).unwrap();
    sys.positions().to_vec()
}

fn max_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).fold(0.0, f64::max)
}

/// Global error at T of fixed steps T/n, and its log-log slope against h.
fn fixed_step_order(tab: RosenbrockTableau, mode: DampingJacobian, steps: &[usize], reference: &[[f64; 2]]) -> f64 {
    let points: Vec<(f64, f64)> = steps
        .iter()
        .map(|&n| {
            let mut sys = chain(mode);
            let mut scheme = Rosenbrock::new(tab);
            let h = T / n as f64;
            sys.run_until(&mut scheme, h, T, |_, _| {}).unwrap();
            (h, max_error(sys.positions(), reference))
        })
        .collect();
    let slope = fit_power_law(&points).unwrap().exponent;
    eprintln!("{} ({mode:?} damping Jacobian): errors {points:?}, order {slope:.2}", tab.name);
    slope
}

#[test]
fn measured_global_orders_on_a_nonlinear_damped_chain() {
    let reference = reference();
    // With the exact Jacobian both methods have their order (±0.3, the bound), on
    // h = 1/20 … 1/160 (errors 1e-3 … 1e-9 m, far above the reference's ~1e-11 m).
    let p5 = fixed_step_order(RODAS5P, DampingJacobian::Full, &[20, 40, 80, 160], &reference);
    assert!((p5 - 5.0).abs() <= 0.3, "Rodas5P: order {p5:.2}");
    let p3 = fixed_step_order(ROS34PW2, DampingJacobian::Full, &[20, 40, 80, 160], &reference);
    assert!((p3 - 3.0).abs() <= 0.3, "ROS34PW2: order {p3:.2}");
    // ROS34PW2 is a W-method: the symmetric approximation of the damping Jacobian (the default
    // of springs) costs it no order.
    let w = fixed_step_order(ROS34PW2, DampingJacobian::Symmetric, &[20, 40, 80, 160], &reference);
    assert!((w - 3.0).abs() <= 0.3, "ROS34PW2 with an approximate Jacobian: order {w:.2}");
}

#[test]
fn error_controlled_runs_meet_the_tolerance_with_one_factorization_per_attempt() {
    let reference = reference();
    for (kind, stages) in [(IntegratorKind::Rodas5p, 8), (IntegratorKind::Ros34pw2, 4)] {
        for tol in [1e-4, 1e-6] {
            let mut sys = chain(DampingJacobian::Full);
            let o = AdaptiveOptions::with_tolerances(tol, tol);
            let mut s = AdaptiveStepper::new(embedded_scheme(kind, &o), o).unwrap();
            s.run_until(&mut sys, T, |_, _| {}).unwrap();
            let st = *s.stats();
            let e = max_error(sys.positions(), &reference);
            eprintln!("{kind} tol {tol:.0e}: error {e:.2e}, {} accepted, {} rejected", st.accepted, st.rejected);
            // Global error of an error-per-step controller on a 1 s run: within 10× the tolerance.
            assert!(e <= 10.0 * tol, "{kind} tol {tol:e}: error {e:e}");
            assert_eq!(st.work.newton_iterations, 0, "{kind}: no Newton iteration");
            assert_eq!(st.factorizations(), st.attempts(), "{kind}: one factorization per attempt");
            assert_eq!(st.work.force_evaluations, stages * st.attempts(), "{kind}: one evaluation per stage");
            // One assembly per accepted step: a retry from the same start reuses K and D.
            assert_eq!(st.work.jacobian_assemblies, st.accepted, "{kind}: one assembly per start");
        }
    }
}

/// x(t) of x'' = −ω²x − c·x' from x = 1 at rest (underdamped).
fn damped_exact(omega: f64, c: f64, t: f64) -> f64 {
    let decay = 0.5 * c;
    let wd = (omega * omega - decay * decay).sqrt();
    (-decay * t).exp() * ((wd * t).cos() + decay / wd * (wd * t).sin())
}

#[test]
fn on_a_linear_scene_error_controlled_steps_keep_the_factorization_while_h_holds() {
    let (omega, c, t_end) = (20.0, 0.5, 2.0);
    for kind in [IntegratorKind::Rodas5p, IntegratorKind::Ros34pw2] {
        for tol in [1e-4, 1e-7] {
            let mut sys = damped(omega, c, 1.0, 0.0);
            let o = AdaptiveOptions::with_tolerances(tol, tol);
            let mut s = AdaptiveStepper::new(embedded_scheme(kind, &o), o).unwrap();
            s.run_until(&mut sys, t_end, |_, _| {}).unwrap();
            let st = *s.stats();
            let e = (sys.positions()[0][0] - damped_exact(omega, c, t_end)).abs();
            eprintln!(
                "{kind} tol {tol:.0e}: error {e:.2e}, {} accepted, {} rejected, {} factorizations, {} assemblies",
                st.accepted,
                st.rejected,
                st.factorizations(),
                st.work.jacobian_assemblies
            );
            assert!(e <= 10.0 * tol, "{kind} tol {tol:e}: error {e:e}");
            // K and D are constant: assembled once for the run.
            assert_eq!(st.work.jacobian_assemblies, 1, "{kind}: one assembly");
            // h is held while the controller's accumulated growth stays within 1.2, and the held
            // factorization serves the next attempt: measured 44 of 68 … 2 264 of 4 227
            // attempts refactor (before the rule every one did, with 67 … 4 223 steps for the
            // same errors to 10 %).
            assert!(
                10 * st.factorizations() <= 7 * st.attempts(),
                "{kind} tol {tol:e}: {} factorizations for {} attempts",
                st.factorizations(),
                st.attempts()
            );
        }
    }
}

/// x(t) of x'' = −ω²x − c·x' from (x₀, v₀) (underdamped).
fn damped_from(omega: f64, c: f64, (x0, v0): (f64, f64), t: f64) -> f64 {
    let a = 0.5 * c;
    let wd = (omega * omega - a * a).sqrt();
    (-a * t).exp() * (x0 * (wd * t).cos() + (v0 + a * x0) / wd * (wd * t).sin())
}

#[test]
fn a_linear_scene_whose_damping_changes_mid_run_is_reassembled() {
    let (omega, c, c_new) = (20.0, 0.5, 8.0);
    for kind in [IntegratorKind::Rodas5p, IntegratorKind::Ros34pw2] {
        let mut sys = damped(omega, c, 1.0, 0.0);
        let o = AdaptiveOptions::with_tolerances(1e-8, 1e-8);
        let mut s = AdaptiveStepper::new(embedded_scheme(kind, &o), o).unwrap();
        s.run_until(&mut sys, 1.0, |_, _| {}).unwrap();
        let start = (sys.positions()[0][0], sys.velocities()[0][0]);
        // The drag is force 1; `forces_mut` moves the topology version the kept K and D hang on.
        sys.forces_mut()[1].set_parameter(0, 0, c_new).unwrap();
        s.run_until(&mut sys, 2.0, |_, _| {}).unwrap();
        let exact = damped_from(omega, c_new, start, 1.0);
        let stale = damped_from(omega, c, start, 1.0);
        let e = (sys.positions()[0][0] - exact).abs();
        assert!(
            e <= 1e-6,
            "{kind}: error {e:e} against the new damping (the old one would give {:e})",
            (stale - exact).abs()
        );
        assert_eq!(s.stats().work.jacobian_assemblies, 2, "{kind}: assembled again after the change");
    }
}
