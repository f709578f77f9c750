//! Kalthoff–Winkler files: the scene (`scene = "kalthoff-winkler"`, the benchmark's values as
//! defaults) and the study (`kind = "kalthoff-winkler"`: lattices × perturbation levels ×
//! realisations, the same seeded perturbations as the strip studies), its plan, and the angle
//! summary per lattice and level.

use crate::aggregate::{ci95, mean_sd};
use crate::perturb::{perturb, RealisationKey};
use crate::scene_file::{toml_error, AlphaKey};
pub use crate::scene_file::{scene_kind, SceneKind};
use crate::EnsembleError;
use brittle_core::kalthoff::{self as kw, KalthoffResult, KalthoffScene, Plate};
use brittle_core::system::BreakRule;
use brittle_core::{Alpha, CoreError, LatticeKind, MassRule, Material, Status, TimeStep};
use serde::{Deserialize, Serialize};

/// The plate (`[plate]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlateKeys {
    /// Extent in the impact direction, m.
    pub width_m: f64,
    /// Extent across it, m.
    pub height_m: f64,
    /// Thickness, m.
    pub thickness_m: f64,
    /// Notch length, m.
    pub notch_length_m: f64,
    /// Distance of each notch from the centre line, m.
    pub notch_offset_m: f64,
}

impl Default for PlateKeys {
    fn default() -> Self {
        PlateKeys { width_m: kw::PLATE_WIDTH_M, height_m: kw::PLATE_HEIGHT_M, thickness_m: kw::PLATE_THICKNESS_M, notch_length_m: kw::NOTCH_LENGTH_M, notch_offset_m: kw::NOTCH_OFFSET_M }
    }
}

/// `[material]` of a Kalthoff–Winkler scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KwMaterialKeys {
    /// Young's modulus, Pa.
    #[serde(rename = "E_pa")]
    pub e_pa: f64,
    /// Poisson's ratio.
    pub nu: f64,
    /// Density, kg/m³.
    pub rho_kg_m3: f64,
    /// Fracture toughness, Pa·√m.
    pub kc_pa_sqrt_m: f64,
}

impl Default for KwMaterialKeys {
    fn default() -> Self {
        let m = kw::MARAGING_STEEL;
        KwMaterialKeys { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m }
    }
}

/// Default grid: 200 spacings (square) or 115 cells (honeycomb, L ≈ 0.5 mm) across the
/// impact direction, both about 0.5 mm.
pub fn default_nx(kind: LatticeKind) -> usize {
    match kind {
        LatticeKind::Square | LatticeKind::Triangular => 201,
        LatticeKind::Honeycomb | LatticeKind::Voronoi | LatticeKind::File => 115,
    }
}

/// Every key of a Kalthoff–Winkler scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KalthoffKeys {
    /// "kalthoff-winkler".
    pub scene: SceneKind,
    /// "square" or "honeycomb".
    pub lattice: LatticeKind,
    /// Particles (square) or cells (honeycomb) across the impact direction.
    pub nx: Option<usize>,
    /// r̃Δ/l0 (or /L).
    pub perturbation: f64,
    /// The realisation's seed when perturbation > 0.
    pub seed: u64,
    /// Δt as a fraction of Δt_crit.
    pub dt_fraction: f64,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// Rotational inertia factor, m², or "physical".
    pub alpha: AlphaKey,
    /// Honeycomb beams per wall.
    pub wall_segments: u32,
    /// Honeycomb wall width over L.
    pub wall_width_over_l: f64,
    /// "cell" or "paper".
    pub mass_rule: MassRule,
    /// "energy-in-tension" (bonds at Ψ0 break when stretched) or "energy" (the paper's, any sign).
    pub break_rule: BreakRule,
    /// Speed of the struck edge, m/s.
    pub impact_velocity_m_s: f64,
    /// Simulated time, s.
    pub max_time_s: f64,
    /// Unstable above this ledger closure.
    pub ledger_bound: f64,
    /// The plate.
    pub plate: PlateKeys,
    /// The material.
    pub material: KwMaterialKeys,
}

