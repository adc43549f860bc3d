//! The decisions of [`super::Auto`]: counting attempts, the stiffness checks, the trials and the
//! switches.

use super::work::{Snapshot, Window, Work};
use super::{
    Auto, AutoMode, Phase, BUDGET_AFTER, CHECK_EVERY_EXPLICIT, CHECK_EVERY_IMPLICIT, COST_WINDOW, FIRST_CHECKS_EVERY,
    GAIN_IN, GAIN_OUT, LIMITED_CHECKS, LIMITED_H_RHO, MEMORY_RHO_FACTOR, OVERRUN, PAIR_TRIAL_SPACING,
    PAIR_TRIAL_WINDOWS, TRIAL_SPACING, TRIAL_STEPS,
};
use crate::integrator::StepStats;
use crate::model::Model;
use crate::state::State;

impl Auto {
    /// The work between two snapshots, solves counted for `mode`.
    pub(super) fn count(&self, mode: AutoMode, before: &Snapshot, after: &Snapshot) -> Work {
        Work {
            evaluations: after.evaluations - before.evaluations,
            assemblies: after.assemblies - before.assemblies,
            factorizations: after.factorizations - before.factorizations,
            solves: match mode {
                AutoMode::Explicit => 0,
                AutoMode::Rosenbrock => self.rosenbrock.tableau().stages,
                AutoMode::Bdf => after.iterations - before.iterations,
            },
        }
    }

    /// Seconds of `work` done in `mode` at the scene's prices (explicit work at the running
    /// pair's).
    pub(super) fn cost_of(&self, work: &Work, mode: AutoMode) -> f64 {
        work.cost(&self.prices, mode, self.pair)
    }

    /// Seconds per simulated second of the window `w` done in `mode` (∞ before any step).
    pub(super) fn rate_of(&self, w: &Window, mode: AutoMode) -> f64 {
        if w.covered > 0.0 {
            self.cost_of(&w.work, mode) / w.covered
        } else {
            f64::INFINITY
        }
    }

    /// The explicit pair's stability-limited step at the current ρ: its last measured mean
    /// step scaled by ρ then / ρ now (∞ when it has not run limited).
    pub(super) fn predicted_explicit_step(&self) -> f64 {
        let h = self.explicit_step * self.explicit_rho / self.rho;
        if h.is_finite() && h > 0.0 {
            h
        } else {
            f64::INFINITY
        }
    }

    /// Estimates ρ at the accepted state; its work (one assembly) is the current window's.
    pub(super) fn check_stiffness<const D: usize>(
        &mut self,
        model: &mut Model<D>,
        state: &State<D>,
        stats: &mut StepStats,
    ) {
        let before = Snapshot::of(stats);
        self.rho = self.stiffness.spectral_radius(model, state, stats);
        let work = self.count(AutoMode::Explicit, &before, &Snapshot::of(stats));
        self.window.work.add(work);
        self.candidate.work.add(work);
        self.since_check = 0;
    }

    /// The cheapest measured implicit scheme other than `except`: (cost, mode), ∞ if none.
    fn cheapest_implicit(&self, except: Option<AutoMode>) -> (f64, AutoMode) {
        [AutoMode::Rosenbrock, AutoMode::Bdf]
            .into_iter()
            .filter(|m| Some(*m) != except)
            .map(|m| (self.implicit_costs[m.slot()], m))
            .fold((f64::INFINITY, AutoMode::Rosenbrock), |b, c| if c.0 < b.0 { c } else { b })
    }

    /// The measured cost of the cheapest implicit scheme, when it was measured at a ρ close to
    /// the current one.
    pub(super) fn remembered_implicit(&self) -> Option<(f64, AutoMode)> {
        let valid = self.memory_rho > 0.0 && same(self.rho, self.memory_rho);
        let best = self.cheapest_implicit(None);
        (valid && best.0.is_finite()).then_some(best)
    }

    /// What a first trial costs: `TRIAL_STEPS` Rodas5P steps of one assembly, one
    /// factorization and s solves and evaluations each (s stages), at the scene's prices (the
    /// factor's fill not known yet: the pattern's entries stand for it). Waiting for the pair to
    /// spend `TRIAL_SPACING`× this bounds a first trial to 1/`TRIAL_SPACING` of the run so far
    /// and lets it run whole (judged on its second half, past the climb from the explicit
    /// step). Later trials are spaced by the counted cost of the earlier ones (`trial_wait`).
    pub(super) fn trial_estimate(&self) -> f64 {
        if self.trials > 0 {
            return 0.0;
        }
        let s = self.rosenbrock.tableau().stages;
        let per_step = Work { evaluations: s, assemblies: 1, factorizations: 1, solves: s };
        TRIAL_STEPS as f64 * self.cost_of(&per_step, AutoMode::Rosenbrock)
    }

