//! Bad input gets an error value and leaves the system exactly as it was (time, positions and
//! velocities compared bit for bit; the energy ledger too); particles can be added and removed
//! between steps and stepping then continues exactly as in a system built that way.

mod common;

use common::{down, snapshot};
use stiff::force::{EvalContext, ForceError, ForceProperties};
use stiff::model::SystemError;
use stiff::prelude::*;
use stiff::state::ParticleKind;

/// A force that turns NaN on one particle once t ≥ `from` (a user force gone wrong).
struct NanAfter {
    particle: usize,
    from: f64,
}

impl<const D: usize> Force<D> for NanAfter {
    fn name(&self) -> &str {
        "nan after"
    }
    fn properties(&self) -> ForceProperties {
        ForceProperties { time_dependent: true, ..Default::default() }
    }
    fn validate(&self, n: usize) -> Result<(), ForceError> {
        if self.particle < n {
            Ok(())
        } else {
            Err(ForceError::ParticleOutOfRange {
                force: "nan after".into(),
                element: 0,
                particle: self.particle,
                n_particles: n,
            })
        }
    }
    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        if ctx.t >= self.from {
            f[self.particle][0] += f64::NAN;
        }
    }
}

/// Pinned top + `n` free particles in a hanging chain of springs, gravity; `coupled = false`
/// replaces the springs by one anchor spring per particle (no interaction between particles).
fn scene<const D: usize>(n: usize, coupled: bool) -> ParticleSystem<D> {
    let mut sys = ParticleSystem::<D>::new();
    let top = sys.add_pinned([0.0; D]).unwrap();
    let mut springs = HookeanSprings::new();
    let mut anchors = AnchorSprings::default();
    for i in 1..=n {
        let mut x = [0.0; D];
        x[0] = 0.1 * i as f64;
        x[D - 1] = -0.5 * i as f64;
        let p = sys.add_particle(x, [0.0; D], 0.1 * i as f64).unwrap();
        springs.add(HookeanSpring { i: p - 1, j: p, stiffness: 50.0, rest_length: 0.45, damping: 0.1 });
        anchors.add(AnchorSpring { particle: p, anchor: [0.0; D], stiffness: 5.0 });
    }
    let _ = top;
    if coupled {
        sys.add_force(Box::new(springs)).unwrap();
    } else {
        sys.add_force(Box::new(anchors)).unwrap();
    }
    sys.add_force(Box::new(Gravity::new(down::<D>()))).unwrap();
    sys
}

fn nan_force_case<const D: usize>(coupled: bool, tracking: bool) {
    let bad = 3;
    for &kind in IntegratorKind::ALL {
        let mut sys = scene::<D>(5, coupled);
        sys.set_energy_tracking(tracking);
        sys.add_force(Box::new(NanAfter { particle: bad, from: 0.0105 })).unwrap();
        let mut integrator = kind.build::<D>();
        let h = 1e-3;
        let mut failed = false;
        for _ in 0..20 {
            let before = snapshot(&sys);
            let energy = sys.energy();
            let t0 = sys.time();
            match sys.step(integrator.as_mut(), h) {
                Ok(_) => assert!(t0 < 0.0105, "{kind}: stepped past t = {t0} with a NaN force"),
                Err(e) => {
                    match e {
                        StepError::NonFinite { particle, t, .. } => {
                            assert_eq!(particle, bad, "{kind} coupled = {coupled}: {e}");
                            assert!(t == t0 || t == t0 + h, "{kind}: t = {t}");
                        }
                        other => panic!("{kind}: unexpected error {other}"),
                    }
                    assert_eq!(snapshot(&sys), before, "{kind}: state changed by a failed step");
                    assert_eq!(sys.energy(), energy, "{kind}: ledger changed by a failed step");
                    // Retrying fails the same way and still changes nothing.
                    assert!(sys.step(integrator.as_mut(), h).is_err());
                    assert_eq!(snapshot(&sys), before);
                    failed = true;
                    break;
                }
            }
        }
        assert!(failed, "{kind}: the NaN force never made a step fail");
    }
}

