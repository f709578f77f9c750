//! The energy ledger of a run: where the initial energy went.

/// Energy accounts, J.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ledger {
    /// Energy at the start (the scheme's conserved energy at step 0, plus bonds broken in it).
    pub initial_j: f64,
    /// Strain energy of intact bonds.
    pub strain_j: f64,
    /// Kinetic energy (½·u_{n−1}·M·u_n with half-step velocities).
    pub kinetic_j: f64,
    /// Removed by damping so far.
    pub damped_j: f64,
    /// Held by bonds at the moment they broke.
    pub broken_j: f64,
    /// Work done on the lattice by prescribed motion.
    pub external_j: f64,
}

impl Ledger {
    /// |E_strain + E_kin + E_damped + E_broken − E_0 − W_ext| / scale, with scale = E_0 (or the
    /// largest account when E_0 is zero).
    pub fn closure(&self) -> f64 {
        let scale = self.initial_j.abs().max(self.external_j.abs()).max(f64::MIN_POSITIVE);
        (self.strain_j + self.kinetic_j + self.damped_j + self.broken_j - self.initial_j - self.external_j).abs() / scale
    }
}
