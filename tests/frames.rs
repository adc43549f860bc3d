//! Frames (`stiff::frames`): the OBJ, PLY and VTK files written for a small cloth parse back
//! (OBJ by a parser written here, VTK by vtkio, PLY by `read_ply`) with the positions written,
//! and the `.pvd` index lists every frame with its time.

use std::path::{Path, PathBuf};

use stiff::frames::{
    read_ply, read_pvd, write_pvd, FrameError, FrameFormats, FrameTopology, FrameWriter, PvdEntry, KIND_FREE,
    KIND_PINNED,
};
use stiff::prelude::*;
use stiff::scene::library::{cloth_drape, hanging_cloth, ClothOptions, DrapeOptions};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stiff-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Vertices, lines and faces of an OBJ file, 0-based.
type Obj = (Vec<[f64; 3]>, Vec<[usize; 2]>, Vec<Vec<usize>>);

fn parse_obj(path: &Path) -> Obj {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut v, mut l, mut f) = (Vec::new(), Vec::new(), Vec::new());
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => v.push([w[1].parse().unwrap(), w[2].parse().unwrap(), w[3].parse().unwrap()]),
            Some(&"l") => l.push([w[1].parse::<usize>().unwrap() - 1, w[2].parse::<usize>().unwrap() - 1]),
            Some(&"f") => f.push(w[1..].iter().map(|s| s.parse::<usize>().unwrap() - 1).collect()),
            _ => {}
        }
    }
    (v, l, f)
}

