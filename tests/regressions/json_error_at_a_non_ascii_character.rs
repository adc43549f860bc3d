//! A JSON syntax error at a non-ASCII character panicked in the error locator: serde_json's
//! column is a byte count, and the locator sliced the text at that byte, which can fall inside
//! a multi-byte character (`"mass": µ`, "smart quotes" around a key). A UTF-8 byte-order mark
//! before a valid scene failed the same way. The locator now works on bytes, and a leading
//! byte-order mark is skipped (editors on Windows write one; JSON has none).

use stiff::scene::{load_str, SceneErrorKind, SceneFile};

const SCENE: &str = r#"{
  "dimension": 2,
  "particles": [
    {"position": [0.0, 0.0], "pinned": true},
    {"position": [1.0, 0.0], "mass": 1.0}
  ],
  "forces": [{"type": "springs", "springs": [{"i": 0, "j": 1, "stiffness": 10.0}]}],
  "run": {"integrator": "rk4", "dt": 0.01, "t_end": 0.1}
}"#;

fn syntax_error_on_line(text: &str, line: usize) {
    let err = load_str(text).err().expect("rejected");
    assert!(matches!(err.kind(), SceneErrorKind::Syntax { .. }), "{err}");
    assert_eq!(err.location().map(|l| l.line), Some(line), "{err}");
}

#[test]
fn a_syntax_error_on_a_multibyte_character_is_located() {
    syntax_error_on_line(&SCENE.replacen("\"mass\": 1.0", "\"mass\": µ", 1), 5);
    syntax_error_on_line(&SCENE.replacen("\"mass\"", "“mass”", 1), 5);
    syntax_error_on_line(&SCENE.replacen("10.0", "10.0€", 1), 7);
    // Every byte position of a multi-byte character, and text made only of them.
    for bad in ["é", "€", "😀", "µµµµ"] {
        let text = SCENE.replacen("0.01", bad, 1);
        assert!(load_str(&text).is_err());
        assert!(load_str(bad).is_err());
    }
}

#[test]
fn a_byte_order_mark_before_a_scene_is_skipped() {
    let text = format!("\u{feff}{SCENE}");
    let scene = SceneFile::from_json_str(&text).unwrap();
    assert_eq!(scene.particles.len(), 2);
    let built = load_str(&text).unwrap();
    assert_eq!(built.dimension(), 2);
    // Errors after a BOM keep the line and column an editor shows (which hides the BOM).
    let bad = SCENE.replacen("\"mass\": 1.0", "\"mass\": -1.0", 1);
    let plain = load_str(&bad).err().unwrap();
    let err = load_str(&format!("\u{feff}{bad}")).err().unwrap();
    assert_eq!(err.location(), plain.location(), "{err}");
    let syntax = bad.replacen("1.0]", "1.0 1]", 1);
    let plain = load_str(&syntax).err().unwrap();
    let err = load_str(&format!("\u{feff}{syntax}")).err().unwrap();
    assert_eq!(err.location(), plain.location(), "{err}");
}