impl Default for KalthoffKeys {
    fn default() -> Self {
        KalthoffKeys {
            scene: SceneKind::KalthoffWinkler,
            lattice: LatticeKind::Square,
            nx: None,
            perturbation: 0.0,
            seed: 1,
            dt_fraction: 0.1,
            damping_rate_per_s: 0.0,
            alpha: AlphaKey::Name("physical".into()),
            wall_segments: 1,
            wall_width_over_l: 0.1,
            mass_rule: MassRule::Cell,
            break_rule: BreakRule::EnergyInTension,
            impact_velocity_m_s: kw::IMPACT_VELOCITY_M_S,
            max_time_s: kw::DURATION_S,
            ledger_bound: 1e-3,
            plate: PlateKeys::default(),
            material: KwMaterialKeys::default(),
        }
    }
}

/// A Kalthoff–Winkler scene ready to run, with what its perturbation realised.
#[derive(Clone, Debug)]
pub struct BuiltKalthoff {
    /// The core scene.
    pub scene: KalthoffScene,
    /// Realised mean |Δ| in spacings.
    pub mean_displacement: f64,
    /// Rejected perturbation draws.
    pub rejected_draws: u32,
}

/// A core refusal as the file's error: a named value under its file key (the plate's under
/// `[plate]`), anything else under `fallback`.
fn core_bad(path: &str, fallback: &str, e: CoreError) -> EnsembleError {
    match e {
        CoreError::Bad { key, reason } if key.starts_with("notch_") => EnsembleError::bad(path, &format!("plate.{key}"), reason),
        CoreError::Bad { key, reason } => EnsembleError::bad(path, &key, reason),
        other => EnsembleError::bad(path, fallback, other.to_string()),
    }
}

impl KalthoffKeys {
    /// Parse TOML text; `path` names the file in errors.
    pub fn parse(text: &str, path: &str) -> Result<KalthoffKeys, EnsembleError> {
        let k: KalthoffKeys = toml::from_str(text).map_err(|e| toml_error(path, text, e))?;
        k.check(path)?;
        Ok(k)
    }

