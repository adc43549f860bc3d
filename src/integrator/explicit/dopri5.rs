use super::fsal::Fsal;
use crate::integrator::implicit::NewtonOptions;
use crate::integrator::{Scheme, SchemeInfo, SchemeType, StepError, StepStats};
use crate::model::Model;
use crate::ode::OdeSystem;
use crate::state::State;

/// Nodes c₂ … c₇.
const C: [f64; 6] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
/// Rows a₂ … a₇ of the Butcher matrix (a₇ = b: first same as last).
const A: [&[f64]; 6] = [
    &[1.0 / 5.0],
    &[3.0 / 40.0, 9.0 / 40.0],
    &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
    &[19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
    &[9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
    &[35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// b − b̂ (the fifth-order weights minus the embedded fourth-order ones), over k₁ … k₇.
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

/// Dormand–Prince 5(4): seven stages, the last evaluated at the new point, so that it is the
/// first stage of the next step (first same as last: six evaluations per accepted step).
/// y₁ = y₀ + h·Σ bᵢkᵢ is of order 5; the embedded fourth-order solution gives the local error
/// estimate e = h·Σ (bᵢ − b̂ᵢ)kᵢ = O(h⁵), so the controller's order is k = 5 and the solution is
/// advanced with the more accurate formula (local extrapolation). Coefficients from Dormand &
/// Prince (J. Comput. Appl. Math. 6, 1980) as in Hairer's `dopri5.f` (Hairer, Nørsett & Wanner,
/// *Solving ODEs I*, §II.5, Table 5.2). Explicit: stable only for h·|λ| up to about 3.3.
///
/// As a fixed step (see [`crate::integrator::fixed_step`]) it takes the fifth-order step and
/// computes no estimate.
///
/// ```
/// use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
/// use stiff::integrator::IntegratorKind;
/// use stiff::driver::AdaptiveStepper;
/// use stiff::prelude::*;
/// // x'' = −x from x = 1 to t = 1 under error control: the error follows the tolerance.
/// let mut sys = ParticleSystem::<2>::new();
/// let p = sys.add_particle([1.0, 0.0], [0.0; 2], 1.0).unwrap();
/// let spring = AnchorSpring { particle: p, anchor: [0.0; 2], stiffness: 1.0 };
/// sys.add_force(Box::new(AnchorSprings::from_springs(vec![spring]))).unwrap();
/// let options = AdaptiveOptions::with_tolerances(1e-8, 1e-8);
/// let scheme = embedded_scheme::<2>(IntegratorKind::Dopri5, &options);
/// let mut stepper = AdaptiveStepper::new(scheme, options).unwrap();
/// let stats = stepper.run_until(&mut sys, 1.0, |_, _| {}).unwrap();
/// assert!((sys.positions()[0][0] - 1f64.cos()).abs() < 1e-7);
/// assert!(stats.accepted < 40);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Dopri5 {
    /// k₁ … k₇.
    k: [Vec<f64>; 7],
    stage: Vec<f64>,
    y0: Vec<f64>,
    fsal: Fsal,
}

impl Dopri5 {
    /// Attempts a step of `sys` from (t, y): writes the fifth-order result into `y` and, when
    /// asked for, the estimate e into `error`. Returns the number of evaluations of F (6, or 7 when the first
    /// stage could not be reused).
    pub fn attempt_ode<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        error: Option<&mut [f64]>,
    ) -> usize {
        let n = y.len();
        for b in self.k.iter_mut().chain([&mut self.stage, &mut self.y0]) {
            if b.len() != n {
                b.resize(n, 0.0);
            }
        }
        self.y0.copy_from_slice(y);
        let mut evals = 6;
        if !self.fsal.holds(t, y) {
            sys.rhs(t, y, &mut self.k[0]);
            evals += 1;
            self.fsal.set(t, y);
        }
        for (s, (row, c)) in A.iter().zip(C).enumerate() {
            for i in 0..n {
                let mut acc = 0.0;
                for (j, a) in row.iter().enumerate() {
                    acc += a * self.k[j][i];
                }
                self.stage[i] = self.y0[i] + h * acc;
            }
            sys.rhs(t + c * h, &self.stage, &mut self.k[s + 1]);
        }
        // The seventh stage's argument is y₁ itself.
        y.copy_from_slice(&self.stage);
        if let Some(error) = error {
            for (i, e) in error.iter_mut().enumerate() {
                let mut acc = 0.0;
                for (j, ej) in E.iter().enumerate() {
                    acc += ej * self.k[j][i];
                }
                *e = h * acc;
            }
        }
        self.fsal.stage(t + h, y);
        evals
    }

    /// The step just attempted ends at (t, y) (y possibly corrected, e.g. kinematic particles
    /// snapped onto their paths, which F does not depend on): its last stage becomes the next
    /// step's first.
    pub fn commit(&mut self, t: f64, y: &[f64]) {
        if self.fsal.commit(t, y) {
            self.k.swap(0, 6);
        }
    }

    /// F at the end of the last committed step.
    pub fn end_derivative(&self) -> Option<&[f64]> {
        self.fsal.valid().then_some(&self.k[0][..])
    }

    /// Forgets the first-same-as-last stage.
    pub fn forget(&mut self) {
        self.fsal.clear();
    }
}

impl SchemeType for Dopri5 {
    const INFO: SchemeInfo =
        SchemeInfo { estimate_order: Some(5), made_for_error_control: true, ..SchemeInfo::explicit("dopri5", 5, None) };
    fn with_options(_: NewtonOptions) -> Self {
        Self::default()
    }
}

impl<const D: usize> Scheme<D> for Dopri5 {
    fn info(&self) -> SchemeInfo {
        Self::INFO
    }
    fn attempt(
        &mut self,
        model: &mut Model<D>,
        state: &mut State<D>,
        h: f64,
        error: Option<&mut [f64]>,
        stats: &mut StepStats,
    ) -> Result<(), StepError> {
        let t = state.t;
        stats.force_evaluations += self.attempt_ode(model, t, state.y_mut(), h, error);
        Ok(())
    }
    fn accept(&mut self, state: &State<D>) {
        self.commit(state.t, state.y());
    }
    fn reset(&mut self) {
        self.forget();
    }
    fn end_derivative(&self) -> Option<&[f64]> {
        Dopri5::end_derivative(self)
    }
}
