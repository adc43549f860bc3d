use super::LinearSolveError;

/// Right-preconditioned restarted GMRES(m) (Saad & Schultz 1986; Saad, *Iterative Methods for
/// Sparse Linear Systems*, Alg. 9.5) for a non-symmetric A, with the preconditioner applied
/// as a solve z = P⁻¹r.
///
/// The residual is measured in the weighted norm ‖r‖_w = √(Σ w_k r_k²): GMRES runs on the
/// scaled system S·A·P⁻¹·y = S·b with S = diag(√w), so that its Euclidean residual is the
/// weighted residual of the original system, and right preconditioning keeps that residual
/// the true one (not a preconditioned one). Its minimal-residual property makes it converge
/// in a few iterations when P⁻¹A is a small perturbation of the identity — the case of the
/// exact Newton matrix preconditioned with its symmetric part, whose difference is the
/// damper's non-symmetric ∂f/∂x. Buffers are sized on first use; a solve allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Gmres {
    /// Krylov basis, (m + 1) vectors of n, contiguous.
    basis: Vec<f64>,
    /// Hessenberg matrix, column-major (m + 1) × m.
    hessenberg: Vec<f64>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    rhs: Vec<f64>,
    y: Vec<f64>,
    work: Vec<f64>,
    scale: Vec<f64>,
}

/// Result of a converged GMRES solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GmresOutcome {
    /// Iterations (products with A and preconditioner solves), over all restarts.
    pub iterations: usize,
    /// Final residual ‖b − A·x‖_w.
    pub residual: f64,
}

