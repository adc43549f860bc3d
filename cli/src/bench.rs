//! `stiff bench` and `stiff stability`: the CLI glue around `stiff::bench`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use stiff::analysis::{SpectralBound, StabilityModel};
use stiff::bench::{self, BenchError, CaseTag, Progress, StabilityOptions, StableStep, Suite, SuiteOptions};
use stiff::integrator::IntegratorKind;
use stiff::scene::SceneFile;

use crate::error::CliError;
use crate::run::{integrator_parser, positive};

/// Output format of `stiff bench`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A readable table.
    Table,
    /// Every number as JSON.
    Json,
    /// One CSV row per measured point.
    Csv,
}

/// `--suite`: the command-line face of [`Suite`] (the library does not depend on clap).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SuiteArg {
    /// A subset that finishes in under two minutes on two cores (release build).
    Quick,
    /// Every case, with wall-time caps per run and per case (≤ 20 minutes on two cores).
    Full,
}

impl From<SuiteArg> for Suite {
    fn from(s: SuiteArg) -> Self {
        match s {
            SuiteArg::Quick => Suite::Quick,
            SuiteArg::Full => Suite::Full,
        }
    }
}

/// Arguments of `stiff bench`.
#[derive(Clone, Debug, clap::Args)]
pub struct BenchArgs {
    /// Which suite to run.
    #[arg(long, value_enum, default_value_t = SuiteArg::Quick)]
    pub suite: SuiteArg,
    /// Run only this case (see --list).
    #[arg(long)]
    pub case: Option<String>,
    /// Run only this integrator (repeatable).
    #[arg(long, value_name = "NAME", value_parser = integrator_parser())]
    pub integrator: Vec<IntegratorKind>,
    /// Output directory for results, plots and the reference cache.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// What to print on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// List the cases and exit.
    #[arg(long)]
    pub list: bool,
    /// Do not read or write the reference cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Read-only directory of shipped references, searched before the cache (repeatable;
    /// default: the repository's `data/bench-references/`, when it exists).
    #[arg(long = "references", value_name = "DIR")]
    pub references: Vec<PathBuf>,
    /// Compute (or read) only the references of the selected cases, write new ones to the
    /// cache under --out, print a line per case and exit: how the shipped references are
    /// regenerated (`--suite full --references-only --no-shipped`, then copy
    /// `OUT/cache/ref-*.json` to `data/bench-references/`).
    #[arg(long)]
    pub references_only: bool,
    /// Do not read the shipped references (the cache is still used).
    #[arg(long)]
    pub no_shipped: bool,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Threads for the parallel phases (stability searches, references, energy series);
    /// default: one per core. Timed runs always go one at a time.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub jobs: usize,
    /// Also copy the README's files (the table and two plots) into this directory.
    #[arg(long, value_name = "DIR")]
    pub docs: Option<PathBuf>,
    /// When stderr is not a terminal: a progress line at most every S seconds while a phase
    /// runs (besides its start and end lines; 0: after every run).
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = non_negative)]
    pub progress_every: f64,
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v >= 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("expected a number of seconds >= 0, got '{s}'")),
    }
}

impl Default for BenchArgs {
    fn default() -> Self {
        Self {
            suite: SuiteArg::Quick,
            case: None,
            integrator: Vec::new(),
            out: PathBuf::from("bench-out"),
            format: Format::Table,
            list: false,
            no_cache: false,
            references: Vec::new(),
            references_only: false,
            no_shipped: false,
            quiet: false,
            jobs: 0,
            docs: None,
            progress_every: 10.0,
        }
    }
}

/// Progress on stderr: a bar per phase on a terminal, plain lines otherwise (one when a phase
/// of a case starts, one when it ends, with its time and capped runs, and while it runs one at
/// most every `every` seconds with the runs done so far, after a run finishes or, when none
/// has for `every` seconds, from a heartbeat, so a log shows a long phase moving).
struct Bar {
    bar: Mutex<Option<ProgressBar>>,
    plain: Mutex<PlainPhase>,
    quiet: bool,
    terminal: bool,
    every: f64,
    start: Instant,
}

/// The phase running, for the plain lines.
struct PlainPhase {
    label: String,
    total: usize,
    done: usize,
    last_line: Instant,
}

