//! `stiff run SCENE.json`.
//!
//! The run itself is [`stiff::scene::run_scene`]: limits checked before it starts, energy
//! checked as it goes. This file reads the scene, applies the command line, prints the summary
//! and writes `--output` — also after a failure, with the last good state marked partial.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::Args;
use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::integrator::implicit::NewtonOptions;
use stiff::integrator::IntegratorKind;
use stiff::scene::{
    read_scene_text, run_scene, write_pretty, DynScene, Num, RunLimits, RunObserver, RunSettings, RunSpec, SceneError,
    SceneFile, Stepping, DEFAULT_MAX_SCENE_BYTES,
};
use stiff::system::ParticleSystem;

use crate::error::CliError;
use crate::newton_args::NewtonArgs;
use crate::output::{points, AdaptiveSummary, Counts, RunReport, Stats, Status};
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
    /// Write the final state, energies and statistics to this JSON file (after a failure: the
    /// last good state, marked `"partial": true`). Never the scene file itself.
    #[arg(long, value_name = "FINAL.json")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub tolerances: Tolerances,
    #[command(flatten)]
    pub newton: NewtonArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
    #[command(flatten)]
    pub record: RecordArgs,
}

/// Bounds on a run (see [`RunLimits`] for what each one means).
#[derive(Args, Clone, Copy, Debug)]
pub struct LimitArgs {
    /// Most steps per run: a fixed-step run needing more (t_end / dt) is refused before it
    /// starts, an adaptive one stops there.
    #[arg(long = "max-steps", value_name = "N", default_value_t = RunLimits::default().max_steps)]
    pub max_steps: u64,
    /// Most energy samples per run (t_end / output interval + 1).
    #[arg(long = "max-samples", value_name = "N", default_value_t = RunLimits::default().max_samples)]
    pub max_samples: usize,
    /// Largest allowed rise of the energy balance (kinetic + potential + dissipated − external
    /// work), relative to the largest |kinetic| + |potential| of the run; above it the run fails.
    #[arg(long = "energy-tolerance", value_name = "R", default_value_t = RunLimits::default().energy_tolerance, value_parser = positive)]
    pub energy_tolerance: f64,
    /// Largest scene file read, in bytes.
    #[arg(long = "max-scene-bytes", value_name = "BYTES", default_value_t = DEFAULT_MAX_SCENE_BYTES)]
    pub max_scene_bytes: u64,
}

impl LimitArgs {
    fn limits(&self) -> RunLimits {
        RunLimits::default()
            .max_steps(self.max_steps)
            .max_samples(self.max_samples)
            .energy_tolerance(self.energy_tolerance)
    }
}

/// Error control: either option selects adaptive stepping for any scheme (its own error
/// estimate, or step doubling), by default `auto` unless `--integrator` names one; the scene's
/// dt is then not used (`--dt` sets the first step).
#[derive(Args, Clone, Copy, Debug, Default)]
pub struct Tolerances {
    /// Relative tolerance of the local error, below 1 (default 1e-4 when --atol is given).
    #[arg(long, value_name = "R", value_parser = relative_tolerance)]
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
        Some(d.rtol(self.rtol.unwrap_or(d.rtol)).atol(self.atol.unwrap_or(d.atol)))
    }
}

/// Options that replace values of a scene's `run` section.
#[derive(Args, Clone, Debug, Default)]
pub struct RunOverrides {
    /// Integrator (replaces run.integrator).
    #[arg(long, value_name = "NAME", value_parser = integrator_parser())]
    pub integrator: Option<IntegratorKind>,
    /// Step size in s (replaces run.dt; with --rtol or --atol: the first step).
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

/// `s` for a message: long arguments are elided.
fn quoted(s: &str) -> String {
    stiff::scene::elide(s, stiff::scene::MAX_ECHO_CHARS).into_owned()
}

/// A positive finite number.
pub fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(x) => Err(format!("{} is not a positive finite number", Num(x))),
        Err(e) => Err(format!("`{}` is not a number: {e}", quoted(s))),
    }
}

