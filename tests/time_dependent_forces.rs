//! Time-dependent forces: oscillating anchors and gusting wind drag — Jacobians against finite
//! differences, closed-form solutions at the schemes' orders, the energy ledger, and the
//! autonomous form.

use std::f64::consts::{PI, TAU};

use approx::assert_relative_eq;
use stiff::force::{ForceError, Gust, OscillatingAnchor, OscillatingAnchors, Wind, WindDrag};
use stiff::integrator::explicit::Rk4;
use stiff::integrator::Integrator;
use stiff::model::Model;
use stiff::model::SystemError;
use stiff::ode::{Autonomous, OdeSystem};
use stiff::prelude::*;

fn gusty() -> Wind<3> {
    Wind::steady([1.0, 0.0, -0.2]).with_gust([0.0, 2.0, 0.5], 0.8, 0.2).with_gust([0.4, 0.0, 0.0], 2.3, -1.0)
}

fn anchor(particle: usize, stiffness: f64) -> OscillatingAnchor<3> {
    OscillatingAnchor {
        particle,
        center: [0.5, 0.0, 0.0],
        amplitude: [0.3, 0.0, 0.1],
        frequency: 0.5,
        phase: 0.4,
        stiffness,
    }
}

/// Three free particles and a pinned one, under anchors, quadratic wind drag and a spring.
fn scene() -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle([0.1, 0.2, 0.3], [0.5, -1.0, 2.0], 1.0).unwrap();
    sys.add_particle([1.0, -0.4, 0.0], [-2.0, 0.7, 0.1], 2.0).unwrap();
    sys.add_particle([0.0, 1.0, -0.5], [0.3, 0.3, -1.5], 0.5).unwrap();
    sys.add_pinned([2.0, 2.0, 2.0]).unwrap();
    let anchors = OscillatingAnchors::from_anchors(vec![anchor(0, 8.0), anchor(2, 3.0), anchor(3, 5.0)]);
    sys.add_force(Box::new(anchors)).unwrap();
    sys.add_force(Box::new(WindDrag::new(vec![0, 1, 2, 3], 0.3, 0.7, gusty()))).unwrap();
    let mut spring = HookeanSprings::new();
    spring.add(HookeanSpring { i: 0, j: 1, stiffness: 20.0, rest_length: 0.5, damping: 0.0 });
    sys.add_force(Box::new(spring)).unwrap();
    sys
}

fn dense(m: &nalgebra_sparse::CscMatrix<f64>) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; m.ncols()]; m.nrows()];
    for (i, j, v) in m.triplet_iter() {
        d[i][j] = *v;
    }
    d
}

