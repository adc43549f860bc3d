//! stiff's error-controlled schemes beside diffsol's BDF, TR-BDF2 and ESDIRK34 on the benchmark
//! registry's damped scenes: for each scheme a tolerance sweep (rtol = atol from 1e-1 down by
//! √10), and the wall time to reach max position error 1e-3 m and 1e-5 m at T = 1 s
//! ([`time_to_error`]), against the suite's reference (DOP853 at 1e-12, checked at 1e-10 to 1e-8 m) or a
//! tighter one where that did not converge ([`reference`]).
//!
//! ```text
//! cargo run --release -p stiff-compare-diffsol [-- --case NAME ... --time-limit S --verbose]
//! ```
//! Both libraries run single-threaded (faer `Par::Seq`) with the exact sparse Jacobian (see
//! [`particle_ode`]); scene and problem construction are not timed.

mod auto_check;
mod cpu_clock;
mod particle_ode;
mod reference;
mod runs;
mod time_to_error;

use runs::{diffsol_run, stiff_run, DiffsolMethod, Run};
use stiff::bench::{find_case, BenchCase};
use stiff::integrator::IntegratorKind;
use time_to_error::{time_to_error, TimeToError};

/// Error levels of the comparison (m).
const TARGETS: [f64; 2] = [1e-3, 1e-5];

/// The scheme under test.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Scheme {
    Stiff(IntegratorKind),
    Diffsol(DiffsolMethod),
}

impl Scheme {
    fn label(self) -> String {
        match self {
            Self::Stiff(k) => format!("stiff {}", k.name()),
            Self::Diffsol(m) => format!("diffsol {}", m.name()),
        }
    }
}

