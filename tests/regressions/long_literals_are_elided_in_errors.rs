//! Errors quoted the file's text whole: a 200 MB number literal that overflows f64 was echoed
//! into the message (200 MB on stderr), and so were long strings that serde_json quotes
//! ("invalid type: string …"), unknown field names, keys on the error's path and unknown
//! integrator names. Quoted text is now elided in the middle beyond `MAX_ECHO_CHARS`
//! characters, parser messages beyond `MAX_MESSAGE_CHARS`.

use stiff::scene::{load_str, SceneErrorKind, MAX_ECHO_CHARS, MAX_MESSAGE_CHARS};

const LONG: usize = 1_000_000;

fn scene(mass: &str, integrator: &str) -> String {
    format!(
        r#"{{"dimension": 2, "particles": [{{"position": [0, 0], "mass": {mass}}}],
  "run": {{"integrator": "{integrator}", "dt": 0.01, "t_end": 0.1}}}}"#
    )
}

/// The message is short, and keeps the start of the offending text.
fn assert_short(text: &str, starts: &str) -> String {
    let err = load_str(text).err().expect("rejected");
    let message = err.to_string();
    assert!(message.len() < MAX_MESSAGE_CHARS + 200, "{} bytes: {}", message.len(), &message[..200]);
    assert!(message.contains(starts), "{message}");
    assert!(message.contains("bytes omitted"), "{message}");
    message
}

#[test]
fn an_overflowing_number_literal_is_elided() {
    let literal = format!("9{}", "0".repeat(LONG));
    let text = scene(&literal, "rk4");
    let err = load_str(&text).err().unwrap();
    let SceneErrorKind::NumberOutOfRange { literal: echoed } = err.kind() else { panic!("{err}") };
    assert!(echoed.chars().count() < MAX_ECHO_CHARS + 40, "{echoed}");
    assert!(echoed.starts_with("9000"), "{echoed}");
    assert_short(&text, "9000");
}

#[test]
fn long_strings_keys_and_names_are_elided() {
    let long = "x".repeat(LONG);
    // serde_json quotes a string where a number was expected.
    assert_short(&scene(&format!("\"{long}\""), "rk4"), "xxxx");
    // An unknown integrator name.
    assert_short(&scene("1", &long), "xxxx");
    // An unknown field, whose name is also the last key of the path.
    let text = format!(
        r#"{{"dimension": 2, "particles": [{{"position": [0, 0], "mass": 1, "{long}": 1}}],
  "run": {{"integrator": "rk4", "dt": 0.01, "t_end": 0.1}}}}"#
    );
    let message = assert_short(&text, "xxxx");
    assert!(message.len() < 2 * MAX_MESSAGE_CHARS, "{message}");
}
