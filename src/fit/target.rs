//! A recorded motion to fit: the frames `stiff run SCENE --frames DIR` writes (or any
//! directory of `frame_NNNNN.ply` files in that layout), read back into
//! [`TrajectoryTargets`] on the step grid of a [`GradientRun`].
//!
//! **Which files.** Of the frame formats ([`crate::frames`]), the PLY sequence is the one read:
//! it is the only one that carries the time of every frame (a `comment time` line) and the
//! velocities, it is plain text that needs no optional feature (the `.vtp` files need `vtk`,
//! which a library user does not compile by default), and its numbers are written in Rust's
//! shortest round-trip form, so the positions read are bit for bit the positions simulated.
//! OBJ has neither times nor velocities; the `.pvd` index only repeats the times. The parser is
//! the frames module's own ([`crate::frames::read_ply`]), given text read here with a bound.
//!
//! **Bounds.** Reading never trusts the directory: only regular files named
//! `frame_<digits>.ply` are read (others are ignored, so the OBJ, VTK and obstacle files of the
//! same run do not disturb), at most [`TargetLimits::max_frames`] of them, each at most
//! [`TargetLimits::max_frame_bytes`] and all together at most
//! [`TargetLimits::max_total_bytes`] (checked before and while reading, so a file that grows or
//! a device behind a link cannot exhaust memory). Every frame must have the same number of
//! particles, finite coordinates and a time later than the frame before. Mapping the frames onto
//! a run ([`RecordedMotion::targets`]) checks the particle count against the system, that every
//! time lies on the step grid t₀ + n·h (to 10⁻⁶·h), and that the run stays under a step limit.

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::frames::parse_ply;
use crate::gradient::{TargetFrame, TrajectoryTargets};
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

use super::TargetError;

/// Bounds on reading a recorded motion. Plain data; every field's default is in its doc.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct TargetLimits {
    /// Most frame files (default 100 000).
    pub max_frames: usize,
    /// Largest frame file in bytes (default 256 MiB: a PLY line of a particle is about 100
    /// bytes, so about 2.5 million particles).
    pub max_frame_bytes: u64,
    /// Largest total of all frame files in bytes (default 2 GiB); the frames read take about
    /// as much memory as their text.
    pub max_total_bytes: u64,
}

impl Default for TargetLimits {
    fn default() -> Self {
        Self { max_frames: 100_000, max_frame_bytes: 256 << 20, max_total_bytes: 2 << 30 }
    }
}

chainable_setters!(TargetLimits { max_frames: usize, max_frame_bytes: u64, max_total_bytes: u64 });

/// One recorded frame: a time and every particle's position and velocity, in 3D (a planar
/// recording has z = 0).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedFrame {
    /// The file it was read from (empty for frames built in memory).
    pub file: PathBuf,
    /// Time in s.
    pub time: f64,
    /// Positions in m.
    pub positions: Vec<[f64; 3]>,
    /// Velocities in m/s (zero where the file has none).
    pub velocities: Vec<[f64; 3]>,
}

/// A recorded motion: frames with strictly increasing times, all of the same particle count,
/// every coordinate finite.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedMotion {
    frames: Vec<RecordedFrame>,
}

/// The name `frame_<digits>.ply` gives its number.
fn frame_number(name: &str) -> Option<u64> {
    let digits = name.strip_prefix("frame_")?.strip_suffix(".ply")?;
    if digits.is_empty() || digits.len() > 18 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// The text of `file`, at most `limit` bytes (or [`TargetError::FileTooLarge`]).
fn read_bounded(file: &Path, limit: u64) -> Result<String, TargetError> {
    let io = |source| TargetError::Io { file: file.to_path_buf(), source };
    let f = std::fs::File::open(file).map_err(io)?;
    let metadata = f.metadata().map_err(io)?;
    if !metadata.is_file() {
        return Err(TargetError::NotAFile { file: file.to_path_buf() });
    }
    if metadata.len() > limit {
        return Err(TargetError::FileTooLarge { file: file.to_path_buf(), bytes: metadata.len(), limit });
    }
    let mut bytes = Vec::with_capacity(metadata.len() as usize);
    // One byte past the limit shows a file that grew while it was read.
    f.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(TargetError::FileTooLarge { file: file.to_path_buf(), bytes: bytes.len() as u64, limit });
    }
    String::from_utf8(bytes).map_err(|_| TargetError::NotText { file: file.to_path_buf() })
}

impl RecordedMotion {
    /// Reads the `frame_NNNNN.ply` files of `dir`, in the order of their numbers.
    ///
    /// # Errors
    /// A directory that cannot be listed, no frame file, more frames or bytes than `limits`
    /// allow, a frame file that is not a regular file, not UTF-8 or not PLY
    /// ([`TargetError::Frame`] names the line), and the checks of [`RecordedMotion::new`].
    pub fn read_dir(dir: &Path, limits: &TargetLimits) -> Result<Self, TargetError> {
        let io = |source| TargetError::Io { file: dir.to_path_buf(), source };
        let mut files: Vec<(u64, PathBuf)> = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(io)? {
            let entry = entry.map_err(io)?;
            let Some(number) = entry.file_name().to_str().and_then(frame_number) else { continue };
            if files.len() == limits.max_frames {
                return Err(TargetError::TooManyFrames { dir: dir.to_path_buf(), limit: limits.max_frames });
            }
            files.push((number, entry.path()));
        }
        if files.is_empty() {
            return Err(TargetError::NoFrames { dir: dir.to_path_buf() });
        }
        files.sort();
        let mut frames = Vec::with_capacity(files.len());
        let mut total = 0u64;
        for (_, file) in files {
            let left = limits.max_total_bytes.saturating_sub(total);
            let text = match read_bounded(&file, limits.max_frame_bytes.min(left)) {
                Err(TargetError::FileTooLarge { bytes, .. }) if limits.max_frame_bytes > left => {
                    return Err(TargetError::TotalTooLarge {
                        dir: dir.to_path_buf(),
                        bytes: total + bytes,
                        limit: limits.max_total_bytes,
                    })
                }
                other => other?,
            };
            total += text.len() as u64;
            let (frame, _) = parse_ply(&file, &text).map_err(|source| TargetError::Frame { source })?;
            frames.push(RecordedFrame {
                file,
                time: frame.time,
                positions: frame.positions,
                velocities: frame.velocities,
            });
        }
        Self::new(frames)
    }

