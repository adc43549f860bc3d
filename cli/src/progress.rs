//! A progress bar on stderr that appears only on a terminal and only once a run has taken
//! more than a second, so short runs and redirected output stay clean.
//!
//! The clock is read after every step (one `Instant::now`, ~20 ns), so a run of a few slow
//! steps shows its bar as soon as it passes a second: a 6 s run of 61 implicit steps shows
//! one, where counting steps (every 64th) never would. The bar is redrawn at most 10 times a
//! second.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

const DELAY: Duration = Duration::from_secs(1);
const REDRAW: Duration = Duration::from_millis(100);

pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    last_draw: Instant,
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
        let now = Instant::now();
        Self { bar, start: now, last_draw: now, allowed: std::io::stderr().is_terminal(), shown: false, ticks: 0 }
    }

    /// Counts one step done at time `t`.
    pub fn step(&mut self, t: f64) {
        self.ticks += 1;
        if !self.allowed {
            return;
        }
        let now = Instant::now();
        if !self.shown {
            if now.duration_since(self.start) <= DELAY {
                return;
            }
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        } else if now.duration_since(self.last_draw) < REDRAW {
            return;
        }
        self.last_draw = now;
        self.bar.set_position(self.ticks);
        self.bar.set_message(format!("{t:.4}"));
    }

    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
