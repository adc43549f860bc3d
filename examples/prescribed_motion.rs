//! Prescribed (zeroth-order) motion driving springs.
//!
//! A kinematic particle runs the heart curve once per 4 s and drags a mass on a damped spring;
//! a second kinematic particle follows Catmull–Rom keyframes and drags another mass on a
//! zero-length spring. Prints both drivers and both masses every 0.25 s.
//!
//! Run: `cargo run --release --example prescribed_motion`

use std::sync::Arc;

use stiff::force::{ZeroLengthSpring, ZeroLengthSprings};
use stiff::motion::{check_derivative, CurvePath, Interpolation, Keyframes, HEART_PERIOD};
use stiff::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let heart = CurvePath::<2, _, _>::heart().with_rate(HEART_PERIOD / 4.0)?.with_scale(1.0 / 32.0)?;
    // The keyframe path: a square-ish loop with uneven timing.
    let keys = Keyframes::new(
        vec![0.0, 1.0, 1.5, 3.0, 4.0],
        vec![[2.0, 0.0], [3.0, 0.0], [3.0, 1.0], [2.0, 1.0], [2.0, 0.0]],
        Interpolation::CatmullRom,
    )?;
    // Both velocities are exact derivatives (what the springs' dampers see).
    check_derivative(&heart, 0.0, 4.0, 64, 1e-6)?;
    check_derivative(&keys, 0.0, 4.0, 64, 1e-6)?;

    let mut sys = ParticleSystem::<2>::new();
    let heart_driver = sys.add_kinematic(Arc::new(heart))?;
    let key_driver = sys.add_kinematic(Arc::new(keys))?;
    let m1 = sys.add_particle([0.0, 0.0], [0.0; 2], 0.1)?;
    let m2 = sys.add_particle([2.0, -0.2], [0.0; 2], 0.1)?;
    let mut spring = HookeanSprings::new();
    spring.add(HookeanSpring { i: heart_driver, j: m1, stiffness: 40.0, rest_length: 0.1, damping: 0.5 });
    sys.add_force(Box::new(spring))?;
    sys.add_force(Box::new(ZeroLengthSprings::from_springs(vec![ZeroLengthSpring {
        i: key_driver,
        j: m2,
        stiffness: 20.0,
    }])))?;

    let mut rk4 = Rk4::default();
    println!("{:>5} {:>18} {:>18} {:>18} {:>18}", "t", "heart driver", "mass 1", "key driver", "mass 2");
    let fmt = |p: [f64; 2]| format!("({:7.3}, {:7.3})", p[0], p[1]);
    for _ in 0..16 {
        let t = sys.time() + 0.25;
        sys.run_until(&mut rk4, 1e-3, t, |_, _| {})?;
        let x = sys.positions();
        println!(
            "{:5.2} {:>18} {:>18} {:>18} {:>18}",
            sys.time(),
            fmt(x[heart_driver]),
            fmt(x[m1]),
            fmt(x[key_driver]),
            fmt(x[m2])
        );
    }
    let e = sys.energy();
    println!("work done by the drivers: {:.4} J, dissipated: {:.4} J", e.external_work, e.dissipated);
    Ok(())
}
