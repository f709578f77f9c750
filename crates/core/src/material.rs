//! Bulk material and specimen constants, SI units throughout.

/// Isotropic linear elastic bulk material with a fracture toughness.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub e_pa: f64,
    /// Poisson's ratio ν of the bulk (the square lattice itself has ν = 0).
    pub nu: f64,
    /// Density ρ, kg/m³.
    pub rho_kg_m3: f64,
    /// Fracture toughness K_c, Pa·√m.
    pub kc_pa_sqrt_m: f64,
}

impl Material {
    /// The steel of Nilsson's strips (paper 3.1).
    pub const NILSSON_STEEL: Material = Material { e_pa: 196e9, nu: 0.3, rho_kg_m3: 7900.0, kc_pa_sqrt_m: 106e6 };

    /// Shear modulus G = E/(2(1+ν)), Pa.
    pub fn g_pa(&self) -> f64 {
        self.e_pa / (2.0 * (1.0 + self.nu))
    }

    /// Shear wave speed c2 = √(G/ρ), m/s.
    pub fn c2_m_s(&self) -> f64 {
        (self.g_pa() / self.rho_kg_m3).sqrt()
    }

    /// Plane-stress dilatational speed c_d = √(E/(ρ(1−ν²))), m/s.
    pub fn cd_m_s(&self) -> f64 {
        (self.e_pa / (self.rho_kg_m3 * (1.0 - self.nu * self.nu))).sqrt()
    }

    /// Check every constant is finite and in its domain.
    pub fn validate(&self) -> Result<(), crate::CoreError> {
        let bad = |k: &str, v: f64| crate::CoreError::Invalid(format!("material.{k} = {v} must be a positive finite number"));
        for (k, v) in [("E_pa", self.e_pa), ("rho_kg_m3", self.rho_kg_m3), ("kc_pa_sqrt_m", self.kc_pa_sqrt_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(k, v));
            }
        }
        if !(self.nu.is_finite() && self.nu > -1.0 && self.nu < 0.5) {
            return Err(crate::CoreError::Invalid(format!("material.nu = {} must lie in (-1, 0.5)", self.nu)));
        }
        Ok(())
    }
}

/// Freund's universal function A_I(v) for a mode-I crack in plane stress: γf/γ0 = A_I(v)
/// (Freund, Dynamic Fracture Mechanics, eq. 5.3.10), for the undamped continuum.
/// Returns +∞ at and above the Rayleigh speed.
pub fn freund_a_i(v_m_s: f64, m: &Material) -> f64 {
    let cs2 = m.g_pa() / m.rho_kg_m3;
    let cd2 = m.e_pa / (m.rho_kg_m3 * (1.0 - m.nu * m.nu));
    let x = v_m_s * v_m_s;
    if x / cs2 < 1e-4 {
        // D = 4 α_d α_s − (1+α_s²)² loses its digits as v → 0; first-order series:
        // D ≈ 2 (v²/c_s²) (1 − c_s²/c_d²), so A_I ≈ (1+ν)/(2(1 − c_s²/c_d²)) = 1 in plane stress.
        let k = cs2 / cd2;
        return (1.0 + m.nu) / (2.0 * (1.0 - k));
    }
    let ad = (1.0 - x / cd2).sqrt();
    let as_ = (1.0 - x / cs2).sqrt();
    let d = 4.0 * ad * as_ - (1.0 + as_ * as_).powi(2);
    if !(d > 0.0) {
        return f64::INFINITY;
    }
    (1.0 + m.nu) * x * ad / (cs2 * d)
}

/// c_R/c2 of an isotropic plane-stress solid of Poisson's ratio `nu` (−1 < ν ≤ 1, a lattice's
/// ν* up to 1 included): the root ξ in (0, 1) of the Rayleigh equation
/// (2 − ξ²)² = 4·√(1 − ξ²)·√(1 − ξ²·c2²/c1²), c1²/c2² = 2/(1 − ν) (c1 the plate's
/// longitudinal speed), by bisection to round-off. At ν = 1/3 (the plane-strain Poisson solid,
/// λ = μ) ξ² = 2 − 2/√3, ξ = 0.9194; at ν = 1 (c2/c1 → 0) ξ = 0.9553. NaN outside the range.
pub fn rayleigh_over_c2_plane_stress(nu: f64) -> f64 {
    if !(nu > -1.0 && nu <= 1.0) {
        return f64::NAN;
    }
    let k = 0.5 * (1.0 - nu); // c2²/c1²
    let f = |x: f64| {
        let x2 = x * x;
        (2.0 - x2).powi(2) - 4.0 * (1.0 - x2).sqrt() * (1.0 - x2 * k).sqrt()
    };
    // f > 0 near 1 (1 − 0 > 0) and f < 0 just above 0 (its expansion is −2(1 − k)·ξ² there).
    let (mut lo, mut hi) = (1e-6, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= f64::EPSILON {
            break;
        }
    }
    0.5 * (lo + hi)
}
