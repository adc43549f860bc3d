use super::{BuildError, RunOptions};
use crate::integrator::IntegratorKind;
use crate::scene::file::{ParticleSpec, RunSpec, SceneFile};
use crate::scene::forces::{AnchorSpec, AnchorsSpec, ForceSpec};
use crate::scene::SceneSize;
use crate::setters::chainable_setters;
use crate::system::ParticleSystem;

/// Options of [`oscillator_bank`].
///
/// `#[non_exhaustive]`: start from `BankOptions::default()` and set fields with the chainable
/// setters of the same name, or assign them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct BankOptions {
    /// Number of oscillators N (default 16).
    pub n: usize,
    /// Dimension, 2 or 3 (default 3).
    pub dimension: usize,
    /// Lowest angular frequency in rad/s (default 1).
    pub omega_min: f64,
    /// Highest angular frequency in rad/s (default 1000); the N frequencies are log-spaced.
    pub omega_max: f64,
    /// Total mass in kg, spread evenly (default 1).
    pub mass: f64,
    /// Velocity amplitude a in m/s of every component (default 0.1); the displacement
    /// amplitude of oscillator p is a/ω_p, so every oscillator carries the same energy.
    pub velocity_amplitude: f64,
    /// Run section (default: RK4 at hω_max ≤ 1, 1 s).
    pub run: RunOptions,
}

chainable_setters!(BankOptions {
    n: usize,
    dimension: usize,
    omega_min: f64,
    omega_max: f64,
    mass: f64,
    velocity_amplitude: f64,
    run: RunOptions
});

impl Default for BankOptions {
    fn default() -> Self {
        Self {
            n: 16,
            dimension: 3,
            omega_min: 1.0,
            omega_max: 1000.0,
            mass: 1.0,
            velocity_amplitude: 0.1,
            run: RunOptions { integrator: IntegratorKind::Rk4, ..RunOptions::default() },
        }
    }
}

impl BankOptions {
    /// Particles N and anchor springs N of [`oscillator_bank`] with these options.
    pub fn size(&self) -> Option<SceneSize> {
        Some(SceneSize { particles: self.n, springs: self.n })
    }
}

/// A bank of independent harmonic oscillators: particle p hangs on one zero-rest-length anchor
/// spring of stiffness k_p = m_p·ω_p² at c_p = (0.1·p, 0, …) and nothing else (no gravity), so
/// x_p(t) = c_p + (x_p(0) − c_p)·cos ω_p t + (v_p(0)/ω_p)·sin ω_p t exactly.
///
/// Initial conditions are deterministic: component r of oscillator p is
/// (a/ω_p)·cos(ω_p t + φ) with φ = 2π·frac((D·p + r + 1)·(√5 − 1)/2) (the golden-ratio sequence,
/// so phases are spread without a random generator).
#[derive(Clone, Debug, PartialEq)]
pub struct OscillatorBank {
    dimension: usize,
    masses: Vec<f64>,
    omegas: Vec<f64>,
    anchors: Vec<f64>,
    x0: Vec<f64>,
    v0: Vec<f64>,
    run: RunOptions,
}

impl OscillatorBank {
    /// The bank for `opts` (N = 0 gives an empty bank).
    pub fn new(opts: &BankOptions) -> Self {
        let (n, d) = (opts.n, opts.dimension);
        let ratio = opts.omega_max / opts.omega_min;
        let omegas: Vec<f64> = (0..n)
            .map(|p| if n == 1 { opts.omega_min } else { opts.omega_min * ratio.powf(p as f64 / (n - 1) as f64) })
            .collect();
        let golden = (5f64.sqrt() - 1.0) / 2.0;
        let (mut anchors, mut x0, mut v0) = (Vec::new(), Vec::new(), Vec::new());
        for (p, &w) in omegas.iter().enumerate() {
            let amplitude = opts.velocity_amplitude / w;
            for r in 0..d {
                let c = if r == 0 { 0.1 * p as f64 } else { 0.0 };
                let phi = 2.0 * std::f64::consts::PI * ((d * p + r + 1) as f64 * golden).fract();
                anchors.push(c);
                x0.push(c + amplitude * phi.cos());
                v0.push(-amplitude * w * phi.sin());
            }
        }
        let masses = vec![opts.mass / n.max(1) as f64; n];
        Self { dimension: d, masses, omegas, anchors, x0, v0, run: opts.run }
    }

    /// Angular frequencies ω_p in rad/s.
    pub fn omegas(&self) -> &[f64] {
        &self.omegas
    }

