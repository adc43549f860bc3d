//! Rosenbrock tableaus as data, in the transformed form of Hairer & Wanner (*Solving ODEs II*,
//! §IV.7, eq. (7.25)) that the solver runs.
//!
//! A Rosenbrock method in its original form,
//!
//! (I − γh·J)·k_i = h·f(t₀ + α_i h, y₀ + Σ_{j<i} α_ij k_j) + h·J·Σ_{j<i} γ_ij k_j + γ_i h²·f_t,
//! y₁ = y₀ + Σ b_i k_i,
//!
//! becomes, with u_i = Σ_{j≤i} γ_ij k_j (Γ = (γ_ij) lower triangular, γ_ii = γ),
//!
//! (1/(γh) − J)·u_i = f(t₀ + α_i h, y₀ + Σ_{j<i} a_ij u_j) + Σ_{j<i} (c_ij/h)·u_j + γ_i h·f_t,
//! y₁ = y₀ + Σ m_i u_i,  ŷ₁ = y₀ + Σ m̂_i u_i,
//!
//! where (a_ij) = (α_ij)Γ⁻¹, (c_ij) = diag(1/γ) − Γ⁻¹, m = bΓ⁻¹, m̂ = b̂Γ⁻¹: one matrix
//! 1/(γh) − J for every stage, no Jacobian products in the right-hand sides.
//!
//! **Order conditions** (Hairer & Wanner, Theorem IV.7.3): with B = (α_ij) + Γ, the method has
//! order p when Σ_j b_j Φ_j(t) = 1/γ(t) for every rooted tree t with at most p vertices, where
//! the elementary weight Φ_j(t) takes B for the edge below a vertex with exactly one child (the
//! Jacobian acts there) and (α_ij) for the edges below a vertex with several children. The
//! tests enumerate the 17 trees of order ≤ 5 and check both tableaus and their embedded
//! formulas against these conditions, which include the linear ones bᵀB^{k−1}𝟙 = 1/k! that fix
//! the stability function R(z) = 1 + z·bᵀ(I − zB)⁻¹𝟙 = e^z + O(z^{p+1}).

// Coefficients are written digit for digit as published; index loops mirror the formulas.
#![allow(clippy::excessive_precision, clippy::needless_range_loop)]

/// Most stages of a tableau here.
pub const MAX_STAGES: usize = 8;

/// A Rosenbrock tableau in the transformed form of the module doc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RosenbrockTableau {
    /// The scheme's name (e.g. `"rodas5p"`).
    pub name: &'static str,
    /// Number of stages s ≤ [`MAX_STAGES`].
    pub stages: usize,
    /// Order of y₁ (with the exact Jacobian).
    pub order: usize,
    /// Order k of the estimate y₁ − ŷ₁ ∝ h^k (the embedded order plus one).
    pub estimate_order: usize,
    /// The diagonal γ.
    pub gamma: f64,
    /// a_ij (strictly lower triangular).
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// c_ij (strictly lower triangular).
    pub c: [[f64; MAX_STAGES]; MAX_STAGES],
    /// Nodes α_i = Σ_j α_ij: stage i evaluates f at t₀ + α_i·h.
    pub alpha: [f64; MAX_STAGES],
    /// γ_i = Σ_{j≤i} γ_ij, the weight of h·f_t in stage i.
    pub gamma_sum: [f64; MAX_STAGES],
    /// m_i: y₁ = y₀ + Σ m_i u_i.
    pub m: [f64; MAX_STAGES],
    /// m̂_i: the embedded solution.
    pub m_hat: [f64; MAX_STAGES],
    /// L-stable: R(∞) = 0.
    pub l_stable: bool,
    /// A W-method: the order holds for any matrix in place of J (then only `order` of the
    /// W-conditions; Rosenbrock methods proper need the exact Jacobian).
    pub w_method: bool,
}

type Square = [[f64; MAX_STAGES]; MAX_STAGES];

/// Inverse of the s×s lower triangular `l` (forward substitution, column by column).
const fn lower_inverse(l: &Square, s: usize) -> Square {
    let mut inv = [[0.0; MAX_STAGES]; MAX_STAGES];
    let mut j = 0;
    while j < s {
        inv[j][j] = 1.0 / l[j][j];
        let mut i = j + 1;
        while i < s {
            let mut sum = 0.0;
            let mut k = j;
            while k < i {
                sum += l[i][k] * inv[k][j];
                k += 1;
            }
            inv[i][j] = -sum / l[i][i];
            i += 1;
        }
        j += 1;
    }
    inv
}

