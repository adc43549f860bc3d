//! A uniform grid of cells, hashed into a table (Teschner et al., "Optimized spatial hashing
//! for collision detection of deformable objects", VMV 2003), for fixed-radius neighbour search.
//!
//! Building is a counting sort of the points by hashed cell, O(n); a query visits the 3^D cells
//! around a point, so it returns every point within one cell size (plus hash collisions, which
//! the caller filters by distance). All storage is kept between builds: no allocation once the
//! point count has peaked.

/// Points bucketed by hashed grid cell.
#[derive(Clone, Debug, Default)]
pub(crate) struct CellGrid<const D: usize> {
    cell: f64,
    mask: usize,
    /// `starts[b]..starts[b + 1]` indexes `entries` for bucket b.
    starts: Vec<usize>,
    entries: Vec<usize>,
    bucket_of: Vec<usize>,
    /// Next free slot of each bucket while filling.
    cursor: Vec<usize>,
    scratch: Vec<usize>,
}

fn cell_coords<const D: usize>(p: &[f64; D], cell: f64) -> [i64; D] {
    // Saturating float-to-int casts keep far-away points in valid (if shared) cells.
    p.map(|c| (c / cell).floor() as i64)
}

fn hash<const D: usize>(c: &[i64; D]) -> u64 {
    // FNV-style mixing of the cell coordinates, then a final avalanche (SplitMix64 finaliser).
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &k in c {
        h = (h ^ k as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^ (h >> 31)
}

impl<const D: usize> CellGrid<D> {
    /// Buckets `points` into cells of size `cell` (> 0).
    pub(crate) fn build(&mut self, points: &[[f64; D]], cell: f64) {
        self.cell = cell;
        let table = (2 * points.len()).max(16).next_power_of_two();
        self.mask = table - 1;
        self.starts.clear();
        self.starts.resize(table + 1, 0);
        self.bucket_of.clear();
        for p in points {
            let b = hash(&cell_coords(p, cell)) as usize & self.mask;
            self.bucket_of.push(b);
            self.starts[b + 1] += 1;
        }
        for b in 0..table {
            self.starts[b + 1] += self.starts[b];
        }
        self.entries.clear();
        self.entries.resize(points.len(), 0);
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.starts[..table]);
        for (i, &b) in self.bucket_of.iter().enumerate() {
            self.entries[self.cursor[b]] = i;
            self.cursor[b] += 1;
        }
    }

    /// Calls `f(j)` once for every point in the 3^D cells around `p` (a superset of the points
    /// within one cell size of `p`, `p`'s own index included).
    pub(crate) fn for_each_candidate(&mut self, p: &[f64; D], mut f: impl FnMut(usize)) {
        let base = cell_coords(p, self.cell);
        self.scratch.clear();
        let n_cells = 3usize.pow(D as u32);
        for code in 0..n_cells {
            let mut c = base;
            let mut rest = code;
            for k in c.iter_mut() {
                *k = k.saturating_add((rest % 3) as i64 - 1);
                rest /= 3;
            }
            self.scratch.push(hash(&c) as usize & self.mask);
        }
        // Distinct cells can share a bucket: visit each bucket once.
        self.scratch.sort_unstable();
        self.scratch.dedup();
        for &b in &self.scratch {
            for &j in &self.entries[self.starts[b]..self.starts[b + 1]] {
                f(j);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::{Distributions, Rng, SeedableRng};

    #[test]
    fn finds_exactly_the_brute_force_neighbours() {
        let mut rng = Rng::seed_from_u64(5);
        let pts: Vec<[f64; 3]> = (0..500).map(|_| std::array::from_fn(|_| rng.uniform_in(-1.0, 1.0))).collect();
        let r = 0.2;
        let mut grid = CellGrid::default();
        grid.build(&pts, r);
        for (i, p) in pts.iter().enumerate() {
            let mut found = Vec::new();
            grid.for_each_candidate(p, |j| {
                let d2: f64 = (0..3).map(|k| (pts[j][k] - p[k]).powi(2)).sum();
                if j != i && d2 < r * r {
                    found.push(j);
                }
            });
            found.sort_unstable();
            let n = found.len();
            found.dedup();
            assert_eq!(found.len(), n, "a candidate was visited twice");
            let brute: Vec<usize> = (0..pts.len())
                .filter(|&j| j != i && (0..3).map(|k| (pts[j][k] - p[k]).powi(2)).sum::<f64>() < r * r)
                .collect();
            assert_eq!(found, brute);
        }
    }

    #[test]
    fn every_point_is_in_exactly_one_bucket() {
        let mut rng = Rng::seed_from_u64(9);
        let pts: Vec<[f64; 2]> = (0..300).map(|_| std::array::from_fn(|_| rng.uniform_in(0.0, 5.0))).collect();
        let mut grid = CellGrid::default();
        grid.build(&pts, 0.5);
        let mut seen = grid.entries.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..300).collect::<Vec<_>>());
        assert!(grid.starts.windows(2).all(|w| w[0] <= w[1]));
        for (i, &b) in grid.bucket_of.iter().enumerate() {
            assert!(grid.entries[grid.starts[b]..grid.starts[b + 1]].contains(&i));
        }
    }
}
