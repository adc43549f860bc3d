//! Frames of a simulation for outside viewers: a per-frame OBJ and PLY sequence (Blender,
//! MeshLab) and a VTK PolyData series with a `.pvd` index (ParaView), with velocities, kinetic
//! energy and particle kinds as point data and spring strain as cell data.
//!
//! [`FrameWriter`] records frames from any loop; [`FrameTopology`] says what to draw between
//! the particles (springs as edges, cloth cells as faces, contact obstacles), and
//! [`FrameTopology::of_scene`] reads it from a scene file. [`read_ply`] and [`read_pvd`] read
//! the files back (for `stiff render` and for tests).
//!
//! OBJ, PLY and the `.pvd` index are written here without dependencies; the `.vtp` PolyData
//! files are written with `vtkio` behind the optional feature `vtk` (off by default, so a
//! library user compiles no XML stack unless asked; the `stiff` CLI turns it on). Without the
//! feature, [`FrameFormats::ALL`] has `vtk: false` and asking for VTK is
//! [`FrameError::VtkDisabled`].
//!
//! ```
//! use stiff::frames::{FrameFormats, FrameTopology, FrameWriter};
//! use stiff::prelude::*;
//! use stiff::scene::library::{hanging_cloth, ClothOptions};
//! let scene = hanging_cloth(&ClothOptions::default().n(4));
//! let (mut sys, run) = scene.build::<3>().unwrap();
//! let dir = std::env::temp_dir().join(format!("stiff-frames-doc-{}", std::process::id()));
//! let mut frames = FrameWriter::create(&dir, FrameFormats::ALL, FrameTopology::of_scene(&scene)).unwrap();
//! let mut rk4 = Rk4::default();
//! frames.write(&mut sys).unwrap();
//! for _ in 0..3 {
//!     sys.run_until(&mut rk4, run.dt, sys.time() + 0.01, |_, _| {}).unwrap();
//!     frames.write(&mut sys).unwrap();
//! }
//! assert_eq!(frames.frames(), 4);
//! assert!(dir.join("frame_00003.ply").exists());
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```
//!
//! Not covered: particles whose number changes between frames are written frame by frame
//! (each file is self-contained), but edges then refer to the current numbering.

mod error;
mod frame;
mod obj;
mod ply;
mod pvd;
mod topology;
#[cfg(feature = "vtk")]
mod vtk;
mod writer;

pub use error::FrameError;
pub use frame::{Frame, KIND_FREE, KIND_KINEMATIC, KIND_PINNED};
pub use obj::write_obstacles_obj;
pub(crate) use ply::parse_ply;
pub use ply::{read_ply, write_ply};
pub use pvd::{read_pvd, write_pvd, PvdEntry};
pub use topology::{Edge, FrameTopology, ObstacleShape};
#[cfg(feature = "vtk")]
pub use vtk::write_vtp;
pub use writer::{FrameFormats, FrameWriter};
