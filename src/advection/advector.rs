use super::scheme::{backward_euler, diagnose, explicit_step, probe_add, probe_ok};
use super::{AdvectionError, AdvectionScheme, Tracers, VelocityField};
use crate::setters::chainable_setters;
use crate::state::{as_points, as_points_mut};

pub use crate::parallelism::Parallelism;

/// Per-particle Newton options for [`AdvectionScheme::BackwardEuler`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct NewtonOptions {
    /// Converged when the update's max-norm is at most `tolerance·max(1, |q|∞)` (default 1e-12;
    /// quadratic convergence leaves the last iterate far more accurate than that).
    pub tolerance: f64,
    /// Iterations before [`AdvectionError::NewtonNotConverged`] (default 20).
    pub max_iterations: usize,
}

chainable_setters!(NewtonOptions { tolerance: f64, max_iterations: usize });

impl Default for NewtonOptions {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 20 }
    }
}

/// Options of an [`Advector`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct AdvectionOptions {
    /// The scheme (default [`AdvectionScheme::Rk4`]).
    pub scheme: AdvectionScheme,
    /// Threads (default [`Parallelism::Rayon`] with the `rayon` feature).
    pub parallelism: Parallelism,
    /// Newton options for backward Euler.
    pub newton: NewtonOptions,
}

chainable_setters!(AdvectionOptions { scheme: AdvectionScheme, parallelism: Parallelism, newton: NewtonOptions });

/// What one advection step did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AdvectionStats {
    /// Particles advanced.
    pub particles: usize,
    /// Field evaluations V(p, t).
    pub velocity_evaluations: usize,
    /// Jacobian evaluations ∂V/∂p (backward Euler).
    pub jacobian_evaluations: usize,
    /// Newton iterations summed over particles (backward Euler).
    pub newton_iterations: usize,
    /// Most Newton iterations any particle needed.
    pub max_newton_iterations: usize,
}

impl AdvectionStats {
    fn combine(self, o: Self) -> Self {
        Self {
            particles: self.particles + o.particles,
            velocity_evaluations: self.velocity_evaluations + o.velocity_evaluations,
            jacobian_evaluations: self.jacobian_evaluations + o.jacobian_evaluations,
            newton_iterations: self.newton_iterations + o.newton_iterations,
            max_newton_iterations: self.max_newton_iterations.max(o.max_newton_iterations),
        }
    }
}

/// Particles whose results are checked at once (a failure is then located inside the block).
const BLOCK: usize = 64;

/// Particles per rayon task: large enough to amortise scheduling, small enough to balance.
#[cfg(feature = "rayon")]
const CHUNK: usize = 4096;

/// Steps [`Tracers`] through a [`VelocityField`] with one [`AdvectionScheme`].
///
/// Owns the output buffer, sized on first use: steady-state steps do not allocate. A step
/// computes every particle's new position into that buffer and swaps it with the tracers'
/// positions only when all succeeded; on an error (the first failing particle in index order,
/// whatever the parallelism) the tracers are unchanged.
///
/// ```
/// use stiff::advection::{AdvectionScheme, Advector, RigidVortex, Tracers};
/// let vortex = RigidVortex::new([0.0, 0.0], 1.0).unwrap();
/// let mut tracers = Tracers::from_points(0.0, &[[1.0, 0.0], [0.0, 2.0]]).unwrap();
/// let mut adv = Advector::new(AdvectionScheme::Rk4);
/// for _ in 0..100 {
///     adv.step(&vortex, &mut tracers, std::f64::consts::PI / 100.0).unwrap();
/// }
/// // Half a turn: (1, 0) → (−1, 0) to RK4 accuracy.
/// assert!((tracers.positions()[0][0] + 1.0).abs() < 1e-8);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Advector<const D: usize> {
    options: AdvectionOptions,
    next: Vec<f64>,
}

impl<const D: usize> Advector<D> {
    /// An advector for `scheme` with default options.
    pub fn new(scheme: AdvectionScheme) -> Self {
        Self::with_options(AdvectionOptions { scheme, ..Default::default() })
    }

    /// An advector with `options`.
    pub fn with_options(options: AdvectionOptions) -> Self {
        Self { options, next: Vec::new() }
    }

    /// The options.
    pub fn options(&self) -> &AdvectionOptions {
        &self.options
    }

    /// Mutable options (scheme, threads, Newton) between steps.
    pub fn options_mut(&mut self) -> &mut AdvectionOptions {
        &mut self.options
    }

    /// Advances every tracer from t to t + h (h may be negative to run backwards in time).
    pub fn step<F: VelocityField<D> + ?Sized>(
        &mut self,
        field: &F,
        tracers: &mut Tracers<D>,
        h: f64,
    ) -> Result<AdvectionStats, AdvectionError> {
        if !h.is_finite() {
            return Err(AdvectionError::InvalidStepSize { h });
        }
        let newton = self.options.newton;
        if !(newton.tolerance.is_finite() && newton.tolerance > 0.0 && newton.max_iterations >= 1) {
            return Err(AdvectionError::InvalidNewtonOptions {
                tolerance: newton.tolerance,
                max_iterations: newton.max_iterations,
            });
        }
        let n = tracers.positions.len();
        if self.next.len() != n {
            self.next.resize(n, 0.0);
        }
        let job = Job { field, scheme: self.options.scheme, newton, t: tracers.t, h };
        let src = as_points::<D>(&tracers.positions);
        let dst = as_points_mut::<D>(&mut self.next);
        let stats = match self.options.parallelism {
            Parallelism::Sequential => job.run(0, src, dst),
            Parallelism::Rayon => job.run_parallel(src, dst),
        }?;
        std::mem::swap(&mut tracers.positions, &mut self.next);
        tracers.t += h;
        Ok(stats)
    }

