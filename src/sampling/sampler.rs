use super::grid::CellGrid;
use super::{ImplicitSurface, SamplerOptions, SamplingError};
use crate::random::{Distributions, Rng, SeedableRng};

/// What one [`SurfaceSampler::iterate`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IterationReport {
    /// Particles created by fission.
    pub births: usize,
    /// Particles removed.
    pub deaths: usize,
    /// max_i |ṗ_i|/σ_i before the move (1/time): how far from equilibrium the particles are.
    pub max_speed: f64,
    /// Particles after the iteration.
    pub particles: usize,
}

/// What [`SurfaceSampler::run`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SamplingReport {
    /// Iterations done.
    pub iterations: usize,
    /// Fissions over the run.
    pub births: usize,
    /// Deaths over the run.
    pub deaths: usize,
    /// The population was stable for `quiet_iterations` and every particle slower than
    /// `settle_speed`·σ_i when the run stopped.
    pub converged: bool,
    /// Particles at the end.
    pub particles: usize,
}

/// Samples an implicit surface with repelling particles (Witkin & Heckbert, "Using particles
/// to sample and control implicit surfaces", SIGGRAPH 1994, §4–5).
///
/// Each particle i has a repulsion radius σ_i and energy E_i = Σ_j α exp(−|r_ij|²/(2σ_i²)),
/// r_ij = p_i − p_j. Its desired velocity is the repulsion
/// D_i = Σ_j r_ij [E^i_ij + (σ_i/σ_j)² E^j_ji], constrained to the surface d = 0 by
/// ṗ_i = D_i − ((∇d·D_i + φ·d)/|∇d|²)·∇d (the tangential part of D_i plus the feedback
/// −φ·d·∇d/|∇d|² that removes drift off the surface at rate φ). σ_i follows
/// σ̇_i = −ρ(E_i − Ê)/(∂E_i/∂σ_i + β), driving every energy to Ê. Population control: a
/// particle near equilibrium (|ṗ_i| < γσ_i) and energised (E_i > νÊ) with σ_i > σ̂ — or any
/// particle with σ_i ≥ σ_max — splits in two (σ → σ/√2, placed ±σ/2 along a random tangent);
/// one near equilibrium with σ_i < δσ̂ dies with probability 1 − σ_i/(δσ̂). Both ODEs are
/// stepped by forward Euler with step `dt`; neighbours come from a hashed uniform grid with
/// cells of 3·max σ (beyond 3σ a term is below 1.1% of α), so an iteration costs O(n·k) for k
/// neighbours. [`SurfaceSampler::project`] puts every particle on the surface by Newton steps
/// along ∇d; [`SurfaceSampler::run`] ends with it.
///
/// Where ∇d vanishes the method has no tangent plane: that is an error, never a NaN.
///
/// ```
/// use stiff::sampling::{SamplerOptions, Sphere, SurfaceSampler};
/// let sphere = Sphere { center: [0.0; 3], radius: 1.0 };
/// let mut s = SurfaceSampler::new(sphere, SamplerOptions::new(0.3), &[[0.0, 0.0, 2.0]]).unwrap();
/// let report = s.run(3000).unwrap();
/// assert!(report.converged && s.len() > 10);
/// assert!(s.positions().iter().all(|p| ((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs() < 1e-12));
/// ```
pub struct SurfaceSampler<const D: usize, S> {
    surface: S,
    options: SamplerOptions,
    positions: Vec<[f64; D]>,
    sigma: Vec<f64>,
    rng: Rng,
    grid: CellGrid<D>,
    value: Vec<f64>,
    gradient: Vec<[f64; D]>,
    velocity: Vec<[f64; D]>,
    energy: Vec<f64>,
    sigma_dot: Vec<f64>,
    fission: Vec<bool>,
    dead: Vec<bool>,
    quiet: usize,
}

