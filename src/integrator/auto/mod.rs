mod review;
mod work;

use super::adaptive::{AdaptiveOptions, ErrorNorm};
use super::explicit::{Dop853, Dopri5};
use super::implicit::{bdf_stability, BdfFamily, NewtonOptions, Rodas5p, StiffnessEstimate, VariableBdf};
use super::{Implicitness, Scheme, SchemeInfo, SchemeType, StepError, StepStats};
use crate::model::Model;
use crate::state::State;
use work::{Prices, Snapshot, Window, Work};

/// At or below this rtol the run starts with DOP853, above it with DOPRI5 (while accuracy
/// limits the step, the higher order takes fewer evaluations at tight tolerances); once the
/// pair runs limited by stability the other pair is tried and the cheaper kept.
const DOP853_AT_OR_BELOW: f64 = 1e-3;

/// Windows of `CHECK_EVERY_EXPLICIT` steps the other explicit pair runs when tried (its cost is
/// the least of them: the first holds its search for its own stable step).
const PAIR_TRIAL_WINDOWS: usize = 2;

/// A pair trial waits until the running pair has taken this many times the trial's steps.
const PAIR_TRIAL_SPACING: usize = 2;

/// Accepted explicit steps between two stiffness checks.
const CHECK_EVERY_EXPLICIT: usize = 40;

/// Accepted explicit steps between two checks over a mode's first `CHECK_EVERY_EXPLICIT`
/// steps: an early probe, so that a run limited by stability from its start reaches its first
/// trial after `LIMITED_CHECKS`·10 steps, not 80 (a check costs one assembly and a few
/// products with K, ≈ 1–10 % of 10 explicit steps).
const FIRST_CHECKS_EVERY: usize = 10;

/// Accepted implicit steps between two checks (an implicit step costs far more than a check).
const CHECK_EVERY_IMPLICIT: usize = 8;

/// An explicit pair counts as limited by stability when its mean step h has h·ρ ≥ this. Under
/// error control both pairs settle near h·ρ ≈ 1.4–1.8 on undamped stiff springs (the imaginary
/// axis) and 3–4.5 on damped ones: below 1, accuracy limits them.
const LIMITED_H_RHO: f64 = 1.0;

/// Consecutive limited checks before the explicit pair is judged stiff (one check can catch a
/// step that happened to grow near the stability limit).
const LIMITED_CHECKS: usize = 2;

/// A fixed step of the explicit pair is taken while h·ρ is below this (a margin inside the
/// imaginary-axis stability limits, ≈ 3.4 for DOPRI5 and ≈ 6 for DOP853's eighth-order step).
const FIXED_STEP_H_RHO: f64 = 2.5;

/// To an implicit scheme only when it is this much cheaper per simulated second than the
/// explicit pair, and back only when the explicit pair is predicted `GAIN_OUT`× cheaper: the
/// gap between the two is the hysteresis that keeps a run from switching back and forth.
const GAIN_IN: f64 = 1.2;
const GAIN_OUT: f64 = 1.5;

/// Accepted steps of each implicit trial; its cost is judged on the second half (the start —
/// BDF's order 1, Rosenbrock's first steps growing from the explicit step — is what a switch
/// costs once, not the running rate).
const TRIAL_STEPS: usize = 24;

/// After a failed trial the explicit pair runs until it has spent this many times the trials'
/// cost before the next (doubled after each further failure), and a trial stops once it has
/// cost 1/this of what the explicit pair spent so far: trials cost at most about 1/(1 + this)
/// of the run whatever their factorizations cost (unknown before the first).
const TRIAL_SPACING: f64 = 8.0;

/// Accepted steps of a trial candidate before its budget is checked (see `TRIAL_SPACING`).
const BUDGET_AFTER: usize = 4;

/// A candidate whose accepted step still grows by this factor a step may overrun its budget
/// (up to `OVERRUN`×): it starts from the explicit pair's step and is judged on the rate it
/// reaches, and Rodas5P needs ≈ 10× that step to win on the oscillator bank at rtol 10⁻³,
/// which its controller reaches in a few steps more than the budget allows. A candidate that
/// stopped growing is judged at once.
const STILL_GROWING: f64 = 1.5;
const OVERRUN: f64 = 4.0;

/// Weight of the newest step in the running mean of the step size.
const STEP_AVERAGE: f64 = 0.25;

/// Least accepted steps of a running implicit scheme's cost window.
const COST_WINDOW: usize = 24;

