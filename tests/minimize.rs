//! Energy minimization on exact oracles: gradient flow on anchored particles (E quadratic, so
//! each step scales the offset from the anchor by an exact factor: 1 − τk forward, 1/(1 + τk)
//! backward), Newton and L-BFGS on the same energy, and the errors for scenes without energy,
//! missing Jacobians, non-convergence, NaN and bad options.

use stiff::force::UserForce;
use stiff::force::{
    AnchorSpring, AnchorSprings, Drag, ForceProperties, Gravity, OscillatingAnchor, OscillatingAnchors,
};
use stiff::minimize::{
    solve_equilibrium, EquilibriumMethod, EquilibriumOptions, FlowScheme, GradientFlow, MinimizeError,
};
use stiff::scene::library::{hanging_cloth, ClothOptions};
use stiff::system::ParticleSystem;

/// Three free particles in 3D on anchors of stiffness 2, 5 and 9 (E = Σ ½k|x − c|²), one
/// pinned particle: ∇²E = diag(k), so every coordinate's offset from its anchor evolves alone.
fn anchored() -> (ParticleSystem<3>, Vec<([f64; 3], f64)>) {
    let mut sys = ParticleSystem::<3>::new();
    let anchors = vec![([1.0, 0.0, 0.0], 2.0), ([0.0, -1.0, 0.5], 5.0), ([0.3, 0.3, 0.3], 9.0)];
    let starts = [[0.5, 1.0, -1.0], [2.0, 0.0, 0.0], [-1.0, 1.0, 2.0]];
    sys.add_pinned([7.0, 7.0, 7.0]).unwrap();
    let mut springs = AnchorSprings::default();
    for (k, (&x, &(c, stiffness))) in starts.iter().zip(&anchors).enumerate() {
        let p = sys.add_particle(x, [0.1, 0.0, 0.0], 1.0 + k as f64).unwrap();
        springs.add(AnchorSpring { particle: p, anchor: c, stiffness });
    }
    sys.add_force(Box::new(springs)).unwrap();
    (sys, anchors)
}

fn offsets(sys: &ParticleSystem<3>, anchors: &[([f64; 3], f64)]) -> Vec<f64> {
    (0..3).flat_map(|k| (0..3).map(move |r| (k, r))).map(|(k, r)| sys.positions()[k + 1][r] - anchors[k].0[r]).collect()
}

#[test]
fn gradient_descent_scales_offsets_by_one_minus_tau_k() {
    let (mut sys, anchors) = anchored();
    let tau = 0.07;
    let mut flow = GradientFlow::new(FlowScheme::ForwardEuler);
    let mut expected = offsets(&sys, &anchors);
    for _ in 0..20 {
        let step = flow.step(&mut sys, tau).unwrap();
        assert!(step.energy_after < step.energy_before);
        for (k, e) in expected.iter_mut().enumerate() {
            *e *= 1.0 - tau * anchors[k / 3].1;
        }
    }
    for (got, want) in offsets(&sys, &anchors).iter().zip(&expected) {
        // Each step rounds x − τ·k(x − c) once or twice: a few ulps of |x| per step, 20 steps.
        assert!((got - want).abs() < 1e-14, "{got} vs {want}");
    }
    assert_eq!(sys.positions()[0], [7.0, 7.0, 7.0], "the pinned particle moved");
    assert_eq!(sys.velocities()[1], [0.1, 0.0, 0.0], "the flow must not touch velocities");
}

#[test]
fn backward_euler_flow_scales_offsets_by_one_over_one_plus_tau_k() {
    let (mut sys, anchors) = anchored();
    // τ = 0.25 is beyond forward Euler's limit 2/9; backward Euler is stable for any τ.
    let tau = 0.25;
    let mut flow = GradientFlow::new(FlowScheme::BackwardEuler);
    let mut expected = offsets(&sys, &anchors);
    for _ in 0..10 {
        let step = flow.step(&mut sys, tau).unwrap();
        assert!(step.energy_after < step.energy_before);
        // The proximal energy is quadratic: one Newton step solves it exactly.
        assert_eq!(step.newton_iterations, 1, "{step:?}");
        for (k, e) in expected.iter_mut().enumerate() {
            *e /= 1.0 + tau * anchors[k / 3].1;
        }
    }
    for (got, want) in offsets(&sys, &anchors).iter().zip(&expected) {
        // One Cholesky solve per step of a diagonal system: a few ulps per step, 10 steps.
        assert!((got - want).abs() < 1e-14, "{got} vs {want}");
    }
    assert_eq!(sys.positions()[0], [7.0, 7.0, 7.0], "the pinned particle moved");
}

