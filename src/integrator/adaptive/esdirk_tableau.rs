//! Butcher tableaux of the ESDIRK schemes: an explicit first stage, then implicit stages that
//! all share the diagonal coefficient γ, stiffly accurate (b = last row of A) and L-stable.
#![allow(clippy::excessive_precision)]

use std::f64::consts::SQRT_2;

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

const TR_D: f64 = 1.0 - SQRT_2 / 2.0;
const TR_W: f64 = SQRT_2 / 4.0;

/// TR-BDF2 of Hosea & Shampine (*Appl. Numer. Math.* 20, 1996): a trapezoidal stage to
/// t + γh with γ = 2 − √2, then a BDF2 stage to t + h, written as a three-stage ESDIRK with
/// diagonal d = γ/2 = 1 − √2/2 and w = √2/4:
///
/// c = (0, 2d, 1), A = ((0), (d, d), (w, w, d)), b = (w, w, d),
/// b̂ = ((1 − w)/3, (3w + 1)/3, d/3).
///
/// Order 2 (L-stable, stiffly accurate) with a third-order embedded formula: the estimate is
/// O(h³). The propagated solution is the second-order one (no local extrapolation).
pub const TR_BDF2: EsdirkTableau = EsdirkTableau {
    name: "tr-bdf2",
    stages: 3,
    gamma: TR_D,
    a: [[0.0; 4], [TR_D, TR_D, 0.0, 0.0], [TR_W, TR_W, TR_D, 0.0], [0.0; 4]],
    b: [TR_W, TR_W, TR_D, 0.0],
    b_hat: [(1.0 - TR_W) / 3.0, (3.0 * TR_W + 1.0) / 3.0, TR_D / 3.0, 0.0],
    c: [0.0, 2.0 * TR_D, 1.0, 0.0],
    order: 2,
    embedded_order: 3,
    estimate_order: 3,
};

const K_G: f64 = 1767732205903.0 / 4055673282236.0;

/// ESDIRK3(2)4L\[2\]SA of Kennedy & Carpenter (*Appl. Numer. Math.* 44, 2003, the implicit part
/// of ARK3(2)4L\[2\]SA; also in their 2016 review, NASA/TM-2016-219173): four stages,
/// γ = 1767732205903/4055673282236 ≈ 0.43587, c = (0, 2γ, 3/5, 1), order 3, L-stable and
/// stiffly accurate, with a second-order embedded formula: the estimate is O(h³).
pub const ESDIRK3: EsdirkTableau = EsdirkTableau {
    name: "esdirk3",
    stages: 4,
    gamma: K_G,
    a: [
        [0.0; 4],
        [K_G, K_G, 0.0, 0.0],
        [2746238789719.0 / 10658868560708.0, -640167445237.0 / 6845629431997.0, K_G, 0.0],
        [
            1471266399579.0 / 7840856788654.0,
            -4482444167858.0 / 7529755066697.0,
            11266239266428.0 / 11593286722821.0,
            K_G,
        ],
    ],
    b: [
        1471266399579.0 / 7840856788654.0,
        -4482444167858.0 / 7529755066697.0,
        11266239266428.0 / 11593286722821.0,
        K_G,
    ],
    b_hat: [
        2756255671327.0 / 12835298489170.0,
        -10771552573575.0 / 22201958757719.0,
        9247589265047.0 / 10645013368117.0,
        2193209047091.0 / 5459859503100.0,
    ],
    c: [0.0, 2.0 * K_G, 3.0 / 5.0, 1.0],
    order: 3,
    embedded_order: 2,
    estimate_order: 3,
};

impl EsdirkTableau {
    /// R(z) of the propagated (`embedded` false) or embedded formula on y' = λy, z = hλ.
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
    use num_complex::Complex64 as Complex;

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
            let r_inf = t.stability(Complex::new(-1e9, 0.0), false).norm();
            assert!(r_inf < 1e-8, "{}: |R(-1e9)| = {r_inf}", t.name);
            for k in 1..200 {
                let theta = 0.1 * k as f64;
                let r = t.stability(Complex::new(0.0, theta), false).norm();
                assert!(r <= 1.0 + 1e-12, "{}: |R({theta}i)| = {r}", t.name);
            }
        }
    }
}
