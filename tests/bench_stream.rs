//! The suite reports as it goes: `results.jsonl` holds every finished run, one JSON line each,
//! and runs stopped or skipped by a wall-time cap are marked `capped` (never failed) in the
//! stream and in the table.

use stiff::bench::stream::read_jsonl;
use stiff::bench::{run_suite, table, NoProgress, Suite, SuiteOptions};

fn options(name: &str) -> SuiteOptions {
    let mut opts = SuiteOptions::new(Suite::Quick);
    opts.case = Some("damped-oscillator".into());
    opts.out_dir = std::env::temp_dir().join(format!("stiff-bench-stream-{name}-{}", std::process::id()));
    opts.use_cache = false;
    opts.cost_sizes.clear();
    opts.timing.repeats = 1;
    opts
}

#[test]
fn results_are_streamed_one_line_per_finished_run() {
    let opts = options("full");
    let report = run_suite(&opts, &NoProgress).unwrap();
    let lines = read_jsonl(&opts.out_dir.join("results.jsonl")).unwrap();
    let count = |phase: &str| lines.iter().filter(|l| l["phase"] == phase).count();
    let kinds = opts.kinds().len();
    assert_eq!(count("reference"), 1);
    assert_eq!(count("stability"), kinds);
    let case = &report.cases[0];
    let points: usize =
        case.results.iter().map(|r| 1 + r.sweep.iter().filter(|p| p.h != r.default_point.h).count()).sum();
    assert_eq!(count("work-precision"), points, "one line per measured point");
    assert_eq!(count("energy"), case.results.iter().filter(|r| r.energy.is_some()).count());
    assert_eq!(lines.last().unwrap()["phase"], "suite", "the last line closes the suite");
    // The streamed points are the report's (before the Pareto marks, added at the end).
    let first = lines.iter().find(|l| l["phase"] == "work-precision").unwrap();
    assert_eq!(first["integrator"], case.results[0].integrator.as_str());
    assert_eq!(first["result"]["steps"], case.results[0].default_point.steps);
    std::fs::remove_dir_all(&opts.out_dir).unwrap();
}

#[test]
fn runs_beyond_a_tiny_case_cap_are_capped_not_failed() {
    let mut opts = options("capped");
    // The case's cap is spent as soon as the case starts: its stability searches do not run
    // and every timed run is skipped, each marked capped (not failed).
    opts.run_time_limit = 1e-9;
    opts.case_time_limit = 1e-9;
    let report = run_suite(&opts, &NoProgress).unwrap();
    let case = &report.cases[0];
    for r in &case.results {
        assert!(r.default_point.capped && r.default_point.failure.is_none() && r.default_point.error.is_none());
        assert!(r.sweep.iter().all(|p| p.capped));
    }
    let text = table::render(&report);
    let rows = |name: &str| text.lines().filter(|l| l.trim_start().starts_with(&format!("{name} "))).count();
    assert!(rows("backward-euler") >= 2 && rows("symplectic-euler") >= 1, "{text}");
    let block: Vec<&str> = text
        .lines()
        .filter(|l| ["symplectic-euler ", "backward-euler "].iter().any(|n| l.trim_start().starts_with(n)))
        .collect();
    assert!(!block.is_empty() && block.iter().all(|l| l.contains("capped") && !l.contains("failed")), "{text}");
    let lines = read_jsonl(&opts.out_dir.join("results.jsonl")).unwrap();
    let wp: Vec<_> = lines.iter().filter(|l| l["phase"] == "work-precision").collect();
    assert!(!wp.is_empty() && wp.iter().all(|l| l["result"]["capped"] == true));
    std::fs::remove_dir_all(&opts.out_dir).unwrap();
}

#[test]
fn an_interrupted_stream_keeps_its_complete_lines() {
    let dir = std::env::temp_dir().join(format!("stiff-bench-stream-cut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("results.jsonl");
    let stream = stiff::bench::stream::ResultStream::create(&path).unwrap();
    stream.record("reference", Some("a"), None, &1.5).unwrap();
    stream.record("stability", Some("a"), Some("rk4"), &serde_json::json!({"h": 0.1})).unwrap();
    drop(stream);
    // A write cut short by a kill: no newline at the end.
    let mut text = std::fs::read_to_string(&path).unwrap();
    text += r#"{"phase": "work-precision", "case": "a", "res"#;
    std::fs::write(&path, text).unwrap();
    let lines = read_jsonl(&path).unwrap();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[1]["result"]["h"], 0.1);
    std::fs::remove_dir_all(&dir).unwrap();
}
