//! The force kernel of [`super::HookeanSprings`]: the springs packed as a structure of arrays
//! (32-bit endpoints: 32 bytes a spring), on one thread or on rayon's pool with bitwise
//! identical results.
//!
//! One pass per spring: d = x_i − x_j, u = v_i − v_j, ℓ = |d|, one division 1/ℓ, the scale
//! s = (k(ℓ − L) + k_d (u·d)/ℓ)/ℓ, then f_i −= s·d, f_j += s·d in spring order. A chunked
//! variant (gather the differences into lane arrays, packed square roots and divisions, then
//! scatter) was measured slower on the development machine (12.6 against 9.6 ns a spring on
//! the 64×64 cloth): the kernel is bound by the indexed loads and stores, not the divider.
//!
//! **Parallel evaluation.** The particles are split into contiguous blocks, one per task; a
//! block's task evaluates every spring with an endpoint in the block (those crossing into
//! another block are evaluated by both) and adds only to its own particles. Each particle thus
//! receives the same terms, computed the same way, in the same order (spring index order) as
//! in the sequential loop: the result is bitwise identical whatever the number of blocks.
//! The springs touching a block are kept as runs of consecutive indices, so a mesh laid out
//! row by row (the cloth) gives a few long runs per block.

use std::ops::Range;

use super::{EvalContext, HookeanSpring};

/// Springs below which a set is evaluated on one thread even when rayon is allowed. Measured
/// on the 2-core development machine with `cargo bench --bench step` (the `springs ×2 cores`
/// lines): a rayon join costs some microseconds, and on 2 cores the parallel evaluation
/// overtakes the sequential one from a few thousand springs (the 16×16 cloth has 1 350).
pub(crate) const PARALLEL_MIN_SPRINGS: usize = 4096;

/// A contiguous block of particles and the springs with an endpoint in it.
#[derive(Clone, Debug)]
struct Block {
    // Read only by the parallel evaluation; the block plan itself is built either way.
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    particles: Range<usize>,
    runs: Vec<Range<usize>>,
}

/// The springs as a structure of arrays, for `n_particles` particles, with the parallel plan.
#[derive(Clone, Debug)]
pub(crate) struct PackedSprings {
    n_particles: usize,
    i: Vec<u32>,
    j: Vec<u32>,
    stiffness: Vec<f64>,
    rest_length: Vec<f64>,
    damping: Vec<f64>,
    damped: bool,
    /// Blocks for parallel evaluation (empty: sequential only).
    blocks: Vec<Block>,
}

impl PackedSprings {
    /// Packs `springs` for a system of `n_particles`, planning `n_blocks` blocks (≤ 1: none);
    /// `None` when particle indices do not fit the packed 32-bit endpoints.
    pub(crate) fn new(springs: &[HookeanSpring], n_particles: usize, n_blocks: usize) -> Option<Self> {
        if u32::try_from(n_particles).is_err() {
            return None;
        }
        let mut p = Self {
            n_particles,
            i: springs.iter().map(|s| s.i as u32).collect(),
            j: springs.iter().map(|s| s.j as u32).collect(),
            stiffness: springs.iter().map(|s| s.stiffness).collect(),
            rest_length: springs.iter().map(|s| s.rest_length).collect(),
            damping: springs.iter().map(|s| s.damping).collect(),
            damped: springs.iter().any(|s| s.damping != 0.0),
            blocks: Vec::new(),
        };
        if effective_blocks(n_particles, n_blocks) > 1 {
            p.blocks = plan_blocks(&p.i, &p.j, n_particles, n_blocks);
        }
        Some(p)
    }

    /// True when this packing serves a system of `n_particles` with `n_blocks` blocks.
    pub(crate) fn fits(&self, n_particles: usize, n_blocks: usize) -> bool {
        let planned = if self.blocks.is_empty() { 1 } else { self.blocks.len() };
        self.n_particles == n_particles && planned == effective_blocks(n_particles, n_blocks)
    }

    /// Number of springs.
    pub(crate) fn len(&self) -> usize {
        self.i.len()
    }

    /// Adds every spring's force to `f` and, when given, its damper's force to `f_nc`; on
    /// rayon's pool when `parallel` and a plan exists.
    pub(crate) fn add_forces<const D: usize>(
        &self,
        ctx: &EvalContext<'_, D>,
        f: &mut [[f64; D]],
        f_nc: Option<&mut [[f64; D]]>,
        parallel: bool,
    ) {
        let f_nc = if self.damped { f_nc } else { None };
        #[cfg(feature = "rayon")]
        if parallel && !self.blocks.is_empty() {
            return self.add_blocks(ctx, &self.blocks, f, f_nc);
        }
        let _ = parallel;
        self.add_range::<D, false>(ctx, 0..self.len(), 0, f, f_nc);
    }

