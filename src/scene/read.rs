//! Reading a scene file's text with a bound on its size.
//!
//! The whole text is needed (errors name lines and columns), so it is read into memory: at
//! most [`DEFAULT_MAX_SCENE_BYTES`] unless the caller allows more. Reading stops at the first
//! chunk that shows the input is not a JSON object (a binary file, `/dev/zero`), and a regular
//! file above the limit is refused before any of it is read.

use std::io::Read;
use std::path::Path;

use super::error::{SceneError, SceneErrorKind};
use super::path::{JsonPath, Location};

/// Default limit on the size of a scene file: 1 GiB (a 1000×1000 cloth is about 0.4 GiB).
pub const DEFAULT_MAX_SCENE_BYTES: u64 = 1 << 30;

const BOM: &str = "\u{feff}";

/// `text` without a leading UTF-8 byte-order mark (which some editors write; JSON has none).
pub(crate) fn without_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// The first byte that is not white space, after an optional byte-order mark, unless it opens
/// an object: `Some((byte, offset))` for a text that cannot be a scene.
fn not_an_object(bytes: &[u8]) -> Option<(u8, usize)> {
    let skip = if bytes.starts_with(BOM.as_bytes()) { BOM.len() } else { 0 };
    let (offset, &byte) = bytes.iter().enumerate().skip(skip).find(|(_, c)| !c.is_ascii_whitespace())?;
    (byte != b'{').then_some((byte, offset))
}

/// Reads the text of a scene file of at most `max_bytes` bytes.
///
/// Errors: the file cannot be read ([`SceneErrorKind::Read`]), is larger than `max_bytes`
/// ([`SceneErrorKind::TooLarge`]), does not start like a JSON object
/// ([`SceneErrorKind::NotJson`]) or is not UTF-8 ([`SceneErrorKind::NotUtf8`], with the line
/// and column of the first bad byte). Memory stays below `max_bytes` plus one read chunk.
pub fn read_scene_text(file: &Path, max_bytes: u64) -> Result<String, SceneError> {
    let read_error = |e| SceneError::read(file.to_path_buf(), e);
    let too_large = |bytes| {
        SceneError::at(JsonPath::root(), SceneErrorKind::TooLarge { file: file.to_path_buf(), bytes, limit: max_bytes })
    };
    let mut f = std::fs::File::open(file).map_err(read_error)?;
    let metadata = f.metadata().map_err(read_error)?;
    if metadata.is_file() && metadata.len() > max_bytes {
        return Err(too_large(metadata.len()));
    }
    let mut bytes = Vec::new();
    let mut chunk = vec![0u8; 1 << 16];
    let mut checked = false;
    loop {
        let n = match f.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(read_error(e)),
        };
        if bytes.len() as u64 + n as u64 > max_bytes {
            return Err(too_large(bytes.len() as u64 + n as u64));
        }
        bytes.extend_from_slice(&chunk[..n]);
        if !checked && bytes.iter().any(|c| !c.is_ascii_whitespace()) {
            checked = true;
            if let Some((byte, offset)) = not_an_object(&bytes) {
                return Err(SceneError::at(JsonPath::root(), SceneErrorKind::NotJson { byte, offset }));
            }
        }
    }
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = 1 + good.iter().filter(|&&c| c == b'\n').count();
        let line_start = good.iter().rposition(|&c| c == b'\n').map_or(0, |i| i + 1);
        let location = Location { line, column: good.len() - line_start + 1 };
        SceneError::at(JsonPath::root(), SceneErrorKind::NotUtf8).with_location(location)
    })
}
