//! VTK XML PolyData (`.vtp`, written with vtkio) and the ParaView collection index (`.pvd`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use vtkio::model::{Attribute, Attributes, ByteOrder, DataSet, PolyDataPiece, Version, VertexNumbers, Vtk};

use super::error::FrameError;
use super::frame::Frame;
use super::topology::FrameTopology;

fn cells(lists: impl Iterator<Item = Vec<usize>>) -> Option<VertexNumbers> {
    let (mut connectivity, mut offsets) = (Vec::new(), Vec::new());
    for list in lists {
        connectivity.extend(list.iter().map(|&i| i as u64));
        offsets.push(connectivity.len() as u64);
    }
    (!offsets.is_empty()).then_some(VertexNumbers::XML { connectivity, offsets })
}

/// Writes `frame` as VTK XML PolyData: points, one vertex cell per particle (so ParaView shows
/// particles without springs), the edges as lines and the faces as polygons. Point data
/// `velocity` (3 components), `kinetic_energy`, `kind` (0 free, 1 pinned, 2 kinematic); cell
/// data `strain` (lines: (ℓ − L)/L; vertices and polygons: 0).
pub fn write_vtp(path: &Path, frame: &Frame, topology: &FrameTopology) -> Result<(), FrameError> {
    let n = frame.len();
    let points: Vec<f64> = frame.positions.iter().flatten().copied().collect();
    let velocity: Vec<f64> = frame.velocities.iter().flatten().copied().collect();
    let kinds: Vec<i32> = frame.kinds.iter().map(|&k| k as i32).collect();
    let mut strain = vec![0.0; n];
    strain.extend(topology.edges.iter().zip(frame.strain.iter().chain(std::iter::repeat(&0.0))).map(|(_, s)| *s));
    strain.extend(std::iter::repeat_n(0.0, topology.faces.len()));
    let piece = PolyDataPiece {
        points: points.into(),
        verts: cells((0..n).map(|i| vec![i])),
        lines: cells(topology.edges.iter().map(|e| vec![e.i, e.j])),
        polys: cells(topology.faces.iter().cloned()),
        strips: None,
        data: Attributes {
            point: vec![
                Attribute::vectors("velocity").with_data(velocity),
                Attribute::scalars("kinetic_energy", 1).with_data(frame.kinetic_energy.clone()),
                Attribute::scalars("kind", 1).with_data(kinds),
            ],
            cell: vec![Attribute::scalars("strain", 1).with_data(strain)],
        },
    };
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        title: format!("stiff frame at t = {}", frame.time),
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::inline(piece),
        file_path: None,
    };
    vtk.export(path).map_err(|e| FrameError::Vtk { file: path.to_path_buf(), message: e.to_string() })
}

/// One dataset of a `.pvd` collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Simulated time.
    pub time: f64,
    /// The file, relative to the `.pvd` file's directory.
    pub file: PathBuf,
}

/// Writes a ParaView collection listing `entries` (time steps and their files).
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> Result<(), FrameError> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            e.time,
            xml_escape(&e.file.to_string_lossy())
        );
    }
    s += "  </Collection>\n</VTKFile>\n";
    // Written to a temporary file and renamed, so that a reader never sees half an index.
    let tmp = path.with_extension("pvd.tmp");
    std::fs::write(&tmp, s).map_err(FrameError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(FrameError::io(path))
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = line.find(&key)? + key.len();
    let len = line[start..].find('"')?;
    Some(&line[start..start + len])
}

/// Reads the `DataSet` entries of a `.pvd` file written by [`write_pvd`] (one per line).
pub fn read_pvd(path: &Path) -> Result<Vec<PvdEntry>, FrameError> {
    let text = std::fs::read_to_string(path).map_err(FrameError::io(path))?;
    if !text.contains("type=\"Collection\"") {
        return Err(FrameError::parse(path, 1, "not a VTK Collection file"));
    }
    let mut entries = Vec::new();
    for (k, line) in text.lines().enumerate().filter(|(_, l)| l.contains("<DataSet")) {
        let bad = |m: &str| FrameError::parse(path, k + 1, m);
        let time = attribute(line, "timestep").and_then(|t| t.parse().ok()).ok_or_else(|| bad("no timestep"))?;
        let file = attribute(line, "file").ok_or_else(|| bad("no file"))?;
        let file = file.replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&");
        entries.push(PvdEntry { time, file: PathBuf::from(file) });
    }
    Ok(entries)
}