impl Bar {
    fn new(quiet: bool, every: f64) -> Self {
        let plain = PlainPhase { label: String::new(), total: 0, done: 0, last_line: Instant::now() };
        Self {
            bar: Mutex::new(None),
            plain: Mutex::new(plain),
            quiet,
            terminal: std::io::stderr().is_terminal(),
            every,
            start: Instant::now(),
        }
    }

    /// Called about once a second while the suite runs: in plain mode, a line when a phase has
    /// printed nothing for `every` seconds (its runs may each take minutes).
    fn heartbeat(&self) {
        if self.quiet || self.terminal || self.every <= 0.0 {
            return;
        }
        let mut plain = self.plain.lock().expect("not poisoned");
        if plain.done < plain.total && plain.last_line.elapsed().as_secs_f64() >= self.every {
            plain.last_line = Instant::now();
            eprintln!(
                "{:>7.1}s    {}: {}/{} runs, still running",
                self.start.elapsed().as_secs_f64(),
                plain.label,
                plain.done,
                plain.total
            );
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.bar.lock().expect("not poisoned").take() {
            bar.finish();
        }
    }
}

fn label(case: Option<CaseTag<'_>>, name: &str) -> String {
    match case {
        Some(c) => format!("[{}/{}] {} · {name}", c.index + 1, c.count, c.name),
        None => name.to_string(),
    }
}

impl Progress for Bar {
    fn phase(&self, case: Option<CaseTag<'_>>, name: &str, total: usize) {
        if self.quiet {
            return;
        }
        let text = label(case, name);
        let mut guard = self.bar.lock().expect("not poisoned");
        if let Some(old) = guard.take() {
            old.finish();
        }
        if !self.terminal {
            eprintln!("{:>7.1}s  {text} ({total} runs)", self.start.elapsed().as_secs_f64());
            let mut plain = self.plain.lock().expect("not poisoned");
            *plain = PlainPhase { label: text, total, done: 0, last_line: Instant::now() };
            return;
        }
        let bar = ProgressBar::new(total as u64);
        let style = ProgressStyle::with_template("{prefix:<44} [{bar:24}] {pos}/{len} {elapsed:>4} {wide_msg}")
            .expect("valid template")
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(text);
        *guard = Some(bar);
    }

    fn tick(&self, what: &str) {
        if self.quiet {
            return;
        }
        if !self.terminal {
            let mut plain = self.plain.lock().expect("not poisoned");
            plain.done += 1;
            // The last run's line would repeat the phase's end line.
            if plain.done < plain.total && plain.last_line.elapsed().as_secs_f64() >= self.every {
                plain.last_line = Instant::now();
                eprintln!(
                    "{:>7.1}s    {}: {}/{} runs ({what} done)",
                    self.start.elapsed().as_secs_f64(),
                    plain.label,
                    plain.done,
                    plain.total
                );
            }
            return;
        }
        if let Some(bar) = self.bar.lock().expect("not poisoned").as_ref() {
            bar.set_message(what.to_string());
            bar.inc(1);
        }
    }

