/// Bookkeeping of a first-same-as-last stage: the last stage of an attempt is F at its end
/// point, and becomes the first stage of the next attempt once the step is committed — but only
/// if that attempt starts exactly there (the state may have been edited in between).
#[derive(Clone, Debug, Default)]
pub(crate) struct Fsal {
    /// End (t, y) of the last attempt, staged.
    staged_t: f64,
    staged_y: Vec<f64>,
    /// (t, y) that the first stage holds F of, once committed.
    valid: bool,
    t: f64,
    y: Vec<f64>,
}

impl Fsal {
    /// True when the first stage holds F(t, y).
    pub(crate) fn holds(&self, t: f64, y: &[f64]) -> bool {
        self.valid && self.t == t && self.y == y
    }

    /// Declares that the first stage now holds F(t, y) (computed by the current attempt), so
    /// that a retry from the same point reuses it.
    pub(crate) fn set(&mut self, t: f64, y: &[f64]) {
        self.valid = true;
        self.t = t;
        self.y.clear();
        self.y.extend_from_slice(y);
    }

    /// Records the end point of an attempt.
    pub(crate) fn stage(&mut self, t: f64, y: &[f64]) {
        self.staged_t = t;
        self.staged_y.clear();
        self.staged_y.extend_from_slice(y);
    }

    /// Commits the staged end point as the start of the next step, now at (t, y); returns
    /// whether the caller should move its last stage into the first slot. The staged y may
    /// differ from y only where F does not depend on it (the caller's promise).
    pub(crate) fn commit(&mut self, t: f64, y: &[f64]) -> bool {
        if self.staged_y.len() != y.len() {
            self.valid = false;
            return false;
        }
        debug_assert!((t - self.staged_t).abs() <= 1e-9 * t.abs().max(1.0));
        self.valid = true;
        self.t = t;
        self.y.clear();
        self.y.extend_from_slice(y);
        // One staged point commits once.
        self.staged_y.clear();
        true
    }

    /// True when a committed first stage is held.
    pub(crate) fn valid(&self) -> bool {
        self.valid
    }

    /// Forgets everything.
    pub(crate) fn clear(&mut self) {
        self.valid = false;
        self.staged_y.clear();
    }
}
