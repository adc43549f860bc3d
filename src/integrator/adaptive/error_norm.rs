use crate::model::Model;

/// The weighted RMS norm in which local error estimates are compared with the tolerance:
///
/// ‖e‖ = √(1/N · Σ_i (e_i / sc_i)²),  sc_i = atol_i + rtol·max(|y0_i|, |y1_i|),
///
/// over the N components that count (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4).
/// A step passes when ‖e‖ ≤ 1. For a particle system y = (x, v) over all
/// particles: positions of free particles use the position tolerance (m), velocities of free
/// particles the velocity tolerance (m/s), and pinned and kinematic particles do not count
/// (their motion is prescribed). The relative part measures positions from the origin, so
/// keep scenes near it or rely on `atol`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorNorm {
    rtol: f64,
    /// Absolute tolerance per component; +∞ for components that do not count.
    atol: Vec<f64>,
    counted: usize,
    /// Topology version of the model the layout was built for.
    version: Option<u64>,
}

impl ErrorNorm {
    /// Every one of `n` components with the same absolute tolerance.
    pub fn uniform(n: usize, rtol: f64, atol: f64) -> Self {
        Self { rtol, atol: vec![atol; n], counted: n, version: None }
    }

    /// y = (x, v) with `n` positions then `n` velocities.
    pub fn second_order(n: usize, rtol: f64, atol_position: f64, atol_velocity: f64) -> Self {
        let mut atol = vec![atol_position; n];
        atol.resize(2 * n, atol_velocity);
        Self { rtol, atol, counted: 2 * n, version: None }
    }

    /// The layout of a particle system's state (see the type's doc), rebuilt only when the
    /// model's topology changed.
    pub fn update_for_model<const D: usize>(
        &mut self,
        model: &Model<D>,
        rtol: f64,
        atol_position: f64,
        atol_velocity: f64,
    ) {
        let version = model.topology_version();
        let same = self.version == Some(version) && self.rtol == rtol && self.atol.len() == 2 * D * model.n_particles();
        if same {
            return;
        }
        let n = D * model.n_particles();
        self.rtol = rtol;
        self.atol.clear();
        self.atol.resize(2 * n, f64::INFINITY);
        self.counted = 0;
        for (p, kind) in model.kinds().iter().enumerate() {
            if kind.is_free() {
                for r in 0..D {
                    self.atol[D * p + r] = atol_position;
                    self.atol[n + D * p + r] = atol_velocity;
                }
                self.counted += 2 * D;
            }
        }
        self.version = Some(version);
    }

    /// Number of components (counted or not).
    pub fn len(&self) -> usize {
        self.atol.len()
    }

    /// True when there is no component.
    pub fn is_empty(&self) -> bool {
        self.atol.is_empty()
    }

    /// Number N of components that count.
    pub fn counted(&self) -> usize {
        self.counted
    }

    /// The relative tolerance.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    /// sc_i (+∞ for a component that does not count).
    #[inline]
    pub fn scale(&self, i: usize, y0: f64, y1: f64) -> f64 {
        self.atol[i] + self.rtol * y0.abs().max(y1.abs())
    }

    /// ‖e‖ with scales from the step's start `y0` and end `y1` (0 when nothing counts).
    pub fn rms(&self, e: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..self.atol.len() {
            let r = e[i] / self.scale(i, y0[i], y1[i]);
            s += r * r;
        }
        self.finish(s)
    }

    /// Turns Σ (e_i/sc_i)² into the RMS.
    #[inline]
    pub fn finish(&self, sum_of_squares: f64) -> f64 {
        if self.counted == 0 {
            0.0
        } else {
            (sum_of_squares / self.counted as f64).sqrt()
        }
    }

    /// max_i ε·max(|y0_i|, |y1_i|)/sc_i: how far the rounding of y itself is from the tolerance,
    /// in its worst component. Error norms are floored at it: a component whose tolerance is
    /// below its own rounding (rtol < ε with a small atol) can never be resolved, so such a
    /// tolerance is never met and the run ends with [`super::AdaptiveError::StepTooSmall`]
    /// instead of creeping on with steps whose estimates cancel to zero. For rtol ≥ ε it is
    /// below 1 and changes nothing.
    pub fn roundoff_floor(&self, y0: &[f64], y1: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..self.atol.len() {
            let m = y0[i].abs().max(y1[i].abs());
            worst = worst.max(f64::EPSILON * m / (self.atol[i] + self.rtol * m));
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_rms() {
        let n = ErrorNorm::second_order(1, 0.1, 1e-3, 1e-2);
        // sc = (1e-3 + 0.1·2, 1e-2 + 0.1·1): e/sc = (1, 0.5) → √((1 + 0.25)/2).
        let e = [0.201, 0.055];
        let r = n.rms(&e, &[1.0, -1.0], &[2.0, 0.5]);
        assert!((r - (1.25f64 / 2.0).sqrt()).abs() < 1e-15);
        assert_eq!(n.counted(), 2);
    }

    #[test]
    fn roundoff_floor_exceeds_one_below_epsilon() {
        let n = ErrorNorm::uniform(3, 1e-16, 1e-300);
        let y = [0.0, -2.0, 0.0];
        // ε/1e-16 ≈ 2.2 in the non-zero component.
        assert!(n.roundoff_floor(&y, &y) > 2.0);
        // rtol ≥ ε: at most ε/rtol < 1.
        assert!(ErrorNorm::uniform(3, 1e-15, 1e-300).roundoff_floor(&y, &y) < 0.3);
    }
}
