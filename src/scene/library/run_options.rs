use crate::integrator::IntegratorKind;
use crate::scene::file::{RunSpec, SceneFile};
use crate::setters::chainable_setters;

/// The `run` section a generator writes.
///
/// `#[non_exhaustive]`: start from `RunOptions::default()` and set fields with the chainable
/// setters of the same name, or assign them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct RunOptions {
    /// Integrator (default [`IntegratorKind::SymplecticEuler`]: one force evaluation per step,
    /// bounded energy error below its limit hω < 2).
    pub integrator: IntegratorKind,
    /// Step size in s (default `None`: the largest of 1, 2, 5 × 10^k not above 1/ω̄, with ω̄ from
    /// [`SceneFile::frequency_bound`], so hω_max ≤ 1, inside the stability limit of every
    /// explicit scheme in the registry except forward Euler, which is unstable on any
    /// undamped spring; `t_end`/100 when that is longer than the run or ω̄ = 0).
    pub dt: Option<f64>,
    /// End time in s (default 1).
    pub t_end: f64,
    /// Interval at which runs record energy (default `None`: start and end only).
    pub output_interval: Option<f64>,
}

chainable_setters!(RunOptions {
    integrator: IntegratorKind,
    dt: Option<f64>,
    t_end: f64,
    output_interval: Option<f64>,
});

impl Default for RunOptions {
    fn default() -> Self {
        Self { integrator: IntegratorKind::SymplecticEuler, dt: None, t_end: 1.0, output_interval: None }
    }
}

impl RunOptions {
    /// The run section for `scene` (whose particles and forces are complete).
    pub fn spec_for(&self, scene: &SceneFile) -> RunSpec {
        let dt = self.dt.unwrap_or_else(|| {
            let omega = scene.frequency_bound();
            // A scene so soft that 1/ω̄ exceeds the run gets the step of a scene without
            // springs: a step longer than the run is refused by the scene file.
            if omega > 0.0 && round_down_125(1.0 / omega) <= self.t_end {
                round_down_125(1.0 / omega)
            } else {
                self.t_end / 100.0
            }
        });
        RunSpec {
            integrator: self.integrator.name().to_string(),
            dt,
            t_end: self.t_end,
            output_interval: self.output_interval,
        }
    }
}

/// The largest number of the form {1, 2, 5}·10^k that is ≤ x (x > 0 and finite), so that step
/// counts come out round. Built from decimal text so that e.g. 5e-5 is the double nearest 5·10⁻⁵.
fn round_down_125(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let e = x.log10().floor() as i32;
    // log10 may land one decade off near powers of ten: try the decade above and below too.
    for exp in [e + 1, e, e - 1] {
        for lead in [5, 2, 1] {
            let c: f64 = format!("{lead}e{exp}").parse().unwrap_or(f64::INFINITY);
            if c <= x {
                return c;
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::round_down_125;

    #[test]
    fn rounds_down_to_1_2_5() {
        assert_eq!(round_down_125(7.6e-5), 5e-5);
        assert_eq!(round_down_125(3e-3), 2e-3);
        assert_eq!(round_down_125(1.0), 1.0);
        assert_eq!(round_down_125(0.99), 0.5);
        assert_eq!(round_down_125(19.0), 10.0);
    }
}
