//! Reading a recorded motion for a fit ([`RecordedMotion`]): the frames [`FrameWriter`] writes
//! come back bit for bit on the run's step grid, and a bad or hostile directory is a typed
//! error, never a panic or an unbounded read.
//!
//! Oracle: the PLY frames store numbers in shortest round-trip form, so the positions read
//! must equal the simulated ones exactly (`==`, no tolerance), and a fit to them recovers the
//! recording's parameters.

use std::path::PathBuf;

use stiff::fit::{RecordedFrame, RecordedMotion, TargetError, TargetLimits};
use stiff::frames::{FrameFormats, FrameTopology, FrameWriter};
use stiff::gradient::{run_states, GradientRun, GradientScheme, TrajectoryLoss};
use stiff::prelude::*;
use stiff::state::State;

fn chain(k: f64, kd: f64) -> ParticleSystem<2> {
    let mut sys = ParticleSystem::<2>::new();
    let mut prev = sys.add_pinned([0.0, 0.0]).unwrap();
    let mut springs = HookeanSprings::new();
    for i in 1..5 {
        let p = sys.add_particle([0.3 * i as f64, 0.1 * i as f64], [0.0, 0.0], 0.1).unwrap();
        springs.add(HookeanSpring { i: prev, j: p, stiffness: k, rest_length: 0.3, damping: kd });
        prev = p;
    }
    sys.add_force(Box::new(springs)).unwrap();
    sys.add_force(Box::new(Gravity::earth_2d())).unwrap();
    sys
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stiff-fit-target-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes the states of a 20-step backward-Euler run at h = 0.01, every other one, as frames.
fn recorded(name: &str) -> (PathBuf, Vec<State<2>>) {
    let mut sys = chain(200.0, 0.8);
    let run = GradientRun::new(GradientScheme::BackwardEuler, 0.01, 20);
    let states = run_states(&mut sys, &run).unwrap();
    let dir = scratch(name);
    let mut w =
        FrameWriter::create(&dir, FrameFormats { obj: true, ply: true, vtk: false }, FrameTopology::default()).unwrap();
    for s in states.iter().step_by(2) {
        let mut frame_sys = chain(200.0, 0.8);
        *frame_sys.state_mut() = s.clone();
        w.write(&frame_sys).unwrap();
    }
    (dir, states)
}

#[test]
fn frames_written_by_the_frame_writer_read_back_exactly_on_the_step_grid() {
    let (dir, states) = recorded("exact");
    let motion = RecordedMotion::read_dir(&dir, &TargetLimits::default()).unwrap();
    assert_eq!((motion.frames().len(), motion.particles()), (11, 5));
    let sys = chain(400.0, 0.4);
    let (targets, steps) = motion.targets(&sys, 0.01, 1000).unwrap();
    assert_eq!(steps, 20);
    for (k, f) in targets.frames().iter().enumerate() {
        assert_eq!(f.step, 2 * k);
        assert_eq!(f.positions, states[2 * k].positions());
        assert_eq!(f.velocities.as_deref(), Some(states[2 * k].velocities()));
    }
    // The pinned particle 0 is not observed; the loss at the recorded states is exactly 0.
    assert_eq!(targets.particles(), &[1, 2, 3, 4]);
    for (n, s) in states.iter().enumerate() {
        assert_eq!(targets.term(n, s.t, s.positions(), s.velocities(), None), 0.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_directories_and_frames_are_typed_errors() {
    let limits = TargetLimits::default();
    let missing = std::env::temp_dir().join("stiff-fit-target-does-not-exist");
    assert!(matches!(RecordedMotion::read_dir(&missing, &limits), Err(TargetError::Io { .. })));
    let empty = scratch("empty");
    std::fs::write(empty.join("notes.txt"), "not a frame").unwrap();
    assert!(matches!(RecordedMotion::read_dir(&empty, &limits), Err(TargetError::NoFrames { .. })));

    let (dir, _) = recorded("limits");
    let e = RecordedMotion::read_dir(&dir, &limits.max_frames(5)).unwrap_err();
    assert!(matches!(e, TargetError::TooManyFrames { limit: 5, .. }), "{e}");
    let e = RecordedMotion::read_dir(&dir, &limits.max_frame_bytes(100)).unwrap_err();
    assert!(matches!(e, TargetError::FileTooLarge { limit: 100, .. }), "{e}");
    let e = RecordedMotion::read_dir(&dir, &limits.max_total_bytes(3000)).unwrap_err();
    assert!(matches!(e, TargetError::TotalTooLarge { limit: 3000, .. }), "{e}");

    // Off the grid, a planar scene with z ≠ 0 frames, another particle count, a step limit.
    let motion = RecordedMotion::read_dir(&dir, &limits).unwrap();
    let sys = chain(200.0, 0.8);
    assert!(matches!(motion.targets(&sys, 0.003, 1000), Err(TargetError::OffGrid { .. })));
    assert!(matches!(motion.targets(&sys, 0.01, 10), Err(TargetError::TooManySteps { limit: 10, .. })));
    assert!(matches!(motion.targets(&sys, f64::NAN, 10), Err(TargetError::InvalidStep { .. })));
    let mut bigger = chain(200.0, 0.8);
    bigger.add_particle([9.0, 9.0], [0.0, 0.0], 1.0).unwrap();
    let e = motion.targets(&bigger, 0.01, 1000).unwrap_err();
    assert!(matches!(e, TargetError::ParticleCount { expected: 6, found: 5, .. }), "{e}");
    let frame = |time: f64, z: f64| RecordedFrame {
        file: PathBuf::from("mem"),
        time,
        positions: vec![[0.0, 0.0, z]; 5],
        velocities: vec![[0.0; 3]; 5],
    };
    let planar = RecordedMotion::new(vec![frame(0.0, 0.5)]).unwrap();
    assert!(matches!(planar.targets(&sys, 0.01, 10), Err(TargetError::NotPlanar { particle: 0, .. })));

    // Frames in memory: non-finite values, times that do not increase, changing counts.
    let e = RecordedMotion::new(vec![frame(0.0, f64::NAN)]).unwrap_err();
    assert!(matches!(e, TargetError::NonFinite { particle: Some(0), quantity: "position", .. }), "{e}");
    let e = RecordedMotion::new(vec![frame(0.1, 0.0), frame(0.1, 0.0)]).unwrap_err();
    assert!(matches!(e, TargetError::TimeNotIncreasing { .. }), "{e}");
    let mut short = frame(0.2, 0.0);
    short.positions.pop();
    let e = RecordedMotion::new(vec![frame(0.1, 0.0), short]).unwrap_err();
    assert!(matches!(e, TargetError::ParticleCountChanges { first: 5, found: 4, .. }), "{e}");
    assert!(matches!(RecordedMotion::new(vec![]), Err(TargetError::NoFrames { .. })));

    // Hostile files: NaN in a frame, binary junk, a directory with a frame's name, a header
    // that declares more vertices than there are lines.
    let ply = std::fs::read_to_string(dir.join("frame_00001.ply")).unwrap();
    let hostile = scratch("hostile");
    let cases: [(&str, Option<String>); 4] = [
        ("nan", Some(ply.replacen("comment time 0.02", "comment time NaN", 1))),
        ("binary", None),
        ("directory", None),
        ("huge count", Some(ply.replacen("element vertex 5", "element vertex 18446744073709551615", 1))),
    ];
    for (what, text) in cases {
        let _ = std::fs::remove_dir_all(&hostile);
        std::fs::create_dir_all(&hostile).unwrap();
        let file = hostile.join("frame_00000.ply");
        match (what, text) {
            (_, Some(t)) => std::fs::write(&file, t).unwrap(),
            ("binary", None) => std::fs::write(&file, [0xffu8, 0xfe, 0, 1, 2]).unwrap(),
            _ => std::fs::create_dir(&file).unwrap(),
        }
        let e = RecordedMotion::read_dir(&hostile, &limits).unwrap_err();
        let ok = match what {
            "nan" => matches!(e, TargetError::NonFinite { quantity: "time", .. }),
            "binary" => matches!(e, TargetError::NotText { .. }),
            "directory" => matches!(e, TargetError::NotAFile { .. }),
            _ => matches!(e, TargetError::Frame { .. }),
        };
        assert!(ok, "{what}: {e}");
    }
    for d in [empty, dir, hostile] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
