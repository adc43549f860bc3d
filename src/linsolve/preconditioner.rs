use super::{CscRef, LinearSolveError};
use crate::small_dense::invert_in_place;

/// Preconditioner of the conjugate-gradient solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preconditioner {
    /// P = diag(A)⁻¹.
    Jacobi,
    /// P = blockdiag(A)⁻¹ with one dense `b × b` block per particle (b = D): couples a
    /// particle's coordinates, which stiff springs at an angle to the axes do strongly.
    #[default]
    BlockJacobi,
}

/// Inverted diagonal (or block-diagonal) of a matrix, applied as z = P·r.
#[derive(Clone, Debug, Default)]
pub(crate) struct InverseBlockDiagonal {
    block: usize,
    /// Row-major inverses of the `dim / block` diagonal blocks.
    inv: Vec<f64>,
    work: Vec<f64>,
}

impl InverseBlockDiagonal {
    /// Extracts and inverts the diagonal blocks of `a` (block size 1 for Jacobi).
    pub(crate) fn setup(&mut self, a: CscRef<'_>, kind: Preconditioner, block: usize) -> Result<(), LinearSolveError> {
        let b = match kind {
            Preconditioner::Jacobi => 1,
            Preconditioner::BlockJacobi => block.max(1),
        };
        let dim = a.dim();
        assert_eq!(dim % b, 0, "block size must divide the dimension");
        self.block = b;
        self.inv.resize(dim * b, 0.0);
        self.work.resize(2 * b * b, 0.0);
        for k in 0..dim / b {
            let (m, inv) = self.work.split_at_mut(b * b);
            for r in 0..b {
                for c in 0..b {
                    m[r * b + c] = a.get(k * b + r, k * b + c);
                }
            }
            invert_in_place(m, inv, b).map_err(|e| LinearSolveError::from_block(e, k * b, dim))?;
            self.inv[k * b * b..(k + 1) * b * b].copy_from_slice(inv);
        }
        Ok(())
    }

    /// z = P·r.
    pub(crate) fn apply(&self, r: &[f64], z: &mut [f64]) {
        let b = self.block;
        for ((zk, rk), pk) in z.chunks_exact_mut(b).zip(r.chunks_exact(b)).zip(self.inv.chunks_exact(b * b)) {
            for i in 0..b {
                zk[i] = (0..b).map(|j| pk[i * b + j] * rk[j]).sum();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_inverse_times_block_is_identity() {
        // A 3×3 SPD block plus a 1×1 block... as a 6×6 block-diagonal matrix in full CSC.
        let blocks = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let mut cp = vec![0];
        let mut ri = Vec::new();
        let mut v = Vec::new();
        for blk in 0..2 {
            for c in 0..3 {
                for (r, row) in blocks.iter().enumerate() {
                    ri.push(3 * blk + r);
                    v.push(row[c] * (blk + 1) as f64);
                }
                cp.push(ri.len());
            }
        }
        let a = CscRef::new(6, &cp, &ri, &v);
        let mut p = InverseBlockDiagonal::default();
        p.setup(a, Preconditioner::BlockJacobi, 3).unwrap();
        let x = [1.0, -2.0, 0.5, 3.0, 0.0, -1.0];
        let (mut ax, mut pax) = ([0.0; 6], [0.0; 6]);
        a.mul_vec(&x, &mut ax);
        p.apply(&ax, &mut pax);
        // P = A⁻¹ exactly for a block-diagonal A; 1e-14 is a few ulps of 3×3 elimination.
        for (got, want) in pax.iter().zip(&x) {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
    }

    #[test]
    fn zero_pivot_is_reported() {
        let cp = [0, 1, 2];
        let ri = [0, 1];
        let v = [1.0, 0.0];
        let mut p = InverseBlockDiagonal::default();
        let err = p.setup(CscRef::new(2, &cp, &ri, &v), Preconditioner::Jacobi, 1).unwrap_err();
        assert_eq!(err, LinearSolveError::Singular { row: 1, dim: 2 });
    }
}
