//! The standard scenes, as [`SceneFile`]s (so they can be written out with `stiff scene`),
//! each with an options struct whose `Default` documents the standard parameters.
//!
//! - [`hanging_cloth`]: n×n cloth pinned at two corners — the reference stiff scene;
//! - [`stiff_chain`]: a pinned chain with a known spectrum ([`chain_highest_frequency`]);
//! - [`jelly_cube`]: a spinning, falling 3D lattice (free body: momentum is an invariant);
//! - [`oscillator_bank`]: independent anchored oscillators with an exact solution
//!   ([`OscillatorBank::exact`]);
//! - [`cloth_drape`]: a free cloth dropped onto a sphere on the ground (smooth contact).
//!
//! Tests, examples, the CLI and benchmarks take their scenes from here ([`StandardScene`]).

mod chain;
mod cloth;
mod drape;
mod jelly;
mod oscillator_bank;
mod run_options;

pub use chain::{chain_highest_frequency, stiff_chain, ChainOptions};
pub use cloth::{hanging_cloth, ClothOptions};
pub use drape::{cloth_drape, DrapeOptions};
pub use jelly::{jelly_cube, JellyOptions};
pub use oscillator_bank::{oscillator_bank, BankOptions, OscillatorBank};
pub use run_options::RunOptions;

use super::file::SceneFile;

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
