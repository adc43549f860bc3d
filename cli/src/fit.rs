//! `stiff fit SCENE.json --target DIR --params springs.stiffness,springs.damping`.
//!
//! Reads the scene and the recorded motion ([`stiff::fit::RecordedMotion`]: the PLY frames of
//! `stiff run --frames DIR`), differentiates a fixed-step run of the scene with the discrete
//! adjoint ([`stiff::gradient`]) and fits the named parameters with L-BFGS ([`stiff::fit::fit`])
//! from the scene's values, then prints the fitted values with their Gauss–Newton standard
//! errors ([`stiff::fit::standard_errors`]), the loss history and the evaluations used.
//!
//! Parameter names are [`stiff::gradient::Parameter::parse`]'s: `LABEL.FAMILY` with LABEL the
//! last word of a force's name (`springs`, `drag`, `gravity`; `springs#1` for the second of
//! several spring sets), `mass`, `x0`, `v0`; a trailing `[]` gives one value per element. A
//! name that does not resolve is refused with the list of the scene's valid names.

use std::path::PathBuf;
use std::time::Instant;

use clap::builder::PossibleValuesParser;
use clap::Args;
use stiff::fit::{fit, standard_errors, FitOptions, FitReport, RecordedMotion, TargetLimits, Uncertainty};
use stiff::gradient::{parameter_paths, Checkpointing, GradientRun, GradientScheme, Parameter, Parameters};
use stiff::scene::{read_scene_text, DynScene, SceneError, SceneFile, DEFAULT_MAX_SCENE_BYTES};
use stiff::system::ParticleSystem;

use crate::error::CliError;
use crate::run::{non_negative, positive};