    /// Evaluates `blocks` (whose particles start at `f`'s first element), halving the list
    /// over `rayon::join` down to single blocks.
    #[cfg(feature = "rayon")]
    fn add_blocks<const D: usize>(
        &self,
        ctx: &EvalContext<'_, D>,
        blocks: &[Block],
        f: &mut [[f64; D]],
        mut f_nc: Option<&mut [[f64; D]]>,
    ) {
        let first = blocks[0].particles.start;
        if let [block] = blocks {
            for run in &block.runs {
                let nc = f_nc.as_deref_mut();
                self.add_range::<D, true>(ctx, run.clone(), first, f, nc);
            }
            return;
        }
        let mid = blocks.len() / 2;
        let split = blocks[mid].particles.start - first;
        let (f_lo, f_hi) = f.split_at_mut(split);
        let (nc_lo, nc_hi) = match f_nc {
            Some(nc) => {
                let (a, b) = nc.split_at_mut(split);
                (Some(a), Some(b))
            }
            None => (None, None),
        };
        rayon::join(
            || self.add_blocks(ctx, &blocks[..mid], f_lo, nc_lo),
            || self.add_blocks(ctx, &blocks[mid..], f_hi, nc_hi),
        );
    }

    /// Springs `range`, adding to the particles `offset..offset + f.len()` (`f[0]` is particle
    /// `offset`); with `WINDOW`, endpoints outside that window are skipped, else every endpoint
    /// is inside (`offset` = 0 and `f` covers all particles).
    #[inline]
    fn add_range<const D: usize, const WINDOW: bool>(
        &self,
        ctx: &EvalContext<'_, D>,
        range: Range<usize>,
        offset: usize,
        f: &mut [[f64; D]],
        mut f_nc: Option<&mut [[f64; D]]>,
    ) {
        let width = f.len();
        let (i, j) = (&self.i[range.clone()], &self.j[range.clone()]);
        let (k, rest, kd) = (&self.stiffness[range.clone()], &self.rest_length[range.clone()], &self.damping[range]);
        for e in 0..i.len() {
            let (a, b) = (i[e] as usize, j[e] as usize);
            let (xa, xb, va, vb) = (&ctx.x[a], &ctx.x[b], &ctx.v[a], &ctx.v[b]);
            let d: [f64; D] = std::array::from_fn(|r| xa[r] - xb[r]);
            let u: [f64; D] = std::array::from_fn(|r| va[r] - vb[r]);
            let l2: f64 = (0..D).map(|r| d[r] * d[r]).sum();
            if l2 == 0.0 {
                // Coincident endpoints: the direction is undefined and the force is taken as 0.
                continue;
            }
            let ud: f64 = (0..D).map(|r| u[r] * d[r]).sum();
            let l = l2.sqrt();
            let inv = 1.0 / l;
            let s = (k[e] * (l - rest[e]) + kd[e] * ud * inv) * inv;
            let w: [f64; D] = std::array::from_fn(|r| s * d[r]);
            let (pa, pb) = (a.wrapping_sub(offset), b.wrapping_sub(offset));
            let (in_a, in_b) = if WINDOW { (pa < width, pb < width) } else { (true, true) };
            if in_a {
                (0..D).for_each(|r| f[pa][r] -= w[r]);
            }
            if in_b {
                (0..D).for_each(|r| f[pb][r] += w[r]);
            }
            if let Some(nc) = f_nc.as_deref_mut() {
                let s_nc = kd[e] * ud * inv * inv;
                let w: [f64; D] = std::array::from_fn(|r| s_nc * d[r]);
                if in_a {
                    (0..D).for_each(|r| nc[pa][r] -= w[r]);
                }
                if in_b {
                    (0..D).for_each(|r| nc[pb][r] += w[r]);
                }
            }
        }
    }
}

/// Blocks a plan for `n_blocks` has: one when there are fewer particles than blocks.
fn effective_blocks(n_particles: usize, n_blocks: usize) -> usize {
    if n_blocks > 1 && n_particles >= n_blocks {
        n_blocks
    } else {
        1
    }
}

/// Splits `0..n` into `n_blocks` contiguous blocks of about equal size and lists, for each,
/// the runs of consecutive springs with an endpoint in it.
fn plan_blocks(i: &[u32], j: &[u32], n: usize, n_blocks: usize) -> Vec<Block> {
    let bounds: Vec<usize> = (0..=n_blocks).map(|b| b * n / n_blocks).collect();
    let block_of = |p: usize| bounds.partition_point(|&b| b <= p) - 1;
    let mut blocks: Vec<Block> =
        (0..n_blocks).map(|b| Block { particles: bounds[b]..bounds[b + 1], runs: Vec::new() }).collect();
    for (s, (&a, &b)) in i.iter().zip(j).enumerate() {
        let (ba, bb) = (block_of((a as usize).min(n - 1)), block_of((b as usize).min(n - 1)));
        for blk in [ba, bb] {
            let runs = &mut blocks[blk].runs;
            match runs.last_mut() {
                Some(run) if run.end == s + 1 || run.end == s => run.end = s + 1,
                _ => runs.push(s..s + 1),
            }
        }
    }
    blocks
}
