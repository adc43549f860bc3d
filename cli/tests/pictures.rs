//! `stiff run --frames/--plot`, `stiff render` (PNG, GIF, side by side) and the streamed
//! `results.jsonl` of an interrupted `stiff bench`.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn stiff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stiff")).args(args).output().expect("the stiff binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pictures").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn scene(dir: &std::path::Path, args: &[&str]) -> String {
    let out = stiff(args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let path = dir.join("scene.json");
    std::fs::write(&path, &out.stdout).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn run_writes_frames_and_an_energy_plot_and_render_draws_them() {
    let dir = scratch("run");
    let file = scene(
        &dir,
        &["scene", "cloth", "--n", "5", "--integrator", "backward-euler", "--dt", "0.02", "--t-end", "0.2"],
    );
    let frames = dir.join("frames");
    let plot = dir.join("energy.svg");
    let out =
        stiff(&["run", &file, "--frames", frames.to_str().unwrap(), "--fps", "50", "--plot", plot.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let summary = text(&out.stdout);
    assert!(summary.contains("numerical    the scheme removed"), "{summary}");
    // 0.2 s at 50 frames per second: t = 0, 0.02, …, 0.2.
    let pvd = std::fs::read_to_string(frames.join("frames.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 11, "{pvd}");
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));

    let png = dir.join("png");
    let gif = dir.join("anim.gif");
    let out =
        stiff(&["render", frames.to_str().unwrap(), "--out", png.to_str().unwrap(), "--gif", gif.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let pngs = std::fs::read_dir(&png).unwrap().count();
    assert_eq!(pngs, 11);
    let header = std::fs::read(png.join("frame_00000.png")).unwrap();
    assert_eq!(&header[1..4], b"PNG");
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
}

#[test]
fn render_compares_integrators_side_by_side() {
    let dir = scratch("compare");
    let file = scene(
        &dir,
        &[
            "scene",
            "cloth",
            "--n",
            "6",
            "--stiffness",
            "1e6",
            "--integrator",
            "backward-euler",
            "--dt",
            "0.0333",
            "--t-end",
            "0.3",
        ],
    );
    let gif = dir.join("cmp.gif");
    let plot = dir.join("cmp.svg");
    let out = stiff(&[
        "render",
        &file,
        "--compare",
        "symplectic-euler",
        "--gif",
        gif.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
        "--width",
        "200",
        "--height",
        "150",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("symplectic-euler: stopped at"), "symplectic Euler blows up at this step: {err}");
    let bytes = std::fs::read(&gif).unwrap();
    // Logical screen width (little endian at offset 6): two panels side by side.
    assert_eq!(u16::from_le_bytes([bytes[6], bytes[7]]), 400);
    assert!(std::fs::read_to_string(&plot).unwrap().contains("blew up"));
}

#[test]
fn render_without_an_output_is_an_error() {
    let dir = scratch("no-output");
    let out = stiff(&["render", dir.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("nothing to write"));
}

#[test]
fn an_interrupted_bench_leaves_parseable_results() {
    let dir = scratch("bench");
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_stiff"))
        .args(["bench", "--case", "oscillator-bank", "--no-cache", "--quiet", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let jsonl = out.join("results.jsonl");
    let start = Instant::now();
    let complete = |path: &std::path::Path| std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count());
    // Wait for the reference and a few stability searches (bounded: the whole case finishes
    // too, in which case nothing is interrupted but the stream must still parse).
    while complete(&jsonl) < 3 && start.elapsed() < Duration::from_secs(300) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    let lines = stiff::bench::stream::read_jsonl(&jsonl).unwrap();
    assert!(lines.len() >= 3, "{} lines", lines.len());
    assert_eq!(lines[0]["phase"], "reference");
    assert_eq!(lines[0]["case"], "oscillator-bank");
    for l in &lines[1..] {
        let phase = l["phase"].as_str().unwrap();
        assert!(["stability", "work-precision", "tolerance-sweep", "energy", "suite"].contains(&phase), "{l}");
        if phase == "stability" {
            assert!(l["result"]["trials"].as_array().is_some_and(|t| !t.is_empty()), "{l}");
        }
    }
}
