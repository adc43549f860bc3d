//! Scene files: generators round-trip through JSON, scenes build with the expected particles,
//! springs and masses, and every kind of bad input is rejected with its own error naming the
//! JSON path and the line of the file.

use stiff::prelude::*;
use stiff::scene::library::{
    hanging_cloth, jelly_cube, oscillator_bank, stiff_chain, BankOptions, ChainOptions, ClothOptions, JellyOptions,
    StandardScene,
};
use stiff::scene::{load_str, ForceSpec, SceneErrorKind};
use stiff::scene::{RunSettings, SceneError, SceneFile};
use stiff::state::ParticleKind;

const BASE: &str = r#"{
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

/// BASE with the first occurrence of `from` replaced by `to`.
fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "BASE has no {from:?}");
    BASE.replacen(from, to, 1)
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    1 + text.lines().position(|l| l.contains(needle)).expect("needle in text")
}

fn error_of(text: &str) -> SceneError {
    load_str(text).err().expect("the scene must be rejected")
}

/// The error is at `path`, names it in its message, and (when given) points at `line`.
fn assert_at(err: &SceneError, path: &str, line: Option<usize>) {
    assert_eq!(err.path().to_string(), path, "{err}");
    assert!(err.to_string().starts_with(path), "{err}");
    if let Some(line) = line {
        let loc = err.location().unwrap_or_else(|| panic!("no location in {err}"));
        assert_eq!(loc.line, line, "{err}");
        assert!(err.to_string().contains(&format!("line {line}")), "{err}");
    }
}

fn small_scenes() -> Vec<(&'static str, SceneFile)> {
    vec![
        ("cloth", hanging_cloth(&ClothOptions::default().n(5))),
        ("chain 3D", stiff_chain(&ChainOptions::default().n(6))),
        ("chain 2D", stiff_chain(&ChainOptions::default().n(6).dimension(2))),
        ("jelly", jelly_cube(&JellyOptions::default().m(3))),
        ("bank 3D", oscillator_bank(&BankOptions::default().n(5))),
        ("bank 2D", oscillator_bank(&BankOptions::default().n(5).dimension(2))),
    ]
}

fn springs_of(scene: &SceneFile) -> usize {
    scene
        .forces
        .iter()
        .map(|f| match f {
            ForceSpec::Springs(s) => s.springs.len(),
            _ => 0,
        })
        .sum()
}

#[test]
fn every_generator_round_trips_through_json() {
    for (name, scene) in small_scenes() {
        let text = scene.to_json_string();
        let parsed = SceneFile::from_json_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        // ryu writes the shortest decimal that round-trips and serde_json's float_roundtrip
        // feature parses it back exactly, so equality is exact.
        assert_eq!(parsed, scene, "{name}");
        let compact = serde_json::to_string(&scene).unwrap();
        assert_eq!(SceneFile::from_json_str(&compact).unwrap(), scene, "{name} (compact JSON)");
        let built = load_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(built.dimension(), scene.dimension, "{name}");
        assert_eq!(built.run_settings().integrator.name(), scene.run.integrator, "{name}");
    }
}

#[test]
fn every_standard_scene_builds() {
    for &kind in StandardScene::ALL {
        let scene = kind.scene(Some(3));
        assert_eq!(StandardScene::from_name(kind.name()), Some(kind));
        scene.build_dyn().unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
    }
}

#[test]
fn cloth_has_the_expected_particles_springs_and_masses() {
    let n = 8;
    let scene = hanging_cloth(&ClothOptions::default().n(n));
    assert_eq!(springs_of(&scene), 2 * n * (n - 1) + 2 * (n - 1) * (n - 1) + 2 * n * (n - 2));
    let (mut sys, run) = scene.build::<3>().unwrap();
    assert_eq!(sys.len(), n * n);
    assert_eq!(sys.model().forces().len(), 3, "springs, gravity, drag");
    for (p, kind) in sys.model().kinds().iter().enumerate() {
        let pinned = p == n * (n - 1) || p == n * n - 1;
        assert_eq!(matches!(kind, ParticleKind::Pinned), pinned, "particle {p}");
        if !pinned {
            assert_eq!(sys.model().masses()[p], 1.0 / (n * n) as f64);
        }
    }
    // Rest lengths are the initial distances and the cloth lies at z = 0: every spring and
    // gravity term is exactly zero.
    assert_eq!(sys.energy().potential, 0.0);
    assert_eq!(run.integrator, IntegratorKind::SymplecticEuler);
    assert!(run.dt > 0.0 && run.t_end == 1.0);
}

