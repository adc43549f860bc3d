//! The decisions of [`super::Auto`]: counting attempts, the stiffness checks, the trials and the
//! switches.

use std::time::Duration;

use super::work::{Snapshot, Work};
use super::{
    Auto, AutoMode, Phase, CHECK_EVERY_EXPLICIT, CHECK_EVERY_IMPLICIT, COST_WINDOW, GAIN_IN, GAIN_OUT, LIMITED_CHECKS,
    LIMITED_H_RHO, MEMORY_RHO_FACTOR, TRIAL_SPACING, TRIAL_STEPS,
};
use crate::integrator::StepStats;
use crate::model::Model;
use crate::state::State;

impl Auto {
    /// The work between two snapshots, solves counted for `mode`; samples the unit costs.
    pub(super) fn count(&mut self, mode: AutoMode, before: &Snapshot, after: &Snapshot, seconds: Option<f64>) -> Work {
        let work = Work {
            evaluations: after.evaluations - before.evaluations,
            assemblies: after.assemblies - before.assemblies,
            factorizations: after.factorizations - before.factorizations,
            solves: match mode {
                AutoMode::Explicit => 0,
                AutoMode::Rosenbrock => self.rosenbrock.tableau().stages,
                AutoMode::Bdf => after.iterations - before.iterations,
            },
        };
        let u = &mut self.units;
        if let Some(seconds) = seconds {
            u.evaluation.sample(seconds, work.evaluations);
        }
        let since = |a: Duration, b: Duration| a.saturating_sub(b).as_secs_f64();
        u.assembly.sample(since(after.time_assembly, before.time_assembly), work.assemblies);
        if mode != AutoMode::Explicit {
            let i = usize::from(mode == AutoMode::Bdf);
            u.factorization[i].sample(since(after.time_factorization, before.time_factorization), work.factorizations);
            u.solve[i].sample(since(after.time_solve, before.time_solve), work.solves);
        }
        work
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
        let work = self.count(AutoMode::Explicit, &before, &Snapshot::of(stats), None);
        self.window.work.add(work);
        self.since_check = 0;
    }

    /// The measured cost of the cheaper implicit scheme, when it was measured at a ρ close to
    /// the current one.
    pub(super) fn remembered_implicit(&self) -> Option<(f64, AutoMode)> {
        let [ros, bdf] = self.implicit_costs;
        let valid = self.memory_rho > 0.0
            && self.rho <= MEMORY_RHO_FACTOR * self.memory_rho
            && self.memory_rho <= MEMORY_RHO_FACTOR * self.rho;
        let best = if ros <= bdf { (ros, AutoMode::Rosenbrock) } else { (bdf, AutoMode::Bdf) };
        (valid && best.0.is_finite()).then_some(best)
    }

    /// What a first trial costs at least: `2·TRIAL_STEPS` Rodas5P steps of one assembly and
    /// 8 evaluations each (its factorizations and solves are not measured yet). Later trials are
    /// spaced by the measured cost of the earlier ones instead (`trial_wait`).
    pub(super) fn trial_estimate(&self) -> f64 {
        if self.trials > 0 {
            return 0.0;
        }
        let per_step =
            Work { evaluations: self.rosenbrock.tableau().stages, assemblies: 1, factorizations: 0, solves: 0 };
        (2 * TRIAL_STEPS) as f64 * per_step.cost(&self.units, AutoMode::Rosenbrock)
    }

    /// Closes the window: its cost (s at the unit costs) and cost per simulated second.
    pub(super) fn close_window(&mut self) -> (f64, f64) {
        let w = std::mem::take(&mut self.window);
        (w.work.cost(&self.units, self.mode), w.cost(&self.units, self.mode))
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
                if self.since_check < CHECK_EVERY_EXPLICIT {
                    return;
                }
                self.check_stiffness(model, state, stats);
                let steps = self.window.steps.max(1);
                let (spent, cost) = self.close_window();
                // The pair's cost at this stiffness is the least of its windows since ρ moved
                // (the first windows after a return from an implicit scheme hold its search for
                // the stable step again, not its running cost).
                let same_rho = self.explicit_rho > 0.0
                    && self.rho <= MEMORY_RHO_FACTOR * self.explicit_rho
                    && self.explicit_rho <= MEMORY_RHO_FACTOR * self.rho;
                if !same_rho || cost < self.explicit_cost {
                    self.explicit_cost = cost;
                    self.explicit_step_cost = spent / steps as f64;
                }
                self.trial_wait -= spent;
                self.spent += spent;
                if self.mean_step * self.rho < LIMITED_H_RHO {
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
                match self.remembered_implicit() {
                    // Measured before at this stiffness: no new trial needed.
                    Some((cost, mode)) if cost * GAIN_IN < self.explicit_cost => {
                        self.switch_to(mode);
                    }
                    Some(_) => {}
                    None if self.trial_wait <= 0.0 && self.spent >= TRIAL_SPACING * self.trial_estimate() => {
                        self.phase = Phase::Trial;
                        self.trials += 1;
                        self.implicit_costs = [f64::INFINITY; 2];
                        // Rosenbrock first: it starts from the step the explicit pair managed.
                        self.switch_to(AutoMode::Rosenbrock);
                    }
                    None => {}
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
                if self.steps_in_mode < length {
                    return;
                }
                let (spent, cost) = self.close_window();
                self.trial_cost += spent;
                self.implicit_costs[usize::from(mode == AutoMode::Bdf)] = cost;
                // Rodas5P's steps no longer than the explicit pair's: accuracy, not stability,
                // limits the step there, and the NDF (order ≤ 5, larger error constants) is
                // not tried.
                if mode == AutoMode::Rosenbrock && self.mean_step > self.explicit_step {
                    self.switch_to(AutoMode::Bdf);
                } else {
                    self.finish_trial();
                }
            }
            (mode, Phase::Running) => {
                if self.since_check < CHECK_EVERY_IMPLICIT {
                    return;
                }
                self.check_stiffness(model, state, stats);
                // Costs over windows of `COST_WINDOW` steps at least (the NDF refactors every
                // ~20 steps: a shorter window would hold one factorization or none).
                let i = usize::from(mode == AutoMode::Bdf);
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
                let (other, other_mode) = match mode {
                    AutoMode::Bdf => (self.implicit_costs[0], AutoMode::Rosenbrock),
                    _ => (self.implicit_costs[1], AutoMode::Bdf),
                };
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