#[test]
fn newton_finds_the_anchor_points_in_one_step() {
    let (mut sys, anchors) = anchored();
    let options = EquilibriumOptions::default().method(EquilibriumMethod::Newton);
    let report = solve_equilibrium(&mut sys, &options).unwrap();
    assert_eq!(report.iterations, 1, "{report:?}");
    assert_eq!(report.projected_iterations, 0);
    for d in offsets(&sys, &anchors) {
        // One exact solve of k(x − c) = 0: rounding of x − c only.
        assert!(d.abs() <= 1e-15, "offset {d}");
    }
}

#[test]
fn newton_needs_jacobians_lbfgs_does_not() {
    let (mut sys, anchors) = anchored();
    let well = UserForce::<3>::new("well", |ctx, f| f[1][1] -= ctx.x[1][1] - 0.5)
        .with_properties(ForceProperties::default())
        .with_potential(|ctx| 0.5 * (ctx.x[1][1] - 0.5).powi(2));
    sys.add_force(Box::new(well)).unwrap();
    let newton = EquilibriumOptions::default().method(EquilibriumMethod::Newton);
    let err = solve_equilibrium(&mut sys, &newton).unwrap_err();
    assert!(matches!(&err, MinimizeError::MissingJacobian { force: 1, name } if name == "well"), "{err}");
    let err = GradientFlow::new(FlowScheme::BackwardEuler).step(&mut sys, 0.1).unwrap_err();
    assert!(matches!(err, MinimizeError::MissingJacobian { .. }), "{err}");
    let lbfgs = EquilibriumOptions::default().method(EquilibriumMethod::Lbfgs);
    solve_equilibrium(&mut sys, &lbfgs).unwrap();
    // Particle 1: anchor spring k = 2 towards y = 0 and the well k = 1 towards y = 0.5.
    assert!((sys.positions()[1][1] - 0.5 / 3.0).abs() < 1e-9);
    assert!((sys.positions()[1][0] - anchors[0].0[0]).abs() < 1e-9);
}

#[test]
fn gradient_descent_diverges_beyond_two_over_lambda_max() {
    // λ_max = 9: τ = 0.25 > 2/9 gives |1 − 9τ| = 1.25 > 1 on the stiffest anchor.
    let (mut sys, _) = anchored();
    let mut flow = GradientFlow::new(FlowScheme::ForwardEuler);
    let e0 = flow.step(&mut sys, 0.25).unwrap().energy_before;
    let mut last = e0;
    for _ in 0..30 {
        last = flow.step(&mut sys, 0.25).unwrap().energy_after;
    }
    assert!(last > 100.0 * e0, "E went from {e0} to {last}");
}

#[test]
fn lbfgs_finds_the_anchor_points() {
    let (mut sys, anchors) = anchored();
    let v1 = sys.velocities()[1];
    assert_eq!(v1, [0.1, 0.0, 0.0]);
    let report = solve_equilibrium(&mut sys, &EquilibriumOptions::default()).unwrap();
    assert!(report.residual_force <= 1e-9, "{report:?}");
    for d in offsets(&sys, &anchors) {
        // |f| = k·|offset| ≤ 1e-9 with k ≥ 2.
        assert!(d.abs() <= 0.5e-9, "offset {d}");
    }
    assert!(sys.velocities().iter().all(|v| *v == [0.0; 3]), "the equilibrium is at rest");
    // E at the minimum is 0 up to the rounding of the residual offsets.
    assert!(report.energy.abs() < 1e-18, "{}", report.energy);
}

fn assert_unchanged(sys: &ParticleSystem<3>, before: &[[f64; 3]]) {
    assert_eq!(sys.positions(), before, "the system changed on an error");
}

#[test]
fn scenes_without_energy_are_errors() {
    let cases: Vec<(Box<dyn stiff::force::Force<3>>, usize)> = vec![
        (Box::new(Drag::new(0.5).with_wind([1.0, 0.0, 0.0])), 1),
        (
            Box::new(OscillatingAnchors::from_anchors(vec![OscillatingAnchor {
                particle: 1,
                center: [0.0; 3],
                amplitude: [0.1, 0.0, 0.0],
                frequency: 1.0,
                phase: 0.0,
                stiffness: 3.0,
            }])),
            1,
        ),
        (Box::new(UserForce::<3>::new("push", |_, f| f[1][0] += 1.0)), 1),
    ];
    for (force, index) in cases {
        let (mut sys, _) = anchored();
        let name = force.name().to_string();
        sys.add_force(force).unwrap();
        let before = sys.positions().to_vec();
        let err = solve_equilibrium(&mut sys, &EquilibriumOptions::default()).unwrap_err();
        assert!(
            matches!(&err, MinimizeError::NonConservative { force, name: n, .. } if *force == index && *n == name),
            "{err}"
        );
        let err = GradientFlow::new(FlowScheme::ForwardEuler).step(&mut sys, 0.1).unwrap_err();
        assert!(matches!(err, MinimizeError::NonConservative { .. }), "{err}");
        assert_unchanged(&sys, &before);
    }
    // Drag in still air and gravity are fine: drag vanishes at rest.
    let (mut sys, _) = anchored();
    sys.add_force(Box::new(Drag::new(0.5))).unwrap();
    sys.add_force(Box::new(Gravity::new([0.0, 0.0, -9.81]))).unwrap();
    assert!(solve_equilibrium(&mut sys, &EquilibriumOptions::default()).is_ok());
}

