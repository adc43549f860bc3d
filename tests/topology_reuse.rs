//! Topology changes rebuild the coupled part of the Jacobian pattern (and so the symbolic
//! factorization keyed on `jacobian_topology_version`) only when springs attach to the
//! changed particles; emitting and expiring unconnected particles only re-lays the diagonal tail.

use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::Side;
use stiff::assembly::JacobianPattern;
use stiff::force::Gravitation;
use stiff::lifecycle::{Emitter, Lifecycle, Lifetime, PositionDistribution, VelocityDistribution};
use stiff::prelude::*;
use stiff::state::ParticleKind;

const SPACING: f64 = 0.1;

/// An n×n cloth in the xy-plane, two top corners pinned, structural and shear springs, gravity
/// and drag (drag puts a damping block on every free particle, the tail included).
fn cloth(n: usize) -> ParticleSystem<3> {
    let mut sys = ParticleSystem::<3>::new();
    let idx = |r: usize, c: usize| r * n + c;
    for r in 0..n {
        for c in 0..n {
            let x = [c as f64 * SPACING, -(r as f64) * SPACING, 0.0];
            if r == 0 && (c == 0 || c == n - 1) {
                sys.add_pinned(x).unwrap();
            } else {
                sys.add_particle(x, [0.0; 3], 0.01).unwrap();
            }
        }
    }
    let mut springs = HookeanSprings::new();
    let mut link = |i: usize, j: usize, l: f64| {
        springs.add(HookeanSpring { i, j, stiffness: 200.0, rest_length: l, damping: 0.05 });
    };
    for r in 0..n {
        for c in 0..n {
            if c + 1 < n {
                link(idx(r, c), idx(r, c + 1), SPACING);
            }
            if r + 1 < n {
                link(idx(r, c), idx(r + 1, c), SPACING);
            }
            if r + 1 < n && c + 1 < n {
                link(idx(r, c), idx(r + 1, c + 1), SPACING * 2f64.sqrt());
            }
        }
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth())).unwrap();
    sys.add_force(Box::new(Drag::new(0.01))).unwrap();
    sys
}

fn fountain(rate: f64, lifetime: f64, seed: u64) -> Lifecycle<3> {
    let jet = Emitter::new(
        rate,
        PositionDistribution::Disc { center: [0.25, 0.5, 0.0], normal: [0.0, 0.0, 1.0], radius: 0.05 },
        VelocityDistribution::Cone { axis: [0.0, 0.0, 1.0], half_angle: 0.3, min_speed: 2.0, max_speed: 3.0 },
        0.001,
    )
    .unwrap()
    .with_lifetime(Lifetime::Uniform { min: 0.5 * lifetime, max: lifetime })
    .unwrap()
    .with_seed(seed);
    let mut life = Lifecycle::new();
    life.add_emitter(jet);
    life
}

/// (pattern builds, Jacobian topology version) after bringing the pattern up to date.
fn counters(sys: &mut ParticleSystem<3>) -> (usize, u64) {
    let version = sys.model_mut().jacobian_topology_version();
    (sys.model().pattern_builds(), version)
}

/// The same particles and forces built from scratch: its pattern and Jacobians are the oracle
/// for the incrementally maintained ones.
fn rebuilt(n: usize, sys: &ParticleSystem<3>) -> ParticleSystem<3> {
    let mut fresh = cloth(n);
    let extra = (n * n..sys.len()).map(|p| (sys.positions()[p], sys.velocities()[p], sys.model().masses()[p]));
    fresh.add_particles(extra).unwrap();
    fresh.state_mut().y_mut().copy_from_slice(sys.state().y());
    fresh
}

fn assert_same_jacobians(a: &mut ParticleSystem<3>, b: &mut ParticleSystem<3>) {
    assert_eq!(a.model().dofs(), b.model().dofs());
    let (ka, da) = a.jacobians();
    let (kb, db) = b.jacobians();
    // Same pattern and the same arithmetic in the same order: equal to the bit.
    assert!(ka == kb, "K differs from a fresh build");
    assert!(da == db, "D differs from a fresh build");
}

#[test]
fn emitting_unconnected_particles_never_rebuilds_the_coupled_pattern() {
    let n = 6;
    let mut sys = cloth(n);
    let (builds0, version0) = counters(&mut sys);
    assert_eq!(builds0, 1);
    let coupled = sys.model_mut().pattern().n_coupled();
    assert_eq!(coupled, n * n - 2);

    let mut life = fountain(300.0, 0.1, 1);
    let mut scheme = SymplecticEuler::default();
    let (mut born, mut expired) = (0, 0);
    for _ in 0..60 {
        let (_, report) = life.step(&mut sys, &mut scheme, 1e-3 * 5.0).unwrap();
        born += report.born;
        expired += report.expired;
        // An implicit integrator would ask for the pattern every step.
        assert_eq!(counters(&mut sys), (builds0, version0));
        assert_eq!(sys.model_mut().pattern().n_coupled(), coupled);
        assert_eq!(sys.model().dofs().n_free(), coupled + sys.len() - n * n);
    }
    // 300/s over 0.3 s is 90 births; lifetimes ≥ 0.05 s and ≤ 0.1 s so many expired too.
    assert_eq!(born, 90);
    assert!(expired > 30, "expired {expired}");
    assert!(sys.model().pattern_updates() >= 60);

    let mut fresh = rebuilt(n, &sys);
    assert_same_jacobians(&mut sys, &mut fresh);
}

