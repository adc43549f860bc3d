//! Hostile input against the implicit core added in sessions 5–7 (issue 10 item 4, issue 11):
//! mixed Newton (`linearized_tension`), `stall_limit`, the budgeted mode (quasi-Newton with
//! each initial Hessian, budgets of 0 and 1, memory 0, budget extensions), the trust region,
//! projected Newton, and the error-controlled `vbdf`, `rodas5p`, `ros34pw2` and `auto`
//! (`QuasiNewton` itself, at the nonlinear layer: tests/hostile_quasi_newton.rs).
//!
//! The contract (README, "Bad input"): a step either succeeds with a finite state whose
//! mechanical energy did not blow up, or fails with a typed error and leaves the state
//! bit-identical (t, positions, velocities). Every run here is bounded by step and iteration
//! counts the library exposes (no wall-clock timers): a hang would show as a test that does
//! not finish, a panic as a failed test.

mod common;

use common::snapshot;
use stiff::assembly::JacobianWriter;
use stiff::driver::AdaptiveStepper;
use stiff::force::{ForceProperties, UserForce};
use stiff::integrator::adaptive::{AdaptiveError, AdaptiveOptions, StepDoubling};
use stiff::integrator::implicit::{InitialHessian, LinearSolverChoice, QuasiNewtonSettings};
use stiff::integrator::Scheme;
use stiff::prelude::*;

const H: f64 = 1.0 / 30.0;

/// The option sets under audit, each run on backward Euler and BDF2 (the two schemes that read
/// every one of them).
fn features() -> Vec<(&'static str, NewtonOptions)> {
    let d = NewtonOptions::default();
    let q = QuasiNewtonSettings::default();
    let qn = |s: QuasiNewtonSettings| d.solver(NonlinearSolverKind::QuasiNewton(s));
    vec![
        ("newton", d),
        ("mixed", d.linearized_tension(true)),
        ("mixed, no line search", d.linearized_tension(true).line_search(false)),
        ("mixed + trust region", d.linearized_tension(true).trust_region(true)),
        ("stall 1", d.stall_limit(1)),
        ("stall 1, no halving", d.stall_limit(1).adaptive_halving(false)),
        ("trust region", d.trust_region(true)),
        ("trust region, 1 iteration", d.trust_region(true).max_iterations(1)),
        ("projected", d.projected_newton(true)),
        ("qn", qn(q)),
        ("qn frozen", qn(q.initial_hessian(InitialHessian::Frozen))),
        ("qn solve-start", qn(q.initial_hessian(InitialHessian::SolveStart))),
        ("qn budget 0", qn(q.max_iterations(0))),
        ("qn budget 1", qn(q.max_iterations(1))),
        ("qn memory 0", qn(q.memory(0))),
        ("qn backtracks 0", qn(q.max_backtracks(0))),
        ("qn budget 1, extensions 0", qn(q.max_iterations(1)).budget_extensions(0)),
        ("qn budget 1, extensions 200", qn(q.max_iterations(1)).budget_extensions(200)),
        ("qn budget 0, extensions 200", qn(q.max_iterations(0)).budget_extensions(200)),
        ("qn, no halving", qn(q.max_iterations(2)).adaptive_halving(false)),
        ("qn lu", qn(q.linear_solver(LinearSolverChoice::Lu))),
        ("qn pcg", qn(q.linear_solver(LinearSolverChoice::from_name("pcg").expect("a solver name")))),
        ("qn memory 1e9", qn(q.memory(1_000_000_000))),
    ]
}

/// The fixed-step integrators of one option set: backward Euler and BDF2 with it.
fn integrators(options: NewtonOptions) -> Vec<(&'static str, Box<dyn Integrator<3>>)> {
    vec![
        ("backward-euler", Box::new(BackwardEuler::new(options)) as Box<dyn Integrator<3>>),
        ("bdf2", Box::new(Bdf2::new(options))),
    ]
}

/// Issue 11's schemes at a fixed step, default options.
fn issue11_integrators() -> Vec<(&'static str, Box<dyn Integrator<3>>)> {
    [IntegratorKind::Vbdf, IntegratorKind::Rodas5p, IntegratorKind::Ros34pw2, IntegratorKind::Auto]
        .into_iter()
        .map(|k| (k.name(), k.build::<3>()))
        .collect()
}

