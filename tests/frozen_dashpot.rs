//! The frozen dashpot (`DampingJacobian::Frozen`, the default since session 6; issue 10 item 1): the spring dampers'
//! direction taken at a reference point of the step while a fixed-step implicit scheme solves it.
//!
//! Oracles (docs/oracles.md, "Frozen dashpot"): the frozen force is −k(ℓ − L)d̂ − k_d(n̄·u)n̄, so
//! its K and D are the central finite differences of `Model::eval_forces` while frozen (step
//! and tolerance as in tests/jacobian_fd.rs) and D does not depend on x; a frozen step's system
//! matrix is symmetric and Cholesky/LDLᵀ solves it; with an exact Jacobian Newton's local phase
//! is quadratic (r_{k+1} ≤ C·r_k², Kelley 1995 Thm. 5.1.1); a direction error O(h^p) with p the
//! scheme's order keeps that order (measured slopes against an RK4 reference of the true force);
//! backward Euler on a variational scene minimizes the incremental potential, so an undriven
//! damped chain's K + U never rises; outside a step the force is the exact one, bitwise.

#[path = "../examples/newton_counts/scenes.rs"]
#[allow(dead_code)]
mod scenes;

mod common;

use common::{dense, tight};
use stiff::assembly::JacobianWriter;
use stiff::force::{DampingJacobian, EvalContext, Force, Gravity, HookeanSpring, HookeanSprings};
use stiff::linsolve::LinearSolverKind;
use stiff::prelude::*;

/// A damped 3-D scene with stretched and compressed springs, moving: 5 free particles.
fn damped_scene(mode: DampingJacobian) -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    let x = [[0.0, 0.0, 0.0], [0.4, 0.1, 0.0], [0.7, 0.5, 0.2], [0.2, 0.8, -0.1], [0.9, 0.9, 0.4]];
    for (p, xp) in x.iter().enumerate() {
        let v = [0.3 * (p as f64).sin(), -0.2 + 0.1 * p as f64, 0.4 * (p as f64).cos()];
        sys.add_particle(*xp, v, 0.1 + 0.05 * p as f64).unwrap();
    }
    let pairs = [(0, 1, 0.5), (1, 2, 0.3), (2, 3, 0.7), (3, 0, 0.6), (1, 4, 0.9), (2, 4, 0.4)];
    let springs = pairs
        .iter()
        .map(|&(i, j, rest)| HookeanSpring { i, j, stiffness: 40.0, rest_length: rest, damping: 3.0 })
        .collect();
    sys.add_force(Box::new(HookeanSprings::from_springs(springs).with_damping_jacobian(mode))).unwrap();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    sys
}

