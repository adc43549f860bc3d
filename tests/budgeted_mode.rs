//! The budgeted quasi-Newton mode of backward Euler and BDF2 (issue 10, item 3):
//! `NewtonOptions::solver = NonlinearSolverKind::QuasiNewton`. With a budget it cannot reach,
//! a step returns the iterate it reached and reports the residual; with a budget large enough
//! it reaches Newton's step; every step is checked by the energy guard, and a refused step
//! leaves the state as it was. Oracles in docs/oracles.md ("The budgeted mode").

mod common;

use common::watched::Watched;
use stiff::bench::{suite_cases, Suite};
use stiff::integrator::implicit::{InitialHessian, QuasiNewtonSettings};
use stiff::prelude::*;
use stiff::scene::library::{hanging_cloth, ClothOptions};

const H: f64 = 1.0 / 30.0;

fn cloth(n: usize, k: f64, damping: f64) -> ParticleSystem<3> {
    let opts = ClothOptions::default().n(n).stiffness(k).bend_stiffness(Some(0.01 * k)).damping(damping);
    hanging_cloth(&opts).build::<3>().unwrap().0
}

fn budgeted(budget: usize) -> NewtonOptions {
    NewtonOptions::default().solver(NonlinearSolverKind::quasi_newton(budget))
}

/// Tight tolerances: 1e-10 m/s absolute, none relative.
fn tight(o: NewtonOptions) -> NewtonOptions {
    o.residual_rtol(0.0).residual_atol(1e-10).max_iterations(60)
}

fn step_all<I: Integrator<3>>(sys: &mut ParticleSystem<3>, scheme: &mut I, steps: usize) -> StepStats {
    let mut total = StepStats::default();
    for s in 0..steps {
        let stats = sys.step(scheme, H).unwrap_or_else(|e| panic!("step {s}: {e}"));
        total.accumulate(&stats);
    }
    total
}

fn max_difference(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x - y).abs())).fold(0.0, f64::max)
}

#[test]
fn with_a_large_budget_backward_euler_and_bdf2_reach_newtons_steps() {
    // Undamped springs with drag (a Rayleigh damper independent of x), and damped springs
    // (k_d = 10 N·s/m), whose dampers the schemes freeze along d̂(x̄) for the step
    // (`DampingJacobian::Frozen`): R is then independent of x too, the incremental potential's
    // gradient is g, and the two solvers share their residual test.
    for damping in [0.0, 10.0] {
        for bdf2 in [false, true] {
            let steps = 6;
            let run = |options: NewtonOptions| {
                let mut sys = cloth(6, 1e3, damping);
                let stats = if bdf2 {
                    step_all(&mut sys, &mut Bdf2::new(options), steps)
                } else {
                    step_all(&mut sys, &mut BackwardEuler::new(options), steps)
                };
                (sys.positions().to_vec(), sys.velocities().to_vec(), stats)
            };
            let (xn, vn, sn) = run(tight(NewtonOptions::default()));
            let (xq, vq, sq) = run(tight(budgeted(2000)));
            eprintln!("damping {damping} bdf2 {bdf2}: newton {sn}\n qn {sq}, residual {:e}", sq.residual);
            assert!(sq.converged(), "{sq}");
            assert_eq!(sq.step_halvings, 0, "{sq}");
            assert!(sq.residual <= 1e-10, "{sq}");
            let (dx, dv) = (max_difference(&xn, &xq), max_difference(&vn, &vq));
            eprintln!("  dx {dx:e} dv {dv:e}");
            assert!(dx <= 1e-9 && dv <= 1e-8, "damping {damping}, BDF2 {bdf2}: |Δx| {dx:e} m, |Δv| {dv:e} m/s");
        }
    }
}

#[test]
fn a_small_budget_reports_the_residual_it_reached() {
    let mut sys = cloth(8, 1e4, 0.0);
    let mut be = BackwardEuler::new(budgeted(2).residual_rtol(1e-12));
    let stats = sys.step(&mut be, H).unwrap();
    eprintln!("{stats} residuals {:?}", stats.residuals.as_slice());
    assert!(!stats.converged());
    assert_eq!(stats.unconverged_solves, 1);
    assert_eq!(stats.newton_iterations, 2);
    assert_eq!(stats.residuals.len(), 3);
    assert_eq!(Some(stats.residual), stats.residuals.last());
    let r0 = stats.residuals.as_slice()[0];
    assert_eq!(stats.residual_tolerance, 1e-9 + 1e-12 * r0);
    assert!(stats.residual > stats.residual_tolerance);
    // One factorization of the constant matrix, kept for the next step.
    assert_eq!(stats.factorizations, 1);
    let next = sys.step(&mut be, H).unwrap();
    assert_eq!((next.factorizations, next.factorization_reuses), (0, 1), "{next}");
}

fn stiff_cloth() -> ParticleSystem<3> {
    Cloth::new(16).stiffness(1e12).bend_stiffness(1e10).build().unwrap()
}

