//! Frames of a simulation for outside viewers: a per-frame OBJ and PLY sequence (Blender,
//! MeshLab) and a VTK PolyData series with a `.pvd` index (ParaView), with velocities, kinetic
//! energy and particle kinds as point data and spring strain as cell data.
//!
//! [`FrameWriter`] records frames from any loop; [`FrameTopology`] says what to draw between
//! the particles (springs as edges, cloth cells as faces, contact obstacles), and
//! [`FrameTopology::of_scene`] reads it from a scene file. [`read_ply`] and [`read_pvd`] read
//! the files back (for `stiff render` and for tests).
//!
//! ```
//! use stiff::frames::{FrameFormats, FrameTopology, FrameWriter};
//! use stiff::prelude::*;
//! use stiff::scene::library::{hanging_cloth, ClothOptions};
//! let scene = hanging_cloth(&ClothOptions { n: 4, ..Default::default() });
//! let (mut sys, run) = scene.build::<3>().unwrap();
//! let dir = std::env::temp_dir().join(format!("stiff-frames-doc-{}", std::process::id()));
//! let mut frames = FrameWriter::create(&dir, FrameFormats::ALL, FrameTopology::of_scene(&scene)).unwrap();
//! let mut rk4 = Rk4::default();
//! frames.write(&mut sys).unwrap();
//! for _ in 0..3 {
//!     sys.run_until(&mut rk4, run.dt, sys.time() + 0.01, |_, _| {}).unwrap();
//!     frames.write(&mut sys).unwrap();
//! }
//! assert_eq!(stiff::frames::read_pvd(&dir.join("frames.pvd")).unwrap().len(), 4);
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```
//!
//! Not covered: particles whose number changes between frames are written frame by frame
//! (each file is self-contained), but edges then refer to the current numbering.

mod error;
mod frame;
mod obj;
mod ply;
mod topology;
mod vtk;
mod writer;

pub use error::FrameError;
pub use frame::{Frame, KIND_FREE, KIND_KINEMATIC, KIND_PINNED};
pub use obj::write_obstacles_obj;
pub use ply::{read_ply, write_ply};
pub use topology::{Edge, FrameTopology, ObstacleShape};
pub use vtk::{read_pvd, write_pvd, write_vtp, PvdEntry};
pub use writer::{FrameFormats, FrameWriter};
