//! The scenes of the Newton counts (issue 10): a strongly damped chain and damped hanging
//! cloths, built from the scene library and shared by `examples/newton_counts` and the tests (`#[path]`).

use stiff::force::{DampingJacobian, HookeanSpring, HookeanSprings};
use stiff::prelude::*;
use stiff::scene::library::{hanging_cloth, stiff_chain, ChainOptions, ClothOptions};
use stiff::scene::ForceSpec;
use stiff::scene::SceneFile;

/// Rebuilds force 0 of `sys` (the scene's spring set) with the damping Jacobian `mode`.
pub fn with_damping_jacobian(sys: &mut ParticleSystem<3>, scene: &SceneFile, mode: DampingJacobian) {
    let ForceSpec::Springs(spec) = &scene.forces[0] else { panic!("force 0 is not a spring set") };
    let x = sys.positions().to_vec();
    let springs: Vec<HookeanSpring> = spec
        .springs
        .iter()
        .map(|s| {
            let d: f64 = (0..3).map(|r| (x[s.i][r] - x[s.j][r]).powi(2)).sum::<f64>().sqrt();
            HookeanSpring {
                i: s.i,
                j: s.j,
                stiffness: s.stiffness,
                rest_length: s.rest_length.unwrap_or(d),
                damping: s.damping,
            }
        })
        .collect();
    sys.forces_mut()[0] = Box::new(HookeanSprings::from_springs(springs).with_damping_jacobian(mode));
}

/// The damped chain: 100 particles of 0.01 kg (the first pinned), 1 m, springs of k = 1e5 N/m
/// with along-spring damping k_d = 100 N·s/m, released horizontally under gravity.
pub fn damped_chain(mode: Option<DampingJacobian>) -> ParticleSystem<3> {
    let scene = stiff_chain(&ChainOptions::default().stiffness(1e5).damping(100.0));
    let (mut sys, _) = scene.build::<3>().unwrap();
    if let Some(mode) = mode {
        with_damping_jacobian(&mut sys, &scene, mode);
    }
    sys.set_energy_tracking(false);
    sys
}

/// The damped n×n hanging cloth: 1 m, 1 kg, pinned at two corners, structural and shear
/// springs of k (N/m), bend springs of k/100, every spring damped with k_d = 1e-3 s × its
/// stiffness, gravity and light drag (0.1 kg/s in total).
pub fn damped_cloth(n: usize, k: f64, mode: Option<DampingJacobian>) -> ParticleSystem<3> {
    cloth(n, k, 1e-3, mode)
}

/// The n×n hanging cloth of [`damped_cloth`] with k_d = `damping_time` × each spring's stiffness
/// (0: undamped).
pub fn cloth(n: usize, k: f64, damping_time: f64, mode: Option<DampingJacobian>) -> ParticleSystem<3> {
    let opts = ClothOptions::default().n(n).stiffness(k).bend_stiffness(Some(0.01 * k));
    let mut scene = hanging_cloth(&opts);
    let ForceSpec::Springs(spec) = &mut scene.forces[0] else { panic!("force 0 is not a spring set") };
    for s in &mut spec.springs {
        s.damping = damping_time * s.stiffness;
    }
    let (mut sys, _) = scene.build::<3>().unwrap();
    if let Some(mode) = mode {
        with_damping_jacobian(&mut sys, &scene, mode);
    }
    sys.set_energy_tracking(false);
    sys
}
