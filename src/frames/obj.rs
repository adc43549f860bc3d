//! Wavefront OBJ: `v` lines for the particles, `l` lines for the edges, `f` lines for faces
//! (1-based); the time in a comment. OBJ has no point data: velocities and energies go to the
//! PLY and VTK files.

use std::fmt::Write as _;
use std::path::Path;

use super::error::FrameError;
use super::frame::Frame;
use super::topology::{FrameTopology, ObstacleShape};

/// Writes `frame` with `topology` as OBJ.
pub fn write_obj(path: &Path, frame: &Frame, topology: &FrameTopology) -> Result<(), FrameError> {
    let mut s = String::with_capacity(48 * (frame.len() + topology.edges.len()));
    let _ = writeln!(s, "# written by stiff\n# time {}\no particles", frame.time);
    for x in &frame.positions {
        let _ = writeln!(s, "v {} {} {}", x[0], x[1], x[2]);
    }
    for e in &topology.edges {
        let _ = writeln!(s, "l {} {}", e.i + 1, e.j + 1);
    }
    for f in &topology.faces {
        s.push('f');
        for i in f {
            let _ = write!(s, " {}", i + 1);
        }
        s.push('\n');
    }
    std::fs::write(path, s).map_err(FrameError::io(path))
}

/// Triangles of a UV sphere with `rings` × `segments` quads.
fn sphere_mesh(center: [f64; 3], radius: f64, rings: usize, segments: usize) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    for i in 0..=rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = std::f64::consts::TAU * j as f64 / segments as f64;
            v.push([
                center[0] + radius * theta.sin() * phi.cos(),
                center[1] + radius * theta.sin() * phi.sin(),
                center[2] + radius * theta.cos(),
            ]);
        }
    }
    let mut t = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b) = (i * segments + j, i * segments + (j + 1) % segments);
            let (c, d) = (a + segments, b + segments);
            t.push([a, c, b]);
            t.push([b, c, d]);
        }
    }
    (v, t)
}

/// Writes the obstacles as one OBJ mesh per obstacle: spheres as UV spheres, planes as a square
/// of side `plane_size` m centred at the plane's point.
pub fn write_obstacles_obj(path: &Path, obstacles: &[ObstacleShape], plane_size: f64) -> Result<(), FrameError> {
    let mut s = String::from("# obstacles written by stiff\n");
    let mut base = 1;
    for (k, o) in obstacles.iter().enumerate() {
        let (vertices, faces): (Vec<[f64; 3]>, Vec<[usize; 3]>) = match *o {
            ObstacleShape::Sphere { center, radius } => sphere_mesh(center, radius, 24, 48),
            ObstacleShape::Plane { normal: n, point: p } => {
                // Two tangents: any vector not parallel to n, orthogonalized.
                let a = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
                let d = a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
                let u: [f64; 3] = std::array::from_fn(|r| a[r] - d * n[r]);
                let lu = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                let u = u.map(|c| c / lu);
                let w = [n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]];
                let h = 0.5 * plane_size;
                let corner = |su: f64, sw: f64| std::array::from_fn(|r| p[r] + h * (su * u[r] + sw * w[r]));
                (
                    vec![corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)],
                    vec![[0, 1, 2], [0, 2, 3]],
                )
            }
        };
        let _ = writeln!(s, "o obstacle{k}");
        for v in &vertices {
            let _ = writeln!(s, "v {} {} {}", v[0], v[1], v[2]);
        }
        for f in &faces {
            let _ = writeln!(s, "f {} {} {}", f[0] + base, f[1] + base, f[2] + base);
        }
        base += vertices.len();
    }
    std::fs::write(path, s).map_err(FrameError::io(path))
}
