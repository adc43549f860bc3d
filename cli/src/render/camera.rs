//! A fixed perspective camera looking at a box from above and to the side.

/// View direction and field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSpec {
    /// Azimuth of the eye around the vertical axis in degrees (0: along +x).
    pub azimuth: f64,
    /// Elevation of the eye above the horizontal in degrees.
    pub elevation: f64,
    /// Vertical field of view in degrees.
    pub fov: f64,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self { azimuth: -60.0, elevation: 28.0, fov: 35.0 }
    }
}

/// A perspective camera: eye position, orthonormal view axes, focal length in pixels.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub eye: [f64; 3],
    /// Right, up and backward (towards the eye) axes.
    pub u: [f64; 3],
    pub v: [f64; 3],
    pub w: [f64; 3],
    pub focal: f64,
    pub width: usize,
    pub height: usize,
    /// Radius of the framed bounding sphere (the scene's length scale).
    pub radius: f64,
    pub target: [f64; 3],
    /// Screen offset (pixels) that centres the framed box.
    shift: (f64, f64),
}

pub fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = dot(&a, &a).sqrt();
    if l > 0.0 {
        a.map(|c| c / l)
    } else {
        a
    }
}

impl Camera {
    /// A camera of `width` × `height` pixels that frames the box [lo, hi] whole.
    pub fn framing(spec: &CameraSpec, lo: [f64; 3], hi: [f64; 3], width: usize, height: usize) -> Self {
        let target: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let radius = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt().max(1e-9) * 0.5;
        let (az, el) = (spec.azimuth.to_radians(), spec.elevation.to_radians());
        let w = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let u = normalize(cross(&[0.0, 0.0, 1.0], &w));
        let v = cross(&w, &u);
        let half = (0.5 * spec.fov).to_radians();
        // The narrower of the two fields of view must hold the bounding sphere.
        let aspect = width as f64 / height as f64;
        let half_narrow = if aspect < 1.0 { (half.tan() * aspect).atan() } else { half };
        let distance = radius / half_narrow.sin() * 1.02;
        let eye = std::array::from_fn(|k| target[k] + distance * w[k]);
        let focal = 0.5 * height as f64 / half.tan();
        let mut cam = Self { eye, u, v, w, focal, width, height, radius, target, shift: (0.0, 0.0) };
        // Zoom so the box's projected corners fill 90 % of the picture, centred.
        let corners: Vec<(f64, f64, f64)> = (0..8)
            .filter_map(|c| cam.project(&std::array::from_fn(|k| if c & (1 << k) != 0 { hi[k] } else { lo[k] })))
            .collect();
        if corners.len() == 8 {
            let (cx, cy) = (0.5 * width as f64, 0.5 * height as f64);
            let (x0, x1) =
                corners.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
            let (y0, y1) =
                corners.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
            let zoom = 0.9 / ((x1 - x0) / width as f64).max((y1 - y0) / height as f64).max(1e-9);
            cam.focal *= zoom;
            cam.shift = (cx - (0.5 * (x0 + x1) - cx) * zoom - cx, cy - (0.5 * (y0 + y1) - cy) * zoom - cy);
        }
        cam
    }

    /// Screen position (x right, y down, in pixels) and depth (distance along the view axis)
    /// of `p`; `None` behind the near plane or when not finite.
    pub fn project(&self, p: &[f64; 3]) -> Option<(f64, f64, f64)> {
        let q = [p[0] - self.eye[0], p[1] - self.eye[1], p[2] - self.eye[2]];
        let depth = -dot(&q, &self.w);
        if !depth.is_finite() || depth <= 1e-3 * self.radius || depth.is_nan() {
            return None;
        }
        let x = 0.5 * self.width as f64 + self.shift.0 + self.focal * dot(&q, &self.u) / depth;
        let y = 0.5 * self.height as f64 + self.shift.1 - self.focal * dot(&q, &self.v) / depth;
        (x.is_finite() && y.is_finite()).then_some((x, y, depth))
    }

    /// The unit ray from the eye through pixel centre (x, y), and the depth per unit length.
    pub fn ray(&self, x: f64, y: f64) -> ([f64; 3], f64) {
        let a = (x - 0.5 * self.width as f64 - self.shift.0) / self.focal;
        let b = (0.5 * self.height as f64 + self.shift.1 - y) / self.focal;
        let d = normalize(std::array::from_fn(|k| a * self.u[k] + b * self.v[k] - self.w[k]));
        (d, -dot(&d, &self.w))
    }
}
