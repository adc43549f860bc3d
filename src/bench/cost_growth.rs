//! Cost growth: time per step against particle count on the damped hanging cloth, with the
//! fitted exponent p of time ≈ c·(particles)^p.

use std::time::Instant;

use super::case::cloth_scene;
use super::error::BenchError;
use crate::analysis::{fit_power_law, PowerLaw};
use crate::integrator::IntegratorKind;

/// One cloth size.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CostPoint {
    /// Particles per side.
    pub n: usize,
    /// Particles in all.
    pub particles: usize,
    /// Median wall time of one step (s).
    pub time_per_step: f64,
    /// Newton iterations per step (mean over the timed steps).
    pub newton_per_step: f64,
    /// Why the size could not be measured.
    pub failure: Option<String>,
    /// Not measured: a smaller size already took longer than the time cap.
    #[serde(default)]
    pub capped: bool,
}

/// The cost growth of one integrator.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CostGrowth {
    /// The integrator.
    pub integrator: String,
    /// Step size used.
    pub h: f64,
    /// One point per cloth size.
    pub points: Vec<CostPoint>,
    /// Fit of time per step against particles.
    pub fit: Option<PowerLaw>,
}

/// Times `steps` steps of size `h` (after `warmup` untimed ones, which include the symbolic
/// analysis) on the damped cloth n×n for every n in `sizes`. Once one size has taken more than
/// `limit` s in all, the larger ones are skipped (marked [`CostPoint::capped`]).
pub fn cost_growth(
    kind: IntegratorKind,
    sizes: &[usize],
    h: f64,
    warmup: usize,
    steps: usize,
    limit: f64,
) -> Result<CostGrowth, BenchError> {
    let mut points = Vec::new();
    let mut over = false;
    for &n in sizes {
        if over {
            let capped = CostPoint {
                n,
                particles: n * n,
                time_per_step: f64::NAN,
                newton_per_step: f64::NAN,
                failure: None,
                capped: true,
            };
            points.push(capped);
            continue;
        }
        let size_start = Instant::now();
        let scene = cloth_scene(n, 1e4, true);
        let mut sys =
            scene.build().map_err(|source| BenchError::Scene { case: format!("cloth-{n}-damped"), source })?;
        sys.set_energy_tracking(false);
        let mut integrator = kind.build::<3>();
        let mut times = Vec::new();
        let mut newton = 0usize;
        let mut failure = None;
        for i in 0..warmup + steps.max(1) {
            let start = Instant::now();
            match sys.step(integrator.as_mut(), h) {
                Ok(stats) => {
                    if i >= warmup {
                        times.push(start.elapsed().as_secs_f64());
                        newton += stats.newton_iterations;
                    }
                }
                Err(e) => {
                    failure = Some(e.to_string());
                    break;
                }
            }
        }
        times.sort_by(f64::total_cmp);
        let time_per_step = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
        let newton_per_step = if times.is_empty() { f64::NAN } else { newton as f64 / times.len() as f64 };
        points.push(CostPoint { n, particles: n * n, time_per_step, newton_per_step, failure, capped: false });
        over = size_start.elapsed().as_secs_f64() > limit;
    }
    let data: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.failure.is_none() && !p.capped)
        .map(|p| (p.particles as f64, p.time_per_step))
        .collect();
    Ok(CostGrowth { integrator: kind.name().into(), h, points, fit: fit_power_law(&data) })
}