/// A finite number that is not negative.
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(x) => Err(format!("{} is not a non-negative finite number", Num(x))),
        Err(e) => Err(format!("`{}` is not a number: {e}", quoted(s))),
    }
}

/// A relative tolerance in [0, 1): 1 or more would accept a local error as large as the
/// solution itself, i.e. any answer.
pub fn relative_tolerance(s: &str) -> Result<f64, String> {
    let x = non_negative(s)?;
    if x < 1.0 {
        Ok(x)
    } else {
        Err(format!("{} is not below 1 (a relative tolerance of 1 or more accepts any error)", Num(x)))
    }
}

/// True when `a` and `b` name the same file (through symbolic or hard links); false when
/// `b` does not exist.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        #[cfg(unix)]
        (Ok(ma), Ok(mb)) => {
            use std::os::unix::fs::MetadataExt;
            ma.dev() == mb.dev() && ma.ino() == mb.ino()
        }
        #[cfg(not(unix))]
        (Ok(_), Ok(_)) => matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y),
        _ => false,
    }
}

/// `stiff run`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let file = &args.scene;
    if let Some(output) = &args.output {
        if same_file(file, output) {
            return Err(CliError::OutputIsInput { scene: file.clone(), output: output.clone() });
        }
    }
    let scene_error = |source: SceneError| CliError::Scene { file: file.clone(), source };
    let (built, topology) = {
        // The text and the parsed file are dropped before the run: on a large scene they
        // weigh more than the system.
        let text = read_scene_text(file, args.limits.max_scene_bytes).map_err(scene_error)?;
        let mut scene = SceneFile::from_json_str(&text).map_err(scene_error)?;
        args.overrides.apply(&mut scene.run);
        if args.overrides.integrator.is_none() && args.tolerances.options().is_some() {
            // Error control without --integrator is the automatic choice (issue 11): the
            // scene's integrator names its fixed-step scheme.
            scene.run.integrator = IntegratorKind::Auto.name().to_string();
        }
        let topology = args.record.frames.is_some().then(|| stiff::frames::FrameTopology::of_scene(&scene));
        (scene.build_dyn().map_err(|e| scene_error(e.locate_in(&text)))?, topology)
    };
    let run_settings = *built.run_settings();
    let mut recorder = Recorder::new(&args.record, topology.unwrap_or_default())?;
    let newton = args.newton.options()?;
    let setup = Setup {
        label: file.display().to_string(),
        tolerances: args.tolerances.options().map(|o| {
            o.initial_step(args.overrides.dt).max_steps(usize::try_from(args.limits.max_steps).unwrap_or(usize::MAX))
        }),
        newton,
        limits: recorder.limits(args.limits.limits(), &run_settings, args.tolerances.options().is_some()),
    };
    let (report, failure) = match built {
        DynScene::Two(sys, run) => simulate(sys, run, &setup, &mut recorder)?,
        DynScene::Three(sys, run) => simulate(sys, run, &setup, &mut recorder)?,
    };
    let failed_at = failure.as_ref().and(report.as_ref()).map(|r| r.t);
    recorder.finish(
        &format!("{}: {}", file.display(), run_settings.integrator.name()),
        run_settings.t_end,
        failed_at,
    )?;
    let Some(report) = report else {
        // Refused before the first step: there is nothing to summarise or write.
        return Err(CliError::Run(failure.expect("a refused run has an error")));
    };
    let stdout = std::io::stdout();
    summary::print(&report, &mut stdout.lock()).map_err(CliError::stdout)?;
    if let Some(file) = &args.output {
        let write_error = |e: std::io::Error| CliError::Write { file: file.to_path_buf(), source: e };
        let out = std::fs::File::create(file).map_err(write_error)?;
        let mut out = std::io::BufWriter::new(out);
        write_pretty(&mut out, &report)?;
        std::io::Write::flush(&mut out).map_err(write_error)?;
    }
    match failure {
        Some(error) => Err(CliError::Run(error)),
        None => Ok(()),
    }
}

/// What the command line decided besides the scene.
struct Setup {
    label: String,
    tolerances: Option<AdaptiveOptions>,
    newton: NewtonOptions,
    limits: RunLimits,
}

