//! The cost model of [`super::Auto`]: counted work priced from the scene's sizes, and windows of
//! steps.
//!
//! Every price is a function of sizes only — n free DOFs, the pattern's nnz, the factor's
//! storage L once the first factorization is analysed — so every decision is a function of
//! counts and two runs of a scene switch at the same steps. The coefficients are least-squares
//! style fits (by hand, within 0.6–1.8×) to the per-operation times the previous, timed model
//! measured on the quick suite (release build on the 2-core development machine, load ≈ 2;
//! `docs/auto-check.txt`, "Cost model"): the oscillator bank (n = 48, nnz = 144, L = 96), the
//! 100-particle chain (300, 2 682, 1 491), the 8×8 and 16×16 cloths (186, 5 886, 9 945; 762,
//! 26 910, 66 690) and the 5³ jelly (375, 19 773, 38 385). Only ratios of prices matter to a
//! decision; a machine where vector work and factorizations cost differently shifts the
//! break-even points, not the determinism.

use super::{AutoMode, Pair};
use crate::integrator::StepStats;
use crate::linsolve::LinearSolverKind;

/// Seconds per force evaluation: per free DOF (the particle loop, DOPRI5's stage combinations)
/// and per pattern entry (the forces' terms: a spring's 4 blocks of D² entries). Fit: bank
/// 3.4e-7 s, chain 2.8e-6, cloth-8 3.6e-6, jelly 1.0e-5, cloth-16 1.5e-5 per DOPRI5 evaluation.
const EVALUATION_PER_DOF: f64 = 6e-9;
const EVALUATION_PER_ENTRY: f64 = 3.9e-10;

/// DOP853's extra vector work per evaluation and DOF (12 stages combine O(12²) vectors a step
/// against DOPRI5's O(7²)): measured 7.7–8.1e-9 s on every case above.
const DOP853_PER_DOF: f64 = 7.9e-9;

/// Seconds per assembled pattern entry (K and D): 1.5–3.5e-9 measured.
const ASSEMBLY_PER_ENTRY: f64 = 2.5e-9;

/// Seconds of a triangular solve per factor entry and per DOF (0.8–3.8 ns per entry measured,
/// the small scenes dominated by the per-DOF part).
const SOLVE_PER_FACTOR_ENTRY: f64 = 0.85e-9;
const SOLVE_PER_DOF: f64 = 9e-9;

/// A sparse Cholesky factorization: per DOF, per factor entry, and per L²/n (the flops of a
/// factor with L/n entries per column; exact for a band). Measured: bank 1.9e-6 s, chain
/// 2.6e-5 s.
const CHOLESKY_PER_DOF: f64 = 5e-8;
const CHOLESKY_PER_FACTOR_ENTRY: f64 = 5e-9;
const CHOLESKY_PER_FLOP: f64 = 2e-10;

/// A sparse LU factorization (non-symmetric A: damped cloth and jelly), per DOF: measured
/// 4.1e-6 (cloth-8), 2.1e-6 (jelly), 2.2e-6 (cloth-16) s per DOF.
const LU_PER_DOF: f64 = 2.3e-6;

/// The work that costs: force evaluations, Jacobian assemblies, numeric factorizations and
/// linear solves (Newton iterations of the NDF, stages of Rodas5P).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Work {
    pub(super) evaluations: usize,
    pub(super) assemblies: usize,
    pub(super) factorizations: usize,
    pub(super) solves: usize,
}

impl Work {
    pub(super) fn add(&mut self, o: Work) {
        self.evaluations += o.evaluations;
        self.assemblies += o.assemblies;
        self.factorizations += o.factorizations;
        self.solves += o.solves;
    }

    /// Seconds at the prices `p`, an explicit mode's evaluations at those of `pair`.
    pub(super) fn cost(&self, p: &Prices, mode: AutoMode, pair: Pair) -> f64 {
        let evaluation = if mode == AutoMode::Explicit { p.evaluation(pair) } else { p.evaluation(Pair::Dopri5) };
        self.evaluations as f64 * evaluation
            + self.assemblies as f64 * p.assembly()
            + self.factorizations as f64 * p.factorization()
            + self.solves as f64 * p.solve()
    }
}

/// The counters of [`StepStats`] that [`Work`] is read from.
#[derive(Clone, Copy, Debug)]
pub(super) struct Snapshot {
    pub(super) evaluations: usize,
    pub(super) assemblies: usize,
    pub(super) factorizations: usize,
    pub(super) iterations: usize,
}

