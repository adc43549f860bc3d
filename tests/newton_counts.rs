//! Newton iteration counts of fully converged backward Euler on the scenes of issue 10, as
//! regression tests of the globalization and the predictor.
//!
//! Oracle: the counts are deterministic (no timing, no threads in the solve), so each figure
//! measured by `examples/newton_counts` (docs/newton-counts.txt) is asserted with a margin of
//! about one iteration per step over 1 s: enough for a platform's rounding to flip one
//! line-search decision, far below the regressions these tests exist for (the damped cloth
//! took 11.4 iterations per step before the full step was accepted on a sufficient residual
//! decrease and crawls were cut short, 8.7 after, 8.1 with GMRES preconditioned by the
//! symmetric part of A instead of the projected matrix).

#[path = "../examples/newton_counts/scenes.rs"]
#[allow(dead_code)]
mod scenes;

use stiff::integrator::implicit::Predictor;
use stiff::prelude::*;

/// Newton iterations per step of backward Euler over `t_end` at step `h` (every step must
/// succeed; halvings count their sub-steps' iterations).
fn iterations_per_step(mut sys: ParticleSystem<3>, mut be: BackwardEuler, h: f64, t_end: f64) -> f64 {
    let steps = (t_end / h).round() as usize;
    let mut total = StepStats::default();
    for s in 0..steps {
        let st = sys.step(&mut be, h).unwrap_or_else(|e| panic!("step {s}: {e}"));
        total.accumulate(&st);
    }
    total.newton_iterations as f64 / steps as f64
}

#[test]
fn damped_cloth_at_animation_steps_needs_few_newton_iterations() {
    // 16×16 damped cloth, h = 1/30, 1 s, default options and springs (the frozen dashpot since
    // session 6): 5.73 measured (issue target 6; 4.77 with mixed Newton); with exact-direction
    // dampers 8.10 (8.70 with
    // the projected preconditioner, 11.4 before the globalization fix).
    let sys = scenes::damped_cloth(16, 1e4, None);
    let per_step = iterations_per_step(sys, BackwardEuler::default(), 1.0 / 30.0, 1.0);
    assert!(per_step <= 6.7, "{per_step:.2} Newton iterations per step (5.73 measured)");
    let full = scenes::damped_cloth(16, 1e4, Some(stiff::force::DampingJacobian::Full));
    let per_step = iterations_per_step(full, BackwardEuler::default(), 1.0 / 30.0, 1.0);
    assert!(per_step <= 9.1, "exact-direction dampers: {per_step:.2} Newton iterations per step (8.10 measured)");
}

#[test]
fn extrapolating_predictor_on_the_damped_cloth_stays_bounded() {
    // The same cloth with Newton started from v₀ + h·ā: 9.47 measured, no halving. It saved
    // iterations with the projected preconditioner (7.20 against 8.70); with the symmetric
    // part it no longer does (9.47 against 8.10): it stays opt-in. (Exact-direction dampers,
    // where these figures were measured.)
    let sys = scenes::damped_cloth(16, 1e4, Some(stiff::force::DampingJacobian::Full));
    let be = BackwardEuler::default().with_predictor(Predictor::LINEAR);
    let per_step = iterations_per_step(sys, be, 1.0 / 30.0, 1.0);
    assert!(per_step <= 10.5, "{per_step:.2} Newton iterations per step (9.47 measured)");
}

#[test]
fn damped_chain_counts_stay_at_their_targets() {
    // The damped chain (k = 1e5, k_d = 100, 0.01 kg), default springs (frozen dashpot):
    // 6.40 / 4.67 / 3.19 at h = 0.1 / 1/30 / 0.01 measured (5.20 / 4.20 / 3.05 with mixed Newton;
    // issue targets 8 / 6 / 4; 9.70 /
    // 5.53 / 3.60 with exact-direction dampers, 121 / 43 / 12 with the symmetric Jacobian).
    for (h, measured, bound) in [(0.1, 6.40, 7.4), (1.0 / 30.0, 4.67, 5.7), (0.01, 3.19, 4.0)] {
        let per_step = iterations_per_step(scenes::damped_chain(None), BackwardEuler::default(), h, 1.0);
        assert!(per_step <= bound, "h = {h}: {per_step:.2} Newton iterations per step ({measured} measured)");
    }
}