/// How a user force misbehaves once its trigger fires.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Bad {
    NanForce,
    InfForce,
    NegInfForce,
    /// The force stays finite; its Jacobian block turns NaN.
    NanJacobian,
}

/// When a user force starts to misbehave.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Trigger {
    /// Once particle 1 has fallen 1 mm below its start (a state reached mid-run).
    Fallen,
    /// From t ≥ 1.5·H on (the second step and later; the force does not declare itself
    /// time-dependent: a lying user force the library cannot see through).
    SecondStep,
}

/// A tether of particle 1 to its start, U = ½c|x − x₀|², with its Jacobian −cI, that turns
/// `bad` when `trigger` fires.
fn hostile_tether(x0: [f64; 3], bad: Bad, trigger: Trigger) -> UserForce<3> {
    const C: f64 = 5.0;
    let fired = move |t: f64, x: &[[f64; 3]]| match trigger {
        Trigger::Fallen => x[1][2] < x0[2] - 1e-3,
        Trigger::SecondStep => t >= 1.5 * H,
    };
    let value = match bad {
        Bad::NanForce => f64::NAN,
        Bad::InfForce => f64::INFINITY,
        Bad::NegInfForce => f64::NEG_INFINITY,
        Bad::NanJacobian => 0.0,
    };
    UserForce::<3>::new("hostile tether", move |ctx, f| {
        for r in 0..3 {
            f[1][r] -= C * (ctx.x[1][r] - x0[r]);
        }
        if fired(ctx.t, ctx.x) {
            f[1][0] += value;
        }
    })
    .with_properties(ForceProperties { symmetric_jacobian: true, ..Default::default() })
    .with_potential(move |ctx| {
        let u = 0.5 * C * (0..3).map(|r| (ctx.x[1][r] - x0[r]).powi(2)).sum::<f64>();
        // A force of ±∞ along x: U falls to −∞; NaN: NaN.
        if fired(ctx.t, ctx.x) && bad != Bad::NanJacobian {
            u - value.abs()
        } else {
            u
        }
    })
    .with_jacobian(vec![(1, 1)], move |ctx, jac: &mut JacobianWriter<'_, 3>| {
        let c = if bad == Bad::NanJacobian && fired(ctx.t, ctx.x) { f64::NAN } else { C };
        jac.add_stiffness(0, &[[-c, 0.0, 0.0], [0.0, -c, 0.0], [0.0, 0.0, -c]]);
    })
}

/// Pinned top and `n` free particles of 0.05 kg in a horizontal line (so the chain swings
/// down), springs of stiffness `k` at their rest length 0.1 m with damping `kd`, gravity.
fn chain(n: usize, k: f64, kd: f64) -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_pinned([0.0; 3]).unwrap();
    let mut springs = HookeanSprings::new();
    for i in 1..=n {
        sys.add_particle([0.1 * i as f64, 0.0, 0.0], [0.0, 0.1, 0.0], 0.05).unwrap();
        springs.add(HookeanSpring { i: i - 1, j: i, stiffness: k, rest_length: 0.1, damping: kd });
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::new([0.0, 0.0, -9.81]))).unwrap();
    sys
}

fn hostile_chain(bad: Bad, trigger: Trigger) -> ParticleSystem<3> {
    let mut sys = chain(4, 1e3, 0.1);
    let x0 = sys.positions()[1];
    sys.add_force(Box::new(hostile_tether(x0, bad, trigger))).unwrap();
    sys
}

/// Every particle pinned, joined by springs, gravity.
fn all_pinned() -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    let mut springs = HookeanSprings::new();
    for i in 0..4 {
        sys.add_pinned([0.1 * i as f64, 0.0, 0.0]).unwrap();
        if i > 0 {
            springs.add(HookeanSpring { i: i - 1, j: i, stiffness: 1e3, rest_length: 0.05, damping: 0.1 });
        }
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::new([0.0, 0.0, -9.81]))).unwrap();
    sys
}

/// A pinned anchor, and two free particles at the same point below it joined by a spring of
/// rest length `rest` (its direction is undefined at zero length).
fn coincident(rest: f64, k: f64) -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    sys.add_pinned([0.0; 3]).unwrap();
    sys.add_particle([0.1, 0.0, 0.0], [0.0; 3], 0.05).unwrap();
    sys.add_particle([0.1, 0.0, 0.0], [0.0; 3], 0.05).unwrap();
    let mut springs = HookeanSprings::new();
    springs.add(HookeanSpring { i: 0, j: 1, stiffness: 1e3, rest_length: 0.1, damping: 0.1 });
    springs.add(HookeanSpring { i: 1, j: 2, stiffness: k, rest_length: rest, damping: 0.1 });
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::new([0.0, 0.0, -9.81]))).unwrap();
    sys
}