/// Points and the named point data array of a `.vtp` file, read by vtkio.
#[cfg(feature = "vtk")]
fn parse_vtp(path: &Path, array: &str) -> (Vec<f64>, Vec<f64>, usize) {
    use vtkio::model::{Attribute, DataSet, VertexNumbers};
    let vtk = vtkio::Vtk::import(path).unwrap();
    let DataSet::PolyData { pieces, .. } = vtk.data else { panic!("{}: not PolyData", path.display()) };
    let piece = pieces.into_iter().next().unwrap().into_loaded_piece_data(None).unwrap();
    let points: Vec<f64> = piece.points.cast_into::<f64>().unwrap();
    let data = piece
        .data
        .point
        .iter()
        .find_map(|a| match a {
            Attribute::DataArray(d) if d.name == array => Some(d.data.clone().cast_into::<f64>().unwrap()),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no point data `{array}`"));
    let lines = match piece.lines {
        Some(VertexNumbers::XML { offsets, .. }) => offsets.len(),
        Some(VertexNumbers::Legacy { num_cells, .. }) => num_cells as usize,
        None => 0,
    };
    (points, data, lines)
}

#[test]
fn frames_of_a_small_cloth_parse_back_with_the_positions_written() {
    let n = 5;
    let scene = hanging_cloth(&ClothOptions::default().n(n));
    let topology = FrameTopology::of_scene(&scene);
    assert_eq!(topology.faces.len(), (n - 1) * (n - 1), "the grid's cells are found");
    let (mut sys, run) = scene.build::<3>().unwrap();
    let dir = temp_dir("frames");
    let mut writer = FrameWriter::create(&dir, FrameFormats::ALL, topology.clone()).unwrap();
    let mut rk4 = Rk4::default();
    let mut written = Vec::new();
    for k in 0..4 {
        if k > 0 {
            sys.run_until(&mut rk4, run.dt, 0.02 * k as f64, |_, _| {}).unwrap();
        }
        writer.write(&sys).unwrap();
        written.push((sys.time(), sys.positions().to_vec(), sys.velocities().to_vec()));
    }
    #[cfg(feature = "vtk")]
    {
        let index = read_pvd(&dir.join("frames.pvd")).unwrap();
        assert_eq!(index.len(), written.len(), "the .pvd lists every frame");
        for (k, (entry, (t, x, v))) in index.iter().zip(&written).enumerate() {
            assert_eq!(entry.time, *t, "frame {k}: time in the index");
            assert!(dir.join(&entry.file).exists(), "frame {k}: {} exists", entry.file.display());
            // VTK (vtkio's reader): positions, velocities and kinetic energies, one line per spring.
            let (points, velocity, lines) = parse_vtp(&dir.join(&entry.file), "velocity");
            let flat_x: Vec<f64> = x.iter().flatten().copied().collect();
            let flat_v: Vec<f64> = v.iter().flatten().copied().collect();
            assert_eq!(points, flat_x, "frame {k}: VTK positions");
            assert_eq!(velocity, flat_v, "frame {k}: VTK velocities");
            assert_eq!(lines, topology.edges.len());
            let (_, ke, _) = parse_vtp(&dir.join(&entry.file), "kinetic_energy");
            let (frame, _) = read_ply(&dir.join(format!("frame_{k:05}.ply"))).unwrap();
            assert_eq!(frame.kinetic_energy, ke, "frame {k}: VTK and PLY kinetic energies");
        }
    }
    for (k, (t, x, v)) in written.iter().enumerate() {
        // OBJ: positions exactly (shortest round-trip decimal), edges and faces.
        let (ov, ol, of) = parse_obj(&dir.join(format!("frame_{k:05}.obj")));
        assert_eq!(ov, *x, "frame {k}: OBJ positions");
        assert_eq!(ol.len(), topology.edges.len());
        assert_eq!(ol[0], [topology.edges[0].i, topology.edges[0].j]);
        assert_eq!(of, topology.faces);

        // PLY: everything, including kinds and strains.
        let (frame, read_topology) = read_ply(&dir.join(format!("frame_{k:05}.ply"))).unwrap();
        assert_eq!(frame.time, *t);
        assert_eq!(frame.positions, *x);
        assert_eq!(frame.velocities, *v);
        assert_eq!(read_topology.edges, topology.edges);
        // The cloth hangs from the corners of its edge y = 1.
        assert_eq!(frame.kinds[n * (n - 1)], KIND_PINNED);
        assert_eq!(frame.kinds[0], KIND_FREE);
        let total: f64 = frame.kinetic_energy.iter().sum();
        let kinetic = sys_kinetic(&scene, v);
        assert!((total - kinetic).abs() <= 1e-12 * kinetic.max(1e-300), "frame {k}: Σ ½mv² = K");
        if k == 0 {
            assert!(frame.strain.iter().all(|&s| s.abs() < 1e-15), "at rest length at t = 0");
        } else {
            assert!(frame.strain.iter().any(|&s| s > 0.0), "frame {k}: the falling cloth stretches");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn sys_kinetic(scene: &stiff::scene::SceneFile, v: &[[f64; 3]]) -> f64 {
    let (mut sys, _) = scene.build::<3>().unwrap();
    for (p, vel) in sys.state_mut().velocities_mut().iter_mut().zip(v) {
        *p = *vel;
    }
    sys.energy().kinetic
}

#[test]
fn obstacles_are_written_with_the_frames() {
    let scene = cloth_drape(&DrapeOptions::default().n(3));
    let topology = FrameTopology::of_scene(&scene);
    assert_eq!(topology.obstacles.len(), 2, "ground and sphere");
    let (sys, _) = scene.build::<3>().unwrap();
    let dir = temp_dir("obstacles");
    let mut writer =
        FrameWriter::create(&dir, FrameFormats { obj: false, ply: true, vtk: false }, topology.clone()).unwrap();
    writer.write(&sys).unwrap();
    let (_, read) = read_ply(&dir.join("frame_00000.ply")).unwrap();
    assert_eq!(read.obstacles, topology.obstacles);
    let (v, _, f) = parse_obj(&dir.join("obstacles.obj"));
    assert!(v.len() > 100 && f.len() > 100, "a sphere mesh and a ground square");
    assert!(!dir.join("frames.pvd").exists() && !dir.join("frame_00000.obj").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unreadable_ply_files_are_errors_with_the_line() {
    let dir = temp_dir("bad-ply");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.ply");
    for (text, line) in [
        ("not a ply\n", 1),
        ("ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n0 0 0\n", 8),
        ("ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n0 0 0\n0 3\n", 12),
        ("ply\nformat binary_little_endian 1.0\nend_header\n", 2),
    ] {
        std::fs::write(&path, text).unwrap();
        let err = read_ply(&path).unwrap_err().to_string();
        assert!(err.contains(&format!("bad.ply:{line}:")), "{text:?}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_pvd_index_round_trips_times_and_escaped_names() {
    let dir = temp_dir("pvd");
    std::fs::create_dir_all(&dir).unwrap();
    let entries = vec![
        PvdEntry { time: 0.0, file: PathBuf::from("frame_00000.vtp") },
        PvdEntry { time: 1.0 / 30.0, file: PathBuf::from("a&b \"<c>\".vtp") },
    ];
    write_pvd(&dir.join("x.pvd"), &entries).unwrap();
    assert_eq!(read_pvd(&dir.join("x.pvd")).unwrap(), entries, "times are shortest round-trip decimals");
    std::fs::write(dir.join("bad.pvd"), "<VTKFile type=\"PolyData\">").unwrap();
    assert!(matches!(read_pvd(&dir.join("bad.pvd")), Err(FrameError::Parse { line: 1, .. })));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Without the feature `vtk`, VTK frames are a typed error raised before any file is made.
#[cfg(not(feature = "vtk"))]
#[test]
fn vtk_frames_without_the_feature_are_a_typed_error() {
    assert!(!FrameFormats::ALL.vtk);
    let dir = temp_dir("novtk");
    let formats = FrameFormats { obj: false, ply: false, vtk: true };
    assert!(matches!(FrameWriter::create(&dir, formats, FrameTopology::default()), Err(FrameError::VtkDisabled)));
    assert!(!dir.exists());
}
