//! The rest shape of the hanging cloth (`scene::library::hanging_cloth`): the static
//! equilibrium of its springs and gravity, found by minimising the potential energy — no time
//! stepping — with Newton on the sparse Hessian and with L-BFGS, and compared with a damped
//! dynamic run coming to rest.
//!
//! Run: `cargo run --release --example cloth_rest_shape [-- n]` (default n = 12).

use std::time::Instant;

use stiff::integrator::explicit::SymplecticEuler;
use stiff::minimize::{solve_equilibrium, EquilibriumMethod, EquilibriumOptions};
use stiff::scene::library::{hanging_cloth, ClothOptions};
use stiff::system::ParticleSystem;

fn cloth(n: usize) -> Result<ParticleSystem<3>, Box<dyn std::error::Error>> {
    let opts = ClothOptions::default().n(n).drag(10.0);
    Ok(hanging_cloth(&opts).build::<3>()?.0)
}

/// Max-norm of the force at rest on the free particles.
fn residual(sys: &mut ParticleSystem<3>) -> f64 {
    let (t, x) = (sys.time(), sys.state().positions_flat().to_vec());
    let v = vec![0.0; x.len()];
    let mut f = vec![0.0; x.len()];
    sys.model_mut().eval_forces(t, &x, &v, &mut f);
    let kinds = sys.model().kinds().to_vec();
    f.chunks(3)
        .zip(&kinds)
        .filter(|(_, k)| k.is_free())
        .flat_map(|(c, _)| c.iter())
        .fold(0.0, |a: f64, c| a.max(c.abs()))
}

fn lowest(sys: &ParticleSystem<3>) -> f64 {
    sys.positions().iter().map(|p| p[2]).fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(12);
    println!("Hanging cloth {n}×{n}, k = 1e4 N/m, 1 kg, pinned at two corners.\n");
    let mut shapes = Vec::new();
    for method in [EquilibriumMethod::Newton, EquilibriumMethod::Lbfgs] {
        let mut sys = cloth(n)?;
        let start = Instant::now();
        let report = solve_equilibrium(&mut sys, &EquilibriumOptions::default().method(method))?;
        let elapsed = start.elapsed();
        println!(
            "{method:?}: {} iterations, {} energy and {} force evaluations, {:.1} ms",
            report.iterations,
            report.energy_evaluations,
            report.gradient_evaluations,
            elapsed.as_secs_f64() * 1e3
        );
        println!(
            "  E = {:.12} J, residual force {:.2e} N (max-norm), lowest point z = {:.6} m",
            report.energy,
            residual(&mut sys),
            lowest(&sys)
        );
        shapes.push(sys);
    }

    // The same cloth released from flat, with drag, until it stops swinging.
    let mut sys = cloth(n)?;
    sys.set_energy_tracking(false);
    let mut integrator = SymplecticEuler::default();
    let h = 1e-4;
    let start = Instant::now();
    let mut steps = 0;
    while residual(&mut sys) > 1e-8 && sys.time() < 200.0 {
        for _ in 0..1000 {
            sys.step(&mut integrator, h)?;
        }
        steps += 1000;
    }
    let distance = |a: &ParticleSystem<3>, b: &ParticleSystem<3>| {
        a.positions()
            .iter()
            .zip(b.positions())
            .flat_map(|(p, q)| (0..3).map(move |r| (p[r] - q[r]).abs()))
            .fold(0.0, f64::max)
    };
    println!("  Newton vs L-BFGS: max distance {:.2e} m", distance(&shapes[0], &shapes[1]));
    let d = distance(&sys, &shapes[0]);
    println!(
        "\nDamped run (symplectic Euler, h = {h} s): at rest after {:.1} s ({steps} steps, {:.1} ms); residual {:.2e} N; \
         distance to Newton's minimiser {d:.2e} m",
        sys.time(),
        start.elapsed().as_secs_f64() * 1e3,
        residual(&mut sys)
    );
    Ok(())
}
