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
    // chain overflows to infinity within a few hundred steps.
    let scene = generated("unstable.json", &["scene", "chain", "--n", "4", "--integrator", "forward-euler"]);
    let out = stiff(&["run", scene.to_str().unwrap(), "--dt", "0.01", "--t-end", "100"]);
    assert!(!out.status.success());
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
