//! A palette-indexed picture with a depth buffer, and the primitives the frames are drawn
//! with: ray-cast planes and spheres, depth-tested triangles and lines, markers and text.

use super::camera::{dot, normalize, Camera};
use super::{font, palette};

/// Pixels (palette indices, row by row) and their depths.
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
    depth: Vec<f64>,
}

/// Direction the light comes from (upper left, in front), for Lambert shading.
const LIGHT: [f64; 3] = [-0.45, -0.55, 0.70];

impl Canvas {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            pixels: vec![palette::BACKGROUND; width * height],
            depth: vec![f64::INFINITY; width * height],
        }
    }

    #[inline]
    fn put(&mut self, x: i64, y: i64, depth: f64, color: u8) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let k = y as usize * self.width + x as usize;
        if depth <= self.depth[k] {
            self.depth[k] = depth;
            self.pixels[k] = color;
        }
    }

    /// A checkerboard on the plane n·x = n·p, squares of `square` m, out to `reach` m from the
    /// camera's target.
    pub fn plane(&mut self, cam: &Camera, normal: [f64; 3], point: [f64; 3], square: f64, reach: f64) {
        let n = normalize(normal);
        let a = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let t1 = normalize(std::array::from_fn(|k| a[k] - dot(&a, &n) * n[k]));
        let t2 = super::camera::cross(&n, &t1);
        let c = dot(&n, &point);
        for y in 0..self.height {
            for x in 0..self.width {
                let (d, depth_per_length) = cam.ray(x as f64 + 0.5, y as f64 + 0.5);
                let denom = dot(&n, &d);
                if denom.abs() < 1e-12 {
                    continue;
                }
                let t = (c - dot(&n, &cam.eye)) / denom;
                if t <= 0.0 {
                    continue;
                }
                let hit: [f64; 3] = std::array::from_fn(|k| cam.eye[k] + t * d[k]);
                let off: [f64; 3] = std::array::from_fn(|k| hit[k] - cam.target[k]);
                if dot(&off, &off) > reach * reach {
                    continue;
                }
                let (s1, s2) = ((dot(&hit, &t1) / square).floor() as i64, (dot(&hit, &t2) / square).floor() as i64);
                self.put(x as i64, y as i64, t * depth_per_length, palette::GROUND[((s1 + s2) & 1) as usize]);
            }
        }
    }

    /// A shaded sphere (drawn 2 % smaller than it is, so that flat faces of a cloth resting on
    /// it — chords of the curved surface — do not show it through).
    pub fn sphere(&mut self, cam: &Camera, center: [f64; 3], radius: f64) {
        let radius = 0.98 * radius;
        let light = normalize(LIGHT);
        let oc: [f64; 3] = std::array::from_fn(|k| cam.eye[k] - center[k]);
        let c = dot(&oc, &oc) - radius * radius;
        for y in 0..self.height {
            for x in 0..self.width {
                let (d, depth_per_length) = cam.ray(x as f64 + 0.5, y as f64 + 0.5);
                let b = dot(&oc, &d);
                let disc = b * b - c;
                if disc < 0.0 {
                    continue;
                }
                let t = -b - disc.sqrt();
                if t <= 0.0 {
                    continue;
                }
                let n = normalize(std::array::from_fn(|k| cam.eye[k] + t * d[k] - center[k]));
                let s = 0.15 + 0.85 * dot(&n, &light).max(0.0);
                self.put(x as i64, y as i64, t * depth_per_length, palette::shade(palette::SPHERE, s));
            }
        }
    }

    /// A flat-shaded triangle (two-sided Lambert) between projected vertices (x, y, depth);
    /// `normal` is its world normal.
    pub fn triangle(&mut self, p: [(f64, f64, f64); 3], normal: [f64; 3]) {
        let light = normalize(LIGHT);
        let s = 0.25 + 0.75 * dot(&normalize(normal), &light).abs();
        let color = palette::shade(palette::CLOTH, s);
        let (x0, x1) = (
            p.iter().map(|q| q.0).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.0).fold(f64::NEG_INFINITY, f64::max),
        );
        let (y0, y1) = (
            p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max),
        );
        let (x0, x1) = (x0.floor().max(0.0) as i64, x1.ceil().min(self.width as f64 - 1.0) as i64);
        let (y0, y1) = (y0.floor().max(0.0) as i64, y1.ceil().min(self.height as f64 - 1.0) as i64);
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        if area.abs() < 1e-12 || x1 < x0 || y1 < y0 {
            return;
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = ((p[1].0 - px) * (p[2].1 - py) - (p[2].0 - px) * (p[1].1 - py)) / area;
                let w1 = ((p[2].0 - px) * (p[0].1 - py) - (p[0].0 - px) * (p[2].1 - py)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                // 1/depth is affine in screen space under perspective.
                let inv = w0 / p[0].2 + w1 / p[1].2 + w2 / p[2].2;
                self.put(x, y, 1.0 / inv, color);
            }
        }
    }

    /// A depth-tested line `width` pixels wide, drawn `bias` in front of what it lies on
    /// (so edges on their own faces show); clipped to the picture.
    pub fn line(&mut self, a: (f64, f64, f64), b: (f64, f64, f64), color: u8, width: usize, bias: f64) {
        let Some((t0, t1)) = clip(a, b, self.width as f64, self.height as f64) else { return };
        let at =
            |t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1), 1.0 / (1.0 / a.2 + t * (1.0 / b.2 - 1.0 / a.2)));
        let (p, q) = (at(t0), at(t1));
        let steps = ((q.0 - p.0).abs().max((q.1 - p.1).abs()).ceil() as usize).max(1);
        let r = width as i64 / 2;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
            let depth = 1.0 / (1.0 / p.2 + t * (1.0 / q.2 - 1.0 / p.2)) - bias;
            for dy in -r..width as i64 - r {
                for dx in -r..width as i64 - r {
                    self.put(x.floor() as i64 + dx, y.floor() as i64 + dy, depth, color);
                }
            }
        }
    }

    /// A filled square of side `size` centred at (x, y), over everything.
    pub fn marker(&mut self, x: f64, y: f64, size: usize, color: u8) {
        let h = size as i64 / 2;
        for dy in -h..=h {
            for dx in -h..=h {
                self.put(x.round() as i64 + dx, y.round() as i64 + dy, f64::NEG_INFINITY, color);
            }
        }
    }

    /// `text` with its top-left corner at (x, y), over everything.
    pub fn text(&mut self, x: usize, y: usize, text: &str, scale: usize, color: u8) {
        font::rasterize(text, scale, |dx, dy| self.put((x + dx) as i64, (y + dy) as i64, f64::NEG_INFINITY, color));
    }

    /// Copies `other` into this canvas with its top-left corner at (x, y).
    pub fn blit(&mut self, other: &Canvas, x: usize, y: usize) {
        for row in 0..other.height.min(self.height.saturating_sub(y)) {
            let n = other.width.min(self.width.saturating_sub(x));
            let dst = (y + row) * self.width + x;
            self.pixels[dst..dst + n].copy_from_slice(&other.pixels[row * other.width..row * other.width + n]);
        }
    }

    /// A vertical line of `color` at column x.
    pub fn vertical(&mut self, x: usize, color: u8) {
        for y in 0..self.height {
            self.put(x as i64, y as i64, f64::NEG_INFINITY, color);
        }
    }
}

/// Liang–Barsky: the parameter range of segment a→b inside [−2, w + 2] × [−2, h + 2].
fn clip(a: (f64, f64, f64), b: (f64, f64, f64), w: f64, h: f64) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 + 2.0), (dx, w + 2.0 - a.0), (-dy, a.1 + 2.0), (dy, h + 2.0 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}
