//! The high-order error-controlled schemes side by side on a damped chain: the variable-order
//! NDF (`vbdf`), the Rosenbrock methods Rodas5P and ROS34PW2, `auto`, and DOPRI5 for scale.
//! Each runs to T = 1 s at the same rtol = atol; the error is the largest particle distance
//! from a DOP853 run at 1e-12. Printed per scheme: error, steps, rejections, factorizations,
//! Newton iterations, force evaluations, scheme switches, wall time.
//!
//! ```text
//! cargo run --release --example high_order -- [rtol=1e-6] [n=101] [k=1e4]
//! ```
//! The chain is `Chain::new(n).stiffness(k)` with along-spring damping ζ = 0.1 of critical
//! (the suite's `chain-100-damped` at the defaults).

use std::time::Instant;

use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions, AdaptiveStats};
use stiff::integrator::IntegratorKind;
use stiff::prelude::*;

/// Runs `kind` at `tol` to `t_end`; the final positions, the stepper's stats and the wall time.
fn run(
    chain: &Chain,
    kind: IntegratorKind,
    tol: f64,
    t_end: f64,
) -> Result<(Vec<[f64; 2]>, AdaptiveStats, f64), String> {
    let mut sys: ParticleSystem<2> = chain.build().map_err(|e| e.to_string())?;
    sys.set_energy_tracking(false);
    let options = AdaptiveOptions::with_tolerances(tol, tol);
    let mut stepper = AdaptiveStepper::new(embedded_scheme(kind, &options), options).map_err(|e| e.to_string())?;
    let start = Instant::now();
    stepper.run_until(&mut sys, t_end, |_, _| {}).map_err(|e| format!("{}: {e}", kind.name()))?;
    Ok((sys.positions().to_vec(), *stepper.stats(), start.elapsed().as_secs_f64()))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let tol = arg(0, 1e-6);
    let n = arg(1, 101.0) as usize;
    let k = arg(2, 1e4);
    // ζ = 0.1: along-spring damping 0.1 · 2√(k·m) with m the mass of one particle.
    let plain = Chain::new(n).stiffness(k);
    let m = plain.options().mass / n as f64;
    let chain = plain.damping(0.2 * (k * m).sqrt());
    let t_end = 1.0;

    let reference = match run(&chain, IntegratorKind::Dop853, 1e-12, t_end) {
        Ok((x, _, _)) => x,
        Err(e) => {
            eprintln!("reference: {e}");
            std::process::exit(2);
        }
    };
    println!("chain of {n} particles, k = {k:e} N/m, ζ = 0.1, T = {t_end} s, rtol = atol = {tol:e}");
    println!(
        "{:<10} {:>10} {:>7} {:>6} {:>7} {:>7} {:>8} {:>5} {:>9}",
        "scheme", "error (m)", "steps", "rej.", "factor.", "Newton", "f-evals", "swit.", "time"
    );
    for kind in [
        IntegratorKind::Dopri5,
        IntegratorKind::Vbdf,
        IntegratorKind::Rodas5p,
        IntegratorKind::Ros34pw2,
        IntegratorKind::Auto,
    ] {
        match run(&chain, kind, tol, t_end) {
            Ok((x, st, seconds)) => {
                let error = x
                    .iter()
                    .zip(&reference)
                    .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
                    .fold(0.0, f64::max);
                println!(
                    "{:<10} {:>10.2e} {:>7} {:>6} {:>7} {:>7} {:>8} {:>5} {:>7.1} ms",
                    kind.name(),
                    error,
                    st.accepted,
                    st.rejected,
                    st.factorizations(),
                    st.work.newton_iterations,
                    st.work.force_evaluations,
                    st.work.scheme_switches,
                    1e3 * seconds
                );
            }
            Err(e) => println!("{:<10} failed: {e}", kind.name()),
        }
    }
}
