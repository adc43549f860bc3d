//! `Cloth::new(4).stiffness(1e-12).build()` failed with `StepLongerThanRun { dt: 5e4, t_end: 1 }`:
//! the scene library's default step is the largest 1-2-5 number below 1/ω̄, which for springs
//! this soft is longer than the run, and the scene file it writes then refuses it. The default
//! step of such a scene is now t_end/100, as for a scene without springs; every scene whose
//! 1/ω̄ fits in the run keeps its step.

use stiff::prelude::*;
use stiff::scene::library::{hanging_cloth, ClothOptions};

#[test]
fn a_very_soft_cloth_builds_with_a_hundredth_of_the_run_as_its_step() {
    let soft = ClothOptions::default().n(4).stiffness(1e-12).bend_stiffness(Some(1e-14));
    assert_eq!(hanging_cloth(&soft).run.dt, 0.01);
    let mut sys = Cloth::new(4).stiffness(1e-12).bend_stiffness(1e-14).build().unwrap();
    sys.step(&mut BackwardEuler::default(), 0.01).unwrap();
    // A stiff one keeps its step below 1/ω̄, not the fallback.
    let stiff = ClothOptions::default().n(4).stiffness(1e4);
    assert!(hanging_cloth(&stiff).run.dt < 1e-3);
}
