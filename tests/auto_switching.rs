//! The automatic scheme (`auto`): on a scene that turns stiff mid-run and back it switches to
//! an implicit method while stiff and returns to the explicit pair afterwards, each switch
//! counted; the result keeps the tolerance; a scene that never turns stiff never switches.
//! Every decision is a function of counts: two runs make the same switches at the same steps.
//! Counts only, never times.

mod common;

use stiff::assembly::JacobianWriter;
use stiff::bench::case_scene::damped_oscillator;
use stiff::driver::AdaptiveStepper;
use stiff::force::{ForceProperties, UserForce};
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::prelude::*;

/// ω² of the spring and the damping c(t): light outside [ON, OFF), overdamped inside (the
/// fast mode decays at λ ≈ −c: stiff; the slow one at −ω²/c).
const OMEGA2: f64 = 9.0;
const LIGHT: f64 = 0.4;
const HEAVY: f64 = 2e4;
const ON: f64 = 0.5;
const OFF: f64 = 1.5;
const T: f64 = 2.5;

fn damping(t: f64) -> f64 {
    if (ON..OFF).contains(&t) {
        HEAVY
    } else {
        LIGHT
    }
}

/// A unit mass on a spring to the origin with time-dependent linear damping (a user force with
/// its exact Jacobian), released at x = 1 along the first axis.
fn scene() -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
    let force = UserForce::<2>::new("spring with switched damping", |ctx, f| {
        let c = damping(ctx.t);
        for ((fr, x), v) in f[0].iter_mut().zip(ctx.x[0]).zip(ctx.v[0]) {
            *fr -= OMEGA2 * x + c * v;
        }
    })
    .with_properties(ForceProperties {
        velocity_dependent: true,
        time_dependent: true,
        symmetric_jacobian: true,
        ..Default::default()
    })
    .with_jacobian(vec![(0, 0)], |ctx, jac: &mut JacobianWriter<'_, 2>| {
        let c = damping(ctx.t);
        jac.add_stiffness(0, &[[-OMEGA2, 0.0], [0.0, -OMEGA2]]);
        jac.add_damping(0, &[[-c, 0.0], [0.0, -c]]);
    });
    sys.add_force(Box::new(force)).unwrap();
    sys.set_energy_tracking(false);
    sys
}

/// The exact x(T): the damped oscillator piece by piece.
fn exact() -> f64 {
    let omega = OMEGA2.sqrt();
    let (x, v) = damped_oscillator(omega, LIGHT, 1.0, 0.0, ON);
    let (x, v) = damped_oscillator(omega, HEAVY, x, v, OFF - ON);
    damped_oscillator(omega, LIGHT, x, v, T - OFF).0
}

/// Runs `kind` at `tol`; returns the steps as (t_end, implicit?) and the stepper's stats.
fn run(kind: IntegratorKind, tol: f64) -> (Vec<(f64, f64, bool)>, stiff::integrator::adaptive::AdaptiveStats, f64) {
    let mut sys = scene();
    let o = AdaptiveOptions::with_tolerances(tol, tol);
    let mut s = AdaptiveStepper::new(embedded_scheme(kind, &o), o).unwrap();
    let mut steps = Vec::new();
    while sys.time() < T {
        // The scheme that takes the step: the switch, if any, is made before the attempt.
        let h = s.step(&mut sys, T).unwrap();
        let implicit = !matches!(s.scheme().active_scheme(), "dopri5" | "dop853");
        steps.push((sys.time() - h, sys.time(), implicit));
    }
    (steps, *s.stats(), (sys.positions()[0][0] - exact()).abs())
}

