//! One timed run of a scheme at one tolerance, for each library.

use diffsol::{FaerSparseLU, FaerSparseMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use stiff::bench::error_metric::position_error;
use stiff::bench::BenchCase;
use stiff::driver::AdaptiveStepper;
use stiff::force::DampingJacobian;
use stiff::integrator::adaptive::{embedded_scheme, reached, AdaptiveOptions};
use stiff::integrator::IntegratorKind;

use crate::cpu_clock::CpuClock;
use crate::particle_ode::{exact_jacobian_system, system_with_damping, ParticleOde};

/// Steps between two reads of the thread CPU clock against the time limit, for both
/// libraries: a read is a system call (≈ 0.5 µs, 2–3 % of a 25 µs implicit step).
const LIMIT_CHECK_STEPS: usize = 64;

/// diffsol's stiff solvers compared.
#[derive(Clone, Copy, Debug)]
pub enum DiffsolMethod {
    /// Variable-order BDF (NDF, 1–5).
    Bdf,
    /// TR-BDF2 with its embedded estimate.
    TrBdf2,
    /// ESDIRK3(4) (Kennedy & Carpenter).
    Esdirk34,
}

impl DiffsolMethod {
    pub fn name(self) -> &'static str {
        match self {
            Self::Bdf => "bdf",
            Self::TrBdf2 => "tr-bdf2",
            Self::Esdirk34 => "esdirk34",
        }
    }
}

/// What a run gave.
pub struct Run {
    pub tol: f64,
    /// Thread CPU time (s): the fastest of the timed repeats.
    pub time: f64,
    /// Max position error at T (m); `None` when the run failed.
    pub error: Option<f64>,
    pub steps: usize,
    /// Scheme switches (`auto`; 0 for the others).
    pub switches: usize,
    pub note: String,
}

impl Run {
    pub fn describe(&self) -> String {
        match self.error {
            Some(e) => {
                format!("tol {:.1e}: err {e:.3e}, {:.4} s, {} steps {}", self.tol, self.time, self.steps, self.note)
            }
            None => format!("tol {:.1e}: failed after {:.3} s: {}", self.tol, self.time, self.note),
        }
    }
}

/// The end positions, the steps, the scheme switches and a note of a finished run, or why it
/// failed.
type Outcome = Result<(Vec<[f64; 3]>, usize, usize, String), String>;

/// Repeats a run while they total under 1 s (at most 5) and keeps the fastest: the least
/// disturbed by other work on the (shared) machine.
fn timed(mut once: impl FnMut() -> (f64, Outcome)) -> (f64, Outcome) {
    let mut times = Vec::new();
    let mut last;
    loop {
        let (t, r) = once();
        times.push(t);
        let failed = r.is_err();
        last = r;
        if failed || times.len() >= 5 || times.iter().sum::<f64>() > 1.0 {
            break;
        }
    }
    (times.iter().copied().fold(f64::INFINITY, f64::min), last)
}

fn finish(case: &BenchCase, tol: f64, reference: &[[f64; 3]], (time, r): (f64, Outcome)) -> Run {
    let free: Vec<bool> = {
        let sys = case.scene.build().expect("registry scenes build");
        sys.model().kinds().iter().map(|k| k.is_free()).collect()
    };
    match r {
        Ok((x, steps, switches, note)) => {
            let e = position_error(&x, reference, &free);
            Run { tol, time, error: Some(e.max), steps, switches, note }
        }
        Err(note) => Run { tol, time, error: None, steps: 0, switches: 0, note },
    }
}

