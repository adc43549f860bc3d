//! Issue-14 benchmark: what one step of each explicit scheme costs, split into its parts, on
//! the damped 16×16, 32×32 and 64×64 cloth and the 100-particle chain.
//!
//! `cargo bench --bench step` prints one table (markdown) per scene. Every figure is the fastest
//! of 21 timed batches of at least 1 ms each (other processes only add time), the batches of all variants of a scene interleaved
//! so that a change of machine load moves them together; the state is reset between batches
//! (untimed) so every batch steps the same states.
//!
//! Columns (µs per step unless said otherwise):
//! - `force`: one bare force evaluation f(x, v, t) at the scene's state ([`Model::eval_forces`]);
//! - `evals`: force evaluations per step, counted by the model (not timed, not noisy), with
//!   energy tracking off and (`evals +ledger`) on;
//! - `scheme`: the scheme alone ([`Integrator::step`] on the model and state, no wrapper);
//! - `kinematic`: `scheme − evals·force`, the scheme's own vector updates;
//! - `step`: [`ParticleSystem::step`] with energy tracking off;
//! - `wrapper`: `step − scheme`: rollback copy, finiteness checks, bookkeeping;
//! - `+ledger`: [`ParticleSystem::step`] with energy tracking on, and `ledger` its excess over
//!   `step`;
//! - `step/force` and `+ledger/force`: the ratios the issue sets targets on (symplectic Euler:
//!   ≤ 1.2 and ≤ 1.4 on the 32×32 and 64×64 cloth).
//!
//! Below each table: a copy of the whole state and a finiteness scan of it, timed alone, for
//! scale.

use std::hint::black_box;
use std::time::Instant;

use stiff::force::{Drag, Force, Gravity, HookeanSpring, HookeanSprings, Parallelism};
use stiff::integrator::{Integrator, IntegratorKind};
use stiff::model::Model;
use stiff::scene::library::{hanging_cloth, stiff_chain, ChainOptions, ClothOptions};
use stiff::scene::ForceSpec;
use stiff::state::State;
use stiff::system::ParticleSystem;

/// Batches per figure (the fastest is reported).
const BATCHES: usize = 101;
/// Shortest timed batch in seconds.
const MIN_BATCH: f64 = 2e-4;

struct Scene {
    name: String,
    sys: ParticleSystem<3>,
    h: f64,
}

fn scenes() -> Vec<Scene> {
    let mut out = Vec::new();
    for n in [16, 32, 64] {
        let opts = ClothOptions::default().n(n).stiffness(1e4).damping(1.0);
        let (sys, run) = hanging_cloth(&opts).build::<3>().expect("standard scene builds");
        out.push(Scene { name: format!("cloth {n}×{n} (damped, drag)"), sys, h: run.dt / 10.0 });
    }
    let (sys, run) = stiff_chain(&ChainOptions::default()).build::<3>().expect("standard scene builds");
    out.push(Scene { name: "chain 100 (undamped)".into(), sys, h: run.dt / 10.0 });
    out
}

/// A timed quantity: `batch(reps)` runs it `reps` times and returns the time taken.
struct Probe<'a> {
    reps: usize,
    samples: Vec<f64>,
    batch: Box<dyn FnMut(usize) -> f64 + 'a>,
}

impl<'a> Probe<'a> {
    fn new(mut batch: impl FnMut(usize) -> f64 + 'a) -> Self {
        // Calibrate the repetitions so a batch lasts at least MIN_BATCH.
        let mut reps = 1;
        loop {
            let t = batch(reps);
            if t >= MIN_BATCH || reps > 1 << 24 {
                break;
            }
            reps = (reps * 2).max((reps as f64 * 1.2 * MIN_BATCH / t.max(1e-9)) as usize);
        }
        Self { reps, samples: Vec::new(), batch: Box::new(batch) }
    }

    fn sample(&mut self) {
        let t = (self.batch)(self.reps);
        self.samples.push(t / self.reps as f64);
    }

