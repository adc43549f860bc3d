//! `sys.step(&mut Bdf2::new(NewtonOptions::default()), 1e6)` on a hanging chain returned `Ok`
//! three times while the chain ended standing upright above its pin (found by the session-8
//! audit, tests/hostile_implicit.rs). Root cause: Newton's relative residual test is relative
//! to the residual at the guess, and BDF2's extrapolated guess at h = 10⁶ s has
//! ‖g₀‖ ≈ 5·10¹⁴ m/s against a solution of 5·10⁻⁷ m/s: an iterate 2.5·10⁶ m/s from the root
//! passed a tolerance of 5·10⁸ m/s after 1–3 iterations. The relative part now counts ‖g₀‖ only
//! up to κ = 10³ times the iterate's own size (`stiff::nonlinear::GUESS_RESIDUAL_CAP`).

use super::scenes::line_chain;
use stiff::nonlinear::GUESS_RESIDUAL_CAP;
use stiff::prelude::*;

/// The line chain moving sideways at 0.1 m/s, springs of 1e3 N/m with 0.1 N·s/m dampers.
fn chain() -> ParticleSystem<3> {
    line_chain(1e3, 0.1, [0.0, 0.1, 0.0])
}

#[test]
fn bdf2_at_a_huge_step_converges_to_the_hanging_chain() {
    for mut scheme in [
        Box::new(Bdf2::new(NewtonOptions::default())) as Box<dyn Integrator<3>>,
        Box::new(BackwardEuler::new(NewtonOptions::default())),
    ] {
        let mut sys = chain();
        let start = sys.energy().mechanical();
        for s in 0..3 {
            let stats = sys.step(scheme.as_mut(), 1e6).unwrap_or_else(|e| panic!("{} step {s}: {e}", scheme.name()));
            // A step of 10⁶ s damps everything: the chain hangs below its pin, at rest, with
            // less energy than it started with. Before the fix step 2 ended with every free
            // particle above the pin and K + U up from 1.25 mJ to 0.46 J.
            for (i, x) in sys.positions().iter().enumerate().skip(1) {
                assert!(x[2] < -0.05, "{} step {s}: particle {i} at z = {} m", scheme.name(), x[2]);
            }
            let e = sys.energy().mechanical();
            assert!(e < start, "{} step {s}: K + U rose from {start:.4e} to {e:.4e} J", scheme.name());
            // The reported tolerance is the capped one: at most atol + rtol·κ·‖v‖ ≪ 1 m/s.
            assert!(stats.residual_tolerance <= 1e-9 + 1e-6 * GUESS_RESIDUAL_CAP * 1e-5, "{stats:?}");
        }
    }
}
