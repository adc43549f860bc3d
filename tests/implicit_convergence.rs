//! Orders of accuracy, Newton's quadratic convergence, and the linearized step.

mod common;

use common::{swinging_chain, tight};
use stiff::force::{ZeroLengthSpring, ZeroLengthSprings};
use stiff::prelude::*;

/// Builds a fresh integrator.
type MakeIntegrator = fn() -> Box<dyn Integrator<2>>;

/// Positions at `t_end` of the swinging chain stepped with `integrator` at step `h`.
fn chain_positions(integrator: &mut dyn Integrator<2>, h: f64, t_end: f64) -> Vec<[f64; 2]> {
    let mut sys = swinging_chain(3, 1e3, 0.1, 0.25, 0.01);
    sys.set_energy_tracking(false);
    sys.run_until(integrator, h, t_end, |_, _| {}).unwrap();
    sys.positions().to_vec()
}

fn sci(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(", ")
}

fn max_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).flat_map(|(p, q)| (0..2).map(move |r| (p[r] - q[r]).abs())).fold(0.0, f64::max)
}

#[test]
fn measured_orders_are_one_two_two() {
    // The chain's fastest spring mode has ω ≈ 2√(k/m) = 200 rad/s; h from 2e-3 to 5e-4 keeps
    // hω in (0.1, 0.4), the asymptotic regime, while the springs stretch and rotate (nonlinear).
    let t_end = 0.2;
    // RK4 at h = 1e-5: error ~ (hω)⁴ ≈ 1.6e-11, far below the errors measured here.
    let reference = chain_positions(&mut Rk4::default(), 1e-5, t_end);
    let hs = [2e-3, 1e-3, 5e-4];
    let cases: [(&str, MakeIntegrator, f64); 3] = [
        ("backward-euler", || Box::new(BackwardEuler::new(tight())), 1.0),
        ("implicit-midpoint", || Box::new(ImplicitMidpoint::new(tight())), 2.0),
        ("bdf2", || Box::new(Bdf2::new(tight())), 2.0),
    ];
    for (name, make, expected) in cases {
        let errors: Vec<f64> =
            hs.iter().map(|&h| max_error(&chain_positions(&mut *make(), h, t_end), &reference)).collect();
        let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        println!("{name}: errors {}, observed orders {orders:.3?}", sci(&errors));
        for p in orders {
            // Asymptotic constants still vary by a few % per halving at these hω.
            assert!((p - expected).abs() < 0.2, "{name}: observed order {p}, expected {expected}");
        }
    }
}

#[test]
fn newton_converges_quadratically_on_a_nonlinear_spring_scene() {
    // A large step (h = 50 ms, hω ≈ 10) on undamped springs: exact Jacobians, pure Newton.
    let h = 0.05;
    let mut sys = swinging_chain(3, 1e3, 0.1, 0.25, 0.0);
    let options = tight().line_search(false);
    let mut be = BackwardEuler::new(options);
    // Let the chain start moving so that the step is far from trivial.
    sys.step(&mut be, h).unwrap();
    let stats = sys.step(&mut be, h).unwrap();
    let r = stats.residuals.as_slice();
    // Above this the residual is not round-off (its floor here is ~1e-14).
    let floor = 1e-12 * r[0];
    let live: Vec<f64> = r.iter().copied().filter(|&x| x > floor).collect();
    let ratios: Vec<f64> = live.windows(2).map(|w| w[1] / (w[0] * w[0])).collect();
    let orders: Vec<f64> = live.windows(3).map(|w| (w[2] / w[1]).ln() / (w[1] / w[0]).ln()).collect();
    println!("residuals {}", sci(r));
    println!("r_(k+1)/r_k² {}", sci(&ratios));
    println!("order estimates log(r_(k+1)/r_k)/log(r_k/r_(k-1)) {orders:.3?}");
    assert!(orders.len() >= 3, "too few iterations above round-off to see the rate: {r:?}");
    // 2 in the limit; 1.6 leaves room for the pre-asymptotic iterations.
    assert!(orders.iter().all(|&p| p > 1.6), "order estimates {orders:?}");
    // r_{k+1} ≤ C·r_k² with one C: the ratios stay within a factor 10 of each other.
    let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &c| (lo.min(c), hi.max(c)));
    assert!(hi < 10.0 * lo, "r_(k+1)/r_k² ranges over [{lo:e}, {hi:e}]");
}

/// A linear 2-D scene: a grid of zero-length springs on anchors, gravity and drag.
fn linear_scene() -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let n = 5;
    for j in 0..n {
        for i in 0..n {
            sys.add_particle(
                [i as f64 * 0.3, j as f64 * 0.2],
                [0.1 * j as f64, -0.2 * i as f64],
                0.05 + 0.01 * i as f64,
            )
            .unwrap();
        }
    }
    let mut springs = ZeroLengthSprings::default();
    for j in 0..n {
        for i in 0..n {
            if i + 1 < n {
                springs.add(ZeroLengthSpring { i: j * n + i, j: j * n + i + 1, stiffness: 300.0 });
            }
            if j + 1 < n {
                springs.add(ZeroLengthSpring { i: j * n + i, j: (j + 1) * n + i, stiffness: 500.0 });
            }
        }
    }
    let mut anchors = AnchorSprings::default();
    anchors.add(AnchorSpring { particle: 0, anchor: [0.0, 0.0], stiffness: 1e4 });
    anchors.add(AnchorSpring { particle: n * n - 1, anchor: [2.0, 2.0], stiffness: 1e4 });
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(anchors)).unwrap();
    sys.add_force(Box::new(Gravity::earth_2d())).unwrap();
    sys.add_force(Box::new(Drag::new(0.02))).unwrap();
    sys
}

#[test]
fn linearized_step_equals_converged_step_on_a_linear_scene() {
    let mut a = linear_scene();
    let mut b = linear_scene();
    let mut be = BackwardEuler::default();
    let mut lbe = LinearizedBackwardEuler::default();
    for _ in 0..50 {
        let sa = a.step(&mut be, 0.05).unwrap();
        let sb = b.step(&mut lbe, 0.05).unwrap();
        assert_eq!(sa.newton_iterations, 1, "one Newton step solves a linear scene");
        assert_eq!(sb.newton_iterations, 1);
        // Same linear solve from the same right-hand side: bit-for-bit equal.
        assert_eq!(a.positions(), b.positions());
        assert_eq!(a.velocities(), b.velocities());
    }
}
