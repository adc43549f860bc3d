//! Emitters: counts, distributions, reproducibility, lifetimes, bad input.

use stiff::lifecycle::{
    Emitter, EmitterError, Lifecycle, LifecycleError, Lifetime, PositionDistribution, Spawn, VelocityDistribution,
};
use stiff::model::SystemError;
use stiff::prelude::*;

fn point_jet(rate: f64) -> Emitter<3> {
    Emitter::new(rate, PositionDistribution::Point([0.0; 3]), VelocityDistribution::Fixed([1.0, 0.0, 0.0]), 0.1)
        .unwrap()
}

fn draw<const D: usize>(
    position: PositionDistribution<D>,
    velocity: VelocityDistribution<D>,
    n: usize,
    seed: u64,
) -> Vec<Spawn<D>> {
    let mut e = Emitter::new(n as f64, position, velocity, 1.0).unwrap().with_seed(seed);
    let mut out = Vec::new();
    e.emit(1.0, 1.0, &mut out);
    assert_eq!(out.len(), n);
    out
}

fn norm<const D: usize>(a: &[f64; D]) -> f64 {
    a.iter().map(|c| c * c).sum::<f64>().sqrt()
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n as f64
}

#[test]
fn count_follows_rate_times_time() {
    for (rate, dt) in [(37.3, 1.0 / 60.0), (1000.0, 1e-3), (0.7, 0.1), (250.0, 0.013)] {
        let mut e = point_jet(rate);
        let mut out = Vec::new();
        let mut t = 0.0;
        for step in 1..=500 {
            t += dt;
            e.emit(t, dt, &mut out);
            // The count is ⌊rate·t⌋ up to the rounding of t as a sum of steps.
            let expected = rate * t;
            assert!(
                (e.emitted() as f64 - expected).abs() < 1.0,
                "rate {rate}, step {step}: {} vs {expected}",
                e.emitted()
            );
        }
        assert_eq!(out.len() as u64, e.emitted());
    }
}

#[test]
fn births_within_a_step_are_spread_evenly() {
    // No forces: a particle keeps its velocity, so a steady jet is a line with spacing |v|/rate.
    let (rate, speed) = (200.0, 3.0);
    let jet =
        Emitter::new(rate, PositionDistribution::Point([0.0; 3]), VelocityDistribution::Fixed([speed, 0.0, 0.0]), 0.1)
            .unwrap();
    let mut life = Lifecycle::new();
    life.add_emitter(jet);
    let mut sys = ParticleSystem::<3>::new();
    let mut scheme = ForwardEuler::default();
    for _ in 0..30 {
        life.step(&mut sys, &mut scheme, 1.0 / 60.0).unwrap();
    }
    let mut xs: Vec<f64> = sys.positions().iter().map(|p| p[0]).collect();
    xs.sort_by(f64::total_cmp);
    assert_eq!(xs.len(), 100);
    for w in xs.windows(2) {
        // Forward Euler is exact for uniform motion; the birth times k/rate are exact up to the
        // rounding of t (a few ulps of 0.5 s): spacing exact to 1e-12.
        assert!((w[1] - w[0] - speed / rate).abs() < 1e-12, "spacing {}", w[1] - w[0]);
    }
}

