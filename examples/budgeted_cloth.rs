//! The budgeted quasi-Newton mode (issue 10, item 3) on the README's large cloth, measured in
//! one run: time per frame, the residual each frame reached, its position difference from a
//! fully converged run after the same frames, and a frame's time against one bare faer
//! factorization + solve of the same matrix.
//!
//! ```text
//! cargo run --release --example budgeted_cloth -- [n=81] [frames=30] [budget=10] [timed=10] \
//!     [initial_hessian=0] [reference=1] [rtol=1e-8] [scheme=0] [extensions=1]
//! ```
//! `budget`: L-BFGS iterations per frame ([`NonlinearSolverKind::QuasiNewton`], one step per
//! frame, h = 1/30 s); `timed`: the first frames whose time is averaged (the issue's "first 10
//! frames"); `initial_hessian`: 0 = Liu et al. 2013's constant M + h²·Σ k·(A_i A_iᵀ ⊗ I)
//! factorized once ([`InitialHessian::Constant`]), 1 = the projected system matrix at the start
//! of the first step, factorized once ([`InitialHessian::Frozen`]), 2 = the projected system
//! matrix at the start of every step ([`InitialHessian::SolveStart`]); `reference`: 0 = none, 1 = fully converged
//! quasi-Newton (the same solver without a budget — 5 000 iterations — to the relative residual
//! `rtol`), 2 = fully converged Newton (the README's `implicit_cloth`, ≈ 12 s per frame);
//! `scheme`: 0 = backward Euler, 1 = BDF2; `extensions`: more budgets a step refused by the energy
//! guard gets before it is halved ([`NewtonOptions::budget_extensions`]). The cloth is
//! `Cloth::new(n).stiffness(1e6).bend_stiffness(1e6)` (6 561 particles at n = 81, 1 kg, two
//! corners pinned, gravity, light drag). Positions are compared after every frame of both runs
//! (max and mass-weighted RMS over the particles).

use std::time::{Duration, Instant};

use bare_faer::BareFaer;
use stiff::integrator::implicit::{InitialHessian, QuasiNewtonSettings};
use stiff::prelude::*;

#[path = "../benches/common/bare_faer.rs"]
mod bare_faer;

const H: f64 = 1.0 / 30.0;

/// CPU milliseconds used so far by every thread of this process (`CLOCK_PROCESS_CPUTIME_ID`):
/// the frame's work on a machine shared with other jobs, where wall time also counts waiting
/// for a core (the springs' forces run on rayon's pool, so one thread's clock is not enough).
fn process_cpu_ms() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant POSIX clock.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "CLOCK_PROCESS_CPUTIME_ID is supported on Linux");
    ts.tv_sec as f64 * 1e3 + 1e-6 * ts.tv_nsec as f64
}

/// One frame of a run.
struct Frame {
    ms: f64,
    /// CPU milliseconds of all threads ([`process_cpu_ms`]).
    cpu_ms: f64,
    stats: StepStats,
    positions: Vec<[f64; 3]>,
}

fn cloth(n: usize) -> ParticleSystem<3> {
    let mut sys = Cloth::new(n).stiffness(1e6).bend_stiffness(1e6).build().unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2);
    });
    sys.set_energy_tracking(false);
    sys
}

