//! Newton's work per step on the scenes of issue 10, for each damper-Jacobian treatment:
//! iterations, factorizations and GMRES iterations per step, step halvings, wall time.
//!
//! ```text
//! cargo run --release --example newton_counts -- [chain|cloth16|cloth32|all] [modes=default,gmres]
//! cargo run --release --example newton_counts -- guard
//! cargo run --release --example newton_counts -- accuracy
//! cargo run --release --example newton_counts -- spectrum [modes=default,default-mixed-full]
//! ```
//! With `NEWTON_TRACE=1` every step's iterations, backtracks, halvings and residual history are
//! printed; `NEWTON_DAMPING_TIME=0` runs the cloths undamped (k_d = that time × k).
//! `guard` runs linearized backward Euler (one Newton step, checked) for 1 s at h = 1/30 on the
//! undamped 32×32 cloth (k = 1e4) and on a 16×16 cloth with k = 1e12, and prints its halvings,
//! the energy balance change K + U + dissipated − W over the run and the largest position
//! difference from fully converged backward Euler.
//! Scenes (built from the scene library, see `scenes.rs`): the damped chain (100 particles of
//! 0.01 kg, k = 1e5 N/m, k_d = 100 N·s/m) at h = 0.1, 1/30 and 0.01 s; the damped 16×16 and
//! 32×32 hanging cloths (k = 1e4 N/m structural and shear, 1e2 bend, k_d = 1e-3 s·k) at
//! h = 1/30 s; each over 1 s of simulation, fully converged backward Euler with the default
//! `NewtonOptions`. Modes: `default` = the springs as the scene library builds them (the
//! default `DampingJacobian`, `Frozen` since session 6), `sym` = `DampingJacobian::Symmetric` (Cholesky, linear
//! convergence), `lu` = `DampingJacobian::Full` with `LinearSolverChoice::Lu`, `gmres` =
//! `DampingJacobian::Full` with the default `LinearSolverChoice::Direct` (GMRES on the exact
//! matrix, preconditioned by the Cholesky factor of its symmetric part), `extrap` = `gmres` with
//! `Predictor::LINEAR` (Newton starts from v₀ + h·ā, the last step's mean acceleration),
//! `extrap-half` = the same with θ = ½; `proj` = `gmres` with `NewtonOptions::projected_newton`
//! (definite directions searched on Φ while far from the root, exact Newton after a full step
//! that halves the residual), `exact` = `gmres` with it off, `proj-extrap` = `proj` with
//! `Predictor::LINEAR`; `tr` = `gmres` with `NewtonOptions::trust_region` (Steihaug–Toint CG
//! on the exact matrix in a region in the projected matrix's norm; a non-symmetric damped scene
//! keeps the line search, so `tr` changes only undamped runs), `tr-extrap` = `tr` with
//! `Predictor::LINEAR`, `sym-tr` = `sym` with the trust region (symmetric, so it applies);
//! `frozen` = `DampingJacobian::Frozen` (the dampers' direction frozen at x_n for the step:
//! exact, symmetric Jacobian, Cholesky/LDLᵀ, line search on the exact incremental potential;
//! the default since session 6, so `frozen` and `default` print the same counts);
//! `default-tr`, `default-extrap`, `default-tr-extrap` and `default-proj` = `default` (the
//! frozen dampers) with the trust region, `Predictor::LINEAR`, both, or
//! `NewtonOptions::projected_newton` (`proj` with the frozen dampers instead of `Full`).
//! Suffixes: `-mixed` turns `NewtonOptions::linearized_tension` (mixed Newton) on, `-primal`
//! off, `-full` turns the line search off, `-stall` sets `stall_limit` to 12 (`-stallN` to N)
//! (e.g. `default-mixed-full`).
//! Each row also splits the wall time into assembly, factorization and linear solves (GMRES
//! included), and counts the LU fallbacks of GMRES.
//! `accuracy` prints the largest particle position difference after 1 s between frozen and
//! exact-direction (`Full`) backward Euler at each h, and of each against a converged reference
//! (BDF2 with `Full` at h = 1e-3 s; chain only, the cloths' reference is not cheap).
//! `spectrum` runs the damped 32×32 cloth for 30 steps at h = 1/30 in each mode and prints, per
//! step, the iterations, halvings and the spectrum of the last system matrix A divided by the
//! particle mass (smallest eigenvalues, how many are negative / below 0.1 / below 1, the largest;
//! see `spectrum.rs`), then the slow steps' smallest eigenvalue against the other steps'.

