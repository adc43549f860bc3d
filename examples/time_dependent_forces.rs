//! Time-dependent forces: a hanging chain whose top is held by a spring to an oscillating
//! anchor, in a gusting wind, stepped with RK4 and with backward Euler.
//!
//! Prints the chain's tip and the energy ledger every second for both: the anchor's work is
//! booked as external work, the wind drag's as (possibly negative) dissipation. With RK4 the
//! balance K + U + dissipated − external stays put to the ledger's O(h²) accuracy; backward
//! Euler (implicit, forces evaluated at the end of each step, t + h) takes 5× larger steps and
//! its balance drifts by the energy its own numerical damping removes, O(h) per unit time.
//!
//! Run: `cargo run --release --example time_dependent_forces`

use stiff::force::{OscillatingAnchor, OscillatingAnchors, Wind, WindDrag};
use stiff::model::SystemError;
use stiff::prelude::*;

const N: usize = 10;

fn chain_in_wind() -> Result<ParticleSystem<3>, SystemError> {
    let mut sys = ParticleSystem::<3>::new();
    for i in 0..N {
        sys.add_particle([0.0, 0.0, -0.1 * i as f64], [0.0; 3], 0.05)?;
    }
    let mut chain = HookeanSprings::new();
    for i in 1..N {
        chain.add(HookeanSpring { i: i - 1, j: i, stiffness: 500.0, rest_length: 0.1, damping: 0.05 });
    }
    sys.add_force(Box::new(chain))?;
    sys.add_force(Box::new(Gravity::earth()))?;
    // The top particle follows an anchor swinging ±0.2 m along x at 0.7 Hz.
    let anchor = OscillatingAnchor {
        particle: 0,
        center: [0.0; 3],
        amplitude: [0.2, 0.0, 0.0],
        frequency: 0.7,
        phase: 0.0,
        stiffness: 2000.0,
    };
    sys.add_force(Box::new(OscillatingAnchors::from_anchors(vec![anchor])))?;
    // 3 m/s along y, gusting by ±2 m/s at 0.3 Hz and ±0.5 m/s at 1.9 Hz.
    let wind = Wind::steady([0.0, 3.0, 0.0]).with_gust([0.0, 2.0, 0.0], 0.3, 0.0).with_gust([0.5, 0.0, 0.0], 1.9, 1.0);
    sys.add_force(Box::new(WindDrag::new((0..N).collect(), 0.0, 0.01, wind)))?;
    Ok(sys)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // RK4 at 1 ms (the anchor spring's ω = √(2000/0.05) = 200 rad/s needs hω < 2.8) and
    // backward Euler at 5 ms (hω = 1: stable at any h, accurate to first order).
    let mut runs: [(&str, Box<dyn Integrator<3>>, f64, ParticleSystem<3>); 2] = [
        ("rk4", Box::new(Rk4::default()), 1e-3, chain_in_wind()?),
        ("backward-euler", Box::new(BackwardEuler::default()), 5e-3, chain_in_wind()?),
    ];
    let e0 = runs[0].3.energy().balance();
    println!(
        "{:>4} {:>15} {:>28} {:>10} {:>10} {:>10} {:>12}",
        "t", "scheme", "tip position", "external", "dissipated", "K + U", "balance drift"
    );
    for second in 1..=10 {
        for (name, integrator, h, sys) in &mut runs {
            sys.run_until(integrator.as_mut(), *h, second as f64, |_, _| {})?;
            let tip = sys.positions()[N - 1];
            let e = sys.energy();
            println!(
                "{:4.1} {:>15} ({:7.3}, {:7.3}, {:7.3}) {:10.4} {:10.4} {:10.4} {:12.2e}",
                sys.time(),
                name,
                tip[0],
                tip[1],
                tip[2],
                e.external_work,
                e.dissipated,
                e.mechanical(),
                e.balance() - e0
            );
        }
    }
    Ok(())
}
