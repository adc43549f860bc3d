//! The energy guard of linearized backward Euler (issue 10, item 4): a step that is not
//! converged by construction may not create energy — or it fails, typed, with the state as it
//! was. Oracles in docs/oracles.md ("The energy guard").
//!
//! The balance of every accepted (sub-)step is measured here independently of the guard's code,
//! from the model's kinetic and potential energy and its power at the step's end:
//! ΔB = ΔK + ΔU + h·P_d(end) − h·P_e(end), against the documented tolerance
//! `ENERGY_GUARD_RTOL`·S + `ENERGY_GUARD_ROUNDING`·(K₀ + K₁ + |U₀| + |U₁|),
//! S = |ΔK| + |ΔU| + h·|P_d| + h·|P_e|.

mod common;

use common::watched::Watched;
use stiff::bench::{suite_cases, Suite};
use stiff::integrator::implicit::{ResidualWork, StepEnergy};
use stiff::integrator::Scheme;
use stiff::prelude::*;
use stiff::scene::library::{hanging_cloth, ClothOptions};

fn stiff_cloth() -> ParticleSystem<3> {
    Cloth::new(16).stiffness(1e12).bend_stiffness(1e10).build().unwrap()
}

/// Steps `sys` `steps` times with h; returns the first error, after checking that it left the
/// state (time, positions, velocities, energy ledger) exactly as before the step.
fn run<S: Scheme<3>>(sys: &mut ParticleSystem<3>, scheme: &mut Watched<S>, h: f64, steps: usize) -> Option<StepError> {
    for _ in 0..steps {
        let (x0, v0, t0, e0) = (sys.positions().to_vec(), sys.velocities().to_vec(), sys.time(), sys.energy());
        if let Err(e) = sys.step(scheme, h) {
            assert_eq!(sys.positions(), &x0[..], "positions changed by the failed step: {e}");
            assert_eq!(sys.velocities(), &v0[..], "velocities changed by the failed step: {e}");
            assert_eq!(sys.time(), t0);
            assert_eq!(sys.energy(), e0);
            assert_eq!(scheme.other_failures, 0, "unexpected failure of a linearized step: {e}");
            return Some(e);
        }
    }
    assert_eq!(scheme.other_failures, 0, "unexpected failure of a linearized step");
    None
}

#[test]
fn the_stiff_cloth_keeps_its_balance_on_every_accepted_sub_step() {
    // Unguarded, 30 such steps raised the balance by 3.9e3 J (3.3e11 J before the potential
    // check). With the guard every accepted sub-step stays within its budget, and the guard
    // itself (not only the potential check) refuses some of them.
    let h = 1.0 / 30.0;
    let mut sys = stiff_cloth();
    let mut lbe = Watched::new(LinearizedBackwardEuler::default());
    let failure = run(&mut sys, &mut lbe, h, 30);
    if let Some(e) = &failure {
        assert!(
            matches!(e, StepError::HalvingLimit { last, .. }
                if matches!(**last, StepError::EnergyRise { .. } | StepError::StepCheckFailed { .. })),
            "{e}"
        );
    }
    assert!(!lbe.accepted.is_empty());
    let (mut rise, mut allowed) = (0.0, 0.0);
    for (i, m) in lbe.accepted.iter().enumerate() {
        assert!(
            m.rise() <= m.allowed(),
            "accepted sub-step {i} rose by {:.3e} J > {:.3e} J: {m:?}",
            m.rise(),
            m.allowed()
        );
        rise += m.rise();
        allowed += m.allowed();
    }
    assert!(rise <= allowed, "{rise} > {allowed}");
    assert!(lbe.energy_rises > 0, "the energy guard never acted ({} potential rises)", lbe.potential_rises);
}

