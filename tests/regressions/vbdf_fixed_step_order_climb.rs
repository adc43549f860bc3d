//! `sys.step(&mut VariableBdf::ndf(), 1.0 / 30.0)` (or `stiff run --integrator vbdf` without
//! `--rtol`) on two coincident particles held by lightly damped 1e3 N/m springs returned `Ok`
//! at every step while K + U rose (found by the session-8 audit, tests/hostile_implicit.rs; the
//! linear oscillator below shows it cleanly). Root cause: at a fixed step the NDF climbed one order per
//! step to order 5, which is only A(51°)-stable, and the spring's mode at h = 1/30 lies
//! outside that sector. A fixed step now takes orders above 2 only while their error estimates
//! pass the scheme's tolerances (the error-controlled scheme's acceptance), and drops back
//! towards the L-stable orders 1–2 when the last step's estimate fails them.

use stiff::integrator::implicit::VariableBdf;
use stiff::prelude::*;

/// A 1 kg particle on an anchor spring of ω = 60 rad/s with a light drag (ζ = 0.005): at
/// h = 1/30 s the mode sits at z = h·λ ≈ −0.01 + 2i, outside order 5's sector A(51°), where
/// one NDF5 step multiplies it by |ξ| ≈ 1.37 (tests/scheme_info.rs), and inside every order's
/// sector of orders 1–2 (L-stable).
fn oscillator() -> ParticleSystem<1> {
    let omega: f64 = 60.0;
    let mut sys = ParticleSystem::<1>::new();
    let p = sys.add_particle([0.1], [0.0], 1.0).unwrap();
    let spring = AnchorSpring { particle: p, anchor: [0.0], stiffness: omega * omega };
    sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
    sys.add_force(Box::new(Drag::<1>::new(2.0 * 0.005 * omega))).unwrap();
    sys
}

#[test]
fn fixed_step_vbdf_does_not_gain_energy_on_an_unresolved_lightly_damped_mode() {
    let mut sys = oscillator();
    let mut scheme = VariableBdf::ndf();
    let start = sys.energy().mechanical();
    for s in 0..200 {
        sys.step(&mut scheme, 1.0 / 30.0).unwrap_or_else(|e| panic!("step {s}: {e}"));
        let e = sys.energy().mechanical();
        // A damped linear oscillator: K + U can only fall. Before the fix the NDF was at order
        // 5 and K + U above its start value at step 8.
        assert!(e <= start, "step {s} (order {}): K + U rose from {start:.4e} to {e:.4e} J", scheme.current_order());
    }
}

#[test]
fn fixed_step_vbdf_still_climbs_to_high_order_where_the_step_resolves_the_motion() {
    // A 1 rad/s oscillator at h = 1e-3: every order's estimate passes 1e-6, so the NDF climbs
    // to 5 as before, and stays accurate.
    let mut sys = ParticleSystem::<1>::new();
    let p = sys.add_particle([1.0], [0.0], 1.0).unwrap();
    sys.add_force(Box::new(AnchorSprings::from_springs(vec![AnchorSpring {
        particle: p,
        anchor: [0.0],
        stiffness: 1.0,
    }])))
    .unwrap();
    let mut scheme = VariableBdf::ndf();
    for _ in 0..1000 {
        sys.step(&mut scheme, 1e-3).unwrap();
    }
    assert_eq!(scheme.current_order(), 5);
    let error = (sys.positions()[0][0] - 1f64.cos()).abs();
    assert!(error < 1e-6, "error {error:e}");
}