    /// A motion from frames in memory.
    ///
    /// # Errors
    /// No frame, a frame without particles, frames of different particle counts, velocities
    /// not one per particle, a non-finite time or coordinate, times not strictly increasing.
    pub fn new(frames: Vec<RecordedFrame>) -> Result<Self, TargetError> {
        let Some(first) = frames.first() else { return Err(TargetError::NoFrames { dir: PathBuf::new() }) };
        let n = first.positions.len();
        let mut previous: Option<f64> = None;
        for f in &frames {
            let file = || f.file.clone();
            if f.positions.is_empty() {
                return Err(TargetError::NoParticles { file: file() });
            }
            if f.positions.len() != n {
                return Err(TargetError::ParticleCountChanges { file: file(), first: n, found: f.positions.len() });
            }
            if f.velocities.len() != n {
                return Err(TargetError::VelocityCount { file: file(), particles: n, found: f.velocities.len() });
            }
            if !f.time.is_finite() {
                return Err(TargetError::NonFinite { file: file(), particle: None, quantity: "time", value: f.time });
            }
            for (quantity, values) in [("position", &f.positions), ("velocity", &f.velocities)] {
                if let Some((p, c)) =
                    values.iter().enumerate().find_map(|(p, x)| x.iter().find(|c| !c.is_finite()).map(|c| (p, *c)))
                {
                    return Err(TargetError::NonFinite { file: file(), particle: Some(p), quantity, value: c });
                }
            }
            if let Some(t) = previous {
                if f.time <= t {
                    return Err(TargetError::TimeNotIncreasing { file: file(), time: f.time, previous: t });
                }
            }
            previous = Some(f.time);
        }
        Ok(Self { frames })
    }

    /// The frames, in time order.
    pub fn frames(&self) -> &[RecordedFrame] {
        &self.frames
    }

    /// Number of particles of every frame.
    pub fn particles(&self) -> usize {
        self.frames[0].positions.len()
    }

    /// The frames as targets of a run of steps of `h` from the system's current time t₀:
    /// frame at time t observes state n = round((t − t₀)/h), which must lie within 10⁻⁶·h of
    /// t₀ + n·h (the recorded times are sums of the same steps, accurate to far less). The
    /// free particles of `sys` are observed (pinned and kinematic ones move as the scene says,
    /// whatever the parameters). Returns the targets and the number of steps N of the run
    /// (the last frame's n).
    ///
    /// # Errors
    /// A particle count other than the system's, z ≠ 0 in a planar system, a time before t₀
    /// or off the step grid, two frames on one step, N above `max_steps`, h not positive and
    /// finite.
    pub fn targets<const D: usize>(
        &self,
        sys: &ParticleSystem<D>,
        h: f64,
        max_steps: usize,
    ) -> Result<(TrajectoryTargets<D>, usize), TargetError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(TargetError::InvalidStep { h });
        }
        let t0 = sys.time();
        let mut out = Vec::with_capacity(self.frames.len());
        let mut last: Option<usize> = None;
        for f in &self.frames {
            let file = || f.file.clone();
            if f.positions.len() != sys.len() {
                return Err(TargetError::ParticleCount { file: file(), expected: sys.len(), found: f.positions.len() });
            }
            let steps = (f.time - t0) / h;
            let n = steps.round();
            if n < 0.0 {
                return Err(TargetError::BeforeStart { file: file(), time: f.time, start: t0 });
            }
            if (steps - n).abs() > 1e-6 {
                return Err(TargetError::OffGrid { file: file(), time: f.time, start: t0, h });
            }
            if n > max_steps as f64 {
                return Err(TargetError::TooManySteps { file: file(), steps: n, limit: max_steps });
            }
            let n = n as usize;
            if last == Some(n) {
                return Err(TargetError::SameStep { file: file(), step: n });
            }
            last = Some(n);
            let lower = |values: &[[f64; 3]], quantity: &'static str| -> Result<Vec<[f64; D]>, TargetError> {
                values
                    .iter()
                    .enumerate()
                    .map(|(p, x)| match x[D.min(3)..].iter().find(|&&c| c != 0.0) {
                        Some(&c) => Err(TargetError::NotPlanar { file: file(), particle: p, quantity, value: c }),
                        None => Ok(std::array::from_fn(|r| x[r])),
                    })
                    .collect()
            };
            out.push(TargetFrame {
                step: n,
                positions: lower(&f.positions, "position")?,
                velocities: Some(lower(&f.velocities, "velocity")?),
            });
        }
        let steps = last.unwrap_or(0);
        let free = sys.model().kinds().iter().enumerate().filter(|(_, k)| k.is_free()).map(|(i, _)| i).collect();
        Ok((TrajectoryTargets::new(out).observing(free), steps))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names() {
        assert_eq!(frame_number("frame_00012.ply"), Some(12));
        assert_eq!(frame_number("frame_00012.obj"), None);
        assert_eq!(frame_number("frame_.ply"), None);
        assert_eq!(frame_number("frame_-1.ply"), None);
        assert_eq!(frame_number("frame_9999999999999999999999.ply"), None);
    }
}
