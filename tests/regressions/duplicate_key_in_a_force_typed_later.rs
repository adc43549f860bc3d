//! A force (or kinematic path) whose `"type"` is not its first key is buffered into a map
//! before its fields are read, and the map kept the last of two equal keys: `{"g": [0, 0, -1],
//! "type": "gravity", "g": [0, 0, -100]}` ran with g = −100 where the derived structs (used
//! when `"type"` comes first) reject a repeated field. The buffer now rejects it too.

use stiff::scene::{load_str, SceneErrorKind};

fn scene(force: &str) -> String {
    format!(
        r#"{{"dimension": 3, "particles": [{{"position": [0, 0, 0], "mass": 1}}], "forces": [{force}],
  "run": {{"integrator": "rk4", "dt": 0.01, "t_end": 0.1}}}}"#
    )
}

fn assert_duplicate(text: &str, field: &str) {
    let err = load_str(text).err().expect("a repeated field is rejected");
    assert!(matches!(err.kind(), SceneErrorKind::Syntax { .. }), "{err}");
    assert!(err.to_string().contains(&format!("duplicate field `{field}`")), "{err}");
    assert!(err.path().to_string().starts_with("forces[0]"), "{err}");
    assert!(err.location().is_some(), "{err}");
}

#[test]
fn a_repeated_field_is_rejected_wherever_the_type_is() {
    assert_duplicate(&scene(r#"{"g": [0, 0, -1], "type": "gravity", "g": [0, 0, -100]}"#), "g");
    assert_duplicate(&scene(r#"{"type": "gravity", "g": [0, 0, -1], "g": [0, 0, -100]}"#), "g");
    assert_duplicate(&scene(r#"{"coefficient": 1, "type": "drag", "type": "drag"}"#), "type");
    // One of each is fine in either order.
    load_str(&scene(r#"{"g": [0, 0, -1], "type": "gravity"}"#)).unwrap();
}

#[test]
fn a_repeated_field_of_a_kinematic_path_is_rejected() {
    let text = r#"{"dimension": 2, "particles": [{"position": [0, 0],
  "kinematic": {"velocity": [1, 0], "type": "linear", "velocity": [5, 0]}}],
  "run": {"integrator": "rk4", "dt": 0.01, "t_end": 0.1}}"#;
    let err = load_str(text).err().expect("rejected");
    assert!(err.to_string().contains("duplicate field `velocity`"), "{err}");
}
