//! Property: any mutation of a real scene file — truncated, bytes spliced in, non-ASCII
//! characters, numbers changed to extremes, keys duplicated, values nested deeply, ranges
//! deleted or repeated, the integrator swapped — is read, built and run through the same path
//! as `stiff run` ([`read_scene_text`]'s checks, [`SceneFile::from_json_str`], `build_dyn`,
//! [`run_scene`] with limits), and ends in a typed error or a valid run: never a panic, and
//! within bounded work (steps ≤ the limit, samples ≤ the limit, bytes allocated ≤ a constant
//! times the file's size).
//!
//! `cargo test` tries 96 cases (a few seconds); `STIFF_FUZZ_CASES=N` tries N and prints the
//! counts (cases, errors by kind, runs, panics, slowest case).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::panic::AssertUnwindSafe;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use stiff::driver::AdaptiveStepper;
use stiff::integrator::adaptive::{embedded_scheme, AdaptiveOptions};
use stiff::prelude::*;
use stiff::scene::library::{
    hanging_cloth, jelly_cube, oscillator_bank, stiff_chain, BankOptions, ChainOptions, ClothOptions, JellyOptions,
};
use stiff::scene::{
    read_scene_text, run_scene, DynScene, RunLimits, RunSettings, SceneFile, Stepping, DEFAULT_MAX_SCENE_BYTES,
};

struct CountingBytes;

thread_local! {
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: delegates to the system allocator; the counter is a const-initialised thread-local.
unsafe impl GlobalAlloc for CountingBytes {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        BYTES.with(|b| b.set(b.get().wrapping_add(layout.size())));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        BYTES.with(|b| b.set(b.get().wrapping_add(new_size)));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingBytes = CountingBytes;

/// A scene with every kind of particle and force, as written by hand.
const HANDWRITTEN: &str = r#"{
  "dimension": 3,
  "particles": [
    {"position": [0.0, 0.0, 0.0], "pinned": true},
    {"position": [1.0, 0.0, 0.0], "mass": 0.5},
    {"position": [2.0, 0.0, 0.0], "velocity": [0.0, 1.0, 0.0], "mass": 0.25},
    {"position": [0.0, 1.0, 0.0], "kinematic": {"type": "linear", "velocity": [0.0, 0.0, 1.0]}},
    {"position": [0.0, 2.0, 0.0], "kinematic": {"type": "oscillate", "amplitude": [0.1, 0.0, 0.0], "frequency": 2.0, "phase": 0.5}}
  ],
  "forces": [
    {"type": "springs", "springs": [
      {"i": 0, "j": 1, "stiffness": 100.0},
      {"i": 1, "j": 2, "stiffness": 200.0, "rest_length": 1.5, "damping": 0.1}
    ]},
    {"type": "zero-length-springs", "springs": [{"i": 2, "j": 3, "stiffness": 3.0}]},
    {"type": "anchors", "anchors": [{"particle": 2, "anchor": [2.0, 0.0, -1.0], "stiffness": 5.0}]},
    {"type": "gravity", "g": [0.0, 0.0, -9.81]},
    {"type": "drag", "coefficient": 0.01, "wind": [1.0, 0.0, 0.0]}
  ],
  "run": {"integrator": "rk4", "dt": 0.001, "t_end": 0.1, "output_interval": 0.05}
}"#;

/// The real scene files the mutations start from: the standard scenes at small sizes, as
/// `stiff scene` writes them, and a handwritten one.
fn seeds() -> Vec<String> {
    let short = |mut s: SceneFile| {
        s.run.t_end = s.run.t_end.min(0.05);
        s.run.dt = s.run.dt.min(s.run.t_end);
        s.to_json_string()
    };
    vec![
        HANDWRITTEN.to_string(),
        short(hanging_cloth(&ClothOptions::default().n(4).damping(0.1))),
        short(stiff_chain(&ChainOptions::default().n(6))),
        short(stiff_chain(&ChainOptions::default().n(5).dimension(2))),
        short(jelly_cube(&JellyOptions::default().m(2))),
        short(oscillator_bank(&BankOptions::default().n(4).dimension(2))),
    ]
}

const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-320",
    "5e-324",
    "1e999",
    "-1e999",
    "1e15",
    "1e-15",
    "18446744073709551615",
    "18446744073709551616",
    "4294967296",
    "99999999999999999999999999999999999999",
    "NaN",
    "Infinity",
    "null",
    "true",
    "\"1\"",
    "[]",
    "{}",
    "1.",
    ".5",
    "1e",
    "--1",
    "0x10",
];

