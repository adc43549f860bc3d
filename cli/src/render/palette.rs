//! The fixed 256-colour palette every picture is drawn in: the rasterizer writes palette
//! indices, so PNGs are indexed and GIF frames need no colour quantization.

/// Background.
pub const BACKGROUND: u8 = 0;
/// The two squares of the ground's checkerboard.
pub const GROUND: [u8; 2] = [1, 2];
/// Black: pinned particles, text.
pub const INK: u8 = 3;
/// Kinematic particles.
pub const KINEMATIC: u8 = 4;
/// Particles drawn as dots (scenes without edges).
pub const DOT: u8 = 5;
/// Panel frame lines.
pub const FRAME: u8 = 6;
/// Shades in a ramp.
pub const SHADES: u8 = 32;
/// First index of the sphere's shades (dark to light).
pub const SPHERE: u8 = 8;
/// First index of the cloth faces' shades (dark to light).
pub const CLOTH: u8 = SPHERE + SHADES;
/// Levels of the strain colour map.
pub const STRAIN_LEVELS: u8 = 64;
/// First index of the strain colour map: compression (blue) through unstrained (grey) to
/// tension (red).
pub const STRAIN: u8 = CLOTH + SHADES;

fn lerp(a: [u8; 3], b: [u8; 3], s: f64) -> [u8; 3] {
    std::array::from_fn(|k| (a[k] as f64 + s * (b[k] as f64 - a[k] as f64)).round() as u8)
}

/// The palette as 256 RGB triples.
pub fn rgb() -> [[u8; 3]; 256] {
    let mut p = [[255u8; 3]; 256];
    p[BACKGROUND as usize] = [246, 246, 242];
    p[GROUND[0] as usize] = [206, 204, 196];
    p[GROUND[1] as usize] = [186, 184, 176];
    p[INK as usize] = [20, 20, 20];
    p[KINEMATIC as usize] = [0, 140, 60];
    p[DOT as usize] = [60, 60, 70];
    p[FRAME as usize] = [150, 150, 150];
    for k in 0..SHADES {
        let s = k as f64 / (SHADES - 1) as f64;
        p[(SPHERE + k) as usize] = lerp([38, 52, 80], [176, 196, 228], s);
        p[(CLOTH + k) as usize] = lerp([92, 64, 44], [240, 214, 176], s);
    }
    let half = (STRAIN_LEVELS / 2) as f64;
    for k in 0..STRAIN_LEVELS {
        let s = (k as f64 + 0.5 - half) / half; // −1 … 1
        p[(STRAIN + k) as usize] =
            if s < 0.0 { lerp([110, 110, 110], [20, 70, 220], -s) } else { lerp([110, 110, 110], [215, 30, 25], s) };
    }
    p
}

/// The palette flattened (R, G, B, R, …), as PNG and GIF want it.
pub fn flat() -> Vec<u8> {
    rgb().iter().flatten().copied().collect()
}

/// Index of a shade s ∈ [0, 1] in the ramp starting at `first`.
pub fn shade(first: u8, s: f64) -> u8 {
    first + (s.clamp(0.0, 1.0) * (SHADES - 1) as f64).round() as u8
}

/// Index of the strain colour for `strain` on a scale of ±`full` (saturating beyond).
pub fn strain(strain: f64, full: f64) -> u8 {
    let s = if strain.is_finite() && full > 0.0 { (strain / full).clamp(-1.0, 1.0) } else { 1.0 };
    let half = (STRAIN_LEVELS / 2) as f64;
    STRAIN + ((s * half + half).floor() as i64).clamp(0, STRAIN_LEVELS as i64 - 1) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_fit_and_strain_is_diverging() {
        assert!((STRAIN as usize + STRAIN_LEVELS as usize) <= 256);
        assert_eq!(strain(0.02, 0.01), STRAIN + STRAIN_LEVELS - 1);
        assert_eq!(strain(-0.02, 0.01), STRAIN);
        let p = rgb();
        let (t, c) = (p[strain(0.01, 0.01) as usize], p[strain(-0.01, 0.01) as usize]);
        assert!(t[0] > t[2] && c[2] > c[0], "tension red, compression blue");
    }
}