#[test]
fn attaching_a_spring_to_a_new_particle_rebuilds_once() {
    let n = 5;
    let mut sys = cloth(n);
    let mut life = fountain(200.0, 0.2, 2);
    let mut scheme = SymplecticEuler::default();
    let h = 5e-3;
    for _ in 0..20 {
        life.step(&mut sys, &mut scheme, h).unwrap();
    }
    let (builds0, version0) = counters(&mut sys);
    assert_eq!(builds0, 1);

    // A new particle hanging from the bottom corner of the cloth.
    let corner = n * n - 1;
    let below = sys.positions()[corner];
    let bob = sys.add_particle([below[0], below[1] - SPACING, 0.0], [0.0; 3], 0.01).unwrap();
    let bob_id = sys.particle_ids()[bob];
    assert_eq!(counters(&mut sys), (builds0, version0), "an unconnected particle joins the tail");
    let mut hang = HookeanSprings::new();
    hang.add(HookeanSpring { i: corner, j: bob, stiffness: 200.0, rest_length: SPACING, damping: 0.0 });
    sys.add_force(Box::new(hang)).unwrap();
    assert_eq!(counters(&mut sys), (builds0 + 1, version0 + 1));
    assert_eq!(sys.model().dofs().free_index(bob), Some(n * n - 2), "the bob joins the coupled run");

    // More emission and expiry (the bob is immortal): still that one rebuild.
    for _ in 0..40 {
        life.step(&mut sys, &mut scheme, h).unwrap();
        assert_eq!(counters(&mut sys), (builds0 + 1, version0 + 1));
    }

    // Removing the bob drops its spring: the coupled structure changes back, one more rebuild.
    let bob = sys.index_of(bob_id).unwrap();
    sys.remove_particles(&[bob]).unwrap();
    assert_eq!(counters(&mut sys), (builds0 + 2, version0 + 2));
}

#[test]
fn editing_forces_rebuilds_only_when_the_declared_blocks_change() {
    let n = 4;
    let mut sys = cloth(n);
    let (builds0, version0) = counters(&mut sys);
    // Adding a force without Jacobian blocks: slots re-resolved, no rebuild.
    sys.add_force(Box::new(Drag::new(0.5))).unwrap();
    assert_eq!(counters(&mut sys), (builds0, version0));
    // Replacing the springs by stiffer ones on the same pairs: no rebuild.
    let mut same = HookeanSprings::new();
    let mut other = HookeanSprings::new();
    for r in 0..n {
        for c in 0..n - 1 {
            let s =
                HookeanSpring { i: r * n + c, j: r * n + c + 1, stiffness: 1e3, rest_length: SPACING, damping: 0.0 };
            same.add(s);
            other.add(s);
        }
    }
    for c in 0..n {
        for r in 0..n - 1 {
            let s =
                HookeanSpring { i: r * n + c, j: (r + 1) * n + c, stiffness: 1e3, rest_length: SPACING, damping: 0.0 };
            same.add(s);
            other.add(s);
        }
        for r in 0..n - 1 {
            if c + 1 < n {
                let d = SPACING * 2f64.sqrt();
                let s = HookeanSpring {
                    i: r * n + c,
                    j: (r + 1) * n + c + 1,
                    stiffness: 1e3,
                    rest_length: d,
                    damping: 0.0,
                };
                same.add(s);
            }
        }
    }
    sys.forces_mut()[0] = Box::new(same);
    assert_eq!(counters(&mut sys), (builds0, version0));
    // Dropping the shear springs changes the structure: one rebuild.
    sys.forces_mut()[0] = Box::new(other);
    assert_eq!(counters(&mut sys), (builds0 + 1, version0 + 1));
}

#[test]
fn pinning_an_unconnected_particle_keeps_the_prefix_and_pinning_a_cloth_particle_does_not() {
    let n = 4;
    let mut sys = cloth(n);
    let free = sys.add_particle([0.0, 1.0, 0.0], [0.0; 3], 1.0).unwrap();
    let (builds0, version0) = counters(&mut sys);
    sys.set_kind(free, ParticleKind::Pinned).unwrap();
    assert_eq!(counters(&mut sys), (builds0, version0));
    assert_eq!(sys.model().dofs().n_free(), n * n - 2);
    sys.set_kind(n + 1, ParticleKind::Pinned).unwrap();
    assert_eq!(counters(&mut sys), (builds0 + 1, version0 + 1));
}