/// Row vector times the lower triangular s×s `l`: (v·l)_j = Σ_{i≥j} v_i l_ij.
const fn row_times(v: &[f64; MAX_STAGES], l: &Square, s: usize) -> [f64; MAX_STAGES] {
    let mut out = [0.0; MAX_STAGES];
    let mut j = 0;
    while j < s {
        let mut i = j;
        while i < s {
            out[j] += v[i] * l[i][j];
            i += 1;
        }
        j += 1;
    }
    out
}

impl RosenbrockTableau {
    /// The transformed tableau of a method given in the original form (α_ij, γ_ij, b, b̂) of
    /// the module doc; `gamma_lower` holds the strictly lower γ_ij (the diagonal is `gamma`).
    #[allow(clippy::too_many_arguments)]
    pub const fn from_original(
        name: &'static str,
        stages: usize,
        (order, estimate_order): (usize, usize),
        gamma: f64,
        alpha_lower: Square,
        gamma_lower: Square,
        (b, b_hat): ([f64; MAX_STAGES], [f64; MAX_STAGES]),
        (l_stable, w_method): (bool, bool),
    ) -> Self {
        let s = stages;
        let mut big_gamma = gamma_lower;
        let mut i = 0;
        while i < s {
            big_gamma[i][i] = gamma;
            i += 1;
        }
        let inv = lower_inverse(&big_gamma, s);
        let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut c = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut alpha = [0.0; MAX_STAGES];
        let mut gamma_sum = [0.0; MAX_STAGES];
        let mut i = 0;
        while i < s {
            let mut j = 0;
            while j < i {
                // (α Γ⁻¹)_ij = Σ_{j≤k<i} α_ik (Γ⁻¹)_kj.
                let mut k = j;
                while k < i {
                    a[i][j] += alpha_lower[i][k] * inv[k][j];
                    k += 1;
                }
                c[i][j] = -inv[i][j];
                alpha[i] += alpha_lower[i][j];
                gamma_sum[i] += gamma_lower[i][j];
                j += 1;
            }
            gamma_sum[i] += gamma;
            i += 1;
        }
        Self {
            name,
            stages,
            order,
            estimate_order,
            gamma,
            a,
            c,
            alpha,
            gamma_sum,
            m: row_times(&b, &inv, s),
            m_hat: row_times(&b_hat, &inv, s),
            l_stable,
            w_method,
        }
    }

    /// The original form: (α_ij strictly lower, Γ lower with diagonal γ, b, b̂), from the
    /// transformed data by Γ = (diag(1/γ) − (c_ij))⁻¹, α = aΓ, b = mΓ, b̂ = m̂Γ.
    pub fn original(&self) -> (Square, Square, [f64; MAX_STAGES], [f64; MAX_STAGES]) {
        let s = self.stages;
        let mut g_inv = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                g_inv[i][j] = -self.c[i][j];
            }
            g_inv[i][i] = 1.0 / self.gamma;
        }
        let big_gamma = lower_inverse(&g_inv, s);
        let mut alpha = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                alpha[i][j] = (j..i).map(|k| self.a[i][k] * big_gamma[k][j]).sum();
            }
        }
        (alpha, big_gamma, row_times(&self.m, &big_gamma, s), row_times(&self.m_hat, &big_gamma, s))
    }
}

const fn row(values: &[f64]) -> [f64; MAX_STAGES] {
    let mut out = [0.0; MAX_STAGES];
    let mut i = 0;
    while i < values.len() {
        out[i] = values[i];
        i += 1;
    }
    out
}

/// ROS34PW2 (Rang & Angermann, *BIT* 45, 2005, Table 4.1): 4 stages, order 3 with an embedded
/// order-2 formula, stiffly accurate, L-stable, and a **W-method** — order 3 for any matrix in
/// place of the Jacobian, so the symmetric approximation of damped springs' K costs no order.
pub const ROS34PW2: RosenbrockTableau = {
    let gamma = 0.435866521508459;
    let alpha = [
        row(&[]),
        row(&[0.87173304301691801]),
        row(&[0.84457060015369423, -0.11299064236484185]),
        row(&[0.0, 0.0, 1.0]),
        row(&[]),
        row(&[]),
        row(&[]),
        row(&[]),
    ];
    let gamma_lower = [
        row(&[]),
        row(&[-0.87173304301691801]),
        row(&[-0.90338057013044082, 0.054180672388095326]),
        row(&[0.24212380706095346, -1.2232505839045147, 0.54526025533510214]),
        row(&[]),
        row(&[]),
        row(&[]),
        row(&[]),
    ];
    let b = row(&[0.24212380706095346, -1.2232505839045147, 1.5452602553351020, 0.435866521508459]);
    let b_hat = row(&[0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295]);
    RosenbrockTableau::from_original("ros34pw2", 4, (3, 3), gamma, alpha, gamma_lower, (b, b_hat), (true, true))
};