    /// Closes the window: its cost (s at the scene's prices) and cost per simulated second.
    pub(super) fn close_window(&mut self) -> (f64, f64) {
        let w = std::mem::take(&mut self.window);
        (self.cost_of(&w.work, self.mode), self.rate_of(&w, self.mode))
    }

    /// Ends a trial candidate's run: on to the next candidate, or the end of the trial.
    fn next_candidate(&mut self, mode: AutoMode, over_budget: bool) {
        let list = self.candidates();
        let next = list.iter().position(|m| *m == mode).and_then(|i| list.get(i + 1)).copied();
        // Rodas5P's steps no longer than the explicit pair's: accuracy, not stability, limits
        // the step there, and the NDF (order ≤ 5, larger error constants) is not tried. Nor
        // after a candidate stopped at its budget: its steps are dear here, and the NDF starts
        // at order 1, whose long steps damp undamped fast modes (0.18 m on chain-100-k1e6 at
        // rtol 1e-3 when it was tried after a stopped Rodas5P; 3·10⁻⁵ m when not).
        let accuracy_limited = mode == AutoMode::Rosenbrock && self.mean_step <= self.explicit_step;
        match next {
            Some(next) if !accuracy_limited && !over_budget => self.switch_to(next),
            _ => self.finish_trial(),
        }
    }

    /// Ends a trial: keeps the cheapest of the explicit pair and the candidates tried.
    pub(super) fn finish_trial(&mut self) {
        self.phase = Phase::Running;
        self.memory_rho = self.rho;
        match self.remembered_implicit() {
            Some((cost, mode)) if cost * GAIN_IN < self.explicit_cost => {
                self.spacing = TRIAL_SPACING;
                self.trial_cost = 0.0;
                self.switch_to(mode);
            }
            _ => {
                self.trial_wait = self.spacing * self.trial_cost;
                self.spacing *= 2.0;
                self.trial_cost = 0.0;
                self.switch_to(AutoMode::Explicit);
            }
        }
    }

