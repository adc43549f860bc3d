//! One frame drawn with a fixed camera: obstacles, cloth faces, springs shaded by strain,
//! pinned and kinematic particles marked, a caption.

use stiff::frames::{Frame, FrameTopology, ObstacleShape, KIND_KINEMATIC, KIND_PINNED};

use super::camera::{cross, Camera, CameraSpec};
use super::canvas::Canvas;
use super::palette;

/// How frames are drawn.
#[derive(Clone, Debug)]
pub struct Style {
    /// Strain at which the spring colour saturates (red in tension, blue in compression).
    pub strain_scale: f64,
    /// Line width in pixels.
    pub line_width: usize,
    /// Text scale (font pixels per screen pixel side).
    pub text_scale: usize,
}

/// The box the camera frames: every finite particle of the frames whose own box stays within
/// 3× the first frame's size (later, exploded frames of a blown-up run do not zoom the camera
/// out), and the spheres among the obstacles. `None` without a finite point.
pub fn framing_box(frames: &[&Frame], obstacles: &[ObstacleShape]) -> Option<([f64; 3], [f64; 3])> {
    let bbox = |f: &Frame| -> Option<([f64; 3], [f64; 3])> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in f.positions.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo[0] <= hi[0]).then_some((lo, hi))
    };
    let size = |b: &([f64; 3], [f64; 3])| (0..3).map(|k| (b.1[k] - b.0[k]).powi(2)).sum::<f64>().sqrt();
    let first = frames.iter().find_map(|f| bbox(f))?;
    let limit = 3.0 * size(&first).max(1e-6);
    let (mut lo, mut hi) = first;
    for b in frames.iter().filter_map(|f| bbox(f)).filter(|b| size(b) <= limit) {
        for k in 0..3 {
            lo[k] = lo[k].min(b.0[k]);
            hi[k] = hi[k].max(b.1[k]);
        }
    }
    for o in obstacles {
        if let ObstacleShape::Sphere { center, radius } = o {
            for k in 0..3 {
                lo[k] = lo[k].min(center[k] - radius);
                hi[k] = hi[k].max(center[k] + radius);
            }
        }
    }
    Some((lo, hi))
}

/// The camera for frames in the box [lo, hi]: the default view from above and to the side, or
/// straight down the z-axis for planar scenes (z = 0 everywhere).
pub fn camera_for(lo: [f64; 3], hi: [f64; 3], width: usize, height: usize) -> Camera {
    let planar = lo[2] == 0.0 && hi[2] == 0.0;
    let spec = if planar {
        CameraSpec { azimuth: -90.0, elevation: 89.9, ..CameraSpec::default() }
    } else {
        CameraSpec::default()
    };
    Camera::framing(&spec, lo, hi, width, height)
}

/// A round checker size near a fifth of the scene's radius: 1, 2 or 5 × 10^k m.
fn checker(radius: f64) -> f64 {
    let x = (radius / 5.0).max(1e-9);
    let e = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * e).find(|&s| s <= x).unwrap_or(e)
}

/// Draws `frame` (with `topology`) seen by `cam`; `caption` lines go to the top left.
pub fn draw(frame: &Frame, topology: &FrameTopology, cam: &Camera, style: &Style, caption: &[String]) -> Canvas {
    let mut canvas = Canvas::new(cam.width, cam.height);
    for o in &topology.obstacles {
        match *o {
            ObstacleShape::Plane { normal, point } => {
                canvas.plane(cam, normal, point, checker(cam.radius), 4.0 * cam.radius)
            }
            ObstacleShape::Sphere { center, radius } => canvas.sphere(cam, center, radius),
        }
    }
    let projected: Vec<Option<(f64, f64, f64)>> = frame.positions.iter().map(|p| cam.project(p)).collect();
    let at = |i: usize| projected.get(i).copied().flatten();
    for face in &topology.faces {
        for k in 1..face.len().saturating_sub(1) {
            let (a, b, c) = (face[0], face[k], face[k + 1]);
            let (Some(pa), Some(pb), Some(pc)) = (at(a), at(b), at(c)) else { continue };
            let (xa, xb, xc) = (frame.positions[a], frame.positions[b], frame.positions[c]);
            let normal = cross(&std::array::from_fn(|r| xb[r] - xa[r]), &std::array::from_fn(|r| xc[r] - xa[r]));
            canvas.triangle([pa, pb, pc], normal);
        }
    }
    let bias = 0.01 * cam.radius;
    for (e, edge) in topology.edges.iter().enumerate() {
        let (Some(a), Some(b)) = (at(edge.i), at(edge.j)) else { continue };
        let strain = frame.strain.get(e).copied().unwrap_or(0.0);
        canvas.line(a, b, palette::strain(strain, style.strain_scale), style.line_width, bias);
    }
    let marker = 3 + 2 * style.line_width;
    for (i, p) in projected.iter().enumerate() {
        let Some((x, y, _)) = *p else { continue };
        match frame.kinds.get(i).copied() {
            Some(KIND_PINNED) => canvas.marker(x, y, marker, palette::INK),
            Some(KIND_KINEMATIC) => canvas.marker(x, y, marker, palette::KINEMATIC),
            _ if topology.edges.is_empty() => canvas.marker(x, y, 3, palette::DOT),
            _ => {}
        }
    }
    let line_height = (super::font::HEIGHT + 3) * style.text_scale;
    for (k, line) in caption.iter().enumerate() {
        canvas.text(8, 8 + k * line_height, line, style.text_scale, palette::INK);
    }
    canvas
}