/// Rodas5P (Steinebach, *Construction of Rosenbrock–Wanner method Rodas5P and numerical
/// benchmarks within the Julia Differential Equations package*, BIT 63, 2023): 8 stages,
/// order 5 with an embedded order-4 formula, stiffly accurate (the last two stages make y₁ and
/// the estimate u₈ without new nodes), L-stable. Coefficients in the transformed form as
/// published with OrdinaryDiffEq.jl. A Rosenbrock method proper: order 5 needs the exact
/// Jacobian (with the symmetric approximation of damped springs it keeps the order of the
/// W-conditions it satisfies, measured by the tests).
pub const RODAS5P: RosenbrockTableau = {
    let r6 = [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256, 0.030198172008377946];
    let a = [
        row(&[]),
        row(&[3.0]),
        row(&[2.849394379747939, 0.45842242204463923]),
        row(&[-6.954028509809101, 2.489845061869568, -10.358996098473584]),
        row(&[2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641]),
        row(&r6),
        // Y₇ = Y₆ + u₆, Y₈ = Y₇ + u₇, y₁ = Y₈ + u₈: stiffly accurate.
        row(&[r6[0], r6[1], r6[2], r6[3], r6[4], 1.0]),
        row(&[r6[0], r6[1], r6[2], r6[3], r6[4], 1.0, 1.0]),
    ];
    let c = [
        row(&[]),
        row(&[-14.155112264123755]),
        row(&[-17.97296035885952, -2.859693295451294]),
        row(&[147.12150275711716, -1.41221402718213, 71.68940251302358]),
        row(&[165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306]),
        row(&[24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125, -0.6610691825249471]),
        row(&[
            30.91273214028599,
            -3.1208243349937974,
            77.79954646070892,
            34.28646028294783,
            -19.097331116725623,
            -28.087943162872662,
        ]),
        row(&[
            37.80277123390563,
            -3.2571969029072276,
            112.26918849496327,
            66.9347231244047,
            -40.06618937091002,
            -54.66780262877968,
            -9.48861652309627,
        ]),
    ];
    RosenbrockTableau {
        name: "rodas5p",
        stages: 8,
        order: 5,
        estimate_order: 5,
        gamma: 0.21193756319429014,
        a,
        c,
        alpha: row(&[
            0.0,
            0.6358126895828704,
            0.4095798393397535,
            0.9769306725060716,
            0.4288403609558664,
            1.0,
            1.0,
            1.0,
        ]),
        gamma_sum: row(&[
            0.21193756319429014,
            -0.42387512638858027,
            -0.3384627126235924,
            1.8046452872882734,
            2.325825639765069,
            0.0,
            0.0,
            0.0,
        ]),
        m: row(&[r6[0], r6[1], r6[2], r6[3], r6[4], 1.0, 1.0, 1.0]),
        m_hat: row(&[r6[0], r6[1], r6[2], r6[3], r6[4], 1.0, 1.0, 0.0]),
        l_stable: true,
        w_method: false,
    }
};

#[cfg(test)]
mod tests {
    use super::*;

    /// A rooted tree as the list of its root's subtrees.
    #[derive(Clone, Debug)]
    struct Tree(Vec<Tree>);

    impl Tree {
        fn order(&self) -> usize {
            1 + self.0.iter().map(Tree::order).sum::<usize>()
        }

        /// γ(t) = |t|·Π γ(subtrees).
        fn density(&self) -> f64 {
            self.order() as f64 * self.0.iter().map(Tree::density).product::<f64>()
        }

        /// Φ_j(t) for every stage j: B below a vertex with one child, α below one with several.
        fn weights(&self, alpha: &Square, b_full: &Square, s: usize) -> [f64; MAX_STAGES] {
            let mut phi = [0.0; MAX_STAGES];
            phi[..s].fill(1.0);
            let matrix = if self.0.len() == 1 { b_full } else { alpha };
            for child in &self.0 {
                let w = child.weights(alpha, b_full, s);
                for j in 0..s {
                    phi[j] *= (0..s).map(|k| matrix[j][k] * w[k]).sum::<f64>();
                }
            }
            phi
        }
    }

    /// All rooted trees with at most `max` vertices (1, 1, 2, 4, 9 of orders 1…5).
    fn trees(max: usize) -> Vec<Tree> {
        // Children are chosen as non-increasing indices into the trees found so far, so that
        // each multiset of subtrees appears once.
        fn extend(all: &[Tree], left: usize, max_index: usize, children: &mut Vec<usize>, out: &mut Vec<Tree>) {
            if left == 0 {
                out.push(Tree(children.iter().map(|&i| all[i].clone()).collect()));
                return;
            }
            for i in (0..=max_index.min(all.len().saturating_sub(1))).rev() {
                if all.is_empty() || all[i].order() > left {
                    continue;
                }
                children.push(i);
                extend(all, left - all[i].order(), i, children, out);
                children.pop();
            }
        }
        let mut all = vec![Tree(Vec::new())];
        for n in 2..=max {
            let mut new = Vec::new();
            extend(&all, n - 1, all.len() - 1, &mut Vec::new(), &mut new);
            all.extend(new);
        }
        all
    }