    /// Every value in range (before anything is built).
    pub fn check(&self, path: &str) -> Result<(), EnsembleError> {
        let (p, m) = (&self.plate, &self.material);
        for (k, v) in [
            ("plate.width_m", p.width_m),
            ("plate.height_m", p.height_m),
            ("plate.thickness_m", p.thickness_m),
            ("plate.notch_length_m", p.notch_length_m),
            ("plate.notch_offset_m", p.notch_offset_m),
            ("material.E_pa", m.e_pa),
            ("material.rho_kg_m3", m.rho_kg_m3),
            ("material.kc_pa_sqrt_m", m.kc_pa_sqrt_m),
            ("wall_width_over_l", self.wall_width_over_l),
            ("dt_fraction", self.dt_fraction),
            ("max_time_s", self.max_time_s),
            ("ledger_bound", self.ledger_bound),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EnsembleError::bad(path, k, format!("{v} must be a positive finite number")));
            }
        }
        if self.dt_fraction > 1.0 {
            return Err(EnsembleError::bad(path, "dt_fraction", format!("{} is above the stability limit (at most 1)", self.dt_fraction)));
        }
        if !(m.nu.is_finite() && m.nu > -1.0 && m.nu < 0.5) {
            return Err(EnsembleError::bad(path, "material.nu", format!("{} must lie in (-1, 0.5)", m.nu)));
        }
        if !(self.perturbation.is_finite() && self.perturbation >= 0.0) {
            return Err(EnsembleError::bad(path, "perturbation", format!("{} must be a finite number >= 0", self.perturbation)));
        }
        if !(self.damping_rate_per_s.is_finite() && self.damping_rate_per_s >= 0.0) {
            return Err(EnsembleError::bad(path, "damping_rate_per_s", format!("{} must be a finite number >= 0", self.damping_rate_per_s)));
        }
        if !(self.impact_velocity_m_s.is_finite() && self.impact_velocity_m_s != 0.0) {
            return Err(EnsembleError::bad(path, "impact_velocity_m_s", format!("{} must be finite and not zero", self.impact_velocity_m_s)));
        }
        if self.wall_segments < 1 || (self.lattice == LatticeKind::Square && self.wall_segments != 1) {
            return Err(EnsembleError::bad(path, "wall_segments", "must be 1 on square grids and at least 1 on honeycombs"));
        }
        let nx = self.nx.unwrap_or(default_nx(self.lattice));
        let (least, most) = match self.lattice {
            LatticeKind::Square => (21, 2001),
            LatticeKind::Honeycomb => (12, 1200),
            LatticeKind::Voronoi | LatticeKind::Triangular | LatticeKind::File => return Err(EnsembleError::bad(path, "lattice", "the built-in plate is square or honeycomb; a Voronoi or triangular plate is a specimen file")),
        };
        if !(least..=most).contains(&nx) {
            return Err(EnsembleError::bad(path, "nx", format!("{nx} must lie in {least}..={most} for a {} grid", self.lattice.name())));
        }
        self.alpha(path)?;
        Ok(())
    }

    /// The rotational inertia meant by `alpha`.
    pub fn alpha(&self, path: &str) -> Result<Alpha, EnsembleError> {
        match &self.alpha {
            AlphaKey::Number(a) if a.is_finite() && *a > 0.0 => Ok(Alpha::Fixed(*a)),
            AlphaKey::Name(n) if n == "physical" => Ok(Alpha::Physical),
            other => Err(EnsembleError::bad(path, "alpha", format!("{other:?} must be a positive number of m² or \"physical\""))),
        }
    }

    /// Build the core scene for realisation `key` (its level is `self.perturbation`).
    pub fn build(&self, path: &str, key: Option<RealisationKey>) -> Result<BuiltKalthoff, EnsembleError> {
        self.check(path)?;
        let (p, m) = (&self.plate, &self.material);
        let nx = self.nx.unwrap_or(default_nx(self.lattice));
        let plate = Plate { kind: self.lattice, nx, width_m: p.width_m, height_m: p.height_m, notch_length_m: p.notch_length_m, notch_offset_m: p.notch_offset_m, wall_width_over_l: self.wall_width_over_l };
        let (grid, notches) = plate.grid().map_err(|e| core_bad(path, "plate", e))?;
        let key = key.unwrap_or(RealisationKey { study_seed: self.seed, kind: self.lattice, level: self.perturbation, index: 0 });
        let drawn = perturb(&grid, self.perturbation, &key).map_err(|e| EnsembleError::bad(path, "perturbation", e))?;
        let scene = KalthoffScene {
            plate,
            grid: drawn.grid,
            notches,
            wall_segments: self.wall_segments,
            material: Material { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m },
            thickness_m: p.thickness_m,
            mass_rule: self.mass_rule,
            alpha: self.alpha(path)?,
            time_step: TimeStep::FractionOfCritical(self.dt_fraction),
            damping_rate_per_s: self.damping_rate_per_s,
            impact_velocity_m_s: self.impact_velocity_m_s,
            max_time_s: self.max_time_s,
            ledger_bound: self.ledger_bound,
            break_rule: match self.break_rule {
                BreakRule::Stress => return Err(EnsembleError::bad(path, "break_rule", "\"stress\" needs the walls' strength, which the Kalthoff–Winkler scene does not take: use \"energy\" or \"energy-in-tension\" here, or a specimen file")),
                r => r,
            },
            keep_final_state: false,
        };
        scene.validate().map_err(|e| core_bad(path, "scene", e))?;
        Ok(BuiltKalthoff { scene, mean_displacement: drawn.mean_displacement, rejected_draws: drawn.rejected_draws })
    }
}

/// `[quick]` of a Kalthoff–Winkler study.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KwQuickKeys {
    /// Square grid size.
    pub nx_square: Option<usize>,
    /// Honeycomb grid size.
    pub nx_honeycomb: Option<usize>,
    /// Realisations per perturbed level.
    pub realisations: Option<u32>,
    /// Levels.
    pub levels: Option<Vec<f64>>,
}

