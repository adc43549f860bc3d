//! The energy guard of linearized backward Euler (issue 10, item 4), measured.
//!
//! `cargo run --release --example energy_guard` prints, for every scene of the quick bench
//! suite and the cloths, run for 1 s (or the case's horizon when shorter) at
//! h = 0.1, 1/30 and 0.01: the largest ratio ΔB/S of the energy guard (rise of the balance
//! over the energy the step exchanged, [`StepEnergy`]) over the accepted steps of converged
//! backward Euler — the ratio the tolerance must stay above — and what linearized backward
//! Euler did under the guard (steps, halvings, failures, its largest accepted ratio and the
//! summed rise of its accepted steps). `-- cloth` runs only the cloths.

use std::time::Instant;

use stiff::bench::{suite_cases, Suite};
use stiff::integrator::implicit::{StepEnergy, ENERGY_GUARD_RTOL};
use stiff::integrator::{Scheme, SchemeInfo, StepError, StepStats};
use stiff::model::Model;
use stiff::prelude::*;
use stiff::state::State;

/// A scheme that measures the energy guard's terms on every accepted (sub-)step of `inner`.
struct Watched<S> {
    inner: S,
    pending: StepEnergy,
    steps: usize,
    max_ratio: f64,
    worst: StepEnergy,
    rise: f64,
    allowed: f64,
    /// ΔB/S of the attempts the guard refused (S recovered from the allowed rise).
    refused: Vec<f64>,
}

impl<S> Watched<S> {
    fn new(inner: S) -> Self {
        Self {
            inner,
            pending: StepEnergy::default(),
            steps: 0,
            max_ratio: f64::NEG_INFINITY,
            worst: StepEnergy::default(),
            rise: 0.0,
            allowed: 0.0,
            refused: Vec::new(),
        }
    }
}

impl<const D: usize, S: Scheme<D>> Scheme<D> for Watched<S> {
    fn info(&self) -> SchemeInfo {
        self.inner.info()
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
        self.pending = StepEnergy::start(model, t, state.positions_flat(), state.velocities_flat());
        let result = self.inner.attempt(model, state, h, error, stats);
        if let Err(StepError::EnergyRise { before, after, allowed, .. }) = &result {
            self.refused.push((after - before) * ENERGY_GUARD_RTOL / (allowed - before));
        }
        result?;
        self.pending.finish(model, h, t + h, state.positions_flat(), state.velocities_flat());
        Ok(())
    }
    fn accept(&mut self, state: &State<D>) {
        let e = self.pending;
        self.steps += 1;
        if e.exchange() > 0.0 && e.rise() / e.exchange() > self.max_ratio {
            self.max_ratio = e.rise() / e.exchange();
            self.worst = e;
        }
        self.rise += e.rise();
        self.allowed += e.allowed_rise();
        self.inner.accept(state);
    }
    fn reject(&mut self) {
        self.inner.reject();
    }
    fn reset(&mut self) {
        Scheme::<D>::reset(&mut self.inner);
    }
    fn halving(&self) -> Option<usize> {
        Scheme::<D>::halving(&self.inner)
    }
    fn save_history(&mut self) {
        Scheme::<D>::save_history(&mut self.inner);
    }
    fn restore_history(&mut self) {
        Scheme::<D>::restore_history(&mut self.inner);
    }
}

/// What one run did.
struct Outcome {
    watched_steps: usize,
    max_ratio: f64,
    worst: StepEnergy,
    rise: f64,
    allowed: f64,
    stats: StepStats,
    failure: Option<String>,
    wall: f64,
    refused: Vec<f64>,
}

fn run<S: Scheme<3>>(sys: &mut ParticleSystem<3>, scheme: S, h: f64, t_end: f64) -> Outcome {
    let mut w = Watched::new(scheme);
    let mut stats = StepStats::default();
    let mut failure = None;
    let start = Instant::now();
    let steps = (t_end / h).round() as usize;
    for s in 0..steps {
        match sys.step(&mut w, h) {
            Ok(st) => stats.accumulate(&st),
            Err(e) => {
                failure = Some(format!("step {s} (t = {:.4}): {e}", sys.time()));
                break;
            }
        }
    }
    Outcome {
        watched_steps: w.steps,
        max_ratio: w.max_ratio,
        worst: w.worst,
        rise: w.rise,
        allowed: w.allowed,
        stats,
        failure,
        wall: start.elapsed().as_secs_f64(),
        refused: {
            let mut r = w.refused;
            r.sort_by(f64::total_cmp);
            r
        },
    }
}

