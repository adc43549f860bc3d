//! `stiff run SCENE.json`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions, AdaptiveStepper};
use stiff::integrator::{IntegratorKind, StepStats};
use stiff::scene::{to_string_pretty, DynScene, RunSettings, RunSpec, SceneError, SceneFile};
use stiff::system::ParticleSystem;

use crate::error::CliError;
use crate::output::{points, AdaptiveSummary, Counts, RunReport, Sample, Stats};
use crate::progress::Progress;
use crate::record::{RecordArgs, Recorder};
use crate::summary;

/// Arguments of `stiff run`.
#[derive(Args)]
pub struct RunArgs {
    /// The scene file (JSON, e.g. from `stiff scene cloth > cloth.json`).
    pub scene: PathBuf,
    #[command(flatten)]
    pub overrides: RunOverrides,
    /// Write the final state, energies and statistics to this JSON file.
    #[arg(long, value_name = "FINAL.json")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub tolerances: Tolerances,
    #[command(flatten)]
    pub record: RecordArgs,
}

/// Error control: either option selects adaptive stepping for any scheme (its own error
/// estimate, or step doubling); the scene's dt is then not used.
#[derive(Args, Clone, Copy, Debug, Default)]
pub struct Tolerances {
    /// Relative tolerance of the local error (default 1e-4 when --atol is given).
    #[arg(long, value_name = "R", value_parser = non_negative)]
    pub rtol: Option<f64>,
    /// Absolute tolerance: positions in m, velocities the same number in m/s (default 1e-6
    /// when --rtol is given).
    #[arg(long, value_name = "A", value_parser = positive)]
    pub atol: Option<f64>,
}

impl Tolerances {
    /// The adaptive options, when either tolerance is given.
    pub fn options(&self) -> Option<AdaptiveOptions> {
        if self.rtol.is_none() && self.atol.is_none() {
            return None;
        }
        let d = AdaptiveOptions::default();
        Some(AdaptiveOptions { rtol: self.rtol.unwrap_or(d.rtol), atol: self.atol.unwrap_or(d.atol), ..d })
    }
}

/// Options that replace values of a scene's `run` section.
#[derive(Args, Clone, Debug, Default)]
pub struct RunOverrides {
    /// Integrator (replaces run.integrator).
    #[arg(long, value_name = "NAME", value_parser = integrator_parser())]
    pub integrator: Option<IntegratorKind>,
    /// Step size in s (replaces run.dt).
    #[arg(long, value_name = "H", value_parser = positive)]
    pub dt: Option<f64>,
    /// End time in s (replaces run.t_end).
    #[arg(long = "t-end", value_name = "T", value_parser = positive)]
    pub t_end: Option<f64>,
    /// Interval in s at which energy is recorded (replaces run.output_interval).
    #[arg(long = "output-interval", value_name = "DT", value_parser = positive)]
    pub output_interval: Option<f64>,
}

impl RunOverrides {
    /// Writes the given options into `run`.
    pub fn apply(&self, run: &mut RunSpec) {
        if let Some(kind) = self.integrator {
            run.integrator = kind.name().to_string();
        }
        if let Some(dt) = self.dt {
            run.dt = dt;
        }
        if let Some(t_end) = self.t_end {
            run.t_end = t_end;
        }
        if let Some(i) = self.output_interval {
            run.output_interval = Some(i);
        }
    }
}

/// Accepts exactly the names in the integrator registry (listed in `--help`).
pub fn integrator_parser() -> impl TypedValueParser<Value = IntegratorKind> {
    PossibleValuesParser::new(IntegratorKind::ALL.iter().map(|k| k.name())).try_map(|s| s.parse::<IntegratorKind>())
}

/// A positive finite number.
pub fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(x) => Err(format!("{x} is not a positive finite number")),
        Err(e) => Err(format!("`{s}` is not a number: {e}")),
    }
}