/// Free-DOF Jacobian of f by central differences in x (`velocity` false) or v.
fn fd_jacobian(sys: &mut ParticleSystem<3>, velocity: bool, step: f64) -> Vec<Vec<f64>> {
    let free: Vec<usize> = sys.model().dofs().free_particles().to_vec();
    let n = 3 * free.len();
    let (t, x0, v0) = (sys.time(), sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    let mut out = vec![vec![0.0; n]; n];
    let (mut fp, mut fm) = (vec![0.0; x0.len()], vec![0.0; x0.len()]);
    for (c, pc) in free.iter().enumerate().flat_map(|(k, &p)| (0..3).map(move |r| (3 * k + r, 3 * p + r))) {
        let (mut xp, mut xm, mut vp, mut vm) = (x0.clone(), x0.clone(), v0.clone(), v0.clone());
        if velocity {
            vp[pc] += step;
            vm[pc] -= step;
        } else {
            xp[pc] += step;
            xm[pc] -= step;
        }
        sys.model_mut().eval_forces(t, &xp, &vp, &mut fp);
        sys.model_mut().eval_forces(t, &xm, &vm, &mut fm);
        for (r, pr) in free.iter().flat_map(|&p| (0..3).map(move |r| 3 * p + r)).enumerate() {
            out[r][c] = (fp[pr] - fm[pr]) / (2.0 * step);
        }
    }
    out
}

fn max_entry(a: &[Vec<f64>]) -> f64 {
    a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter().flatten().zip(b.iter().flatten()).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Reference positions: the state's, moved so that every direction differs from the current one.
fn reference_positions(sys: &ParticleSystem<3>) -> Vec<f64> {
    sys.state().positions_flat().iter().enumerate().map(|(k, x)| x + 0.15 * ((k as f64) * 1.3).sin()).collect()
}

#[test]
fn frozen_force_jacobians_match_finite_differences_and_are_symmetric() {
    let mut sys = damped_scene(DampingJacobian::Frozen);
    let x_ref = reference_positions(&sys);
    let t = sys.time();
    assert!(!sys.model().properties().symmetric, "not frozen: the exact, non-symmetric Jacobian");
    assert!(sys.model_mut().freeze_damping_directions(t, Some(&x_ref)));
    let p = sys.model().properties();
    assert!(p.symmetric && p.variational, "{p:?}");
    let (k, d) = sys.jacobians();
    let (k, d) = (dense(&k), dense(&d));
    // Steps and tolerance of tests/jacobian_fd.rs (smallest distance here ≈ 0.33 m).
    let fd_k = fd_jacobian(&mut sys, false, 1e-5 * 0.3);
    let fd_d = fd_jacobian(&mut sys, true, 1e-6);
    assert!(max_diff(&k, &fd_k) <= 1e-6 * max_entry(&k), "K: {:e} off", max_diff(&k, &fd_k));
    assert!(max_diff(&d, &fd_d) <= 1e-6 * max_entry(&d), "D: {:e} off", max_diff(&d, &fd_d));
    for (a, name) in [(&k, "K"), (&d, "D")] {
        for r in 0..a.len() {
            for c in 0..r {
                assert!((a[r][c] - a[c][r]).abs() <= 1e-12 * max_entry(a), "{name} not symmetric at ({r}, {c})");
            }
        }
    }
    // The frozen force really differs from the exact one (else the checks above prove nothing
    // about the frozen branch): the exact damper's ∂f/∂x is O(k_d·|u|/ℓ) = O(1) here.
    let mut exact = damped_scene(DampingJacobian::Full);
    let (k_exact, _) = exact.jacobians();
    assert!(max_diff(&k, &dense(&k_exact)) > 1e-2 * max_entry(&k));
    // Thawed, the Jacobian is the exact one again.
    assert!(sys.model_mut().freeze_damping_directions(t, None));
    assert!(!sys.model().properties().symmetric);
    let (k_thawed, _) = sys.jacobians();
    assert_eq!(max_diff(&dense(&k_thawed), &dense(&k_exact)), 0.0);
}

#[test]
fn the_reference_jacobian_is_the_derivative_of_the_frozen_force_in_the_reference_point() {
    // K̄ = ∂f/∂x̄ (`Force::add_damping_reference_jacobian`, what the gradients of a frozen step
    // need) against central differences of the force frozen at x̄ ± ε·e_c, at fixed x and v;
    // step and tolerance as for K above (smallest reference distance ≈ 0.3 m).
    let mut sys = damped_scene(DampingJacobian::Frozen);
    let x_ref = reference_positions(&sys);
    let t = sys.time();
    let (x, v) = (sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    let pattern = sys.model_mut().pattern().clone();
    let n = pattern.dim();
    assert_eq!(n, x.len(), "every particle is free");
    let mut kbar = vec![0.0; pattern.nnz()];
    let written = {
        let mut w = JacobianWriter::new(pattern.force_slots(0), pattern.diagonal_slots(), &mut kbar, None, false);
        let (xp, vp) = (sys.positions().to_vec(), sys.velocities().to_vec());
        let ctx = EvalContext { t, x: &xp, v: &vp, masses: sys.model().masses() };
        let springs = &sys.model().forces()[0];
        assert!(!springs.add_damping_reference_jacobian(&ctx, &mut w), "not frozen: no reference part");
        assert!(sys.model_mut().freeze_damping_directions(t, Some(&x_ref)));
        let ctx = EvalContext { t, x: &xp, v: &vp, masses: sys.model().masses() };
        sys.model().forces()[0].add_damping_reference_jacobian(&ctx, &mut w)
    };
    assert!(written);
    let mut k = vec![vec![0.0; n]; n];
    let (cp, ri) = (pattern.col_offsets(), pattern.row_indices());
    for c in 0..n {
        for slot in cp[c]..cp[c + 1] {
            k[ri[slot]][c] = kbar[slot];
        }
    }
    let eps = 1e-5 * 0.3;
    let mut fd = vec![vec![0.0; n]; n];
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for c in 0..n {
        let (mut rp, mut rm) = (x_ref.clone(), x_ref.clone());
        rp[c] += eps;
        rm[c] -= eps;
        sys.model_mut().freeze_damping_directions(t, Some(&rp));
        sys.model_mut().eval_forces(t, &x, &v, &mut fp);
        sys.model_mut().freeze_damping_directions(t, Some(&rm));
        sys.model_mut().eval_forces(t, &x, &v, &mut fm);
        for r in 0..n {
            fd[r][c] = (fp[r] - fm[r]) / (2.0 * eps);
        }
    }
    // Not vacuous: the dampers move (|u| ~ 0.3 m/s, k_d = 3) and turn with x̄.
    assert!(max_entry(&k) > 0.1, "K̄ is {:e} at most", max_entry(&k));
    assert!(max_diff(&k, &fd) <= 1e-6 * max_entry(&k), "K̄: {:e} off (largest {:e})", max_diff(&k, &fd), max_entry(&k));
    sys.model_mut().freeze_damping_directions(t, None);
}

#[test]
fn the_frozen_force_dissipation_and_ledger_part_use_one_direction() {
    let springs: Vec<HookeanSpring> = vec![
        HookeanSpring { i: 0, j: 1, stiffness: 10.0, rest_length: 1.0, damping: 2.0 },
        HookeanSpring { i: 1, j: 2, stiffness: 5.0, rest_length: 0.5, damping: 1.5 },
    ];
    let x = [[0.0, 0.0], [1.2, 0.3], [1.5, 1.0]];
    let v = [[0.1, -0.4], [0.7, 0.2], [-0.3, 0.5]];
    let x_ref = [[0.1, 0.0], [1.0, 0.6], [1.9, 0.8]];
    let masses = [1.0; 3];
    let ctx = EvalContext { t: 0.0, x: &x, v: &v, masses: &masses };
    let mut frozen = HookeanSprings::from_springs(springs.clone()).with_damping_jacobian(DampingJacobian::Frozen);
    assert!(Force::<2>::freeze_damping_direction(&mut frozen, Some(&x_ref)));
    let (mut f, mut f_nc, mut f_nc_alone) = ([[0.0; 2]; 3], [[0.0; 2]; 3], [[0.0; 2]; 3]);
    frozen.add_force_and_nonconservative(&ctx, &mut f, &mut f_nc);
    frozen.add_nonconservative_force(&ctx, &mut f_nc_alone);
    let mut f_alone = [[0.0; 2]; 3];
    frozen.add_force(&ctx, &mut f_alone);
    assert_eq!(f, f_alone);
    // The damper part by hand, along n̄ = d̂(x_ref); R = ½k_d(n̄·u)² and −∂R/∂v = f_nc.
    let mut expected = [[0.0; 2]; 3];
    let mut r_expected = 0.0;
    for s in &springs {
        let d = [x_ref[s.i][0] - x_ref[s.j][0], x_ref[s.i][1] - x_ref[s.j][1]];
        let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let n = [d[0] / l, d[1] / l];
        let un = (v[s.i][0] - v[s.j][0]) * n[0] + (v[s.i][1] - v[s.j][1]) * n[1];
        r_expected += 0.5 * s.damping * un * un;
        for r in 0..2 {
            expected[s.i][r] -= s.damping * un * n[r];
            expected[s.j][r] += s.damping * un * n[r];
        }
    }
    for p in 0..3 {
        for r in 0..2 {
            assert!((f_nc[p][r] - expected[p][r]).abs() < 1e-14, "{f_nc:?} vs {expected:?}");
            assert_eq!(f_nc[p][r], f_nc_alone[p][r]);
        }
    }
    let r = Force::<2>::rayleigh_dissipation(&frozen, &ctx).unwrap();
    assert!((r - r_expected).abs() < 1e-14, "{r} vs {r_expected}");
    // Thawed: bitwise the exact force of a `Full` set.
    assert!(Force::<2>::freeze_damping_direction(&mut frozen, None));
    let full = HookeanSprings::from_springs(springs).with_damping_jacobian(DampingJacobian::Full);
    let (mut a, mut b) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
    frozen.add_force(&ctx, &mut a);
    full.add_force(&ctx, &mut b);
    assert_eq!(a, b);
    // Other modes ignore the hook.
    let mut sym = HookeanSprings::from_springs(vec![]).with_damping_jacobian(DampingJacobian::Symmetric);
    assert!(!Force::<2>::freeze_damping_direction(&mut sym, Some(&x_ref)));
}

#[test]
fn a_frozen_step_is_solved_by_cholesky_on_a_symmetric_matrix_and_the_force_after_it_is_exact() {
    // The damped cloth with frozen dampers: a fixed backward-Euler step freezes them.
    let mut sys = scenes::damped_cloth(8, 1e4, Some(DampingJacobian::Frozen));
    let mut be = BackwardEuler::default();
    for _ in 0..3 {
        let stats = sys.step(&mut be, 1.0 / 30.0).unwrap();
        assert!(matches!(stats.linear_solver, Some(LinearSolverKind::Cholesky | LinearSolverKind::Ldlt)), "{stats}");
        assert_eq!(stats.krylov_iterations, 0, "{stats}");
    }
    let a = be.newton().system_matrix().expect("assembled");
    let (cp, ri, values) = (a.col_offsets(), a.row_indices(), a.values());
    let entry = |r: usize, c: usize| (cp[c]..cp[c + 1]).find(|&q| ri[q] == r).map_or(0.0, |q| values[q]);
    let scale = values.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for c in 0..a.dim() {
        for q in cp[c]..cp[c + 1] {
            let r = ri[q];
            assert!((values[q] - entry(c, r)).abs() <= 1e-14 * scale, "A not symmetric at ({r}, {c})");
        }
    }
    // Outside the step: the exact (non-symmetric) Jacobian and the exact force, bitwise that of
    // a `Full` spring set at the same state.
    assert!(!sys.model().properties().symmetric);
    let mut full = scenes::damped_cloth(8, 1e4, Some(DampingJacobian::Full));
    *full.state_mut() = sys.state().clone();
    let (t, x, v) = (sys.time(), sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    let (mut fa, mut fb) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    sys.model_mut().eval_forces(t, &x, &v, &mut fa);
    full.model_mut().eval_forces(t, &x, &v, &mut fb);
    assert_eq!(fa, fb);
}

/// Largest r_{k+1}/r_k² over the local phase of a residual history (r_k below `local`,
/// r_{k+1} above `floor`).
fn quadratic_constant(r: &[f64], local: f64, floor: f64) -> f64 {
    r.windows(2).filter(|w| w[0] < local && w[1] > floor).map(|w| w[1] / (w[0] * w[0])).fold(0.0, f64::max)
}

#[test]
fn newton_is_quadratic_with_the_default_frozen_dashpot_on_a_moving_chain_and_cloth() {
    assert_eq!(DampingJacobian::default(), DampingJacobian::Frozen, "the frozen dashpot is the default");
    let options = NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-13);
    let h = 1.0 / 30.0;
    type Build = fn() -> ParticleSystem<3>;
    let cases: [(&str, Build, usize); 2] = [
        // The scenes' springs as built: the default treatment.
        ("chain", || scenes::damped_chain(None), 5),
        ("cloth", || scenes::damped_cloth(10, 1e4, None), 4),
    ];
    for (name, build, warmup) in cases {
        let mut sys = build();
        let mut be = BackwardEuler::new(options);
        for _ in 0..warmup {
            sys.step(&mut be, h).unwrap();
        }
        let stats = sys.step(&mut be, h).unwrap();
        assert!(matches!(stats.linear_solver, Some(LinearSolverKind::Cholesky | LinearSolverKind::Ldlt)), "{stats}");
        let r = stats.residuals.as_slice();
        // Kelley's bound with the exact Jacobian: the constant ‖A⁻¹‖·‖g''‖/2 in m/s units of ‖g‖.
        // 1e3 leaves margin over what GMRES-on-the-exact-system gave (49 and 31); linear
        // convergence at rate q would give q/r_k ≥ 1e6 at r_k ≤ 1e-6.
        // Residuals below 1e-10 m/s are rounding: 16ε·h·|f|/m with the chain's |f| ~ 1e3 N on
        // 0.01 kg is ~1e-11 m/s (its last iterate, 1.4e-11, sits there).
        let c = quadratic_constant(r, 1e-2 * r[0], 1e-10);
        println!("{name}: {stats}; residuals {r:?}; r_(k+1)/r_k² ≤ {c:.2e}");
        assert!(c <= 1e3, "{name}: r_(k+1)/r_k² = {c:e}; residuals {r:?}");
        let local = r.windows(2).filter(|w| w[0] < 1e-2 * r[0] && w[1] > 1e-10).count();
        assert!(local >= 1, "{name}: no local phase seen: {r:?}");
    }
}

/// A 2-D chain of 3 particles (0.1 kg) hanging from a pinned point by damped Hookean springs
/// (k = 1e3 N/m, k_d = 2 N·s/m, 0.25 m), released horizontally: it swings and stretches, and
/// the dampers' direction turns within a step.
fn damped_swinging_chain(mode: DampingJacobian) -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let top = sys.add_pinned([0.0, 0.0]).unwrap();
    let mut springs = HookeanSprings::new().with_damping_jacobian(mode);
    let mut prev = top;
    for i in 1..=3 {
        let p = sys.add_particle([i as f64 * 0.25, 0.0], [0.0; 2], 0.1).unwrap();
        springs.add(HookeanSpring { i: prev, j: p, stiffness: 1e3, rest_length: 0.25, damping: 2.0 });
        prev = p;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth_2d())).unwrap();
    sys.set_energy_tracking(false);
    sys
}

fn chain_positions(mode: DampingJacobian, integrator: &mut dyn Integrator<2>, h: f64, t_end: f64) -> Vec<[f64; 2]> {
    let mut sys = damped_swinging_chain(mode);
    sys.run_until(integrator, h, t_end, |_, _| {}).unwrap();
    sys.positions().to_vec()
}

fn max_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).flat_map(|(p, q)| (0..2).map(move |r| (p[r] - q[r]).abs())).fold(0.0, f64::max)
}

