//! Advection of massless tracers: accuracy on the rigid vortex, then throughput against memory
//! bandwidth.
//!
//! 1. One revolution of a rigid vortex in 64 steps: the radius each scheme ends with, against
//!    its exact amplification |R(iθ)|⁶⁴.
//! 2. `n` tracers in 3D (default 10⁷) on a uniform field: particle-steps per second for each
//!    scheme and the fraction of the bandwidth of a STREAM-style copy of the same bytes
//!    (read 24 B and write 24 B per particle), timed in the same run (best of 10, to filter out other load).
//!
//! Run: `cargo run --release --example advection [-- n]`

use std::time::Instant;

use rayon::prelude::*;
use stiff::advection::{AdvectionOptions, AdvectionScheme, Advector, Parallelism, RigidVortex, Tracers, UniformFlow};

fn best_of<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(10_000_000);

    println!("One revolution of a rigid vortex (ω = 1) in 64 steps, starting at radius 1:");
    let vortex = RigidVortex::new([0.0; 2], 1.0)?;
    let h = std::f64::consts::TAU / 64.0;
    let theta2 = h * h;
    for &scheme in AdvectionScheme::ALL {
        let mut tr = Tracers::from_points(0.0, &[[1.0, 0.0]])?;
        Advector::new(scheme).run(&vortex, &mut tr, h, 64)?;
        let r = tr.positions()[0][0].hypot(tr.positions()[0][1]);
        let factor: f64 = match scheme {
            AdvectionScheme::ForwardEuler => (1.0 + theta2).sqrt(),
            AdvectionScheme::BackwardEuler => 1.0 / (1.0 + theta2).sqrt(),
            AdvectionScheme::ExplicitMidpoint => (1.0 + theta2 * theta2 / 4.0).sqrt(),
            AdvectionScheme::Rk4 => (1.0 - theta2.powi(3) / 72.0 + theta2.powi(4) / 576.0).sqrt(),
        };
        println!("  {:<18} radius {:.12}  predicted {:.12}", scheme.name(), r, factor.powi(64));
    }

    let d = 3;
    let bytes = (2 * n * d * std::mem::size_of::<f64>()) as f64;
    println!("\n{n} tracers in 3D ({:.0} MB of positions), {} threads:", bytes / 2e6, rayon::current_num_threads());
    let src: Vec<f64> = (0..n * d).map(|i| (i % 1000) as f64 * 1e-3).collect();
    let mut dst = vec![0.0; n * d];
    let t_copy_seq = best_of(10, || dst.copy_from_slice(&src));
    let t_copy_par = best_of(10, || {
        dst.par_chunks_mut(4096 * d).zip(src.par_chunks(4096 * d)).for_each(|(o, i)| o.copy_from_slice(i))
    });
    drop(dst);
    let t_copy = t_copy_seq.min(t_copy_par);
    println!(
        "  STREAM-style copy: {:.2} GB/s sequential, {:.2} GB/s rayon; reference {:.2} GB/s",
        bytes / t_copy_seq / 1e9,
        bytes / t_copy_par / 1e9,
        bytes / t_copy / 1e9
    );

    let mut tr = Tracers::<3>::from_flat(0.0, src)?;
    let uniform = UniformFlow::new([0.1, -0.2, 0.3])?;
    println!("  {:<28} {:>16} {:>12} {:>10}", "scheme (uniform field)", "particle-steps/s", "GB/s", "of copy");
    for &scheme in AdvectionScheme::ALL {
        for parallelism in [Parallelism::Rayon, Parallelism::Sequential] {
            let mut adv = Advector::with_options(AdvectionOptions::default().scheme(scheme).parallelism(parallelism));
            adv.step(&uniform, &mut tr, 1e-3)?; // sizes the buffer
            let mut result = Ok(());
            let t = best_of(10, || {
                if let Err(e) = adv.step(&uniform, &mut tr, 1e-3) {
                    result = Err(e);
                }
            });
            result?;
            println!(
                "  {:<28} {:>16.3e} {:>12.2} {:>9.0}%",
                format!("{scheme} ({parallelism:?})"),
                n as f64 / t,
                bytes / t / 1e9,
                100.0 * t_copy / t
            );
        }
    }
    Ok(())
}
