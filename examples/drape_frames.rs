//! A cloth dropped onto a sphere on the ground, recorded from the program's own loop with
//! `stiff::frames::FrameWriter`: 30 frames per simulated second as OBJ and PLY (and VTK with
//! the feature `vtk`), ready for Blender, MeshLab, ParaView or `stiff render DIR --gif a.gif`.
//!
//! `cargo run --release --example drape_frames -- [n] [DIR]` (default 16, `drape-frames/`).

use stiff::frames::{FrameFormats, FrameTopology, FrameWriter};
use stiff::prelude::*;
use stiff::scene::library::Drape;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(16);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "drape-frames".into()));

    let drape = Drape::new(n);
    let mut sys = drape.build()?;
    let topology = FrameTopology::of_scene(&drape.scene());
    let mut frames = FrameWriter::create(&dir, FrameFormats::ALL, topology)?;
    let mut be = BackwardEuler::default();
    let (h, fps, t_end): (f64, f64, f64) = (1.0 / 30.0, 30.0, 3.0);

    frames.write(&sys)?;
    let mut stats = StepStats::default();
    for k in 1..=(t_end * fps) as usize {
        let frame_end = k as f64 / fps;
        while sys.time() < frame_end - 1e-9 {
            stats.accumulate(&sys.step(&mut be, h.min(frame_end - sys.time()))?);
        }
        frames.write(&sys)?;
    }
    let lowest = sys.positions().iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
    let e = sys.energy();
    println!(
        "{} frames of a {n}×{n} drape in {}; lowest particle z = {lowest:.4} m; K = {:.3e} J, U = {:.4} J; \
         {} Newton iterations",
        frames.frames(),
        dir.display(),
        e.kinetic,
        e.potential,
        stats.newton_iterations
    );
    Ok(())
}
