//! Bad force input is rejected by `ParticleSystem::add_force` with
//! `SystemError::Force { index, source }` naming the element and the particle, and nothing is
//! added: the force list, the Jacobian pattern and the state stay as they were.

use stiff::assembly::JacobianWriter;
use stiff::force::{
    AnchorSpring, AnchorSprings, Coulomb, Drag, Force, ForceError, ForceProperties, Gravitation, Gravity,
    HookeanSpring, HookeanSprings, UserForce, ZeroLengthSpring, ZeroLengthSprings,
};
use stiff::model::SystemError;
use stiff::prelude::ParticleSystem;

/// Four free particles on a line with one valid force already added (so the rejected force
/// would be index 1).
fn base<const D: usize>() -> ParticleSystem<D> {
    let mut sys = ParticleSystem::<D>::new();
    for p in 0..4 {
        let mut x = [0.0; D];
        x[0] = p as f64;
        sys.add_particle(x, [0.0; D], 1.0).unwrap();
    }
    sys.add_force(Box::new(Drag::<D>::new(0.1))).unwrap();
    sys
}

fn hookean(i: usize, j: usize, stiffness: f64, rest_length: f64, damping: f64) -> HookeanSprings {
    let good = HookeanSpring { i: 0, j: 1, stiffness: 1.0, rest_length: 1.0, damping: 0.0 };
    HookeanSprings::from_springs(vec![good, HookeanSpring { i, j, stiffness, rest_length, damping }])
}

fn zero_length(i: usize, j: usize, stiffness: f64) -> ZeroLengthSprings {
    let good = ZeroLengthSpring { i: 0, j: 1, stiffness: 1.0 };
    ZeroLengthSprings::from_springs(vec![good, ZeroLengthSpring { i, j, stiffness }])
}

fn anchor<const D: usize>(particle: usize, stiffness: f64, c0: f64) -> AnchorSprings<D> {
    let good = AnchorSpring { particle: 0, anchor: [0.0; D], stiffness: 1.0 };
    let mut anchor = [0.0; D];
    anchor[0] = c0;
    AnchorSprings::from_springs(vec![good, AnchorSpring { particle, anchor, stiffness }])
}

fn invalid(force: &str, element: usize, parameter: &'static str, value: f64) -> ForceError {
    let requirement = match parameter {
        "g" | "wind" | "anchor" | "charge" => "finite",
        _ => ">= 0",
    };
    ForceError::InvalidParameter { force: force.into(), element, parameter, value, requirement }
}

fn out_of_range(force: &str, element: usize, particle: usize) -> ForceError {
    ForceError::ParticleOutOfRange { force: force.into(), element, particle, n_particles: 4 }
}

