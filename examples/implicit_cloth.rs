//! Fully converged backward Euler on the hanging cloth, one step per frame: prints the time per
//! frame and what Newton did.
//!
//! ```text
//! cargo run --release --example implicit_cloth -- [n=81] [frames=30] [rtol=1e-8] [max_iterations=40] \
//!     [project_definite=0] [line_search=1] [projected_newton=default] [trust_region=default] \
//!     [predictor=0] [budget=0] [linearized_tension=default] [stall_limit=default]
//! ```
//! (`project_definite`, `line_search`, `projected_newton` and `trust_region` are the
//! [`NewtonOptions`] fields of those names, 0 or 1; `projected_newton` and `trust_region` are
//! left at their defaults unless given; `predictor` 0 starts Newton from v₀, 1 from
//! `Predictor::LINEAR`; `budget` > 0 runs the budgeted quasi-Newton mode instead of Newton,
//! [`NonlinearSolverKind::QuasiNewton`] with that many iterations per frame;
//! `examples/budgeted_cloth.rs` measures it in full; `linearized_tension` (0 or 1) and
//! `stall_limit` are the [`NewtonOptions`] fields.) The last line also times one
//! factorization + solve of the run's last Newton matrix by the library's direct solver (faer's
//! Cholesky, or LDLᵀ when indefinite; best of 3) and prints the frame time as a multiple of it.
//! The cloth is the one of the tests and the README's implicit figures,
//! `Cloth::new(n).stiffness(1e6).bend_stiffness(1e6)`: an n×n grid (6 561 particles at n = 81) in
//! the xy-plane, 1 kg in total, two corners of one edge pinned, structural + shear + bend springs
//! of k = 10⁶ N/m, gravity, light drag (0.1 kg/s in total); h = 1/30 s; Newton to a relative
//! residual `rtol`.

use std::time::Instant;

use stiff::integrator::implicit::Predictor;
use stiff::linsolve::SparseDirectSolver;
use stiff::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let n = arg(0, 81.0) as usize;
    let frames = arg(1, 30.0) as usize;
    let rtol = arg(2, 1e-8);
    let max_iterations = arg(3, 40.0) as usize;
    let project_definite = arg(4, 0.0) != 0.0;
    let line_search = arg(5, 1.0) != 0.0;
    let projected_newton = arg(6, f64::from(u8::from(NewtonOptions::default().projected_newton))) != 0.0;
    let trust_region = arg(7, f64::from(u8::from(NewtonOptions::default().trust_region))) != 0.0;
    let predictor = if arg(8, 0.0) != 0.0 { Predictor::LINEAR } else { Predictor::Start };
    let budget = arg(9, 0.0) as usize;
    let defaults = NewtonOptions::default();
    let linearized_tension = arg(10, f64::from(u8::from(defaults.linearized_tension))) != 0.0;
    let stall_limit = arg(11, defaults.stall_limit as f64) as usize;
    let solver = if budget > 0 { NonlinearSolverKind::quasi_newton(budget) } else { NonlinearSolverKind::Newton };
    let h = 1.0 / 30.0;

    let mut sys = match Cloth::new(n).stiffness(1e6).bend_stiffness(1e6).build() {
        Ok(sys) => sys,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    sys.set_energy_tracking(false);
    let options = NewtonOptions::default()
        .residual_rtol(rtol)
        .max_iterations(max_iterations)
        .project_definite(project_definite)
        .line_search(line_search)
        .projected_newton(projected_newton)
        .trust_region(trust_region)
        .adaptive_halving(true)
        .solver(solver)
        .linearized_tension(linearized_tension)
        .stall_limit(stall_limit);
    let mut be = BackwardEuler::new(options).with_predictor(predictor);
    println!(
        "cloth {n}x{n} ({} particles, {} unknowns), k = 1e6 N/m, h = 1/30 s, relative residual {rtol:e}, \
         projected Newton {projected_newton}, trust region {trust_region}, predictor {predictor:?}, solver {solver:?}, \
         linearized tension {linearized_tension}, stall limit {stall_limit}",
        sys.len(),
        3 * (sys.len() - 2)
    );
    let mut total = StepStats::default();
    let start = Instant::now();
    for frame in 0..frames {
        let t = Instant::now();
        let stats = sys.step(&mut be, h).unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        total.accumulate(&stats);
        println!(
            "frame {frame:3}: {:8.1} ms, {:3} Newton iterations, {:3} factorizations, {} halvings, residual {:.3e} m/s{}",
            t.elapsed().as_secs_f64() * 1e3,
            stats.newton_iterations,
            stats.factorizations,
            stats.step_halvings,
            stats.residual,
            if stats.converged() { "" } else { " (budget spent)" },
        );
    }
    let wall = start.elapsed().as_secs_f64();
    let per = |d: std::time::Duration| d.as_secs_f64() * 1e3 / frames as f64;
    println!(
        "{frames} frames: {:.1} ms/frame (assembly {:.1}, factorization {:.1}, solve {:.1}); \
         {:.1} Newton iterations/frame, {:.1} factorizations/frame, {} indefinite fallbacks, {} halvings; \
         factor storage {} values ({})",
        wall * 1e3 / frames as f64,
        per(total.time_assembly),
        per(total.time_factorization),
        per(total.time_solve),
        total.newton_iterations as f64 / frames as f64,
        total.factorizations as f64 / frames as f64,
        total.indefinite_fallbacks,
        total.step_halvings,
        be.newton().direct_solver().factor_len(),
        if be.newton().direct_solver().is_supernodal() { "supernodal" } else { "simplicial" },
    );
    if let Some(a) = be.newton().system_matrix() {
        // One bare factorization + solve of the same run's last Newton matrix (best of 3).
        let mut direct = SparseDirectSolver::new();
        direct.set_pattern(0, a.dim(), a.col_offsets(), a.row_indices()).expect("pattern");
        let mut rhs = vec![0.0; a.dim()];
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            rhs.fill(1.0);
            let t = Instant::now();
            direct.factorize(a.values(), true).expect("factorization");
            direct.solve_in_place(&mut rhs).expect("solve");
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "one factorization + solve of the last matrix: {:.1} ms; frame time / that = {:.1}",
            best * 1e3,
            wall / frames as f64 / best
        );
    }
}
