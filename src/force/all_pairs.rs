//! The all-pairs sum shared by [`super::Gravitation`] and [`super::Coulomb`], in deterministic
//! chunks that run sequentially or on rayon's pool with bitwise identical results.
//!
//! The m participants' pairs (a, b), a < b, are split by rows a into C chunks of about equal
//! pair counts; C depends on m only, never on the thread count. Chunk c accumulates both
//! reactions of its pairs (Newton's third law: each pair is evaluated once) into its own buffer
//! over the participants a ≥ its first row; the buffers are then added into f participant by
//! participant in chunk order. Every floating-point operation thus happens in one fixed order,
//! whichever thread runs a chunk.

use std::sync::{Mutex, MutexGuard};

use crate::state::as_points_mut;

/// Most chunks of one sum (bounds the scratch to about ⅔·C·m points).
const MAX_CHUNKS: usize = 32;

/// Participants per chunk below which a sum is not split further (about 64²/2 pair
/// evaluations, some tens of microseconds: enough to amortise a rayon task).
const ROWS_PER_CHUNK: usize = 64;

pub use crate::parallelism::Parallelism;

/// Who takes part in an all-pairs sum: participant a is particle `list[a]` (or a), the pair
/// (a, b) has coefficient s_ab = coupling·w_a·w_b with w indexed by particle, and pairs are
/// Plummer-softened by ε² = `eps2`. Participants of weight 0 take no part.
#[derive(Clone, Copy)]
pub(crate) struct Participants<'a> {
    pub(crate) list: Option<&'a [usize]>,
    pub(crate) count: usize,
    pub(crate) weight: &'a [f64],
    pub(crate) coupling: f64,
    pub(crate) eps2: f64,
}

impl Participants<'_> {
    #[inline]
    fn particle(&self, a: usize) -> usize {
        match self.list {
            Some(l) => l[a],
            None => a,
        }
    }
}

/// Row boundaries of the chunks: chunk c holds rows `bounds[c]..bounds[c + 1]`.
struct ChunkPlan {
    chunks: usize,
    bounds: [usize; MAX_CHUNKS + 1],
}

impl ChunkPlan {
    /// Splits the rows of m participants into chunks of about m(m−1)/(2C) pairs each.
    fn new(m: usize) -> Self {
        let chunks = (m / ROWS_PER_CHUNK).clamp(1, MAX_CHUNKS);
        let mut bounds = [m; MAX_CHUNKS + 1];
        bounds[0] = 0;
        let total = m * m.saturating_sub(1) / 2;
        let (mut row, mut done) = (0, 0);
        for (c, bound) in bounds.iter_mut().enumerate().take(chunks).skip(1) {
            let target = total * c / chunks;
            while row < m && done < target {
                done += m - 1 - row;
                row += 1;
            }
            *bound = row;
        }
        Self { chunks, bounds }
    }

    /// Buffer length of chunk c: participants from its first row to the end.
    fn buffer_len(&self, m: usize, c: usize) -> usize {
        m - self.bounds[c]
    }
}

/// Scratch buffers of an all-pairs force (one per force, sized on first use, reused by every
/// evaluation). Cloning gives an empty scratch; all scratches compare equal, so the owning
/// force's `Clone` and `PartialEq` concern its parameters only.
#[derive(Default)]
pub(crate) struct PairScratch(Mutex<Vec<f64>>);

impl PairScratch {
    fn lock(&self) -> MutexGuard<'_, Vec<f64>> {
        // A panic inside an earlier evaluation leaves only stale numbers, which are overwritten.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl Clone for PairScratch {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl PartialEq for PairScratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for PairScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PairScratch")
    }
}

/// The softened inverse-square pair term: c = s_ab/s^{3/2} and r = x_j − x_i with
/// s = |r|² + ε², or `None` for a coincident pair without softening.
#[inline]
fn pair_term<const D: usize>(xi: &[f64; D], xj: &[f64; D], eps2: f64) -> Option<([f64; D], f64)> {
    let r: [f64; D] = std::array::from_fn(|k| xj[k] - xi[k]);
    let s = (0..D).map(|k| r[k] * r[k]).sum::<f64>() + eps2;
    (s > 0.0).then_some((r, s))
}

/// Accumulates the forces of the pairs with first row in `rows` into `buf` (indexed from the
/// chunk's first row).
fn chunk_forces<const D: usize>(p: &Participants<'_>, x: &[[f64; D]], rows: (usize, usize), buf: &mut [[f64; D]]) {
    let (lo, hi) = rows;
    buf.fill([0.0; D]);
    for a in lo..hi {
        let i = p.particle(a);
        let wi = p.coupling * p.weight[i];
        if wi == 0.0 {
            continue;
        }
        let mut acc = [0.0; D];
        for b in a + 1..p.count {
            let j = p.particle(b);
            let wj = p.weight[j];
            if wj == 0.0 {
                continue;
            }
            if let Some((r, s)) = pair_term(&x[i], &x[j], p.eps2) {
                let c = wi * wj / (s * s.sqrt());
                let fb = &mut buf[b - lo];
                for k in 0..D {
                    acc[k] += c * r[k];
                    fb[k] -= c * r[k];
                }
            }
        }
        let fa = &mut buf[a - lo];
        for k in 0..D {
            fa[k] += acc[k];
        }
    }
}

