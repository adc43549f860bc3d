//! Trust-region Newton (`NewtonOptions::trust_region`) on undamped cloths (issue 10 item 2).
//!
//! Oracles: the trust region and the line search solve the same equations g(v) = 0 to the same
//! tolerance, so where they converge to the same root their steps agree to about the tolerance
//! (A ⪰ M on these cloths near the root, so a residual ε in m/s is a velocity error of at most
//! about ε); once the Newton step of the exact matrix lies inside the region, the step is the
//! Newton step (CG to the forcing term η = min(10⁻², r_k/r₀)), so the local convergence is
//! quadratic, r_{k+1} ≤ C·r_k² (Kelley 1995, Thm. 6.1.4); a step whose Newton solve fails
//! leaves the state bit-identical.

#[path = "../examples/newton_counts/scenes.rs"]
#[allow(dead_code)]
mod scenes;

use stiff::integrator::StepError;
use stiff::prelude::*;

fn undamped_cloth(n: usize) -> ParticleSystem<3> {
    let sys = scenes::cloth(n, 1e4, 0.0, None);
    // Undamped springs: the exact Jacobian is symmetric, so the trust region applies.
    assert!(sys.model().properties().symmetric);
    sys
}

/// Largest r_{k+1}/r_k² over the pairs with r_k below `local` and r_{k+1} above `floor`.
fn quadratic_constant(r: &[f64], local: f64, floor: f64) -> f64 {
    r.windows(2).filter(|w| w[0] < local && w[1] > floor).map(|w| w[1] / (w[0] * w[0])).fold(0.0, f64::max)
}

#[test]
fn the_trust_region_reaches_the_line_searchs_root_on_the_undamped_cloth() {
    let options = NewtonOptions::default().residual_rtol(1e-10).residual_atol(1e-12);
    let h = 1.0 / 30.0;
    let mut a = undamped_cloth(16);
    let mut b = undamped_cloth(16);
    let (mut line, mut trust) = (BackwardEuler::new(options), BackwardEuler::new(options.trust_region(true)));
    for s in 0..6 {
        let sa = a.step(&mut line, h).unwrap_or_else(|e| panic!("line search, step {s}: {e}"));
        let sb = b.step(&mut trust, h).unwrap_or_else(|e| panic!("trust region, step {s}: {e}"));
        // The line search solves directly; only the trust region runs CG.
        assert_eq!(sa.cg_iterations, 0);
        assert!(sb.cg_iterations >= sb.newton_iterations, "{sb}");
        assert_eq!(sb.factorizations, sb.newton_iterations, "one factorization per iteration: {sb}");
    }
    // Both converge each step to ‖g‖ ≤ 1e-10·‖g₀‖ + 1e-12 m/s; 1e-7 m/s and 1e-8 m leave two
    // orders of margin over 6 steps and are far below a different root (cm/s apart).
    for (va, vb) in a.velocities().iter().zip(b.velocities()) {
        for (x, y) in va.iter().zip(vb) {
            assert!((x - y).abs() <= 1e-7, "{x} vs {y}");
        }
    }
    for (pa, pb) in a.positions().iter().zip(b.positions()) {
        for (x, y) in pa.iter().zip(pb) {
            assert!((x - y).abs() <= 1e-8, "{x} vs {y}");
        }
    }
}

#[test]
fn the_trust_region_is_quadratic_on_a_moving_cloth() {
    let options = NewtonOptions::default().residual_rtol(1e-12).residual_atol(1e-13).trust_region(true);
    let mut sys = undamped_cloth(10);
    let mut be = BackwardEuler::new(options);
    let h = 1.0 / 30.0;
    let mut last = StepStats::default();
    for s in 0..5 {
        last = sys.step(&mut be, h).unwrap_or_else(|e| panic!("step {s}: {e}"));
    }
    assert!(last.cg_iterations > 0, "the trust region ran: {last}");
    let r = last.residuals.as_slice();
    // The same bound as the line search's test (tests/newton_convergence.rs): linear
    // convergence at rate q would give q/r_k ≥ 1e6 at r_k ≤ 1e-6. The floor is this cloth's
    // rounding level: g sums terms h·k·l/m ≈ (1/30)·1e4·0.1/0.01 ≈ 3e3 m/s, so 16ε·3e3 ≈ 1e-11
    // (the last residual, 3.9e-12, is rounding; measured constant above it: 16).
    let c = quadratic_constant(r, 1e-2 * r[0], 1e-11);
    assert!(c <= 1e3, "r_(k+1)/r_k² = {c:e}; residuals {r:?}");
}

#[test]
fn a_trust_region_step_that_does_not_converge_fails_typed_with_the_state_unchanged() {
    // The first step from flat takes ~20 trust-region iterations; two are not enough.
    let options = NewtonOptions::default().trust_region(true).max_iterations(2).adaptive_halving(false);
    let mut sys = undamped_cloth(16);
    let (x0, v0, t0) = (sys.positions().to_vec(), sys.velocities().to_vec(), sys.time());
    let mut be = BackwardEuler::new(options);
    match sys.step(&mut be, 1.0 / 30.0) {
        Err(StepError::NewtonNotConverged { iterations, residual, tolerance, .. }) => {
            assert_eq!(iterations, 2);
            assert!(residual > tolerance, "{residual} vs {tolerance}");
        }
        other => panic!("expected NewtonNotConverged, got {other:?}"),
    }
    assert_eq!(sys.positions(), &x0[..]);
    assert_eq!(sys.velocities(), &v0[..]);
    assert_eq!(sys.time(), t0);
}