/// A remembered implicit cost stands for the current one while ρ has moved by less than this
/// factor since it was measured.
const MEMORY_RHO_FACTOR: f64 = 1.5;

/// Who takes the steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutoMode {
    /// The explicit pair.
    Explicit,
    /// Rodas5P.
    Rosenbrock,
    /// The variable-order NDF.
    Bdf,
}

impl AutoMode {
    /// The slot of an implicit mode in the per-scheme costs (Rodas5P 0, NDF 1; the explicit
    /// pair, which neither factors nor solves, shares slot 0).
    fn slot(self) -> usize {
        match self {
            AutoMode::Explicit | AutoMode::Rosenbrock => 0,
            AutoMode::Bdf => 1,
        }
    }
}

/// The explicit partner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pair {
    Dopri5,
    Dop853,
}

impl Pair {
    fn other(self) -> Pair {
        match self {
            Pair::Dopri5 => Pair::Dop853,
            Pair::Dop853 => Pair::Dopri5,
        }
    }
    fn slot(self) -> usize {
        usize::from(self == Pair::Dop853)
    }
}

/// The phase of the choice.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Running the current mode.
    Running,
    /// Trying the implicit candidates in turn.
    Trial,
}

/// The automatic choice between an explicit pair (DOP853 or DOPRI5) and two implicit schemes —
/// Rodas5P (`Rosenbrock`, L-stable, the better on oscillatory stiffness) and the variable-order
/// NDF ([`VariableBdf`], the better on damped stiffness) — switching during the run: LSODA's idea (Petzold, *SIAM J. Sci. Stat. Comput.* 4,
/// 1983), with costs counted as LSODA does rather than timed.
///
/// - **Cost model.** Every attempt's work is counted from [`StepStats`]: force evaluations
///   n_f, assemblies n_a, factorizations n_F and linear solves n_s (Newton iterations of the
///   NDF, 8 stages of Rodas5P). A mode's cost per simulated second is
///   (n_f·c_f + n_a·c_a + n_F·c_F + n_s·c_s)/Δt over a window of its steps, rejected ones
///   included. The prices c are functions of the scene's sizes (free DOFs n, the pattern's
///   nnz, the factor's storage L once Rodas5P has factored A, LU or Cholesky), fitted once to
///   measured operation times (`work.rs`): no timer enters a decision, so two runs of a scene
///   make the same switches at the same steps.
/// - **Stiffness test.** The spectral radius ρ of the Jacobian is estimated
///   ([`StiffnessEstimate`]) at accepted explicit steps 10 and 20 of the run (the early probe,
///   `FIRST_CHECKS_EVERY`), then every `CHECK_EVERY_EXPLICIT`. When the mean step has
///   h·ρ ≥ `LIMITED_H_RHO` at `LIMITED_CHECKS` checks in a row, the pair is limited by
///   stability rather than accuracy, and an implicit scheme may take larger steps.
/// - **Trials.** A stiff verdict runs Rodas5P, then the NDF, for `TRIAL_STEPS` steps each,
///   costs each on the second half of its trial (the NDF's trial is twice as long: it climbs
///   from order 1), and switches to the cheaper only when it is `GAIN_IN`× cheaper than the
///   explicit pair. The first trial waits until the pair has spent `TRIAL_SPACING`× what
///   `TRIAL_STEPS` Rodas5P steps cost at the scene's prices (factorizations included), so a
///   failed trial costs a bounded share of a short run. Each candidate stops once it has cost
///   1/`TRIAL_SPACING` of what the explicit pair has spent so far (from its `BUDGET_AFTER`-th
///   step; up to `OVERRUN`× that while its step still grows by `STILL_GROWING`× a step), and
///   is then judged on the lesser of its whole rate and its last step's rate — a clear verdict
///   at once — and ends the trial (the NDF, next, would start at order 1). The NDF is not
///   tried when Rodas5P's steps were no longer than the pair's (accuracy, not stability,
///   limits the step there). A failed trial's cost is remembered while ρ stays within
///   `MEMORY_RHO_FACTOR` (no new trial at that stiffness: the back-off), and the next trial at
///   a new ρ waits until the pair has spent `TRIAL_SPACING`× (then twice that, …) the trials'
///   cost. The trial ends, back to the pair, when ρ falls by more than `MEMORY_RHO_FACTOR`.
///   Adaptive BDF2 is not a candidate: at rtol 10⁻³ its trial alone damped the undamped stiff
///   scenes' fast modes into a 10⁻²–10⁻¹ m error (`docs/auto-check.txt`, session 6).
///   Undamped fast modes need no guard beyond the error estimate: it covers velocities, and an
///   excited fast mode's velocity error keeps Rodas5P's step at the explicit pair's (the
///   oscillator bank at rtol 10⁻³: h = 1.6–1.9 ms, h·ρ ≈ 1.8, ω = 1000 with 0.1 m/s), so it
///   is damped only where its velocity is below the tolerance.
/// - **Which explicit pair.** The run starts with DOP853 at rtol ≤ 10⁻³, DOPRI5 above (while
///   accuracy limits the step, the higher order wins at tight tolerances). When the pair is
///   judged limited by stability and no implicit trial is due, once it has run
///   `PAIR_TRIAL_SPACING`× the trial's steps itself, the other pair runs for `PAIR_TRIAL_WINDOWS`
///   windows and is kept when its counted cost per simulated second (the least of its
///   windows) is `GAIN_IN`× below the first's. After that, each pair's cost is its latest
///   window (but a stint's first, which holds the search for the stable step), and the run
///   changes pair when the running one costs `GAIN_OUT`× what the other cost at that ρ, after a
///   dwell of `PAIR_TRIAL_WINDOWS`·`CHECK_EVERY_EXPLICIT` steps doubled by each change: a
///   pair's cost drifts along a run (DOP853 on cloth-8-k1e4 at rtol 10⁻⁶ costs 0.030 s per
///   simulated second early, twice that later, where DOPRI5 is cheaper).
/// - **Back, or to the other implicit scheme.** While implicit, ρ is checked every
///   `CHECK_EVERY_IMPLICIT` steps and the cost measured over windows of at least
///   `COST_WINDOW` steps. The run returns to the explicit pair at once when the implicit step
///   has h·ρ < ½·`LIMITED_H_RHO` (the scene is no longer stiff) and either ρ fell by more
///   than `MEMORY_RHO_FACTOR` since the run left the pair or the pair would be cheaper taking
///   that same step; otherwise only after a dwell (`3·CHECK_EVERY_IMPLICIT` steps,
///   doubled by every return) and when the pair's cost predicted from its stability-limited
///   runs — the least window cost measured at that ρ, scaled by ρ now / ρ then (its step is
///   ∝ 1/ρ) — is `GAIN_OUT`× below the implicit one; or it moves to the other implicit
///   scheme when that one's measured cost is `GAIN_OUT`× below.
///
/// Every switch is counted in [`StepStats::scheme_switches`], and
/// [`Scheme::active_scheme`] names the scheme of the last step. Every step meets the
/// tolerance whatever the choice.
///
/// ```
/// use stiff::integrator::Auto;
/// use stiff::prelude::*;
/// // A soft oscillator (ω = 1) is not stiff: the stiffness test never asks for an implicit
/// // scheme, so the whole run is DOP853's (rtol ≤ 10⁻³), with no switch: 17 steps over one
/// // period, ending within 1.1e-10 of the exact x(2π) = 1.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0)?;
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring])))?;
/// let options = AdaptiveOptions::with_tolerances(1e-8, 1e-8);
/// let scheme = Auto::new(&options, NewtonOptions::default());
/// let mut stepper = AdaptiveStepper::new(Box::new(scheme), options)?;
/// let stats = stepper.run_until(&mut sys, std::f64::consts::TAU, |_, _| {})?;
/// assert_eq!(stepper.scheme().active_scheme(), "dop853");
/// assert_eq!(stats.work.scheme_switches, 0);
/// assert!((sys.positions()[0][0] - 1.0).abs() < 1e-7);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Auto {
    dopri5: Dopri5,
    dop853: Dop853,
    /// The explicit pair that runs in `AutoMode::Explicit`.
    pair: Pair,
    rosenbrock: Rodas5p,
    bdf: VariableBdf,
    mode: AutoMode,
    phase: Phase,
    stiffness: StiffnessEstimate,
    /// The sizes that price the counted work, and the topology they were read at.
    prices: Prices,
    topology: Option<u64>,
    /// Work since the last accepted step, and the cost per simulated second of that step.
    step_work: Work,
    last_rate: f64,
    /// Work of the current mode since its last check (or the trial's second half).
    window: Window,
    /// Accepted steps in the current mode, and since the last stiffness check.
    steps_in_mode: usize,
    since_check: usize,
    /// Running mean of the accepted step in the current mode, and the last one.
    mean_step: f64,
    last_step: f64,
    /// The last accepted step was `STILL_GROWING`× the one before in the same mode.
    growing: bool,
    /// Consecutive explicit checks that found the pair limited by stability.
    limited_checks: usize,
    /// Measured explicit cost: per simulated second, per accepted step; its mean step and ρ
    /// when it last ran limited by stability.
    explicit_cost: f64,
    explicit_step_cost: f64,
    explicit_limited_cost: f64,
    explicit_step: f64,
    explicit_rho: f64,
    /// Costs per simulated second of Rodas5P and the NDF (∞: not measured).
    implicit_costs: [f64; 2],
    /// Work of the running trial candidate since it started, and the simulated time it covered.
    candidate: Window,
    /// Least window cost per simulated second of DOPRI5 and DOP853 at ρ ≈ `pair_rho`
    /// (∞: not run there), and the windows left of the other pair's trial.
    pair_costs: [f64; 2],
    pair_rho: f64,
    pair_trial: usize,
    /// The running pair's windows since its stint began at this ρ, the first
    /// `CHECK_EVERY_EXPLICIT` steps left out (its cost once the step has settled).
    stint: Window,
    /// Explicit steps before a cost-based change of pair (doubled after each).
    pair_dwell: usize,
    /// Cost (s at the scene's prices) of the trials since the last successful one.
    trial_cost: f64,
    /// Explicit cost still to spend before the next trial, and the spacing factor.
    trial_wait: f64,
    spacing: f64,
    /// Cost (s at the scene's prices) of the explicit pair's windows so far.
    spent: f64,
    /// Trials run.
    trials: usize,
    /// Implicit steps before a cost-based return to the explicit pair is considered.
    dwell: usize,
    /// Last estimated ρ, and ρ when the run last left the explicit pair.
    rho: f64,
    entry_rho: f64,
    /// ρ at which `implicit_costs` were measured.
    memory_rho: f64,
    /// A switch happened and is not yet counted in an attempt's stats.
    switch_pending: bool,
    /// An accepted step happened since the last review.
    review_due: bool,
    switches: usize,
}