#[test]
fn non_convergence_reports_iterations_and_residual() {
    // L-BFGS on the anchors with one iteration; Newton on a sagging cloth with one iteration
    // (its first step from the flat cloth cannot reach 1e-12 N).
    let (anchors, _) = anchored();
    let cloth = hanging_cloth(&ClothOptions::default().n(4)).build::<3>().unwrap().0;
    for (mut sys, method) in [(anchors, EquilibriumMethod::Lbfgs), (cloth, EquilibriumMethod::Newton)] {
        let before = sys.positions().to_vec();
        let options = EquilibriumOptions::default().method(method).max_iterations(1).force_tolerance(1e-12);
        match solve_equilibrium(&mut sys, &options) {
            Err(MinimizeError::NotConverged { iterations, residual, tolerance, .. }) => {
                assert_eq!(iterations, 1, "{method:?}");
                assert!(residual > tolerance && tolerance == 1e-12, "{method:?}: {residual} {tolerance}");
            }
            other => panic!("{method:?}: {other:?}"),
        }
        assert_unchanged(&sys, &before);
    }
}

#[test]
fn nan_energy_or_force_is_an_error() {
    // A potential well k = 1 on particle 1's x that turns NaN beyond |x| = 3, with its Jacobian.
    let nan_beyond = |x: f64, v: f64| if x.abs() > 3.0 { f64::NAN } else { v };
    let well = UserForce::<3>::new("well", move |ctx, f| f[1][0] -= nan_beyond(ctx.x[1][0], ctx.x[1][0]))
        .with_properties(ForceProperties { symmetric_jacobian: true, ..ForceProperties::default() })
        .with_potential(move |ctx| nan_beyond(ctx.x[1][0], 0.5 * ctx.x[1][0].powi(2)))
        .with_jacobian(vec![(1, 1)], move |ctx, jac| {
            let k = nan_beyond(ctx.x[1][0], -1.0);
            jac.add_stiffness(0, &[[k, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
        });
    let (mut sys, _) = anchored();
    sys.add_force(Box::new(well)).unwrap();
    let before = sys.positions().to_vec();
    // A huge gradient step lands beyond |x| = 3.
    let err = GradientFlow::new(FlowScheme::ForwardEuler).step(&mut sys, 100.0).unwrap_err();
    assert!(matches!(err, MinimizeError::NonFinite { quantity: "energy", iteration: 1, .. }), "{err}");
    assert_unchanged(&sys, &before);
    // Starting beyond it, every method reports the NaN at the start.
    sys.state_mut().positions_mut()[1][0] = 5.0;
    let before = sys.positions().to_vec();
    for method in [EquilibriumMethod::Newton, EquilibriumMethod::Lbfgs] {
        let err = solve_equilibrium(&mut sys, &EquilibriumOptions::default().method(method)).unwrap_err();
        assert!(matches!(err, MinimizeError::NonFinite { iteration: 0, .. }), "{method:?}: {err}");
        assert_unchanged(&sys, &before);
    }
    let err = GradientFlow::new(FlowScheme::BackwardEuler).step(&mut sys, 0.1).unwrap_err();
    assert!(matches!(err, MinimizeError::NonFinite { iteration: 0, .. }), "{err}");
    assert_unchanged(&sys, &before);
}

#[test]
fn bad_options_are_errors() {
    let (mut sys, _) = anchored();
    for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = GradientFlow::new(FlowScheme::ForwardEuler).step(&mut sys, tau).unwrap_err();
        assert!(matches!(err, MinimizeError::InvalidOption { name: "tau", .. }), "{err}");
    }
    for options in [
        EquilibriumOptions::default().force_tolerance(0.0),
        EquilibriumOptions::default().max_iterations(0),
        EquilibriumOptions::default().lbfgs_memory(0),
    ] {
        assert!(matches!(solve_equilibrium(&mut sys, &options), Err(MinimizeError::InvalidOption { .. })));
    }
}