    fn phase_done(&self, elapsed: f64, capped: usize) {
        if self.quiet || self.terminal {
            return;
        }
        let capped = if capped > 0 { format!(", {capped} capped") } else { String::new() };
        eprintln!("{:>7.1}s    done in {elapsed:.1} s{capped}", self.start.elapsed().as_secs_f64());
    }
}

fn list() -> String {
    let mut out = String::new();
    for c in bench::all_cases() {
        out += &format!(
            "{:<22} {:<5} T = {:<4} h0 = {:<6} {}\n",
            c.name,
            if c.quick { "quick" } else { "full" },
            c.horizon,
            c.default_h,
            c.description
        );
    }
    out
}

/// Runs `stiff bench`.
pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    if args.list {
        print!("{}", list());
        return Ok(());
    }
    let mut opts = SuiteOptions::new(args.suite.into());
    opts.case = args.case.clone();
    opts.integrators = (!args.integrator.is_empty()).then(|| args.integrator.clone());
    opts.out_dir = args.out.clone();
    opts.use_cache = !args.no_cache;
    opts.jobs = args.jobs;
    if !args.no_shipped {
        opts.shipped_references =
            if args.references.is_empty() { default_shipped().into_iter().collect() } else { args.references.clone() };
    }
    let bar = Bar::new(args.quiet, args.progress_every);
    if args.references_only {
        // Every reference, however long it takes: the budget's share is for a timed suite.
        opts.time_budget = f64::INFINITY;
        let references = with_heartbeat(&bar, || bench::runner::run_references(&opts, &bar))?;
        bar.finish();
        print!("{}", references_table(&references));
        return Ok(());
    }
    let report = with_heartbeat(&bar, || bench::run_suite(&opts, &bar))?;
    bar.finish();
    let mut files = bench::output::write_all(&report, &opts.out_dir)?;
    files.extend(crate::plots::write_plots(&report, &opts.out_dir)?);
    match args.format {
        Format::Table => print!("{}", bench::table::render(&report)),
        Format::Json => println!("{}", serde_json::to_string_pretty(&report).expect("plain data serializes")),
        Format::Csv => print!("{}", bench::csv::render(&report)),
    }
    eprintln!("wrote {} files to {}", files.len(), opts.out_dir.display());
    if let Some(docs) = &args.docs {
        copy_docs(&opts.out_dir, docs)?;
    }
    Ok(())
}

/// Runs `work` while a thread beats `bar`'s heartbeat every 250 ms (plain progress lines show
/// a long phase moving even when no run finishes).
fn with_heartbeat<R: Send>(bar: &Bar, work: impl FnOnce() -> R + Send) -> R {
    let running = std::sync::atomic::AtomicBool::new(true);
    std::thread::scope(|s| {
        s.spawn(|| {
            while running.load(std::sync::atomic::Ordering::Relaxed) {
                std::thread::sleep(std::time::Duration::from_millis(250));
                bar.heartbeat();
            }
        });
        let result = work();
        running.store(false, std::sync::atomic::Ordering::Relaxed);
        result
    })
}

/// The repository's shipped references, `data/bench-references/` beside this package's
/// `cli/` (the path is fixed at build time: an installed binary finds it while its source
/// checkout exists, and runs without it otherwise).
fn default_shipped() -> Option<PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("data").join("bench-references");
    dir.is_dir().then_some(dir)
}

/// One line per case of `--references-only`: kind, steps, error estimate, converged, where from.
fn references_table(references: &[(String, bench::reference::ReferenceSolution)]) -> String {
    let mut out = format!(
        "{:<22} {:<12} {:>10} {:>10} {:>9} {:>9}  {}\n",
        "case", "kind", "steps", "estimate", "converged", "time (s)", "from"
    );
    for (name, r) in references {
        let from = match (r.kind, r.from_cache, r.capped) {
            (bench::ReferenceKind::Exact, _, _) => "closed form",
            (_, _, true) => "capped",
            (_, true, _) => "stored",
            _ => "computed",
        };
        out += &format!(
            "{:<22} {:<12} {:>10} {:>10} {:>9} {:>9.1}  {}\n",
            name,
            format!("{:?}", r.kind),
            r.steps.map_or("-".into(), |s| s.to_string()),
            r.error_estimate.map_or("-".into(), |e| format!("{e:.1e}")),
            r.converged,
            r.compute_time,
            from
        );
    }
    out
}

/// The README's files: the table and the work-precision and stiffness-sweep plots.
const DOC_FILES: [(&str, &str); 3] = [
    ("results.txt", "bench-quick.txt"),
    ("work_precision_cloth-16-damped.svg", "work_precision_cloth.svg"),
    ("stable_step_vs_stiffness_chain.svg", "stable_step_vs_stiffness_chain.svg"),
];

fn copy_docs(out: &std::path::Path, docs: &std::path::Path) -> Result<(), CliError> {
    std::fs::create_dir_all(docs).map_err(|e| CliError::Write { file: docs.to_path_buf(), source: e })?;
    for (from, to) in DOC_FILES {
        let (src, dst) = (out.join(from), docs.join(to));
        if src.exists() {
            std::fs::copy(&src, &dst).map_err(|e| CliError::Write { file: dst.clone(), source: e })?;
            eprintln!("copied {} to {}", src.display(), dst.display());
        }
    }
    Ok(())
}

