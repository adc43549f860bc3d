//! Indexed PNG files (png crate) and animated GIFs (gif crate) in the fixed palette.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::canvas::Canvas;
use super::palette;
use crate::error::CliError;

fn write_error(file: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |source| CliError::Write { file: file.to_path_buf(), source }
}

fn draw_error(file: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::Plot { message: format!("{}: {e}", file.display()) }
}

/// Writes `canvas` as an 8-bit indexed PNG.
pub fn write_png(path: &Path, canvas: &Canvas) -> Result<(), CliError> {
    let file = File::create(path).map_err(write_error(path))?;
    let mut enc = png::Encoder::new(BufWriter::new(file), canvas.width as u32, canvas.height as u32);
    enc.set_color(png::ColorType::Indexed);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_palette(palette::flat());
    let mut w = enc.write_header().map_err(|e| draw_error(path, e))?;
    w.write_image_data(&canvas.pixels).map_err(|e| draw_error(path, e))?;
    w.finish().map_err(|e| draw_error(path, e))
}

/// An animated GIF being written frame by frame (global palette, loops forever).
pub struct Gif {
    path: PathBuf,
    encoder: gif::Encoder<BufWriter<File>>,
    delay: u16,
    size: (u16, u16),
}

impl Gif {
    /// Starts `path` for frames of `width` × `height` shown `delay_cs` hundredths of a second each.
    pub fn create(path: &Path, width: usize, height: usize, delay_cs: u16) -> Result<Self, CliError> {
        let (w, h) = (u16::try_from(width), u16::try_from(height));
        let (Ok(w), Ok(h)) = (w, h) else {
            return Err(draw_error(path, format!("{width}×{height} is too large for a GIF (at most 65535 a side)")));
        };
        let file = File::create(path).map_err(write_error(path))?;
        let mut encoder =
            gif::Encoder::new(BufWriter::new(file), w, h, &palette::flat()).map_err(|e| draw_error(path, e))?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(|e| draw_error(path, e))?;
        Ok(Self { path: path.to_path_buf(), encoder, delay: delay_cs, size: (w, h) })
    }

    /// Appends one frame; `hold` multiplies its display time (the last frame is held longer).
    pub fn push(&mut self, canvas: &Canvas, hold: u16) -> Result<(), CliError> {
        let frame = gif::Frame {
            width: self.size.0,
            height: self.size.1,
            delay: self.delay.saturating_mul(hold.max(1)),
            buffer: std::borrow::Cow::Borrowed(&canvas.pixels),
            ..gif::Frame::default()
        };
        self.encoder.write_frame(&frame).map_err(|e| draw_error(&self.path, e))
    }
}