impl Snapshot {
    pub(super) fn of(s: &StepStats) -> Self {
        Self {
            evaluations: s.force_evaluations,
            assemblies: s.jacobian_assemblies,
            factorizations: s.factorizations,
            iterations: s.newton_iterations,
        }
    }
}

/// The sizes that price the work of this scene (see the module's fit).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Prices {
    /// Free DOFs n and pattern entries.
    pub(super) dofs: usize,
    pub(super) entries: usize,
    /// Entries of the factor (0 until the first factorization's symbolic analysis: the
    /// pattern's entries stand for it, a lower bound).
    pub(super) factor: usize,
    /// A is factored by LU (non-symmetric K or D), Cholesky otherwise.
    pub(super) lu: bool,
}

impl Prices {
    fn n(&self) -> f64 {
        self.dofs.max(1) as f64
    }

    fn factor_entries(&self) -> f64 {
        (if self.factor > 0 { self.factor } else { self.entries }) as f64
    }

    /// Seconds per force evaluation of the pair `pair` (its stage combinations included).
    pub(super) fn evaluation(&self, pair: Pair) -> f64 {
        let n = self.n();
        let bare = EVALUATION_PER_DOF * n + EVALUATION_PER_ENTRY * self.entries as f64;
        match pair {
            Pair::Dopri5 => bare,
            Pair::Dop853 => bare + DOP853_PER_DOF * n,
        }
    }

    pub(super) fn assembly(&self) -> f64 {
        ASSEMBLY_PER_ENTRY * self.entries as f64
    }

    pub(super) fn factorization(&self) -> f64 {
        let (n, l) = (self.n(), self.factor_entries());
        if self.lu {
            LU_PER_DOF * n
        } else {
            CHOLESKY_PER_DOF * n + CHOLESKY_PER_FACTOR_ENTRY * l + CHOLESKY_PER_FLOP * l * l / n
        }
    }

    pub(super) fn solve(&self) -> f64 {
        SOLVE_PER_FACTOR_ENTRY * self.factor_entries() + SOLVE_PER_DOF * self.n()
    }

    /// Takes the factor's kind from the last factorization (`kind`, when one ran).
    pub(super) fn note_solver(&mut self, kind: Option<LinearSolverKind>) {
        if let Some(kind) = kind {
            self.lu = matches!(kind, LinearSolverKind::Lu);
        }
    }
}

/// The work of the current mode since its last check, and the simulated time it covered.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Window {
    pub(super) work: Work,
    pub(super) covered: f64,
    pub(super) steps: usize,
}

#[cfg(test)]
mod fit {
    use super::{Pair, Prices};

    /// (n, nnz, L, LU?) of one case.
    type Sizes = (usize, usize, usize, bool);

    /// (n, nnz, L, LU?) and the least times per operation (s) the earlier timed model measured
    /// on the quick suite — DOPRI5 and DOP853 evaluation (stage work included), assembly,
    /// factorization, solve (`docs/auto-check.txt`, "Cost model"): the prices must stay within
    /// 2× of each (the factorization within 2.2×: sparse LU's cost is not a function of size
    /// alone).
    const MEASURED: [(Sizes, [f64; 5]); 5] = [
        ((48, 144, 96, false), [3.44e-7, 7.2e-7, 2.3e-7, 1.94e-6, 3.66e-7]),
        ((300, 2682, 1491, false), [2.77e-6, 5.10e-6, 4.07e-6, 2.57e-5, 4.18e-6]),
        ((186, 5886, 9945, true), [3.6e-6, 5.1e-6, 1.9e-5, 7.6e-4, 1.04e-5]),
        ((375, 19773, 38385, true), [1.03e-5, 1.33e-5, 6.9e-5, 7.9e-4, 3.1e-5]),
        ((762, 26910, 66690, true), [1.54e-5, 2.13e-5, 9.4e-5, 1.77e-3, 5.9e-5]),
    ];

    #[test]
    fn the_size_prices_follow_the_measured_unit_times() {
        for ((dofs, entries, factor, lu), measured) in MEASURED {
            let p = Prices { dofs, entries, factor, lu };
            let priced =
                [p.evaluation(Pair::Dopri5), p.evaluation(Pair::Dop853), p.assembly(), p.factorization(), p.solve()];
            for (k, (&a, &b)) in priced.iter().zip(&measured).enumerate() {
                let bound = if k == 3 { 2.2 } else { 2.0 };
                let ratio = a / b;
                assert!(
                    ratio < bound && ratio > 1.0 / bound,
                    "n = {dofs}, operation {k}: priced {a:e}, measured {b:e}"
                );
            }
        }
    }
}
