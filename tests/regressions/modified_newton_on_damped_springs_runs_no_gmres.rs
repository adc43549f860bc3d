//! Error-controlled BDF2, TR-BDF2 and ESDIRK3 were 4–9× slower on the damped 16×16 cloth than
//! before session 3 (BDF2 to 1e-4: 3.0 s against 0.47 s, with half the Newton iterations).
//! Root cause: once damped springs got their exact, non-symmetric Jacobian, every Newton
//! iteration of modified Newton rewrote A and ran GMRES on it, preconditioned by the held
//! factor of its symmetric part P — 2.7 ms per iteration against 0.2 ms for one triangular solve.
//! Modified Newton iterates with an approximate matrix anyway, so it now iterates with P
//! itself (simplified Newton, Hairer & Wanner, *Solving ODEs II*, §IV.8): no GMRES and no
//! assembly between refactorizations. Measured on `stiff scene cloth --n 16 --damping 1.25
//! --drag 0.01`, `stiff run --rtol 1e-4 --atol 1e-4`: BDF2 3.0 s → 0.46 s, ESDIRK3 3.3 s →
//! 0.64 s, TR-BDF2 1.6 s → 0.53 s (load ≈ 6).
//!
//! Oracle: counts only. With P-solves there are no GMRES iterations at all, the solves are
//! reported as the factorization of P (Cholesky: P is definite on this hanging cloth), matrix
//! assemblies are one per factorization, and factorizations stay far below the iterations.

use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::linsolve::LinearSolverKind;
use stiff::prelude::*;
use stiff::scene::library::{hanging_cloth, ClothOptions};

/// The damped 8×8 hanging cloth (k = 1e4 N/m, k_d = 1.25 N·s/m on every spring).
fn damped_cloth() -> ParticleSystem<3> {
    let scene = hanging_cloth(&ClothOptions::default().n(8).damping(1.25));
    let (mut sys, _) = scene.build::<3>().unwrap();
    sys.set_energy_tracking(false);
    sys
}

#[test]
fn error_controlled_implicit_schemes_iterate_with_the_symmetric_part() {
    for kind in [IntegratorKind::Bdf2, IntegratorKind::TrBdf2, IntegratorKind::Esdirk3] {
        let mut sys = damped_cloth();
        let o = AdaptiveOptions::with_tolerances(1e-4, 1e-4);
        let mut stepper = AdaptiveStepper::new(embedded_scheme(kind, &o), o).unwrap();
        stepper.run_until(&mut sys, 0.2, |_, _| {}).unwrap();
        let st = stepper.stats();
        let w = &st.work;
        eprintln!("{kind}: {} accepted, {w}", st.accepted);
        assert_eq!(w.krylov_iterations, 0, "{kind}: modified Newton ran GMRES: {w}");
        assert_eq!(w.linear_solver, Some(LinearSolverKind::Cholesky), "{kind}: {w}");
        assert!(
            w.factorizations * 10 <= w.newton_iterations,
            "{kind}: {} factorizations for {} Newton iterations",
            w.factorizations,
            w.newton_iterations
        );
        assert!(
            w.jacobian_assemblies <= w.factorizations + 1,
            "{kind}: {} assemblies for {} factorizations",
            w.jacobian_assemblies,
            w.factorizations
        );
    }
}