    /// The scene file.
    pub fn scene(&self) -> SceneFile {
        let d = self.dimension;
        let point = |v: &[f64], p: usize| v[d * p..d * p + d].to_vec();
        let particles = (0..self.masses.len())
            .map(|p| ParticleSpec {
                position: point(&self.x0, p),
                velocity: Some(point(&self.v0, p)),
                mass: Some(self.masses[p]),
                ..ParticleSpec::default()
            })
            .collect();
        let anchors = (0..self.masses.len())
            .map(|p| AnchorSpec {
                particle: p,
                anchor: point(&self.anchors, p),
                stiffness: self.masses[p] * self.omegas[p].powi(2),
            })
            .collect();
        let mut scene = SceneFile {
            dimension: d,
            description: Some(format!(
                "oscillator bank: {} anchored oscillators, omega log-spaced {}..{} rad/s; exact solution known",
                self.masses.len(),
                self.omegas.first().copied().unwrap_or(0.0),
                self.omegas.last().copied().unwrap_or(0.0)
            )),
            particles,
            forces: vec![ForceSpec::Anchors(AnchorsSpec { anchors })],
            run: RunSpec { integrator: String::new(), dt: 0.0, t_end: 0.0, output_interval: None },
        };
        scene.run = self.run.spec_for(&scene);
        scene
    }

    /// The exact positions and velocities at time `t`, flat (`D` components per particle, as
    /// [`crate::state::State::positions_flat`]).
    pub fn exact(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let d = self.dimension.max(1);
        let mut x = Vec::with_capacity(self.x0.len());
        let mut v = Vec::with_capacity(self.v0.len());
        for k in 0..self.x0.len() {
            let w = self.omegas[k / d];
            let (s, c) = (w * t).sin_cos();
            let u0 = self.x0[k] - self.anchors[k];
            x.push(self.anchors[k] + u0 * c + self.v0[k] / w * s);
            v.push(-u0 * w * s + self.v0[k] * c);
        }
        (x, v)
    }
}

/// The scene of [`OscillatorBank::new`]; keep the bank to get the exact solution.
pub fn oscillator_bank(opts: &BankOptions) -> SceneFile {
    OscillatorBank::new(opts).scene()
}

impl OscillatorBank {
    /// The bank as a particle system in D = [`BankOptions::dimension`] dimensions.
    ///
    /// # Errors
    /// [`BuildError::Scene`] when D is not the bank's dimension or a number is bad (a
    /// non-positive mass or frequency).
    pub fn system<const D: usize>(&self) -> Result<ParticleSystem<D>, BuildError> {
        Ok(self.scene().build::<D>()?.0)
    }
}

/// Builder of the [`oscillator_bank`] as a [`ParticleSystem`], keeping its exact solution.
///
/// ```
/// use stiff::prelude::*;
///
/// let bank = Bank::new(8).frequencies(1.0, 100.0);
/// let mut sys: ParticleSystem<3> = bank.build()?;
/// sys.run_until(&mut Rk4::default(), 1e-3, 0.1, |_, _| {})?;
/// let (exact, _) = bank.exact(sys.time());
/// let error = sys.state().positions_flat().iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
/// assert!(error < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct Bank {
    opts: BankOptions,
}

impl Bank {
    /// A bank of `n` oscillators with the defaults of [`BankOptions`].
    pub fn new(n: usize) -> Self {
        Self { opts: BankOptions { n, ..BankOptions::default() } }
    }

    /// A builder starting from `opts`.
    pub fn with_options(opts: BankOptions) -> Self {
        Self { opts }
    }

    /// Lowest and highest angular frequency in rad/s (log-spaced in between).
    pub fn frequencies(mut self, omega_min: f64, omega_max: f64) -> Self {
        self.opts.omega_min = omega_min;
        self.opts.omega_max = omega_max;
        self
    }

    /// Total mass in kg.
    pub fn mass(mut self, kg: f64) -> Self {
        self.opts.mass = kg;
        self
    }

    /// Velocity amplitude in m/s of every component.
    pub fn velocity_amplitude(mut self, a: f64) -> Self {
        self.opts.velocity_amplitude = a;
        self
    }

    /// The options this builder holds.
    pub fn options(&self) -> &BankOptions {
        &self.opts
    }

    /// Dimension, 2 or 3 (default 3); [`Bank::build`] must be asked for the same D.
    pub fn dimension(mut self, d: usize) -> Self {
        self.opts.dimension = d;
        self
    }

    /// The bank with its frequencies and exact solution ([`OscillatorBank::exact`]).
    pub fn bank(&self) -> OscillatorBank {
        OscillatorBank::new(&self.opts)
    }

    /// The exact positions and velocities at time `t`, flat ([`OscillatorBank::exact`]).
    pub fn exact(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        self.bank().exact(t)
    }

    /// Builds the particle system in D = [`Bank::dimension`] dimensions.
    ///
    /// # Errors
    /// [`BuildError::Size`] when n is 0 or above [`super::MAX_PARTICLES`]; [`BuildError::Scene`]
    /// for a bad number or a D other than the bank's dimension.
    pub fn build<const D: usize>(&self) -> Result<ParticleSystem<D>, BuildError> {
        BuildError::check_size("bank", "n", self.opts.n, 1, super::MAX_PARTICLES)?;
        self.bank().system::<D>()
    }
}