    /// The fastest batch: on a shared machine other processes only ever add time, so the
    /// minimum is the figure least moved by them.
    fn best_us(&self) -> f64 {
        1e6 * self.samples.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

fn timed(mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_secs_f64()
}

/// Steps `sys` from `start` `reps` times with the wrapper; returns the time.
fn wrapper_batch(
    sys: &mut ParticleSystem<3>,
    start: &State<3>,
    integ: &mut dyn Integrator<3>,
    h: f64,
    reps: usize,
) -> f64 {
    sys.state_mut().clone_from(start);
    integ.reset();
    // One untimed step: the ledger's start power and the scheme's caches are then warm.
    sys.step(integ, h).expect("stable step");
    timed(|| {
        for _ in 0..reps {
            sys.step(integ, h).expect("stable step");
        }
    })
}

fn scheme_batch(
    model: &mut Model<3>,
    state: &mut State<3>,
    start: &State<3>,
    integ: &mut dyn Integrator<3>,
    h: f64,
    reps: usize,
) -> f64 {
    state.clone_from(start);
    integ.reset();
    integ.step(model, state, h).expect("stable step");
    state.t += h;
    timed(|| {
        for _ in 0..reps {
            integ.step(model, state, h).expect("stable step");
            state.t += h;
        }
    })
}

fn main() {
    // `cargo bench --bench step -- [steps] [kernels] [parallel]` runs those parts (default all).
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let wants = |part: &str| args.is_empty() || args.iter().any(|a| a == part);
    if wants("steps") {
        steps();
    }
    if wants("kernels") {
        kernels();
    }
    if wants("parallel") {
        parallel();
    }
}

/// The step accounting tables.
fn steps() {
    println!("Step accounting: µs per step (fastest of {BATCHES} batches ≥ {} ms)\n", MIN_BATCH * 1e3);
    for scene in scenes() {
        let Scene { name, sys, h } = scene;
        let start = sys.state().clone();
        let (x, v) = (start.positions_flat().to_vec(), start.velocities_flat().to_vec());
        let kinds: Vec<_> = IntegratorKind::ALL.iter().copied().filter(|k| !k.is_implicit()).collect();

        // Force evaluation, with its own model copy so probes do not share borrows.
        let mut force_sys = rebuild(&name, &sys);
        let mut f = vec![0.0; x.len()];
        let mut force = Probe::new(|reps| {
            let model = force_sys.model_mut();
            timed(|| {
                for _ in 0..reps {
                    model.eval_forces(start.t, black_box(&x), black_box(&v), &mut f);
                }
            })
        });
        let mut copy_dst = start.clone();
        let mut copy = Probe::new(|reps| {
            timed(|| {
                for _ in 0..reps {
                    copy_dst.clone_from(black_box(&start));
                }
            })
        });
        let mut scan = Probe::new(|reps| {
            let y = start.y();
            let mut bad = 0usize;
            let t = timed(|| {
                for _ in 0..reps {
                    bad += black_box(y).iter().position(|c| !c.is_finite()).unwrap_or(0);
                }
            });
            black_box(bad);
            t
        });

        struct Row<'a> {
            kind: IntegratorKind,
            evals: (f64, f64),
            probes: [Probe<'a>; 3],
        }
        let mut rows: Vec<Row<'_>> = Vec::new();
        for &kind in &kinds {
            // Evaluations per step, counted over 10 steps with energy tracking on and off.
            let evals = count_evaluations(&name, &sys, kind, h);
            let mut s_scheme = rebuild(&name, &sys);
            let mut i_scheme = kind.build::<3>();
            let start_a = start.clone();
            let scheme = Probe::new(move |reps| {
                let (model, state) = s_scheme.parts_mut();
                scheme_batch(model, state, &start_a, i_scheme.as_mut(), h, reps)
            });
            let mut s_off = rebuild(&name, &sys);
            s_off.set_energy_tracking(false);
            let mut i_off = kind.build::<3>();
            let start_b = start.clone();
            let off = Probe::new(move |reps| wrapper_batch(&mut s_off, &start_b, i_off.as_mut(), h, reps));
            let mut s_on = rebuild(&name, &sys);
            s_on.set_energy_tracking(true);
            let mut i_on = kind.build::<3>();
            let start_c = start.clone();
            let on = Probe::new(move |reps| wrapper_batch(&mut s_on, &start_c, i_on.as_mut(), h, reps));
            rows.push(Row { kind, evals, probes: [scheme, off, on] });
        }
        for _ in 0..BATCHES {
            force.sample();
            copy.sample();
            scan.sample();
            for row in &mut rows {
                row.probes.iter_mut().for_each(Probe::sample);
            }
        }
        let fe = force.best_us();
        println!("### {name}: {} particles, h = {h:.1e} s, one force evaluation {fe:.2} µs\n", sys.len());
        println!("| scheme | evals | scheme | kinematic | step | wrapper | evals +ledger | +ledger | ledger | step/force | +ledger/force |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        for row in &rows {
            let [scheme, off, on] = row.probes.each_ref().map(Probe::best_us);
            println!(
                "| {} | {} | {scheme:.2} | {:.2} | {off:.2} | {:.2} | {} | {on:.2} | {:.2} | {:.2} | {:.2} |",
                row.kind,
                fmt_evals(row.evals.0),
                scheme - row.evals.0 * fe,
                off - scheme,
                fmt_evals(row.evals.1),
                on - off,
                off / fe,
                on / fe
            );
        }
        println!(
            "\nState copy {:.2} µs, finiteness scan {:.2} µs ({} doubles).\n",
            copy.best_us(),
            scan.best_us(),
            start.y().len()
        );
    }
}

fn fmt_evals(e: f64) -> String {
    if (e - e.round()).abs() < 1e-9 {
        format!("{}", e.round())
    } else {
        format!("{e:.2}")
    }
}

/// Force evaluations per step (energy tracking off, then on), counted by the model over 10
/// steady-state steps.
fn count_evaluations(name: &str, sys: &ParticleSystem<3>, kind: IntegratorKind, h: f64) -> (f64, f64) {
    let mut out = [0.0; 2];
    for (track, o) in [false, true].into_iter().zip(&mut out) {
        let mut s = rebuild(name, sys);
        s.set_energy_tracking(track);
        let mut integ = kind.build::<3>();
        s.step(integ.as_mut(), h).expect("stable step");
        s.step(integ.as_mut(), h).expect("stable step");
        let before = s.model().force_evaluations();
        for _ in 0..10 {
            s.step(integ.as_mut(), h).expect("stable step");
        }
        *o = (s.model().force_evaluations() - before) as f64 / 10.0;
    }
    (out[0], out[1])
}

/// A fresh copy of a scene (systems are not `Clone`: rebuilt from the library).
fn rebuild(name: &str, like: &ParticleSystem<3>) -> ParticleSystem<3> {
    let sys = if let Some(rest) = name.strip_prefix("cloth ") {
        let n: usize = rest.split('×').next().and_then(|s| s.parse().ok()).expect("cloth size in the name");
        let opts = ClothOptions::default().n(n).stiffness(1e4).damping(1.0);
        hanging_cloth(&opts).build::<3>().expect("standard scene builds").0
    } else {
        stiff_chain(&ChainOptions::default()).build::<3>().expect("standard scene builds").0
    };
    assert_eq!(sys.len(), like.len());
    sys
}

/// The cloth's particles (no force) and its spring set, for the kernel figures.
fn cloth_parts(n: usize) -> (ParticleSystem<3>, Vec<HookeanSpring>) {
    let opts = ClothOptions::default().n(n).stiffness(1e4).damping(1.0);
    let mut scene = hanging_cloth(&opts);
    let forces = std::mem::take(&mut scene.forces);
    let sys = scene.build::<3>().expect("standard scene builds").0;
    let x = sys.positions();
    let mut springs = Vec::new();
    for spec in forces {
        if let ForceSpec::Springs(set) = spec {
            for s in set.springs {
                let d: f64 = (0..3).map(|r| (x[s.i][r] - x[s.j][r]).powi(2)).sum::<f64>().sqrt();
                springs.push(HookeanSpring {
                    i: s.i,
                    j: s.j,
                    stiffness: s.stiffness,
                    rest_length: s.rest_length.unwrap_or(d),
                    damping: s.damping,
                });
            }
        }
    }
    (sys, springs)
}

/// A state moved off rest, so that springs are stretched and dampers work.
fn moved(sys: &ParticleSystem<3>) -> (Vec<f64>, Vec<f64>) {
    let x = sys.state().positions_flat().iter().enumerate().map(|(k, &c)| c + 1e-3 * ((k % 11) as f64 - 5.0)).collect();
    let v = (0..sys.state().positions_flat().len()).map(|k| 1e-2 * ((k % 7) as f64 - 3.0)).collect();
    (x, v)
}

/// The n×n cloth's springs alone, evaluated with `parallelism`.
/// With `threshold`, the set goes parallel from that many springs on (default: the crate's).
fn springs_only(n: usize, parallelism: Parallelism, threshold: Option<usize>) -> (ParticleSystem<3>, usize) {
    let (mut sys, springs) = cloth_parts(n);
    let count = springs.len();
    let mut set = HookeanSprings::from_springs(springs).with_parallelism(parallelism);
    if let Some(t) = threshold {
        set = set.with_parallel_threshold(t);
    }
    sys.add_force(Box::new(set)).expect("valid springs");
    (sys, count)
}

/// What a kernel probe evaluates.
#[derive(Clone, Copy)]
enum Kernel {
    Force,
    ForceAndLedger,
    ForceAndEnergy,
    ForceAndJacobian,
}

/// Per-element costs of the force kernels, on one core.
fn kernels() {
    println!("### Force kernels (one core; fastest of {BATCHES} batches)\n");
    println!("| kernel | elements | µs | ns per element |");
    println!("|---|---|---|---|");
    let kernels = [
        ("damped springs: force", Kernel::Force),
        ("damped springs: force + ledger power (fused)", Kernel::ForceAndLedger),
        ("damped springs: force, then potential energy", Kernel::ForceAndEnergy),
        ("damped springs: force, then K and D assembly", Kernel::ForceAndJacobian),
    ];
    let mut count = 0;
    let mut probes: Vec<Probe<'_>> = kernels
        .iter()
        .map(|&(_, kernel)| {
            let (mut sys, n_springs) = springs_only(64, Parallelism::Sequential, None);
            count = n_springs;
            let (x, v) = moved(&sys);
            let mut f = vec![0.0; x.len()];
            let nnz = sys.model_mut().pattern().nnz();
            let (mut k, mut d) = (vec![0.0; nnz], vec![0.0; nnz]);
            Probe::new(move |reps| {
                let m = sys.model_mut();
                timed(|| {
                    for _ in 0..reps {
                        match kernel {
                            Kernel::Force => m.eval_forces(0.0, black_box(&x), &v, &mut f),
                            Kernel::ForceAndLedger => {
                                black_box(m.eval_accelerations_and_power(0.0, black_box(&x), &v, &mut f).ok());
                            }
                            Kernel::ForceAndEnergy => {
                                m.eval_forces(0.0, black_box(&x), &v, &mut f);
                                black_box(m.potential_energy(0.0, &x, &v));
                            }
                            Kernel::ForceAndJacobian => {
                                m.eval_forces(0.0, black_box(&x), &v, &mut f);
                                m.assemble_jacobians(0.0, &x, &v, &mut k, Some(&mut d), false);
                            }
                        }
                    }
                })
            })
        })
        .collect();
    for _ in 0..BATCHES {
        probes.iter_mut().for_each(Probe::sample);
    }
    for ((name, _), p) in kernels.iter().zip(&probes) {
        let us = p.best_us();
        println!("| {name} (cloth 64×64) | {count} springs | {us:.1} | {:.2} |", 1e3 * us / count as f64);
    }
    // Per-particle forces on 4096 free particles.
    for (name, force) in [
        ("drag: force", Box::new(Drag::<3>::new(0.1)) as Box<dyn Force<3>>),
        ("gravity: force", Box::new(Gravity::earth()) as Box<dyn Force<3>>),
    ] {
        let mut sys = ParticleSystem::<3>::new();
        sys.add_particles((0..4096).map(|p| ([p as f64, 0.0, 0.0], [0.0, 0.1, 0.0], 1.0))).expect("valid particles");
        sys.add_force(force).expect("valid force");
        let (x, v) = moved(&sys);
        let mut f = vec![0.0; x.len()];
        let model = sys.model_mut();
        let mut p =
            Probe::new(|reps| timed(|| (0..reps).for_each(|_| model.eval_forces(0.0, black_box(&x), &v, &mut f))));
        (0..BATCHES).for_each(|_| p.sample());
        let us = p.best_us();
        println!("| {name} | 4096 particles | {us:.2} | {:.2} |", 1e3 * us / 4096.0);
    }
    println!();
}

/// Spring force evaluation on one thread and on rayon's pool, at cloth sizes that bracket the
/// threshold and at 128×128 (the target: ≥ 1.7× on 2 cores). The two results are
/// compared bitwise.
fn parallel() {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load: Vec<&str> = load.split(' ').take(3).collect();
    println!(
        "### Parallel spring force evaluation ({} rayon threads; load average {} at the start)\n",
        rayon::current_num_threads(),
        load.join(" ")
    );
    println!("| cloth | springs | sequential µs | rayon µs | speedup |");
    println!("|---|---|---|---|---|");
    for n in [16, 24, 32, 48, 64, 128] {
        let (mut seq, n_springs) = springs_only(n, Parallelism::Sequential, None);
        // Rayon even below the threshold, to show where it starts to pay.
        let (mut par, _) = springs_only(n, Parallelism::Rayon, Some(0));
        let (x, v) = moved(&seq);
        let (mut f0, mut f1) = (vec![0.0; x.len()], vec![1.0; x.len()]);
        let (m0, m1) = (seq.model_mut(), par.model_mut());
        let mut p0 =
            Probe::new(|reps| timed(|| (0..reps).for_each(|_| m0.eval_forces(0.0, black_box(&x), &v, &mut f0))));
        let mut p1 =
            Probe::new(|reps| timed(|| (0..reps).for_each(|_| m1.eval_forces(0.0, black_box(&x), &v, &mut f1))));
        for _ in 0..BATCHES {
            p0.sample();
            p1.sample();
        }
        let (s, r) = (p0.best_us(), p1.best_us());
        drop((p0, p1));
        assert!(f0 == f1, "parallel and sequential forces differ");
        println!("| {n}×{n} | {n_springs} | {s:.1} | {r:.1} | {:.2} |", s / r);
    }
    println!();
}
