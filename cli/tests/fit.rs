//! `stiff fit`: fitting a scene's parameters to frames written by `stiff run --frames`, and
//! failing with a clear message and exit status 1 (never a panic, 101) on bad input.
//!
//! Oracle of the end-to-end test: the frames are a run of the same chain with known
//! k = 1000 N/m and k_d = 2 N·s/m (backward Euler, h = 0.01 s); the fit starts at k ×2 and
//! k_d ×0.5 and must recover both within 1 % (the target). The recording's Newton
//! stops at `stiff run`'s default tolerance, not at round-off, so the record carries a misfit
//! of ~1e-8 m at the true values, which moves the fitted values by far less than 1 %.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn stiff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stiff")).args(args).output().expect("the stiff binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh directory in the test scratch directory.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-fit").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `stiff scene chain` with stiffness `k`, damping `kd`, `n` particles in the plane.
fn chain_scene(dir: &Path, name: &str, n: usize, k: f64, kd: f64, integrator: &str) -> PathBuf {
    let (n, k, kd) = (n.to_string(), k.to_string(), kd.to_string());
    let out = stiff(&[
        "scene",
        "chain",
        "--n",
        &n,
        "--stiffness",
        &k,
        "--damping",
        &kd,
        "--dimension",
        "2",
        "--integrator",
        integrator,
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let path = dir.join(name);
    std::fs::write(&path, &out.stdout).unwrap();
    path
}

/// Frames of the true chain: 0.5 s at h = 0.01 s, one frame per step.
fn record(dir: &Path, n: usize) -> PathBuf {
    let truth = chain_scene(dir, "truth.json", n, 1000.0, 2.0, "backward-euler");
    let frames = dir.join("frames");
    let out = stiff(&["run", s(&truth), "--dt", "0.01", "--t-end", "0.5", "--frames", s(&frames), "--fps", "100"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    frames
}

#[test]
fn fit_recovers_stiffness_and_damping_from_frames_of_a_run() {
    let dir = scratch("recover");
    let frames = record(&dir, 8);
    let start = chain_scene(&dir, "start.json", 8, 2000.0, 1.0, "backward-euler");
    let args = ["fit", s(&start), "--target", s(&frames), "--params", "springs.stiffness,springs.damping", "--dt"];
    let out = stiff(&[&args[..], &["0.01", "--json"]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((doc["frames"].as_u64(), doc["steps"].as_u64()), (Some(51), Some(50)));
    let value = |j: usize| doc["parameters"][j]["value"].as_f64().unwrap();
    let (k, kd) = (value(0), value(1));
    assert!((k / 1000.0 - 1.0).abs() < 0.01, "k = {k}");
    assert!((kd / 2.0 - 1.0).abs() < 0.01, "k_d = {kd}");
    for j in 0..2 {
        assert!(doc["parameters"][j]["standard_error"].as_f64().unwrap().is_finite());
    }
    assert!(doc["loss"].as_f64().unwrap() < 1e-6 * doc["initial_loss"].as_f64().unwrap());
    assert_eq!(doc["history"].as_array().unwrap().len() as u64, doc["evaluations"].as_u64().unwrap());
    // The table names the parameters with their standard errors and the work.
    let out = stiff(&[&args[..], &["0.01"]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    for needle in ["springs.stiffness", "springs.damping", "std. error", "gradient evaluations", "loss history"] {
        assert!(table.contains(needle), "{needle} missing from:\n{table}");
    }
}

/// Runs `stiff fit ARGS`, expects exit status 1 and `needle` in stderr.
fn fails(args: &[&str], needle: &str) {
    let out = stiff(args);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stiff {args:?}: status {:?}, stderr {err}", out.status);
    assert!(err.contains(needle), "stiff {args:?}: `{needle}` not in: {err}");
}

#[test]
fn bad_targets_parameters_and_integrators_fail_with_clear_errors() {
    let dir = scratch("bad");
    let frames = record(&dir, 6);
    let scene = chain_scene(&dir, "start.json", 6, 2000.0, 1.0, "backward-euler");
    let fit = |target: &Path, params: &str, extra: &[&str]| -> Vec<String> {
        let dt = if extra.contains(&"--dt") { [].as_slice() } else { ["--dt", "0.01"].as_slice() };
        let mut v: Vec<String> = ["fit", s(&scene), "--target", s(target), "--params", params]
            .iter()
            .chain(dt)
            .map(|a| a.to_string())
            .collect();
        v.extend(extra.iter().map(|a| a.to_string()));
        v
    };
    let run = |v: Vec<String>, needle: &str| fails(&v.iter().map(String::as_str).collect::<Vec<_>>(), needle);
    let p = "springs.stiffness";

    // The valid names are listed when one is wrong.
    run(fit(&frames, "springs.stifness", &[]), "valid names for this scene: springs.stiffness, springs.damping");
    run(fit(&frames, "ropes.stiffness", &[]), "no force has this label");
    run(fit(&frames, ",", &[]), "names no parameter");
    // The scene's integrator has no adjoint.
    let rk4 = chain_scene(&dir, "rk4.json", 6, 2000.0, 1.0, "rk4");
    fails(&["fit", s(&rk4), "--target", s(&frames), "--params", p], "has no discrete adjoint");
    // Steps that do not land on the frame times; a step limit.
    run(fit(&frames, p, &["--dt", "0.003"]), "not on the step grid");
    run(fit(&frames, p, &["--max-steps", "10"]), "above the limit of 10");
    // A scene with more particles than the frames.
    let eight = chain_scene(&dir, "eight.json", 8, 2000.0, 1.0, "backward-euler");
    fails(
        &["fit", s(&eight), "--target", s(&frames), "--params", p, "--dt", "0.01"],
        "6 particles, but the scene has 8",
    );
    // Missing, empty and oversized targets.
    run(fit(&dir.join("nowhere"), p, &[]), "nowhere");
    run(fit(&dir, p, &[]), "no frame_NNNNN.ply files");
    run(fit(&frames, p, &["--max-frame-bytes", "64"]), "above the limit of 64 bytes per frame");
    run(fit(&frames, p, &["--max-frames", "3"]), "more than 3 frame files");
    // Hostile frames: NaN coordinates, binary junk, a header out of range.
    let ply = std::fs::read_to_string(frames.join("frame_00002.ply")).unwrap();
    let first_vertex = ply.lines().position(|l| l == "end_header").unwrap() + 2;
    let mut lines: Vec<String> = ply.lines().map(str::to_string).collect();
    let mut words: Vec<&str> = lines[first_vertex].split_whitespace().collect();
    words[0] = "NaN";
    lines[first_vertex] = words.join(" ");
    let bad = scratch("bad-frames");
    let cases: [(&str, Vec<u8>, &str); 3] = [
        ("nan", lines.join("\n").into_bytes(), "position of particle 1 is NaN"),
        ("binary", vec![0x89, b'P', b'N', b'G', 0, 0xff], "not text"),
        (
            "count",
            ply.replacen("element vertex 6", "element vertex 99999999999999999999", 1).into_bytes(),
            "element count",
        ),
    ];
    for (what, bytes, needle) in cases {
        let _ = std::fs::remove_dir_all(&bad);
        std::fs::create_dir_all(&bad).unwrap();
        std::fs::write(bad.join("frame_00000.ply"), bytes).unwrap();
        let v = fit(&bad, p, &[]);
        let out = stiff(&v.iter().map(String::as_str).collect::<Vec<_>>());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{what}: {err}");
        assert!(err.contains(needle), "{what}: `{needle}` not in {err}");
    }
}