#[test]
fn jacobians_match_finite_differences() {
    let mut sys = scene();
    sys.state_mut().t = 0.37;
    let (k, d) = sys.jacobians();
    let (k, d) = (dense(&k), dense(&d));
    let (t, x0, v0) = (sys.time(), sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    let n = x0.len();
    let model = sys.model_mut();
    let force = |model: &mut Model<3>, x: &[f64], v: &[f64]| {
        let mut f = vec![0.0; n];
        model.eval_forces(t, x, v, &mut f);
        f
    };
    let delta = 1e-6;
    // Free DOFs are the first 9 (particles 0..3 in order); the pinned particle has none.
    for j in 0..9 {
        for (wrt_velocity, jac) in [(false, &k), (true, &d)] {
            let (mut xp, mut xm, mut vp, mut vm) = (x0.clone(), x0.clone(), v0.clone(), v0.clone());
            if wrt_velocity {
                vp[j] += delta;
                vm[j] -= delta;
            } else {
                xp[j] += delta;
                xm[j] -= delta;
            }
            let (fp, fm) = (force(model, &xp, &vp), force(model, &xm, &vm));
            for i in 0..9 {
                let fd = (fp[i] - fm[i]) / (2.0 * delta);
                // Central differences: truncation δ²|f'''| ≲ 1e-11 (smooth forces away from
                // u = 0 and ℓ = 0) plus rounding ε|f|/δ ≈ 1e-9 for |f| ~ 10.
                assert!(
                    (fd - jac[i][j]).abs() < 1e-7 * (1.0 + fd.abs()),
                    "{}[{i}][{j}] = {} vs finite difference {fd}",
                    if wrt_velocity { "D" } else { "K" },
                    jac[i][j]
                );
            }
        }
    }
    // The quadratic drag's D is not a multiple of I (its uuᵀ term), so the check is not trivial.
    assert!(d[0][1].abs() > 1e-3, "D[0][1] = {}", d[0][1]);
}

#[test]
fn wind_drag_jacobian_at_zero_relative_velocity_is_the_linear_part() {
    let wind = gusty();
    let t = 0.9;
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle([0.0; 3], wind.velocity(t), 1.0).unwrap();
    sys.add_force(Box::new(WindDrag::new(vec![0], 0.3, 0.7, wind))).unwrap();
    sys.state_mut().t = t;
    let d = dense(&sys.jacobians().1);
    for (r, row) in d.iter().enumerate() {
        for (c, &x) in row.iter().enumerate() {
            assert_eq!(x, if r == c { -0.3 } else { 0.0 });
        }
    }
}

/// A mass m on an oscillating anchor: x'' = −ω₀²(x − c₀ − a·sin(Ωt + φ)), solved exactly:
/// x = c₀ + a·ρ·sin(Ωt + φ) + A cos ω₀t + B sin ω₀t with ρ = ω₀²/(ω₀² − Ω²).
fn driven_oscillator_error(integrator: &mut dyn Integrator<3>, h: f64) -> f64 {
    let (m, k) = (2.0, 8.0);
    let an = anchor(0, k);
    let (w0, big_w) = ((k / m).sqrt(), TAU * an.frequency);
    let rho = w0 * w0 / (w0 * w0 - big_w * big_w);
    let (x0, v0) = ([0.2, -0.1, 0.4], [0.0, 0.5, -0.3]);
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle(x0, v0, m).unwrap();
    sys.add_force(Box::new(OscillatingAnchors::from_anchors(vec![an]))).unwrap();
    let t_end = 3.0;
    sys.run_until(integrator, h, t_end, |_, _| {}).unwrap();
    let exact = |c: usize, t: f64| {
        let xp = |t: f64| an.center[c] + an.amplitude[c] * rho * (big_w * t + an.phase).sin();
        let vp = |t: f64| an.amplitude[c] * rho * big_w * (big_w * t + an.phase).cos();
        let (a, b) = (x0[c] - xp(0.0), (v0[c] - vp(0.0)) / w0);
        xp(t) + a * (w0 * t).cos() + b * (w0 * t).sin()
    };
    (0..3).map(|c| (sys.positions()[0][c] - exact(c, t_end)).abs()).fold(0.0, f64::max)
}

#[test]
fn oscillating_anchor_matches_the_driven_oscillator_at_each_order() {
    for kind in [IntegratorKind::Rk4, IntegratorKind::VelocityVerlet, IntegratorKind::SymplecticEuler] {
        let (name, order) = (kind.name(), kind.order() as f64);
        let make = || kind.build::<3>();
        let e1 = driven_oscillator_error(make().as_mut(), 0.01);
        let e2 = driven_oscillator_error(make().as_mut(), 0.005);
        let measured = (e1 / e2).log2();
        // Halving h divides the error by 2^p; ±0.2 leaves room for the next-order term. A
        // stage evaluated at the wrong time would drop the order to 1.
        assert!((measured - order).abs() < 0.2, "{name}: order {measured} ({e1:e} → {e2:e})");
    }
}

#[test]
fn linear_wind_drag_matches_the_closed_form() {
    // v' = −γ(v − w(t)), w = w₀ + a·sin(Ωt + φ): v = w₀ + s(t) + (v₀ − w₀ − s(0))e^{−γt} with the
    // steady response s(t) = aγ/(γ² + Ω²)·(γ sin(Ωt + φ) − Ω cos(Ωt + φ)).
    let (m, c1) = (0.5, 1.5);
    let gamma = c1 / m;
    let gust = Gust { amplitude: [0.0, 2.0, 0.5], frequency: 0.8, phase: 0.2 };
    let wind = Wind { mean: [1.0, 0.0, -0.2], gusts: vec![gust] };
    let big_w = TAU * gust.frequency;
    let v0 = [0.0, -1.0, 3.0];
    let s = |c: usize, t: f64| {
        let ph = big_w * t + gust.phase;
        gust.amplitude[c] * gamma / (gamma * gamma + big_w * big_w) * (gamma * ph.sin() - big_w * ph.cos())
    };
    let exact = |c: usize, t: f64| wind.mean[c] + s(c, t) + (v0[c] - wind.mean[c] - s(c, 0.0)) * (-gamma * t).exp();
    let run = |h: f64| {
        let mut sys = ParticleSystem::<3>::new();
        sys.add_particle([0.0; 3], v0, m).unwrap();
        sys.add_force(Box::new(WindDrag::new(vec![0], c1, 0.0, wind.clone()))).unwrap();
        sys.run_until(&mut Rk4::default(), h, 2.0, |_, _| {}).unwrap();
        (0..3).map(|c| (sys.velocities()[0][c] - exact(c, 2.0)).abs()).fold(0.0, f64::max)
    };
    let (e1, e2) = (run(0.02), run(0.01));
    let order = (e1 / e2).log2();
    assert!((order - 4.0).abs() < 0.2, "order {order} ({e1:e} → {e2:e})");
    // hγ = 0.06: the RK4 error is ~(hγ)⁴/120·|v| per unit γt, ≈ 1e-7 here.
    assert!(e1 < 1e-6, "error {e1}");
}

#[test]
fn quadratic_drag_reaches_terminal_velocity() {
    // Falling in still air with f = −c₂|v|v: terminal speed √(mg/c₂).
    let (m, c2, g) = (0.2, 0.05, 9.81);
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle([0.0; 3], [0.0; 3], m).unwrap();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    sys.add_force(Box::new(WindDrag::new(vec![0], 0.0, c2, Wind::default()))).unwrap();
    sys.run_until(&mut Rk4::default(), 0.01, 20.0, |_, _| {}).unwrap();
    // The approach is like tanh(g t / v_T), v_T ≈ 6.3 m/s: after 20 s it is within 1e-10.
    assert_relative_eq!(-sys.velocities()[0][2], (m * g / c2).sqrt(), max_relative = 1e-9);
}

/// Drift of the ledger's balance K + U + dissipated − external over a run with RK4.
fn balance_drift(h: f64) -> f64 {
    let mut sys = scene();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    let e0 = sys.energy().balance();
    sys.run_until(&mut Rk4::default(), h, 2.0, |_, _| {}).unwrap();
    let e = sys.energy();
    // The anchors and the wind really do work on the system.
    assert!(e.external_work.abs() > 0.1 && e.dissipated.abs() > 0.1, "{e:?}");
    (e.balance() - e0).abs()
}

#[test]
fn energy_ledger_books_the_anchors_work_as_external() {
    // The ledger integrates the powers by the trapezoidal rule (error O(h²)); RK4's own error is
    // O(h⁴). So the balance drift converges at order 2 — it would stay O(1) if the anchors'
    // work were not booked.
    let (d1, d2) = (balance_drift(0.004), balance_drift(0.002));
    let order = (d1 / d2).log2();
    assert!((order - 2.0).abs() < 0.3, "drift {d1:e} → {d2:e}, order {order}");
    assert!(d1 < 1e-3, "drift {d1}");
}

#[test]
fn scene_properties_report_time_dependence() {
    let mut sys = scene();
    let p = sys.model_mut().properties();
    assert!(p.time_dependent && p.velocity_dependent && !p.linear && !p.variational);
    let anchors = OscillatingAnchors::from_anchors(vec![anchor(0, 1.0)]);
    let fp = Force::<3>::properties(&anchors);
    assert!(fp.time_dependent && fp.linear && !fp.conservative && !fp.velocity_dependent);
    let wind = Force::<3>::properties(&WindDrag::new(vec![0], 1.0, 0.0, gusty()));
    assert!(wind.time_dependent && wind.velocity_dependent && wind.linear);
    assert!(!Force::<3>::properties(&WindDrag::new(vec![0], 1.0, 0.5, gusty())).linear);
}

#[test]
fn anchor_path_and_wind_values() {
    let a = anchor(0, 1.0);
    // c(t) = c₀ + a·sin(πt + 0.4); ċ = π·a·cos(πt + 0.4).
    let t = 0.3;
    let s = (PI * t + 0.4).sin();
    assert_relative_eq!(a.anchor(t)[..], [0.5 + 0.3 * s, 0.0, 0.1 * s][..], max_relative = 1e-15);
    let c = (PI * t + 0.4).cos();
    assert_relative_eq!(a.anchor_velocity(t)[..], [0.3 * PI * c, 0.0, 0.1 * PI * c][..], max_relative = 1e-15);
    let w = gusty().velocity(t);
    let expect = [
        1.0 + 0.4 * (TAU * 2.3 * t - 1.0).sin(),
        2.0 * (TAU * 0.8 * t + 0.2).sin(),
        -0.2 + 0.5 * (TAU * 0.8 * t + 0.2).sin(),
    ];
    assert_relative_eq!(w[..], expect[..], max_relative = 1e-15);
}

#[test]
fn bad_parameters_are_errors() {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_particle([0.0; 3], [0.0; 3], 1.0).unwrap();
    let bad_amp = OscillatingAnchor { amplitude: [0.0, f64::NAN, 0.0], ..anchor(0, 1.0) };
    let bad_freq = OscillatingAnchor { frequency: -1.0, ..anchor(0, 1.0) };
    let missing = anchor(5, 1.0);
    for (a, what) in [(bad_amp, "amplitude"), (bad_freq, "frequency")] {
        let err = sys.add_force(Box::new(OscillatingAnchors::from_anchors(vec![a]))).unwrap_err();
        assert!(
            matches!(err, SystemError::Force { source: ForceError::InvalidParameter { parameter, .. }, .. } if parameter == what),
            "{err}"
        );
    }
    let err = sys.add_force(Box::new(OscillatingAnchors::from_anchors(vec![missing]))).unwrap_err();
    assert!(matches!(err, SystemError::Force { source: ForceError::ParticleOutOfRange { particle: 5, .. }, .. }));
    let err = sys.add_force(Box::new(WindDrag::new(vec![0], -1.0, 0.0, Wind::default()))).unwrap_err();
    assert!(err.to_string().contains("linear coefficient"), "{err}");
    let stormy = Wind::steady([0.0; 3]).with_gust([f64::INFINITY, 0.0, 0.0], 1.0, 0.0);
    assert!(sys.add_force(Box::new(WindDrag::new(vec![0], 1.0, 0.0, stormy))).is_err());
    assert!(sys.add_force(Box::new(WindDrag::new(vec![1], 1.0, 0.0, Wind::default()))).is_err());
    // Nothing was added.
    assert!(sys.model().forces().is_empty());
}

#[test]
fn removing_particles_renumbers_the_forces() {
    let mut sys = scene();
    sys.remove_particles(&[0]).unwrap();
    // The anchor on old particle 0 is gone; old 2 and 3 are now 1 and 2.
    sys.validate().unwrap();
    sys.run_until(&mut Rk4::default(), 0.01, 0.1, |_, _| {}).unwrap();
}

/// `Autonomous` takes its system by value; this lends it a model.
struct Lent<'a>(&'a mut Model<3>);