impl Auto {
    /// The automatic scheme for `options` (the explicit pair is chosen by rtol), the NDF with
    /// `newton` as the base of its Newton options.
    pub fn new(options: &AdaptiveOptions, newton: NewtonOptions) -> Self {
        Self {
            dopri5: Dopri5::default(),
            dop853: Dop853::default(),
            pair: Self::pair_for(options.rtol),
            rosenbrock: Rodas5p::rodas5p(),
            bdf: VariableBdf::new(BdfFamily::Ndf, newton),
            mode: AutoMode::Explicit,
            phase: Phase::Running,
            stiffness: StiffnessEstimate::default(),
            prices: Prices::default(),
            topology: None,
            step_work: Work::default(),
            last_rate: f64::INFINITY,
            window: Window::default(),
            steps_in_mode: 0,
            since_check: 0,
            mean_step: 0.0,
            last_step: 0.0,
            growing: false,
            limited_checks: 0,
            explicit_cost: f64::INFINITY,
            explicit_step_cost: f64::NAN,
            explicit_limited_cost: f64::INFINITY,
            explicit_step: f64::NAN,
            explicit_rho: f64::NAN,
            implicit_costs: [f64::INFINITY; 2],
            candidate: Window::default(),
            pair_costs: [f64::INFINITY; 2],
            pair_rho: 0.0,
            pair_trial: 0,
            pair_dwell: PAIR_TRIAL_WINDOWS * CHECK_EVERY_EXPLICIT,
            stint: Window::default(),
            trial_cost: 0.0,
            trial_wait: 0.0,
            spacing: TRIAL_SPACING,
            spent: 0.0,
            trials: 0,
            dwell: 3 * CHECK_EVERY_IMPLICIT,
            rho: 0.0,
            entry_rho: 0.0,
            memory_rho: 0.0,
            switch_pending: false,
            review_due: false,
            switches: 0,
        }
    }

