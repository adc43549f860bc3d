//! All-pairs gravitation and electrostatics at scale: the rayon and sequential sums agree
//! bitwise (forces, energies, whole trajectories), both match a naive pair loop, and N-body
//! clusters conserve linear and angular momentum to round-off under the symplectic schemes.

use stiff::force::{Coulomb, Force, Gravitation, Parallelism};
use stiff::integrator::explicit::{SymplecticEuler, VelocityVerlet};
use stiff::integrator::Integrator;
use stiff::nbody::{angular_momentum, Bodies, ClusterOptions};
use stiff::random::{Distributions, Rng, SeedableRng};

/// Gravitation among all bodies, gravitation among a shuffled subset, and Coulomb with
/// charges of both signs and some neutral bodies.
fn forces<const D: usize>(n: usize, parallelism: Parallelism) -> Vec<(&'static str, Box<dyn Force<D>>)> {
    let mut rng = Rng::seed_from_u64(5);
    let mut subset: Vec<usize> = (0..n).filter(|_| rng.uniform() < 0.7).collect();
    for k in (1..subset.len()).rev() {
        subset.swap(k, rng.below(k + 1));
    }
    let charges = (0..n).map(|_| if rng.uniform() < 0.2 { 0.0 } else { rng.uniform_in(-1.0, 1.0) }).collect();
    vec![
        ("gravitation", Box::new(Gravitation::new(1.3, 0.02).with_parallelism(parallelism))),
        ("gravitation among", Box::new(Gravitation::new(0.7, 0.0).among(subset).with_parallelism(parallelism))),
        ("coulomb", Box::new(Coulomb::new(2.0, 0.01, charges).with_parallelism(parallelism))),
    ]
}

fn cluster<const D: usize>(n: usize) -> Bodies<D> {
    ClusterOptions::default().n(n).seed(3).bodies::<D>().unwrap()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// f and U of one force at the cluster's initial state.
fn evaluate<const D: usize>(bodies: &Bodies<D>, force: Box<dyn Force<D>>) -> (Vec<f64>, f64) {
    let mut sys = bodies.system(vec![force]).unwrap();
    let (x, v) = (sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    let mut f = vec![0.0; x.len()];
    sys.model_mut().eval_forces(0.0, &x, &v, &mut f);
    (f, sys.energy().potential)
}

fn parallel_matches_sequential<const D: usize>(n: usize) {
    let bodies = cluster::<D>(n);
    for ((name, seq), (_, par)) in
        forces::<D>(n, Parallelism::Sequential).into_iter().zip(forces(n, Parallelism::Rayon))
    {
        let (f_seq, u_seq) = evaluate(&bodies, seq);
        let (f_par, u_par) = evaluate(&bodies, par);
        assert!(f_seq.iter().any(|&c| c != 0.0), "{name}: no force");
        assert_eq!(bits(&f_seq), bits(&f_par), "{name} (D = {D}): forces differ");
        assert_eq!(u_seq.to_bits(), u_par.to_bits(), "{name} (D = {D}): energies differ");
    }
}

#[test]
fn parallel_and_sequential_sums_agree_bitwise() {
    // 1200 bodies: 18 chunks, so the chunks really run on several threads (with the `rayon`
    // feature; without it both paths are the sequential one).
    parallel_matches_sequential::<3>(1200);
    parallel_matches_sequential::<2>(700);
}

#[test]
fn parallel_and_sequential_trajectories_agree_bitwise() {
    let bodies = cluster::<3>(400);
    let run = |p: Parallelism| {
        let force = Gravitation::new(1.0, 0.05).with_parallelism(p);
        let mut sys = bodies.system(vec![Box::new(force)]).unwrap();
        let mut vv = VelocityVerlet::default();
        for _ in 0..5 {
            sys.step(&mut vv, 1e-3).unwrap();
        }
        (bits(sys.state().positions_flat()), bits(sys.state().velocities_flat()), sys.energy().balance().to_bits())
    };
    assert_eq!(run(Parallelism::Sequential), run(Parallelism::Rayon));
}

#[test]
fn chunked_sum_matches_a_naive_pair_loop() {
    let n = 300;
    let bodies = cluster::<3>(n);
    let (g, eps) = (1.3, 0.02);
    let (f, u) = evaluate(&bodies, Box::new(Gravitation::new(g, eps)));
    let (x, m) = (&bodies.positions, &bodies.masses);
    let mut f_ref = vec![[0.0; 3]; n];
    let mut scale = vec![0.0; n];
    let mut u_ref = 0.0;
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let r: [f64; 3] = std::array::from_fn(|k| x[j][k] - x[i][k]);
            let s = r.iter().map(|c| c * c).sum::<f64>() + eps * eps;
            let c = g * m[i] * m[j] / (s * s.sqrt());
            (0..3).for_each(|k| f_ref[i][k] += c * r[k]);
            scale[i] += c * s.sqrt();
            if i < j {
                u_ref -= g * m[i] * m[j] / s.sqrt();
            }
        }
    }
    for i in 0..n {
        for k in 0..3 {
            // Two summation orders of n terms of size ≤ scale[i]: each off by ≤ n·ε·scale.
            let tol = 2.0 * n as f64 * f64::EPSILON * scale[i];
            assert!((f[3 * i + k] - f_ref[i][k]).abs() <= tol, "body {i}: {} vs {}", f[3 * i + k], f_ref[i][k]);
        }
    }
    // Same for the n²/2 negative energy terms, which do not cancel: relative n²·ε/2.
    assert!((u - u_ref).abs() <= (n * n) as f64 * f64::EPSILON * u_ref.abs(), "{u} vs {u_ref}");
}