/// A finite number that is not negative.
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(x) => Err(format!("{x} is not a non-negative finite number")),
        Err(e) => Err(format!("`{s}` is not a number: {e}")),
    }
}

/// `stiff run`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let file = &args.scene;
    let scene_error = |source: SceneError| CliError::Scene { file: file.clone(), source };
    let text = std::fs::read_to_string(file).map_err(|e| CliError::Read { file: file.clone(), source: e })?;
    let mut scene = SceneFile::from_json_str(&text).map_err(scene_error)?;
    args.overrides.apply(&mut scene.run);
    let built = scene.build_dyn().map_err(|e| scene_error(e.locate_in(&text)))?;
    // Adaptive runs land on every energy sample, so they keep each one.
    let steps = if args.tolerances.options().is_some() { 0 } else { (scene.run.t_end / scene.run.dt).ceil() as u64 };
    let rec = Recorder::new(&args.record, stiff::frames::FrameTopology::of_scene(&scene), steps)?;
    execute(built, file.display().to_string(), args.output.as_deref(), &args.tolerances, rec)
}

fn execute(
    built: DynScene,
    label: String,
    output: Option<&Path>,
    tol: &Tolerances,
    rec: Recorder,
) -> Result<(), CliError> {
    let report = match built {
        DynScene::Two(sys, run) => match tol.options() {
            Some(o) => simulate_adaptive(sys, run, label, o, rec)?,
            None => simulate(sys, run, label, rec)?,
        },
        DynScene::Three(sys, run) => match tol.options() {
            Some(o) => simulate_adaptive(sys, run, label, o, rec)?,
            None => simulate(sys, run, label, rec)?,
        },
    };
    let stdout = std::io::stdout();
    summary::print(&report, &mut stdout.lock()).map_err(CliError::stdout)?;
    if let Some(file) = output {
        let json = to_string_pretty(&report)?;
        std::fs::write(file, json).map_err(|e| CliError::Write { file: file.to_path_buf(), source: e })?;
    }
    Ok(())
}

/// The next step from `t` towards `target` with nominal size `dt`: `dt`, or the shorter step
/// that lands on `target`, or `None` once `t` is there. Times within 10⁻⁶·dt of the target
/// count as there, so that rounding in t = Σh never adds a sliver of a step at the end.
fn next_step(t: f64, dt: f64, target: f64) -> Option<f64> {
    let left = target - t;
    if left <= 1e-6 * dt {
        None
    } else if left <= dt * (1.0 + 1e-6) {
        Some(left)
    } else {
        Some(dt)
    }
}

/// Runs to `run.t_end`, sampling energy at every output interval.
fn simulate<const D: usize>(
    mut sys: ParticleSystem<D>,
    run: RunSettings,
    scene: String,
    mut rec: Recorder,
) -> Result<RunReport, CliError> {
    let counts = Counts::of(&sys);
    let mut integrator = run.integrator.build::<D>();
    let start = Sample::of(&mut sys);
    let mut history = Vec::new();
    if run.output_interval.is_some() {
        history.push(start);
    }
    let interval = run.output_interval.unwrap_or(run.t_end);
    let mut progress = Progress::new((run.t_end / run.dt).ceil() as u64);
    let mut stats = StepStats::default();
    let title = format!("{scene}: {} at h = {} s", run.integrator.name(), run.dt);
    rec.observe(&mut sys)?;
    let clock = Instant::now();
    for k in 1.. {
        let target = (k as f64 * interval).min(run.t_end);
        while let Some(h) = next_step(sys.time(), run.dt, target) {
            match sys.step(integrator.as_mut(), h) {
                Ok(step) => stats.accumulate(&step),
                Err(source) => {
                    progress.finish();
                    let t = sys.time();
                    rec.finish(&mut sys, &title, run.t_end, Some(t))?;
                    return Err(CliError::Step { t, steps: stats.steps, source });
                }
            }
            rec.observe(&mut sys)?;
            progress.step(sys.time());
        }
        if run.output_interval.is_some() {
            history.push(Sample::of(&mut sys));
        }
        if target >= run.t_end {
            break;
        }
    }
    let wall = clock.elapsed().as_secs_f64();
    progress.finish();
    rec.finish(&mut sys, &title, run.t_end, None)?;
    let end = Sample::of(&mut sys);
    Ok(RunReport {
        scene,
        dimension: D,
        counts,
        integrator: run.integrator.name().to_string(),
        dt: run.dt,
        t_end: run.t_end,
        t: sys.time(),
        positions: points(sys.positions()),
        velocities: points(sys.velocities()),
        energy: end.energy,
        energy_start: start.energy,
        max_abs_x: end.max_abs_x,
        stats: Stats::new(&stats, wall),
        history,
        adaptive: None,
    })
}