#[test]
fn a_crawling_newton_solve_gives_up_early_and_the_step_is_halved() {
    // The damped 16×16 cloth at h = 0.1 meets a step (the 5th) where the Newton direction is
    // huge and the residual search crawls; the solve stops after CRAWL_LIMIT crawling
    // iterations (7 in all) instead of its 40. (At h = 1/30 no step crawls any more since
    // GMRES is preconditioned by the symmetric part of A.) Without halving, it fails early.
    let mut options = NewtonOptions::default();
    options.adaptive_halving = false;
    let mut be = BackwardEuler::new(options);
    // Exact-direction dampers: with the default frozen dashpot no step of this run crawls.
    let mut sys = scenes::damped_cloth(16, 1e4, Some(stiff::force::DampingJacobian::Full));
    let h = 0.1;
    let failure = (0..10).find_map(|_| {
        let before = sys.positions().to_vec();
        match sys.step(&mut be, h) {
            Ok(_) => None,
            Err(e) => Some((e, before)),
        }
    });
    let Some((error, before)) = failure else { panic!("no step crawled: the scene no longer tests the crawl") };
    match error {
        StepError::NewtonNotConverged { iterations, .. } => {
            assert!(iterations < options.max_iterations, "gave up after {iterations} iterations, not early");
        }
        other => panic!("expected NewtonNotConverged, got {other}"),
    }
    assert_eq!(sys.positions(), &before[..], "the failed step left the state as it was");
}

/// Newton iterations of each step of backward Euler over `t_end` at step `h`.
fn iterations_of_each_step(mut sys: ParticleSystem<3>, mut be: BackwardEuler, h: f64, t_end: f64) -> Vec<usize> {
    let steps = (t_end / h).round() as usize;
    (0..steps).map(|s| sys.step(&mut be, h).unwrap_or_else(|e| panic!("step {s}: {e}")).newton_iterations).collect()
}

#[test]
fn mixed_newton_meets_the_large_cloth_near_its_target() {
    // The damped 32×32 cloth, h = 1/30, 1 s, with NewtonOptions::linearized_tension (mixed
    // Newton, full steps): 7.00 Newton iterations per step measured, no halving (issue target
    // 6); primal Newton with the line search (the default) takes 9.50 (one halving), its steps
    // 0–4 alone 126.
    let mixed = BackwardEuler::new(NewtonOptions::default().linearized_tension(true));
    let per_step = iterations_per_step(scenes::damped_cloth(32, 1e4, None), mixed, 1.0 / 30.0, 1.0);
    assert!(per_step <= 7.7, "{per_step:.2} Newton iterations per step (7.00 measured, 9.50 primal)");
}

#[test]
fn mixed_newton_saves_iterations_on_the_damped_cloth_and_chain() {
    // NewtonOptions::linearized_tension (mixed Newton, opt-in: the springs' geometric stiffness
    // takes the tension linearized along the last update, full steps).
    // Measured with `examples/newton_counts -- all default,default-primal` (docs/newton-counts.txt,
    // session 7): 16×16 cloth 4.77 against 5.73 primal, chain at h = 0.1 5.20 against 6.40. The
    // bounds sit between the two, so the test fails when the option stops reaching the springs.
    let mixed = || BackwardEuler::new(NewtonOptions::default().linearized_tension(true));
    let cloth = iterations_per_step(scenes::damped_cloth(16, 1e4, None), mixed(), 1.0 / 30.0, 1.0);
    assert!(cloth <= 5.2, "16×16 cloth: {cloth:.2} Newton iterations per step (4.77 measured, 5.73 primal)");
    let chain = iterations_per_step(scenes::damped_chain(None), mixed(), 0.1, 1.0);
    assert!(chain <= 5.8, "chain h = 0.1: {chain:.2} Newton iterations per step (5.20 measured, 6.40 primal)");
}

#[test]
fn a_stalled_solve_is_halved_before_its_iteration_limit() {
    // NewtonOptions::stall_limit: primal Newton's second step on the damped 32×32 cloth at h = 1/30 wanders —
    // its first attempt runs to max_iterations = 40 before the halving (50 iterations in all,
    // measured with `NEWTON_TRACE=1 examples/newton_counts -- cloth32 default,default-stall`);
    // with a stall limit of 12 the attempt gives up early (42 in all).
    // Primal Newton with the line search, the default (mixed Newton's full steps do not wander here).
    let primal = NewtonOptions::default();
    let h = 1.0 / 30.0;
    let off = iterations_of_each_step(scenes::damped_cloth(32, 1e4, None), BackwardEuler::new(primal), h, 2.0 * h);
    let stall = BackwardEuler::new(primal.stall_limit(12));
    let on = iterations_of_each_step(scenes::damped_cloth(32, 1e4, None), stall, h, 2.0 * h);
    assert!(off[1] > NewtonOptions::default().max_iterations, "step 1 no longer wanders: {off:?}");
    assert!(on[1] < off[1], "stall limit: {on:?}, none: {off:?}");
}