/// Runs `frames` frames with `options`, printing each; returns the frames and the last matrix
/// of the solver.
fn run(n: usize, frames: usize, options: NewtonOptions, bdf2: bool, label: &str) -> (Vec<Frame>, Option<BareFaer>) {
    let mut sys = cloth(n);
    let mut be = BackwardEuler::new(options);
    let mut bdf = Bdf2::new(options);
    let mut out = Vec::with_capacity(frames);
    for frame in 0..frames {
        let (t, cpu) = (Instant::now(), process_cpu_ms());
        let result = if bdf2 { sys.step(&mut bdf, H) } else { sys.step(&mut be, H) };
        let stats = result.unwrap_or_else(|e| panic!("{label}, frame {frame}: {e}"));
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let cpu_ms = process_cpu_ms() - cpu;
        println!(
            "{label} frame {frame:3}: {ms:8.1} ms, CPU {cpu_ms:8.1} ms (assembly {:.1}, factorization {:.1}, solve {:.1}), {:4} iterations, \
             {:2} factorizations, {} halvings, residual {:.3e} m/s (tolerance {:.3e}, {})",
            stats.time_assembly.as_secs_f64() * 1e3,
            stats.time_factorization.as_secs_f64() * 1e3,
            stats.time_solve.as_secs_f64() * 1e3,
            stats.newton_iterations,
            stats.factorizations,
            stats.step_halvings,
            stats.residual,
            stats.residual_tolerance,
            if stats.converged() { "converged" } else { "budget spent" },
        );
        out.push(Frame { ms, cpu_ms, stats, positions: sys.state().positions().to_vec() });
    }
    let matrix = if bdf2 { bdf.newton().system_matrix() } else { be.newton().system_matrix() };
    (out, matrix.map(BareFaer::new))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let n = arg(0, 81.0) as usize;
    let frames = arg(1, 30.0) as usize;
    let budget = arg(2, 10.0) as usize;
    let timed = (arg(3, 10.0) as usize).min(frames);
    let initial = match arg(4, 0.0) as usize {
        0 => InitialHessian::Constant,
        1 => InitialHessian::Frozen,
        _ => InitialHessian::SolveStart,
    };
    let reference = arg(5, 1.0) as usize;
    let rtol = arg(6, 1e-8);
    let bdf2 = arg(7, 0.0) != 0.0;
    let extensions = arg(8, 1.0) as usize;
    let qn = |budget| {
        NonlinearSolverKind::QuasiNewton(QuasiNewtonSettings::default().max_iterations(budget).initial_hessian(initial))
    };
    let base = NewtonOptions::default().residual_rtol(rtol).adaptive_halving(true).budget_extensions(extensions);
    println!(
        "cloth {n}x{n} ({} unknowns), k = 1e6 N/m, h = 1/30 s, {}, budget {budget} iterations per frame \
         ({extensions} extensions), initial Hessian {initial:?}, relative residual {rtol:e}",
        3 * (n * n - 2),
        if bdf2 { "BDF2" } else { "backward Euler" },
    );
    let (budgeted, bare) = run(n, frames, base.solver(qn(budget)), bdf2, "budgeted");
    let head = &budgeted[..timed];
    let frame_ms = head.iter().map(|f| f.ms).sum::<f64>() / timed.max(1) as f64;
    let frame_cpu_ms = head.iter().map(|f| f.cpu_ms).sum::<f64>() / timed.max(1) as f64;
    let mut total = StepStats::default();
    head.iter().for_each(|f| total.accumulate(&f.stats));
    let per = |d: Duration| d.as_secs_f64() * 1e3 / timed.max(1) as f64;
    let bare_ms = bare.map_or(f64::NAN, |mut b| {
        const REPEATS: usize = 20;
        let start = Instant::now();
        (0..REPEATS).for_each(|_| b.factor_and_solve());
        start.elapsed().as_secs_f64() * 1e3 / REPEATS as f64
    });
    println!(
        "budgeted, first {timed} frames: {frame_ms:.1} ms/frame, CPU {frame_cpu_ms:.1} ms/frame (assembly {:.1}, factorization {:.1}, solve {:.1}), \
         {:.1} iterations/frame, {:.2} factorizations/frame, {} halvings, {} solves at their budget; \
         one bare faer LLᵀ factorization + solve of A₀: {bare_ms:.1} ms; frame ÷ bare = {:.2}",
        per(total.time_assembly),
        per(total.time_factorization),
        per(total.time_solve),
        total.newton_iterations as f64 / timed.max(1) as f64,
        total.factorizations as f64 / timed.max(1) as f64,
        total.step_halvings,
        total.unconverged_solves,
        frame_ms / bare_ms,
    );
    let reference_options = match reference {
        1 => base.solver(qn(5000)),
        2 => base.max_iterations(40),
        _ => return,
    };
    let label = if reference == 1 { "converged QN" } else { "Newton" };
    let (converged, _) = run(n, frames, reference_options, bdf2, label);
    let masses_uniform = 1.0 / (n * n) as f64;
    for (frame, (b, c)) in budgeted.iter().zip(&converged).enumerate() {
        let (mut max, mut sum) = (0.0f64, 0.0);
        for (p, q) in b.positions.iter().zip(&c.positions) {
            let d2: f64 = p.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum();
            max = max.max(d2.sqrt());
            sum += masses_uniform * d2;
        }
        if frame + 1 == timed || frame + 1 == frames || frame % 5 == 4 {
            println!(
                "after frame {frame:3} (t = {:.3} s): |x_budgeted − x_{label}| max {max:.3e} m, RMS {:.3e} m; \
                 residuals {:.3e} / {:.3e} m/s",
                (frame + 1) as f64 * H,
                sum.sqrt(),
                b.stats.residual,
                c.stats.residual,
            );
        }
    }
    let ref_ms = converged[..timed].iter().map(|f| f.ms).sum::<f64>() / timed.max(1) as f64;
    println!("{label}, first {timed} frames: {ref_ms:.1} ms/frame");
}
