//! Fits spring stiffness k and damping k_d to a "captured" motion, by L-BFGS on gradients from
//! the discrete adjoint of backward Euler (`stiff::fit`, `stiff::gradient`).
//!
//! The capture is simulated with known parameters: a chain of 8 particles recorded at every
//! step for 1 s (h = 1/30 s) and a 16×16 hanging cloth over the first 0.3 s of its fall
//! (h = 1/60 s), once noise-free and once with Gaussian noise of σ = 1 mm on every coordinate. Each fit starts at k ×2 and k_d ×0.5 and reports
//! the recovered values, their relative errors and (noisy data) their standard errors.
//!
//! ```sh
//! cargo run --release --example fit_cloth
//! ```

use stiff::fit::{fit, standard_errors, FitOptions};
use stiff::gradient::*;
use stiff::prelude::*;

fn record<const D: usize>(
    sys: &mut ParticleSystem<D>,
    run: &GradientRun,
) -> Result<TrajectoryTargets<D>, GradientError> {
    let frames = run_states(sys, run)?
        .iter()
        .enumerate()
        .map(|(step, s)| TargetFrame { step, positions: s.positions().to_vec(), velocities: None })
        .collect();
    Ok(TrajectoryTargets::new(frames))
}

fn fit_one<const D: usize>(
    label: &str,
    build: impl Fn(f64, f64) -> ParticleSystem<D>,
    (k, kd): (f64, f64),
    run: &GradientRun,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut truth = build(k, kd);
    let clean = record(&mut truth, run)?;
    for (what, targets) in [("noise-free", clean.clone()), ("σ = 1 mm", clean.with_noise(1e-3, 42))] {
        let mut sys = build(2.0 * k, 0.5 * kd);
        let list = [Parameter::parse("springs.stiffness", &sys)?, Parameter::parse("springs.damping", &sys)?];
        let params = Parameters::new(&sys, &list)?;
        let start = std::time::Instant::now();
        let report = fit(&mut sys, &params, run, &targets, &FitOptions::default())?;
        let elapsed = start.elapsed();
        let errors = report.relative_errors(&[k, kd]);
        println!("{label}, {what}: {} evaluations in {:.2} s", report.evaluations, elapsed.as_secs_f64());
        print!("{report}");
        println!("  relative errors: k {:.2e}, k_d {:.2e}", errors[0], errors[1]);
        if what != "noise-free" {
            let u = standard_errors(&mut sys, &params, run, &targets)?;
            println!(
                "  standard errors: k {:.3e} ({:.2} % of k), k_d {:.3e} ({:.2} % of k_d); noise estimate {:.3e} m",
                u.standard_errors[0],
                100.0 * u.standard_errors[0] / k,
                u.standard_errors[1],
                100.0 * u.standard_errors[1] / kd,
                u.noise
            );
        }
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let run = GradientRun::new(GradientScheme::BackwardEuler, 1.0 / 30.0, 30);
    let chain = |k: f64, kd: f64| Chain::new(8).stiffness(k).damping(kd).build::<2>().expect("a valid chain");
    fit_one("chain of 8", chain, (1e3, 2.0), &run)?;
    // The cloth is recorded over the first 0.3 s of its fall, at 60 Hz: later the fall folds it
    // (t ≈ 0.35 s at k = 1e3 N/m) and without step halving — a gradient differentiates fixed
    // steps — Newton does not reach the gradients' round-off tolerance on those steps.
    let cloth_run = GradientRun::new(GradientScheme::BackwardEuler, 1.0 / 60.0, 18);
    let cloth = |k: f64, kd: f64| Cloth::new(16).stiffness(k).damping(kd).build().expect("a valid cloth");
    fit_one("cloth 16×16", cloth, (1e3, 1.0), &cloth_run)?;
    Ok(())
}
