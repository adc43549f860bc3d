//! The standard scenes: builders that return a [`ParticleSystem`](crate::system::ParticleSystem)
//! ([`Cloth`], [`Chain`], [`Jelly`], [`Bank`], in the prelude), and the same scenes as
//! [`SceneFile`]s (so they can be written out with `stiff scene`), each with an options struct
//! whose `Default` documents the standard parameters.
//!
//! - [`Cloth`] / [`hanging_cloth`]: n×n cloth pinned at two corners — the reference stiff scene;
//! - [`Chain`] / [`stiff_chain`]: a pinned chain with a known spectrum ([`chain_highest_frequency`]);
//! - [`Jelly`] / [`jelly_cube`]: a spinning, falling 3D lattice (free body: momentum is an invariant);
//! - [`Bank`] / [`oscillator_bank`]: independent anchored oscillators with an exact solution
//!   ([`OscillatorBank::exact`]);
//! - [`Drape`] / [`cloth_drape`]: a free cloth dropped onto a sphere on the ground (smooth contact).
//!
//! ```
//! use stiff::prelude::*;
//!
//! let cloth = Cloth::new(16).stiffness(1e6).bend_stiffness(1e6).build()?;
//! assert_eq!(cloth.len(), 256);
//! // The same cloth as a scene file, for `stiff run`.
//! let json = Cloth::new(16).stiffness(1e6).bend_stiffness(1e6).scene().to_json_string();
//! assert!(json.contains("\"dimension\": 3"));
//! # Ok::<(), stiff::scene::library::BuildError>(())
//! ```
//!
//! A builder goes through the scene file's checked construction, so a program and `stiff run`
//! on the written file step the same system, bit for bit. Tests, examples, the CLI and
//! benchmarks take their scenes from here ([`StandardScene`]).

mod chain;
mod cloth;
mod drape;
mod jelly;
mod oscillator_bank;
mod run_options;

pub use chain::{chain_highest_frequency, stiff_chain, Chain, ChainOptions};
pub use cloth::{hanging_cloth, Cloth, ClothOptions, ClothPins};
pub use drape::{cloth_drape, Drape, DrapeOptions};
pub use jelly::{jelly_cube, Jelly, JellyOptions};
pub use oscillator_bank::{oscillator_bank, Bank, BankOptions, OscillatorBank};
pub use run_options::RunOptions;

use super::error::SceneError;
use super::file::SceneFile;

/// The most particles a builder makes (a 1000×1000 cloth, a 100³ jelly): larger requests are a
/// [`BuildError::Size`] instead of an allocation that may not fit in memory.
pub const MAX_PARTICLES: usize = 1_000_000;

/// A standard scene that cannot be built as asked.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A size parameter outside its range.
    #[error("{scene}: {parameter} = {value} is outside {min}..={max}")]
    Size {
        /// The scene ("cloth", "chain", "jelly", "bank").
        scene: &'static str,
        /// The parameter ("n", "m").
        parameter: &'static str,
        /// The value asked for.
        value: usize,
        /// Smallest allowed value.
        min: usize,
        /// Largest allowed value.
        max: usize,
    },
    /// A number the scene's checked construction rejects; the path names the particle or
    /// spring as in the scene file.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

impl BuildError {
    fn check_size(
        scene: &'static str,
        parameter: &'static str,
        value: usize,
        min: usize,
        max: usize,
    ) -> Result<(), Self> {
        if (min..=max).contains(&value) {
            Ok(())
        } else {
            Err(Self::Size { scene, parameter, value, min, max })
        }
    }
}

/// The standard scenes by name (`stiff scene NAME`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StandardScene {
    /// [`hanging_cloth`], named `"cloth"`.
    HangingCloth,
    /// [`stiff_chain`], named `"chain"`.
    StiffChain,
    /// [`jelly_cube`], named `"jelly"`.
    JellyCube,
    /// [`oscillator_bank`], named `"bank"`.
    OscillatorBank,
    /// [`cloth_drape`], named `"drape"`.
    ClothDrape,
}

impl StandardScene {
    /// Every standard scene.
    pub const ALL: &'static [StandardScene] =
        &[Self::HangingCloth, Self::StiffChain, Self::JellyCube, Self::OscillatorBank, Self::ClothDrape];

    /// The short name.
    pub fn name(self) -> &'static str {
        match self {
            Self::HangingCloth => "cloth",
            Self::StiffChain => "chain",
            Self::JellyCube => "jelly",
            Self::OscillatorBank => "bank",
            Self::ClothDrape => "drape",
        }
    }

    /// Looks a scene up by its short name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|s| s.name() == name)
    }

    /// The scene with default options, except its size (`n` of the cloth, chain and bank, `m`
    /// of the jelly) when given.
    pub fn scene(self, size: Option<usize>) -> SceneFile {
        match self {
            Self::HangingCloth => {
                let d = ClothOptions::default();
                hanging_cloth(&ClothOptions { n: size.unwrap_or(d.n), ..d })
            }
            Self::StiffChain => {
                let d = ChainOptions::default();
                stiff_chain(&ChainOptions { n: size.unwrap_or(d.n), ..d })
            }
            Self::JellyCube => {
                let d = JellyOptions::default();
                jelly_cube(&JellyOptions { m: size.unwrap_or(d.m), ..d })
            }
            Self::OscillatorBank => {
                let d = BankOptions::default();
                oscillator_bank(&BankOptions { n: size.unwrap_or(d.n), ..d })
            }
            Self::ClothDrape => {
                let d = DrapeOptions::default();
                cloth_drape(&DrapeOptions { n: size.unwrap_or(d.n), ..d })
            }
        }
    }
}

/// `(0, …, 0, value)` with `dimension` components (gravity along the last axis).
fn last_axis(dimension: usize, value: f64) -> Vec<f64> {
    (0..dimension).map(|r| if r + 1 == dimension { value } else { 0.0 }).collect()
}