    /// The largest residual |Σ b_j Φ_j(t) − 1/γ(t)| over the trees of order ≤ p.
    fn worst_residual(tab: &RosenbrockTableau, p: usize, embedded: bool) -> f64 {
        let s = tab.stages;
        let (alpha, gamma, b, b_hat) = tab.original();
        let mut b_full = alpha;
        for i in 0..s {
            for j in 0..=i {
                b_full[i][j] += gamma[i][j];
            }
        }
        let weights = if embedded { b_hat } else { b };
        trees(p)
            .iter()
            .map(|t| {
                let phi = t.weights(&alpha, &b_full, s);
                let sum: f64 = (0..s).map(|j| weights[j] * phi[j]).sum();
                (sum - 1.0 / t.density()).abs()
            })
            .fold(0.0, f64::max)
    }

    /// k!·bᵀB^(k−1)𝟙, which is 1 for every k ≤ p when R(z) = e^z + O(z^(p+1)).
    fn linear_condition(tab: &RosenbrockTableau, k: usize) -> f64 {
        let s = tab.stages;
        let (alpha, gamma, b, _) = tab.original();
        let mut v = [1.0; MAX_STAGES];
        for _ in 1..k {
            let mut w = [0.0; MAX_STAGES];
            for i in 0..s {
                w[i] = (0..=i).map(|j| (alpha[i][j] + gamma[i][j]) * v[j]).sum();
            }
            v = w;
        }
        (1..=k).map(|i| i as f64).product::<f64>() * (0..s).map(|i| b[i] * v[i]).sum::<f64>()
    }

    #[test]
    fn rodas5p_stability_function_is_one_order_beyond_the_method() {
        // Its R(z) matches e^z through z⁶ (the one-step error on a linear scene falls as h⁷).
        for k in 1..=6 {
            assert!((linear_condition(&RODAS5P, k) - 1.0).abs() < 1e-12, "k = {k}");
        }
        assert!((linear_condition(&RODAS5P, 7) - 1.0).abs() > 1e-3);
        // ROS34PW2's stops at its order.
        assert!((linear_condition(&ROS34PW2, 3) - 1.0).abs() < 1e-14);
        assert!((linear_condition(&ROS34PW2, 4) - 1.0).abs() > 0.1);
    }

    #[test]
    fn tree_counts() {
        let counts: Vec<usize> = (1..=5).map(|p| trees(p).iter().filter(|t| t.order() == p).count()).collect();
        assert_eq!(counts, [1, 1, 2, 4, 9]);
    }

    #[test]
    fn ros34pw2_round_trips_to_its_published_form() {
        let (alpha, gamma, b, b_hat) = ROS34PW2.original();
        // Inverting Γ twice: ~10 ulp of coefficients of size ≤ 2.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-14;
        assert!(close(alpha[2][1], -0.11299064236484185) && close(alpha[3][2], 1.0));
        assert!(close(gamma[3][1], -1.2232505839045147) && close(gamma[2][2], ROS34PW2.gamma));
        assert!(close(b[2], 1.5452602553351020) && close(b_hat[3], 0.2179332607542295));
        // Stiffly accurate: b is the last row of α + Γ.
        for j in 0..4 {
            assert!(close(b[j], alpha[3][j] + gamma[3][j]), "b_{j}");
        }
    }

    #[test]
    fn order_conditions_hold_to_the_published_orders_and_no_further() {
        // Coefficients are given to ~16 digits and enter products of up to five factors of size
        // up to ~150 (Rodas5P's c_ij): residuals of 1e-11 are rounding; a failed condition is O(0.01).
        for (tab, p, p_hat) in [(ROS34PW2, 3, 2), (RODAS5P, 5, 4)] {
            let r = worst_residual(&tab, p, false);
            assert!(r < 1e-11, "{}: order-{p} residual {r:e}", tab.name);
            let r_hat = worst_residual(&tab, p_hat, true);
            assert!(r_hat < 1e-11, "{}: embedded order-{p_hat} residual {r_hat:e}", tab.name);
            assert!(worst_residual(&tab, p + 1, false) > 1e-4, "{} has order > {p}", tab.name);
            assert!(worst_residual(&tab, p_hat + 1, true) > 1e-4, "{} embedded has order > {p_hat}", tab.name);
            assert_eq!(tab.estimate_order, p_hat + 1);
        }
    }
}