type MakeIntegrator = fn() -> Box<dyn Integrator<2>>;

#[test]
fn frozen_dashpot_keeps_the_orders_of_backward_euler_bdf2_and_implicit_midpoint() {
    // ω ≈ 2√(k/m) = 200 rad/s, damping rate k_d/m = 20 /s; h from 2e-3 to 5e-4 keeps hω in
    // (0.1, 0.4), the asymptotic regime. The reference is RK4 (explicit: the true force) at
    // h = 1e-5, error ~ (hω)⁴ ≈ 1.6e-11.
    let t_end = 0.2;
    let reference = chain_positions(DampingJacobian::Frozen, &mut Rk4::default(), 1e-5, t_end);
    let hs = [2e-3, 1e-3, 5e-4];
    let cases: [(&str, MakeIntegrator, f64); 3] = [
        ("backward-euler", || Box::new(BackwardEuler::new(tight())), 1.0),
        ("bdf2", || Box::new(Bdf2::new(tight())), 2.0),
        ("implicit-midpoint", || Box::new(ImplicitMidpoint::new(tight())), 2.0),
    ];
    for (name, make, expected) in cases {
        let errors: Vec<f64> = hs
            .iter()
            .map(|&h| max_error(&chain_positions(DampingJacobian::Frozen, &mut *make(), h, t_end), &reference))
            .collect();
        let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        // The freezing changes the step (else this test would not test it): the frozen and
        // the exact-direction runs differ by more than round-off at the largest h.
        let exact = chain_positions(DampingJacobian::Full, &mut *make(), hs[0], t_end);
        let frozen = chain_positions(DampingJacobian::Frozen, &mut *make(), hs[0], t_end);
        let change = max_error(&exact, &frozen);
        println!("{name}: errors {errors:?}, observed orders {orders:.3?}, frozen − exact {change:.2e} m");
        assert!(change > 1e-9, "{name}: freezing changed nothing ({change:e})");
        for p in orders {
            assert!((p - expected).abs() < 0.3, "{name}: observed order {p}, expected {expected}");
        }
    }
}