/// Evaluates d and ∇d at `p`, checking they are usable.
fn evaluate<const D: usize, S: ImplicitSurface<D>>(
    surface: &S,
    min_gradient: f64,
    particle: usize,
    p: &[f64; D],
) -> Result<(f64, [f64; D], f64), SamplingError> {
    let (d, g) = (surface.value(p), surface.gradient(p));
    let position = || p.to_vec();
    if !d.is_finite() {
        return Err(SamplingError::NonFinite { particle, quantity: "value", position: position() });
    }
    if !g.iter().all(|c| c.is_finite()) {
        return Err(SamplingError::NonFinite { particle, quantity: "gradient", position: position() });
    }
    let g2: f64 = g.iter().map(|c| c * c).sum();
    if g2.sqrt() <= min_gradient {
        return Err(SamplingError::VanishingGradient { particle, position: position(), gradient_norm: g2.sqrt() });
    }
    Ok((d, g, g2))
}

/// Newton projection p ← p − d·∇d/|∇d|² until |d|/|∇d| ≤ tolerance.
fn project_point<const D: usize, S: ImplicitSurface<D>>(
    surface: &S,
    options: &SamplerOptions,
    particle: usize,
    p: &mut [f64; D],
) -> Result<(), SamplingError> {
    let mut residual = f64::INFINITY;
    for _ in 0..=options.projection_iterations {
        let (d, g, g2) = evaluate(surface, options.min_gradient, particle, p)?;
        residual = d.abs() / g2.sqrt();
        if residual <= options.projection_tolerance {
            return Ok(());
        }
        (0..D).for_each(|k| p[k] -= d * g[k] / g2);
    }
    Err(SamplingError::ProjectionNotConverged { particle, iterations: options.projection_iterations, residual })
}

fn norm<const D: usize>(a: &[f64; D]) -> f64 {
    a.iter().map(|c| c * c).sum::<f64>().sqrt()
}

impl<const D: usize, S: ImplicitSurface<D>> SurfaceSampler<D, S> {
    /// A sampler starting from `seeds` (projected onto the surface first), each with σ = σ̂.
    ///
    /// # Errors
    /// Invalid options, no seeds, a non-finite seed, or a seed that cannot be projected (∇d
    /// vanishes on the way, or Newton does not converge).
    pub fn new(surface: S, options: SamplerOptions, seeds: &[[f64; D]]) -> Result<Self, SamplingError> {
        options.validate()?;
        if seeds.is_empty() {
            return Err(SamplingError::NoSeeds);
        }
        if let Some(&value) = seeds.iter().flatten().find(|c| !c.is_finite()) {
            return Err(SamplingError::InvalidOption { option: "seed", value, requirement: "finite" });
        }
        let mut positions = seeds.to_vec();
        for (i, p) in positions.iter_mut().enumerate() {
            project_point(&surface, &options, i, p)?;
        }
        Ok(Self {
            sigma: vec![options.sigma_target; positions.len()],
            positions,
            rng: Rng::seed_from_u64(options.seed),
            surface,
            options,
            grid: CellGrid::default(),
            value: Vec::new(),
            gradient: Vec::new(),
            velocity: Vec::new(),
            energy: Vec::new(),
            sigma_dot: Vec::new(),
            fission: Vec::new(),
            dead: Vec::new(),
            quiet: 0,
        })
    }

    /// The sample positions.
    pub fn positions(&self) -> &[[f64; D]] {
        &self.positions
    }

