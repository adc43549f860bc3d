//! A progress bar on stderr that appears only on a terminal and only once a run has taken
//! more than a second, so short runs and redirected output stay clean.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

const DELAY: Duration = Duration::from_secs(1);

pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    allowed: bool,
    shown: bool,
    ticks: u64,
}

impl Progress {
    pub fn new(total_steps: u64) -> Self {
        let bar = ProgressBar::with_draw_target(Some(total_steps), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} steps, t = {msg} s [{elapsed} < {eta}]") {
            bar.set_style(style);
        }
        Self { bar, start: Instant::now(), allowed: std::io::stderr().is_terminal(), shown: false, ticks: 0 }
    }

    /// Counts one step done at time `t`.
    pub fn step(&mut self, t: f64) {
        self.ticks += 1;
        if !self.allowed || !self.ticks.is_multiple_of(64) {
            return;
        }
        if !self.shown && self.start.elapsed() > DELAY {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        if self.shown {
            self.bar.set_position(self.ticks);
            self.bar.set_message(format!("{t:.4}"));
        }
    }

    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