struct Args {
    cases: Vec<String>,
    /// Only the schemes whose label contains one of these (all when empty).
    schemes: Vec<String>,
    time_limit: f64,
    verbose: bool,
    /// Run the `auto` check on the quick suite instead of the comparison.
    auto: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args { cases: Vec::new(), schemes: Vec::new(), time_limit: 10.0, verbose: false, auto: false };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--case" => args.cases.push(it.next().ok_or("--case needs a name")?),
            "--scheme" => args.schemes.push(it.next().ok_or("--scheme needs a name")?),
            "--time-limit" => {
                let v = it.next().ok_or("--time-limit needs seconds")?;
                args.time_limit = v.parse().map_err(|e| format!("--time-limit {v}: {e}"))?;
            }
            "--verbose" => args.verbose = true,
            "--auto" => args.auto = true,
            "--help" | "-h" => return Err(
                "usage: stiff-compare-diffsol [--auto] [--case NAME]... [--scheme LABEL-PART]... [--time-limit S] [--verbose]"
                    .into(),
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if args.cases.is_empty() && !args.auto {
        args.cases = ["cloth-16-damped", "cloth-32-damped", "chain-100-damped", "chain-100-k1e4", "oscillator-bank"]
            .map(String::from)
            .to_vec();
    }
    Ok(args)
}

/// rtol = atol values of the sweep: 1e-1, 10^-1.5, …, 1e-12 (the BDFs of both libraries need
/// rtol ≈ 1e-10 for 1e-5 m on the damped chain).
fn tolerances() -> Vec<f64> {
    (2..=24).map(|j| 10f64.powf(-0.5 * j as f64)).collect()
}

/// A level is measured only where the reference's estimated error is at most this fraction of it.
const REFERENCE_MARGIN: f64 = 0.1;

/// Sweeps the tolerance down until error `finest` is met or a run exceeds the time limit
/// (tighter tolerances would only be slower). A run that fails otherwise (Newton, step size)
/// does not stop the sweep: a tighter tolerance may succeed.
pub(crate) fn sweep(
    case: &BenchCase,
    scheme: Scheme,
    reference: &[[f64; 3]],
    finest: f64,
    limit: f64,
    verbose: bool,
) -> Vec<Run> {
    let mut runs = Vec::new();
    for tol in tolerances() {
        let run = match scheme {
            Scheme::Stiff(kind) => stiff_run(case, kind, tol, reference, limit),
            Scheme::Diffsol(m) => diffsol_run(case, m, tol, reference, limit),
        };
        if verbose {
            eprintln!("  {:<28} {}", scheme.label(), run.describe());
        }
        let stop = run.time > limit || run.error.is_some_and(|e| e <= finest);
        runs.push(run);
        if stop {
            break;
        }
    }
    runs
}

/// The `(time, error)` points of the runs that finished.
pub(crate) fn points(runs: &[Run]) -> Vec<(f64, f64)> {
    runs.iter().filter_map(|r| r.error.map(|e| (r.time, e))).collect()
}

fn cell(t: Option<TimeToError>) -> String {
    t.map_or_else(|| "—".to_string(), TimeToError::label)
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    faer::set_global_parallelism(faer::Par::Seq);
    if args.auto {
        if let Err(e) = auto_check::run(&args.cases, &args.schemes, args.time_limit, args.verbose) {
            eprintln!("{e}");
            std::process::exit(1);
        }
        return;
    }
    let schemes: Vec<Scheme> = [
        IntegratorKind::Dopri5,
        IntegratorKind::Dop853,
        IntegratorKind::BackwardEuler,
        IntegratorKind::Bdf2,
        IntegratorKind::ImplicitMidpoint,
        IntegratorKind::TrBdf2,
        IntegratorKind::Esdirk3,
        IntegratorKind::Vbdf,
        IntegratorKind::Ros34pw2,
        IntegratorKind::Rodas5p,
        IntegratorKind::Auto,
    ]
    .into_iter()
    .map(Scheme::Stiff)
    .chain([DiffsolMethod::Bdf, DiffsolMethod::TrBdf2, DiffsolMethod::Esdirk34].into_iter().map(Scheme::Diffsol))
    .filter(|s| args.schemes.is_empty() || args.schemes.iter().any(|w| s.label().contains(w.as_str())))
    .collect();
    println!("Time to reach max position error e at T = 1 s, read off a tolerance sweep rtol = atol = 10^(-k/2)");
    println!("(log-log interpolation on each scheme's work-precision front; \"≤\": met by the cheapest run of");
    println!(
        "the sweep; \"—\": not reached within the sweep or the time limit of {} s per run). Single-threaded.",
        args.time_limit
    );
    for name in &args.cases {
        let Some(case) = find_case(name) else {
            eprintln!("unknown case {name}");
            std::process::exit(2);
        };
        let r = match reference::reference(&case) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{name}: reference: {e}");
                std::process::exit(1);
            }
        };
        println!("\n{}: {}\n(reference: {})\n", case.name, case.description, r.what);
        println!("| scheme | e ≤ 1e-3 m | e ≤ 1e-5 m |");
        println!("|---|---:|---:|");
        // Levels the reference cannot resolve are not measured (the sweep stops at the finest
        // level it can).
        let measured: Vec<bool> = TARGETS.iter().map(|&t| r.error <= REFERENCE_MARGIN * t).collect();
        let Some(finest) = TARGETS.iter().zip(&measured).filter(|(_, &m)| m).map(|(&t, _)| t).reduce(f64::min) else {
            println!("(no error level above 10× the reference's error: nothing measured)");
            continue;
        };
        // Fastest per level: [stiff, diffsol, stiff's implicit schemes].
        let mut best: [[Option<(f64, String)>; 2]; 3] = Default::default();
        for &scheme in &schemes {
            if args.verbose {
                eprintln!("{} {}", case.name, scheme.label());
            }
            let runs = sweep(&case, scheme, &r.positions, finest, args.time_limit, args.verbose);
            let pts = points(&runs);
            let times: Vec<Option<TimeToError>> = TARGETS.iter().map(|&t| time_to_error(&pts, t)).collect();
            let cells: Vec<String> =
                times.iter().zip(&measured).map(|(&t, &m)| if m { cell(t) } else { "n/a".into() }).collect();
            println!("| {} | {} | {} |", scheme.label(), cells[0], cells[1]);
            let groups: &[usize] = match scheme {
                Scheme::Stiff(k) if k.is_implicit() => &[0, 2],
                Scheme::Stiff(_) => &[0],
                Scheme::Diffsol(_) => &[1],
            };
            for (level, t) in times.iter().enumerate().filter(|&(l, _)| measured[l]) {
                for &g in groups {
                    if let Some(t) = t {
                        if best[g][level].as_ref().is_none_or(|(b, _)| t.seconds() < *b) {
                            best[g][level] = Some((t.seconds(), scheme.label()));
                        }
                    }
                }
            }
        }
        let ratio = |stiff: usize, level: usize| match (&best[stiff][level], &best[1][level]) {
            _ if !measured[level] => "n/a".to_string(),
            (Some((ts, _)), Some((td, _))) => format!("{:.1}×", td / ts),
            (Some(_), None) => "diffsol: —".to_string(),
            (None, Some(_)) => "stiff: —".to_string(),
            (None, None) => "—".to_string(),
        };
        let who = |stiff: usize, level: usize| {
            let name = |b: &Option<(f64, String)>| b.as_ref().map_or("—".to_string(), |(_, n)| n.clone());
            format!("{} / {}", name(&best[1][level]), name(&best[stiff][level]))
        };
        println!("| **best diffsol / best stiff** | **{}** | **{}** |", ratio(0, 0), ratio(0, 1));
        println!("| (which) | {} | {} |", who(0, 0), who(0, 1));
        println!("| best diffsol / best implicit stiff | {} | {} |", ratio(2, 0), ratio(2, 1));
        println!("| (which) | {} | {} |", who(2, 0), who(2, 1));
        if measured.contains(&false) {
            println!(
                "\nn/a: the reference's estimated error ({:.1e} m) exceeds {REFERENCE_MARGIN} of the level.",
                r.error
            );
        }
    }
}