#[test]
fn nan_force_is_reported_with_its_particle() {
    for tracking in [true, false] {
        for coupled in [false, true] {
            nan_force_case::<2>(coupled, tracking);
            nan_force_case::<3>(coupled, tracking);
        }
    }
}

fn bad_step_sizes<const D: usize>() {
    let mut sys = scene::<D>(3, true);
    let mut rk4 = Rk4::default();
    for _ in 0..5 {
        sys.step(&mut rk4, 1e-3).unwrap();
    }
    let before = snapshot(&sys);
    let energy = sys.energy();
    for h in [0.0, -0.0, -1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        match sys.step(&mut rk4, h) {
            Err(StepError::InvalidStepSize { h: got }) => assert_eq!(got.to_bits(), h.to_bits()),
            other => panic!("h = {h}: expected InvalidStepSize, got {other:?}"),
        }
        match sys.run_until(&mut rk4, h, 1.0, |_, _| {}) {
            Err(StepError::InvalidStepSize { .. }) => {}
            other => panic!("run_until h = {h}: expected InvalidStepSize, got {other:?}"),
        }
        assert_eq!(snapshot(&sys), before, "h = {h} changed the state");
        assert_eq!(sys.energy(), energy);
    }
}

#[test]
fn invalid_step_size_is_rejected() {
    bad_step_sizes::<2>();
    bad_step_sizes::<3>();
}

fn bad_particles_and_forces<const D: usize>() {
    let mut sys = scene::<D>(3, true);
    let n = sys.len();
    let nforces = sys.model().forces().len();
    let before = snapshot(&sys);
    let ok = [0.5; D];
    let mut nan = [0.5; D];
    nan[D - 1] = f64::NAN;
    let mut inf = [0.5; D];
    inf[0] = f64::INFINITY;
    for mass in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY] {
        match sys.add_particle(ok, ok, mass) {
            Err(SystemError::InvalidMass { particle, mass: m }) => {
                assert_eq!(particle, n);
                assert_eq!(m.to_bits(), mass.to_bits());
            }
            other => panic!("mass {mass}: expected InvalidMass, got {other:?}"),
        }
    }
    for (x, v, quantity) in [(nan, ok, "position"), (inf, ok, "position"), (ok, nan, "velocity")] {
        match sys.add_particle(x, v, 1.0) {
            Err(SystemError::NonFinite { particle, quantity: q, value }) => {
                assert_eq!((particle, q), (n, quantity));
                assert!(!value.is_finite());
            }
            other => panic!("expected NonFinite {quantity}, got {other:?}"),
        }
    }
    // set_mass: same rules, and a particle that does not exist.
    for mass in [0.0, -2.0, f64::NAN] {
        assert!(matches!(sys.set_mass(1, mass), Err(SystemError::InvalidMass { particle: 1, .. })));
    }
    assert_eq!(sys.set_mass(n, 1.0), Err(SystemError::NoSuchParticle { particle: n, n_particles: n }));
    assert_eq!(sys.remove_particles(&[1, n + 2]), Err(SystemError::NoSuchParticle { particle: n + 2, n_particles: n }));

    // Forces naming a particle that does not exist.
    let mut springs = HookeanSprings::new();
    springs.add(HookeanSpring { i: 1, j: n + 3, stiffness: 1.0, rest_length: 1.0, damping: 0.0 });
    match sys.add_force(Box::new(springs)) {
        Err(SystemError::Force {
            index,
            source: ForceError::ParticleOutOfRange { particle, n_particles, element, .. },
        }) => {
            assert_eq!((index, particle, n_particles, element), (nforces, n + 3, n, 0));
        }
        other => panic!("expected Force(ParticleOutOfRange), got {other:?}"),
    }
    let anchors = AnchorSprings::from_springs(vec![
        AnchorSpring { particle: 1, anchor: [0.0; D], stiffness: 1.0 },
        AnchorSpring { particle: n, anchor: [0.0; D], stiffness: 1.0 },
    ]);
    match sys.add_force(Box::new(anchors)) {
        Err(SystemError::Force { index, source: ForceError::ParticleOutOfRange { particle, element, .. } }) => {
            assert_eq!((index, particle, element), (nforces, n, 1));
        }
        other => panic!("expected Force(ParticleOutOfRange), got {other:?}"),
    }

    // Nothing was added or changed, and the system steps exactly like an untouched twin.
    assert_eq!(sys.len(), n);
    assert_eq!(sys.model().forces().len(), nforces);
    assert_eq!(snapshot(&sys), before);
    let mut twin = scene::<D>(3, true);
    let (mut a, mut b) = (VelocityVerlet::default(), VelocityVerlet::default());
    for _ in 0..20 {
        sys.step(&mut a, 1e-3).unwrap();
        twin.step(&mut b, 1e-3).unwrap();
    }
    assert_eq!(snapshot(&sys), snapshot(&twin));
}