#[test]
fn position_distributions_stay_in_their_sets_with_the_right_moments() {
    let n = 20_000;
    let fixed = VelocityDistribution::Fixed([0.0; 3]);
    let c = [1.0, -2.0, 0.5];
    let r = 0.7;
    // A moment of n draws has a relative standard error ~1/√n ≈ 0.007; tolerances are ~4 of them.
    let surface = draw(PositionDistribution::SphereSurface { center: c, radius: r }, fixed, n, 1);
    let offsets =
        |s: &[Spawn<3>]| -> Vec<[f64; 3]> { s.iter().map(|p| std::array::from_fn(|k| p.position[k] - c[k])).collect() };
    let d = offsets(&surface);
    assert!(d.iter().all(|v| (norm(v) - r).abs() < 1e-12));
    for k in 0..3 {
        // E[x_k] = 0, sd r/√3.
        assert!(mean(d.iter().map(|v| v[k])).abs() < 4.0 * r / (3.0 * n as f64).sqrt());
    }

    let volume = draw(PositionDistribution::SphereVolume { center: c, radius: r }, fixed, n, 2);
    let d = offsets(&volume);
    assert!(d.iter().all(|v| norm(v) <= r * (1.0 + 1e-12)));
    // Uniform in the ball: E|x|² = 3r²/5.
    let m2 = mean(d.iter().map(|v| norm(v).powi(2)));
    assert!((m2 / (0.6 * r * r) - 1.0).abs() < 0.03, "E|x|² {m2}");

    let normal = [1.0, 1.0, 0.0];
    let disc = draw(PositionDistribution::Disc { center: c, normal, radius: r }, fixed, n, 3);
    let d = offsets(&disc);
    let nhat = normal.map(|x| x / 2f64.sqrt());
    assert!(d.iter().all(|v| (v[0] * nhat[0] + v[1] * nhat[1]).abs() < 1e-12 && norm(v) <= r * (1.0 + 1e-12)));
    // Uniform on a disc: E|x|² = r²/2.
    let m2 = mean(d.iter().map(|v| norm(v).powi(2)));
    assert!((m2 / (0.5 * r * r) - 1.0).abs() < 0.03, "E|x|² {m2}");
    // And isotropic in the plane: the z-axis lies in it, E[z²] = r²/4.
    let z2 = mean(d.iter().map(|v| v[2] * v[2]));
    assert!((z2 / (0.25 * r * r) - 1.0).abs() < 0.04, "E z² {z2}");

    let (lo, hi) = ([-1.0, 0.0, 2.0], [1.0, 0.5, 2.0]);
    let boxed = draw(PositionDistribution::Box { min: lo, max: hi }, fixed, n, 4);
    assert!(boxed.iter().all(|s| (0..3).all(|k| s.position[k] >= lo[k] && s.position[k] <= hi[k])));
    assert!((mean(boxed.iter().map(|s| s.position[1])) - 0.25).abs() < 4.0 * 0.5 / (12.0 * n as f64).sqrt());

    // 2D disc: a segment orthogonal to the normal.
    let seg = draw(
        PositionDistribution::Disc { center: [0.0, 0.0], normal: [0.0, 2.0], radius: 1.0 },
        VelocityDistribution::Fixed([0.0; 2]),
        1000,
        5,
    );
    assert!(seg.iter().all(|s| s.position[1] == 0.0 && s.position[0].abs() <= 1.0));
}

