//! The Butcher tableau of an ESDIRK scheme, as data: an explicit first stage, then implicit
//! stages that all share the diagonal coefficient γ, stiffly accurate (b = last row of A). The
//! tableaux themselves are in the schemes' files ([`super::TR_BDF2`], [`super::ESDIRK3`]); their
//! order conditions and L-stability are checked here.

use num_complex::Complex64;

/// Most stages of a tableau here.
pub const MAX_STAGES: usize = 4;

/// An ESDIRK tableau with an embedded formula.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsdirkTableau {
    /// Name.
    pub name: &'static str,
    /// Number of stages s (the first is explicit).
    pub stages: usize,
    /// The shared diagonal coefficient γ = a_ii (i ≥ 2).
    pub gamma: f64,
    /// a_ij (row i, column j ≤ i); rows and columns past `stages` are zero.
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// Weights b of the propagated solution (= the last row: stiffly accurate).
    pub b: [f64; MAX_STAGES],
    /// Weights b̂ of the embedded solution.
    pub b_hat: [f64; MAX_STAGES],
    /// Nodes c_i = Σ_j a_ij.
    pub c: [f64; MAX_STAGES],
    /// Order of the propagated solution.
    pub order: usize,
    /// Order of the embedded solution.
    pub embedded_order: usize,
    /// Order k of the estimate e = h·Σ(b_i − b̂_i)k_i: min(order, embedded order) + 1.
    pub estimate_order: usize,
}

impl EsdirkTableau {
    /// R(z) of the propagated (`embedded` false) or embedded formula on y' = λy, z = hλ:
    /// R(z) = 1 + z·Σ w_i·Y_i with the stage values Y_i = (1 + z·Σ_{j<i} a_ij·Y_j)/(1 − z·a_ii)
    /// (Hairer & Wanner, *Solving ODEs II*, §IV.3).
    pub fn stability(&self, z: Complex64, embedded: bool) -> Complex64 {
        let one = Complex64::new(1.0, 0.0);
        let mut y = [Complex64::new(0.0, 0.0); MAX_STAGES];
        y[0] = one;
        for i in 1..self.stages {
            let mut rhs = one;
            for (j, yj) in y.iter().enumerate().take(i) {
                rhs += z * *yj * self.a[i][j];
            }
            y[i] = rhs / (one - z * self.a[i][i]);
        }
        let w = if embedded { &self.b_hat } else { &self.b };
        let mut r = one;
        for i in 0..self.stages {
            r += z * y[i] * w[i];
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::implicit::esdirk3::ESDIRK3;
    use crate::integrator::implicit::tr_bdf2::TR_BDF2;

    /// The order conditions up to order 3 of weights `w`: Σw = 1, Σwc = 1/2, Σwc² = 1/3,
    /// ΣwAc = 1/6 (the last two only for order 3). Returns the largest defect.
    fn defect(t: &EsdirkTableau, w: &[f64; MAX_STAGES], order: usize) -> f64 {
        let s = t.stages;
        let sum = |f: &dyn Fn(usize) -> f64| (0..s).map(f).sum::<f64>();
        let mut d = vec![(sum(&|i| w[i]) - 1.0).abs(), (sum(&|i| w[i] * t.c[i]) - 0.5).abs()];
        if order >= 3 {
            d.push((sum(&|i| w[i] * t.c[i] * t.c[i]) - 1.0 / 3.0).abs());
            let ac = |i: usize| (0..s).map(|j| t.a[i][j] * t.c[j]).sum::<f64>();
            d.push((sum(&|i| w[i] * ac(i)) - 1.0 / 6.0).abs());
        }
        d.into_iter().fold(0.0, f64::max)
    }

    #[test]
    fn order_conditions_structure_and_l_stability() {
        for t in [TR_BDF2, ESDIRK3] {
            // Rational coefficients with 13-digit numerators: defects at round-off (≤ 1e-12
            // leaves room for the ~1e-13 the published fractions carry).
            assert!(defect(&t, &t.b, t.order) < 1e-12, "{}: b order {}", t.name, t.order);
            assert!(defect(&t, &t.b_hat, t.embedded_order) < 1e-12, "{}: b̂", t.name);
            // Not of the higher order: the estimate does not vanish.
            let lower = t.order.min(t.embedded_order);
            let lower_w = if t.order < t.embedded_order { &t.b } else { &t.b_hat };
            assert!(defect(&t, lower_w, lower + 1) > 1e-3, "{}: lower formula too accurate", t.name);
            for i in 0..t.stages {
                let row: f64 = t.a[i].iter().sum();
                assert!((row - t.c[i]).abs() < 1e-12, "{}: c{i}", t.name);
                if i > 0 {
                    assert_eq!(t.a[i][i], t.gamma, "{}: diagonal", t.name);
                }
                assert_eq!(t.a[t.stages - 1][i], t.b[i], "{}: stiffly accurate", t.name);
            }
            // L-stable: R(−∞) = 0 (stiffly accurate with invertible implicit part); A-stable:
            // |R(iθ)| ≤ 1 on the imaginary axis.
            let r_inf = t.stability(Complex64::new(-1e9, 0.0), false).norm();
            assert!(r_inf < 1e-8, "{}: |R(-1e9)| = {r_inf}", t.name);
            for k in 1..200 {
                let theta = 0.1 * k as f64;
                let r = t.stability(Complex64::new(0.0, theta), false).norm();
                assert!(r <= 1.0 + 1e-12, "{}: |R({theta}i)| = {r}", t.name);
            }
        }
    }
}
