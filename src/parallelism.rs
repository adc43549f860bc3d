//! One switch for every parallel loop of the crate (all-pairs forces, advection, the
//! benchmark suite's searches), below every layer so that each can use it.

/// Whether a loop over particles (or chunks of pairs) spreads its work over threads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Parallelism {
    /// One thread, in order.
    Sequential,
    /// Chunks on rayon's global pool (sequential when the crate is built without the `rayon`
    /// feature). Results are bitwise identical to [`Parallelism::Sequential`]: the chunks are
    /// fixed by the problem size, not by the thread count, and combined in order.
    Rayon,
}

impl Default for Parallelism {
    /// [`Parallelism::Rayon`] when the `rayon` feature is on, else [`Parallelism::Sequential`].
    fn default() -> Self {
        if cfg!(feature = "rayon") {
            Self::Rayon
        } else {
            Self::Sequential
        }
    }
}