#[test]
fn auto_switches_to_an_implicit_scheme_while_the_scene_is_stiff_and_back_after() {
    // The explicit partner is DOP853 at both tolerances; the implicit one is whichever of
    // Rodas5P and the NDF its trial finds cheaper.
    for tol in [1e-5, 1e-7] {
        let (steps, st, error) = run(IntegratorKind::Auto, tol);
        let (explicit_steps, _, explicit_error) = run(IntegratorKind::Dopri5, tol);
        let implicit_time: f64 = steps.iter().filter(|s| s.2).map(|s| s.1 - s.0).sum();
        let implicit_in_stiff: f64 = steps.iter().filter(|s| s.2).map(|s| (s.1.min(OFF) - s.0.max(ON)).max(0.0)).sum();
        let changes = steps.windows(2).filter(|w| w[0].2 != w[1].2).count();
        for w in steps.windows(2).filter(|w| w[0].2 != w[1].2) {
            eprintln!("  switch at t = {:.4} to {}", w[1].0, if w[1].2 { "implicit" } else { "explicit" });
        }
        eprintln!(
            "tol {tol:.0e}: auto {} steps ({} switches; implicit over {implicit_time:.3} s, {implicit_in_stiff:.3} s of \
             the stiff second), error {error:.2e}; dopri5 {} steps, error {explicit_error:.2e}",
            st.accepted,
            st.work.scheme_switches,
            explicit_steps.len()
        );
        // Explicit before the damping turns on, implicit over most of the stiff second, explicit
        // again at the end (the last second is not stiff).
        assert!(steps.iter().filter(|s| s.1 <= ON).all(|s| !s.2), "tol {tol:e}: implicit before the stiff phase");
        assert!(implicit_in_stiff >= 0.8 * (OFF - ON), "tol {tol:e}: implicit over {implicit_in_stiff} s of it");
        assert!(steps.iter().filter(|s| s.0 >= OFF + 0.5).all(|s| !s.2), "tol {tol:e}: still implicit at the end");
        // Each switch is counted: to an implicit scheme and back at least once, as observed in
        // the steps (a switch between the two implicit trials is not visible here).
        assert!(st.work.scheme_switches >= 2, "tol {tol:e}: {} switches", st.work.scheme_switches);
        assert!(
            st.work.scheme_switches >= changes,
            "tol {tol:e}: {} counted, {changes} observed",
            st.work.scheme_switches
        );
        // The point of it: far fewer steps than the explicit pair alone (stability-limited at
        // h ≤ 3.3/2e4 over the stiff second), at the same accuracy class.
        assert!(st.accepted * 5 < explicit_steps.len(), "{} vs {} steps", st.accepted, explicit_steps.len());
        assert!(error <= 20.0 * tol, "tol {tol:e}: error {error:e}");
    }
}

#[test]
fn auto_never_switches_on_a_scene_that_is_not_stiff() {
    // The light damping throughout: an explicit pair is limited by accuracy only.
    let mut sys = common::oscillator(OMEGA2, 1.0, 1.0, 0.0);
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(1e-9, 1e-9);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Auto, &o), o).unwrap();
    s.run_until(&mut sys, 100.0, |_, _| {}).unwrap();
    let st = s.stats();
    assert!(st.accepted > 5 * 40, "enough steps for several stiffness checks: {}", st.accepted);
    assert_eq!(st.work.scheme_switches, 0);
    assert_eq!(st.work.newton_iterations, 0);
}

/// Runs `auto` on the registry case `name` at rtol = atol = `tol` to its horizon.
fn run_case(name: &str, tol: f64) -> stiff::integrator::adaptive::AdaptiveStats {
    let case = stiff::bench::find_case(name).expect("a registry case");
    let mut sys = case.scene.build().unwrap();
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(tol, tol);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Auto, &o), o).unwrap();
    s.run_until(&mut sys, case.horizon, |_, _| {}).unwrap();
    *s.stats()
}

