//! The backward-difference history of the variable-order BDF/NDF ([`super::VariableBdf`]):
//! Shampine & Reichelt's quasi-constant step form (*The MATLAB ODE Suite*, SIAM J. Sci. Comput.
//! 18, 1997, §2; as in SciPy's `BDF`).
//!
//! For order q and step h the history is D_j = ∇^j y_n (j = 0…q+2, backward differences at
//! spacing h). A step predicts y⁽⁰⁾ = Σ_{j≤q} D_j and solves the NDF corrector
//!
//! d = (h/α_q)·F(y⁽⁰⁾ + d) − ψ,  ψ = (1/α_q)·Σ_{j=1..q} γ_j D_j,
//!
//! with γ_j = Σ_{i≤j} 1/i and α_q = (1 − κ_q)·γ_q (κ = 0: BDF; κ of Klopfenstein–Shampine:
//! NDF). Its local error is C_q·d with C_q = κ_q·γ_q + 1/(q+1). A new step size h' = ρh
//! re-interpolates the differences: D ← (R(ρ)·U)ᵀ·D over j = 0…q, with
//! R(ρ)_{ij} = Π_{k≤i} (k − 1 − ρj)/k and U = R(1).

// Index loops over orders mirror the formulas of the module doc.
#![allow(clippy::needless_range_loop)]

/// Highest order.
pub const MAX_ORDER: usize = 5;

/// NDF coefficients κ_q (Shampine & Reichelt 1997, Table 1; κ₅ = 0: NDF5 would lose stability).
pub const NDF_KAPPA: [f64; MAX_ORDER + 1] = [0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0];

/// γ_q = Σ_{i≤q} 1/i.
pub fn gamma(q: usize) -> f64 {
    (1..=q).map(|i| 1.0 / i as f64).sum()
}

/// The coefficients of one order: α_q and the error constant C_q.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrderCoefficients {
    /// α_q = (1 − κ_q)·γ_q: the corrector is d = (h/α_q)·F − ψ.
    pub alpha: f64,
    /// C_q = κ_q·γ_q + 1/(q+1): local error ≈ C_q·d.
    pub error_constant: f64,
}

/// α_q and C_q for `kappa` (0 for BDF, [`NDF_KAPPA`]`[q]` for NDF); q ≥ 1.
pub fn coefficients(q: usize, kappa: f64) -> OrderCoefficients {
    let g = gamma(q);
    OrderCoefficients { alpha: (1.0 - kappa) * g, error_constant: kappa * g + 1.0 / (q + 1) as f64 }
}

/// The matrix R(ρ) of the module doc for order q (row-major, (q+1)×(q+1)).
fn r_matrix(q: usize, rho: f64, out: &mut [[f64; MAX_ORDER + 1]; MAX_ORDER + 1]) {
    for j in 0..=q {
        out[0][j] = 1.0;
    }
    for i in 1..=q {
        out[i][0] = 0.0;
        for j in 1..=q {
            out[i][j] = out[i - 1][j] * (i as f64 - 1.0 - rho * j as f64) / i as f64;
        }
    }
}

/// Backward differences D_0…D_{MAX_ORDER+2} of y = (x, v) over the free DOFs, for one step
/// size, with the scratch to change it (sized on [`DifferenceHistory::resize`]; nothing
/// allocates afterwards).
#[derive(Clone, Debug, Default)]
pub struct DifferenceHistory {
    d: Vec<Vec<f64>>,
    scratch: Vec<Vec<f64>>,
    /// The step the differences are spaced at.
    h: f64,
}

impl DifferenceHistory {
    /// Sizes every difference to `len` components (contents undefined until set).
    pub fn resize(&mut self, len: usize) {
        for v in [&mut self.d, &mut self.scratch] {
            v.resize(MAX_ORDER + 3, Vec::new());
            for d in v.iter_mut() {
                d.resize(len, 0.0);
            }
        }
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.d.first().map_or(0, Vec::len)
    }

    /// True when no component is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The step the differences are spaced at.
    pub fn step(&self) -> f64 {
        self.h
    }

    /// D_j.
    pub fn get(&self, j: usize) -> &[f64] {
        &self.d[j]
    }

    /// The start of a history: D_0 = y₀, D_1 = h·F(y₀), the others 0 (order 1).
    pub fn start(&mut self, y0: &[f64], f0: &[f64], h: f64) {
        self.d[0].copy_from_slice(y0);
        for (d, f) in self.d[1].iter_mut().zip(f0) {
            *d = h * f;
        }
        for d in &mut self.d[2..] {
            d.fill(0.0);
        }
        self.h = h;
    }

    /// A history from values y_n, y_{n−1}, …, y_{n−q} at spacing h (`values[0]` is y_n):
    /// D_j = ∇^j y_n for j ≤ q, higher differences 0.
    pub fn from_values(&mut self, values: &[&[f64]], h: f64) {
        let q = values.len() - 1;
        for (j, v) in values.iter().enumerate() {
            self.scratch[j].copy_from_slice(v);
        }
        // ∇^j y_n = Σ_i (−1)^i C(j, i) y_{n−i}, built by repeated differencing in place.
        for j in 0..=q {
            self.d[j].copy_from_slice(&self.scratch[0]);
            for i in 0..q - j {
                let (a, b) = self.scratch.split_at_mut(i + 1);
                for (x, y) in a[i].iter_mut().zip(&b[0]) {
                    *x -= y;
                }
            }
        }
        for d in &mut self.d[q + 1..] {
            d.fill(0.0);
        }
        self.h = h;
    }