/// Σ over the pairs with first row in `rows` of −s_ab/√s.
fn chunk_energy<const D: usize>(p: &Participants<'_>, x: &[[f64; D]], rows: (usize, usize)) -> f64 {
    let mut u = 0.0;
    for a in rows.0..rows.1 {
        let i = p.particle(a);
        let wi = p.coupling * p.weight[i];
        if wi == 0.0 {
            continue;
        }
        for b in a + 1..p.count {
            let j = p.particle(b);
            let wj = p.weight[j];
            if wj == 0.0 {
                continue;
            }
            if let Some((_, s)) = pair_term(&x[i], &x[j], p.eps2) {
                u -= wi * wj / s.sqrt();
            }
        }
    }
    u
}

/// Runs `work(c)` for every chunk c, on rayon's pool or in order.
fn for_each_chunk<T: Send>(items: &mut [T], parallelism: Parallelism, work: impl Fn(usize, &mut T) + Sync) {
    match parallelism {
        #[cfg(feature = "rayon")]
        Parallelism::Rayon if items.len() > 1 => {
            use rayon::prelude::*;
            items.par_iter_mut().enumerate().for_each(|(c, item)| work(c, item));
        }
        _ => items.iter_mut().enumerate().for_each(|(c, item)| work(c, item)),
    }
}

/// Adds the pair forces f_i = s_ab·r/s^{3/2}, f_j = −f_i of every pair to `f`.
pub(crate) fn add_forces<const D: usize>(
    p: &Participants<'_>,
    x: &[[f64; D]],
    f: &mut [[f64; D]],
    scratch: &PairScratch,
    parallelism: Parallelism,
) {
    let m = p.count;
    if m < 2 {
        return;
    }
    let plan = ChunkPlan::new(m);
    let total: usize = (0..plan.chunks).map(|c| plan.buffer_len(m, c)).sum();
    let mut guard = scratch.lock();
    if guard.len() < D * total {
        guard.resize(D * total, 0.0);
    }
    let mut rest = as_points_mut::<D>(&mut guard[..D * total]);
    let mut buffers: [&mut [[f64; D]]; MAX_CHUNKS] = Default::default();
    for (c, buffer) in buffers.iter_mut().enumerate().take(plan.chunks) {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(plan.buffer_len(m, c));
        *buffer = head;
        rest = tail;
    }
    let buffers = &mut buffers[..plan.chunks];
    for_each_chunk(buffers, parallelism, |c, buf| {
        chunk_forces(p, x, (plan.bounds[c], plan.bounds[c + 1]), buf);
    });
    for a in 0..m {
        let fi = &mut f[p.particle(a)];
        for (c, buf) in buffers.iter().enumerate() {
            let lo = plan.bounds[c];
            if a < lo {
                break;
            }
            for k in 0..D {
                fi[k] += buf[a - lo][k];
            }
        }
    }
}

/// U = −Σ_{a<b} s_ab/√(|x_b − x_a|² + ε²).
pub(crate) fn potential_energy<const D: usize>(p: &Participants<'_>, x: &[[f64; D]], parallelism: Parallelism) -> f64 {
    let m = p.count;
    if m < 2 {
        return 0.0;
    }
    let plan = ChunkPlan::new(m);
    let mut partial = [0.0; MAX_CHUNKS];
    for_each_chunk(&mut partial[..plan.chunks], parallelism, |c, u| {
        *u = chunk_energy(p, x, (plan.bounds[c], plan.bounds[c + 1]));
    });
    partial[..plan.chunks].iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_covers_every_row_once_with_balanced_pairs() {
        for m in [0, 1, 2, 63, 64, 200, 1000, 4001] {
            let plan = ChunkPlan::new(m);
            assert_eq!(plan.bounds[0], 0);
            assert_eq!(plan.bounds[plan.chunks], m);
            let pairs = |c: usize| (plan.bounds[c]..plan.bounds[c + 1]).map(|a| m - 1 - a).sum::<usize>();
            let total = m * m.saturating_sub(1) / 2;
            for c in 0..plan.chunks {
                assert!(plan.bounds[c] <= plan.bounds[c + 1], "m = {m}: chunk {c} reversed");
                // Boundaries fall on whole rows, so a chunk misses its share by at most one row
                // (m − 1 pairs) at each end.
                let share = total / plan.chunks;
                assert!(pairs(c).abs_diff(share) <= 2 * m, "m = {m}: chunk {c} has {} pairs, share {share}", pairs(c));
            }
        }
    }
}