#[test]
fn auto_stays_explicit_on_the_soft_cloth() {
    // The 8×8 cloth at k = 100 N/m: DOP853's steps at both tolerances are accuracy-limited or
    // barely at the stability limit, and the run (≈ 60 and ≈ 170 steps) is far too short to
    // repay even one trial of the implicit schemes (the first needs the explicit pair to have
    // spent 8× a trial's least cost): no Newton iteration, no factorization. At most one trial
    // of the other explicit pair (DOPRI5 for two windows of 40 steps, kept or left: two
    // switches), which needs two checks at the stability limit, so none in the short run at 1e-3.
    for tol in [1e-3, 1e-6] {
        let st = run_case("cloth-8-k1e2", tol);
        eprintln!("cloth-8-k1e2 at {tol:.0e}: {} steps, {} rejected; {}", st.accepted, st.rejected, st.work);
        assert!(st.work.scheme_switches <= 2, "tol {tol:e}: {} switches", st.work.scheme_switches);
        if st.accepted < 2 * 40 {
            assert_eq!(st.work.scheme_switches, 0, "tol {tol:e}");
        }
        assert_eq!(st.work.factorizations, 0, "tol {tol:e}");
        assert_eq!(st.work.newton_iterations, 0, "tol {tol:e}");
    }
}

#[test]
fn auto_switches_rarely_on_the_oscillator_bank_at_a_tight_tolerance() {
    // The bank (ω = 1 … 1000 rad/s, every oscillator excited) at rtol 1e-6: DOP853 runs at its
    // stability limit (h·ρ ≈ 3 with ρ = 1000 1/s), so the stiffness test asks for a trial; but
    // an implicit step must resolve ω = 1000 too and costs more than the explicit one, so the
    // trial fails. ρ is constant (a linear scene), so that measurement is remembered for the
    // rest of the run and no second trial is made: at most the three switches of one trial
    // (to Rodas5P, to the NDF, back), and one more pair should a trial succeed and a later
    // window undo it (each cost-based return doubles the next stint's dwell, and the measured
    // cost that caused it blocks a re-entry). The earlier rule, on wall time, made 484
    // switches and 809 rejections in 11 656 steps here. Counts only: no time is asserted.
    // Two more for one trial of the other explicit pair (DOPRI5 tried and kept or left).
    let st = run_case("oscillator-bank", 1e-6);
    eprintln!("oscillator-bank at 1e-6: {} steps, {} rejected; {}", st.accepted, st.rejected, st.work);
    assert!(st.work.scheme_switches <= 7, "{} switches", st.work.scheme_switches);
    // Switching no longer costs rejections: each return to the explicit pair used to retry a
    // too-large step (a bound of 1 in 20 accepted steps; 4 in 7 378 measured).
    assert!(st.rejected * 20 <= st.accepted, "{} rejected of {}", st.rejected, st.accepted);
}

/// Runs `auto` on the registry case `name` at rtol = atol = `tol`; returns the stats and the
/// scheme that took the last step.
fn run_case_to_end(name: &str, tol: f64) -> (stiff::integrator::adaptive::AdaptiveStats, &'static str) {
    let case = stiff::bench::find_case(name).expect("a registry case");
    let mut sys = case.scene.build().unwrap();
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(tol, tol);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Auto, &o), o).unwrap();
    s.run_until(&mut sys, case.horizon, |_, _| {}).unwrap();
    (*s.stats(), s.scheme().active_scheme())
}

