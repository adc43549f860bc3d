//! `SceneProperties::variational` accepted every velocity-dependent force, although only a
//! Rayleigh damper (f_v = −∂R/∂v) keeps the implicit step an energy minimisation. A
//! velocity-dependent user force made the scene "variational". Forces now say whether their
//! Rayleigh function is complete (`Force::has_rayleigh_dissipation`).

use stiff::force::{DampingJacobian, HookeanSpring, HookeanSprings};
use stiff::force::{ForceProperties, UserForce};
use stiff::prelude::*;

fn base() -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    let a = sys.add_pinned([0.0; 3]).unwrap();
    let b = sys.add_particle([0.0, 0.0, -1.0], [0.1, 0.0, 0.0], 1.0).unwrap();
    let springs = HookeanSprings::from_springs(vec![HookeanSpring {
        i: a,
        j: b,
        stiffness: 100.0,
        rest_length: 0.9,
        damping: 1.0,
    }])
    .with_damping_jacobian(DampingJacobian::Symmetric);
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    sys.add_force(Box::new(Drag::new(0.1))).unwrap();
    sys
}

#[test]
fn only_rayleigh_dampers_keep_a_velocity_dependent_scene_variational() {
    let mut sys = base();
    assert!(sys.model().properties().variational, "gravity + damped springs + drag");

    // f = −c|v|²v is not −∂R/∂v of any R the force reports.
    let cubic = UserForce::<3>::new("cubic drag", |ctx, f| {
        for (fi, v) in f.iter_mut().zip(ctx.v) {
            let v2: f64 = v.iter().map(|c| c * c).sum();
            (0..3).for_each(|r| fi[r] -= v2 * v[r]);
        }
    })
    .with_properties(ForceProperties { velocity_dependent: true, symmetric_jacobian: true, ..Default::default() });
    sys.add_force(Box::new(cubic)).unwrap();
    let p = sys.model().properties();
    assert!(p.velocity_dependent && p.symmetric && !p.exact_jacobian);
    assert!(!p.variational);
}
