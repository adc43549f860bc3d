//! The contact penalty ψ(p): a C² function of the depth p into a contact layer.

/// Penalty energy of one particle at depth `p = δ − φ` into a contact layer of thickness δ
/// (φ: signed distance to the obstacle's surface), with stiffness k:
///
/// ψ(p) = 0 for p ≤ 0, k·p³/(6δ) for 0 < p ≤ δ, k·(δ²/6 + δ(p − δ)/2 + (p − δ)²/2) for p > δ;
/// ψ′(p) = k·p²/(2δ), then k·(p − δ/2); ψ″(p) = k·p/δ, then k.
///
/// The cubic start makes ψ, ψ′ and ψ″ continuous (C²): the force and its stiffness rise from 0
/// at the layer's outer edge φ = δ, so Newton sees a smooth problem (a plain quadratic penalty
/// ½k·max(0, δ − φ)² has a stiffness jump at φ = δ). Past the surface the penalty is the
/// quadratic ½k(p − δ/2)² + const, a spring of stiffness k.
///
/// **Penetration bound.** A particle pressed onto the obstacle by a normal load F ≥ 0 comes to
/// rest where ψ′(p) = F ([`ContactPenalty::rest_depth`]): p* = √(2δF/k) while F ≤ kδ/2, so it
/// stays *above* the surface (φ = δ − p* ≥ 0) whenever k ≥ 2F/δ; with a larger load it sinks
/// F/k − δ/2 below. For a resting cloth particle F = m·g.
///
/// (A smoothed penalty in the spirit of the C² barrier of IPC, Li et al. 2020, which unlike a
/// log barrier is finite everywhere: explicit schemes, line searches and Newton steps may cross
/// the surface without leaving the potential's domain.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPenalty {
    /// Stiffness k in N/m (ψ″ past the surface).
    pub stiffness: f64,
    /// Thickness δ > 0 of the contact layer in m: the force starts at distance δ from the surface.
    pub thickness: f64,
}

impl ContactPenalty {
    /// A penalty of stiffness `k` (N/m) acting within `thickness` (m) of the surface.
    pub fn new(stiffness: f64, thickness: f64) -> Self {
        Self { stiffness, thickness }
    }

    /// ψ(p), the energy at depth `p` in J.
    #[inline]
    pub fn energy(&self, p: f64) -> f64 {
        let (k, d) = (self.stiffness, self.thickness);
        if p <= 0.0 {
            0.0
        } else if p <= d {
            k * p * p * p / (6.0 * d)
        } else {
            let q = p - d;
            k * (d * d / 6.0 + 0.5 * d * q + 0.5 * q * q)
        }
    }

    /// ψ′(p), the magnitude of the contact force at depth `p` in N (pushing along the normal).
    #[inline]
    pub fn force(&self, p: f64) -> f64 {
        let (k, d) = (self.stiffness, self.thickness);
        if p <= 0.0 {
            0.0
        } else if p <= d {
            k * p * p / (2.0 * d)
        } else {
            k * (p - 0.5 * d)
        }
    }

    /// ψ″(p), the normal stiffness at depth `p` in N/m.
    #[inline]
    pub fn stiffness_at(&self, p: f64) -> f64 {
        let (k, d) = (self.stiffness, self.thickness);
        if p <= 0.0 {
            0.0
        } else if p <= d {
            k * p / d
        } else {
            k
        }
    }

    /// Depth p* at which the contact force balances a normal load `load` ≥ 0 (N): ψ′(p*) = F.
    pub fn rest_depth(&self, load: f64) -> f64 {
        let (k, d) = (self.stiffness, self.thickness);
        let load = load.max(0.0);
        if load <= 0.5 * k * d {
            (2.0 * d * load / k).sqrt()
        } else {
            load / k + 0.5 * d
        }
    }

    /// Signed distance φ = δ − p* from the surface at which a particle under the normal load
    /// `load` rests: the documented penetration bound (negative when it rests below the surface).
    pub fn rest_distance(&self, load: f64) -> f64 {
        self.thickness - self.rest_depth(load)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ψ′ and ψ″ against central differences of ψ and ψ′, across both joins (p = 0, p = δ).
    /// Step 1e-7·δ: truncation (h²/6)·ψ‴ ≤ 1e-14·k·δ, round-off ε·ψ/h ≲ 1e-9·k·δ; held to
    /// 1e-6·k·δ (force) and 1e-6·k (stiffness), far above both and far below a wrong term.
    #[test]
    fn derivatives_match_finite_differences() {
        let pen = ContactPenalty::new(2.0e3, 0.01);
        let h = 1e-7 * pen.thickness;
        for i in -20..=60 {
            let p = i as f64 * 0.05 * pen.thickness;
            let fd_force = (pen.energy(p + h) - pen.energy(p - h)) / (2.0 * h);
            let fd_stiff = (pen.force(p + h) - pen.force(p - h)) / (2.0 * h);
            assert!((fd_force - pen.force(p)).abs() <= 1e-6 * pen.stiffness * pen.thickness, "ψ′ at p = {p}");
            assert!((fd_stiff - pen.stiffness_at(p)).abs() <= 1e-6 * pen.stiffness, "ψ″ at p = {p}");
        }
    }

    #[test]
    fn rest_depth_balances_the_load() {
        let pen = ContactPenalty::new(1e3, 0.01);
        for load in [0.0, 1e-3, 1.0, 5.0, 20.0] {
            let p = pen.rest_depth(load);
            assert!((pen.force(p) - load).abs() <= 1e-12 * load.max(1.0), "load {load}");
        }
        // kδ/2 = 5 N is the largest load held above the surface.
        assert!(pen.rest_distance(5.0).abs() < 1e-15);
        assert!(pen.rest_distance(4.9) > 0.0 && pen.rest_distance(5.1) < 0.0);
    }
}