#[test]
fn no_implicit_trial_where_the_pair_never_spends_its_price() {
    // The 8×8 cloth at k = 10⁴ N/m, rtol 1e-6: the explicit pair runs at its stability limit
    // (h·ρ ≈ 1.8, ρ ≈ 3000 1/s) and wins (DOPRI5 0.04 s against Rodas5P's and the NDF's
    // several times that). Session 6 stopped each failed candidate at 1/8 of what the pair had
    // spent (6–11 factorizations; session 5 ran Rodas5P's whole 24-step trial). Now the first
    // trial waits until the pair has spent 8× a whole trial's price — 24 LU factorizations
    // of the 186-DOF A at 2.3 µs per DOF, ≈ 0.1 s — which this run never does: no trial,
    // one pair change at most (DOPRI5 kept or left: 2 switches). Counts only.
    let (st, last) = run_case_to_end("cloth-8-k1e4", 1e-6);
    eprintln!("cloth-8-k1e4 at 1e-6: {} steps, last {last}; {}", st.accepted, st.work);
    assert_eq!(st.work.factorizations, 0);
    assert_eq!(st.work.newton_iterations, 0);
    assert!(st.work.scheme_switches <= 2, "{} switches", st.work.scheme_switches);
    assert!(matches!(last, "dopri5" | "dop853"), "ends on {last}");
}

#[test]
fn the_other_explicit_pair_is_tried_once_at_the_stability_limit() {
    // The 8×8 cloth at k = 10⁶ N/m, rtol 1e-6: rtol alone picks DOP853, but the pair runs at
    // its stability limit (ρ ≈ 3·10⁴ 1/s, constant), where the step is set by ρ rather than by
    // rtol: DOPRI5 runs two windows of 40 steps and is kept only if its counted cost per
    // simulated second is 1.2× below DOP853's (the choice rests on the size-derived prices,
    // so it is not asserted here; `pair_choice` in src/integrator/auto/review.rs checks the
    // rule). Counts: the pair trial happens (≥ 2 switches), once (ρ does not move,
    // so both measurements stand): ≤ 2 for it, ≤ 3 for one failed implicit trial; the run
    // ends on an explicit pair.
    let (st, last) = run_case_to_end("cloth-8-k1e6", 1e-6);
    eprintln!("cloth-8-k1e6 at 1e-6: {} steps, last {last}; {}", st.accepted, st.work);
    assert!(matches!(last, "dopri5" | "dop853"), "ends on {last}");
    assert!(st.work.scheme_switches >= 2, "{} switches", st.work.scheme_switches);
    assert!(st.work.scheme_switches <= 5, "{} switches", st.work.scheme_switches);
}

/// One accepted step: its start and end time and whether an implicit scheme took it.
type Steps = Vec<(f64, f64, bool)>;

/// Runs `auto` on the registry case `name` at rtol = atol = `tol` step by step; returns the
/// steps, the stats and the horizon.
fn run_case_steps(name: &str, tol: f64) -> (Steps, stiff::integrator::adaptive::AdaptiveStats, f64) {
    let case = stiff::bench::find_case(name).expect("a registry case");
    let mut sys = case.scene.build().unwrap();
    sys.set_energy_tracking(false);
    let o = AdaptiveOptions::with_tolerances(tol, tol);
    let mut s = AdaptiveStepper::new(embedded_scheme(IntegratorKind::Auto, &o), o).unwrap();
    let mut steps = Vec::new();
    while sys.time() < case.horizon {
        let h = s.step(&mut sys, case.horizon).unwrap();
        let implicit = !matches!(s.scheme().active_scheme(), "dopri5" | "dop853");
        steps.push((sys.time() - h, sys.time(), implicit));
    }
    (steps, *s.stats(), case.horizon)
}

/// Entries into an implicit scheme seen in the steps (explicit step, then implicit).
fn implicit_entries(steps: &Steps) -> usize {
    steps.windows(2).filter(|w| !w[0].2 && w[1].2).count()
}

