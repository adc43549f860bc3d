use std::path::{Path, PathBuf};

use super::error::FrameError;
use super::frame::Frame;
use super::obj::{write_obj, write_obstacles_obj};
use super::ply::write_ply;
#[cfg(feature = "vtk")]
use super::pvd::{write_pvd, PvdEntry};
use super::topology::FrameTopology;
#[cfg(feature = "vtk")]
use super::vtk::write_vtp;
use crate::system::ParticleSystem;

/// Which files a [`FrameWriter`] writes per frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameFormats {
    /// `frame_NNNNN.obj` (positions, edges, faces).
    pub obj: bool,
    /// `frame_NNNNN.ply` (also velocities, kinetic energy, kinds, strain; read by `stiff render`).
    pub ply: bool,
    /// `frame_NNNNN.vtp` and the index `frames.pvd` (needs the feature `vtk`).
    pub vtk: bool,
}

impl FrameFormats {
    /// Every format compiled in: OBJ, PLY, and VTK when the feature `vtk` is on.
    pub const ALL: Self = Self { obj: true, ply: true, vtk: cfg!(feature = "vtk") };
}

/// Writes numbered frames into a directory: `frame_00000.{obj,ply,vtp}`, … and, for VTK, the
/// index `frames.pvd` (rewritten after every frame, so an interrupted run leaves a valid
/// series), plus `obstacles.obj` once when the topology has obstacles.
pub struct FrameWriter {
    dir: PathBuf,
    formats: FrameFormats,
    topology: FrameTopology,
    #[cfg(feature = "vtk")]
    entries: Vec<PvdEntry>,
    frames: usize,
}

impl FrameWriter {
    /// Creates `dir` (and its parents) and a writer into it. VTK without the feature `vtk` is
    /// [`FrameError::VtkDisabled`] (before anything is created).
    pub fn create(dir: &Path, formats: FrameFormats, topology: FrameTopology) -> Result<Self, FrameError> {
        if formats.vtk && !cfg!(feature = "vtk") {
            return Err(FrameError::VtkDisabled);
        }
        std::fs::create_dir_all(dir).map_err(FrameError::io(dir))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            formats,
            topology,
            #[cfg(feature = "vtk")]
            entries: Vec::new(),
            frames: 0,
        })
    }

    /// The topology drawn with every frame.
    pub fn topology(&self) -> &FrameTopology {
        &self.topology
    }

    /// Number of frames written.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes the current state of `sys` as the next frame.
    pub fn write<const D: usize>(&mut self, sys: &ParticleSystem<D>) -> Result<(), FrameError> {
        let frame = Frame::of_system(sys, &self.topology);
        self.write_frame(&frame)
    }

    /// Writes `frame` as the next frame (strains as given in the frame).
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), FrameError> {
        if self.frames == 0 && !self.topology.obstacles.is_empty() {
            let extent = frame.positions.iter().flatten().filter(|c| c.is_finite()).fold(1.0f64, |m, c| m.max(c.abs()));
            write_obstacles_obj(&self.dir.join("obstacles.obj"), &self.topology.obstacles, 4.0 * extent)?;
        }
        let stem = format!("frame_{:05}", self.frames);
        if self.formats.obj {
            write_obj(&self.dir.join(format!("{stem}.obj")), frame, &self.topology)?;
        }
        if self.formats.ply {
            write_ply(&self.dir.join(format!("{stem}.ply")), frame, &self.topology)?;
        }
        #[cfg(feature = "vtk")]
        if self.formats.vtk {
            let file = PathBuf::from(format!("{stem}.vtp"));
            write_vtp(&self.dir.join(&file), frame, &self.topology)?;
            self.entries.push(PvdEntry { time: frame.time, file });
            write_pvd(&self.dir.join("frames.pvd"), &self.entries)?;
        }
        self.frames += 1;
        Ok(())
    }
}