/// A Kalthoff–Winkler study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KalthoffStudy {
    /// Must be "kalthoff-winkler".
    pub kind: String,
    /// What the study shows.
    #[serde(default)]
    pub description: String,
    /// The study seed.
    pub seed: u64,
    /// Lattices.
    pub lattices: Vec<LatticeKind>,
    /// Perturbation levels (0: the regular grid, run once).
    pub levels: Vec<f64>,
    /// Realisations per perturbed level.
    pub realisations: u32,
    /// Square grid size (particles across the impact direction).
    pub nx_square: Option<usize>,
    /// Honeycomb grid size (cells across).
    pub nx_honeycomb: Option<usize>,
    /// The scene every run starts from.
    #[serde(default)]
    pub scene: KalthoffKeys,
    /// Overrides for `--quick`.
    #[serde(default)]
    pub quick: KwQuickKeys,
}

/// One planned Kalthoff–Winkler run.
#[derive(Clone, Debug, PartialEq)]
pub struct KwRun {
    /// `square-L0.04-R3`.
    pub id: String,
    /// Its keys (lattice, grid, level set).
    pub keys: KalthoffKeys,
    /// Its realisation.
    pub key: RealisationKey,
}

impl KalthoffStudy {
    /// Parse the file at `path` and check its keys (its values are checked by [`Self::plan`],
    /// which builds every plate).
    pub fn parse(text: &str, path: &str) -> Result<KalthoffStudy, EnsembleError> {
        let s: KalthoffStudy = toml::from_str(text).map_err(|e| toml_error(path, text, e))?;
        if s.kind != "kalthoff-winkler" {
            return Err(EnsembleError::bad(path, "kind", format!("\"{}\" is not kalthoff-winkler", s.kind)));
        }
        if let Some(scene) = text.parse::<toml::Table>().ok().and_then(|t| t.get("scene").and_then(|v| v.as_table().cloned())) {
            for (k, by) in [("perturbation", "levels"), ("lattice", "lattices"), ("nx", "nx_square and nx_honeycomb"), ("seed", "seed and the realisation index")] {
                if scene.contains_key(k) {
                    return Err(EnsembleError::bad(path, &format!("scene.{k}"), format!("is set for every run by the study's {by}, not in [scene]")));
                }
            }
        }
        Ok(s)
    }

    /// The `--quick` variant.
    pub fn quick(&self) -> KalthoffStudy {
        let mut s = self.clone();
        let q = &self.quick;
        s.nx_square = q.nx_square.or(s.nx_square);
        s.nx_honeycomb = q.nx_honeycomb.or(s.nx_honeycomb);
        s.realisations = q.realisations.unwrap_or(s.realisations);
        s.levels = q.levels.clone().unwrap_or(s.levels);
        s
    }

    /// The runs, every one checked (its grid built and perturbed, so a level that cannot keep
    /// the topology is refused before anything runs).
    pub fn plan(&self, path: &str) -> Result<Vec<KwRun>, EnsembleError> {
        if self.lattices.is_empty() {
            return Err(EnsembleError::bad(path, "lattices", "needs at least one lattice"));
        }
        if self.levels.is_empty() || self.levels.iter().any(|l| !(l.is_finite() && *l >= 0.0)) {
            return Err(EnsembleError::bad(path, "levels", "needs at least one level, each a finite number >= 0"));
        }
        if self.realisations == 0 {
            return Err(EnsembleError::bad(path, "realisations", "must be at least 1"));
        }
        let mut runs = Vec::new();
        for &kind in &self.lattices {
            let nx = match kind {
                LatticeKind::Square | LatticeKind::Triangular => self.nx_square,
                LatticeKind::Honeycomb | LatticeKind::Voronoi | LatticeKind::File => self.nx_honeycomb,
            };
            for &level in &self.levels {
                let n = if level == 0.0 { 1 } else { self.realisations };
                for index in 0..n {
                    let keys = KalthoffKeys { lattice: kind, nx, perturbation: level, seed: self.seed, ..self.scene.clone() };
                    let key = RealisationKey { study_seed: self.seed, kind, level, index };
                    keys.build(path, Some(key))?;
                    runs.push(KwRun { id: format!("{}-L{level}-R{index}", kind.name()), keys, key });
                }
            }
        }
        Ok(runs)
    }
}