/// Arguments of `stiff stability`.
#[derive(Clone, Debug, clap::Args)]
pub struct StabilityArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Integrator to test (repeatable; default: every registered one).
    #[arg(long, value_name = "NAME", value_parser = integrator_parser())]
    pub integrator: Vec<IntegratorKind>,
    /// Horizon T in s (default: the scene's run.t_end).
    #[arg(long = "t-end", value_name = "T", value_parser = positive)]
    pub t_end: Option<f64>,
    /// Largest step tried in s (default: 0.1, at most T).
    #[arg(long = "h-max", value_name = "H", value_parser = positive)]
    pub h_max: Option<f64>,
    /// γ of the stability criterion: allowed energy rise in units of the energy scale S.
    #[arg(long, default_value_t = 1.0, value_parser = positive)]
    pub growth: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn stability_in<const D: usize>(
    scene: &SceneFile,
    kinds: &[IntegratorKind],
    t_end: f64,
    h_max: f64,
    opts: &StabilityOptions,
) -> Result<(Vec<bench::StabilityResult>, SpectralBound), BenchError> {
    let build =
        || scene.build::<D>().map(|(sys, _)| sys).map_err(|source| BenchError::Scene { case: "scene".into(), source });
    let bound = SpectralBound::estimate(&mut build()?, 100);
    let results = kinds
        .iter()
        .map(|&k| bench::largest_stable_step::<D>(&build, k, t_end, h_max, opts))
        .collect::<Result<_, _>>()?;
    Ok((results, bound))
}

/// Runs `stiff stability SCENE.json`.
pub fn stability(args: &StabilityArgs) -> Result<(), CliError> {
    let file = &args.scene;
    let scene = SceneFile::from_path(file).map_err(|source| CliError::Scene { file: file.clone(), source })?;
    let kinds = if args.integrator.is_empty() { IntegratorKind::ALL.to_vec() } else { args.integrator.clone() };
    let t_end = args.t_end.unwrap_or(scene.run.t_end);
    let h_max = args.h_max.unwrap_or(0.1).min(t_end);
    let opts = StabilityOptions::default().growth_factor(args.growth);
    let (results, bound) = match scene.dimension {
        2 => stability_in::<2>(&scene, &kinds, t_end, h_max, &opts)?,
        _ => stability_in::<3>(&scene, &kinds, t_end, h_max, &opts)?,
    };
    if args.json {
        let rows: Vec<_> =
            kinds.iter().zip(&results).map(|(k, r)| serde_json::json!({"integrator": k.name(), "result": r})).collect();
        let doc = serde_json::json!({"scene": file, "t_end": t_end, "h_max": h_max, "omega_max": bound.omega_max,
            "damping_rate": bound.damping_rate, "integrators": rows});
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!("{}: largest stable step over [0, {t_end}] s, h tried from {h_max} s down", file.display());
    println!(
        "stable = every step succeeds and (K+U) - W never exceeds its start by more than {} x S, S = K(0) + sum_f |U_f(x0)| + uniform-field work over the scene size",
        args.growth
    );
    println!(
        "linearization at t = 0: omega_max ~ {:.4e} rad/s, damping rate ~ {:.4e} 1/s (power iteration)",
        bound.omega_max, bound.damping_rate
    );
    println!(
        "{:<26} {:>12} {:>12} {:>8}  first failure above the limit",
        "integrator", "h_stable", "θ*/ω_max", "trials"
    );
    for (k, r) in kinds.iter().zip(&results) {
        let linear = StabilityModel::for_kind(*k).map_or("-".to_string(), |m| match m.imaginary_axis_limit() {
            Some(theta) if theta > 0.0 && bound.omega_max > 0.0 => format!("{:.3e}", theta / bound.omega_max),
            Some(_) => "none".into(),
            None => "∞".into(),
        });
        let why = match r.limit {
            StableStep::AtLeast { .. } => String::new(),
            _ => r
                .trials
                .iter()
                .find(|t| !t.outcome.is_stable())
                .map(|t| format!("h = {:.3e}: {}", t.h, t.outcome))
                .unwrap_or_default(),
        };
        println!("{:<26} {:>12} {:>12} {:>8}  {}", k.name(), r.limit.display(), linear, r.trials.len(), why);
    }
    Ok(())
}
