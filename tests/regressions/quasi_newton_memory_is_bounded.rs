//! The budgeted mode with `QuasiNewtonSettings::memory` = usize::MAX panicked ("attempt to
//! multiply with overflow" in `QuasiNewton::resize`): the ring of L-BFGS pairs is allocated
//! whole, n·memory values for s and for y, and any absurd memory would allocate without bound.
//! Root cause: the memory was used as given. It is now clamped to 1..=`MAX_MEMORY` (1024, far
//! above the 3–20 pairs L-BFGS uses), so a larger memory runs exactly as 1024.

use super::scenes::line_chain;
use stiff::integrator::implicit::QuasiNewtonSettings;
use stiff::nonlinear::MAX_MEMORY;
use stiff::prelude::*;

fn chain() -> ParticleSystem<2> {
    line_chain(1e4, 0.0, [0.0; 2])
}

/// Three budgeted backward-Euler steps with `memory`: the flat end state.
fn run(memory: usize) -> Vec<f64> {
    let settings = QuasiNewtonSettings::default().memory(memory).max_iterations(50);
    let mut be = BackwardEuler::new(NewtonOptions::default().solver(NonlinearSolverKind::QuasiNewton(settings)));
    let mut sys = chain();
    for _ in 0..3 {
        sys.step(&mut be, 1.0 / 30.0).unwrap();
    }
    sys.state().y().to_vec()
}

#[test]
fn an_absurd_memory_runs_as_the_largest_kept() {
    let capped = run(MAX_MEMORY);
    assert!(capped.iter().all(|c| c.is_finite()));
    assert_eq!(run(usize::MAX), capped);
    assert_eq!(run(1 << 40), capped);
}