    /// The repulsion radii σ_i.
    pub fn sigmas(&self) -> &[f64] {
        &self.sigma
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there is no particle (never, after a successful construction).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The surface.
    pub fn surface(&self) -> &S {
        &self.surface
    }

    /// The options.
    pub fn options(&self) -> &SamplerOptions {
        &self.options
    }

    /// Repulsion energies E_i of the last iteration (empty before the first).
    pub fn energies(&self) -> &[f64] {
        &self.energy
    }

    /// One iteration: repulsion, constrained motion, σ adaptation, fission and death.
    ///
    /// # Errors
    /// A particle where d or ∇d is unusable, or fission past `max_particles`; the particles
    /// (and the random stream) are then exactly as before the call.
    pub fn iterate(&mut self) -> Result<IterationReport, SamplingError> {
        let n = self.positions.len();
        let o = self.options;
        self.value.resize(n, 0.0);
        self.gradient.resize(n, [0.0; D]);
        for (i, p) in self.positions.iter().enumerate() {
            let (d, g, _) = evaluate(&self.surface, o.min_gradient, i, p)?;
            self.value[i] = d;
            self.gradient[i] = g;
        }

        self.repulsion();
        let mut max_speed = 0.0f64;
        for i in 0..n {
            let (g, dv) = (&self.gradient[i], &mut self.velocity[i]);
            let g2: f64 = g.iter().map(|c| c * c).sum();
            let gd: f64 = (0..D).map(|k| g[k] * dv[k]).sum();
            let lambda = (gd + o.feedback * self.value[i]) / g2;
            (0..D).for_each(|k| dv[k] -= lambda * g[k]);
            max_speed = max_speed.max(norm(dv) / self.sigma[i]);
        }

        // Population decisions first, so a refused fission leaves everything untouched.
        let rng_before = self.rng.clone();
        let (births, deaths) = self.decide_population();
        if n + births > o.max_particles {
            self.rng = rng_before;
            return Err(SamplingError::PopulationLimit { limit: o.max_particles });
        }

        let sigma_max = o.sigma_max * o.sigma_target;
        let sigma_floor = 1e-3 * o.sigma_target;
        for i in 0..n {
            let v = self.velocity[i];
            let speed = norm(&v);
            let limit = o.max_step * self.sigma[i];
            let scale = if speed * o.dt > limit { limit / (speed * o.dt) } else { 1.0 };
            (0..D).for_each(|k| self.positions[i][k] += o.dt * scale * v[k]);
            self.sigma[i] = (self.sigma[i] + o.dt * self.sigma_dot[i]).clamp(sigma_floor, sigma_max);
        }
        self.apply_population(n);

        self.quiet = if births + deaths == 0 { self.quiet + 1 } else { 0 };
        Ok(IterationReport { births, deaths, max_speed, particles: self.positions.len() })
    }

    /// E_i, ∂E_i/∂σ_i → σ̇_i, and the repulsion D_i (into `velocity`), over grid neighbours.
    fn repulsion(&mut self) {
        let n = self.positions.len();
        let o = self.options;
        let target = o.desired_energy * o.alpha;
        self.velocity.clear();
        self.velocity.resize(n, [0.0; D]);
        self.energy.clear();
        self.energy.resize(n, 0.0);
        self.sigma_dot.resize(n, 0.0);
        let sigma_top = self.sigma.iter().fold(0.0f64, |m, &s| m.max(s));
        let cutoff = 3.0 * sigma_top;
        self.grid.build(&self.positions, cutoff);
        let (pos, sigma) = (&self.positions, &self.sigma);
        for i in 0..n {
            let (pi, si) = (pos[i], sigma[i]);
            let (mut e, mut de, mut dv) = (0.0, 0.0, [0.0; D]);
            self.grid.for_each_candidate(&pi, |j| {
                if j == i {
                    return;
                }
                let r: [f64; D] = std::array::from_fn(|k| pi[k] - pos[j][k]);
                let r2: f64 = r.iter().map(|c| c * c).sum();
                if r2 >= cutoff * cutoff {
                    return;
                }
                let sj = sigma[j];
                let ei = o.alpha * (-r2 / (2.0 * si * si)).exp();
                let ej = o.alpha * (-r2 / (2.0 * sj * sj)).exp();
                e += ei;
                de += r2 / (si * si * si) * ei;
                let w = ei + (si / sj).powi(2) * ej;
                (0..D).for_each(|k| dv[k] += w * r[k]);
            });
            self.energy[i] = e;
            self.velocity[i] = dv;
            self.sigma_dot[i] = -o.sigma_rate * (e - target) / (de + o.beta);
        }
    }

    /// Marks fissions and deaths (drawing the death lottery); returns their counts.
    fn decide_population(&mut self) -> (usize, usize) {
        let n = self.positions.len();
        let o = self.options;
        let target = o.desired_energy * o.alpha;
        let sigma_max = o.sigma_max * o.sigma_target;
        let death_sigma = o.death_ratio * o.sigma_target;
        self.fission.clear();
        self.fission.resize(n, false);
        self.dead.clear();
        self.dead.resize(n, false);
        let (mut births, mut deaths) = (0, 0);
        for i in 0..n {
            let s = self.sigma[i];
            let calm = norm(&self.velocity[i]) < o.equilibrium_speed * s;
            if (calm && self.energy[i] > o.fission_energy * target && s > o.sigma_target) || s >= sigma_max {
                self.fission[i] = true;
                births += 1;
            } else if calm && s < death_sigma && deaths + 1 < n && self.rng.uniform() > s / death_sigma {
                self.dead[i] = true;
                deaths += 1;
            }
        }
        (births, deaths)
    }

    /// Splits and removes the particles marked by `decide_population` (over the first `n`).
    fn apply_population(&mut self, n: usize) {
        for i in 0..n {
            if !self.fission[i] {
                continue;
            }
            let g = self.gradient[i];
            let gn = norm(&g);
            let t = loop {
                let u = self.rng.unit_vector::<D>();
                let un: f64 = (0..D).map(|k| u[k] * g[k]).sum::<f64>() / gn;
                let t: [f64; D] = std::array::from_fn(|k| u[k] - un * g[k] / gn);
                // A tangent direction exists for D ≥ 2; in 1D there is none: split in place.
                if D < 2 || norm(&t) > 1e-3 {
                    break if D < 2 { [0.0; D] } else { t.map(|c| c / norm(&t)) };
                }
            };
            let s = self.sigma[i];
            let half = 0.5 * s;
            let p = self.positions[i];
            self.positions[i] = std::array::from_fn(|k| p[k] - half * t[k]);
            self.sigma[i] = s / std::f64::consts::SQRT_2;
            self.positions.push(std::array::from_fn(|k| p[k] + half * t[k]));
            self.sigma.push(s / std::f64::consts::SQRT_2);
        }
        if self.dead.iter().any(|&d| d) {
            let mut i = 0;
            let dead = &self.dead;
            self.positions.retain(|_| (i >= n || !dead[i], i += 1).0);
            let mut i = 0;
            self.sigma.retain(|_| (i >= n || !dead[i], i += 1).0);
        }
    }

    /// Iterates until converged (population stable for `quiet_iterations` and every
    /// |ṗ_i| < `settle_speed`·σ_i) or `max_iterations`, then projects onto the surface.
    pub fn run(&mut self, max_iterations: usize) -> Result<SamplingReport, SamplingError> {
        let mut report = SamplingReport::default();
        while report.iterations < max_iterations {
            let it = self.iterate()?;
            report.iterations += 1;
            report.births += it.births;
            report.deaths += it.deaths;
            if self.quiet >= self.options.quiet_iterations && it.max_speed < self.options.settle_speed {
                report.converged = true;
                break;
            }
        }
        self.project()?;
        report.particles = self.positions.len();
        Ok(report)
    }

    /// Moves every particle onto the surface by Newton steps along ∇d, to |d|/|∇d| ≤
    /// `projection_tolerance`. All or nothing: on error no particle has moved.
    pub fn project(&mut self) -> Result<(), SamplingError> {
        let mut projected = self.positions.clone();
        for (i, p) in projected.iter_mut().enumerate() {
            project_point(&self.surface, &self.options, i, p)?;
        }
        self.positions = projected;
        Ok(())
    }
}