#[test]
fn the_guard_refuses_a_budgeted_step_that_creates_energy_and_leaves_the_state_unchanged() {
    for bdf2 in [false, true] {
        let options = budgeted(3).adaptive_halving(false);
        let mut sys = stiff_cloth();
        let mut failure = None;
        let mut be = Watched::new(BackwardEuler::new(options));
        let mut bdf = Watched::bdf2(Bdf2::new(options));
        for s in 0..30 {
            let (x, v, t) = (sys.positions().to_vec(), sys.velocities().to_vec(), sys.time());
            let result = if bdf2 { sys.step(&mut bdf, H) } else { sys.step(&mut be, H) };
            if let Err(e) = result {
                assert_eq!((sys.positions(), sys.velocities(), sys.time()), (&x[..], &v[..], t), "{e}");
                failure = Some((s, e));
                break;
            }
        }
        let (s, e) = failure.expect("the guard refuses a step of the k = 1e12 cloth");
        eprintln!("bdf2 {bdf2}: step {s}: {e}");
        assert!(matches!(e, StepError::EnergyRise { .. }), "{e}");
        assert_eq!(if bdf2 { bdf.energy_rises } else { be.energy_rises }, 1);
    }
}

/// Builds a scene.
type Build = Box<dyn Fn() -> ParticleSystem<3>>;

#[test]
fn no_budgeted_run_ends_with_its_energy_risen_beyond_the_tolerance() {
    // The quick suite's cloths and chains and the k = 1e12 cloth, budget 10, h = 1/30, 1 s (or
    // the case's horizon), backward Euler and BDF2: every accepted sub-step stays within the
    // guard's tolerance (measured by `Watched`, asserted below), and a run that cannot stops typed.
    let mut scenes: Vec<(String, Build, f64)> = Vec::new();
    for case in suite_cases(Suite::Quick) {
        if !(case.name.contains("cloth") || case.name.contains("chain")) || case.scene.build().is_err() {
            continue;
        }
        let t_end = case.horizon.min(1.0);
        let scene = case.scene.clone();
        scenes.push((case.name.clone(), Box::new(move || scene.build().expect("built once")), t_end));
    }
    assert!(scenes.len() >= 3, "the quick suite lost its cloths and chains");
    scenes.push(("cloth 16x16 k=1e12".into(), Box::new(stiff_cloth), 1.0));
    for (name, build, t_end) in &scenes {
        for bdf2 in [false, true] {
            let mut sys = build();
            let options = budgeted(10);
            let (mut be, mut bdf) = (Watched::new(BackwardEuler::new(options)), Watched::bdf2(Bdf2::new(options)));
            let mut total = StepStats::default();
            let mut failure = None;
            for _ in 0..(t_end / H).round() as usize {
                let result = if bdf2 { sys.step(&mut bdf, H) } else { sys.step(&mut be, H) };
                match result {
                    Ok(s) => total.accumulate(&s),
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                }
            }
            let accepted = if bdf2 { &bdf.accepted } else { &be.accepted };
            for m in accepted {
                assert!(
                    m.rise() <= m.allowed(),
                    "{name}: an accepted budgeted step rose by {:.3e} J > {:.3e} J",
                    m.rise(),
                    m.allowed()
                );
            }
            let worst = if bdf2 { bdf.worst_ratio() } else { be.worst_ratio() };
            eprintln!("{name} bdf2={bdf2}: {total}; worst rise/allowed {worst:.2}; failure: {failure:?}");
            if let Some(e) = failure {
                assert!(
                    matches!(&e, StepError::HalvingLimit { last, .. } if matches!(**last, StepError::EnergyRise { .. } | StepError::NewtonNotConverged { .. })),
                    "{name}: {e}"
                );
            }
        }
    }
}

#[test]
fn the_initial_hessian_at_each_solve_start_refactors_every_step() {
    let settings = QuasiNewtonSettings::default().max_iterations(5).initial_hessian(InitialHessian::SolveStart);
    let mut sys = cloth(8, 1e4, 0.0);
    let mut be = BackwardEuler::new(NewtonOptions::default().solver(NonlinearSolverKind::QuasiNewton(settings)));
    let stats = step_all(&mut sys, &mut be, 3);
    eprintln!("{stats}");
    assert_eq!(stats.factorizations, 3 + stats.step_halvings * 2, "{stats}");
}

#[test]
fn the_constant_matrix_is_factorized_through_its_scalar_laplacian() {
    // Liu's A₀ = M + h²·Σ k·(A_i A_iᵀ ⊗ I) is L ⊗ I₃ over the free DOFs: the solver factorizes
    // L, one row per free particle, not A₀ (linsolve::KroneckerSolver).
    let mut sys = cloth(8, 1e4, 0.5);
    let free = sys.model().dofs().n_coupled();
    let mut be = BackwardEuler::new(budgeted(5));
    sys.step(&mut be, H).unwrap();
    let direct = be.newton().direct_solver();
    assert_eq!(direct.dim(), free, "A₀ was factorized whole ({} rows)", direct.dim());
    // Newton's own matrix (stretched springs, anisotropic) is factorized whole.
    let mut newton = BackwardEuler::new(NewtonOptions::default());
    sys.step(&mut newton, H).unwrap();
    assert_eq!(newton.newton().direct_solver().dim(), 3 * free);
}