    /// Re-spaces the differences of order ≤ q from the current step to `h`.
    pub fn rescale(&mut self, q: usize, h: f64) {
        if h == self.h {
            return;
        }
        let rho = h / self.h;
        let mut r = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
        let mut u = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
        r_matrix(q, rho, &mut r);
        r_matrix(q, 1.0, &mut u);
        // RU = R·U; D_new[j] = Σ_k RU[k][j]·D[k].
        let mut ru = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
        for i in 0..=q {
            for j in 0..=q {
                ru[i][j] = (0..=q).map(|k| r[i][k] * u[k][j]).sum();
            }
        }
        for j in 0..=q {
            let out = &mut self.scratch[j];
            out.fill(0.0);
            for k in 0..=q {
                let w = ru[k][j];
                if w != 0.0 {
                    for (o, d) in out.iter_mut().zip(&self.d[k]) {
                        *o += w * d;
                    }
                }
            }
        }
        for j in 0..=q {
            std::mem::swap(&mut self.d[j], &mut self.scratch[j]);
        }
        self.h = h;
    }

    /// The predictor y⁽⁰⁾ = Σ_{j≤q} D_j into `pred` and ψ = (1/α)·Σ_{j=1..q} γ_j D_j into `psi`.
    pub fn predict(&self, q: usize, alpha: f64, gammas: &[f64; MAX_ORDER + 1], pred: &mut [f64], psi: &mut [f64]) {
        pred.copy_from_slice(&self.d[0]);
        psi.fill(0.0);
        for j in 1..=q {
            let g = gammas[j] / alpha;
            for ((p, s), &dj) in pred.iter_mut().zip(psi.iter_mut()).zip(&self.d[j]) {
                *p += dj;
                *s += g * dj;
            }
        }
    }

    /// The accepted correction `d` at order q: D_{q+2} = d − D_{q+1}, D_{q+1} = d, then
    /// D_j += D_{j+1} for j = q…0 (D_0 becomes y_{n+1}).
    pub fn accept(&mut self, q: usize, d: &[f64]) {
        let (low, high) = self.d.split_at_mut(q + 2);
        for ((a, b), &dk) in high[0].iter_mut().zip(low[q + 1].iter_mut()).zip(d) {
            *a = dk - *b;
            *b = dk;
        }
        for j in (0..=q).rev() {
            let (low, high) = self.d.split_at_mut(j + 1);
            for (a, b) in low[j].iter_mut().zip(&high[0]) {
                *a += b;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y(t) = t⁴ − 2t³ + t at t_n − i·h, as one-component values.
    fn quartic(t: f64) -> f64 {
        t.powi(4) - 2.0 * t.powi(3) + t
    }

    #[test]
    fn rescaled_differences_are_those_of_the_interpolant() {
        // Differences of a polynomial of degree ≤ q are exact: re-spacing them must give the
        // differences at the new spacing exactly (to rounding).
        let (tn, h, q) = (0.7, 0.1, 4);
        let vals: Vec<Vec<f64>> = (0..=q).map(|i| vec![quartic(tn - i as f64 * h)]).collect();
        let refs: Vec<&[f64]> = vals.iter().map(|v| &v[..]).collect();
        let mut hist = DifferenceHistory::default();
        hist.resize(1);
        hist.from_values(&refs, h);
        for rho in [0.3, 1.7, 2.5] {
            let mut other = hist.clone();
            other.rescale(q, rho * h);
            let vals2: Vec<Vec<f64>> = (0..=q).map(|i| vec![quartic(tn - i as f64 * rho * h)]).collect();
            let refs2: Vec<&[f64]> = vals2.iter().map(|v| &v[..]).collect();
            let mut direct = DifferenceHistory::default();
            direct.resize(1);
            direct.from_values(&refs2, rho * h);
            for j in 0..=q {
                // Sums of ≤ 25 terms of size ≤ 1: 1e-13 is rounding.
                assert!((other.get(j)[0] - direct.get(j)[0]).abs() < 1e-13, "ρ = {rho}, D_{j}");
            }
        }
        // The predictor of a quartic at order 4 is exact: Σ D_j = y(t_n + h).
        let gammas = std::array::from_fn(gamma);
        let (mut pred, mut psi) = ([0.0], [0.0]);
        hist.predict(4, coefficients(4, 0.0).alpha, &gammas, &mut pred, &mut psi);
        assert!((pred[0] - quartic(tn + h)).abs() < 1e-13, "{} vs {}", pred[0], quartic(tn + h));
    }

    #[test]
    fn coefficients_are_those_of_bdf_and_ndf() {
        // BDF2: α = 3/2, C = 1/3 (the leading error of BDF2 in this scaling is d/3).
        let c = coefficients(2, 0.0);
        assert!((c.alpha - 1.5).abs() < 1e-15 && (c.error_constant - 1.0 / 3.0).abs() < 1e-15);
        // NDF2 (κ = −1/9): α = (10/9)(3/2) = 5/3, C = −1/6 + 1/3 = 1/6.
        let n = coefficients(2, NDF_KAPPA[2]);
        assert!((n.alpha - 5.0 / 3.0).abs() < 1e-15 && (n.error_constant - 1.0 / 6.0).abs() < 1e-15);
    }
}