#[test]
fn the_undamped_32x32_cloth_at_animation_steps_converges_within_bounds_or_fails_typed() {
    // Issue 10's case: before the guard, linearized backward Euler ran this cloth for 1 s at
    // h = 1/30 in one iteration per step and ended ~1000 m from converged backward Euler, Ok.
    // Now every accepted sub-step keeps its energy budget (or the step fails typed with the
    // state unchanged, checked by `run`), and the cloth stays within 1 m of converged backward
    // Euler over the first frames of the fall (0.55 m after 1 s, docs/newton-counts.txt).
    let h = 1.0 / 30.0;
    let opts = ClothOptions::default().n(32).stiffness(1e4).bend_stiffness(Some(1e2)).damping(0.0);
    let build = || hanging_cloth(&opts).build::<3>().unwrap().0;
    let (mut sys, mut reference) = (build(), build());
    let mut lbe = Watched::new(LinearizedBackwardEuler::default());
    let frames = 6;
    let failure = run(&mut sys, &mut lbe, h, frames);
    let mut be = BackwardEuler::default();
    for _ in 0..frames {
        reference.step(&mut be, h).expect("converged backward Euler");
    }
    for (i, m) in lbe.accepted.iter().enumerate() {
        assert!(m.rise() <= m.allowed(), "accepted sub-step {i} rose by {:.3e} J > {:.3e} J", m.rise(), m.allowed());
    }
    assert!(lbe.energy_rises + lbe.potential_rises > 0, "the check never refused a step: not the hard case");
    if let Some(e) = failure {
        assert!(matches!(e, StepError::HalvingLimit { .. }), "{e}");
        return;
    }
    let far = common::max_diff(sys.state().positions_flat(), reference.state().positions_flat());
    assert!(far < 1.0, "{far} m from converged backward Euler after {frames} frames");
}

#[test]
fn a_step_that_creates_energy_and_cannot_be_halved_fails_typed_with_the_state_unchanged() {
    // At h = 0.1 the stiff cloth's step at t = 0.6 still creates energy at h/1024: the whole step
    // fails, naming the energy guard, and nothing of it remains.
    let mut sys = stiff_cloth();
    let mut lbe = Watched::new(LinearizedBackwardEuler::default());
    let failure = run(&mut sys, &mut lbe, 0.1, 10).expect("the guard refuses a step");
    match &failure {
        StepError::HalvingLimit { last, halvings, .. } => {
            assert_eq!(*halvings, NewtonOptions::default().max_halvings);
            assert!(matches!(**last, StepError::EnergyRise { .. }), "{failure}");
        }
        other => panic!("expected HalvingLimit over EnergyRise, got {other}"),
    }
    let message = failure.to_string();
    assert!(message.contains("raised the energy balance") && message.contains("allowed up to"), "{message}");
    for m in &lbe.accepted {
        assert!(m.rise() <= m.allowed(), "{m:?}");
    }
}

#[test]
fn without_halving_the_first_refused_step_fails_at_once() {
    let mut sys = stiff_cloth();
    let mut lbe = Watched::new(LinearizedBackwardEuler::new(NewtonOptions::default().adaptive_halving(false)));
    let failure = run(&mut sys, &mut lbe, 1.0 / 30.0, 30).expect("a refused step");
    assert!(matches!(failure, StepError::EnergyRise { .. } | StepError::StepCheckFailed { .. }), "{failure}");
    assert_eq!(lbe.energy_rises + lbe.potential_rises, 1);
}

