//! A free particle of mass 1e-320 (positive and finite, but subnormal) was accepted; 1/m is
//! infinite, so the first step failed with a non-finite force and the hint "the step size is
//! probably above the stability limit: try a smaller --dt" — the mass was the cause. Scene
//! masses must now be at least `MIN_MASS` (the smallest normal f64), with an error that says so.

use stiff::scene::{load_str, SceneErrorKind, MIN_MASS};

fn scene(mass: &str) -> String {
    format!(
        r#"{{"dimension": 2,
  "particles": [{{"position": [0, 0], "mass": {mass}}}],
  "run": {{"integrator": "rk4", "dt": 0.01, "t_end": 0.1}}}}"#
    )
}

#[test]
fn a_mass_whose_reciprocal_overflows_is_rejected() {
    for mass in ["1e-320", "4.9e-324", "2.2e-308"] {
        let err = load_str(&scene(mass)).err().expect("rejected");
        assert!(matches!(*err.kind(), SceneErrorKind::MassTooSmall { particle: 0, .. }), "{mass}: {err}");
        assert_eq!(err.path().to_string(), "particles[0].mass");
        assert_eq!(err.location().map(|l| l.line), Some(2), "{err}");
        assert!(err.to_string().contains("1/m would overflow"), "{err}");
    }
    assert!((1.0 / MIN_MASS).is_finite());
    load_str(&scene("2.3e-308")).unwrap();
}
