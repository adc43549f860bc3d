//! The `stiff` binary: generating scenes, running them, writing the final state, and failing
//! with a clear message and a non-zero status on bad input.

use std::path::PathBuf;
use std::process::{Command, Output};

use stiff::scene::SceneFile;

fn stiff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stiff")).args(args).output().expect("the stiff binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh path in the test scratch directory.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// `stiff scene ARGS` written to a file.
fn generated(name: &str, args: &[&str]) -> PathBuf {
    let out = stiff(args);
    assert!(out.status.success(), "stiff {args:?}: {}", text(&out.stderr));
    let path = scratch(name);
    std::fs::write(&path, &out.stdout).unwrap();
    path
}

#[test]
fn scene_cloth_output_parses_and_builds() {
    let out = stiff(&["scene", "cloth", "--n", "4"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let scene = SceneFile::from_json_str(&text(&out.stdout)).unwrap();
    assert_eq!(scene.particles.len(), 16);
    let (sys, _) = scene.build::<3>().unwrap();
    assert_eq!(sys.len(), 16);
}

#[test]
fn scene_options_reach_the_file() {
    let out = stiff(&["scene", "chain", "--n", "7", "--dimension", "2", "--stiffness", "250", "--integrator", "rk4"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let scene = SceneFile::from_json_str(&text(&out.stdout)).unwrap();
    assert_eq!((scene.dimension, scene.particles.len(), scene.run.integrator.as_str()), (2, 7, "rk4"));
    let stiffness_250 = serde_json::to_string(&scene.forces).unwrap().contains("\"stiffness\":250.0");
    assert!(stiffness_250);
    let out = stiff(&["scene", "jelly", "--n", "2", "--spin", "0,0,-1"]);
    let jelly = SceneFile::from_json_str(&text(&out.stdout)).unwrap();
    // v = Ω × x with Ω = (0, 0, −1) at the corner x = (−½, −½, −½).
    assert_eq!(jelly.particles[0].velocity, Some(vec![-0.5, 0.5, 0.0]));
    for kind in ["jelly", "bank"] {
        let out = stiff(&["scene", kind, "--n", "3"]);
        assert!(out.status.success(), "{kind}: {}", text(&out.stderr));
        SceneFile::from_json_str(&text(&out.stdout)).unwrap().build_dyn().unwrap();
    }
}

#[test]
fn run_writes_the_final_state() {
    let scene =
        generated("chain.json", &["scene", "chain", "--n", "5", "--t-end", "0.02", "--output-interval", "0.01"]);
    let output = scratch("chain-final.json");
    let out = stiff(&["run", scene.to_str().unwrap(), "--output", output.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let summary = text(&out.stdout);
    for word in ["symplectic-euler", "steps", "kinetic", "potential", "dissipated", "balance", "max |x|", "newton"] {
        assert!(summary.contains(word), "summary lacks {word:?}:\n{summary}");
    }
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!(json["t"].as_f64(), Some(0.02));
    for key in ["positions", "velocities"] {
        let points = json[key].as_array().unwrap_or_else(|| panic!("{key} missing"));
        assert_eq!(points.len(), 5);
        assert!(points.iter().all(|p| p.as_array().is_some_and(|c| c.len() == 3)), "{key}");
    }
    for key in ["kinetic", "potential", "dissipated"] {
        assert!(json["energy"][key].is_f64(), "energy.{key} missing");
    }
    assert!(json["stats"]["steps"].as_u64().is_some_and(|s| s > 0));
    assert!(json["stats"]["newton_iterations"].is_u64());
    assert!(json["stats"]["factorization_reuses"].is_u64());
    // Start, 0.01 and 0.02.
    assert_eq!(json["history"].as_array().map(Vec::len), Some(3));
    // The pinned particle is still at the origin.
    assert_eq!(json["positions"][0], serde_json::json!([0.0, 0.0, 0.0]));
}

#[test]
fn command_line_overrides_the_run_section() {
    let scene = generated("bank.json", &["scene", "bank", "--n", "4", "--dimension", "2"]);
    let output = scratch("bank-final.json");
    let args = ["run", scene.to_str().unwrap(), "--integrator", "velocity-verlet", "--dt", "1e-4", "--t-end", "0.005"];
    let out = stiff(&[&args[..], &["--output", output.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!(json["integrator"], "velocity-verlet");
    assert_eq!(json["stats"]["steps"].as_u64(), Some(50));
    assert_eq!(json["positions"][0].as_array().map(Vec::len), Some(2));
}

#[test]
fn bad_scene_file_fails_with_the_path_and_line() {
    let good = std::fs::read_to_string(generated("good.json", &["scene", "chain", "--n", "4"])).unwrap();
    let bad = good.replacen("\"mass\": 0.25}", "\"mass\": -1.0}", 1);
    assert_ne!(bad, good);
    let path = scratch("bad-mass.json");
    std::fs::write(&path, &bad).unwrap();
    let out = stiff(&["run", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("particles[1].mass") && err.contains("line 6"), "{err}");
    assert!(err.contains("bad-mass.json"), "{err}");
    assert!(!err.contains("panicked"), "{err}");

    let path = scratch("bad-json.json");
    std::fs::write(&path, good.replacen("\"j\": 2", "\"j\": 2,,", 1)).unwrap();
    let out = stiff(&["run", path.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("forces[0].springs[1]"), "{}", text(&out.stderr));

    let out = stiff(&["run", scratch("missing.json").to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("missing.json"), "{}", text(&out.stderr));
}

#[test]
fn bad_arguments_fail_cleanly() {
    for args in [
        &["scene", "cloth", "--n", "1"][..],
        &["scene", "chain", "--dimension", "4"],
        &["scene", "cloth", "--stiffness", "-5"],
        &["run", "x.json", "--dt", "0"],
        &["run", "x.json", "--integrator", "rk5"],
        &["frobnicate"],
    ] {
        let out = stiff(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = text(&out.stderr);
        assert!(err.contains("error") && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn an_unstable_run_stops_with_the_particle_named() {
    // Forward Euler grows every undamped mode by √(1 + h²ω²) per step: with hω ≈ 3.6 the
    // chain overflows to infinity within a few hundred steps. The energy check stops it first
    // (its balance rises by the whole energy scale); with the check out of the way a step
    // fails on the non-finite state and names the particle.
    let scene = generated("unstable.json", &["scene", "chain", "--n", "4", "--integrator", "forward-euler"]);
    let out = stiff(&["run", scene.to_str().unwrap(), "--dt", "0.01", "--t-end", "100"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("energy balance") && err.contains("stability limit"), "{err}");
    let out = stiff(&["run", scene.to_str().unwrap(), "--dt", "0.01", "--t-end", "100", "--energy-tolerance", "1e300"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(err.contains("particle") && err.contains("non-finite") && err.contains("--dt"), "{err}");
}

#[test]
fn run_with_tolerances_is_adaptive_and_reports_its_decisions() {
    let scene = generated("chain_adaptive.json", &["scene", "chain", "--n", "6", "--stiffness", "200"]);
    let output = scratch("chain_adaptive_final.json");
    let out = stiff(&[
        "run",
        scene.to_str().unwrap(),
        "--integrator",
        "rk4",
        "--rtol",
        "1e-6",
        "--atol",
        "1e-8",
        "--t-end",
        "0.3",
        "--output",
        output.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let summary = text(&out.stdout);
    assert!(summary.contains("adaptive: rtol = 1e-6, atol = 1e-8"), "{summary}");
    assert!(summary.contains("accepted"), "{summary}");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!(report["t"].as_f64(), Some(0.3));
    assert!(report["adaptive"]["accepted"].as_u64().unwrap() > 0);
    // A tolerance below round-off stops with the minimum step named, and a failure status.
    let out = stiff(&["run", scene.to_str().unwrap(), "--rtol", "1e-16", "--atol", "1e-16", "--t-end", "0.3"]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("minimum h_min = 1.000e-12"), "{err}");
}

/// A 1D-ish scene (3D) written to the scratch directory from JSON text.
fn scene_file(name: &str, json: &str) -> PathBuf {
    let path = scratch(name);
    std::fs::write(&path, json).unwrap();
    path
}

fn failure(args: &[&str]) -> String {
    let out = stiff(args);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.starts_with("error: ") && !err.contains("panicked"), "{args:?}: {err}");
    err
}

#[test]
fn generators_refuse_sizes_that_overflow_or_exceed_memory() {
    // These aborted (capacity overflow, SIGABRT after allocating 4.6 GB).
    for args in [
        &["scene", "chain", "--n", "18446744073709551615"][..],
        &["scene", "cloth", "--n", "100000"],
        &["scene", "cloth", "--n", "4294967296"],
        &["scene", "jelly", "--n", "2642246"],
        &["scene", "bank", "--n", "18446744073709551615"],
    ] {
        let err = failure(args);
        assert!(err.contains("memory") || err.contains("usize"), "{args:?}: {err}");
    }
    let err = failure(&["scene", "cloth", "--n", "4294967296"]);
    assert!(err.contains("cloth with --n = 4294967296"), "{err}");
}

#[test]
fn a_step_longer_than_the_run_is_an_error() {
    // Took 0 steps, wrote the t = 0 state and exited 0.
    let scene = generated("short.json", &["scene", "chain", "--n", "3"]);
    let err = failure(&["run", scene.to_str().unwrap(), "--dt", "1e7"]);
    assert!(err.contains("run.dt") && err.contains("longer than the run"), "{err}");
}

#[test]
fn runs_beyond_the_limits_are_refused_before_they_start() {
    // These ran forever or grew to gigabytes of history.
    let scene = generated("limits.json", &["scene", "chain", "--n", "3"]);
    let s = scene.to_str().unwrap();
    let err = failure(&["run", s, "--dt", "1e-300"]);
    assert!(err.contains("e299 steps") && err.contains("--max-steps"), "{err}");
    let err = failure(&["run", s, "--t-end", "1e300"]);
    assert!(err.contains("--max-steps"), "{err}");
    for interval in ["1e-9", "1e-300"] {
        let err = failure(&["run", s, "--output-interval", interval]);
        assert!(err.contains("samples") && err.contains("--max-samples"), "{err}");
    }
    // Refused runs print no summary.
    assert!(stiff(&["run", s, "--dt", "1e-300"]).stdout.is_empty());
    // The limits can be raised (and lowered).
    let out = stiff(&["run", s, "--dt", "1e-3", "--t-end", "0.01", "--max-steps", "10"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let err = failure(&["run", s, "--dt", "1e-3", "--t-end", "0.01", "--max-steps", "9"]);
    assert!(err.contains("needs 10 steps"), "{err}");
    let out = stiff(&["run", s, "--t-end", "0.01", "--output-interval", "1e-4", "--max-samples", "101"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // An adaptive run stops at the limit, with its last good state.
    let output = scratch("limits-adaptive.json");
    let err = failure(&["run", s, "--rtol", "1e-8", "--max-steps", "5", "--output", output.to_str().unwrap()]);
    assert!(err.contains("limit of 5 steps"), "{err}");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!((report["status"].as_str(), report["partial"].as_bool()), (Some("failed"), Some(true)));
    assert_eq!(report["adaptive"]["accepted"].as_u64(), Some(5));
}

#[test]
fn negative_numbers_are_values_not_flags() {
    let scene = generated("negative.json", &["scene", "chain", "--n", "3"]);
    let out = stiff(&["run", scene.to_str().unwrap(), "--rtol", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("-1 is not a non-negative finite number"), "{err}");
    let out = stiff(&["scene", "cloth", "--stiffness", "-5"]);
    assert!(text(&out.stderr).contains("-5 is not a non-negative finite number"), "{}", text(&out.stderr));
    // A relative tolerance of 1 or more accepts any answer (dopri5 ended at |x| = 2.8e33 m).
    let out = stiff(&["run", scene.to_str().unwrap(), "--rtol", "1e300"]);
    assert!(text(&out.stderr).contains("is not below 1"), "{}", text(&out.stderr));
}

#[test]
fn output_never_overwrites_the_scene() {
    let scene = generated("precious.json", &["scene", "chain", "--n", "3"]);
    let before = std::fs::read(&scene).unwrap();
    let err = failure(&["run", scene.to_str().unwrap(), "--output", scene.to_str().unwrap()]);
    assert!(err.contains("would overwrite the scene"), "{err}");
    let link = scratch("precious-link.json");
    let _ = std::fs::remove_file(&link);
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&scene, &link).unwrap();
        let err = failure(&["run", scene.to_str().unwrap(), "--output", link.to_str().unwrap()]);
        assert!(err.contains("would overwrite the scene"), "{err}");
        // The other way round: the scene read through the link.
        let err = failure(&["run", link.to_str().unwrap(), "--output", scene.to_str().unwrap()]);
        assert!(err.contains("would overwrite the scene"), "{err}");
    }
    assert_eq!(std::fs::read(&scene).unwrap(), before);
}

#[test]
fn a_non_finite_energy_is_an_error() {
    // A free particle with velocity 1e300: kinetic energy inf, "balance change NaN J", exit 0.
    let fast = scene_file(
        "fast.json",
        r#"{"dimension": 3, "particles": [{"position": [0, 0, 0], "velocity": [1e300, 0, 0], "mass": 1}],
  "run": {"integrator": "symplectic-euler", "dt": 0.01, "t_end": 1}}"#,
    );
    let err = failure(&["run", fast.to_str().unwrap()]);
    assert!(err.contains("t = 0 s the kinetic energy is not finite (inf)"), "{err}");
    // A mass of 1e308 under gravity: the force overflows; the message names the mass, not dt.
    let heavy = scene_file(
        "heavy.json",
        r#"{"dimension": 2, "particles": [{"position": [0, 0], "mass": 1e308}],
  "forces": [{"type": "gravity", "g": [0, -9.81]}],
  "run": {"integrator": "symplectic-euler", "dt": 0.01, "t_end": 1}}"#,
    );
    let err = failure(&["run", heavy.to_str().unwrap()]);
    assert!(err.contains("force on particle 0") && err.contains("1e308 kg") && !err.contains("--dt"), "{err}");
}

#[test]
fn an_energy_balance_that_rises_fails_and_writes_the_last_good_state() {
    // Linearized backward Euler on a k = 1e12 cloth ended with the balance at +3.3e11 J from 0,
    // exit 0. One Newton iteration per step is not backward Euler on such springs. (Since the
    // energy guard the 8×8 cloth at dt = 0.0333 passes with halvings; the 16×16 at dt = 0.1
    // runs out of them at t = 0.9 s, refused by the guard.)
    let scene = generated(
        "stiff-cloth.json",
        &[
            "scene",
            "cloth",
            "--n",
            "16",
            "--stiffness",
            "1e12",
            "--integrator",
            "linearized-backward-euler",
            "--dt",
            "0.1",
        ],
    );
    let output = scratch("stiff-cloth-final.json");
    let args = ["run", scene.to_str().unwrap(), "--output", output.to_str().unwrap(), "--output-interval", "0.1"];
    let err = failure(&args);
    assert!(err.contains("energy balance") && err.contains("rose by"), "{err}");
    let out = stiff(&args);
    assert!(text(&out.stdout).contains("status       failed"), "{}", text(&out.stdout));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!(report["status"], "failed");
    assert_eq!(report["partial"], true);
    assert!(report["error"].as_str().unwrap().contains("energy balance"));
    // The state written is the last sample that passed, and its energy is finite.
    let t = report["t"].as_f64().unwrap();
    let history = report["history"].as_array().unwrap();
    assert_eq!(history.last().unwrap()["t"].as_f64(), Some(t));
    assert!(report["energy"]["balance"].as_f64().unwrap().is_finite());
    assert_eq!(report["positions"].as_array().map(Vec::len), Some(256));
}

#[test]
fn an_adaptive_run_records_no_dt_and_takes_dt_as_its_first_step() {
    // `--dt 0.5 --rtol 1e-4`: dt was ignored but the output recorded "dt": 0.5.
    let scene = generated("adaptive-dt.json", &["scene", "chain", "--n", "4"]);
    let output = scratch("adaptive-dt-final.json");
    let args = ["run", scene.to_str().unwrap(), "--dt", "0.001", "--rtol", "1e-4", "--t-end", "0.1"];
    let out = stiff(&[&args[..], &["--output", output.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert!(report["dt"].is_null(), "{}", report["dt"]);
    assert_eq!(report["adaptive"]["initial_step"].as_f64(), Some(0.001));
    assert_eq!(report["status"], "complete");
}

#[test]
fn tolerances_without_an_integrator_run_auto_and_an_integrator_given_is_kept() {
    let scene = generated("auto-default.json", &["scene", "chain", "--n", "4"]);
    let out = stiff(&["run", scene.to_str().unwrap(), "--rtol", "1e-5", "--t-end", "0.1"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("integrator   auto"), "{}", text(&out.stdout));
    let out = stiff(&["run", scene.to_str().unwrap(), "--integrator", "dopri5", "--rtol", "1e-5", "--t-end", "0.1"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("integrator   dopri5"), "{}", text(&out.stdout));
    // Without tolerances the scene's fixed-step scheme runs.
    let out = stiff(&["run", scene.to_str().unwrap(), "--t-end", "0.1"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(!text(&out.stdout).contains("integrator   auto"), "{}", text(&out.stdout));
}

#[test]
fn a_tolerance_below_the_representable_fails_with_the_minimum_step() {
    // `--rtol 0 --atol 1e-300` said "step size h = NaN must be positive".
    let scene = generated("tiny-atol.json", &["scene", "chain", "--n", "4"]);
    let err = failure(&["run", scene.to_str().unwrap(), "--rtol", "0", "--atol", "1e-300"]);
    assert!(err.contains("minimum h_min") && !err.contains("NaN"), "{err}");
}

#[test]
fn an_adaptive_run_without_an_accepted_step_prints_no_step_range() {
    // The summary said "0 accepted, 1 rejected, …; h from inf to 0.000e0 s".
    let scene = generated("tiny-atol-summary.json", &["scene", "cloth", "--n", "4"]);
    let out = stiff(&["run", scene.to_str().unwrap(), "--integrator", "vbdf", "--atol", "1e-300", "--t-end", "0.2"]);
    assert_eq!(out.status.code(), Some(1));
    let summary = text(&out.stdout);
    assert!(summary.contains("0 accepted") && summary.contains("no step accepted"), "{summary}");
    assert!(!summary.contains("inf"), "{summary}");
}

#[test]
fn stability_prints_failures_as_text() {
    // The table printed Rust Debug text: `StepFailed { t: 0.0, message: … }`.
    let scene = generated("stability.json", &["scene", "chain", "--n", "4"]);
    let out = stiff(&["stability", scene.to_str().unwrap(), "--integrator", "forward-euler", "--t-end", "0.05"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(!table.contains("StepFailed {") && !table.contains("EnergyGrowth {"), "{table}");
}

#[test]
fn bench_references_only_computes_then_reads_the_cache_and_the_shipped_directory() {
    let out = scratch("references-only");
    let _ = std::fs::remove_dir_all(&out);
    let out_arg = out.to_str().unwrap();
    let base = ["bench", "--case", "chain-100-damped", "--references-only", "--quiet", "--out", out_arg];
    let line = |o: &Output| {
        assert!(o.status.success(), "{}", text(&o.stderr));
        let stdout = text(&o.stdout);
        stdout.lines().find(|l| l.starts_with("chain-100-damped")).map(str::to_owned).expect("a line for the case")
    };
    let first = line(&stiff(&[&base[..], &["--no-shipped"]].concat()));
    assert!(first.contains("computed") && first.contains("true"), "{first}");
    let cached = std::fs::read_dir(out.join("cache")).unwrap().count();
    assert_eq!(cached, 1, "the computed reference is cached");
    let second = line(&stiff(&[&base[..], &["--no-shipped"]].concat()));
    assert!(second.ends_with("stored"), "{second}");
    // The cache as a shipped directory, with an empty output directory: read from there.
    let fresh = scratch("references-only-fresh");
    let _ = std::fs::remove_dir_all(&fresh);
    let cache = out.join("cache");
    let args = ["bench", "--case", "chain-100-damped", "--references-only", "--quiet", "--references"];
    let third = line(&stiff(&[&args[..], &[cache.to_str().unwrap(), "--out", fresh.to_str().unwrap()]].concat()));
    assert!(third.ends_with("stored"), "{third}");
    assert!(!fresh.join("cache").exists(), "a shipped reference is not copied into the cache");
}

#[test]
fn run_with_the_budgeted_solver_reports_the_residual_it_reached() {
    let scene = generated("budget-cloth.json", &["scene", "cloth", "--n", "6"]);
    let scene = scene.to_str().unwrap();
    let output = scratch("budget-cloth-final.json");
    let run = ["run", scene, "--integrator", "backward-euler", "--dt", "0.05", "--t-end", "0.2"];
    let budgeted = [&run[..], &["--solver", "quasi-newton", "--budget", "2", "--output", output.to_str().unwrap()]];
    let out = stiff(&budgeted.concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let summary = text(&out.stdout);
    assert!(summary.contains("stopped at their iteration budget"), "{summary}");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    let stats = &json["stats"];
    let (steps, iterations) = (stats["steps"].as_u64().unwrap(), stats["newton_iterations"].as_u64().unwrap());
    let halvings = stats["step_halvings"].as_u64().unwrap();
    assert_eq!(steps, 4);
    // At most the budget per (sub-)step attempt and per extension: every halving adds two
    // sub-steps for one refused attempt, every extension one more budget.
    let extensions = stats["budget_extensions"].as_u64().unwrap();
    assert!(iterations <= 2 * (steps + 2 * halvings + extensions), "{stats}");
    assert!(stats["unconverged_solves"].as_u64().is_some_and(|u| u > 0), "{stats}");
    assert!(stats["last_residual"].as_f64().unwrap() > stats["last_residual_tolerance"].as_f64().unwrap());
    // Newton has no budget; an unknown solver is a usage error.
    let out = stiff(&[&run[..], &["--solver", "newton", "--budget", "3"]].concat());
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("--budget applies to --solver quasi-newton"), "{}", text(&out.stderr));
    let out = stiff(&[&run[..], &["--solver", "gauss-seidel"]].concat());
    assert_eq!(out.status.code(), Some(2));
    // --budget alone selects the budgeted mode; Newton converges and stops at no budget.
    let out = stiff(&[&run[..], &["--budget", "1"]].concat());
    assert!(out.status.success() && text(&out.stdout).contains("iteration budget"), "{}", text(&out.stdout));
    let out = stiff(&[&run[..], &["--solver", "newton"]].concat());
    assert!(out.status.success() && !text(&out.stdout).contains("iteration budget"), "{}", text(&out.stdout));
}

#[test]
fn run_takes_newtons_globalization_from_the_command_line() {
    let scene = generated("newton-flags-cloth.json", &["scene", "cloth", "--n", "8", "--stiffness", "1e4"]);
    let scene = scene.to_str().unwrap();
    let run = ["run", scene, "--integrator", "backward-euler", "--dt", "0.0333333333333", "--t-end", "0.2"];
    let stats = |extra: &[&str], name: &str| {
        let output = scratch(name);
        let out = stiff(&[&run[..], extra, &["--output", output.to_str().unwrap()]].concat());
        assert!(out.status.success(), "{extra:?}: {}", text(&out.stderr));
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
        (json["stats"].clone(), text(&out.stdout))
    };
    let (default, summary) = stats(&[], "newton-flags-default.json");
    assert!(summary.contains("exact symmetric Jacobian"), "{summary}");
    let iterations = |s: &serde_json::Value| s["newton_iterations"].as_u64().unwrap();
    // Each flag changes what Newton does (the counts), and the run still converges.
    let (mixed, _) = stats(&["--mixed-newton"], "newton-flags-mixed.json");
    let (trust, _) = stats(&["--trust-region"], "newton-flags-trust.json");
    assert_ne!(iterations(&mixed), iterations(&default), "--mixed-newton changed nothing: {mixed}");
    // The trust region solves its subproblems by Steihaug–Toint CG; the line search does not.
    assert_eq!(default["cg_iterations"], 0, "{default}");
    assert!(trust["cg_iterations"].as_u64().unwrap() > 0, "--trust-region changed nothing: {trust}");
    // One iteration per attempt cannot converge a step of the falling cloth: it is halved.
    let (capped, _) = stats(&["--max-newton-iterations", "2", "--stall-limit", "1"], "newton-flags-capped.json");
    assert!(capped["step_halvings"].as_u64().unwrap() > 0, "{capped}");
    let out = stiff(&[&run[..], &["--stall-limit", "0"]].concat());
    assert_eq!(out.status.code(), Some(2), "a stall limit of 0 is refused (leave it out for none)");
}