impl Gmres {
    /// An empty solver.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves A·x = b from the given `x` until ‖b − A·x‖_w ≤ `tolerance`, with at most
    /// `restart` iterations per cycle and `max_iterations` in all. `matvec(u, out)` computes
    /// out = A·u and `precond(r)` overwrites r with P⁻¹r (either may fail, e.g. a non-finite
    /// solve).
    #[allow(clippy::too_many_arguments)]
    pub fn solve<M, P>(
        &mut self,
        mut matvec: M,
        mut precond: P,
        b: &[f64],
        x: &mut [f64],
        weights: &[f64],
        tolerance: f64,
        restart: usize,
        max_iterations: usize,
    ) -> Result<GmresOutcome, LinearSolveError>
    where
        M: FnMut(&[f64], &mut [f64]),
        P: FnMut(&mut [f64]) -> Result<(), LinearSolveError>,
    {
        let n = b.len();
        let m = restart.max(1);
        self.basis.resize((m + 1) * n, 0.0);
        self.hessenberg.resize((m + 1) * m, 0.0);
        for v in [&mut self.cos, &mut self.sin, &mut self.y] {
            v.resize(m, 0.0);
        }
        self.rhs.resize(m + 1, 0.0);
        self.work.resize(n, 0.0);
        self.scale.clear();
        self.scale.extend(weights.iter().map(|w| w.sqrt()));
        let norm = |v: &[f64]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
        let mut iterations = 0;
        loop {
            // r₀ = S(b − A·x).
            matvec(x, &mut self.work);
            let (first, _) = self.basis.split_at_mut(n);
            for k in 0..n {
                first[k] = self.scale[k] * (b[k] - self.work[k]);
            }
            let beta = norm(first);
            if !beta.is_finite() {
                return Err(LinearSolveError::NonFiniteSolution { dim: n });
            }
            if beta <= tolerance {
                return Ok(GmresOutcome { iterations, residual: beta });
            }
            if iterations >= max_iterations {
                return Err(LinearSolveError::KrylovNotConverged { iterations, residual: beta, tolerance });
            }
            first.iter_mut().for_each(|c| *c /= beta);
            self.rhs.fill(0.0);
            self.rhs[0] = beta;
            let mut k_done = 0;
            let mut residual = beta;
            for j in 0..m {
                if iterations >= max_iterations {
                    break;
                }
                iterations += 1;
                // w = S·A·P⁻¹·(S⁻¹ v_j): the basis lives in the scaled space.
                let (done, next) = self.basis.split_at_mut((j + 1) * n);
                let vj = &done[j * n..];
                let w = &mut next[..n];
                for ((wk, vk), sk) in w.iter_mut().zip(vj).zip(&self.scale) {
                    *wk = vk / sk;
                }
                precond(w)?;
                matvec(w, &mut self.work);
                for ((wk, ak), sk) in w.iter_mut().zip(&self.work).zip(&self.scale) {
                    *wk = sk * ak;
                }
                // Modified Gram–Schmidt.
                let col = &mut self.hessenberg[j * (m + 1)..(j + 1) * (m + 1)];
                for (i, hij) in col.iter_mut().enumerate().take(j + 1) {
                    let vi = &done[i * n..(i + 1) * n];
                    let h: f64 = vi.iter().zip(w.iter()).map(|(a, c)| a * c).sum();
                    *hij = h;
                    for (wk, vk) in w.iter_mut().zip(vi) {
                        *wk -= h * vk;
                    }
                }
                let h_next = norm(w);
                col[j + 1] = h_next;
                if h_next > 0.0 {
                    w.iter_mut().for_each(|c| *c /= h_next);
                }
                // Apply the earlier rotations to the new column, then one that zeroes h_{j+1,j}.
                for i in 0..j {
                    let (c, s) = (self.cos[i], self.sin[i]);
                    let (a, bb) = (col[i], col[i + 1]);
                    col[i] = c * a + s * bb;
                    col[i + 1] = -s * a + c * bb;
                }
                let (a, bb) = (col[j], col[j + 1]);
                let r = a.hypot(bb);
                let (c, s) = if r == 0.0 { (1.0, 0.0) } else { (a / r, bb / r) };
                self.cos[j] = c;
                self.sin[j] = s;
                col[j] = r;
                col[j + 1] = 0.0;
                self.rhs[j + 1] = -s * self.rhs[j];
                self.rhs[j] *= c;
                residual = self.rhs[j + 1].abs();
                k_done = j + 1;
                if residual <= tolerance || h_next == 0.0 {
                    break;
                }
            }
            // y = H⁻¹·rhs (upper triangular), x += P⁻¹·S⁻¹·V·y.
            for i in (0..k_done).rev() {
                let mut s = self.rhs[i];
                for l in i + 1..k_done {
                    s -= self.hessenberg[l * (m + 1) + i] * self.y[l];
                }
                let d = self.hessenberg[i * (m + 1) + i];
                if d == 0.0 {
                    return Err(LinearSolveError::Singular { row: i, dim: n });
                }
                self.y[i] = s / d;
            }
            self.work.fill(0.0);
            for (i, yi) in self.y.iter().enumerate().take(k_done) {
                for (wk, vk) in self.work.iter_mut().zip(&self.basis[i * n..(i + 1) * n]) {
                    *wk += yi * vk;
                }
            }
            for k in 0..n {
                self.work[k] /= self.scale[k];
            }
            precond(&mut self.work)?;
            for (xk, wk) in x.iter_mut().zip(&self.work) {
                *xk += wk;
            }
            if !residual.is_finite() {
                return Err(LinearSolveError::NonFiniteSolution { dim: n });
            }
            // The loop re-measures the true residual at the top before returning.
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-symmetric tridiagonal system tridiag(−1 − ε, 4, −1 + ε), preconditioned by the
    /// exact inverse of its symmetric part's diagonal (Jacobi): GMRES must reach 1e-12.
    #[test]
    fn solves_a_nonsymmetric_system() {
        let n = 40;
        let eps = 0.5;
        let a = |u: &[f64], out: &mut [f64]| {
            for k in 0..n {
                let left = if k > 0 { u[k - 1] } else { 0.0 };
                let right = if k + 1 < n { u[k + 1] } else { 0.0 };
                out[k] = 4.0 * u[k] - (1.0 + eps) * left - (1.0 - eps) * right;
            }
        };
        let x_true: Vec<f64> = (0..n).map(|k| (0.3 * k as f64).cos()).collect();
        let mut b = vec![0.0; n];
        a(&x_true, &mut b);
        let mut x = vec![0.0; n];
        let w: Vec<f64> = (0..n).map(|k| 1.0 + k as f64).collect();
        let mut gmres = Gmres::new();
        let jacobi = |r: &mut [f64]| {
            r.iter_mut().for_each(|c| *c /= 4.0);
            Ok(())
        };
        let out = gmres.solve(a, jacobi, &b, &mut x, &w, 1e-12, 10, 200).unwrap();
        assert!(out.residual <= 1e-12, "{out:?}");
        // κ(A) ≈ 3: the error is within a few times the residual over the smallest weight.
        for (got, want) in x.iter().zip(&x_true) {
            assert!((got - want).abs() < 1e-11, "{got} vs {want}");
        }
        // Restarted (m = 10) it still converges; exact arithmetic needs at most n iterations.
        assert!(out.iterations <= 2 * n, "{out:?}");
    }
}