#[test]
fn a_halved_budgeted_step_factorizes_the_half_step_once_and_the_full_step_never_again() {
    // The 81×81 cloth's k = 1e6 at 24×24: the guard halves some frames of budget 10. The two
    // latest factorizations are kept (A₀(h) and A₀(h/2)), and the second half step (t_end − t,
    // h/2 up to the last bit) reuses A₀(h/2): a frame halved once factorizes A₀(h/2) at most
    // once, and the frame after it reuses A₀(h).
    let mut sys = Cloth::new(24).stiffness(1e6).bend_stiffness(1e6).build().unwrap();
    // Extensions off: the subject is the halving (a refused step continued instead never halves).
    let mut be = BackwardEuler::new(budgeted(10).adaptive_halving(true).budget_extensions(0));
    let mut checked = 0;
    let mut previous_halvings = 0;
    for frame in 0..30 {
        let s = sys.step(&mut be, H).unwrap();
        eprintln!("frame {frame}: {s}");
        if s.step_halvings == 1 {
            assert!(s.factorizations <= 1, "frame {frame}: {s}");
        }
        if previous_halvings == 1 && s.step_halvings == 0 {
            assert_eq!(s.factorizations, 0, "frame {frame} after a frame halved once refactorized A₀(h): {s}");
            checked += 1;
        }
        previous_halvings = s.step_halvings;
    }
    assert!(checked > 0, "no frame halved once was followed by a whole one: the test lost its subject");
}

#[test]
fn a_refused_budgeted_step_continues_as_one_solve_with_twice_the_budget() {
    // The 24×24 k = 1e6 cloth of the test above: with budget 10 the guard refuses some frames.
    // With one extension (the default) such a frame continues L-BFGS for 10 more iterations
    // from where it stopped — no halving, no factorization of A₀(h/2) — and its end is the
    // step of a solver with budget 20 from the same state, bit for bit.
    let build = || Cloth::new(24).stiffness(1e6).bend_stiffness(1e6).build().unwrap();
    let mut sys = build();
    let mut be = BackwardEuler::new(budgeted(10).adaptive_halving(true));
    let mut extended = None;
    for frame in 0..30 {
        let s = sys.step(&mut be, H).unwrap();
        if s.budget_extensions == 1 {
            assert_eq!((s.step_halvings, s.factorizations, s.newton_iterations), (0, 0, 20), "frame {frame}: {s}");
            extended = Some(frame);
            break;
        }
        assert_eq!(s.budget_extensions, 0, "frame {frame}: {s}");
    }
    let frame = extended.expect("no frame was refused at budget 10: the test lost its subject");
    let mut replay = build();
    let mut be = BackwardEuler::new(budgeted(10).adaptive_halving(true));
    for _ in 0..frame {
        replay.step(&mut be, H).unwrap();
    }
    let mut twice = BackwardEuler::new(budgeted(20).adaptive_halving(true).budget_extensions(0));
    let s = replay.step(&mut twice, H).unwrap();
    assert_eq!((s.budget_extensions, s.step_halvings, s.newton_iterations), (0, 0, 20), "{s}");
    assert_eq!(replay.positions(), sys.positions(), "frame {frame}");
    assert_eq!(replay.velocities(), sys.velocities(), "frame {frame}");
}

#[test]
fn budgeted_bdf2_retries_a_refused_step_as_backward_euler_before_halving() {
    // The quick suite's damped 8×8 k = 1e6 cloth, budget 10, 30 steps: BDF2's residual does real
    // work that the guard refuses (177 halvings in 30 steps when refusals were halved). A refused
    // BDF2 step (after its extension) is retried as backward Euler at the same h — what BDF2
    // starts with — whose numerical dissipation absorbs that work: the run needs almost no
    // halvings. The rebuilt-balance check of `Watched` sees each retried step as a backward-Euler
    // start (x₊ = x_n + h·v₊, asserted there) and its work within the tolerance.
    let case = stiff::bench::find_case("cloth-8-k1e6").expect("quick-suite case");
    let mut sys = case.scene.build().unwrap();
    let mut bdf = Watched::bdf2(Bdf2::new(budgeted(10)));
    let stats = step_all(&mut sys, &mut bdf, 30);
    eprintln!("{stats}");
    assert!(stats.budget_restarts > 0, "no step was retried: the test lost its subject ({stats})");
    assert!(stats.step_halvings <= 10, "{stats}");
    // Only the refusals left after the extension and the retry reach the driver, which halves.
    assert_eq!(bdf.energy_rises, stats.step_halvings, "{stats}");
    for m in &bdf.accepted {
        assert!(m.rise() <= m.allowed(), "{:.3e} > {:.3e}", m.rise(), m.allowed());
    }
    // Backward Euler is never retried (it is its own start).
    let mut sys = case.scene.build().unwrap();
    let be = step_all(&mut sys, &mut BackwardEuler::new(budgeted(10)), 30);
    assert_eq!(be.budget_restarts, 0, "{be}");
}