#[test]
fn velocity_distributions() {
    let n = 20_000;
    let here = PositionDistribution::Point([0.0; 3]);
    let axis = [0.0, 0.0, 2.0];
    let alpha = 0.4;
    let cone = draw(here, VelocityDistribution::Cone { axis, half_angle: alpha, min_speed: 1.0, max_speed: 3.0 }, n, 6);
    let cos: Vec<f64> = cone.iter().map(|s| s.velocity[2] / norm(&s.velocity)).collect();
    assert!(cos.iter().all(|&c| c >= alpha.cos() - 1e-12));
    assert!(cone.iter().all(|s| (1.0..=3.0).contains(&norm(&s.velocity))));
    // Uniform in solid angle on a cap: cos θ is uniform on [cos α, 1], mean (1 + cos α)/2,
    // standard deviation (1 − cos α)/√12.
    let spread = (1.0 - alpha.cos()) / 12f64.sqrt();
    assert!((mean(cos.iter().copied()) - (1.0 + alpha.cos()) / 2.0).abs() < 4.0 * spread / (n as f64).sqrt());
    // Azimuth is uniform: the mean transverse velocity vanishes.
    assert!(mean(cone.iter().map(|s| s.velocity[0])).abs() < 0.02);

    // Half angle π: the whole sphere of directions.
    let all = draw(
        here,
        VelocityDistribution::Cone { axis, half_angle: std::f64::consts::PI, min_speed: 1.0, max_speed: 1.0 },
        n,
        7,
    );
    assert!((mean(all.iter().map(|s| s.velocity[2]))).abs() < 4.0 / (3.0 * n as f64).sqrt());

    // 2D cone: the angle from the axis is uniform on [−α, α].
    let flat = draw(
        PositionDistribution::Point([0.0; 2]),
        VelocityDistribution::Cone { axis: [1.0, 0.0], half_angle: alpha, min_speed: 1.0, max_speed: 1.0 },
        n,
        8,
    );
    let ang: Vec<f64> = flat.iter().map(|s| s.velocity[1].atan2(s.velocity[0])).collect();
    assert!(ang.iter().all(|a| a.abs() <= alpha + 1e-12));
    let m2 = mean(ang.iter().map(|a| a * a));
    assert!((m2 / (alpha * alpha / 3.0) - 1.0).abs() < 0.04, "E θ² {m2}");

    let vbox = draw(here, VelocityDistribution::UniformBox { min: [-1.0, -1.0, 4.0], max: [1.0, 1.0, 5.0] }, 1000, 9);
    assert!(vbox.iter().all(|s| s.velocity[2] >= 4.0 && s.velocity[2] <= 5.0 && s.velocity[0].abs() <= 1.0));
}

#[test]
fn same_seed_same_particles() {
    let make = |seed| {
        draw(
            PositionDistribution::SphereVolume { center: [0.0; 3], radius: 1.0 },
            VelocityDistribution::Cone { axis: [0.0, 1.0, 0.0], half_angle: 1.0, min_speed: 0.0, max_speed: 2.0 },
            50,
            seed,
        )
    };
    assert_eq!(make(11), make(11));
    assert_ne!(make(11), make(12));
}

#[test]
fn lifetimes_remove_particles_when_they_expire() {
    let (rate, life_s, h) = (100.0, 0.25, 1.0 / 100.0);
    let jet = point_jet(rate).with_lifetime(Lifetime::Fixed(life_s)).unwrap();
    let mut life = Lifecycle::new();
    life.add_emitter(jet);
    let mut sys = ParticleSystem::<3>::new();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    let immortal = sys.add_particle([5.0, 0.0, 0.0], [0.0; 3], 1.0).unwrap();
    let immortal_id = sys.particle_ids()[immortal];
    let mut scheme = SymplecticEuler::default();
    let mut total_expired = 0;
    for _ in 0..100 {
        let (_, report) = life.step(&mut sys, &mut scheme, h).unwrap();
        total_expired += report.expired;
        let t = sys.time();
        for p in 0..sys.len() {
            let death = life.death_time(&sys, p);
            if sys.particle_ids()[p] == immortal_id {
                assert_eq!(death, None);
            } else {
                let death = death.expect("emitted particles are mortal");
                assert!(death > t, "particle {p} should have been removed at {death} < {t}");
                assert!(death <= t + life_s + 1e-12);
            }
        }
    }
    // Steady state: births in (t − L, t], i.e. rate·L = 25 (±1 at the boundary), plus the immortal.
    assert!((sys.len() as f64 - 26.0).abs() <= 1.0, "{} alive", sys.len());
    assert_eq!(total_expired + sys.len() - 1, 100);
    assert!(sys.index_of(immortal_id).is_some());

    // A lifetime given by hand; particles removed by other code are forgotten quietly.
    life.set_lifetime(&sys, sys.index_of(immortal_id).unwrap(), 0.05).unwrap();
    sys.remove_particles(&[sys.len() - 1]).unwrap();
    life.emitters_mut()[0].set_rate(0.0).unwrap();
    for _ in 0..30 {
        life.step(&mut sys, &mut scheme, h).unwrap();
    }
    assert_eq!(sys.len(), 0);
    assert_eq!(life.mortal(), 0);
}