#[test]
fn invalid_particles_and_forces_are_rejected() {
    bad_particles_and_forces::<2>();
    bad_particles_and_forces::<3>();
}

/// A copy of `sys`'s particles (kinds, masses, current state and time) with the given springs
/// and gravity: what a user would build by hand after an edit.
fn rebuilt<const D: usize>(sys: &ParticleSystem<D>, springs: &[(usize, usize)], masses: &[f64]) -> ParticleSystem<D> {
    let mut twin = ParticleSystem::<D>::new();
    for (p, kind) in sys.model().kinds().iter().enumerate() {
        match kind {
            ParticleKind::Pinned => _ = twin.add_pinned(sys.positions()[p]).unwrap(),
            ParticleKind::Free => _ = twin.add_particle(sys.positions()[p], sys.velocities()[p], masses[p]).unwrap(),
            ParticleKind::Kinematic(_) => unreachable!("no kinematic particles here"),
        }
    }
    let mut s = HookeanSprings::new();
    for &(i, j) in springs {
        s.add(HookeanSpring { i, j, stiffness: 50.0, rest_length: 0.45, damping: 0.1 });
    }
    twin.add_force(Box::new(s)).unwrap();
    twin.add_force(Box::new(Gravity::new(down::<D>()))).unwrap();
    twin.state_mut().t = sys.time();
    twin
}

/// Steps `a` with its (reused) integrator and `b` with a fresh one of `kind`, and checks that
/// they stay bit-identical.
fn assert_same_future<const D: usize>(
    kind: IntegratorKind,
    a: &mut ParticleSystem<D>,
    b: &mut ParticleSystem<D>,
    ia: &mut dyn Integrator<D>,
) {
    let mut ib = kind.build::<D>();
    for _ in 0..30 {
        a.step(ia, 1e-3).unwrap();
        b.step(ib.as_mut(), 1e-3).unwrap();
    }
    assert_eq!(snapshot(a), snapshot(b), "{kind}: edited system and rebuilt twin diverged");
}

fn add_and_remove<const D: usize>() {
    for &kind in IntegratorKind::ALL {
        // Chain 0(pinned)–1–2–3–4–5. The same integrator object keeps stepping across every edit
        // (its cached stage data must be dropped or re-sized by the step wrapper).
        let mut sys = scene::<D>(5, true);
        let mut integrator = kind.build::<D>();
        for _ in 0..30 {
            sys.step(integrator.as_mut(), 1e-3).unwrap();
        }
        let masses: Vec<f64> = sys.model().masses().to_vec();

        // Remove particle 3: springs (2,3) and (3,4) go, (4,5) becomes (3,4).
        sys.remove_particles(&[3]).unwrap();
        assert_eq!(sys.len(), 5);
        let kept: Vec<f64> = [0, 1, 2, 4, 5].iter().map(|&p| masses[p]).collect();
        let mut twin = rebuilt(&sys, &[(0, 1), (1, 2), (3, 4)], &kept);
        assert_same_future(kind, &mut sys, &mut twin, integrator.as_mut());

        // Add a free particle hanging from particle 2, and a pinned one tied to particle 4.
        let mut x = sys.positions()[2];
        x[D - 1] -= 0.45;
        let p = sys.add_particle(x, [0.0; D], 0.25).unwrap();
        let mut y = sys.positions()[4];
        y[0] += 0.45;
        let q = sys.add_pinned(y).unwrap();
        assert_eq!((p, q), (5, 6));
        let mut springs = HookeanSprings::new();
        springs.add(HookeanSpring { i: 2, j: p, stiffness: 50.0, rest_length: 0.45, damping: 0.1 });
        springs.add(HookeanSpring { i: 4, j: q, stiffness: 50.0, rest_length: 0.45, damping: 0.1 });
        sys.add_force(Box::new(springs)).unwrap();
        let masses: Vec<f64> = sys.model().masses().to_vec();
        // The twin gets the new springs as a second force too (the same summation order).
        let mut twin = rebuilt(&sys, &[(0, 1), (1, 2), (3, 4)], &masses);
        let mut extra = HookeanSprings::new();
        extra.add(HookeanSpring { i: 2, j: p, stiffness: 50.0, rest_length: 0.45, damping: 0.1 });
        extra.add(HookeanSpring { i: 4, j: q, stiffness: 50.0, rest_length: 0.45, damping: 0.1 });
        twin.add_force(Box::new(extra)).unwrap();
        assert_same_future(kind, &mut sys, &mut twin, integrator.as_mut());
    }
}

