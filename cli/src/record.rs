//! What `stiff run` records besides its summary: frames (`--frames DIR --fps F`) and the
//! energy plot (`--plot energy.svg`).

use std::path::PathBuf;

use clap::Args;
use plotters::style::RGBColor;
use stiff::frames::{FrameFormats, FrameTopology, FrameWriter};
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

    /// The time of the next frame.
    pub fn next(&self) -> f64 {
        self.next
    }
}

/// Most energy samples kept for the plot (every k-th step beyond that).
const MAX_SAMPLES: u64 = 4000;

/// Records frames and energies of one run.
pub struct Recorder {
    frames: Option<FrameWriter>,
    clock: FrameClock,
    plot: Option<PathBuf>,
    energy: Vec<(f64, EnergyReport)>,
    sample_every: u64,
    observed: u64,
}

impl Recorder {
    /// A recorder for a run of about `expected_steps` steps.
    pub fn new(args: &RecordArgs, topology: FrameTopology, expected_steps: u64) -> Result<Self, CliError> {
        let frames = match &args.frames {
            Some(dir) => Some(
                FrameWriter::create(dir, FrameFormats::ALL, topology)
                    .map_err(|source| CliError::Frames { source })?,
            ),
            None => None,
        };
        Ok(Self {
            frames,
            clock: FrameClock::new(1.0 / args.fps),
            plot: args.plot.clone(),
            energy: Vec::new(),
            sample_every: expected_steps.div_ceil(MAX_SAMPLES).max(1),
            observed: 0,
        })
    }

    /// True when nothing is recorded.
    pub fn is_idle(&self) -> bool {
        self.frames.is_none() && self.plot.is_none()
    }

    /// The next time at which the recorder wants the state (a frame or an energy sample), for
    /// adaptive runs that must land on it.
    pub fn next_time(&self, t_end: f64) -> f64 {
        let mut next = t_end;
        if self.frames.is_some() {
            next = next.min(self.clock.next());
        }
        if self.plot.is_some() {
            next = next.min(self.energy.last().map_or(0.0, |e| e.0) + t_end / MAX_SAMPLES as f64);
        }
        next
    }

    /// Called at the start and after every step.
    pub fn observe<const D: usize>(&mut self, sys: &mut ParticleSystem<D>) -> Result<(), CliError> {
        let t = sys.time();
        if let Some(w) = &mut self.frames {
            if self.clock.due(t) {
                w.write(sys).map_err(|source| CliError::Frames { source })?;
            }
        }
        if self.plot.is_some() && self.observed.is_multiple_of(self.sample_every) {
            self.energy.push((t, sys.energy()));
        }
        self.observed += 1;
        Ok(())
    }

    /// Writes the plot (with the final state, and marking a run that stopped at `failed_at`);
    /// returns the files written besides the frames and how many frames there are.
    pub fn finish<const D: usize>(
        mut self,
        sys: &mut ParticleSystem<D>,
        title: &str,
        t_end: f64,
        failed_at: Option<f64>,
    ) -> Result<(), CliError> {
        let Some(path) = self.plot.take() else { return Ok(()) };
        if self.energy.last().is_none_or(|e| e.0 < sys.time()) {
            self.energy.push((sys.time(), sys.energy()));
        }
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
