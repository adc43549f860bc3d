//! Steady-state stepping allocates nothing: force evaluation, Jacobian assembly and explicit
//! steps are counted through a global allocator that records every allocation on this thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use stiff::integrator::IntegratorKind;
use stiff::scene::library::{hanging_cloth, stiff_chain, ChainOptions, ClothOptions};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: delegates to the system allocator; the counter is a thread-local Cell.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

fn damped_cloth() -> stiff::system::ParticleSystem<3> {
    let opts = ClothOptions::default().n(8).damping(0.5);
    hanging_cloth(&opts).build::<3>().unwrap().0
}

#[test]
fn the_counter_sees_allocations() {
    // Guards the other tests against a counter that never counts.
    assert_eq!(allocations_during(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
}

#[test]
fn force_evaluation_and_assembly_do_not_allocate() {
    let mut sys = damped_cloth();
    let x = sys.state().positions_flat().to_vec();
    let v = vec![0.01; x.len()];
    let model = sys.model_mut();
    let mut f = vec![0.0; x.len()];
    let nnz = model.pattern().nnz();
    let (mut k, mut d) = (vec![0.0; nnz], vec![0.0; nnz]);
    // Warm-up sizes every internal buffer.
    model.eval_forces(0.0, &x, &v, &mut f);
    model.assemble_jacobians(0.0, &x, &v, &mut k, Some(&mut d), false);
    let n = allocations_during(|| {
        for _ in 0..10 {
            model.eval_forces(0.0, &x, &v, &mut f);
            model.assemble_jacobians(0.0, &x, &v, &mut k, Some(&mut d), true);
            model.assemble_system_matrix(0.0, (&x, &v), &mut k, (-1e-3, -3e-2), false);
        }
    });
    assert_eq!(n, 0, "force evaluation / assembly allocated {n} times");
}

#[test]
fn explicit_steps_do_not_allocate_in_steady_state() {
    // Energy tracking on (the ledger's fused evaluation handed to the next step, the rollback
    // buffers swapped) and off, on the damped cloth and on the conservative chain (whose
    // ledger evaluates nothing).
    let chain = || stiff_chain(&ChainOptions::default().n(30)).build::<3>().unwrap().0;
    for kind in IntegratorKind::ALL.iter().filter(|k| !k.is_implicit()) {
        for (scene, track) in [("cloth", true), ("cloth", false), ("chain", true)] {
            let mut sys = if scene == "cloth" { damped_cloth() } else { chain() };
            sys.set_energy_tracking(track);
            let mut integrator = kind.build::<3>();
            // The first two steps size the stage buffers, caches and the energy ledger's buffers.
            sys.step(integrator.as_mut(), 1e-5).unwrap();
            sys.step(integrator.as_mut(), 1e-5).unwrap();
            let n = allocations_during(|| {
                for _ in 0..20 {
                    sys.step(integrator.as_mut(), 1e-5).unwrap();
                }
            });
            assert_eq!(
                n, 0,
                "{kind} on the {scene}, energy tracking {track}: 20 steady-state steps allocated {n} times"
            );
        }
    }
}

#[test]
fn backward_euler_steps_with_line_searches_do_not_allocate() {
    // The damped 8×8 cloth at h = 1/30: Newton's full step is refused in several steps and the
    // line searches run (on Φ, then on ‖g‖); with argmin's search they cloned their Vec
    // parameters (266 allocations in these 10 steps). Two steps first size every buffer.
    // Exact-direction dampers (GMRES, a residual whose potential is approximate): with the
    // default frozen dashpot no line search runs here.
    use stiff::integrator::implicit::{BackwardEuler, NewtonOptions};
    let mut sys = damped_cloth();
    let mut be = BackwardEuler::new(NewtonOptions::default()).with_frozen_damping(false);
    let h = 1.0 / 30.0;
    for _ in 0..2 {
        sys.step(&mut be, h).unwrap();
    }
    let mut backtracks = 0;
    let n = allocations_during(|| {
        for _ in 0..10 {
            backtracks += sys.step(&mut be, h).unwrap().line_search_backtracks;
        }
    });
    assert!(backtracks > 0, "no line search ran: the case no longer tests it");
    assert_eq!(n, 0, "10 backward Euler steps with {backtracks} backtracks allocated {n} times");
}

#[test]
fn backward_euler_steps_with_the_trust_region_do_not_allocate() {
    // The undamped 8×8 cloth (symmetric, so the trust region applies): CG, rejected steps and
    // the second assembly work on the solver's own buffers. Two steps first size every buffer.
    use stiff::integrator::implicit::{BackwardEuler, NewtonOptions};
    let mut sys = stiff::scene::library::Cloth::new(8).stiffness(1e4).build().unwrap();
    sys.set_energy_tracking(false);
    let mut be = BackwardEuler::new(NewtonOptions::default().trust_region(true));
    let h = 1.0 / 30.0;
    for _ in 0..2 {
        sys.step(&mut be, h).unwrap();
    }
    let mut cg = 0;
    let n = allocations_during(|| {
        for _ in 0..10 {
            cg += sys.step(&mut be, h).unwrap().cg_iterations;
        }
    });
    assert!(cg > 0, "the trust region did not run: the case no longer tests it");
    assert_eq!(n, 0, "10 trust-region steps ({cg} CG iterations) allocated {n} times");
}

#[test]
fn steps_with_the_frozen_dashpot_do_not_allocate() {
    // Backward Euler and BDF2 freeze the dampers of `DampingJacobian::Frozen` springs at each
    // step's reference point: the directions' and the reference's buffers are sized by the
    // first steps, and nothing is allocated after.
    use stiff::force::{DampingJacobian, HookeanSprings};
    use stiff::integrator::implicit::{BackwardEuler, Bdf2, NewtonOptions};
    use stiff::integrator::Integrator;
    let schemes: [Box<dyn Integrator<3>>; 2] =
        [Box::new(BackwardEuler::new(NewtonOptions::default())), Box::new(Bdf2::new(NewtonOptions::default()))];
    for mut scheme in schemes {
        let mut sys = damped_cloth();
        let springs = sys.model().forces()[0]
            .as_ref()
            .properties()
            .velocity_dependent
            .then(|| frozen_copy(&sys))
            .expect("the cloth's springs are damped");
        sys.forces_mut()[0] = Box::new(springs);
        let h = 1.0 / 30.0;
        for _ in 0..3 {
            sys.step(scheme.as_mut(), h).unwrap();
        }
        let mut kinds = Vec::with_capacity(5);
        let n = allocations_during(|| {
            for _ in 0..5 {
                kinds.push(sys.step(scheme.as_mut(), h).unwrap().linear_solver);
            }
        });
        assert!(
            kinds.iter().all(|k| matches!(
                k,
                Some(stiff::linsolve::LinearSolverKind::Cholesky | stiff::linsolve::LinearSolverKind::Ldlt)
            )),
            "{kinds:?}"
        );
        assert_eq!(n, 0, "5 frozen-dashpot steps allocated {n} times");
    }

    /// The cloth's spring set (force 0) as `DampingJacobian::Frozen` springs.
    fn frozen_copy(sys: &stiff::system::ParticleSystem<3>) -> HookeanSprings {
        let opts = ClothOptions::default().n(8).damping(0.5);
        let scene = hanging_cloth(&opts);
        let stiff::scene::ForceSpec::Springs(spec) = &scene.forces[0] else { panic!("force 0 is not a spring set") };
        let x = sys.positions();
        let springs = spec
            .springs
            .iter()
            .map(|s| stiff::force::HookeanSpring {
                i: s.i,
                j: s.j,
                stiffness: s.stiffness,
                rest_length: s
                    .rest_length
                    .unwrap_or_else(|| (0..3).map(|r| (x[s.i][r] - x[s.j][r]).powi(2)).sum::<f64>().sqrt()),
                damping: s.damping,
            })
            .collect();
        HookeanSprings::from_springs(springs).with_damping_jacobian(DampingJacobian::Frozen)
    }
}

#[test]
fn budgeted_quasi_newton_steps_do_not_allocate() {
    // The budgeted mode of backward Euler and BDF2 on the damped 8×8 cloth: L-BFGS with the
    // constant matrix factorized in the first step, the energy guard on every step. Two steps
    // first size every buffer (and BDF2 leaves its backward-Euler start).
    use stiff::integrator::implicit::{BackwardEuler, Bdf2, NewtonOptions, NonlinearSolverKind};
    let options = NewtonOptions::default().solver(NonlinearSolverKind::quasi_newton(10));
    let schemes: [(&str, Box<dyn stiff::integrator::Integrator<3>>); 2] =
        [("backward Euler", Box::new(BackwardEuler::new(options))), ("BDF2", Box::new(Bdf2::new(options)))];
    let h = 1.0 / 30.0;
    for (name, mut scheme) in schemes {
        let mut sys = damped_cloth();
        for _ in 0..2 {
            sys.step(scheme.as_mut(), h).unwrap();
        }
        let mut iterations = 0;
        let n = allocations_during(|| {
            for _ in 0..10 {
                iterations += sys.step(scheme.as_mut(), h).unwrap().newton_iterations;
            }
        });
        assert!(iterations >= 10, "{name}: {iterations} iterations");
        assert_eq!(n, 0, "{name}: 10 budgeted steps ({iterations} iterations) allocated {n} times");
    }
}

#[test]
fn a_failed_step_does_not_allocate() {
    // The rollback restores from the buffer kept by the last step; no copy is made anew.
    let mut sys = damped_cloth();
    let mut integrator = IntegratorKind::SymplecticEuler.build::<3>();
    sys.step(integrator.as_mut(), 1e-5).unwrap();
    sys.step(integrator.as_mut(), 1e-5).unwrap();
    let before = sys.state().clone();
    let n = allocations_during(|| {
        // A step far past the stability limit overflows to a non-finite state.
        for _ in 0..3 {
            assert!(sys.step(integrator.as_mut(), 1e200).is_err());
        }
    });
    assert_eq!(n, 0, "failed steps allocated {n} times");
    assert!(sys.state() == &before);
}

#[cfg(feature = "rayon")]
#[test]
fn parallel_spring_forces_do_not_allocate() {
    // The 48×48 cloth has 13 346 springs: above the parallel threshold, so its springs are
    // evaluated on rayon's pool (the packed copy and its block plan are built once, then reused).
    let opts = ClothOptions::default().n(48).damping(0.5);
    let mut sys = hanging_cloth(&opts).build::<3>().unwrap().0;
    let mut integrator = IntegratorKind::SymplecticEuler.build::<3>();
    sys.step(integrator.as_mut(), 1e-6).unwrap();
    sys.step(integrator.as_mut(), 1e-6).unwrap();
    let n = allocations_during(|| {
        for _ in 0..10 {
            sys.step(integrator.as_mut(), 1e-6).unwrap();
        }
    });
    assert_eq!(n, 0, "steps with parallel spring forces allocated {n} times on the calling thread");
}