/// Runs to `run.t_end` with error control, landing on every output interval to sample energy.
fn simulate_adaptive<const D: usize>(
    mut sys: ParticleSystem<D>,
    run: RunSettings,
    scene: String,
    options: AdaptiveOptions,
    mut rec: Recorder,
) -> Result<RunReport, CliError> {
    let counts = Counts::of(&sys);
    let mut stepper = AdaptiveStepper::new(embedded_scheme::<D>(run.integrator, &options), options)
        .map_err(|source| CliError::Adaptive { steps: 0, source })?;
    let start = Sample::of(&mut sys);
    let mut history = Vec::new();
    if run.output_interval.is_some() {
        history.push(start);
    }
    let interval = run.output_interval.unwrap_or(run.t_end);
    // The number of steps is not known in advance: the bar counts per mille of t_end.
    let mut progress = Progress::new(1000);
    let title = format!("{scene}: {} with rtol = {:e}, atol = {:e}", run.integrator.name(), options.rtol, options.atol);
    rec.observe(&mut sys)?;
    let clock = Instant::now();
    for k in 1.. {
        let target = (k as f64 * interval).min(run.t_end);
        // Land on the recorder's times too (frames, energy samples) when it records.
        while target > sys.time() {
            let next = rec.next_time(run.t_end);
            let stop = if rec.is_idle() || next <= sys.time() { target } else { next.min(target) };
            let mut done = (1000.0 * sys.time() / run.t_end) as u64;
            let result = stepper.run_until(&mut sys, stop, |s, _| {
                while done < (1000.0 * s.time() / run.t_end) as u64 {
                    progress.step(s.time());
                    done += 1;
                }
            });
            if let Err(source) = result {
                progress.finish();
                let t = sys.time();
                rec.finish(&mut sys, &title, run.t_end, Some(t))?;
                return Err(CliError::Adaptive { steps: stepper.stats().accepted, source });
            }
            rec.observe(&mut sys)?;
            if rec.is_idle() {
                break;
            }
        }
        if run.output_interval.is_some() {
            history.push(Sample::of(&mut sys));
        }
        if target >= run.t_end {
            break;
        }
    }
    let wall = clock.elapsed().as_secs_f64();
    progress.finish();
    rec.finish(&mut sys, &title, run.t_end, None)?;
    let end = Sample::of(&mut sys);
    let a = *stepper.stats();
    let mut work = a.work;
    work.steps = a.accepted;
    work.force_evaluations += a.extra_force_evaluations;
    Ok(RunReport {
        scene,
        dimension: D,
        counts,
        integrator: stepper.scheme().name().to_string(),
        dt: run.dt,
        t_end: run.t_end,
        t: sys.time(),
        positions: points(sys.positions()),
        velocities: points(sys.velocities()),
        energy: end.energy,
        energy_start: start.energy,
        max_abs_x: end.max_abs_x,
        stats: Stats::new(&work, wall),
        history,
        adaptive: Some(AdaptiveSummary::new(&options, &a)),
    })
}