impl OdeSystem for Lent<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        self.0.rhs(t, y, dydt)
    }
}

#[test]
fn autonomous_form_gives_the_same_trajectory() {
    // The same time-dependent scene stepped by RK4 through the particle system (time t passed
    // to the stages) and as y = (x, v, τ) with τ' = 1. Stage times agree exactly while τ = t;
    // τ accumulates h/6·(1 + 2 + 2 + 1) per step instead of h, a rounding-level difference.
    let (h, steps) = (0.01, 300);
    let mut direct = scene();
    for _ in 0..steps {
        direct.step(&mut Rk4::default(), h).unwrap();
    }
    let mut other = scene();
    let y0 = other.state().y().to_vec();
    let mut y = Autonomous::<Lent>::initial_state(&y0, 0.0);
    let mut auto = Autonomous::new(Lent(other.model_mut()));
    let mut rk4 = Rk4::default();
    for _ in 0..steps {
        // The autonomous system ignores the t argument; τ lives in y.
        rk4.step_ode(&mut auto, f64::NAN, &mut y, h);
    }
    let n = y0.len();
    assert_relative_eq!(y[n], 3.0, max_relative = 1e-13);
    let scale = direct.state().y().iter().fold(1.0_f64, |m, c| m.max(c.abs()));
    let diff = direct.state().y().iter().zip(&y[..n]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    // Rounding-level: a few ulps per step of an O(scale) state over 300 steps (measured:
    // bitwise identical, since h/6·6 rounds back to h for h = 0.01).
    assert!(diff < 1e-12 * scale, "max difference {diff:e}");
}
