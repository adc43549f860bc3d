use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, Side};

use super::FitError;
use crate::gradient::{forward_sensitivities, GradientRun, Parameters, TrajectoryTargets};
use crate::system::ParticleSystem;

/// Least-squares statistics of a fit to [`TrajectoryTargets`], from forward sensitivities.
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// Standard error of each parameter, √(Cov_jj).
    pub standard_errors: Vec<f64>,
    /// Estimated noise σ̂ = √(RSS/(n − P)) per observed coordinate (m).
    pub noise: f64,
    /// Observed coordinates n (frames × observed particles × D, velocities included when
    /// weighted).
    pub observations: usize,
    /// Cov = σ̂²·(JᵀJ)⁻¹, row-major P×P.
    pub covariance: Vec<f64>,
}

/// The Gauss–Newton covariance of the parameters at their current values, for residuals
/// r = x_n − x̂_n (and √w_v·(v_n − v̂_n) when velocities are weighted) of every observed
/// coordinate: Cov = σ̂²·(JᵀJ)⁻¹ with J = dr/dp from [`forward_sensitivities`] and
/// σ̂² = ‖r‖²/(n − P) (Seber & Wild, *Nonlinear Regression*, 1989, §2.1). At a least-squares
/// fit with independent Gaussian noise of standard deviation σ on every coordinate, the error
/// of parameter j is then about normal with standard deviation `standard_errors[j]` — the
/// bound a fit to noisy data is held to.
///
/// # Errors
/// A failed run, fewer observations than parameters, or a singular JᵀJ (a parameter the
/// observations do not determine).
pub fn standard_errors<const D: usize>(
    sys: &mut ParticleSystem<D>,
    params: &Parameters,
    run: &GradientRun,
    targets: &TrajectoryTargets<D>,
) -> Result<Uncertainty, FitError> {
    let np = params.len();
    let mut jtj = vec![0.0; np * np];
    let mut rss = 0.0;
    let mut observations = 0usize;
    let mut row = vec![0.0; np];
    let mut free_of: Vec<Option<usize>> = Vec::new();
    let wv = targets.velocity_weight();
    forward_sensitivities(sys, params, run, targets, |tangents| {
        let Some(frame) = targets.frame(tangents.step) else { return };
        let n = tangents.full.len();
        if free_of.is_empty() {
            free_of = vec![None; D * tangents.state.len()];
            for (k, &i) in tangents.full.iter().enumerate() {
                free_of[i] = Some(k);
            }
        }
        let weighted = [(tangents.state.positions(), Some(&frame.positions), tangents.x, 1.0)];
        let velocities =
            (wv != 0.0).then_some((tangents.state.velocities(), frame.velocities.as_ref(), tangents.v, wv.sqrt()));
        for (values, target, s, w) in weighted.into_iter().chain(velocities) {
            let Some(target) = target else { continue };
            for &p in targets.particles() {
                for r in 0..D {
                    let residual = w * (values[p][r] - target[p][r]);
                    rss += residual * residual;
                    observations += 1;
                    let Some(k) = free_of[D * p + r] else { continue };
                    for (j, e) in row.iter_mut().enumerate() {
                        *e = w * s[j * n + k];
                    }
                    for a in 0..np {
                        for b in 0..np {
                            jtj[a * np + b] += row[a] * row[b];
                        }
                    }
                }
            }
        }
    })?;
    if observations <= np {
        return Err(FitError::Statistics { reason: "no more observations than parameters" });
    }
    let sigma2 = rss / (observations - np) as f64;
    let m = Mat::from_fn(np, np, |a, b| jtj[a * np + b]);
    let inverse = m.llt(Side::Lower).map_err(|_| FitError::Statistics { reason: "JᵀJ is singular" })?.inverse();
    let covariance: Vec<f64> = (0..np * np).map(|i| sigma2 * inverse[(i / np, i % np)]).collect();
    let standard_errors = (0..np).map(|j| covariance[j * np + j].max(0.0).sqrt()).collect();
    Ok(Uncertainty { standard_errors, noise: sigma2.sqrt(), observations, covariance })
}