/// Regression: `set_mass` did not tell integrators that the model changed, so velocity Verlet
/// (which reuses the last a(x, t) when forces do not depend on v) kept stepping with the
/// acceleration of the old mass for one step.
fn mass_change<const D: usize>() {
    for &kind in IntegratorKind::ALL {
        let mut sys = common::pendulum_chain::<D>(3, 0.2, 60.0, 0.4, 0.0);
        let mut integrator = kind.build::<D>();
        for _ in 0..10 {
            sys.step(integrator.as_mut(), 1e-3).unwrap();
        }
        sys.set_mass(2, 0.55).unwrap();
        let mut twin = common::pendulum_chain::<D>(3, 0.2, 60.0, 0.4, 0.0);
        twin.set_mass(2, 0.55).unwrap();
        let y = sys.state().clone();
        *twin.state_mut() = y;
        assert_same_future(kind, &mut sys, &mut twin, integrator.as_mut());
    }
}

#[test]
fn mass_changed_between_steps() {
    mass_change::<2>();
    mass_change::<3>();
}

#[test]
fn particles_added_and_removed_between_steps() {
    add_and_remove::<2>();
    add_and_remove::<3>();
}

/// A user force that holds a particle index but does not renumber it on removals (it keeps
/// the default `remap_particles`).
struct Tether {
    particle: usize,
}

impl<const D: usize> Force<D> for Tether {
    fn name(&self) -> &str {
        "tether"
    }
    fn properties(&self) -> ForceProperties {
        ForceProperties { conservative: true, ..Default::default() }
    }
    fn validate(&self, n: usize) -> Result<(), ForceError> {
        if self.particle < n {
            Ok(())
        } else {
            Err(ForceError::ParticleOutOfRange {
                force: "tether".into(),
                element: 0,
                particle: self.particle,
                n_particles: n,
            })
        }
    }
    fn add_force(&self, ctx: &EvalContext<'_, D>, f: &mut [[f64; D]]) {
        for (fr, xr) in f[self.particle].iter_mut().zip(&ctx.x[self.particle]) {
            *fr -= xr;
        }
    }
}

fn stale_force_after_removal<const D: usize>() {
    let mut sys = scene::<D>(3, true);
    let index = sys.add_force(Box::new(Tether { particle: 3 })).unwrap();
    let mut rk4 = Rk4::default();
    sys.step(&mut rk4, 1e-3).unwrap();
    // Removing particle 1 leaves the tether pointing at particle 3 of a 3-particle system.
    let expected = SystemError::Force {
        index,
        source: ForceError::ParticleOutOfRange { force: "tether".into(), element: 0, particle: 3, n_particles: 3 },
    };
    assert_eq!(sys.remove_particles(&[1]), Err(expected.clone()));
    // Stepping such a system is an error, not an out-of-bounds panic, and changes nothing.
    let before = snapshot(&sys);
    assert_eq!(sys.step(&mut rk4, 1e-3), Err(StepError::System(expected)));
    assert_eq!(snapshot(&sys), before);
}

#[test]
fn force_left_pointing_past_the_end_is_an_error() {
    stale_force_after_removal::<2>();
    stale_force_after_removal::<3>();
}