    /// At the start of an attempt from a newly accepted state: decides whether to switch.
    pub(super) fn review<const D: usize>(&mut self, model: &mut Model<D>, state: &State<D>, stats: &mut StepStats) {
        match (self.mode, self.phase) {
            (AutoMode::Explicit, _) => {
                // The early probe: at steps `FIRST_CHECKS_EVERY` and 2·`FIRST_CHECKS_EVERY` of
                // the run (the second warm-started, cheap), every `CHECK_EVERY_EXPLICIT` after.
                let early = self.switches == 0 && self.steps_in_mode <= 2 * FIRST_CHECKS_EVERY;
                let every = if early { FIRST_CHECKS_EVERY } else { CHECK_EVERY_EXPLICIT };
                if self.since_check < every {
                    return;
                }
                self.check_stiffness(model, state, stats);
                let steps = self.window.steps.max(1);
                let closed = self.window;
                let (spent, cost) = self.close_window();
                // The pair's cost at this stiffness is the least of its windows since ρ moved
                // (the first windows after a return from an implicit scheme hold its search for
                // the stable step again, not its running cost).
                let same_rho = self.explicit_rho > 0.0 && same(self.rho, self.explicit_rho);
                if !same_rho || cost < self.explicit_cost {
                    self.explicit_cost = cost;
                    self.explicit_step_cost = spent / steps as f64;
                }
                self.trial_wait -= spent;
                self.spent += spent;
                // Each pair's least window cost at this ρ (both forgotten when ρ moves).
                if !same(self.rho, self.pair_rho) {
                    self.pair_costs = [f64::INFINITY; 2];
                    self.pair_rho = self.rho;
                    self.stint = Window::default();
                }
                let p = self.pair.slot();
                // During the other pair's trial the least of its windows; otherwise the mean over
                // the stint at this ρ but its first `CHECK_EVERY_EXPLICIT` steps (the search for
                // the stable step): the cost of a pair drifts along a run (DOP853 on
                // cloth-8-k1e4 at rtol 10⁻⁶: 0.030 s/s early, 0.06 averaged over the run), and
                // the choice follows it; a mean, not the latest window, which rejections and
                // checks make jump by 2× (chain-100-k1e6: 0.16–0.32 s/s).
                let first_window = self.steps_in_mode <= CHECK_EVERY_EXPLICIT;
                if !first_window {
                    self.stint.work.add(closed.work);
                    self.stint.covered += closed.covered;
                }
                if self.pair_trial > 0 || self.pair_costs[p].is_infinite() {
                    self.pair_costs[p] = self.pair_costs[p].min(cost);
                } else if self.stint.covered > 0.0 {
                    self.pair_costs[p] = self.rate_of(&self.stint, AutoMode::Explicit);
                }
                let limited = self.mean_step * self.rho >= LIMITED_H_RHO;
                let other = self.pair.other();
                if self.pair_trial == 0
                    && self.steps_in_mode >= self.pair_dwell
                    && self.pair_costs[other.slot()] * GAIN_OUT < self.pair_costs[p]
                {
                    // The running pair now costs `GAIN_OUT`× what the other cost at this ρ: back
                    // to the other (a counted switch), after a dwell doubled by each such switch.
                    self.pair_dwell *= 2;
                    self.switch_pair(other);
                    self.explicit_cost = self.pair_costs[other.slot()];
                    return;
                }
                if self.pair_trial > 0 {
                    self.pair_trial -= 1;
                    if self.pair_trial == 0 {
                        // The other pair's trial is over: back to the pair rtol chose unless the
                        // tried one was `GAIN_IN`× cheaper (the two differ in error as well: a
                        // lower order must repay its larger error, a higher one its price).
                        if !keeps_tried_pair(self.pair_costs[p], self.pair_costs[other.slot()]) {
                            self.switch_pair(other);
                        }
                        self.explicit_cost = self.pair_costs[self.pair.slot()];
                    }
                    if !limited {
                        self.limited_checks = 0;
                    }
                    return;
                }
                if !limited {
                    self.limited_checks = 0;
                    return;
                }
                self.limited_checks += 1;
                self.explicit_step = self.mean_step;
                self.explicit_rho = self.rho;
                self.explicit_limited_cost = self.explicit_cost;
                if self.limited_checks < LIMITED_CHECKS {
                    return;
                }
                // Limited by stability: an implicit trial first (the larger gain when it wins),
                // unless one was measured at this stiffness, the guard ruled the implicit
                // partners out, or the explicit pair has not yet spent `TRIAL_SPACING`× what it
                // costs; then, at a new ρ, the other explicit pair (its step is set by ρ as this
                // one's is, at another cost per stable interval).
                let remembered = self.remembered_implicit();
                let trial_due = remembered.is_none()
                    && self.trial_wait <= 0.0
                    && self.spent >= TRIAL_SPACING * self.trial_estimate();
                match remembered {
                    // Measured before at this stiffness: no new trial needed.
                    Some((cost, mode)) if cost * GAIN_IN < self.explicit_cost => {
                        self.switch_to(mode);
                    }
                    _ if trial_due => {
                        self.phase = Phase::Trial;
                        self.trials += 1;
                        self.implicit_costs = [f64::INFINITY; 2];
                        self.switch_to(self.candidates()[0]);
                    }
                    // Not before the pair ran `PAIR_TRIAL_SPACING`× the trial's steps itself: the
                    // trial then costs at most that share of the run so far (cloth-8-k1e2 at
                    // rtol 10⁻⁶, 170 steps, ended inside a trial begun at step 100).
                    _ if self.pair_costs[self.pair.other().slot()].is_infinite()
                        && self.steps_in_mode >= PAIR_TRIAL_SPACING * PAIR_TRIAL_WINDOWS * CHECK_EVERY_EXPLICIT =>
                    {
                        self.switch_pair(self.pair.other());
                        self.pair_trial = PAIR_TRIAL_WINDOWS;
                    }
                    _ => {}
                }
            }
            (mode, Phase::Trial) => {
                // The NDF's trial is twice as long: it starts at order 1 and climbs one order
                // per q + 1 equal steps.
                let length = if mode == AutoMode::Bdf { 2 * TRIAL_STEPS } else { TRIAL_STEPS };
                if self.steps_in_mode == length / 2 {
                    // Only the second half is judged: the start is a one-off cost.
                    self.trial_cost += self.close_window().0;
                }
                if self.since_check >= CHECK_EVERY_IMPLICIT {
                    // A trial that outlives the stiffness that called it ends with it.
                    self.check_stiffness(model, state, stats);
                    if self.rho * MEMORY_RHO_FACTOR < self.entry_rho {
                        self.close_window();
                        self.trial_cost = 0.0;
                        self.phase = Phase::Running;
                        self.switch_to(AutoMode::Explicit);
                        return;
                    }
                }
                // The budget: a candidate costs at most 1/`TRIAL_SPACING` of the explicit spend
                // so far (`OVERRUN`× that while its step still grows). Not before
                // `BUDGET_AFTER` steps: a verdict on fewer is a verdict on its start.
                let budget = self.spent / TRIAL_SPACING * if self.growing { OVERRUN } else { 1.0 };
                let over_budget =
                    self.steps_in_mode >= BUDGET_AFTER && self.cost_of(&self.candidate.work, mode) > budget;
                if self.steps_in_mode < length && !over_budget {
                    return;
                }
                // Stopped early: judged on all its steps, start included (an upper bound), or
                // on its last step when that is cheaper (its step still growing from the
                // explicit one: the rate it has reached, counted, not a guess).
                let whole = self.rate_of(&self.candidate, mode).min(self.last_rate);
                let (spent, cost) = self.close_window();
                self.trial_cost += spent;
                self.implicit_costs[mode.slot()] = if self.steps_in_mode < length { whole } else { cost };
                self.next_candidate(mode, over_budget);
            }
            (mode, Phase::Running) => {
                if self.since_check < CHECK_EVERY_IMPLICIT {
                    return;
                }
                self.check_stiffness(model, state, stats);
                // Costs over windows of `COST_WINDOW` steps at least (the NDF refactors every
                // ~20 steps: a shorter window would hold one factorization or none).
                let i = mode.slot();
                if self.window.steps >= COST_WINDOW {
                    self.implicit_costs[i] = self.close_window().1;
                    self.memory_rho = self.rho;
                }
                let cost = self.implicit_costs[i];
                // Not stiff any more — the explicit pair takes this step stably, and the
                // stiffness that called the implicit scheme has gone (ρ fell) or the pair is no
                // dearer at this step: back at once.
                let at_this_step = self.explicit_step_cost / self.last_step;
                let relaxed = self.rho * MEMORY_RHO_FACTOR < self.entry_rho;
                let not_stiff = self.last_step * self.rho < 0.5 * LIMITED_H_RHO && (relaxed || at_this_step < cost);
                // Otherwise only after the dwell and with the hysteresis gain, against its
                // stability-limited cost scaled by the change of ρ (its step ∝ 1/ρ).
                let explicit = if self.explicit_rho > 0.0 {
                    self.explicit_limited_cost * self.rho / self.explicit_rho
                } else {
                    at_this_step
                };
                let settled = self.steps_in_mode >= self.dwell;
                let (other, other_mode) = self.cheapest_implicit(Some(mode));
                if not_stiff || (settled && explicit * GAIN_OUT < cost.min(other)) {
                    self.dwell *= 2;
                    self.switch_to(AutoMode::Explicit);
                } else if settled && other * GAIN_OUT < cost {
                    // The other implicit scheme measured cheaper (at this ρ) than this one runs.
                    self.dwell *= 2;
                    self.switch_to(other_mode);
                }
            }
        }
    }
}