#[test]
fn chain_jelly_and_bank_have_the_expected_structure() {
    let (chain, _) = stiff_chain(&ChainOptions::default().n(10)).build::<3>().unwrap();
    assert_eq!(chain.len(), 10);
    assert!(matches!(chain.model().kinds()[0], ParticleKind::Pinned));
    assert_eq!(chain.model().kinds().iter().filter(|k| k.is_free()).count(), 9);
    assert!(chain.model().masses()[1..].iter().all(|&m| m == 0.1));
    assert_eq!(chain.positions()[9], [1.0, 0.0, 0.0]);

    let m = 3;
    let jelly_scene = jelly_cube(&JellyOptions::default().m(m));
    assert_eq!(springs_of(&jelly_scene), 3 * m * m * (m - 1) + 6 * m * (m - 1) * (m - 1) + 4 * (m - 1).pow(3));
    let (jelly, _) = jelly_scene.build::<3>().unwrap();
    assert_eq!(jelly.len(), m * m * m);
    assert!(jelly.model().kinds().iter().all(|k| k.is_free()));
    // A spin about the centre of mass carries no linear momentum (round-off of 27 terms of 0.1).
    assert!(jelly.momentum().iter().all(|p| p.abs() < 1e-15), "{:?}", jelly.momentum());
    assert!(jelly.velocities().iter().any(|v| v.iter().any(|&c| c != 0.0)), "the jelly spins");

    let (bank, run) = oscillator_bank(&BankOptions::default().n(7).dimension(2)).build::<2>().unwrap();
    assert_eq!(bank.len(), 7);
    assert_eq!(bank.model().forces().len(), 1);
    assert_eq!(run.integrator, IntegratorKind::Rk4);
}

#[test]
fn hand_written_scene_builds_with_kinematic_paths() {
    let (mut sys, run) = SceneFile::from_json_str(BASE).unwrap().build::<3>().unwrap();
    assert_eq!(sys.len(), 5);
    assert_eq!(sys.model().forces().len(), 5);
    assert_eq!(
        run,
        RunSettings { integrator: IntegratorKind::Rk4, dt: 0.001, t_end: 0.1, output_interval: Some(0.05) }
    );
    assert!(matches!(sys.model().kinds()[3], ParticleKind::Kinematic(_)));
    // Oscillating path: centre + a·sin(2πf t + φ), evaluated at t = 0 on the particle.
    assert_eq!(sys.positions()[4][0], 0.1 * 0.5f64.sin());
    let mut rk4 = run.integrator.build::<3>();
    sys.run_until(rk4.as_mut(), run.dt, run.t_end, |_, _| {}).unwrap();
    // Kinematic particles are snapped onto their paths after every step.
    let t = sys.time();
    assert_eq!(sys.positions()[3], [0.0, 1.0, t]);
    let expected = 0.1 * (2.0 * std::f64::consts::PI * 2.0 * t + 0.5).sin();
    assert_eq!(sys.positions()[4], [expected, 2.0, 0.0]);
    assert_eq!(sys.positions()[0], [0.0; 3], "pinned");
}