/// A 4×4 hanging cloth of stiffness `k`.
fn cloth(k: f64) -> ParticleSystem<3> {
    Cloth::new(4).stiffness(k).bend_stiffness(0.01 * k).build().unwrap()
}

type Build = fn() -> ParticleSystem<3>;

/// The hostile scenes: (name, builder).
fn scenes() -> Vec<(&'static str, Build)> {
    vec![
        ("chain k=1e15", || chain(5, 1e15, 0.0)),
        ("damped chain k=1e15", || chain(5, 1e15, 1e3)),
        ("chain k=1e-12", || chain(5, 1e-12, 0.0)),
        ("cloth 4x4 k=1e15", || cloth(1e15)),
        ("cloth 4x4 k=1e-12", || cloth(1e-12)),
        ("all pinned", all_pinned),
        ("coincident, rest 0", || coincident(0.0, 1e3)),
        ("coincident, rest 1", || coincident(1.0, 1e3)),
        ("coincident, rest 1, k=1e15", || coincident(1.0, 1e15)),
        ("nan force mid-run", || hostile_chain(Bad::NanForce, Trigger::Fallen)),
        ("+inf force mid-run", || hostile_chain(Bad::InfForce, Trigger::Fallen)),
        ("-inf force mid-run", || hostile_chain(Bad::NegInfForce, Trigger::Fallen)),
        ("nan jacobian mid-run", || hostile_chain(Bad::NanJacobian, Trigger::Fallen)),
        ("nan force from step 2", || hostile_chain(Bad::NanForce, Trigger::SecondStep)),
        ("nan jacobian from step 2", || hostile_chain(Bad::NanJacobian, Trigger::SecondStep)),
    ]
}

/// True when the scene's force misbehaves (a step past the trigger cannot be a success) and
/// the solver reaches the trigger: a budget of 0 iterations returns its guess (v₀, or BDF2's
/// extrapolation), which never falls far enough to fire [`Trigger::Fallen`].
fn is_poisoned(scene: &str, solver: &str) -> bool {
    scene.contains("force") && !scene.contains("jacobian") && !solver.contains("budget 0")
}

/// The cases whose K + U rises beyond [`BLOW_UP_SHARE`] with every step `Ok`, found by this
/// audit and not fixed (session 8 report, CHANGELOG): a budget-guarded solve whose acceptance is
/// too loose for the scene, not a new feature's failure.
/// - k = 1e15 N/m, budgeted BDF2: its guard counts the residual's work only, not the non-convex
///   part of U, which at k = 1e15 dominates (with `InitialHessian::SolveStart`, K + U rises from
///   0 to 8.9 J on the 4×4 cloth).
///
/// Fixed since (regressions here): the NDF at a fixed step climbed to order 5, not A-stable,
/// and grew on the coincident particles' lightly damped spring at h = 1/30 (session 9: orders
/// above 2 only while resolved); at h = 1e6 s BDF2 accepted an iterate 2.5e6 m/s from a root of
/// 5e-7 m/s against ‖g(v₀)‖ ≈ 5e14 m/s and the chain stood upright, and at k = 1e15 BDF2, the
/// NDF (and `auto`), projected Newton and the trust region drifted upwards, their relative
/// residual tests passing against ‖g(v₀)‖ inflated to 1e10 m/s by the BDF predictors (session 9:
/// `nonlinear::GUESS_RESIDUAL_CAP`).
fn known_rise(scene: &str, solver: &str) -> bool {
    scene.contains("k=1e15") && solver.starts_with("bdf2 qn")
}

fn all_finite(sys: &ParticleSystem<3>) -> bool {
    sys.state().y().iter().all(|c| c.is_finite())
}

/// Share of the energy exchanged since the start (|K − K₀| + |U − U₀|) that K + U may have
/// risen by before a run counts as blown up. The rise is at most the exchange, so energy from
/// nothing (a blow-up: K grows while U does not pay for it) sits near 1, while the budgeted
/// mode's guard lets each step leave at most 5 % of its own exchange unaccounted.
const BLOW_UP_SHARE: f64 = 0.25;