    /// Reads the sizes that price the work when the topology moved (n, the pattern's entries;
    /// the factor's fill waits for the next factorization).
    fn fit_prices<const D: usize>(&mut self, model: &mut Model<D>) {
        let topology = model.topology_version();
        if self.topology == Some(topology) {
            return;
        }
        self.topology = Some(topology);
        let pattern = model.pattern();
        let (dofs, entries) = (pattern.dim(), pattern.nnz());
        self.prices = Prices { dofs, entries, factor: 0, lu: !model.properties().symmetric };
    }

    fn pair_for(rtol: f64) -> Pair {
        if rtol <= DOP853_AT_OR_BELOW {
            Pair::Dop853
        } else {
            Pair::Dopri5
        }
    }

    /// Who takes the steps now.
    pub fn mode(&self) -> AutoMode {
        self.mode
    }

    /// Switches made so far.
    pub fn switches(&self) -> usize {
        self.switches
    }

    /// The last spectral-radius estimate ρ (1/s; 0 before the first check).
    pub fn spectral_radius(&self) -> f64 {
        self.rho
    }

    fn current<const D: usize>(&mut self) -> &mut dyn Scheme<D> {
        match (self.mode, self.pair) {
            (AutoMode::Explicit, Pair::Dopri5) => &mut self.dopri5,
            (AutoMode::Explicit, Pair::Dop853) => &mut self.dop853,
            (AutoMode::Rosenbrock, _) => &mut self.rosenbrock,
            (AutoMode::Bdf, _) => &mut self.bdf,
        }
    }