/// Arguments of `stiff fit`.
#[derive(Args)]
pub struct FitArgs {
    /// The scene file whose parameters are fitted (its values are the starting point).
    pub scene: PathBuf,
    /// Directory of the recorded motion: frame_NNNNN.ply files as `stiff run SCENE --frames
    /// DIR` writes them (times on the fit's step grid, one particle per scene particle).
    #[arg(long, value_name = "DIR")]
    pub target: PathBuf,
    /// Parameters to fit, comma-separated: LABEL.FAMILY (springs.stiffness, springs.damping,
    /// springs.rest_length, drag.coefficient, gravity.g; LABEL#k for the k-th of several
    /// forces with one label), mass, x0, v0; a trailing [] fits one value per element.
    #[arg(long, value_name = "LIST")]
    pub params: String,
    /// Scheme of the differentiated run (default: the scene's integrator, which must be one
    /// of these).
    #[arg(long, value_name = "NAME", value_parser = PossibleValuesParser::new(GradientScheme::ALL.map(|s| s.name())))]
    pub integrator: Option<String>,
    /// Step size in s (default: the scene's dt); every frame time must be a multiple of it.
    #[arg(long, value_name = "H", value_parser = positive)]
    pub dt: Option<f64>,
    /// Weight w_v (s²) of the velocity misfit in the loss; 0 (default) fits positions only.
    #[arg(long = "velocity-weight", value_name = "W", default_value_t = 0.0, value_parser = non_negative)]
    pub velocity_weight: f64,
    /// Most L-BFGS iterations; a fit that needs more fails (exit status 1, report printed).
    #[arg(long = "max-iterations", value_name = "N", default_value_t = FitOptions::default().max_iterations)]
    pub max_iterations: u64,
    /// Most steps of the differentiated run (to the last frame).
    #[arg(long = "max-steps", value_name = "N", default_value_t = 1_000_000)]
    pub max_steps: usize,
    /// Most frame files read.
    #[arg(long = "max-frames", value_name = "N", default_value_t = TargetLimits::default().max_frames)]
    pub max_frames: usize,
    /// Largest frame file read, in bytes.
    #[arg(long = "max-frame-bytes", value_name = "BYTES", default_value_t = TargetLimits::default().max_frame_bytes)]
    pub max_frame_bytes: u64,
    /// Largest total of the frame files, in bytes.
    #[arg(long = "max-target-bytes", value_name = "BYTES", default_value_t = TargetLimits::default().max_total_bytes)]
    pub max_target_bytes: u64,
    /// Largest scene file read, in bytes.
    #[arg(long = "max-scene-bytes", value_name = "BYTES", default_value_t = DEFAULT_MAX_SCENE_BYTES)]
    pub max_scene_bytes: u64,
    /// Print the result as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Above this many stored numbers the backward pass recomputes from √N checkpoints instead of
/// keeping every state (2²⁵ numbers: 256 MiB).
const STORE_ALL_NUMBERS: usize = 1 << 25;

/// `stiff fit`.
pub fn run(args: &FitArgs) -> Result<(), CliError> {
    let file = &args.scene;
    let scene_error = |source: SceneError| CliError::Scene { file: file.clone(), source };
    let built = {
        let text = read_scene_text(file, args.max_scene_bytes).map_err(scene_error)?;
        let scene = SceneFile::from_json_str(&text).map_err(scene_error)?;
        scene.build_dyn().map_err(|e| scene_error(e.locate_in(&text)))?
    };
    let limits = TargetLimits::default()
        .max_frames(args.max_frames)
        .max_frame_bytes(args.max_frame_bytes)
        .max_total_bytes(args.max_target_bytes);
    let motion = RecordedMotion::read_dir(&args.target, &limits)
        .map_err(|source| CliError::Target { source: Box::new(source) })?;
    match built {
        DynScene::Two(sys, run) => fit_scene(sys, run.integrator.name(), run.dt, &motion, args),
        DynScene::Three(sys, run) => fit_scene(sys, run.integrator.name(), run.dt, &motion, args),
    }
}

fn fit_scene<const D: usize>(
    mut sys: ParticleSystem<D>,
    scene_integrator: &str,
    scene_dt: f64,
    motion: &RecordedMotion,
    args: &FitArgs,
) -> Result<(), CliError> {
    let name = args.integrator.as_deref().unwrap_or(scene_integrator);
    let scheme =
        GradientScheme::from_name(name).ok_or_else(|| CliError::NotDifferentiable { integrator: name.into() })?;
    let h = args.dt.unwrap_or(scene_dt);
    let params = parse_params(&args.params, &sys)?;
    let (targets, steps) =
        motion.targets(&sys, h, args.max_steps).map_err(|source| CliError::Target { source: Box::new(source) })?;
    let targets = targets.with_velocity_weight(args.velocity_weight);
    let free = targets.particles().len();
    let checkpointing = if (steps + 1).saturating_mul(2 * D * free) <= STORE_ALL_NUMBERS {
        Checkpointing::All
    } else {
        Checkpointing::Sqrt
    };
    let run = GradientRun::new(scheme, h, steps).with_checkpointing(checkpointing);
    let options = FitOptions::default().max_iterations(args.max_iterations);
    let clock = Instant::now();
    let report = fit(&mut sys, &params, &run, &targets, &options)
        .map_err(|source| CliError::Fit { source: Box::new(source) })?;
    let uncertainty = standard_errors(&mut sys, &params, &run, &targets);
    let seconds = clock.elapsed().as_secs_f64();
    let units = params.units();
    let summary = Summary { args, scheme, h, steps, frames: motion.frames().len(), free, seconds };
    if args.json {
        print_json(&summary, &report, &units, &uncertainty)?;
    } else {
        print_table(&summary, &report, &units, &uncertainty);
    }
    if report.iterations >= args.max_iterations {
        return Err(CliError::FitNotConverged { iterations: report.iterations, termination: report.termination });
    }
    Ok(())
}

/// The parameters named in `list`; an unknown name lists the valid ones.
fn parse_params<const D: usize>(list: &str, sys: &ParticleSystem<D>) -> Result<Parameters, CliError> {
    let invalid = |source| CliError::Params { source: Box::new(source), valid: parameter_paths(sys).join(", ") };
    let parsed = list
        .split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|p| Parameter::parse(p, sys))
        .collect::<Result<Vec<_>, _>>();
    let parsed = parsed.map_err(invalid)?;
    if parsed.is_empty() {
        return Err(invalid(stiff::gradient::GradientError::Path {
            path: list.to_string(),
            reason: "names no parameter",
        }));
    }
    Parameters::new(sys, &parsed).map_err(invalid)
}