const NON_ASCII: &[&str] = &["µ", "é", "“", "”", "€", "😀", "\u{feff}", "\u{0}", "\u{202e}", "\u{fffd}", "\u{7f}"];

/// One edit of a file; positions are fractions of its length, `k` picks among occurrences.
#[derive(Clone, Debug)]
enum Mutation {
    Truncate(f64),
    Splice(f64, Vec<u8>),
    NonAscii(f64, usize),
    Extreme(usize, usize),
    Scale(usize, i32, bool),
    DuplicateKey(usize),
    Nest(usize, usize),
    Delete(f64, usize),
    Repeat(f64, usize, usize),
    Integrator(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    // Edits that keep the JSON valid are weighted up, so that half the cases reach the run.
    prop_oneof![
        1 => (0.0..1.0).prop_map(Mutation::Truncate),
        1 => (0.0..1.0, prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(f, b)| Mutation::Splice(f, b)),
        1 => (0.0..1.0, 0..NON_ASCII.len()).prop_map(|(f, c)| Mutation::NonAscii(f, c)),
        4 => (any::<usize>(), 0..EXTREMES.len()).prop_map(|(k, e)| Mutation::Extreme(k, e)),
        8 => (any::<usize>(), -40..40i32, any::<bool>()).prop_map(|(k, p, neg)| Mutation::Scale(k, p, neg)),
        1 => any::<usize>().prop_map(Mutation::DuplicateKey),
        1 => (any::<usize>(), 1..3000usize).prop_map(|(k, depth)| Mutation::Nest(k, depth)),
        1 => (0.0..1.0, 1..200usize).prop_map(|(f, n)| Mutation::Delete(f, n)),
        1 => (0.0..1.0, 1..200usize, 1..40usize).prop_map(|(f, n, times)| Mutation::Repeat(f, n, times)),
        4 => (any::<usize>(), 0..IntegratorKind::ALL.len()).prop_map(|(k, i)| Mutation::Integrator(k, i)),
    ]
}

/// Byte ranges of the number literals in `text`.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let c = text[i];
        let starts = c.is_ascii_digit() || (c == b'-' && text.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !text[i - 1].is_ascii_alphanumeric() && text[i - 1] != b'"') {
            let start = i;
            i += 1;
            while i < text.len() && (text[i].is_ascii_digit() || matches!(text[i], b'.' | b'e' | b'E' | b'+' | b'-')) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Byte offsets of the keys (`"name":`) in `text`.
fn keys(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if text[i] == b'"' {
            let start = i;
            i += 1;
            while i < text.len() && text[i] != b'"' {
                i += 1;
            }
            let end = (i + 1).min(text.len());
            let mut j = end;
            while j < text.len() && text[j] == b' ' {
                j += 1;
            }
            if j < text.len() && text[j] == b':' {
                out.push((start, end));
            }
        }
        i += 1;
    }
    out
}

fn at(len: usize, f: f64) -> usize {
    ((len as f64 * f) as usize).min(len)
}

fn apply(text: &mut Vec<u8>, m: &Mutation) {
    let len = text.len();
    match m {
        Mutation::Truncate(f) => text.truncate(at(len, *f)),
        Mutation::Splice(f, bytes) => {
            let p = at(len, *f);
            text.splice(p..p, bytes.iter().copied());
        }
        Mutation::NonAscii(f, c) => {
            let p = at(len, *f);
            text.splice(p..p, NON_ASCII[*c].bytes());
        }
        Mutation::Extreme(k, e) => {
            let nums = numbers(text);
            if let Some(&(s, e_)) = nums.get(k % nums.len().max(1)) {
                text.splice(s..e_, EXTREMES[*e].bytes());
            }
        }
        Mutation::Scale(k, p, negate) => {
            let nums = numbers(text);
            if let Some(&(s, e)) = nums.get(k % nums.len().max(1)) {
                let x: f64 = std::str::from_utf8(&text[s..e]).ok().and_then(|t| t.parse().ok()).unwrap_or(1.0);
                let y = if *negate { -x } else { x } * 10f64.powi(*p);
                text.splice(s..e, format!("{y:e}").into_bytes());
            }
        }
        Mutation::DuplicateKey(k) => {
            let ks = keys(text);
            if let Some(&(s, e)) = ks.get(k % ks.len().max(1)) {
                let dup: Vec<u8> = text[s..e].iter().copied().chain(*b": 0, ").collect();
                text.splice(s..s, dup);
            }
        }
        Mutation::Nest(k, depth) => {
            let nums = numbers(text);
            if let Some(&(s, e)) = nums.get(k % nums.len().max(1)) {
                text.splice(e..e, std::iter::repeat_n(b']', *depth));
                text.splice(s..s, std::iter::repeat_n(b'[', *depth));
            }
        }
        Mutation::Delete(f, n) => {
            let p = at(len, *f);
            text.drain(p..(p + n).min(len));
        }
        Mutation::Repeat(f, n, times) => {
            let p = at(len, *f);
            let piece: Vec<u8> = text[p..(p + n).min(len)].to_vec();
            let copies: Vec<u8> = piece.iter().copied().cycle().take(piece.len() * times).collect();
            text.splice(p..p, copies);
        }
        Mutation::Integrator(k, i) => {
            let needle = b"\"integrator\": \"";
            let hits: Vec<usize> =
                text.windows(needle.len()).enumerate().filter(|(_, w)| w == needle).map(|(i, _)| i).collect();
            if let Some(&h) = hits.get(k % hits.len().max(1)) {
                let s = h + needle.len();
                if let Some(e) = text[s..].iter().position(|&c| c == b'"') {
                    text.splice(s..s + e, IntegratorKind::ALL[*i].name().bytes());
                }
            }
        }
    }
}

/// Limits of a fuzzed run: small, so that the worst case stays cheap.
static LIMITS: std::sync::LazyLock<RunLimits> = std::sync::LazyLock::new(|| {
    RunLimits::default().max_steps(3000).max_samples(200).energy_tolerance(0.25).check_interval(100)
});

/// What one case ended in: the bytes are written to a file and read back as `stiff run` does.
fn outcome(bytes: &[u8], adaptive: bool) -> String {
    // One file per thread: the tests of this binary run in parallel.
    let name = format!("fuzz_scene_file_{:?}.json", std::thread::current().id())
        .replace(|c: char| !c.is_alphanumeric() && c != '.', "_");
    let file = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&file, bytes).expect("the scratch file is writable");
    let text = match read_scene_text(&file, DEFAULT_MAX_SCENE_BYTES) {
        Ok(text) => text,
        Err(e) => return format!("read: {}", kind_name(&format!("{:?}", e.kind()))),
    };
    let scene = match SceneFile::from_json_str(&text) {
        Ok(s) => s,
        Err(e) => return format!("parse: {}", kind_name(&format!("{:?}", e.kind()))),
    };
    match scene.build_dyn() {
        Ok(DynScene::Two(sys, run)) => run_case(sys, run, adaptive),
        Ok(DynScene::Three(sys, run)) => run_case(sys, run, adaptive),
        Err(e) => format!("build: {}", kind_name(&format!("{:?}", e.kind()))),
    }
}