    /// `steps` steps of size `h`; stops at the first error (earlier steps stay done).
    pub fn run<F: VelocityField<D> + ?Sized>(
        &mut self,
        field: &F,
        tracers: &mut Tracers<D>,
        h: f64,
        steps: usize,
    ) -> Result<AdvectionStats, AdvectionError> {
        let mut total = AdvectionStats::default();
        for _ in 0..steps {
            total = total.combine(self.step(field, tracers, h)?);
        }
        Ok(total)
    }
}

struct Job<'a, F: ?Sized> {
    field: &'a F,
    scheme: AdvectionScheme,
    newton: NewtonOptions,
    t: f64,
    h: f64,
}

impl<F: ?Sized> Job<'_, F> {
    /// Advances `src` (particles `base..`) into `dst`; stops at the chunk's first failure.
    fn run<const D: usize>(
        &self,
        base: usize,
        src: &[[f64; D]],
        dst: &mut [[f64; D]],
    ) -> Result<AdvectionStats, AdvectionError>
    where
        F: VelocityField<D>,
    {
        let (field, t, h) = (self.field, self.t, self.h);
        let n = src.len();
        match self.scheme {
            AdvectionScheme::ForwardEuler => self.run_explicit(AdvectionScheme::ForwardEuler, base, src, dst),
            AdvectionScheme::ExplicitMidpoint => self.run_explicit(AdvectionScheme::ExplicitMidpoint, base, src, dst),
            AdvectionScheme::Rk4 => self.run_explicit(AdvectionScheme::Rk4, base, src, dst),
            AdvectionScheme::BackwardEuler => {
                let (tol, max_it) = (self.newton.tolerance, self.newton.max_iterations);
                let (mut solves, mut evals, mut most) = (0, 0, 0);
                for (i, (p, q)) in src.iter().zip(dst.iter_mut()).enumerate() {
                    let (x, s, e) = backward_euler(field, base + i, p, t, h, tol, max_it)?;
                    *q = x;
                    solves += s;
                    evals += e;
                    most = most.max(s);
                }
                Ok(AdvectionStats {
                    particles: n,
                    velocity_evaluations: evals,
                    jacobian_evaluations: solves,
                    newton_iterations: solves,
                    max_newton_iterations: most,
                })
            }
        }
    }

    /// An explicit scheme over a chunk, checked per block of [`BLOCK`] particles. The `match`
    /// in [`Job::run`] passes `scheme` as a constant, so each scheme gets its own loop.
    #[inline(always)]
    fn run_explicit<const D: usize>(
        &self,
        scheme: AdvectionScheme,
        base: usize,
        src: &[[f64; D]],
        dst: &mut [[f64; D]],
    ) -> Result<AdvectionStats, AdvectionError>
    where
        F: VelocityField<D>,
    {
        let (field, t, h) = (self.field, self.t, self.h);
        for (b, (ps, qs)) in src.chunks(BLOCK).zip(dst.chunks_mut(BLOCK)).enumerate() {
            let (mut probe, mut stage_probe) = ([0.0; D], 0.0);
            for (p, q) in ps.iter().zip(qs.iter_mut()) {
                let (x, s) = explicit_step(scheme, field, p, t, h);
                probe_add(&mut probe, &x);
                stage_probe += s;
                *q = x;
            }
            if !(probe_ok(&probe) && stage_probe == 0.0) {
                // Re-run the block's particles with every stage checked, in order.
                let bad = |(p, q): (&[f64; D], &[f64; D])| {
                    explicit_step(scheme, field, p, t, h).1 != 0.0 || !q.iter().all(|c| c.is_finite())
                };
                let first = ps.iter().zip(qs.iter()).position(bad).unwrap_or(0);
                return Err(diagnose(scheme, field, base + b * BLOCK + first, &ps[first], t, h));
            }
        }
        let n = src.len();
        Ok(AdvectionStats { particles: n, velocity_evaluations: scheme.stages() * n, ..Default::default() })
    }

    #[cfg(feature = "rayon")]
    fn run_parallel<const D: usize>(
        &self,
        src: &[[f64; D]],
        dst: &mut [[f64; D]],
    ) -> Result<AdvectionStats, AdvectionError>
    where
        F: VelocityField<D>,
    {
        use rayon::prelude::*;
        // Each chunk reports its own first failure; keeping the lowest particle index makes the
        // reported error the sequential one, independent of scheduling.
        dst.par_chunks_mut(CHUNK)
            .zip(src.par_chunks(CHUNK))
            .enumerate()
            .map(|(c, (d, s))| self.run(c * CHUNK, s, d))
            .reduce(
                || Ok(AdvectionStats::default()),
                |a, b| match (a, b) {
                    (Ok(a), Ok(b)) => Ok(a.combine(b)),
                    (Err(a), Err(b)) => Err(if b.particle() < a.particle() { b } else { a }),
                    (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(e),
                },
            )
    }

    #[cfg(not(feature = "rayon"))]
    fn run_parallel<const D: usize>(
        &self,
        src: &[[f64; D]],
        dst: &mut [[f64; D]],
    ) -> Result<AdvectionStats, AdvectionError>
    where
        F: VelocityField<D>,
    {
        self.run(0, src, dst)
    }
}
