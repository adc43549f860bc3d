//! `stiff`: run scene files, write the standard scenes, run the benchmark suite, and (without
//! arguments) run the quick benchmark suite.
//!
//! ```text
//! stiff run SCENE.json [--integrator NAME] [--dt H] [--t-end T] [--rtol R] [--atol A] [--output FINAL.json]
//!           [--max-steps N] [--max-samples N] [--energy-tolerance R] [--max-scene-bytes B] [--linear-solver NAME]
//! stiff scene cloth|chain|jelly|bank [--n N] [--stiffness K] [--damping C] ... > scene.json
//! stiff bench [--suite quick|full] [--case NAME] [--integrator NAME] [--out DIR] [--format table|json|csv]
//! stiff bench --list
//! stiff stability SCENE.json --integrator NAME [--t-end T] [--h-max H]
//! stiff run SCENE.json --frames DIR [--fps 30] --plot energy.svg
//! stiff fit SCENE.json --target FRAMES_DIR --params springs.stiffness,springs.damping [--integrator NAME] [--dt H] [--json]
//! stiff render DIR|SCENE.json [--out PNG_DIR] [--gif anim.gif] [--compare NAME] [--plot energy.svg]
//! stiff
//! ```
//! Errors go to stderr with a non-zero exit status: 1 for every error, among them a run that
//! stopped early (a failed step, a limit, a non-finite energy, an energy balance that rose
//! beyond `--energy-tolerance`), whose summary is still printed and whose `--output` holds the
//! last good state marked partial; 2 for command-line usage errors (clap's).

mod bench;
mod energy_plot;
mod error;
mod fit;
mod newton_args;
mod output;
mod plots;
mod progress;
mod record;
mod render;
mod run;
mod scene_cmd;
mod summary;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use error::CliError;

/// Time-stepping of stiff particle systems.
#[derive(Parser)]
#[command(name = "stiff", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene file and print a summary.
    // Negative numbers are values (`--rtol -1` is then refused by its parser, not taken for a flag).
    #[command(allow_negative_numbers = true)]
    Run(run::RunArgs),
    /// Write one of the standard scenes as JSON to stdout.
    Scene(scene_cmd::SceneArgs),
    /// Run the stiffness benchmark suite (what `stiff` without arguments does).
    Bench(bench::BenchArgs),
    /// Largest stable step of an integrator on a scene file.
    Stability(bench::StabilityArgs),
    /// Draw frames (a directory from `run --frames`, or a scene file) to PNG and GIF.
    Render(render::RenderArgs),
    /// Fit parameters of a scene (springs.stiffness, …) to a recorded motion (`run --frames`).
    Fit(fit::FitArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Run(args)) => run::run(&args),
        Some(Command::Scene(args)) => scene_cmd::scene(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Stability(args)) => bench::stability(&args),
        Some(Command::Render(args)) => render::render(&args),
        Some(Command::Fit(args)) => fit::run(&args),
        None => bench::run(&bench::BenchArgs::default()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::BrokenPipe) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
