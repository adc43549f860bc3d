//! Reading `/dev/zero` as a scene grew to 4.1 GB before the error: the whole input was read
//! into memory first, without a bound. Scene files are now read with a size limit
//! (`DEFAULT_MAX_SCENE_BYTES`, or the caller's), and reading stops at the first chunk that
//! does not start like a JSON object; text that is not UTF-8 is an error with its line.

use std::path::PathBuf;

use stiff::scene::{read_scene_text, SceneErrorKind, SceneFile, DEFAULT_MAX_SCENE_BYTES};

fn scratch(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("regressions");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn an_endless_device_is_refused_after_one_chunk() {
    let zero = std::path::Path::new("/dev/zero");
    if !zero.exists() {
        return;
    }
    let err = read_scene_text(zero, DEFAULT_MAX_SCENE_BYTES).expect_err("refused");
    assert!(matches!(*err.kind(), SceneErrorKind::NotJson { byte: 0, offset: 0 }), "{err}");
    let err = SceneFile::from_path(zero).expect_err("refused");
    assert!(err.to_string().contains("does not start with `{`"), "{err}");
}

#[test]
fn a_file_above_the_limit_is_refused_before_reading() {
    let text = format!("{{\"dimension\": 3, \"description\": \"{}\"}}", "x".repeat(5000));
    let path = scratch("large.json", text.as_bytes());
    let err = read_scene_text(&path, 1000).expect_err("refused");
    assert!(matches!(*err.kind(), SceneErrorKind::TooLarge { limit: 1000, .. }), "{err}");
    assert!(err.to_string().contains("--max-scene-bytes"), "{err}");
    assert_eq!(read_scene_text(&path, 10_000).unwrap(), text);
}

#[test]
fn binary_and_non_utf8_text_are_refused_with_their_place() {
    let path = scratch("binary.json", b"  \n\x7fELF\x02\x01");
    let err = read_scene_text(&path, 1000).err().unwrap();
    assert!(matches!(*err.kind(), SceneErrorKind::NotJson { byte: 0x7f, offset: 3 }), "{err}");
    let path = scratch("latin1.json", b"{\"dimension\": 3,\n \"description\": \"caf\xe9\"}");
    let err = read_scene_text(&path, 1000).err().unwrap();
    assert!(matches!(*err.kind(), SceneErrorKind::NotUtf8), "{err}");
    let loc = err.location().unwrap();
    assert_eq!((loc.line, loc.column), (2, 21), "{err}");
    // A byte-order mark and white space before the object are fine.
    let path = scratch("bom.json", b"\xef\xbb\xbf \n{}");
    assert_eq!(read_scene_text(&path, 1000).unwrap(), "\u{feff} \n{}");
}