#[test]
fn a_linear_overdamped_scene_passes_the_guard_on_every_step() {
    // One linearized step is backward Euler's exactly here, so ΔB = −½‖Δv‖²_M − ½ΔxᵀKΔx ≤ 0
    // with the dissipation taken at the step's end. The ledger's trapezoid rule would instead
    // count ½h·(P₀ + P₁) — at h·c/m = 100 the first step "dissipates" far more than the kinetic
    // energy there was, a rise no relative tolerance could tell from a blow-up.
    let mut sys = ParticleSystem::<3>::new();
    let mut springs = Vec::new();
    for i in 0..8 {
        let a = i as f64;
        // Each particle starts at its anchor, moving: the step's exchange is the kinetic energy.
        let x = [a.sin(), a.cos(), 0.1 * a];
        let p = sys.add_particle(x, [1.0 - 0.2 * a, 0.5, -0.3 * a], 0.5 + 0.1 * a).unwrap();
        springs.push(AnchorSpring { particle: p, anchor: x, stiffness: 1e4 * (1.0 + a) });
    }
    sys.add_force(Box::new(AnchorSprings::from_springs(springs))).unwrap();
    sys.add_force(Box::new(Gravity::new([0.0, 0.0, -9.81]))).unwrap();
    sys.add_force(Box::new(Drag::new(500.0))).unwrap();
    assert!(sys.model().properties().linear);
    let h = 0.1;
    let mut lbe = LinearizedBackwardEuler::default();
    for s in 0..20 {
        let t = sys.time();
        let (model, state) = sys.parts_mut();
        let mut e = StepEnergy::start(model, t, state.positions_flat(), state.velocities_flat());
        let (p0, _) = model.power(t, state.positions_flat(), state.velocities_flat());
        let stats = sys.step(&mut lbe, h).unwrap();
        assert_eq!(stats.step_halvings, 0);
        let (model, state) = sys.parts_mut();
        e.finish(model, h, t + h, state.positions_flat(), state.velocities_flat());
        assert!(e.passes(), "step {s}: {e:?}");
        let size = e.kinetic_before + e.kinetic_after + e.potential_before.abs() + e.potential_after.abs();
        assert!(e.rise() <= 1e-12 * size, "step {s}: backward Euler raised the balance by {:.3e} J", e.rise());
        if s == 0 {
            let trapezoid = e.rise() + 0.5 * h * p0 - 0.5 * e.dissipated;
            assert!(
                trapezoid > 0.5 * e.exchange(),
                "trapezoid rise {trapezoid:.3e} J, exchange {:.3e} J",
                e.exchange()
            );
        }
    }
}

/// y ↦ yᵀAy for a dense symmetric A.
fn quad(a: &[[f64; 3]; 3], y: &[f64; 3]) -> f64 {
    (0..3).map(|i| (0..3).map(|j| y[i] * a[i][j] * y[j]).sum::<f64>()).sum()
}

fn mat_vec(a: &[[f64; 3]; 3], y: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|j| a[i][j] * y[j]).sum())
}