#[test]
fn backward_euler_with_the_frozen_dashpot_never_raises_the_mechanical_energy() {
    // The undriven damped chain (pinned top, gravity): every step minimizes the incremental
    // potential, so K + U can only fall (by the dissipated heat and BE's numerical damping).
    for h in [0.1f64, 1.0 / 30.0, 0.01] {
        let mut sys = scenes::damped_chain(Some(DampingJacobian::Frozen));
        sys.set_energy_tracking(true);
        let mut be = BackwardEuler::default();
        let mut previous = sys.energy().mechanical();
        for s in 0..(1.0 / h).round() as usize {
            sys.step(&mut be, h).unwrap();
            let e = sys.energy().mechanical();
            // Newton's tolerance leaves a residual of ~1e-9 m/s: its energy is far below 1e-9 J.
            assert!(e <= previous + 1e-9 * previous.abs().max(1.0), "h = {h}, step {s}: {previous} → {e}");
            previous = e;
        }
    }
}

/// Newton iterations per step of fully converged backward Euler over 1 s at step `h`.
fn iterations_per_step(mut sys: ParticleSystem<3>, h: f64) -> f64 {
    let steps = (1.0 / h).round() as usize;
    let mut be = BackwardEuler::default();
    let total: usize =
        (0..steps).map(|s| sys.step(&mut be, h).unwrap_or_else(|e| panic!("step {s}: {e}")).newton_iterations).sum();
    total as f64 / steps as f64
}

#[test]
fn frozen_dashpot_newton_counts_stay_at_the_issue_targets() {
    // Counts are deterministic; measured by `examples/newton_counts -- all default`
    // (docs/newton-counts.txt), each bound about one iteration per step above the measurement
    // (the file's convention in tests/newton_counts.rs): chain 6.40 / 4.67 / 3.19 at
    // h = 0.1 / 1/30 / 0.01 (issue targets 8 / 6 / 4), 16×16 cloth 5.73 (target 6). The scenes'
    // springs as built: the default treatment, `Frozen`.
    let frozen = None;
    for (h, measured, bound) in [(0.1, 6.40, 7.4), (1.0 / 30.0, 4.67, 5.7), (0.01, 3.19, 4.0)] {
        let per_step = iterations_per_step(scenes::damped_chain(frozen), h);
        assert!(per_step <= bound, "chain, h = {h}: {per_step:.2} it/step ({measured} measured)");
    }
    let per_step = iterations_per_step(scenes::damped_cloth(16, 1e4, frozen), 1.0 / 30.0);
    assert!(per_step <= 6.7, "16×16 cloth: {per_step:.2} it/step (5.73 measured)");
}