#[test]
fn bad_emitters_are_clear_errors() {
    let here = PositionDistribution::Point([0.0; 3]);
    let still = VelocityDistribution::Fixed([0.0; 3]);
    assert_eq!(Emitter::new(-1.0, here, still, 1.0).unwrap_err(), EmitterError::InvalidRate { rate: -1.0 });
    assert!(matches!(Emitter::new(f64::NAN, here, still, 1.0), Err(EmitterError::InvalidRate { .. })));
    assert!(matches!(Emitter::new(f64::INFINITY, here, still, 1.0), Err(EmitterError::InvalidRate { .. })));
    assert_eq!(Emitter::new(1.0, here, still, 0.0).unwrap_err(), EmitterError::InvalidMass { mass: 0.0 });
    assert!(matches!(Emitter::new(1.0, here, still, f64::NAN), Err(EmitterError::InvalidMass { .. })));

    let bad = |p: PositionDistribution<3>, v: VelocityDistribution<3>| match Emitter::new(1.0, p, v, 1.0) {
        Err(EmitterError::InvalidParameter { distribution, parameter, .. }) => (distribution, parameter),
        other => panic!("expected a parameter error, got {other:?}"),
    };
    assert_eq!(bad(PositionDistribution::Point([f64::NAN, 0.0, 0.0]), still), ("point", "position"));
    assert_eq!(
        bad(PositionDistribution::SphereSurface { center: [0.0; 3], radius: -1.0 }, still),
        ("sphere surface", "radius")
    );
    assert_eq!(
        bad(PositionDistribution::Disc { center: [0.0; 3], normal: [0.0; 3], radius: 1.0 }, still),
        ("disc", "normal")
    );
    assert_eq!(bad(PositionDistribution::Box { min: [0.0; 3], max: [1.0, -1.0, 1.0] }, still), ("box", "max"));
    let cone = |half_angle, min_speed, max_speed| VelocityDistribution::Cone {
        axis: [0.0, 0.0, 1.0],
        half_angle,
        min_speed,
        max_speed,
    };
    assert_eq!(bad(here, cone(4.0, 0.0, 1.0)), ("cone", "half_angle"));
    assert_eq!(bad(here, cone(0.5, -1.0, 1.0)), ("cone", "min_speed"));
    assert_eq!(bad(here, cone(0.5, 2.0, 1.0)), ("cone", "max_speed"));
    assert_eq!(
        bad(here, VelocityDistribution::Cone { axis: [0.0; 3], half_angle: 0.1, min_speed: 0.0, max_speed: 1.0 }),
        ("cone", "axis")
    );

    let e = point_jet(1.0);
    assert!(matches!(e.clone().with_lifetime(Lifetime::Fixed(0.0)), Err(EmitterError::InvalidParameter { .. })));
    assert!(matches!(
        e.clone().with_lifetime(Lifetime::Uniform { min: 1.0, max: 0.5 }),
        Err(EmitterError::InvalidParameter { parameter: "max", .. })
    ));
    let mut e = e;
    assert_eq!(e.set_rate(-3.0).unwrap_err(), EmitterError::InvalidRate { rate: -3.0 });
    assert_eq!(e.rate(), 1.0, "a refused rate leaves the emitter as it was");

    let mut life = Lifecycle::new();
    life.add_emitter(point_jet(10.0));
    let mut sys = ParticleSystem::<3>::new();
    assert_eq!(life.update(&mut sys, -0.1).unwrap_err(), LifecycleError::InvalidInterval { dt: -0.1 });
    assert_eq!(sys.len(), 0);
    let p = sys.add_particle([0.0; 3], [0.0; 3], 1.0).unwrap();
    assert!(matches!(life.set_lifetime(&sys, p, f64::NAN), Err(LifecycleError::InvalidLifetime { .. })));
    assert!(matches!(life.set_lifetime(&sys, 7, 1.0), Err(LifecycleError::System(SystemError::NoSuchParticle { .. }))));
}
