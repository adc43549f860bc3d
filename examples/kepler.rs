//! A two-body Kepler orbit (e = 0.5) under velocity Verlet and symplectic Euler: the energy
//! error stays bounded (O(h²) for Verlet, O(h) for symplectic Euler), the measured period
//! converges to T = 2π√(a³/μ) at order 2 for both — symplectic Euler is conjugate to
//! Störmer–Verlet through a half-step kick, so its orbit's long-time features are second order
//! (Hairer, Lubich & Wanner, *Geometric Numerical Integration*) — and angular momentum is
//! conserved to round-off. Then a 1000-body cluster: one force evaluation sequentially and on
//! rayon's pool, with identical results.
//!
//! Run: `cargo run --release --example kepler [-- orbits]` (default 1000 orbits).

use std::time::Instant;

use stiff::force::{Gravitation, Parallelism};
use stiff::integrator::explicit::{SymplecticEuler, VelocityVerlet};
use stiff::integrator::Integrator;
use stiff::nbody::{angular_momentum, AxisCrossings, ClusterOptions, KeplerOrbit};

/// Runs `orbits` orbits at `steps` steps per orbit; returns (period estimate, max |ΔE/E|,
/// |ΔL/L| at the end).
fn run(integrator: &mut dyn Integrator<2>, orbit: &KeplerOrbit, steps: usize, orbits: usize) -> (f64, f64, f64) {
    let h = orbit.period() / steps as f64;
    let mut sys = orbit.system::<2>().expect("valid orbit");
    sys.set_energy_tracking(false);
    let mut crossings = AxisCrossings::new();
    let (x, v) = KeplerOrbit::relative(&sys);
    crossings.observe(0.0, x, v);
    let (e0, l0) = (orbit.energy(), orbit.angular_momentum());
    let mut worst: f64 = 0.0;
    for _ in 0..orbits * steps + steps / 2 {
        sys.step(integrator, h).expect("the orbit stays bounded");
        let (x, v) = KeplerOrbit::relative(&sys);
        crossings.observe(sys.time(), x, v);
        worst = worst.max(((sys.energy().mechanical() - e0) / e0).abs());
    }
    let t = crossings.times();
    let k = orbits.min(t.len());
    let l = angular_momentum(&sys)[0];
    (t[k - 1] / k as f64, worst, ((l - l0) / l0).abs())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let orbits: usize = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(1000);
    let orbit = KeplerOrbit::default();
    println!(
        "Kepler orbit: G = {}, m = {:?}, a = {}, e = {}; T = {:.12}, E = {:.12}, L = {:.12}",
        orbit.g_constant,
        orbit.masses,
        orbit.semi_major_axis,
        orbit.eccentricity,
        orbit.period(),
        orbit.energy(),
        orbit.angular_momentum()
    );
    println!("\n{orbits} orbits:");
    println!("| scheme | steps/orbit | period error | observed order | max |ΔE/E| | |ΔL/L| |");
    println!("|---|---|---|---|---|---|");
    for (name, make) in [
        ("velocity-verlet", (|| Box::new(VelocityVerlet::default()) as Box<dyn Integrator<2>>) as fn() -> _),
        ("symplectic-euler", || Box::new(SymplecticEuler::default())),
    ] {
        let mut previous: Option<f64> = None;
        for steps in [100, 200, 400] {
            let (period, de, dl) = run(make().as_mut(), &orbit, steps, orbits);
            let err = (period - orbit.period()).abs() / orbit.period();
            let order = previous.map_or(String::from("–"), |p| format!("{:.3}", (p / err).log2()));
            println!("| {name} | {steps} | {err:.3e} | {order} | {de:.3e} | {dl:.1e} |");
            previous = Some(err);
        }
    }

    let n = 1000;
    println!("\nCluster of {n} bodies, one force evaluation (best of 5):");
    let bodies = ClusterOptions::default().n(n).bodies::<3>()?;
    let mut results = Vec::new();
    for (name, parallelism) in [("sequential", Parallelism::Sequential), ("rayon", Parallelism::Rayon)] {
        let mut sys = bodies.system(vec![Box::new(Gravitation::new(1.0, 0.01).with_parallelism(parallelism))])?;
        let (x, v) = (sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
        let mut f = vec![0.0; x.len()];
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let start = Instant::now();
            sys.model_mut().eval_forces(0.0, &x, &v, &mut f);
            best = best.min(start.elapsed().as_secs_f64());
        }
        println!("  {name}: {:.2} ms", best * 1e3);
        results.push(f);
    }
    println!("  bitwise identical: {}", results[0].iter().zip(&results[1]).all(|(a, b)| a.to_bits() == b.to_bits()));
    Ok(())
}