struct Summary<'a> {
    args: &'a FitArgs,
    scheme: GradientScheme,
    h: f64,
    steps: usize,
    frames: usize,
    free: usize,
    seconds: f64,
}

/// Up to `k` evaluations of the history, evenly spaced, the first and the last included.
fn sampled(history: &[f64], k: usize) -> Vec<(usize, f64)> {
    let n = history.len();
    if n <= k {
        return history.iter().copied().enumerate().collect();
    }
    let mut picks: Vec<usize> = (0..k).map(|i| i * (n - 1) / (k - 1)).collect();
    picks.dedup();
    picks.into_iter().map(|i| (i, history[i])).collect()
}

fn print_table(
    s: &Summary,
    report: &FitReport,
    units: &[&str],
    uncertainty: &Result<Uncertainty, stiff::fit::FitError>,
) {
    println!(
        "stiff fit {}: {} frames from {}, {} steps of {} s with {}, {} free particles observed{}",
        s.args.scene.display(),
        s.frames,
        s.args.target.display(),
        s.steps,
        s.h,
        s.scheme,
        s.free,
        if s.args.velocity_weight > 0.0 {
            format!(" (velocities weighted {})", s.args.velocity_weight)
        } else {
            String::new()
        }
    );
    println!("{:<26} {:>14} {:>12} {:>14}  unit", "parameter", "fitted", "std. error", "start");
    for (j, name) in report.names.iter().enumerate() {
        let se = match uncertainty {
            Ok(u) => format!("{:.3e}", u.standard_errors[j]),
            Err(_) => "n/a".into(),
        };
        println!("{name:<26} {:>14.8e} {se:>12} {:>14.6e}  {}", report.values[j], report.initial[j], units[j]);
    }
    match uncertainty {
        Ok(u) => println!(
            "noise estimate σ̂ = {:.3e} m over {} observed coordinates (standard errors: Gauss–Newton, σ̂²(JᵀJ)⁻¹)",
            u.noise, u.observations
        ),
        Err(e) => println!("standard errors not available: {e}"),
    }
    let history: Vec<String> = sampled(&report.history, 8).iter().map(|(i, l)| format!("#{i} {l:.3e}")).collect();
    println!(
        "loss {:.6e} -> {:.6e} (half the mean squared misfit, m²); {} L-BFGS iterations, {} gradient evaluations \
         ({} forward steps, {} Newton iterations); {}",
        report.initial_loss,
        report.loss,
        report.iterations,
        report.evaluations,
        report.stats.steps,
        report.stats.newton_iterations,
        report.termination
    );
    println!("loss history: {}", history.join(", "));
    println!("wall time {:.2} s", s.seconds);
}

fn print_json(
    s: &Summary,
    report: &FitReport,
    units: &[&str],
    uncertainty: &Result<Uncertainty, stiff::fit::FitError>,
) -> Result<(), CliError> {
    let parameters: Vec<serde_json::Value> = report
        .names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            serde_json::json!({
                "name": name,
                "unit": units[j],
                "initial": report.initial[j],
                "value": report.values[j],
                "standard_error": uncertainty.as_ref().ok().map(|u| u.standard_errors[j]),
                "gradient": report.gradient[j],
            })
        })
        .collect();
    let doc = serde_json::json!({
        "scene": s.args.scene,
        "target": s.args.target,
        "frames": s.frames,
        "observed_particles": s.free,
        "integrator": s.scheme.name(),
        "dt": s.h,
        "steps": s.steps,
        "velocity_weight": s.args.velocity_weight,
        "parameters": parameters,
        "noise": uncertainty.as_ref().ok().map(|u| u.noise),
        "standard_errors_error": uncertainty.as_ref().err().map(|e| e.to_string()),
        "initial_loss": report.initial_loss,
        "loss": report.loss,
        "iterations": report.iterations,
        "evaluations": report.evaluations,
        "termination": report.termination,
        "history": report.history,
        "forward_steps": report.stats.steps,
        "newton_iterations": report.stats.newton_iterations,
        "wall_seconds": s.seconds,
    });
    println!("{}", serde_json::to_string_pretty(&doc)?);
    Ok(())
}