mod scenes;
mod spectrum;

use std::time::Instant;

use stiff::force::DampingJacobian;
use stiff::integrator::implicit::{LinearSolverChoice, Predictor};
use stiff::prelude::*;

fn run(name: &str, mut sys: ParticleSystem<3>, h: f64, t_end: f64, options: NewtonOptions, predictor: Predictor) {
    let mut be = BackwardEuler::new(options).with_predictor(predictor);
    let steps = (t_end / h).round() as usize;
    let mut total = StepStats::default();
    let start = Instant::now();
    for s in 0..steps {
        match sys.step(&mut be, h) {
            Ok(st) => {
                if std::env::var_os("NEWTON_TRACE").is_some() {
                    println!(
                        "  step {s:3}: {:3} it, {:4} backtracks, {} halvings, residuals {:?}",
                        st.newton_iterations,
                        st.line_search_backtracks,
                        st.step_halvings,
                        st.residuals.as_slice().iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>()
                    );
                }
                total.accumulate(&st)
            }
            Err(e) => {
                println!("{name:24} h = {h:.4}: step {s} failed: {e}");
                return;
            }
        }
    }
    let per = |c: usize| c as f64 / steps as f64;
    println!(
        "{name:24} h = {h:.4}: {:6.2} it/step, {:6.2} fact/step, {:6.1} gmres it/step, {:2} lu fallbacks, \
         {:3} halvings, {:4} backtracks, {:7.3} s (assembly {:.2}, factor {:.2}, solve {:.2}), {}",
        per(total.newton_iterations),
        per(total.factorizations),
        per(total.krylov_iterations),
        total.krylov_fallbacks,
        total.step_halvings,
        total.line_search_backtracks,
        start.elapsed().as_secs_f64(),
        total.time_assembly.as_secs_f64(),
        total.time_factorization.as_secs_f64(),
        total.time_solve.as_secs_f64(),
        total.linear_solver.map_or("-".to_string(), |k| k.to_string()),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().map(String::as_str).unwrap_or("all");
    if which == "guard" {
        guard();
        return;
    }
    if which == "accuracy" {
        accuracy();
        return;
    }
    if which == "spectrum" {
        spectrum::spectrum(args.get(1).map(String::as_str).unwrap_or("default,default-mixed-full"));
        return;
    }
    let modes = args.get(1).map(String::as_str).unwrap_or("default,gmres");
    for name in modes.split(',') {
        let Mode { jacobian, options, predictor } = parse_mode(name);
        if which == "all" || which == "chain" {
            for h in [0.1, 1.0 / 30.0, 0.01] {
                run(&format!("chain {name}"), scenes::damped_chain(jacobian), h, 1.0, options, predictor);
            }
        }
        for n in [16, 32] {
            if which == "all" || which == format!("cloth{n}") {
                let sys = match std::env::var("NEWTON_DAMPING_TIME").ok().and_then(|d| d.parse().ok()) {
                    Some(damping_time) => scenes::cloth(n, 1e4, damping_time, jacobian),
                    None => scenes::damped_cloth(n, 1e4, jacobian),
                };
                run(&format!("cloth {n}x{n} {name}"), sys, 1.0 / 30.0, 1.0, options, predictor);
            }
        }
    }
}

/// A mode of the table: the springs' damper Jacobian (`None`: as the scene library builds them),
/// the Newton options and the predictor.
pub struct Mode {
    pub jacobian: Option<DampingJacobian>,
    pub options: NewtonOptions,
    pub predictor: Predictor,
}

/// Parses a mode name (see the module doc); exits with status 2 on an unknown one.
pub fn parse_mode(name: &str) -> Mode {
    // Suffixes: `-mixed` turns NewtonOptions::linearized_tension (mixed Newton) on,
    // `-primal` off (the default), `-stall` sets NewtonOptions::stall_limit to 12 (default 0: off), `-full` turns
    // NewtonOptions::line_search off (full Newton steps).
    let defaults = NewtonOptions::default();
    let (mut mode, mut mixed, mut stall) = (name, defaults.linearized_tension, defaults.stall_limit);
    let mut line_search = defaults.line_search;
    loop {
        if let Some(base) = mode.strip_suffix("-primal") {
            (mode, mixed) = (base, false);
        } else if let Some(base) = mode.strip_suffix("-mixed") {
            (mode, mixed) = (base, true);
        } else if let Some(base) = mode.strip_suffix("-full") {
            (mode, line_search) = (base, false);
        } else if let Some(base) = mode.strip_suffix("-stall") {
            (mode, stall) = (base, 12);
        } else if let Some((base, n)) = mode.rsplit_once("-stall").and_then(|(b, n)| Some((b, n.parse().ok()?))) {
            (mode, stall) = (base, n);
        } else {
            break;
        }
    }
    let default = NewtonOptions::default().projected_newton;
    let (jacobian, solver, predictor, projected, trust) = match mode {
        "default" => (None, LinearSolverChoice::Direct, Predictor::Start, default, false),
        "sym" => (Some(DampingJacobian::Symmetric), LinearSolverChoice::Direct, Predictor::Start, default, false),
        "lu" => (Some(DampingJacobian::Full), LinearSolverChoice::Lu, Predictor::Start, default, false),
        "gmres" => (Some(DampingJacobian::Full), LinearSolverChoice::Direct, Predictor::Start, default, false),
        "frozen" => (Some(DampingJacobian::Frozen), LinearSolverChoice::Direct, Predictor::Start, default, false),
        "exact" => (Some(DampingJacobian::Full), LinearSolverChoice::Direct, Predictor::Start, false, false),
        "proj" => (Some(DampingJacobian::Full), LinearSolverChoice::Direct, Predictor::Start, true, false),
        "proj-extrap" => (Some(DampingJacobian::Full), LinearSolverChoice::Direct, Predictor::LINEAR, true, false),
        "extrap" => (Some(DampingJacobian::Full), LinearSolverChoice::Direct, Predictor::LINEAR, default, false),
        "extrap-half" => (
            Some(DampingJacobian::Full),
            LinearSolverChoice::Direct,
            Predictor::Extrapolate { theta: 0.5 },
            default,
            false,
        ),
        "tr" => (Some(DampingJacobian::Full), LinearSolverChoice::Direct, Predictor::Start, default, true),
        "tr-extrap" => (Some(DampingJacobian::Full), LinearSolverChoice::Direct, Predictor::LINEAR, default, true),
        "sym-tr" => (Some(DampingJacobian::Symmetric), LinearSolverChoice::Direct, Predictor::Start, default, true),
        // The default (frozen) dampers with the trust region and/or the extrapolating predictor.
        "default-tr" => (None, LinearSolverChoice::Direct, Predictor::Start, default, true),
        "default-extrap" => (None, LinearSolverChoice::Direct, Predictor::LINEAR, default, false),
        "default-tr-extrap" => (None, LinearSolverChoice::Direct, Predictor::LINEAR, default, true),
        // The default (frozen) dampers with projected Newton.
        "default-proj" => (None, LinearSolverChoice::Direct, Predictor::Start, true, false),
        other => {
            eprintln!("unknown mode '{other}' (default, sym, lu, gmres, frozen, exact, proj, proj-extrap, extrap, extrap-half, tr, tr-extrap, sym-tr, default-tr, default-extrap, default-tr-extrap, default-proj)");
            std::process::exit(2);
        }
    };
    let options = NewtonOptions::default()
        .linear_solver(solver)
        .projected_newton(projected)
        .trust_region(trust)
        .linearized_tension(mixed)
        .stall_limit(stall)
        .line_search(line_search);
    Mode { jacobian, options, predictor }
}

/// Linearized backward Euler with its step check, against fully converged backward Euler:
/// the undamped 32×32 cloth (k = 1e4) and the 16×16 cloth with k = 1e12, 1 s at h = 1/30.
fn guard() {
    let h = 1.0 / 30.0;
    type Build = fn() -> ParticleSystem<3>;
    let cases: [(&str, Build); 2] = [
        ("cloth 32x32 k=1e4 undamped", || scenes::cloth(32, 1e4, 0.0, None)),
        ("cloth 16x16 k=1e12", || {
            let mut sys = Cloth::new(16).stiffness(1e12).bend_stiffness(1e10).build().expect("cloth");
            sys.set_energy_tracking(true);
            sys
        }),
    ];
    for (name, build) in cases {
        let mut reference = build();
        let mut be = BackwardEuler::default();
        let mut sys = build();
        sys.set_energy_tracking(true);
        reference.set_energy_tracking(false);
        let e0 = sys.energy().balance();
        let mut lbe = LinearizedBackwardEuler::default();
        let mut total = StepStats::default();
        let mut failure = None;
        let start = Instant::now();
        for s in 0..30 {
            match sys.step(&mut lbe, h) {
                Ok(st) => total.accumulate(&st),
                Err(e) => {
                    failure = Some(format!("step {s}: {e}"));
                    break;
                }
            }
        }
        let wall = start.elapsed().as_secs_f64();
        let mut ref_ok = true;
        for _ in 0..30 {
            if reference.step(&mut be, h).is_err() {
                ref_ok = false;
                break;
            }
        }
        let diff = sys
            .positions()
            .iter()
            .zip(reference.positions())
            .map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        let rise = sys.energy().balance() - e0;
        println!(
            "{name:28} linearized-backward-euler h = 1/30: {} steps, {} halvings, {} Newton iterations, \
             balance change {rise:+.3e} J, max |x − x_BE| = {diff:.3e} m{} ({wall:.3} s){}",
            total.steps,
            total.step_halvings,
            total.newton_iterations,
            if ref_ok { "" } else { " (BE reference failed)" },
            failure.map_or(String::new(), |f| format!(", {f}")),
        );
    }
}

/// Largest particle position difference between two systems.
fn max_difference(a: &ParticleSystem<3>, b: &ParticleSystem<3>) -> f64 {
    a.positions()
        .iter()
        .zip(b.positions())
        .map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
}

/// Runs `sys` for `t_end` with `scheme` at fixed `h`; false when a step failed.
fn advance(sys: &mut ParticleSystem<3>, scheme: &mut dyn Integrator<3>, h: f64, t_end: f64) -> bool {
    let steps = (t_end / h).round() as usize;
    (0..steps).all(|_| sys.step(scheme, h).is_ok())
}

/// The accuracy cost of the frozen dashpot: frozen against exact-direction backward Euler after
/// 1 s at each h (and, on the chain, both against a converged BDF2 reference).
fn accuracy() {
    let mut reference = scenes::damped_chain(Some(DampingJacobian::Full));
    let ok = advance(&mut reference, &mut Bdf2::default(), 1e-3, 1.0);
    println!("chain reference: BDF2 (Full) at h = 1e-3{}", if ok { "" } else { " FAILED" });
    type Build = fn(DampingJacobian) -> ParticleSystem<3>;
    let cases: [(&str, Build, &[f64]); 3] = [
        ("chain", |m| scenes::damped_chain(Some(m)), &[0.1, 1.0 / 30.0, 0.01]),
        ("cloth 16x16", |m| scenes::damped_cloth(16, 1e4, Some(m)), &[1.0 / 30.0, 0.01]),
        ("cloth 32x32", |m| scenes::damped_cloth(32, 1e4, Some(m)), &[1.0 / 30.0]),
    ];
    for (name, build, hs) in cases {
        for &h in hs {
            let mut frozen = build(DampingJacobian::Frozen);
            let mut full = build(DampingJacobian::Full);
            let ok_frozen = advance(&mut frozen, &mut BackwardEuler::default(), h, 1.0);
            let ok_full = advance(&mut full, &mut BackwardEuler::default(), h, 1.0);
            let against = if name == "chain" {
                format!(
                    ", frozen − reference {:.3e} m, full − reference {:.3e} m",
                    max_difference(&frozen, &reference),
                    max_difference(&full, &reference)
                )
            } else {
                String::new()
            };
            println!(
                "{name:12} backward-euler h = {h:.4}: max |x_frozen − x_full| after 1 s = {:.3e} m{against}{}",
                max_difference(&frozen, &full),
                if ok_frozen && ok_full { "" } else { " (a run failed)" }
            );
        }
    }
}
