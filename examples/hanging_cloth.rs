//! The standard hanging cloth from `scene::library`, run with its generated explicit step,
//! printing the energy ledger as it falls.
//!
//! `cargo run --release --example hanging_cloth [N]` (default N = 16).

use stiff::prelude::*;
use stiff::scene::library::{hanging_cloth, ClothOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = match std::env::args().nth(1) {
        Some(arg) => arg.parse().map_err(|e| format!("N must be a whole number ≥ 2, got `{arg}`: {e}"))?,
        None => 16,
    };
    let scene = hanging_cloth(&ClothOptions::default().n(n));
    let (mut cloth, run) = scene.build::<3>()?;
    let mut integrator = run.integrator.build::<3>();
    println!("{}", scene.description.as_deref().unwrap_or("hanging cloth"));
    println!("{} with dt = {} s (frequency bound {:.0} rad/s)", run.integrator, run.dt, scene.frequency_bound());
    println!(
        "{:>6} {:>12} {:>12} {:>12} {:>12} {:>10}",
        "t [s]", "kinetic", "potential", "dissipated", "balance", "lowest z"
    );
    let print = |sys: &mut ParticleSystem<3>| {
        let e = sys.energy();
        let lowest = sys.positions().iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
        println!(
            "{:>6.2} {:>12.5e} {:>12.5e} {:>12.5e} {:>12.5e} {:>10.4}",
            sys.time(),
            e.kinetic,
            e.potential,
            e.dissipated,
            e.balance(),
            lowest
        );
    };
    print(&mut cloth);
    for k in 1..=10 {
        cloth.run_until(integrator.as_mut(), run.dt, 0.1 * k as f64, |_, _| {})?;
        print(&mut cloth);
    }
    Ok(())
}