fn kind_name(debug: &str) -> String {
    debug.split(|c: char| !c.is_alphanumeric()).next().unwrap_or("?").to_string()
}

fn run_case<const D: usize>(mut sys: ParticleSystem<D>, run: RunSettings, adaptive: bool) -> String {
    let mut stepping = if adaptive {
        let options = AdaptiveOptions::default().max_steps(LIMITS.max_steps as usize);
        match AdaptiveStepper::new(embedded_scheme::<D>(run.integrator, &options), options) {
            Ok(s) => Stepping::Adaptive(Box::new(s)),
            Err(e) => return format!("adaptive options: {e}"),
        }
    } else {
        Stepping::Fixed(run.integrator.build::<D>())
    };
    match run_scene(&mut sys, &run, &mut stepping, &LIMITS, &mut ()) {
        Ok(record) => {
            assert!(record.steps <= LIMITS.max_steps, "{} steps", record.steps);
            assert!(record.history.len() <= LIMITS.max_samples);
            let end = record.end.expect("an end sample");
            assert!(end.energy.balance().is_finite() && end.max_abs_x.is_finite(), "{end:?}");
            assert!(sys.positions().iter().flatten().all(|c| c.is_finite()));
            "run: complete".into()
        }
        Err(f) => {
            assert!(f.record.steps <= LIMITS.max_steps);
            assert!(f.last_good.y().iter().all(|c| c.is_finite()));
            format!("run: {}", kind_name(&format!("{:?}", f.error)))
        }
    }
}