fn report(name: &str, h_name: &str, be: Option<&Outcome>, lbe: &Outcome) {
    let be = be.map_or("".to_string(), |b| {
        format!(
            "BE max ΔB/S {:+.2e} (ΔB {:.2e} J, S {:.2e} J; Σ rise {:+.2e} J){}",
            b.max_ratio,
            b.worst.rise(),
            b.worst.exchange(),
            b.rise,
            b.failure.as_ref().map_or(String::new(), |_| " (BE failed)".to_string())
        )
    });
    println!(
        "{name:24} h = {h_name:5} {be:28} | LBE {:4} steps {:4} sub-steps {:3} halvings, max ΔB/S {:+.2e}, \
         Σ rise {:+.3e} J (allowed {:.3e} J), {} refused by the guard{} {:.3} s{}",
        lbe.stats.steps,
        lbe.watched_steps,
        lbe.stats.step_halvings,
        lbe.max_ratio,
        lbe.rise,
        lbe.allowed,
        lbe.refused.len(),
        match lbe.refused.as_slice() {
            [] => String::new(),
            r => format!(" (ΔB/S {:.2} / {:.2} / {:.2}: min / median / max)", r[0], r[r.len() / 2], r[r.len() - 1]),
        },
        lbe.wall,
        lbe.failure.as_ref().map_or(String::new(), |f| format!(", FAILED {f}")),
    );
}

/// Builds a scene.
type Build = fn() -> ParticleSystem<3>;

fn cloths() -> Vec<(&'static str, Build)> {
    vec![
        ("cloth 32x32 k=1e4 undamp", || {
            let opts = stiff::scene::library::ClothOptions::default().n(32).stiffness(1e4).bend_stiffness(Some(1e2));
            stiff::scene::library::hanging_cloth(&opts).build::<3>().expect("cloth").0
        }),
        ("cloth 16x16 k=1e12", || Cloth::new(16).stiffness(1e12).bend_stiffness(1e10).build().expect("cloth")),
    ]
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_default();
    let only_cloth = mode == "cloth";
    // `-- tight`: backward Euler converged far below the default tolerances, whose rise is then
    // only its non-convex part (the Newton residual's work v₁ᵀg gone).
    let be_options = if mode == "tight" {
        NewtonOptions::default().residual_rtol(1e-13).max_iterations(100)
    } else {
        NewtonOptions::default()
    };
    println!("energy guard: tolerance ENERGY_GUARD_RTOL = {ENERGY_GUARD_RTOL} of the exchanged energy S");
    let steps = [(0.1, "0.1"), (1.0 / 30.0, "1/30"), (0.01, "0.01")];
    for (name, build) in cloths() {
        for (h, h_name) in steps {
            let be = run(&mut build(), BackwardEuler::new(be_options), h, 1.0);
            let lbe = run(&mut build(), LinearizedBackwardEuler::default(), h, 1.0);
            report(name, h_name, Some(&be), &lbe);
        }
        let off = NewtonOptions::default().adaptive_halving(false);
        let lbe = run(&mut build(), LinearizedBackwardEuler::new(off), 1.0 / 30.0, 1.0);
        report(&format!("{name} no halving"), "1/30", None, &lbe);
    }
    if only_cloth {
        return;
    }
    for case in suite_cases(Suite::Quick) {
        if case.scene.build().is_err() {
            continue;
        }
        let build = || case.scene.build().expect("built once");
        let t_end = case.horizon.min(1.0);
        for (h, h_name) in steps {
            let be = run(&mut build(), BackwardEuler::new(be_options), h, t_end);
            let lbe = run(&mut build(), LinearizedBackwardEuler::default(), h, t_end);
            report(&case.name, h_name, Some(&be), &lbe);
        }
    }
}
