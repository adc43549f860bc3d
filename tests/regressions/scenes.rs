//! Scenes shared by several regression modules.

use stiff::prelude::*;

/// A pinned particle at the origin and 5 free ones of 0.05 kg in a line along +x at the rest
/// length 0.1 m, all moving with `velocity`; springs of stiffness `k` (N/m) with along-spring
/// dampers `damping` (N·s/m); gravity of 9.81 m/s² along the last axis, downwards.
pub fn line_chain<const D: usize>(k: f64, damping: f64, velocity: [f64; D]) -> ParticleSystem<D> {
    let mut sys = ParticleSystem::<D>::new();
    sys.add_pinned([0.0; D]).unwrap();
    let mut springs = HookeanSprings::new();
    for i in 1..=5 {
        let mut x = [0.0; D];
        x[0] = 0.1 * i as f64;
        sys.add_particle(x, velocity, 0.05).unwrap();
        springs.add(HookeanSpring { i: i - 1, j: i, stiffness: k, rest_length: 0.1, damping });
    }
    sys.add_force(Box::new(springs)).unwrap();
    let mut g = [0.0; D];
    g[D - 1] = -9.81;
    sys.add_force(Box::new(Gravity::new(g))).unwrap();
    sys
}
