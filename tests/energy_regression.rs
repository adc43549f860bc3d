//! Example of the energy regression toolkit (stiff::analysis::energy_regression), used by the
//! project itself: a recorded energy series compared with a committed golden file, and
//! assertions of an exact decay factor and of a bound.
//!
//! Regenerate the golden file after an intended change with
//! `STIFF_UPDATE_GOLDEN=1 cargo test --test energy_regression`.

use stiff::analysis::{
    assert_bounded, assert_decay_factor, EnergyGolden, EnergyQuantity, EnergySeries, EnergyTolerance, GoldenOutcome,
};
use stiff::integrator::IntegratorKind;
use stiff::scene::library::{stiff_chain, ChainOptions};

#[test]
fn chain_energy_matches_golden() {
    let scene = stiff_chain(&ChainOptions::default().n(6).stiffness(1e3));
    let (mut sys, _) = scene.build::<3>().unwrap();
    let mut integrator = IntegratorKind::SymplecticEuler.build::<3>();
    let (series, stats) = EnergySeries::record(&mut sys, integrator.as_mut(), 1e-3, 0.2, 10).unwrap();
    assert_eq!(stats.steps, 200);
    assert_eq!(series.len(), 21);
    // Explicit steps are a fixed sequence of IEEE operations: only a change of the code or of
    // the compiler's float contraction can move them; 1e-9 relative is far above rounding.
    let tol = EnergyTolerance { absolute: 1e-9, relative: 1e-9 };
    let outcome = EnergyGolden::check(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/chain6_symplectic_euler.json"),
        "stiff_chain n = 6, k = 1e3 N/m; symplectic-euler, h = 1e-3 s, t_end = 0.2 s, every 10 steps",
        &series,
        tol,
    )
    .unwrap();
    assert!(matches!(outcome, GoldenOutcome::Matched | GoldenOutcome::Updated));
    // Symplectic Euler's energy error stays bounded: balance within 1% of the start's
    // gravitational scale m·g·L = 1 kg · 9.81 m/s² · 1 m.
    let b0 = series.samples[0].balance();
    assert_bounded(&series, EnergyQuantity::Balance, b0 - 0.0981, b0 + 0.0981).unwrap();
}

#[test]
fn forward_euler_decay_rate_on_the_oscillator() {
    let case = stiff::bench::find_case("oscillator").unwrap();
    let mut sys = case.scene.build().unwrap();
    let mut fe = IntegratorKind::ForwardEuler.build::<3>();
    let (series, _) = EnergySeries::record(&mut sys, fe.as_mut(), 0.1, 2.0, 1).unwrap();
    // docs/oracles.md: exactly 1 + θ² per step with θ = hω = 0.1; the tolerance is rounding.
    assert_decay_factor(&series, EnergyQuantity::Mechanical, 1.01, 1e-12).unwrap();
    assert!(assert_decay_factor(&series, EnergyQuantity::Mechanical, 1.0, 1e-6).is_err());
}