/// stiff's error-controlled `kind` at rtol = atol = `tol`.
pub fn stiff_run(case: &BenchCase, kind: IntegratorKind, tol: f64, reference: &[[f64; 3]], limit: f64) -> Run {
    let outcome = timed(|| {
        // STIFF_COMPARE_DAMPING=symmetric runs stiff with `DampingJacobian::Symmetric` springs
        // (Cholesky, inexact Newton) instead of the default, to measure what GMRES costs.
        let mut sys = match std::env::var("STIFF_COMPARE_DAMPING").as_deref() {
            Ok("symmetric") => system_with_damping(&case.scene, DampingJacobian::Symmetric),
            _ => case.scene.build(),
        }
        .expect("registry scenes build");
        sys.set_energy_tracking(false);
        let o = AdaptiveOptions::with_tolerances(tol, tol);
        let mut s = match AdaptiveStepper::new(embedded_scheme::<3>(kind, &o), o) {
            Ok(s) => s,
            Err(e) => return (0.0, Err(e.to_string())),
        };
        let start = CpuClock::now();
        let mut steps = 0usize;
        while !reached(sys.time(), case.horizon) {
            if let Err(e) = s.step(&mut sys, case.horizon) {
                return (start.elapsed(), Err(e.to_string()));
            }
            steps += 1;
            if steps % LIMIT_CHECK_STEPS == 0 && start.elapsed() > limit {
                return (start.elapsed(), Err(format!("over {limit} s at t = {}", sys.time())));
            }
        }
        let time = start.elapsed();
        let st = s.stats();
        let note = format!(
            "({} rejected, {} Newton failures, {} factorizations, {} f-evals, {} Newton iterations, {} predicted; \
             assembly {:.3} s, factorization {:.3} s, solves {:.3} s)",
            st.rejected,
            st.newton_failures,
            st.factorizations(),
            st.force_evaluations(),
            st.work.newton_iterations,
            st.work.predicted_convergences,
            st.work.time_assembly.as_secs_f64(),
            st.work.time_factorization.as_secs_f64(),
            st.work.time_solve.as_secs_f64()
        );
        (time, Ok((sys.positions().to_vec(), st.accepted, st.work.scheme_switches, note)))
    });
    finish(case, tol, reference, outcome)
}

/// diffsol's `method` at rtol = atol = `tol`, sparse LU (faer) on the exact sparse Jacobian.
pub fn diffsol_run(case: &BenchCase, method: DiffsolMethod, tol: f64, reference: &[[f64; 3]], limit: f64) -> Run {
    let outcome = timed(|| {
        let mut sys = exact_jacobian_system(&case.scene).expect("registry scenes build");
        sys.set_energy_tracking(false);
        let eqn = ParticleOde::new(sys);
        let mut problem =
            match OdeBuilder::<FaerSparseMat<f64>>::new().rtol(tol).atol([tol]).t0(eqn.t0()).build_from_eqn(eqn) {
                Ok(p) => p,
                Err(e) => return (0.0, Err(e.to_string())),
            };
        problem.ode_options.max_number_timesteps = 10_000_000;
        let start = CpuClock::now();
        let result = match method {
            DiffsolMethod::Bdf => problem
                .bdf::<FaerSparseLU<f64>>()
                .map_err(|e| e.to_string())
                .and_then(|s| drive(s, case.horizon, start, limit)),
            DiffsolMethod::TrBdf2 => problem
                .tr_bdf2::<FaerSparseLU<f64>>()
                .map_err(|e| e.to_string())
                .and_then(|s| drive(s, case.horizon, start, limit)),
            DiffsolMethod::Esdirk34 => problem
                .esdirk34::<FaerSparseLU<f64>>()
                .map_err(|e| e.to_string())
                .and_then(|s| drive(s, case.horizon, start, limit)),
        };
        let time = start.elapsed();
        let ev = *problem.eqn.evaluations.borrow();
        (
            time,
            result.map(|(y, steps, note)| {
                (
                    problem.eqn.positions(&y),
                    steps,
                    0,
                    format!("{note}, {} f-evals, {} Jacobians, {} J·v)", ev.rhs, ev.jacobians, ev.jac_muls),
                )
            }),
        )
    });
    finish(case, tol, reference, outcome)
}

/// Steps `s` to T; returns the final state, the steps and a note.
fn drive<'a, S>(mut s: S, t_end: f64, start: CpuClock, limit: f64) -> Result<(Vec<f64>, usize, String), String>
where
    S: OdeSolverMethod<'a, ParticleOde>,
{
    s.set_stop_time(t_end).map_err(|e| e.to_string())?;
    let mut steps = 0usize;
    loop {
        match s.step().map_err(|e| e.to_string())? {
            OdeSolverStopReason::TstopReached => break,
            _ => {
                steps += 1;
                if steps % LIMIT_CHECK_STEPS == 0 && start.elapsed() > limit {
                    return Err(format!("over {limit} s at t = {}", s.state().t));
                }
            }
        }
    }
    let st = s.get_statistics();
    let note = format!(
        "({} rejected, {} Newton failures, {} LU setups",
        st.number_of_error_test_failures, st.number_of_nonlinear_solver_fails, st.number_of_linear_solver_setups
    );
    Ok((s.state().y.clone_as_vec(), st.number_of_steps, note))
}
