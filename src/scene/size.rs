//! How big a scene is, and whether one that size fits in memory, checked before a generator
//! allocates it.
//!
//! The standard scenes' options report their size with checked arithmetic
//! (e.g. [`super::library::ClothOptions::size`]), so a size that overflows `usize` is caught
//! before any allocation, and [`SceneSize::check`] compares the memory a scene of that size
//! needs with what the machine has.

use std::fmt;

/// Particles and interactions (springs, anchors) of a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneSize {
    /// Number of particles.
    pub particles: usize,
    /// Number of springs and anchors.
    pub springs: usize,
}

/// Bytes per particle while a scene is generated, checked by building it and written: the
/// peaks of `stiff scene chain --n 1000000` (1e6 particles, 1e6 springs: 562 MB) and
/// `stiff scene cloth --n 1000` (1e6 particles, 5.99e6 springs: 1295 MB), solved for the two
/// per-item costs (414 and 147 B), rounded up.
pub const BYTES_PER_PARTICLE: u64 = 450;

/// Bytes per spring while a scene is generated, checked and written (see
/// [`BYTES_PER_PARTICLE`]).
pub const BYTES_PER_SPRING: u64 = 160;

/// A scene too large to generate.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SizeError {
    /// The number of particles or springs does not fit in a `usize`.
    #[error("{what} with {parameter} = {value} has more particles or springs than a usize can count")]
    Overflow {
        /// The scene ("cloth").
        what: &'static str,
        /// The size parameter ("n").
        parameter: &'static str,
        /// Its value.
        value: usize,
    },
    /// The scene needs more memory than is available.
    #[error(
        "{size} need about {} of memory, but {} is available",
        Bytes(*needed),
        Bytes(*available)
    )]
    OutOfMemory {
        /// The scene's size.
        size: SceneSize,
        /// Estimated bytes needed.
        needed: u64,
        /// Bytes available.
        available: u64,
    },
}

impl fmt::Display for SceneSize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} particles and {} springs", self.particles, self.springs)
    }
}

/// Bytes shown in GB or MB.
struct Bytes(u64);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0 >= 1 << 30 {
            write!(f, "{:.1} GiB", self.0 as f64 / (1u64 << 30) as f64)
        } else {
            write!(f, "{:.1} MiB", self.0 as f64 / (1u64 << 20) as f64)
        }
    }
}

impl SceneSize {
    /// Estimated peak bytes to generate, check and write a scene of this size:
    /// [`BYTES_PER_PARTICLE`]·particles + [`BYTES_PER_SPRING`]·springs (saturating).
    pub fn bytes(&self) -> u64 {
        (self.particles as u64)
            .saturating_mul(BYTES_PER_PARTICLE)
            .saturating_add((self.springs as u64).saturating_mul(BYTES_PER_SPRING))
    }

    /// Checks that [`SceneSize::bytes`] fits in `available` bytes (`None`: unknown, no check).
    pub fn check(&self, available: Option<u64>) -> Result<(), SizeError> {
        match available {
            Some(available) if self.bytes() > available => {
                Err(SizeError::OutOfMemory { size: *self, needed: self.bytes(), available })
            }
            _ => Ok(()),
        }
    }
}

/// Memory available to a new allocation, in bytes: `MemAvailable` of `/proc/meminfo` on
/// Linux, `None` where it cannot be read.
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_checked_against_the_memory_given() {
        let size = SceneSize { particles: 1000, springs: 2000 };
        assert_eq!(size.bytes(), 1000 * BYTES_PER_PARTICLE + 2000 * BYTES_PER_SPRING);
        assert!(size.check(Some(size.bytes())).is_ok());
        assert!(size.check(None).is_ok());
        let err = size.check(Some(1 << 19)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "1000 particles and 2000 springs need about 0.7 MiB of memory, but 0.5 MiB is available"
        );
        let huge = SceneSize { particles: usize::MAX, springs: usize::MAX };
        assert_eq!(huge.bytes(), u64::MAX);
    }
}