#[test]
fn two_runs_of_a_scene_make_the_same_switches_at_the_same_steps() {
    // Prices come from sizes (n, nnz, the factor's fill), not from timers: the stiff-mid-run
    // scene (explicit, implicit, explicit) and the 8×8 cloth at k = 10⁴ N/m, rtol 1e-6 (a pair
    // change and a failed Rodas5P trial) repeat exactly — the same steps, the same counts.
    for tol in [1e-5, 1e-7] {
        let (a, sa, _) = run(IntegratorKind::Auto, tol);
        let (b, sb, _) = run(IntegratorKind::Auto, tol);
        assert_eq!(a, b, "tol {tol:e}: the steps differ");
        assert_eq!(sa.work.scheme_switches, sb.work.scheme_switches);
        assert_eq!((sa.accepted, sa.rejected), (sb.accepted, sb.rejected));
        assert!(sa.work.scheme_switches >= 2, "tol {tol:e}: it switched");
    }
    let (a, sa, _) = run_case_steps("cloth-8-k1e4", 1e-6);
    let (b, sb, _) = run_case_steps("cloth-8-k1e4", 1e-6);
    eprintln!("cloth-8-k1e4 at 1e-6: {} steps; {}", sa.accepted, sa.work);
    assert_eq!(a, b, "the steps differ");
    assert_eq!(sa.work.scheme_switches, sb.work.scheme_switches);
    assert_eq!((sa.accepted, sa.rejected), (sb.accepted, sb.rejected));
    assert_eq!(sa.work.force_evaluations, sb.work.force_evaluations);
    assert_eq!(sa.work.factorizations, sb.work.factorizations);
    assert!(sa.work.scheme_switches >= 1, "a pair change or a trial happened");
}

#[test]
fn a_stiff_undamped_scene_the_explicit_pair_wins_makes_one_implicit_trial() {
    // The undamped chain at k = 10⁶ N/m, rtol 1e-3: DOPRI5 runs at its stability limit
    // (ρ ≈ 2·10⁴ 1/s, h·ρ ≈ 1.2) over ≈ 17 000 steps; Rodas5P's 24-step trial stays near the
    // explicit step (the excited fast modes' velocities limit its error estimate) at ≈ 6× the
    // pair's cost per simulated second, the NDF's at 1.5×, so the trial fails; ρ does not
    // move, the failed costs are remembered: one trial (24 Rodas5P factorizations and the
    // NDF's few), and the run ends explicit.
    let (steps, st, _) = run_case_steps("chain-100-k1e6", 1e-3);
    eprintln!("chain-100-k1e6 at 1e-3: {} steps; {}", st.accepted, st.work);
    assert!(implicit_entries(&steps) <= 1, "{} implicit entries", implicit_entries(&steps));
    assert!(st.work.factorizations <= 30, "{} factorizations", st.work.factorizations);
    assert!(!steps.last().unwrap().2, "ends implicit");
    // At most: one pair trial (2), one implicit trial (2), and cost-based pair changes whose
    // dwell doubles each time (≤ log₂ of the run's steps / 80 of them).
    assert!(st.work.scheme_switches <= 4 + 7, "{} switches", st.work.scheme_switches);
}

#[test]
fn the_bank_is_tried_implicit_early_in_the_run() {
    // The oscillator bank (ρ = 1000 1/s from the start) at rtol 1e-3: the early probe (checks
    // at steps 10 and 20) finds the pair stability-limited, and the first trial waits only
    // until the pair has spent 8× what 24 Rodas5P steps cost at the scene's prices (one
    // Cholesky factorization of the diagonal A and 8 solves each): the first implicit step
    // comes within the first 15 % of the 10 s run (at t ≈ 1.2 s). The trial fails there
    // (Rodas5P's step stays at the pair's, limited by the fast modes' velocity error), and
    // the failed cost is remembered: one entry, or two should a later ρ estimate move.
    let (steps, st, horizon) = run_case_steps("oscillator-bank", 1e-3);
    let first = steps.iter().find(|s| s.2).map(|s| s.0);
    eprintln!("oscillator-bank at 1e-3: {} steps, first implicit at {first:?}; {}", st.accepted, st.work);
    let first = first.expect("an implicit trial");
    assert!(first < 0.15 * horizon, "first implicit step at t = {first}");
    assert!(implicit_entries(&steps) <= 2, "{} implicit entries", implicit_entries(&steps));
}
