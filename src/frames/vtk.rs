//! VTK XML PolyData (`.vtp`, written with vtkio; feature `vtk`).

use std::path::Path;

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
