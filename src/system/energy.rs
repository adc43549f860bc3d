/// Energy of a particle system at one time.
///
/// `kinetic + potential + dissipated − external_work` stays equal to its initial value for an
/// exact integration; an integrator's numerical damping makes it fall, instability makes it rise.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyReport {
    /// Σ ½ m_i |v_i|² over free particles.
    pub kinetic: f64,
    /// Σ of the forces' potential energies (conservative parts).
    pub potential: f64,
    /// Energy removed by velocity-dependent non-conservative forces (dampers, drag) since t = 0:
    /// −∫ Σ f_nc·v dt over free and kinematic particles — their whole heat, 2∫R dt for linear
    /// dampers, including the part a kinematic driver supplies through a damper.
    pub dissipated: f64,
    /// Work done on the system since t = 0 by the other non-conservative forces (on free
    /// particles) and by kinematic particles through every interaction: −∫ Σ_kinematic f·v dt.
    pub external_work: f64,
}

impl EnergyReport {
    /// Mechanical energy `kinetic + potential`.
    pub fn mechanical(&self) -> f64 {
        self.kinetic + self.potential
    }

    /// The balance `kinetic + potential + dissipated − external_work` (conserved by the exact flow).
    pub fn balance(&self) -> f64 {
        self.kinetic + self.potential + self.dissipated - self.external_work
    }
}

/// `kinetic 0.0123 J, potential -4.5600 J, dissipated 0.2000 J, external work 0.0000 J,
/// balance -4.3477 J` (4 decimals, or the precision asked for: `{:.6}`).
impl std::fmt::Display for EnergyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = f.precision().unwrap_or(4);
        write!(
            f,
            "kinetic {:.p$} J, potential {:.p$} J, dissipated {:.p$} J, external work {:.p$} J, balance {:.p$} J",
            self.kinetic,
            self.potential,
            self.dissipated,
            self.external_work,
            self.balance()
        )
    }
}

/// Running integrals of dissipated power and external power (trapezoidal rule per step, so the
/// balance of an exact trajectory drifts by (h²/12)·[P′]₀ᵗ, the rule's leading error).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyLedger {
    /// Energy dissipated so far.
    pub dissipated: f64,
    /// External work so far.
    pub external_work: f64,
    /// (dissipated power, external power) at the current state, when known.
    pub(crate) power: Option<(f64, f64)>,
}