/// Every bad force with the error it must produce.
fn cases<const D: usize>() -> Vec<(Box<dyn Force<D>>, ForceError)> {
    let hk = "hookean springs";
    let zl = "zero-length springs";
    let an = "anchor springs";
    let nan = f64::NAN;
    let mut g = [0.0; D];
    g[D - 1] = nan;
    let user_jacobian = |blocks: Vec<(usize, usize)>| {
        UserForce::<D>::new("my force", |_, _| {}).with_jacobian(blocks, |_, _: &mut JacobianWriter<'_, D>| {})
    };
    vec![
        (Box::new(hookean(1, 7, 1.0, 1.0, 0.0)), out_of_range(hk, 1, 7)),
        (Box::new(hookean(9, 1, 1.0, 1.0, 0.0)), out_of_range(hk, 1, 9)),
        (
            Box::new(hookean(2, 2, 1.0, 1.0, 0.0)),
            ForceError::SelfInteraction { force: hk.into(), element: 1, particle: 2 },
        ),
        (Box::new(hookean(1, 2, -1.0, 1.0, 0.0)), invalid(hk, 1, "stiffness", -1.0)),
        (Box::new(hookean(1, 2, 1.0, -0.5, 0.0)), invalid(hk, 1, "rest_length", -0.5)),
        (Box::new(hookean(1, 2, 1.0, nan, 0.0)), invalid(hk, 1, "rest_length", nan)),
        (Box::new(hookean(1, 2, 1.0, 1.0, -2.0)), invalid(hk, 1, "damping", -2.0)),
        (Box::new(hookean(1, 2, f64::INFINITY, 1.0, 0.0)), invalid(hk, 1, "stiffness", f64::INFINITY)),
        (Box::new(zero_length(3, 4, 1.0)), out_of_range(zl, 1, 4)),
        (Box::new(zero_length(3, 3, 1.0)), ForceError::SelfInteraction { force: zl.into(), element: 1, particle: 3 }),
        (Box::new(zero_length(1, 3, -1.0)), invalid(zl, 1, "stiffness", -1.0)),
        (Box::new(anchor::<D>(5, 1.0, 0.0)), out_of_range(an, 1, 5)),
        (Box::new(anchor::<D>(1, -3.0, 0.0)), invalid(an, 1, "stiffness", -3.0)),
        (Box::new(anchor::<D>(1, 1.0, nan)), invalid(an, 1, "anchor", nan)),
        (Box::new(Drag::<D>::new(-1.0)), invalid("drag", 0, "coefficient", -1.0)),
        (Box::new(Drag::<D>::new(1.0).with_wind(g)), invalid("drag", 0, "wind", nan)),
        (Box::new(Gravity::new(g)), invalid("gravity", D - 1, "g", nan)),
        (Box::new(Gravitation::new(1.0, -0.1)), invalid("gravitation", 0, "softening", -0.1)),
        (Box::new(Gravitation::new(-1.0, 0.1)), invalid("gravitation", 0, "g_constant", -1.0)),
        (Box::new(Gravitation::new(1.0, 0.1).among(vec![0, 2, 4])), out_of_range("gravitation", 2, 4)),
        (
            Box::new(Gravitation::new(1.0, 0.1).among(vec![0, 2, 0])),
            ForceError::DuplicateParticle { force: "gravitation".into(), element: 2, particle: 0 },
        ),
        (
            Box::new(Coulomb::new(1.0, 0.1, vec![1.0, -1.0, 0.0])),
            ForceError::CountMismatch { force: "coulomb".into(), quantity: "charges", expected: 4, found: 3 },
        ),
        (Box::new(Coulomb::new(1.0, 0.1, vec![1.0, -1.0, 0.0, nan])), invalid("coulomb", 3, "charge", nan)),
        (Box::new(Coulomb::new(1.0, -1e-3, vec![0.0; 4])), invalid("coulomb", 0, "softening", -1e-3)),
        (Box::new(Coulomb::new(nan, 0.1, vec![0.0; 4])), invalid("coulomb", 0, "k_e", nan)),
        (Box::new(user_jacobian(vec![(0, 1), (1, 6)])), out_of_range("my force", 1, 6)),
        (
            Box::new(
                UserForce::<D>::new("my force", |_, _| {})
                    .with_potential(|_| 0.0)
                    .with_properties(ForceProperties { velocity_dependent: true, ..Default::default() }),
            ),
            ForceError::InconsistentProperties {
                force: "my force".into(),
                reason: "a potential U(x) was given, but the force is declared velocity- or time-dependent",
            },
        ),
    ]
}

/// NaN is not equal to itself, so compare errors through their Debug text.
fn same(a: &SystemError, b: &SystemError) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn check<const D: usize>() {
    for (case, (force, expected)) in cases::<D>().into_iter().enumerate() {
        let mut sys = base::<D>();
        let _ = sys.jacobians();
        let (builds, version, state) =
            (sys.model().pattern_builds(), sys.model().topology_version(), sys.state().clone());
        let err = sys.add_force(force).expect_err("bad force accepted");
        let want = SystemError::Force { index: 1, source: expected };
        assert!(same(&err, &want), "D = {D}, case {case}: got {err:?}, expected {want:?}");
        // The message names the force index, the element and the particle or parameter.
        let msg = err.to_string();
        assert!(msg.starts_with("force 1: "), "{msg}");
        assert_eq!(sys.model().forces().len(), 1, "case {case}: nothing is added");
        assert_eq!(sys.model().topology_version(), version, "case {case}: topology untouched");
        assert_eq!(sys.state(), &state);
        let _ = sys.jacobians();
        assert_eq!(sys.model().pattern_builds(), builds, "case {case}: the pattern is not rebuilt");
        // The slot is still free for a good force.
        assert_eq!(sys.add_force(Box::new(Drag::<D>::new(0.1))), Ok(1));
    }
}

#[test]
fn bad_forces_are_rejected_with_the_element_and_particle_and_nothing_is_added() {
    check::<2>();
    check::<3>();
}

#[test]
fn error_messages_name_element_and_particle() {
    let mut sys = base::<3>();
    let err = sys.add_force(Box::new(hookean(1, 7, 1.0, 1.0, 0.0))).unwrap_err();
    assert_eq!(
        err.to_string(),
        "force 1: hookean springs: element 1 refers to particle 7, but the system has 4 particles"
    );
    let err = sys.add_force(Box::new(Coulomb::new(1.0, 0.0, vec![1.0]))).unwrap_err();
    assert_eq!(err.to_string(), "force 1: coulomb: charges has 1 entries, but the system has 4 particles");
}