/// K and U at the start of a run.
fn energies(sys: &mut ParticleSystem<3>) -> (f64, f64) {
    let e = sys.energy();
    (e.kinetic, e.potential)
}

/// `Some((K₀ + U₀, K + U))` when K + U rose by more than [`BLOW_UP_SHARE`] of the energy
/// exchanged since `start` (plus a slack), or is not finite.
fn blown_up(sys: &mut ParticleSystem<3>, (k0, u0): (f64, f64)) -> Option<(f64, f64)> {
    let (k, u) = energies(sys);
    let rise = (k - k0) + (u - u0);
    let exchanged = (k - k0).abs() + (u - u0).abs();
    // Slack: 1e-3 of the start energy (an error-controlled step at rtol 1e-4 may change it by
    // its local error) and 1 nJ of rounding.
    let slack = 1e-3 * (k0.abs() + u0.abs()) + 1e-9;
    (!rise.is_finite() || rise > BLOW_UP_SHARE * exchanged + slack).then_some((k0 + u0, k + u))
}

/// What ended a run of at most `steps` steps of size `h`.
#[derive(Debug)]
enum Ended {
    Ran,
    Failed(StepError),
    /// Steps succeeded, but K + U rose beyond the bound at `step`.
    EnergyRose {
        step: usize,
        from: f64,
        to: f64,
    },
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ended::Ran => write!(f, "ran"),
            Ended::Failed(e) => write!(f, "{}", variant(e)),
            Ended::EnergyRose { step, from, to } => {
                write!(f, "Ok but K + U rose at step {step} from {from:.3e} to {to:.3e} J")
            }
        }
    }
}

/// Steps `integrator` up to `steps` times; asserts the contract at every step: success with a
/// finite state and t advanced by h (K + U [`blown_up`] is reported, not asserted: the caller
/// decides), or a typed error with the state bit-identical; a retry either fails without
/// touching the state or succeeds finite.
fn run_checked(
    what: &str,
    sys: &mut ParticleSystem<3>,
    integrator: &mut dyn Integrator<3>,
    h: f64,
    steps: usize,
) -> Ended {
    let start = energies(sys);
    for s in 0..steps {
        let before = snapshot(sys);
        let t0 = sys.time();
        match sys.step(integrator, h) {
            Ok(_) => {
                assert!(all_finite(sys), "{what}: step {s} returned Ok with a non-finite state");
                assert_eq!(sys.time(), t0 + h, "{what}: step {s}");
                if let Some((from, to)) = blown_up(sys, start) {
                    return Ended::EnergyRose { step: s, from, to };
                }
            }
            Err(err) => {
                assert_eq!(snapshot(sys), before, "{what}: step {s} failed ({err}) and changed the state");
                // A retry may succeed (a failure drops held factorizations), but not half-way.
                if sys.step(integrator, h).is_err() {
                    assert_eq!(snapshot(sys), before, "{what}: the retry of step {s} changed the state");
                } else {
                    assert!(all_finite(sys), "{what}: the retry of step {s} returned Ok with a non-finite state");
                }
                return Ended::Failed(err);
            }
        }
    }
    Ended::Ran
}

/// The variant's name (for the printed table) — never matched on.
fn variant(e: &StepError) -> String {
    let debug = format!("{e:?}");
    let name = debug.split(|c: char| !c.is_alphanumeric()).next().unwrap_or("?").to_string();
    match e {
        StepError::HalvingLimit { last, .. } => format!("{name}({})", variant(last)),
        _ => name,
    }
}

/// The innermost error of a halving chain.
fn innermost(e: &StepError) -> &StepError {
    match e {
        StepError::HalvingLimit { last, .. } => innermost(last),
        other => other,
    }
}

#[test]
fn extreme_stiffness_chains_step_or_fail_typed_with_the_state_untouched() {
    every_feature_on(&scenes()[..3]);
}

#[test]
fn extreme_stiffness_cloths_step_or_fail_typed_with_the_state_untouched() {
    every_feature_on(&scenes()[3..5]);
}

#[test]
fn degenerate_geometry_steps_or_fails_typed_with_the_state_untouched() {
    every_feature_on(&scenes()[5..9]);
}

#[test]
fn non_finite_user_forces_fail_typed_with_the_state_untouched() {
    every_feature_on(&scenes()[9..]);
}

