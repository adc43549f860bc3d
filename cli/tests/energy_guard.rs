//! `stiff run` with linearized backward Euler: a step that creates energy is refused by the
//! energy guard (issue 10, item 4), and the run exits non-zero naming t, h and the energies —
//! it used to exit 0 with the balance risen by 3.3e11 J.

use std::path::PathBuf;
use std::process::{Command, Output};

fn stiff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stiff")).args(args).output().expect("the stiff binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `stiff scene ARGS` written to a file in the test scratch directory.
fn generated(name: &str, args: &[&str]) -> PathBuf {
    let out = stiff(args);
    assert!(out.status.success(), "stiff {args:?}: {}", text(&out.stderr));
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-energy-guard");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, &out.stdout).unwrap();
    path
}

#[test]
fn a_linearized_run_that_creates_energy_exits_non_zero_with_the_guard_message() {
    let cloth = ["scene", "cloth", "--n", "16", "--stiffness", "1e12", "--integrator", "linearized-backward-euler"];
    let scene = generated("stiff-cloth-0.1.json", &[&cloth[..], &["--dt", "0.1"]].concat());
    let out = stiff(&["run", scene.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stdout));
    let err = text(&out.stderr);
    assert!(err.starts_with("error: ") && !err.contains("panicked"), "{err}");
    assert!(err.contains("failed after 10 halvings"), "{err}");
    assert!(err.contains("the unconverged step from t = ") && err.contains("with h = "), "{err}");
    assert!(err.contains("raised the energy balance") && err.contains("allowed up to"), "{err}");
}