/// One row of the angle summary: a lattice at a level.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AngleRow {
    /// Lattice.
    pub lattice: LatticeKind,
    /// Perturbation level.
    pub level: f64,
    /// Plates run.
    pub runs: u32,
    /// Plates in which a crack left a notch.
    pub propagated: u32,
    /// Cracks with an angle (two per plate at most).
    pub cracks: u32,
    /// Mean angle over those cracks, degrees.
    pub angle_mean_deg: Option<f64>,
    /// Their standard deviation, degrees (None below two).
    pub angle_sd_deg: Option<f64>,
    /// 95 % Student-t interval of the mean over plates (each plate's mean of its two angles), degrees.
    pub angle_ci95_deg: Option<(f64, f64)>,
    /// Mean minus the experiment's 70°, degrees.
    pub minus_experiment_deg: Option<f64>,
    /// Cracks with an outer-branch angle.
    pub outer_cracks: u32,
    /// Mean outer-branch angle, degrees.
    pub outer_angle_mean_deg: Option<f64>,
    /// Its standard deviation, degrees.
    pub outer_angle_sd_deg: Option<f64>,
    /// Mean initiation time, µs.
    pub initiation_us: Option<f64>,
    /// Mean crack length from the tip, mm.
    pub length_mm: Option<f64>,
    /// Mean broken bonds in neither crack.
    pub off_crack: f64,
}

/// The angle summary of `results` (lattice, level, result), in the order lattices and levels
/// first appear.
pub fn summarise_angles(results: &[(LatticeKind, f64, &KalthoffResult)]) -> Vec<AngleRow> {
    let mut groups: Vec<(LatticeKind, f64)> = Vec::new();
    for &(k, l, _) in results {
        if !groups.contains(&(k, l)) {
            groups.push((k, l));
        }
    }
    groups
        .into_iter()
        .map(|(kind, level)| {
            let rs: Vec<&KalthoffResult> = results.iter().filter(|r| r.0 == kind && r.1 == level).map(|r| r.2).collect();
            let angles: Vec<f64> = rs.iter().flat_map(|r| r.crack_angle_deg.iter().flatten().copied()).collect();
            let per_plate: Vec<f64> = rs.iter().filter_map(|r| {
                let a: Vec<f64> = r.crack_angle_deg.iter().flatten().copied().collect();
                (!a.is_empty()).then(|| a.iter().sum::<f64>() / a.len() as f64)
            }).collect();
            let mean = |v: &[f64]| (!v.is_empty()).then(|| mean_sd(v).0);
            let inits: Vec<f64> = rs.iter().flat_map(|r| [r.upper.initiation_s, r.lower.initiation_s]).flatten().map(|t| t * 1e6).collect();
            let lens: Vec<f64> = rs.iter().flat_map(|r| [&r.upper, &r.lower]).filter(|c| c.bonds > 0).map(|c| c.length_m * 1e3).collect();
            let am = mean(&angles);
            let outer: Vec<f64> = rs.iter().flat_map(|r| [r.upper.outer_angle_deg, r.lower.outer_angle_deg]).flatten().collect();
            AngleRow {
                lattice: kind,
                level,
                runs: rs.len() as u32,
                propagated: rs.iter().filter(|r| r.status == Status::Propagated).count() as u32,
                cracks: angles.len() as u32,
                angle_mean_deg: am,
                angle_sd_deg: (angles.len() >= 2).then(|| mean_sd(&angles).1),
                angle_ci95_deg: ci95(&per_plate),
                minus_experiment_deg: am.map(|a| a - kw::EXPERIMENT_ANGLE_DEG),
                outer_cracks: outer.len() as u32,
                outer_angle_mean_deg: mean(&outer),
                outer_angle_sd_deg: (outer.len() >= 2).then(|| mean_sd(&outer).1),
                initiation_us: mean(&inits),
                length_mm: mean(&lens),
                off_crack: rs.iter().map(|r| r.off_crack_broken as f64).sum::<f64>() / rs.len().max(1) as f64,
            }
        })
        .collect()
}
