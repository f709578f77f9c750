//! The hammer study file (`kind = "hammer"`): the keys of the drop-hammer scene, paper values
//! as defaults, and its `--quick` variant.

use crate::scene_file::toml_error;
use crate::EnsembleError;
use brittle_core::hammer::HammerScene;
use crate::scene_file::AlphaKey;
use brittle_core::{Alpha, Material, TimeStep};
use serde::{Deserialize, Serialize};

/// Every key of a hammer study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HammerKeys {
    /// Must be "hammer".
    pub kind: String,
    /// What the study shows.
    pub description: String,
    /// Particles along the span (even, so mid-span falls between two columns).
    pub nx: usize,
    /// Δt as a fraction of Δt_crit.
    pub dt_fraction: f64,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// Simulated time limit, s.
    pub max_time_s: f64,
    /// Hammer mass, kg.
    pub hammer_mass_kg: f64,
    /// Impact velocity, m/s (negative: downwards).
    pub impact_velocity_m_s: f64,
    /// Notch depth over the beam height.
    pub notch_depth_over_h: f64,
    /// Fracture toughness, Pa·√m.
    pub kc_pa_sqrt_m: f64,
    /// `nx` of the quick variant.
    pub quick_nx: usize,
    /// Rotational inertia factor: m², or "physical".
    pub alpha: AlphaKey,
    /// Radius of the unbreakable zones at the hammer and the supports, in grid spacings.
    pub load_zone_spacings: f64,
    /// Sweep axes: any key above given as a list (see [`crate::sweep`]).
    #[serde(skip_serializing_if = "toml::Table::is_empty")]
    pub sweep: toml::Table,
}

impl Default for HammerKeys {
    fn default() -> Self {
        let d = HammerScene::default();
        HammerKeys {
            kind: "hammer".into(),
            description: String::new(),
            nx: d.nx,
            dt_fraction: 0.1,
            damping_rate_per_s: d.damping_rate_per_s,
            max_time_s: d.max_time_s,
            hammer_mass_kg: d.hammer_mass_kg,
            impact_velocity_m_s: d.impact_velocity_m_s,
            notch_depth_over_h: d.notch_depth_over_h,
            kc_pa_sqrt_m: d.material.kc_pa_sqrt_m,
            quick_nx: 110,
            alpha: AlphaKey::Number(1e-3),
            load_zone_spacings: d.load_zone_spacings,
            sweep: toml::Table::new(),
        }
    }
}

impl HammerKeys {
    /// Parse and check the file at `path`.
    pub fn parse(text: &str, path: &str) -> Result<HammerKeys, EnsembleError> {
        let k: HammerKeys = toml::from_str(text).map_err(|e| toml_error(path, text, e))?;
        for (key, v) in [
            ("dt_fraction", k.dt_fraction),
            ("max_time_s", k.max_time_s),
            ("hammer_mass_kg", k.hammer_mass_kg),
            ("notch_depth_over_h", k.notch_depth_over_h),
            ("kc_pa_sqrt_m", k.kc_pa_sqrt_m),
            ("load_zone_spacings", k.load_zone_spacings),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EnsembleError::bad(path, key, format!("{v} must be a positive finite number")));
            }
        }
        if k.dt_fraction > 1.0 {
            return Err(EnsembleError::bad(path, "dt_fraction", format!("{} is above the stability limit (at most 1)", k.dt_fraction)));
        }
        if !(k.damping_rate_per_s.is_finite() && k.damping_rate_per_s >= 0.0) {
            return Err(EnsembleError::bad(path, "damping_rate_per_s", "must be a finite number >= 0"));
        }
        if !k.impact_velocity_m_s.is_finite() {
            return Err(EnsembleError::bad(path, "impact_velocity_m_s", "must be finite"));
        }
        if k.notch_depth_over_h >= 0.9 {
            return Err(EnsembleError::bad(path, "notch_depth_over_h", "leaves no ligament"));
        }
        for (key, nx) in [("nx", k.nx), ("quick_nx", k.quick_nx)] {
            if nx < 20 || nx % 2 != 0 {
                return Err(EnsembleError::bad(path, key, format!("{nx} must be an even number of at least 20")));
            }
        }
        crate::sweep::Sweep::from_table(&k.sweep, path)?;
        k.alpha(path)?;
        Ok(k)
    }

    /// The rotational inertia meant by `alpha`.
    pub fn alpha(&self, path: &str) -> Result<Alpha, EnsembleError> {
        match &self.alpha {
            AlphaKey::Number(a) if a.is_finite() && *a > 0.0 => Ok(Alpha::Fixed(*a)),
            AlphaKey::Name(n) if n == "physical" => Ok(Alpha::Physical),
            other => Err(EnsembleError::bad(path, "alpha", format!("{other:?} must be a positive number of m² or \"physical\""))),
        }
    }

    /// The keys of sweep point `k` (every point checked like the file itself).
    pub fn at(&self, k: usize, path: &str) -> Result<HammerKeys, EnsembleError> {
        let sweep = crate::sweep::Sweep::from_table(&self.sweep, path)?;
        let mut base = self.clone();
        base.sweep = toml::Table::new();
        let mut keys = sweep.apply(&base, k, path)?;
        keys.sweep = toml::Table::new();
        let text = toml::to_string(&keys).map_err(|e| EnsembleError::bad(path, "sweep", e.to_string()))?;
        HammerKeys::parse(&text, path)
    }

    /// The core scene (quick: the coarse grid).
    pub fn scene(&self, quick: bool) -> HammerScene {
        let d = HammerScene::default();
        HammerScene {
            nx: if quick { self.quick_nx } else { self.nx },
            material: Material { kc_pa_sqrt_m: self.kc_pa_sqrt_m, ..d.material },
            notch_depth_over_h: self.notch_depth_over_h,
            hammer_mass_kg: self.hammer_mass_kg,
            impact_velocity_m_s: self.impact_velocity_m_s,
            damping_rate_per_s: self.damping_rate_per_s,
            time_step: TimeStep::FractionOfCritical(self.dt_fraction),
            max_time_s: self.max_time_s,
            alpha: self.alpha("").unwrap_or(d.alpha),
            load_zone_spacings: self.load_zone_spacings,
            ..d
        }
    }
}
