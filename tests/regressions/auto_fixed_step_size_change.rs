//! `auto` at fixed steps chose its partner by h·ρ only every 40 steps (ρ its spectral-radius
//! estimate): after one step of h = 1 ms (h·ρ ≈ 0.3, the explicit pair), a step of h = 1e6 s
//! was taken by DOPRI5 and returned `Ok` with K + U at 8e177 J. Root cause: the check ran on
//! a step count, not on a change of h. A fixed step in explicit mode whose h·ρ (for the last
//! ρ) reaches the explicit limit is now checked at once; runs at a constant h make the same
//! choices at the same steps as before.

use super::scenes::line_chain;
use stiff::integrator::adaptive::AdaptiveOptions;
use stiff::integrator::{Auto, AutoMode};
use stiff::prelude::*;

/// The line chain with damped springs of 1e3 N/m: ρ ≈ 2√(k/m) ≈ 280 1/s.
fn chain() -> ParticleSystem<2> {
    line_chain(1e3, 0.1, [0.0; 2])
}

#[test]
fn a_longer_fixed_step_is_taken_by_the_implicit_partner() {
    let mut sys = chain();
    let mut auto = Auto::new(&AdaptiveOptions::default(), NewtonOptions::default());
    sys.step(&mut auto, 1e-3).unwrap();
    assert_eq!(auto.mode(), AutoMode::Explicit, "h·ρ ≈ 0.3: the explicit pair");
    let e0 = sys.energy().mechanical();
    for s in 0..3 {
        sys.step(&mut auto, 0.05).unwrap_or_else(|e| panic!("step {s}: {e}"));
    }
    assert_eq!(auto.mode(), AutoMode::Bdf, "h·ρ ≈ 14: the NDF");
    assert_eq!(auto.switches(), 1);
    // The damped chain swings down from rest: K + U may not rise (DOPRI5 at h·ρ ≈ 14 took it
    // to 8e12 J in these 3 steps). Only 3: at a fixed step the NDF climbs to order 5, which is
    // not A-stable and grows on these lightly damped springs at h·ρ ≈ 14 after ~8 steps.
    let e = sys.energy().mechanical();
    assert!(e <= e0, "K + U {e0} J -> {e} J");
}