    fn current_ref<const D: usize>(&self) -> &dyn Scheme<D> {
        match (self.mode, self.pair) {
            (AutoMode::Explicit, Pair::Dopri5) => &self.dopri5,
            (AutoMode::Explicit, Pair::Dop853) => &self.dop853,
            (AutoMode::Rosenbrock, _) => &self.rosenbrock,
            (AutoMode::Bdf, _) => &self.bdf,
        }
    }

    /// The implicit candidates of a trial, in the order tried (Rosenbrock first: it starts from
    /// the step the explicit pair managed).
    fn candidates(&self) -> &'static [AutoMode] {
        &[AutoMode::Rosenbrock, AutoMode::Bdf]
    }

    /// Runs the explicit pair `pair` from the next attempt on (a counted switch).
    fn switch_pair(&mut self, pair: Pair) {
        if pair == self.pair {
            return;
        }
        self.pair = pair;
        self.count_switch();
    }

    /// Counts a switch and restarts what is measured per mode (checks, windows).
    fn count_switch(&mut self) {
        self.switches += 1;
        self.switch_pending = true;
        self.since_check = 0;
        self.steps_in_mode = 0;
        self.limited_checks = 0;
        self.window = Window::default();
        self.stint = Window::default();
    }

    fn switch_to(&mut self, mode: AutoMode) {
        if mode == self.mode {
            return;
        }
        if self.mode == AutoMode::Explicit {
            self.entry_rho = self.rho;
        }
        self.mode = mode;
        self.count_switch();
        self.candidate = Window::default();
    }
}

/// On the type, what holds whichever partner runs: order 5 (DOPRI5's and Rodas5P's, the NDF's
/// highest), implicit (it may solve), and the NDF's class A(51°) (Rodas5P is L-stable); the
/// active partner's facts are [`Scheme::info`].
impl SchemeType for Auto {
    const INFO: SchemeInfo = SchemeInfo {
        name: "auto",
        order: 5,
        estimate_order: Some(6),
        implicitness: Implicitness::Implicit,
        stability: bdf_stability(BdfFamily::Ndf, 5),
        linear_model: None,
        made_for_error_control: true,
    };

    fn with_options(newton: NewtonOptions) -> Self {
        Self::new(&AdaptiveOptions::default(), newton)
    }
}