/// M − h·D − h²·K on the pattern, from the current state.
fn newton_matrix(sys: &mut ParticleSystem<3>, h: f64) -> (JacobianPattern<3>, Vec<f64>) {
    let pattern = sys.model_mut().pattern().clone();
    let (mut k, mut d) = (vec![0.0; pattern.nnz()], vec![0.0; pattern.nnz()]);
    let (t, x, v) = (sys.time(), sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    sys.model_mut().assemble_jacobians(t, &x, &v, &mut k, Some(&mut d), true);
    let mut a: Vec<f64> = k.iter().zip(&d).map(|(k, d)| -h * d - h * h * k).collect();
    for (dof, &s) in pattern.diagonal_slots().iter().enumerate() {
        a[s] += sys.model().dof_mass(dof);
    }
    (pattern, a)
}

/// Solves A x = b with a symbolic Cholesky of the coupled prefix computed earlier, plus the
/// block solve of the tail.
fn solve_split(symbolic: &SymbolicLlt<usize>, pattern: &JacobianPattern<3>, a: &[f64], b: &[f64]) -> Vec<f64> {
    use faer::prelude::Solve;
    let (nc, nnz_c) = (pattern.coupled_dim(), pattern.coupled_nnz());
    let sym = SymbolicSparseColMatRef::new_checked(
        nc,
        nc,
        &pattern.col_offsets()[..=nc],
        None,
        &pattern.row_indices()[..nnz_c],
    );
    let prefix = SparseColMatRef::new(sym, &a[..nnz_c]);
    let llt = Llt::try_new_with_symbolic(symbolic.clone(), prefix, Side::Lower).unwrap();
    let mut x = b.to_vec();
    llt.solve_in_place(faer::MatMut::from_column_major_slice_mut(&mut x[..nc], nc, 1));
    pattern.solve_tail(a, &mut x).unwrap();
    x
}

/// ‖A x − b‖∞ with A stored in full (both triangles) on the pattern.
fn residual(pattern: &JacobianPattern<3>, a: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let mut r: Vec<f64> = b.iter().map(|v| -v).collect();
    let (cp, ri) = (pattern.col_offsets(), pattern.row_indices());
    for col in 0..pattern.dim() {
        for s in cp[col]..cp[col + 1] {
            r[ri[s]] += a[s] * x[col];
        }
    }
    r.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn symbolic_factorization_of_the_prefix_survives_emission() {
    let n = 5;
    let h = 1e-2;
    let mut sys = cloth(n);
    let mut life = fountain(400.0, 0.1, 3);
    let mut scheme = SymplecticEuler::default();
    for _ in 0..10 {
        life.step(&mut sys, &mut scheme, 1e-3).unwrap();
    }
    let version = sys.model_mut().jacobian_topology_version();
    let (p0, _) = newton_matrix(&mut sys, h);
    let nc = p0.coupled_dim();
    let sym = SymbolicSparseColMatRef::new_checked(
        nc,
        nc,
        &p0.col_offsets()[..=nc],
        None,
        &p0.row_indices()[..p0.coupled_nnz()],
    );
    let symbolic = SymbolicLlt::try_new(sym, Side::Lower).unwrap();

    for round in 0..5 {
        for _ in 0..10 {
            life.step(&mut sys, &mut scheme, 1e-3).unwrap();
        }
        assert_eq!(sys.model_mut().jacobian_topology_version(), version);
        let (p, a) = newton_matrix(&mut sys, h);
        assert!(p.same_coupled_prefix(&p0));
        assert!(p.dim() > nc, "round {round}: the tail holds emitted particles");
        let b: Vec<f64> = (0..p.dim()).map(|i| ((i * 7 + round) % 11) as f64 - 5.0).collect();
        let x = solve_split(&symbolic, &p, &a, &b);
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // Cholesky and 3×3 elimination are backward stable: the residual is a few ulps of
        // ‖A‖·‖x‖ (A ≈ M ≈ 1e-2 on the diagonal, |x| ≲ 1e3 here), far below 1e-9·‖b‖.
        assert!(residual(&p, &a, &x, &b) < 1e-9 * scale, "round {round}");
    }
}

#[test]
fn a_force_on_all_particles_couples_every_new_particle() {
    // Gravitation between all particles declares blocks for every pair, including pairs with
    // particles added later: each addition changes the coupled structure.
    let build = |n: usize| {
        let mut sys = ParticleSystem::<3>::new();
        for k in 0..n {
            sys.add_particle([k as f64, 0.3 * k as f64, 0.0], [0.0; 3], 1.0).unwrap();
        }
        sys.add_force(Box::new(Gravitation::new(1.0, 0.1))).unwrap();
        sys
    };
    let mut sys = build(4);
    let (builds0, version0) = counters(&mut sys);
    assert_eq!(sys.model_mut().pattern().n_coupled(), 4);
    sys.add_particle([4.0, 1.2, 0.0], [0.0; 3], 1.0).unwrap();
    assert_eq!(sys.model().dofs().n_coupled(), 5, "taken as coupled before any refresh");
    assert_eq!(counters(&mut sys), (builds0 + 1, version0 + 1));
    assert_eq!(sys.model_mut().pattern().n_coupled(), 5);
    let mut fresh = build(5);
    assert_same_jacobians(&mut sys, &mut fresh);
}