#[derive(Default)]
struct Tally {
    outcomes: BTreeMap<String, usize>,
    panics: usize,
    slowest: Duration,
    most_bytes_per_byte: f64,
}

#[test]
fn mutated_scene_files_end_in_an_error_or_a_valid_run() {
    let cases: u32 = std::env::var("STIFF_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(96);
    let seeds = seeds();
    let tally = Mutex::new(Tally::default());
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new(config);
    let strategy = (0..seeds.len(), prop::collection::vec(mutation(), 1..4), any::<bool>());
    let result = runner.run(&strategy, |(seed, mutations, adaptive)| {
        let mut text = seeds[seed].clone().into_bytes();
        for m in &mutations {
            apply(&mut text, m);
        }
        let before = BYTES.with(Cell::get);
        let clock = Instant::now();
        let result = std::panic::catch_unwind(AssertUnwindSafe(|| outcome(&text, adaptive)));
        let (elapsed, bytes) = (clock.elapsed(), BYTES.with(Cell::get).wrapping_sub(before));
        let mut t = tally.lock().unwrap_or_else(|e| e.into_inner());
        t.slowest = t.slowest.max(elapsed);
        // Bounded memory: what a case allocates in all is proportional to the file (the
        // constant covers the integrators' fixed buffers and the samples of a short run).
        let per_byte = bytes as f64 / text.len().max(1) as f64;
        t.most_bytes_per_byte = t.most_bytes_per_byte.max(per_byte);
        match result {
            Ok(what) => {
                *t.outcomes.entry(what).or_default() += 1;
                if bytes > 2000 * text.len() + (8 << 20) {
                    return Err(TestCaseError::fail(format!("{bytes} bytes allocated for a {}-byte file", text.len())));
                }
                Ok(())
            }
            Err(_) => {
                t.panics += 1;
                Err(TestCaseError::fail(format!("panic on {:?}", String::from_utf8_lossy(&text))))
            }
        }
    });
    let t = tally.into_inner().unwrap_or_else(|e| e.into_inner());
    let total: usize = t.outcomes.values().sum::<usize>() + t.panics;
    if std::env::var("STIFF_FUZZ_CASES").is_ok() {
        println!(
            "cases tried {total}, panics {}, slowest case {:.3} s, most bytes allocated per file byte {:.0}",
            t.panics,
            t.slowest.as_secs_f64(),
            t.most_bytes_per_byte
        );
        for (what, n) in &t.outcomes {
            println!("{n:>8}  {what}");
        }
    }
    if let Err(e) = result {
        panic!("{e}");
    }
    // The mutations reach every stage: some files still run, most are rejected.
    assert!(t.outcomes.keys().any(|k| k.starts_with("parse")), "{:?}", t.outcomes);
    assert!(t.outcomes.keys().any(|k| k.starts_with("run")), "{:?}", t.outcomes);
}

#[test]
fn every_seed_runs_unmutated() {
    for (k, seed) in seeds().iter().enumerate() {
        for adaptive in [false, true] {
            let what = outcome(seed.as_bytes(), adaptive);
            assert_eq!(what, "run: complete", "seed {k} (adaptive: {adaptive})");
        }
    }
}