/// The progress bar and the recorder (frames, energy plot), fed by the run.
struct Bar<'a> {
    progress: Progress,
    /// Adaptive runs: t_end and the per-mille ticks done (the step count is not known).
    per_mille: Option<(f64, u64)>,
    recorder: &'a mut Recorder,
}

impl<const D: usize> RunObserver<D> for Bar<'_> {
    fn on_check(&mut self, _sys: &ParticleSystem<D>, sample: &stiff::scene::Sample) {
        self.recorder.on_energy(sample.t, &sample.energy);
    }

    fn on_step(&mut self, sys: &ParticleSystem<D>) {
        self.recorder.on_step(sys);
        match &mut self.per_mille {
            None => self.progress.step(sys.time()),
            Some((t_end, done)) => {
                while *done < (1000.0 * sys.time() / *t_end) as u64 {
                    self.progress.step(sys.time());
                    *done += 1;
                }
            }
        }
    }
}

/// Runs the scene and builds the report; a failed run gives the report of its last good
/// state and the error, a run refused before its first step only the error.
fn simulate<const D: usize>(
    mut sys: ParticleSystem<D>,
    run: RunSettings,
    setup: &Setup,
    recorder: &mut Recorder,
) -> Result<(Option<RunReport>, Option<stiff::scene::RunError>), CliError> {
    recorder.on_step(&sys);
    let mut stepping = match setup.tolerances {
        Some(options) => Stepping::Adaptive(Box::new(
            AdaptiveStepper::new(embedded_scheme::<D>(run.integrator, &options), options)
                .map_err(|source| CliError::Adaptive { steps: 0, source })?,
        )),
        None => Stepping::Fixed(run.integrator.build_with::<D>(setup.newton)),
    };
    let mut bar = match &stepping {
        Stepping::Fixed(_) => {
            Bar { progress: Progress::new((run.t_end / run.dt).ceil() as u64), per_mille: None, recorder }
        }
        Stepping::Adaptive(_) => Bar { progress: Progress::new(1000), per_mille: Some((run.t_end, 0)), recorder },
    };
    let clock = Instant::now();
    let result = run_scene(&mut sys, &run, &mut stepping, &setup.limits, &mut bar);
    let wall = clock.elapsed().as_secs_f64();
    bar.progress.finish();
    let (record, state, status, error) = match result {
        Ok(record) => (record, None, Status::Complete, None),
        Err(failure) if !failure.started => return Ok((None, Some(failure.error))),
        Err(failure) => {
            let f = *failure;
            (f.record, Some(f.last_good), Status::Failed, Some(f.error))
        }
    };
    let state = state.as_ref().unwrap_or(sys.state());
    let (integrator, adaptive, work) = match &stepping {
        Stepping::Fixed(_) => (run.integrator.name().to_string(), None, record.stats),
        Stepping::Adaptive(stepper) => {
            let a = *stepper.stats();
            let mut work = a.work;
            work.steps = a.accepted;
            work.force_evaluations += a.extra_force_evaluations;
            let options = stepper.options();
            (stepper.scheme().info().name.to_string(), Some(AdaptiveSummary::new(options, &a)), work)
        }
    };
    let start = record.start.expect("a run records its start");
    let end = record.end.unwrap_or(start);
    let report = RunReport {
        status,
        partial: status == Status::Failed,
        error: error.as_ref().map(|e| e.to_string()),
        scene: setup.label.clone(),
        dimension: D,
        counts: Counts::of(&sys),
        integrator,
        // An error-controlled run does not use the scene's dt.
        dt: adaptive.is_none().then_some(run.dt),
        t_end: run.t_end,
        t: state.t,
        positions: points(state.positions()),
        velocities: points(state.velocities()),
        energy: end.energy.into(),
        energy_start: start.energy.into(),
        max_abs_x: end.max_abs_x,
        stats: Stats::new(&work, wall),
        history: record.history.iter().map(|s| (*s).into()).collect(),
        adaptive,
    };
    Ok((Some(report), error))
}