/// ρ and ρ' within `MEMORY_RHO_FACTOR` of each other (both positive).
fn same(rho: f64, other: f64) -> bool {
    rho > 0.0 && other > 0.0 && rho <= MEMORY_RHO_FACTOR * other && other <= MEMORY_RHO_FACTOR * rho
}

/// After the other pair's trial: keep the tried pair (cost `tried` per simulated second) over
/// the one rtol chose (`chosen`) only when it is `GAIN_IN`× cheaper; an unmeasured (∞) tried
/// pair is never kept.
fn keeps_tried_pair(tried: f64, chosen: f64) -> bool {
    tried * GAIN_IN < chosen
}

#[cfg(test)]
mod pair_choice {
    use super::{keeps_tried_pair, GAIN_IN};

    #[test]
    fn the_tried_pair_is_kept_only_when_clearly_cheaper() {
        // Planted costs (s per simulated second): DOPRI5 at 0.18 against DOP853 at 0.23 (the
        // 8×8 k = 10⁶ cloth's measured run times) is kept; at 0.21 (within the hysteresis) it
        // is not; nor a pair that never closed a window (∞), nor one dearer.
        assert!(keeps_tried_pair(0.18, 0.23));
        assert!(!keeps_tried_pair(0.23 / GAIN_IN, 0.23));
        assert!(!keeps_tried_pair(0.21, 0.23));
        assert!(!keeps_tried_pair(f64::INFINITY, 0.23));
        assert!(!keeps_tried_pair(0.3, 0.23));
        assert!(keeps_tried_pair(0.1, f64::INFINITY));
    }
}