#[test]
fn zero_or_negative_mass_on_a_free_particle() {
    let text = with(r#""mass": 0.5}"#, r#""mass": 0.0}"#);
    let err = error_of(&text);
    assert!(matches!(*err.kind(), SceneErrorKind::InvalidMass { particle: 1, mass } if mass == 0.0), "{err}");
    assert_at(&err, "particles[1].mass", Some(5));

    let text = with(r#""mass": 0.25}"#, r#""mass": -2.0}"#);
    let err = error_of(&text);
    assert!(matches!(*err.kind(), SceneErrorKind::InvalidMass { particle: 2, mass } if mass == -2.0), "{err}");
    assert_at(&err, "particles[2].mass", Some(6));

    // The same mass on a pinned particle is fine: its mass is never used.
    load_str(&with(r#""pinned": true}"#, r#""pinned": true, "mass": 0.0}"#)).unwrap();
}

#[test]
fn missing_fields() {
    // A free particle without a mass (found by the builder).
    let err = error_of(&with(r#", "mass": 0.5}"#, "}"));
    assert!(matches!(err.kind(), SceneErrorKind::MissingField { field } if field == "mass"), "{err}");
    assert_at(&err, "particles[1]", Some(5));

    // A spring without its second endpoint (found by serde, on the spring's own line).
    let text = with(r#"{"i": 0, "j": 1, "stiffness": 100.0}"#, r#"{"i": 0, "stiffness": 100.0}"#);
    let err = error_of(&text);
    assert!(matches!(err.kind(), SceneErrorKind::MissingField { field } if field == "j"), "{err}");
    assert_at(&err, "forces[0].springs[0]", Some(line_of(&text, r#"{"i": 0, "stiffness""#)));

    // No run section at all.
    let text =
        with(",\n  \"run\": {\"integrator\": \"rk4\", \"dt\": 0.001, \"t_end\": 0.1, \"output_interval\": 0.05}", "");
    let err = error_of(&text);
    assert!(matches!(err.kind(), SceneErrorKind::MissingField { field } if field == "run"), "{err}");
    assert!(err.path().is_root());
    assert!(err.to_string().starts_with("missing field `run`"), "{err}");
}

#[test]
fn spring_endpoint_out_of_range() {
    let text = with(r#""j": 2, "stiffness": 200.0"#, r#""j": 9, "stiffness": 200.0"#);
    let err = error_of(&text);
    assert!(matches!(*err.kind(), SceneErrorKind::SpringEndpoint { spring: 1, particle: 9, n_particles: 5 }), "{err}");
    assert_at(&err, "forces[0].springs[1].j", Some(line_of(&text, r#""j": 9"#)));

    let text = with(r#"{"i": 2, "j": 3, "stiffness": 3.0}"#, r#"{"i": 7, "j": 3, "stiffness": 3.0}"#);
    let err = error_of(&text);
    assert!(matches!(*err.kind(), SceneErrorKind::SpringEndpoint { spring: 0, particle: 7, .. }), "{err}");
    assert_at(&err, "forces[1].springs[0].i", Some(line_of(&text, r#""i": 7"#)));

    let err = error_of(&with(r#""particle": 2"#, r#""particle": 5"#));
    assert!(matches!(*err.kind(), SceneErrorKind::AnchorParticle { anchor: 0, particle: 5, n_particles: 5 }), "{err}");
    assert_at(&err, "forces[2].anchors[0].particle", None);

    let err = error_of(&with(r#"{"i": 0, "j": 1,"#, r#"{"i": 1, "j": 1,"#));
    assert!(matches!(*err.kind(), SceneErrorKind::SelfSpring { spring: 0, particle: 1 }), "{err}");
    assert_at(&err, "forces[0].springs[0]", None);
}

#[test]
fn numbers_too_large_for_f64() {
    let text = with(r#""stiffness": 100.0"#, r#""stiffness": 1e999"#);
    let err = error_of(&text);
    assert!(matches!(err.kind(), SceneErrorKind::NumberOutOfRange { literal } if literal == "1e999"), "{err}");
    assert_at(&err, "forces[0].springs[0].stiffness", Some(line_of(&text, "1e999")));

    let text = with("[2.0, 0.0, 0.0]", "[2.0, -1e400, 0.0]");
    let err = error_of(&text);
    assert!(matches!(err.kind(), SceneErrorKind::NumberOutOfRange { literal } if literal == "-1e400"), "{err}");
    assert_at(&err, "particles[2].position[1]", Some(6));
}

#[test]
fn non_finite_numbers_from_rust() {
    let base = SceneFile::from_json_str(BASE).unwrap();

    let mut scene = base.clone();
    scene.particles[2].velocity.as_mut().unwrap()[1] = f64::NAN;
    let err = scene.build::<3>().err().unwrap();
    assert!(matches!(*err.kind(), SceneErrorKind::NonFinite { value } if value.is_nan()), "{err}");
    assert_at(&err, "particles[2].velocity[1]", None);
    // Located in the text the scene came from.
    assert_eq!(err.locate_in(BASE).location().map(|l| l.line), Some(6));

    let mut scene = base.clone();
    if let ForceSpec::Springs(s) = &mut scene.forces[0] {
        s.springs[1].stiffness = f64::INFINITY;
    }
    let err = scene.build::<3>().err().unwrap();
    assert!(matches!(*err.kind(), SceneErrorKind::NonFinite { value } if value == f64::INFINITY), "{err}");
    assert_at(&err, "forces[0].springs[1].stiffness", None);

    let mut scene = base;
    scene.run.dt = f64::NAN;
    let err = scene.build::<3>().err().unwrap();
    assert_at(&err, "run.dt", None);
}

#[test]
fn dimension_mismatch() {
    let err = error_of(&with("[2.0, 0.0, 0.0]", "[2.0, 0.0]"));
    assert!(matches!(*err.kind(), SceneErrorKind::DimensionMismatch { expected: 3, found: 2 }), "{err}");
    assert_at(&err, "particles[2].position", Some(6));

    let err = error_of(&with("[0.0, 0.0, -9.81]", "[0.0, -9.81]"));
    assert!(matches!(*err.kind(), SceneErrorKind::DimensionMismatch { expected: 3, found: 2 }), "{err}");
    assert_at(&err, "forces[3].g", None);

    let err = error_of(&with("[2.0, 0.0, -1.0]", "[2.0, 0.0, -1.0, 0.0]"));
    assert!(matches!(*err.kind(), SceneErrorKind::DimensionMismatch { expected: 3, found: 4 }), "{err}");
    assert_at(&err, "forces[2].anchors[0].anchor", None);

    let err = error_of(&with(r#""dimension": 3"#, r#""dimension": 2"#));
    assert!(matches!(*err.kind(), SceneErrorKind::DimensionMismatch { expected: 2, found: 3 }), "{err}");
    assert_at(&err, "particles[0].position", Some(4));

    let err = error_of(&with(r#""dimension": 3"#, r#""dimension": 4"#));
    assert!(matches!(*err.kind(), SceneErrorKind::UnsupportedDimension { dimension: 4 }), "{err}");
    assert_at(&err, "dimension", Some(2));

    let err = SceneFile::from_json_str(BASE).unwrap().build::<2>().err().unwrap();
    assert!(matches!(*err.kind(), SceneErrorKind::WrongDimension { file: 3, requested: 2 }), "{err}");
}

#[test]
fn unknown_integrator() {
    let err = error_of(&with(r#""integrator": "rk4""#, r#""integrator": "rk5""#));
    assert!(matches!(err.kind(), SceneErrorKind::UnknownIntegrator { name, .. } if name == "rk5"), "{err}");
    assert_at(&err, "run.integrator", Some(line_of(BASE, "\"run\"")));
    for kind in IntegratorKind::ALL {
        assert!(err.to_string().contains(kind.name()), "the message lists {}: {err}", kind.name());
    }
}

#[test]
fn step_size_and_end_time_must_be_positive() {
    let err = error_of(&with(r#""dt": 0.001"#, r#""dt": 0"#));
    assert!(matches!(*err.kind(), SceneErrorKind::NotPositive { value, .. } if value == 0.0), "{err}");
    assert_at(&err, "run.dt", Some(line_of(BASE, "\"run\"")));

    let err = error_of(&with(r#""t_end": 0.1"#, r#""t_end": -1"#));
    assert!(matches!(*err.kind(), SceneErrorKind::NotPositive { value, .. } if value == -1.0), "{err}");
    assert_at(&err, "run.t_end", None);

    let err = error_of(&with(r#""output_interval": 0.05"#, r#""output_interval": 0"#));
    assert_at(&err, "run.output_interval", None);
}

#[test]
fn typos_and_malformed_json() {
    let err = error_of(&with(r#""stiffness": 100.0"#, r#""stifness": 100.0"#));
    assert!(matches!(err.kind(), SceneErrorKind::UnknownField { field, .. } if field == "stifness"), "{err}");
    assert_at(&err, "forces[0].springs[0].stifness", Some(line_of(BASE, r#""i": 0, "j": 1"#)));

    let err = error_of(&with(r#""type": "gravity""#, r#""type": "gravty""#));
    assert!(err.to_string().contains("unknown force type `gravty`"), "{err}");
    assert_at(&err, "forces[3].type", Some(line_of(BASE, "gravity")));

    let err = error_of(&with(r#""type": "linear""#, r#""type": "circle""#));
    assert_at(&err, "particles[3].kinematic.type", Some(7));

    let err = error_of(&with(r#""frequency": 2.0"#, r#""frequency": 2.0, "freq": 1.0"#));
    assert!(matches!(err.kind(), SceneErrorKind::UnknownField { field, .. } if field == "freq"), "{err}");
    assert_at(&err, "particles[4].kinematic.freq", Some(8));

    let err = error_of(&with(r#""i": 0, "j": 1"#, r#""i": -1, "j": 1"#));
    assert!(matches!(*err.kind(), SceneErrorKind::Syntax { .. }), "{err}");
    assert_at(&err, "forces[0].springs[0].i", None);

    let err = error_of(&with(r#""stiffness": 5.0}]}"#, r#""stiffness": 5.0},]}"#));
    assert!(matches!(*err.kind(), SceneErrorKind::Syntax { .. }), "{err}");
    assert!(err.location().is_some(), "{err}");

    let err = error_of(&BASE[..BASE.len() / 2]);
    assert!(err.location().is_some(), "{err}");
}

#[test]
fn type_tag_need_not_come_first() {
    let text = with(r#"{"type": "gravity", "g": [0.0, 0.0, -9.81]}"#, r#"{"g": [0.0, 0.0, -9.81], "type": "gravity"}"#);
    let scene = SceneFile::from_json_str(&text).unwrap();
    assert_eq!(scene, SceneFile::from_json_str(BASE).unwrap());
    // Errors inside such an object are found after it has been read: the path is the force.
    let text =
        with(r#"{"type": "gravity", "g": [0.0, 0.0, -9.81]}"#, r#"{"gee": [0.0, 0.0, -9.81], "type": "gravity"}"#);
    let err = error_of(&text);
    assert!(err.to_string().contains("unknown field `gee`"), "{err}");
    assert_at(&err, "forces[3]", Some(line_of(&text, "gee")));
}

#[test]
fn contradictory_and_negative_settings() {
    let err = error_of(&with(
        r#""pinned": true}"#,
        r#""pinned": true, "kinematic": {"type": "linear", "velocity": [0.0, 0.0, 1.0]}}"#,
    ));
    assert!(matches!(*err.kind(), SceneErrorKind::Conflict { particle: 0, .. }), "{err}");
    assert_at(&err, "particles[0]", Some(4));

    let err = error_of(&with(r#""pinned": true}"#, r#""pinned": true, "velocity": [1.0, 0.0, 0.0]}"#));
    assert!(matches!(*err.kind(), SceneErrorKind::Conflict { particle: 0, .. }), "{err}");
    assert_at(&err, "particles[0].velocity", Some(4));

    let err = error_of(&with(r#""stiffness": 200.0"#, r#""stiffness": -200.0"#));
    assert!(matches!(*err.kind(), SceneErrorKind::Negative { value, .. } if value == -200.0), "{err}");
    assert_at(&err, "forces[0].springs[1].stiffness", None);

    let err = error_of(&with(r#""coefficient": 0.01"#, r#""coefficient": -0.01"#));
    assert_at(&err, "forces[4].coefficient", None);
}

#[test]
fn unreadable_file() {
    let missing = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-such-scene.json");
    let err = SceneFile::from_path(&missing).err().unwrap();
    assert!(matches!(*err.kind(), SceneErrorKind::Read { .. }), "{err}");
    assert!(err.to_string().contains("no-such-scene.json"), "{err}");
}
