//! Fully converged backward Euler on the hanging cloth, one step per frame: prints the time per
//! frame and what Newton did.
//!
//! ```text
//! cargo run --release --example implicit_cloth -- [n=81] [frames=30] [rtol=1e-8] [max_iterations=40] \
//!     [project_definite=0] [line_search=1] [projected_newton=default] [budget=0]
//! ```
//! (`project_definite`, `line_search` and `projected_newton` are the [`NewtonOptions`] fields of
//! those names, 0 or 1; `projected_newton` is left at its default unless given. `budget` > 0
//! runs the budgeted quasi-Newton mode instead of Newton, [`NonlinearSolverKind::QuasiNewton`]
//! with that many iterations per frame; `examples/budgeted_cloth.rs` measures it in full.)
//! The cloth is the one of the tests and the README's implicit figures,
//! `Cloth::new(n).stiffness(1e6).bend_stiffness(1e6)`: an n×n grid (6 561 particles at n = 81) in
//! the xy-plane, 1 kg in total, two corners of one edge pinned, structural + shear + bend springs
//! of k = 10⁶ N/m, gravity, light drag (0.1 kg/s in total); h = 1/30 s; Newton to a relative
//! residual `rtol`.

use std::time::Instant;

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
    let budget = arg(7, 0.0) as usize;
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
        .adaptive_halving(true)
        .solver(solver);
    let mut be = BackwardEuler::new(options);
    println!(
        "cloth {n}x{n} ({} particles, {} unknowns), k = 1e6 N/m, h = 1/30 s, relative residual {rtol:e}, \
         projected Newton {projected_newton}, solver {solver:?}",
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
}