/// G_A(a, b) = ¼(‖a‖²_A + ‖2a − b‖²_A).
fn g_norm(a_mat: &[[f64; 3]; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let two_a_b: [f64; 3] = std::array::from_fn(|k| 2.0 * a[k] - b[k]);
    0.25 * (quad(a_mat, a) + quad(a_mat, &two_a_b))
}

#[test]
fn bdf2s_g_energy_rises_by_the_residuals_work_less_its_second_differences() {
    // The identity of `ResidualWork` (docs/oracles.md), on a linear 3-DOF system
    // f = −Kx − Cv + f_e, constant step, for an arbitrary (unconverged) v₊ and for the converged
    // one: E_G(n+1) − E_G(n) + h·P_d − h·P_e = (3/2)·v₊ᵀg − ¼(‖Δ²v‖²_M + ‖Δ²x‖²_K), with
    // E_G = G_M(v₊, v_n) + G_K(x₊, x_n); converged (g = 0) it never rises.
    let m = [[2.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 1.3]];
    let k = [[300.0, -40.0, 10.0], [-40.0, 120.0, -25.0], [10.0, -25.0, 80.0]];
    let cd = [[3.0, 0.5, 0.0], [0.5, 1.0, 0.2], [0.0, 0.2, 0.7]];
    let fe = [0.3, -9.81, 1.0];
    let h = 0.05;
    let c = 2.0 * h / 3.0;
    let (x_prev, x_n) = ([0.1, -0.2, 0.05], [0.12, -0.15, 0.02]);
    let (v_prev, v_n) = ([0.4, 1.0, -0.6], [0.3, 0.8, -0.7]);
    let x_bar: [f64; 3] = std::array::from_fn(|i| (4.0 * x_n[i] - x_prev[i]) / 3.0);
    let v_bar: [f64; 3] = std::array::from_fn(|i| (4.0 * v_n[i] - v_prev[i]) / 3.0);
    let force = |x: &[f64; 3], v: &[f64; 3]| -> [f64; 3] {
        let (kx, cv) = (mat_vec(&k, x), mat_vec(&cd, v));
        std::array::from_fn(|i| -kx[i] - cv[i] + fe[i])
    };
    let masses = [m[0][0], m[1][1], m[2][2]];
    // The converged v₊ of (M + cC + c²K)v = M·v̄ − cK·x̄ + c·f_e, by Cramer's rule.
    let a: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[i][j] + c * cd[i][j] + c * c * k[i][j]));
    let kxb = mat_vec(&k, &x_bar);
    let rhs: [f64; 3] = std::array::from_fn(|i| masses[i] * v_bar[i] - c * kxb[i] + c * fe[i]);
    let det = |a: &[[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let converged: [f64; 3] = std::array::from_fn(|col| {
        let mut b = a;
        for r in 0..3 {
            b[r][col] = rhs[r];
        }
        det(&b) / det(&a)
    });
    for (case, v1) in [("unconverged", [0.9, -0.4, 0.2]), ("converged", converged)] {
        let x1: [f64; 3] = std::array::from_fn(|i| x_bar[i] + c * v1[i]);
        let f1 = force(&x1, &v1);
        let work = ResidualWork::work_of(&masses, &v1, &v_bar, |i| f1[i], c, h / c);
        let e_g = |x: &[f64; 3], xp: &[f64; 3], v: &[f64; 3], vp: &[f64; 3]| g_norm(&m, v, vp) + g_norm(&k, x, xp);
        let (p_d, p_e) = (quad(&cd, &v1), (0..3).map(|i| v1[i] * fe[i]).sum::<f64>());
        let balance = e_g(&x1, &x_n, &v1, &v_n) - e_g(&x_n, &x_prev, &v_n, &v_prev) + h * p_d - h * p_e;
        let d2v: [f64; 3] = std::array::from_fn(|i| v1[i] - 2.0 * v_n[i] + v_prev[i]);
        let d2x: [f64; 3] = std::array::from_fn(|i| x1[i] - 2.0 * x_n[i] + x_prev[i]);
        let predicted = work - 0.25 * (quad(&m, &d2v) + quad(&k, &d2x));
        let scale = e_g(&x1, &x_n, &v1, &v_n) + h * p_d.abs() + h * p_e.abs();
        eprintln!("{case}: balance {balance:.6e} J, (3/2)v₊ᵀg − ¼(…) {predicted:.6e} J, W {work:.3e} J");
        assert!((balance - predicted).abs() <= 1e-12 * scale, "{case}: {balance} vs {predicted}");
        if case == "converged" {
            assert!(work.abs() <= 1e-12 * scale, "converged W = {work:e}");
            assert!(balance <= 1e-12 * scale, "converged BDF2 raised its G-energy by {balance:e} J");
        } else {
            assert!(work.abs() > 1e-3 * scale, "the unconverged case lost its subject");
        }
    }
}

#[test]
fn no_linearized_run_of_the_quick_suite_ends_with_its_energy_risen_beyond_the_tolerance() {
    // Issue 10's target for the step check and the energy guard: every quick-suite case (and
    // the k = 1e12 cloth above), 1 s (or the case's horizon) at h = 1/30, the animation step.
    // Every accepted sub-step stays within the guard's tolerance, measured here independently
    // of the guard (`Watched`), and a run that cannot continue stops typed, state unchanged.
    let h = 1.0 / 30.0;
    let mut ran = 0;
    for case in suite_cases(Suite::Quick) {
        let Ok(mut sys) = case.scene.build() else { continue };
        sys.set_energy_tracking(true);
        let mut lbe = Watched::new(LinearizedBackwardEuler::default());
        let steps = ((case.horizon.min(1.0) / h).round() as usize).max(1);
        let failure = run(&mut sys, &mut lbe, h, steps);
        for (i, m) in lbe.accepted.iter().enumerate() {
            assert!(
                m.rise() <= m.allowed(),
                "{}: accepted sub-step {i} rose by {:.3e} J > {:.3e} J",
                case.name,
                m.rise(),
                m.allowed()
            );
        }
        if let Some(e) = &failure {
            assert!(matches!(e, StepError::HalvingLimit { .. }), "{}: {e}", case.name);
        }
        eprintln!("{}: {} accepted sub-steps, failure {failure:?}", case.name, lbe.accepted.len());
        ran += 1;
    }
    assert!(ran >= 5, "the quick suite lost its cases ({ran})");
}
