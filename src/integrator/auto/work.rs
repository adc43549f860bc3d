//! The cost model of [`super::Auto`]: counted work, the scene's unit costs, and windows of steps.

use std::time::Duration;

use super::{AutoMode, Pair};
use crate::integrator::StepStats;

/// Samples behind each unit cost: the least ratio of time to count over this many attempts
/// (a preempted attempt only ever looks slower), then the unit is fixed for the run.
const UNIT_SAMPLES: usize = 32;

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

    /// Seconds at the unit costs `u`, factorizations and solves at those of `mode`, an explicit
    /// mode's evaluations at those of `pair`.
    pub(super) fn cost(&self, u: &UnitCosts, mode: AutoMode, pair: Pair) -> f64 {
        let i = mode.slot();
        let evaluation =
            if mode == AutoMode::Explicit { u.evaluation[pair.slot()].seconds() } else { u.bare_evaluation() };
        self.evaluations as f64 * evaluation
            + self.assemblies as f64 * u.assembly.seconds()
            + self.factorizations as f64 * u.factorization[i].seconds()
            + self.solves as f64 * u.solve[i].seconds()
    }
}

/// The counters of [`StepStats`] that [`Work`] and the unit costs are read from.
#[derive(Clone, Copy, Debug)]
pub(super) struct Snapshot {
    pub(super) evaluations: usize,
    pub(super) assemblies: usize,
    pub(super) factorizations: usize,
    pub(super) iterations: usize,
    pub(super) time_assembly: Duration,
    pub(super) time_factorization: Duration,
    pub(super) time_solve: Duration,
}

impl Snapshot {
    pub(super) fn of(s: &StepStats) -> Self {
        Self {
            evaluations: s.force_evaluations,
            assemblies: s.jacobian_assemblies,
            factorizations: s.factorizations,
            iterations: s.newton_iterations,
            time_assembly: s.time_assembly,
            time_factorization: s.time_factorization,
            time_solve: s.time_solve,
        }
    }
}

/// One unit cost: the least seconds per count seen over up to `UNIT_SAMPLES` samples.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Unit {
    pub(super) least: f64,
    pub(super) samples: usize,
}

impl Unit {
    pub(super) fn sample(&mut self, seconds: f64, count: usize) {
        if count == 0 || self.samples >= UNIT_SAMPLES || !seconds.is_finite() {
            return;
        }
        let s = seconds / count as f64;
        self.least = if self.samples == 0 { s } else { self.least.min(s) };
        self.samples += 1;
    }

    pub(super) fn is_fixed(&self) -> bool {
        self.samples >= UNIT_SAMPLES
    }

    /// Seconds per count (0 before any sample: no such work has been seen).
    pub(super) fn seconds(&self) -> f64 {
        self.least
    }
}

/// Seconds per force evaluation, assembly, factorization and solve of this scene, measured
/// once (the first `UNIT_SAMPLES` attempts that do each) and then fixed, so that every decision
/// after them is a function of counts only. Factorizations and solves are Rodas5P's and the
/// NDF's apart (`[rosenbrock, bdf]`, [`AutoMode::slot`]): the two factor different matrices
/// with different solvers (the NDF's Newton may keep a Cholesky factor where Rodas5P's A
/// needs an LU).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct UnitCosts {
    /// Per evaluation of DOPRI5 and DOP853 ([`Pair::slot`]), each with its own stage
    /// combinations (DOP853's 12 stages combine O(12²) vectors per step, DOPRI5's 7 O(7²)).
    pub(super) evaluation: [Unit; 2],
    pub(super) assembly: Unit,
    pub(super) factorization: [Unit; 2],
    pub(super) solve: [Unit; 2],
}

impl UnitCosts {
    /// Seconds per evaluation outside the explicit pairs: the lesser pair unit measured (the
    /// nearer to a bare evaluation), 0 before any.
    pub(super) fn bare_evaluation(&self) -> f64 {
        match self.evaluation.map(|u| (u.samples > 0).then_some(u.least)) {
            [Some(a), Some(b)] => a.min(b),
            [Some(a), None] | [None, Some(a)] => a,
            [None, None] => 0.0,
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