/// Under error control the choice described on [`Auto`]. A fixed step h (`error` `None`): the
/// explicit pair's fixed step (its higher-order formula) while h·ρ < `FIXED_STEP_H_RHO`, the
/// NDF's otherwise, ρ re-estimated every `CHECK_EVERY_EXPLICIT` steps, and at once when a step
/// in explicit mode has h·ρ ≥ `FIXED_STEP_H_RHO` for the last ρ (h changed): stiffness switching
/// without error control.
impl<const D: usize> Scheme<D> for Auto {
    /// "auto" with the current partner's order and estimate order.
    fn info(&self) -> SchemeInfo {
        let current = self.current_ref::<D>().info();
        SchemeInfo {
            order: current.order,
            estimate_order: current.estimate_order,
            implicitness: current.implicitness,
            stability: current.stability,
            ..<Self as SchemeType>::INFO
        }
    }
    fn active_scheme(&self) -> &'static str {
        self.current_ref::<D>().info().name
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let Some(error) = error else {
            // Also when h grew past the explicit pair's limit for the ρ last measured: a fixed
            // step of another size is checked at once (a constant h never is between checks).
            let unsafe_h = self.mode == AutoMode::Explicit && h * self.rho >= FIXED_STEP_H_RHO;
            if self.since_check == 0 || self.since_check >= CHECK_EVERY_EXPLICIT || unsafe_h {
                self.since_check = 0;
                self.rho = self.stiffness.spectral_radius(model, state, stats);
                let mode = if h * self.rho < FIXED_STEP_H_RHO { AutoMode::Explicit } else { AutoMode::Bdf };
                if mode != self.mode {
                    self.switch_to(mode);
                    self.switch_pending = false;
                    stats.scheme_switches += 1;
                }
            }
            self.since_check += 1;
            // A fixed step of the partner: the NDF climbs to its highest order as a fixed-step
            // NDF does (an error-controlled attempt would keep it at order 1 without the
            // controller's order choice).
            return self.current::<D>().attempt(model, state, h, None, stats);
        };
        self.fit_prices(model);
        if std::mem::take(&mut self.review_due) {
            self.review(model, state, stats);
        }
        if std::mem::take(&mut self.switch_pending) {
            stats.scheme_switches += 1;
        }
        let mode = self.mode;
        let before = Snapshot::of(stats);
        let result = self.current::<D>().attempt(model, state, h, Some(error), stats);
        let work = self.count(mode, &before, &Snapshot::of(stats));
        if mode == AutoMode::Rosenbrock && work.factorizations > 0 {
            // The factor's fill and kind, known once Rodas5P has factored A.
            self.prices.factor = self.rosenbrock.factor_len();
            self.prices.note_solver(stats.linear_solver);
        }
        self.window.work.add(work);
        self.candidate.work.add(work);
        self.step_work.add(work);
        result
    }
    fn error_norm(&self, norm: &ErrorNorm, error: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        self.current_ref::<D>().error_norm(norm, error, y0, y1)
    }
    fn accept(&mut self, state: &State<D>) {
        self.current::<D>().accept(state);
    }
    fn reject(&mut self) {
        self.current::<D>().reject();
    }
    fn propose_step(&mut self, h: f64, error_norm: f64, accepted: bool, proposal: f64) -> f64 {
        let proposal = self.current::<D>().propose_step(h, error_norm, accepted, proposal);
        if accepted {
            let work = std::mem::take(&mut self.step_work);
            self.last_rate = self.cost_of(&work, self.mode) / h;
            self.window.covered += h;
            self.window.steps += 1;
            self.candidate.covered += h;
            self.candidate.steps += 1;
            self.mean_step =
                if self.steps_in_mode == 0 { h } else { self.mean_step + STEP_AVERAGE * (h - self.mean_step) };
            self.growing = self.steps_in_mode > 0 && h >= STILL_GROWING * self.last_step;
            self.last_step = h;
            self.steps_in_mode += 1;
            self.since_check += 1;
            self.review_due = true;
        } else if self.mode == AutoMode::Explicit && self.steps_in_mode == 0 {
            // Just back from an implicit scheme with its (larger) step: the explicit pair's
            // predicted stable step is a better retry.
            return proposal.min(self.predicted_explicit_step());
        }
        proposal
    }
    fn reset(&mut self) {
        Scheme::<D>::reset(&mut self.dopri5);
        Scheme::<D>::reset(&mut self.dop853);
        Scheme::<D>::reset(&mut self.rosenbrock);
        Scheme::<D>::reset(&mut self.bdf);
        self.stiffness.reset();
    }
    fn max_step_ratio(&self) -> f64 {
        self.current_ref::<D>().max_step_ratio()
    }
    fn end_derivative(&self) -> Option<&[f64]> {
        self.current_ref::<D>().end_derivative()
    }
    fn set_tolerances(&mut self, options: &AdaptiveOptions) {
        // The run's tolerance picks the first explicit partner (set before the first step).
        self.pair = Self::pair_for(options.rtol);
        Scheme::<D>::set_tolerances(&mut self.dopri5, options);
        Scheme::<D>::set_tolerances(&mut self.dop853, options);
        Scheme::<D>::set_tolerances(&mut self.rosenbrock, options);
        Scheme::<D>::set_tolerances(&mut self.bdf, options);
    }
}