/// Runs a cluster for `steps` and returns the largest drifts of P and L relative to their
/// round-off scales (Σ m|v| and Σ m|x||v|, the sizes of the terms they are summed from).
fn momentum_drift<const D: usize>(
    force: Box<dyn Force<D>>,
    integrator: &mut dyn Integrator<D>,
    n: usize,
    steps: usize,
    h: f64,
) -> (f64, f64) {
    let bodies = ClusterOptions::default().n(n).speed(0.3).seed(9).bodies::<D>().unwrap();
    let mut sys = bodies.system(vec![force]).unwrap();
    sys.set_energy_tracking(false);
    let (p0, l0) = (sys.momentum(), angular_momentum(&sys));
    let (mut dp, mut dl): (f64, f64) = (0.0, 0.0);
    for _ in 0..steps {
        sys.step(integrator, h).unwrap();
        let norm = |a: &[f64]| a.iter().map(|c| c * c).sum::<f64>().sqrt();
        let m = sys.model().masses();
        let p_scale: f64 = sys.velocities().iter().zip(m).map(|(v, &m)| m * norm(v)).sum();
        let l_scale: f64 =
            sys.positions().iter().zip(sys.velocities()).zip(m).map(|((x, v), &m)| m * norm(x) * norm(v)).sum();
        let p = sys.momentum();
        let l = angular_momentum(&sys);
        dp = dp.max((0..D).map(|k| (p[k] - p0[k]).abs()).fold(0.0, f64::max) / p_scale);
        dl = dl.max(l.iter().zip(&l0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / l_scale);
    }
    (dp, dl)
}

#[test]
fn clusters_conserve_linear_and_angular_momentum() {
    let steps = 2000;
    // Kicks add h·Σf with Σf = 0 up to rounding, drifts move x by h·v, which changes Σ m x × v
    // only by rounding: per step a few ε relative to Σ m|v| and Σ m|x||v|. Over 2000 steps a
    // random walk gives about √2000·ε ≈ 1e-14 and the worst case 2000·ε ≈ 4.4e-13; the bound
    // 1e-12 sits just above the worst case (a real defect — a missing reaction, a non-central
    // term — shows up at the size of h·f, orders of magnitude above).
    let tol = 1e-12;
    let cases: Vec<(&str, f64, f64)> = vec![
        {
            let (dp, dl) = momentum_drift::<3>(
                Box::new(Gravitation::new(1.0, 0.05)),
                &mut VelocityVerlet::default(),
                128,
                steps,
                1e-3,
            );
            ("gravitation, velocity Verlet, 3D", dp, dl)
        },
        {
            let mut rng = Rng::seed_from_u64(2);
            let charges = (0..128).map(|_| if rng.uniform() < 0.5 { 1.0 } else { -1.0 } * 0.05).collect();
            let (dp, dl) = momentum_drift::<3>(
                Box::new(Coulomb::new(1.0, 0.05, charges)),
                &mut SymplecticEuler::default(),
                128,
                steps,
                1e-3,
            );
            ("coulomb, symplectic Euler, 3D", dp, dl)
        },
        {
            let (dp, dl) = momentum_drift::<2>(
                Box::new(Gravitation::new(1.0, 0.05)),
                &mut VelocityVerlet::default(),
                128,
                steps,
                1e-3,
            );
            ("gravitation, velocity Verlet, 2D", dp, dl)
        },
    ];
    for (name, dp, dl) in cases {
        println!("{name}: max |ΔP|/Σm|v| = {dp:.2e}, max |ΔL|/Σm|x||v| = {dl:.2e}");
        assert!(dp < tol && dl < tol, "{name}: ΔP {dp:.2e}, ΔL {dl:.2e}");
    }
}
