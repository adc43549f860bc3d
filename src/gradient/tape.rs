//! The forward run's record for the backward pass: every state, or checkpoints and one
//! segment at a time.
//!
//! With an interval c over a run of N steps, the forward pass keeps the state at every
//! multiple of c (and the state before it, BDF2's history) plus the states of the segment it
//! is in; the backward pass walks the segments from the last, recomputing each from its
//! checkpoint (the last one is still in memory). Memory: ⌈N/c⌉ checkpoints of 2 states and one
//! segment of c + 1 states, each 2·D·n_free numbers; recomputation: N − (states of the last
//! segment) steps, i.e. one more forward run except the last segment. c = N
//! ([`Checkpointing::All`]) stores everything and recomputes nothing; c = ⌈√N⌉
//! ([`Checkpointing::Sqrt`]) minimizes memory for a single recomputation, ≈ 3√N states.
//! (Griewank & Walther's binomial checkpointing, *Algorithm 799: Revolve*, ACM TOMS 26, 2000,
//! reaches O(log N) memory for O(N log N) recomputation; not implemented.)

/// How the backward pass gets the forward states (see the module docs for the trade-off).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Checkpointing {
    /// Store every state; nothing is recomputed (the default).
    #[default]
    All,
    /// Store the state every `c` steps and recompute each segment once.
    Every(usize),
    /// `Every(⌈√N⌉)`.
    Sqrt,
}

impl Checkpointing {
    /// The interval c for a run of `steps` steps (at least 1).
    pub fn interval(self, steps: usize) -> usize {
        let c = match self {
            Self::All => steps,
            Self::Every(c) => c,
            Self::Sqrt => (steps as f64).sqrt().ceil() as usize,
        };
        c.clamp(1, steps.max(1))
    }
}

/// A checkpoint: the state at `index`, the one before it and the step that led to it.
#[derive(Clone, Debug)]
pub(crate) struct Checkpoint {
    pub(crate) index: usize,
    pub(crate) t: f64,
    pub(crate) h_prev: f64,
    pub(crate) y: Vec<f64>,
    pub(crate) y_prev: Vec<f64>,
}

/// Checkpoints and the states of one segment.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tape {
    /// Length of one stored state (2·n_free).
    width: usize,
    pub(crate) interval: usize,
    pub(crate) checkpoints: Vec<Checkpoint>,
    /// States `start..start + len` of the current segment, flat, and their times.
    segment: Vec<f64>,
    times: Vec<f64>,
    pub(crate) start: usize,
    /// Most states held at once (checkpoints count two).
    pub(crate) peak_states: usize,
}

impl Tape {
    pub(crate) fn new(width: usize, interval: usize) -> Self {
        Self { width, interval, ..Self::default() }
    }

    /// Records a checkpoint and starts a new segment at it.
    pub(crate) fn checkpoint(&mut self, index: usize, t: f64, h_prev: f64, y: &[f64], y_prev: &[f64]) {
        self.checkpoints.push(Checkpoint { index, t, h_prev, y: y.to_vec(), y_prev: y_prev.to_vec() });
        self.begin_segment(index);
        self.push(t, y);
    }

    /// Empties the segment, which will start at state `start`.
    pub(crate) fn begin_segment(&mut self, start: usize) {
        self.segment.clear();
        self.times.clear();
        self.start = start;
    }

    /// Appends the next state of the segment.
    pub(crate) fn push(&mut self, t: f64, y: &[f64]) {
        self.segment.extend_from_slice(y);
        self.times.push(t);
        self.peak_states = self.peak_states.max(2 * self.checkpoints.len() + self.times.len());
    }

    /// State `index` (inside the current segment) and its time.
    pub(crate) fn state(&self, index: usize) -> (&[f64], f64) {
        let k = index - self.start;
        (&self.segment[k * self.width..(k + 1) * self.width], self.times[k])
    }

    /// Index of the last state of the segment.
    pub(crate) fn end(&self) -> usize {
        self.start + self.times.len() - 1
    }
}
