//! Bounds on the text of a scene file that error messages repeat.
//!
//! A hostile or broken file can hold a number literal, a key or a string of hundreds of
//! megabytes; an error that quotes it whole would copy it into memory and onto the terminal.
//! Quoted file text is elided in the middle beyond [`MAX_ECHO_CHARS`] characters, and a whole
//! message from the JSON parser (which quotes strings it did not expect) beyond
//! [`MAX_MESSAGE_CHARS`].

use std::borrow::Cow;

/// Longest literal, key or name from a file that an error quotes in full (characters).
pub const MAX_ECHO_CHARS: usize = 64;

/// Longest parser message an error keeps in full (characters).
pub const MAX_MESSAGE_CHARS: usize = 320;

/// A number as messages show it: plain between 10⁻⁴ and 10⁹ (`0.002`, `1500`), in exponent
/// form outside (`1e300`, `1e-320`), where Rust's `{}` would write hundreds of digits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e9).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// `text`, or its first and last characters around a note of how many bytes were left out,
/// when it has more than `max` characters. The result has at most `max` characters of `text`.
pub fn elide(text: &str, max: usize) -> Cow<'_, str> {
    // Only the first max + 1 characters are looked at: a 200 MB literal costs nothing here.
    if text.char_indices().nth(max).is_none() {
        return Cow::Borrowed(text);
    }
    let tail_chars = max / 4;
    let head_end = text.char_indices().nth(max - tail_chars).map_or(text.len(), |(i, _)| i);
    let tail_start = text.char_indices().rev().nth(tail_chars.saturating_sub(1)).map_or(0, |(i, _)| i);
    let tail_start = tail_start.max(head_end);
    let omitted = tail_start - head_end;
    Cow::Owned(format!("{}…({omitted} bytes omitted)…{}", &text[..head_end], &text[tail_start..]))
}

/// [`elide`] at [`MAX_ECHO_CHARS`], owned.
pub(crate) fn literal(text: &str) -> String {
    elide(text, MAX_ECHO_CHARS).into_owned()
}

/// [`elide`] at [`MAX_MESSAGE_CHARS`], owned.
pub(crate) fn message(text: &str) -> String {
    elide(text, MAX_MESSAGE_CHARS).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        let shown: Vec<String> = [0.002, 1500.0, 1e300, -1e-320, 0.0, f64::NAN, 1e9].map(|x| Num(x).to_string()).into();
        assert_eq!(shown, ["0.002", "1500", "1e300", "-1e-320", "0", "NaN", "1e9"]);
    }

    #[test]
    fn short_text_is_kept_and_long_text_elided_on_char_boundaries() {
        assert_eq!(elide("1e999", 8), "1e999");
        assert_eq!(elide("12345678", 8), "12345678");
        let long = "µ".repeat(1000);
        let e = elide(&long, 8);
        // 6 characters before, 2 after, 992 two-byte characters left out.
        assert_eq!(e, format!("{}…(1984 bytes omitted)…{}", "µ".repeat(6), "µ".repeat(2)));
    }
}