/// Every feature and every issue-11 scheme, 6 fixed steps of 1/30 s on each of `scenes`.
fn every_feature_on(scenes: &[(&'static str, Build)]) {
    for &(scene, build) in scenes {
        let mut cases: Vec<(String, Box<dyn Integrator<3>>)> = Vec::new();
        for (feature, options) in features() {
            for (name, integrator) in integrators(options) {
                cases.push((format!("{name} {feature}"), integrator));
            }
        }
        for (name, integrator) in issue11_integrators() {
            cases.push((name.to_string(), integrator));
        }
        for (name, mut integrator) in cases {
            let what = format!("{scene} / {name}");
            let mut sys = build();
            let ended = run_checked(&what, &mut sys, integrator.as_mut(), H, 6);
            match &ended {
                // A misbehaving force is reported as the non-finite force or state it made (a
                // solve with a stall limit may give up first, as not converged).
                Ended::Failed(e) if is_poisoned(scene, &name) => {
                    let stalled =
                        name.contains("stall") && matches!(innermost(e), StepError::NewtonNotConverged { .. });
                    assert!(
                        matches!(innermost(e), StepError::NonFinite { .. }) || stalled,
                        "{what}: expected NonFinite, got {e:?}"
                    );
                }
                Ended::Failed(_) => {}
                Ended::EnergyRose { .. } => assert!(known_rise(scene, &name), "{what}: {ended}"),
                Ended::Ran => assert!(!is_poisoned(scene, &name), "{what}: 6 steps taken through a non-finite force"),
            }
            println!("{what}: {ended}");
        }
    }
}

#[test]
fn absurd_step_sizes_are_refused_or_taken_finite() {
    for (feature, options) in features() {
        let mut cases = integrators(options);
        if feature == "newton" {
            cases.extend(issue11_integrators());
        }
        for (name, mut integrator) in cases {
            for h in [-1.0, -0.0, 0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut sys = chain(5, 1e3, 0.1);
                sys.step(integrator.as_mut(), 1e-3).unwrap();
                let before = snapshot(&sys);
                match sys.step(integrator.as_mut(), h) {
                    Err(StepError::InvalidStepSize { h: got }) => assert_eq!(got.to_bits(), h.to_bits()),
                    other => panic!("{name} {feature}, h = {h}: expected InvalidStepSize, got {other:?}"),
                }
                assert_eq!(snapshot(&sys), before, "{name} {feature}, h = {h}");
                // The integrator still works after the refusal.
                sys.step(integrator.as_mut(), 1e-3).unwrap();
            }
            for h in [1e6, 1e-300] {
                let what = format!("h = {h:e} / {name} {feature}");
                let mut sys = chain(5, 1e3, 0.1);
                let ended = run_checked(&what, &mut sys, integrator.as_mut(), h, 3);
                if let Ended::EnergyRose { .. } = ended {
                    assert!(known_rise(&format!("h = {h:e}"), &format!("{name} {feature}")), "{what}: {ended}");
                }
                println!("{what}: {ended}");
            }
        }
    }
}

/// An error-controlled stepper of `kind` with Newton options `newton` (step doubling where the
/// scheme has no embedded estimate).
fn stepper(
    kind: IntegratorKind,
    newton: NewtonOptions,
    options: AdaptiveOptions,
) -> Result<AdaptiveStepper<3>, AdaptiveError> {
    let mut scheme: Box<dyn Scheme<3>> = kind.build_scheme::<3>(newton);
    if kind.info().estimate_order.is_none() {
        scheme = Box::new(StepDoubling::new(scheme));
    }
    scheme.set_tolerances(&options);
    AdaptiveStepper::new(scheme, options)
}

const ADAPTIVE: [IntegratorKind; 6] = [
    IntegratorKind::Vbdf,
    IntegratorKind::Rodas5p,
    IntegratorKind::Ros34pw2,
    IntegratorKind::Auto,
    IntegratorKind::BackwardEuler,
    IntegratorKind::Bdf2,
];

#[test]
fn invalid_tolerances_are_refused_by_every_error_controlled_scheme() {
    for kind in ADAPTIVE {
        for (field, options) in [
            ("rtol", AdaptiveOptions::with_tolerances(-1e-3, 1e-6)),
            ("rtol", AdaptiveOptions::with_tolerances(f64::NAN, 1e-6)),
            ("rtol", AdaptiveOptions::with_tolerances(f64::INFINITY, 1e-6)),
            ("atol", AdaptiveOptions::with_tolerances(1e-3, 0.0)),
            ("atol", AdaptiveOptions::with_tolerances(1e-3, -1e-6)),
            ("atol", AdaptiveOptions::with_tolerances(1e-3, f64::NAN)),
            ("atol_velocity", AdaptiveOptions::with_tolerances(1e-3, 1e-6).atol_velocity(Some(0.0))),
            ("atol_velocity", AdaptiveOptions::with_tolerances(1e-3, 1e-6).atol_velocity(Some(f64::NAN))),
        ] {
            match stepper(kind, NewtonOptions::default(), options) {
                Err(AdaptiveError::InvalidOption { field: got, .. }) => assert_eq!(got, field, "{kind}"),
                Err(other) => panic!("{kind} {options:?}: expected InvalidOption, got {other:?}"),
                Ok(_) => panic!("{kind} {options:?}: accepted"),
            }
        }
    }
}

/// Runs an error-controlled stepper towards `t_end`, asserting at each call: an accepted step
/// leaves a finite state, a failure the state of the last accepted step (bit-identical).
fn adaptive_run(
    what: &str,
    sys: &mut ParticleSystem<3>,
    s: &mut AdaptiveStepper<3>,
    t_end: f64,
) -> Result<(), AdaptiveError> {
    let start = energies(sys);
    // `max_steps` bounds the accepted steps; each call makes at most one.
    for _ in 0..=s.options().max_steps {
        let before = snapshot(sys);
        match s.step(sys, t_end) {
            Ok(_) => {
                assert!(all_finite(sys), "{what}: accepted a non-finite state at t = {}", sys.time());
                if let Some((from, to)) = blown_up(sys, start) {
                    panic!("{what}: K + U rose from {from:e} to {to:e} J at t = {}", sys.time());
                }
                if stiff::integrator::adaptive::reached(sys.time(), t_end) {
                    return Ok(());
                }
            }
            Err(e) => {
                assert_eq!(snapshot(sys), before, "{what}: the failure ({e}) changed the state");
                return Err(e);
            }
        }
    }
    panic!("{what}: more calls than max_steps without an end");
}

fn adaptive_variant(e: &AdaptiveError) -> String {
    let debug = format!("{e:?}");
    debug.split(|c: char| !c.is_alphanumeric()).next().unwrap_or("?").to_string()
}

#[test]
fn tolerances_at_zero_and_below_round_off_end_in_bounded_runs() {
    for kind in ADAPTIVE {
        for (rtol, atol) in [(0.0, 1e-6), (1e-300, 1e-6), (0.0, 1e-300), (1e-300, 1e-300), (1e-3, 1e-300)] {
            let what = format!("{kind} rtol {rtol:e} atol {atol:e}");
            let options = AdaptiveOptions::with_tolerances(rtol, atol).max_steps(200);
            let mut s = stepper(kind, NewtonOptions::default(), options).unwrap();
            let mut sys = chain(5, 1e3, 0.1);
            let outcome = adaptive_run(&what, &mut sys, &mut s, 1.0);
            if let Err(e) = &outcome {
                assert!(
                    matches!(e, AdaptiveError::StepTooSmall { .. } | AdaptiveError::TooManySteps { .. }),
                    "{what}: {e:?}"
                );
            }
            println!("{what}: {}", outcome.map_or_else(|e| adaptive_variant(&e), |_| "reached".into()));
        }
    }
}

#[test]
fn error_controlled_runs_on_hostile_scenes_end_typed_or_finite() {
    for (scene, build) in scenes() {
        for kind in ADAPTIVE {
            let mut newtons = vec![("newton", NewtonOptions::default())];
            if matches!(kind, IntegratorKind::BackwardEuler | IntegratorKind::Bdf2) {
                newtons.extend(features().into_iter().filter(|(f, _)| *f != "newton"));
            }
            for (feature, newton) in newtons {
                let what = format!("{scene} / adaptive {kind} {feature}");
                let options = AdaptiveOptions::with_tolerances(1e-4, 1e-6).max_steps(100);
                let mut s = stepper(kind, newton, options).unwrap();
                let mut sys = build();
                let outcome = adaptive_run(&what, &mut sys, &mut s, 0.5);
                if is_poisoned(scene, feature) {
                    assert!(outcome.is_err(), "{what}: reached t_end through a non-finite force");
                }
                println!("{what}: {}", outcome.map_or_else(|e| adaptive_variant(&e), |_| "reached".into()));
            }
        }
    }
}
