//! What `stiff run` records besides its summary: frames (`--frames DIR --fps F`) and the
//! energy plot (`--plot energy.svg`).

use std::path::PathBuf;

use clap::Args;
use plotters::style::RGBColor;
use stiff::frames::{FrameFormats, FrameTopology, FrameWriter};
use stiff::scene::{RunLimits, RunSettings};
use stiff::system::{EnergyReport, ParticleSystem};

use crate::energy_plot::{self, Curve};
use crate::error::CliError;
use crate::run::positive;

/// Options of `stiff run` that record the run.
#[derive(Args, Clone, Debug, Default)]
pub struct RecordArgs {
    /// Write frames into this directory: frame_NNNNN.obj, .ply and .vtp, the ParaView index
    /// frames.pvd and obstacles.obj (render them with `stiff render DIR`).
    #[arg(long, value_name = "DIR")]
    pub frames: Option<PathBuf>,
    /// Frames per second of simulated time (frame k is the state after the step that ends
    /// nearest to k/fps, so steps longer than 1/fps give one frame per step).
    #[arg(long, value_name = "F", default_value_t = 30.0, value_parser = positive)]
    pub fps: f64,
    /// Plot kinetic, potential and dissipated energy and the balance against time (SVG).
    #[arg(long, value_name = "energy.svg")]
    pub plot: Option<PathBuf>,
}

/// When frames are due: frame k is the state after the step that ends nearest to k/fps.
#[derive(Clone, Copy, Debug)]
pub struct FrameClock {
    interval: f64,
    next: f64,
    last_time: f64,
}

impl FrameClock {
    /// Frames every `interval` s of simulated time, the first at t = 0.
    pub fn new(interval: f64) -> Self {
        Self { interval, next: 0.0, last_time: 0.0 }
    }

    /// True when the state at time `t` (after a step) is a frame.
    pub fn due(&mut self, t: f64) -> bool {
        // Half the last step: the step ending nearest to the frame time takes the frame.
        let slack = 0.5 * (t - self.last_time) + 1e-9 * self.interval;
        self.last_time = t;
        if t < self.next - slack {
            return false;
        }
        while self.next <= t + slack {
            self.next += self.interval;
        }
        true
    }
}

/// Most energy samples kept for the plot (the run's energy check runs every
/// t_end / dt / MAX_SAMPLES steps when plotting).
const MAX_SAMPLES: u64 = 4000;

/// Records frames and energies of one run (fed by `stiff run`'s observer).
pub struct Recorder {
    frames: Option<FrameWriter>,
    clock: FrameClock,
    plot: Option<PathBuf>,
    energy: Vec<(f64, EnergyReport)>,
    /// The first frame error; frames stop after it and it is reported when the run ends.
    error: Option<stiff::frames::FrameError>,
}

impl Recorder {
    /// A recorder of what `args` asks for.
    pub fn new(args: &RecordArgs, topology: FrameTopology) -> Result<Self, CliError> {
        let frames = match &args.frames {
            Some(dir) => Some(
                FrameWriter::create(dir, FrameFormats::ALL, topology).map_err(|source| CliError::Frames { source })?,
            ),
            None => None,
        };
        Ok(Self {
            frames,
            clock: FrameClock::new(1.0 / args.fps),
            plot: args.plot.clone(),
            energy: Vec::new(),
            error: None,
        })
    }

    /// The run's limits with energy checks frequent enough for the plot: every step up to
    /// [`MAX_SAMPLES`] steps, then every t_end / dt / MAX_SAMPLES steps (adaptive runs: every
    /// step).
    pub fn limits(&self, mut limits: RunLimits, run: &RunSettings, adaptive: bool) -> RunLimits {
        if self.plot.is_some() {
            let steps = if adaptive { 0 } else { (run.t_end / run.dt).ceil() as u64 };
            let every = steps.div_ceil(MAX_SAMPLES).max(1);
            limits.check_interval = limits.check_interval.min(usize::try_from(every).unwrap_or(usize::MAX));
        }
        limits
    }

    /// At the start and after every step: writes a frame when one is due.
    pub fn on_step<const D: usize>(&mut self, sys: &ParticleSystem<D>) {
        if self.error.is_some() {
            return;
        }
        if let Some(w) = &mut self.frames {
            if self.clock.due(sys.time()) {
                if let Err(e) = w.write(sys) {
                    self.error = Some(e);
                }
            }
        }
    }

    /// An energy sample (from the run's energy checks).
    pub fn on_energy(&mut self, t: f64, energy: &EnergyReport) {
        if self.plot.is_some() && self.energy.last().is_none_or(|e| e.0 < t) {
            self.energy.push((t, *energy));
        }
    }

    /// Reports a frame error and writes the plot (marking a run that stopped at `failed_at`).
    pub fn finish(&mut self, title: &str, t_end: f64, failed_at: Option<f64>) -> Result<(), CliError> {
        if let Some(source) = self.error.take() {
            return Err(CliError::Frames { source });
        }
        let Some(path) = self.plot.take() else { return Ok(()) };
        let series = |label: &str, color: RGBColor, f: fn(&EnergyReport) -> f64| Curve {
            label: label.into(),
            points: self.energy.iter().map(|(t, e)| (*t, f(e))).collect(),
            color,
            ended_at: failed_at,
        };
        let curves = [
            series("kinetic", RGBColor(31, 119, 180), |e| e.kinetic),
            series("potential", RGBColor(44, 160, 44), |e| e.potential),
            series("dissipated by forces", RGBColor(255, 127, 14), |e| e.dissipated),
            series("balance K + U + dissipated − W", RGBColor(0, 0, 0), |e| e.balance()),
        ];
        energy_plot::draw(&path, title, "energy (J)", t_end, &curves).map_err(|message| CliError::Plot { message })
    }
}
