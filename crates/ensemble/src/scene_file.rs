//! Scene files: the TOML keys every scene understands (the README's Scene files), with the paper's values
//! as defaults, turned into a core [`Scene`]. Unknown keys and out-of-range values are errors
//! that name the file and the key.

use crate::perturb::{perturb, RealisationKey};
use crate::EnsembleError;
use brittle_core::{honeycomb_grid, square_grid, Alpha, LatticeKind, MassRule, Material, Scene, StopRules, TimeStep};
use serde::{Deserialize, Serialize};

/// Which experiment a scene file describes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneKind {
    /// The Nilsson strip (paper 3.1).
    #[default]
    Strip,
    /// The Kalthoff–Winkler impact.
    KalthoffWinkler,
    /// A specimen described as data.
    Specimen,
}

impl SceneKind {
    /// The name scene files use.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Strip => "strip",
            SceneKind::KalthoffWinkler => "kalthoff-winkler",
            SceneKind::Specimen => "specimen",
        }
    }
}

impl std::fmt::Display for SceneKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The `scene` of a scene file's text (strip when absent); an unknown one names the valid ones.
pub fn scene_kind(text: &str, path: &str) -> Result<SceneKind, EnsembleError> {
    let Ok(t) = text.parse::<toml::Table>() else { return Ok(SceneKind::Strip) };
    match t.get("scene").map(|v| v.as_str()) {
        None => Ok(SceneKind::Strip),
        Some(Some("strip")) => Ok(SceneKind::Strip),
        Some(Some("kalthoff-winkler")) => Ok(SceneKind::KalthoffWinkler),
        Some(Some("specimen")) => Ok(SceneKind::Specimen),
        Some(other) => Err(EnsembleError::bad(path, "scene", format!("{} is not one of strip, kalthoff-winkler, specimen", other.map(|s| format!("\"{s}\"")).unwrap_or_else(|| "a non-string".into())))),
    }
}

/// Material and specimen geometry (`[material]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialKeys {
    /// Young's modulus, Pa.
    #[serde(rename = "E_pa")]
    pub e_pa: f64,
    /// Poisson's ratio of the bulk.
    pub nu: f64,
    /// Density, kg/m³.
    pub rho_kg_m3: f64,
    /// Fracture toughness, Pa·√m.
    pub kc_pa_sqrt_m: f64,
    /// Specimen width w, m.
    pub w_m: f64,
    /// Specimen height 2h, m.
    pub height_m: f64,
    /// Thickness B, m.
    pub thickness_m: f64,
}

impl Default for MaterialKeys {
    fn default() -> Self {
        MaterialKeys { e_pa: 196e9, nu: 0.3, rho_kg_m3: 7900.0, kc_pa_sqrt_m: 106e6, w_m: 0.305, height_m: 0.23, thickness_m: 1e-4 }
    }
}

/// `alpha = 1e-3` or `alpha = "physical"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AlphaKey {
    /// A number, m².
    Number(f64),
    /// A named rule.
    Name(String),
}

/// Every key of a scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneKeys {
    /// Which experiment: "strip" here (a "kalthoff-winkler" file has its own keys,
    /// [`crate::kalthoff_file::KalthoffKeys`]; the hammer is a study kind).
    pub scene: SceneKind,
    /// "square", "honeycomb" or "voronoi" (a foam of the honeycomb's cell density, `[voronoi]`).
    pub lattice: String,
    /// Square: particles across w; honeycomb: cells across w.
    pub nx: Option<usize>,
    /// Square pre-crack in spacings (a whole number).
    pub a0_over_l0: Option<f64>,
    /// Honeycomb pre-crack in cells.
    pub crack_cells: Option<usize>,
    /// r̃Δ/l0 (or /L); on a foam its irregularity: 1 − δ of hard-core seeds (0: the regular
    /// honeycomb), the jitter α of jittered ones.
    pub perturbation: f64,
    /// The realisation's seed when perturbation > 0.
    pub seed: u64,
    /// Δt as a fraction of Δt_crit (default per lattice: 0.1 for both, from the accuracy study).
    pub dt_fraction: Option<f64>,
    /// Δt in seconds.
    pub dt_s: Option<f64>,
    /// Run `dt_s` even above the stability limit (the run is expected to go unstable).
    pub unchecked_dt: bool,
    /// Keep every break (time, beam, place, Ψ/Ψ0, energy) and the bursts they form.
    pub log_breaks: bool,
    /// When within its step a breaking bond lets go: "step" or "resolved" (see
    /// [`brittle_core::system::BreakInstant`]); the strip's default when absent.
    pub break_instant: Option<brittle_core::system::BreakInstant>,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: Option<f64>,
    /// The paper's per-step λ (with `paper_dt_s`).
    pub paper_lambda: Option<f64>,
    /// The Δt the paper's λ belongs to, s.
    pub paper_dt_s: Option<f64>,
    /// Rotational inertia factor, m², or "physical".
    pub alpha: AlphaKey,
    /// Honeycomb beams per wall (default 1, the paper's; a foam's
    /// [`brittle_core::specimen::model::VORONOI_WALL_SEGMENTS`]): see [`SceneKeys::segments`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_segments: Option<u32>,
    /// A foam strip's `[voronoi]`: its seeds' rule, density, relaxation, merge rule and skin.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub voronoi: Option<FoamKeys>,
    /// Honeycomb wall width over L.
    pub wall_width_over_l: f64,
    /// `"paper"` (the paper's beam) or `"frame"` (one exact Timoshenko frame member per wall).
    #[serde(skip_serializing_if = "is_paper")]
    pub element: brittle_core::lattice::Element,
    /// The frame element's shear factor κ ∈ (0, 1] (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
    /// Half-width beams along the grid edges (square).
    pub edge_half_width: bool,
    /// "cell" or "paper".
    pub mass_rule: String,
    /// Unstable above this ledger closure.
    pub ledger_bound: f64,
    /// "bulk" (γf and v_c from the bulk formulas, the paper) or "lattice" (γf from the
    /// lattice's own far-field stored energy, v_c calibrated to it).
    pub energy_from: brittle_core::scene::EnergyFrom,
    /// "bulk" (v/c2 against the bulk c2, the paper) or "lattice" (against the lattice's own).
    pub normalise_by: brittle_core::scene::SpeedScale,
    /// Material and geometry.
    pub material: MaterialKeys,
    /// Stop rules (`[stop]`).
    pub stop: StopRules,
}

impl Default for SceneKeys {
    fn default() -> Self {
        SceneKeys {
            scene: SceneKind::Strip,
            lattice: "square".into(),
            nx: None,
            a0_over_l0: None,
            crack_cells: None,
            perturbation: 0.0,
            seed: 1,
            dt_fraction: None,
            dt_s: None,
            unchecked_dt: false,
            log_breaks: false,
            break_instant: None,
            damping_rate_per_s: None,
            paper_lambda: None,
            paper_dt_s: None,
            alpha: AlphaKey::Number(1e-3),
            wall_segments: None,
            voronoi: None,
            wall_width_over_l: 0.1,
            element: brittle_core::lattice::Element::Paper,
            kappa: None,
            edge_half_width: true,
            mass_rule: "cell".into(),
            ledger_bound: 1e-3,
            energy_from: brittle_core::scene::EnergyFrom::Bulk,
            normalise_by: brittle_core::scene::SpeedScale::Bulk,
            material: MaterialKeys::default(),
            stop: StopRules::default(),
        }
    }
}

/// A foam strip's `[voronoi]` table: the seeds' rule and what shapes the foam; its regularity
/// is the scene's `perturbation` (a study's level) and its seeds' stream the realisation's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoamKeys {
    /// "hard-core" (default: δ = 1 − perturbation) or "jittered" (α = perturbation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<String>,
    /// Wall area over the strip's: sets the walls' width in place of `wall_width_over_l`, so
    /// every regularity has the same density.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_density: Option<f64>,
    /// Lloyd relaxation steps (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lloyd_steps: Option<usize>,
    /// Walls shorter than this fraction of L merged (default 0.25).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merge_below: Option<f64>,
}

/// A scene ready to run with what its perturbation realised.
#[derive(Clone, Debug)]
pub struct BuiltScene {
    /// The core scene.
    pub scene: Scene,
    /// Realised mean |Δ| in spacings.
    pub mean_displacement: f64,
    /// Rejected perturbation draws.
    pub rejected_draws: u32,
}

/// Beams per wall above which a honeycomb is refused: the lattice grows as the count, and 64
/// beams bring a wall's bending compliance within 1/64² of its limit (see
/// `brittle_core::properties::closed_form`).
pub const MAX_WALL_SEGMENTS: u32 = 64;

/// The paper's damping rate: λ = 3e-6 per step at Δt = 0.01 ns.
pub const PAPER_RATE_PER_S: f64 = 3e5;

/// The default Δt/Δt_crit per lattice, from the accuracy-cost study: the cheapest step whose
/// error of v/c2 is under 1 % of v on every case measured. Square grids: 0.1 (at 0.25 a slow
/// crack is still 5 % off and the break instant's quantization leaves 3 % on a fast one).
/// Honeycombs: 0.1 — at 0.5 short pre-cracks run through the strip that arrest at every finer
/// step, so the coarse step changes the outcome, not just the digits.
pub fn default_dt_fraction(kind: LatticeKind) -> f64 {
    match kind {
        LatticeKind::Square => 0.1,
        LatticeKind::Honeycomb | LatticeKind::Voronoi | LatticeKind::Triangular | LatticeKind::File => 0.1,
    }
}

/// The strip's break instant when a file names none (see
/// [`brittle_core::system::BreakInstant`]).
pub const DEFAULT_BREAK_INSTANT: brittle_core::system::BreakInstant = brittle_core::system::BreakInstant::Step;

/// Beams per wall within 1..=[`MAX_WALL_SEGMENTS`].
fn check_segments(path: &str, segments: u32) -> Result<(), EnsembleError> {
    if segments < 1 {
        return Err(EnsembleError::bad(path, "wall_segments", "must be at least 1"));
    }
    if segments > MAX_WALL_SEGMENTS {
        return Err(EnsembleError::bad(path, "wall_segments", format!("{segments} beams per wall is above the limit of {MAX_WALL_SEGMENTS}")));
    }
    Ok(())
}

impl SceneKeys {
    /// Beams per wall: the file's, or 1 (the paper's) on square grids and honeycombs and
    /// [`brittle_core::specimen::model::VORONOI_WALL_SEGMENTS`] on a foam, whose walls bend.
    pub fn segments(&self, kind: LatticeKind) -> u32 {
        // A frame wall is one element on every kind.
        let frame = self.element == brittle_core::lattice::Element::Frame;
        self.wall_segments.unwrap_or(if kind == LatticeKind::Voronoi && !frame { brittle_core::specimen::model::VORONOI_WALL_SEGMENTS } else { 1 })
    }

    /// A foam strip: the seeds of the realisation's stream (regularity 1 − perturbation, or
    /// jitter = perturbation), the honeycomb's cell density, the pre-crack cut through its
    /// first `n` walls across the middle line, and the pre-crack's debris — a wall end the cut
    /// leaves joined to nothing (an open cell's wall at the strip's side) — taken away with
    /// its wall, as a saw cut leaves no loose fragment.
    fn foam_grid(&self, path: &str, n: usize, segments: u32, key: &RealisationKey) -> Result<brittle_core::Grid, brittle_core::CoreError> {
        let m = &self.material;
        let nx = self.nx.unwrap_or(46);
        if nx < 4 {
            return Err(brittle_core::CoreError::bad("nx", format!("{nx} cells across is too few for a foam (at least 4)")));
        }
        check_segments(path, segments).map_err(|e| brittle_core::CoreError::bad("wall_segments", e.to_string()))?;
        let f = self.voronoi.clone().unwrap_or_default();
        let level = self.perturbation;
        if !(0.0..=1.0).contains(&level) {
            return Err(brittle_core::CoreError::bad("perturbation", format!("{level}: a foam's irregularity lies in [0, 1]")));
        }
        let (regularity, jitter) = match f.seeds.as_deref().unwrap_or("hard-core") {
            "hard-core" => (Some(1.0 - level), None),
            "jittered" => (None, Some(level)),
            other => return Err(brittle_core::CoreError::bad("voronoi.seeds", format!("{other:?} is neither \"hard-core\" nor \"jittered\""))),
        };
        let def = brittle_core::specimen::model::VoronoiDef {
            seeds: f.seeds.clone(),
            regularity,
            jitter,
            seed: key.seed(),
            lloyd_steps: f.lloyd_steps,
            merge_below: f.merge_below,
            relative_density: f.relative_density,
            ..Default::default()
        };
        let spec = brittle_core::specimen::voronoi_spec(&def).map_err(|e| match e {
            brittle_core::CoreError::Bad { key, reason } => brittle_core::CoreError::Bad { key: key.replace("lattice.", ""), reason },
            e => e,
        })?;
        let l = m.w_m / (nx as f64 * 3f64.sqrt());
        let mut g = brittle_core::lattice::voronoi::voronoi_grid(&spec, m.w_m, m.height_m, l, self.wall_width_over_l * l)?;
        if let Some(rho) = f.relative_density {
            let total: f64 = g.walls.iter().map(|w| (g.x[w.j as usize] - g.x[w.i as usize]).hypot(g.y[w.j as usize] - g.y[w.i as usize])).sum();
            let width = rho * m.w_m * m.height_m / total;
            g.walls.iter_mut().for_each(|w| w.width_m = width);
        }
        brittle_core::lattice::cut_foam_pre_crack(&mut g, n)?;
        Ok(g)
    }

    /// Parse TOML text; `path` names the file in errors.
    pub fn parse(text: &str, path: &str) -> Result<SceneKeys, EnsembleError> {
        toml::from_str(text).map_err(|e| toml_error(path, text, e))
    }

    /// Lattice family, checked.
    pub fn kind(&self, path: &str) -> Result<LatticeKind, EnsembleError> {
        match self.lattice.as_str() {
            "square" => Ok(LatticeKind::Square),
            "honeycomb" => Ok(LatticeKind::Honeycomb),
            "voronoi" => Ok(LatticeKind::Voronoi),
            other => Err(EnsembleError::bad(path, "lattice", format!("\"{other}\" is not one of square, honeycomb, voronoi"))),
        }
    }

    /// Pre-crack length in spacings (square) or cells (honeycomb).
    pub fn crack_count(&self, path: &str) -> Result<usize, EnsembleError> {
        match self.kind(path)? {
            LatticeKind::Square | LatticeKind::Triangular => {
                if self.crack_cells.is_some() {
                    return Err(EnsembleError::bad(path, "crack_cells", "applies to honeycombs; use a0_over_l0 for square grids"));
                }
                let a = self.a0_over_l0.unwrap_or(2.0);
                if !(a.is_finite() && a >= 1.0 && a.fract() == 0.0) {
                    return Err(EnsembleError::bad(path, "a0_over_l0", format!("{a} must be a whole number of spacings, at least 1")));
                }
                Ok(a as usize)
            }
            LatticeKind::Honeycomb | LatticeKind::Voronoi | LatticeKind::File => {
                if let Some(a) = self.a0_over_l0 {
                    // a0 = n·√3·L for a crack of n cells.
                    let n = a / 3f64.sqrt();
                    if !(n.is_finite() && (n - n.round()).abs() < 1e-9 && n >= 1.0) {
                        return Err(EnsembleError::bad(path, "a0_over_l0", format!("{a} is not a whole number of cells (n·√3) for a honeycomb; use crack_cells")));
                    }
                    return Ok(n.round() as usize);
                }
                let n = self.crack_cells.unwrap_or(5);
                if n < 1 {
                    return Err(EnsembleError::bad(path, "crack_cells", "must be at least 1"));
                }
                Ok(n)
            }
        }
    }

    /// The damping rate meant by the file, 1/s.
    pub fn damping_rate(&self, path: &str) -> Result<f64, EnsembleError> {
        match (self.damping_rate_per_s, self.paper_lambda, self.paper_dt_s) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                Err(EnsembleError::bad(path, "damping_rate_per_s", "give either damping_rate_per_s or paper_lambda with paper_dt_s, not both"))
            }
            (Some(r), None, None) => {
                if r.is_finite() && r >= 0.0 {
                    Ok(r)
                } else {
                    Err(EnsembleError::bad(path, "damping_rate_per_s", format!("{r} must be a finite number >= 0")))
                }
            }
            (None, Some(l), Some(dt)) => {
                if !(l.is_finite() && (0.0..1.0).contains(&l)) {
                    return Err(EnsembleError::bad(path, "paper_lambda", format!("{l} must lie in [0, 1)")));
                }
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(EnsembleError::bad(path, "paper_dt_s", format!("{dt} must be a positive finite number")));
                }
                Ok(brittle_core::integrator::rate_from_paper(l, dt))
            }
            (None, Some(_), None) => Err(EnsembleError::bad(path, "paper_dt_s", "paper_lambda needs the paper_dt_s it belongs to")),
            (None, None, Some(_)) => Err(EnsembleError::bad(path, "paper_lambda", "paper_dt_s needs a paper_lambda")),
            (None, None, None) => Ok(PAPER_RATE_PER_S),
        }
    }

    /// Build the core scene for realisation `key` (its level is `self.perturbation`).
    pub fn build(&self, path: &str, key: Option<RealisationKey>) -> Result<BuiltScene, EnsembleError> {
        if self.scene != SceneKind::Strip {
            return Err(EnsembleError::bad(path, "scene", format!("\"{}\" has its own keys; a strip study's [scene] must be a strip", self.scene)));
        }
        let kind = self.kind(path)?;
        let m = &self.material;
        for (k, v) in [
            ("material.E_pa", m.e_pa),
            ("material.rho_kg_m3", m.rho_kg_m3),
            ("material.kc_pa_sqrt_m", m.kc_pa_sqrt_m),
            ("material.w_m", m.w_m),
            ("material.height_m", m.height_m),
            ("material.thickness_m", m.thickness_m),
            ("wall_width_over_l", self.wall_width_over_l),
            ("ledger_bound", self.ledger_bound),
            ("stop.band_rows", self.stop.band_rows),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EnsembleError::bad(path, k, format!("{v} must be a positive finite number")));
            }
        }
        if !(m.nu.is_finite() && m.nu > -1.0 && m.nu < 0.5) {
            return Err(EnsembleError::bad(path, "material.nu", format!("{} must lie in (-1, 0.5)", m.nu)));
        }
        if !(self.perturbation.is_finite() && self.perturbation >= 0.0) {
            return Err(EnsembleError::bad(path, "perturbation", format!("{} must be a finite number >= 0", self.perturbation)));
        }
        let n = self.crack_count(path)?;
        let segments = self.segments(kind);
        check_memory(path, kind, self.nx.unwrap_or(if kind == LatticeKind::Square { 200 } else { 46 }), m.w_m, m.height_m, segments)?;
        if self.voronoi.is_some() && kind != LatticeKind::Voronoi {
            return Err(EnsembleError::bad(path, "voronoi", format!("applies to lattice = \"voronoi\" only, not {:?}", self.lattice)));
        }
        let key = key.unwrap_or(RealisationKey { study_seed: self.seed, kind, level: self.perturbation, index: 0 });
        let grid = match kind {
            LatticeKind::Square => {
                let nx = self.nx.unwrap_or(200);
                if segments != 1 {
                    return Err(EnsembleError::bad(path, "wall_segments", "applies to honeycombs only"));
                }
                if nx < 3 {
                    return Err(EnsembleError::bad(path, "nx", format!("{nx} particles across is too few (at least 3)")));
                }
                if n + 1 >= nx {
                    return Err(EnsembleError::bad(path, "a0_over_l0", format!("a crack of {n} spacings is longer than the specimen ({} spacings)", nx - 1)));
                }
                square_grid(nx, m.w_m, m.height_m, n, self.edge_half_width)
            }
            LatticeKind::Triangular | LatticeKind::File => return Err(EnsembleError::bad(path, "lattice", "the built-in strip is square, honeycomb or voronoi; a triangular or file strip is a specimen file")),
            LatticeKind::Voronoi => self.foam_grid(path, n, segments, &key),
            LatticeKind::Honeycomb => {
                let nx = self.nx.unwrap_or(46);
                if nx < 2 {
                    return Err(EnsembleError::bad(path, "nx", format!("{nx} cells across is too few (at least 2)")));
                }
                if n + 1 > 2 * nx {
                    return Err(EnsembleError::bad(path, "crack_cells", format!("a crack of {n} cells is longer than the specimen ({nx} cells)")));
                }
                check_segments(path, segments)?;
                honeycomb_grid(nx, m.w_m, m.height_m, n, self.wall_width_over_l)
            }
        }
        .map_err(|e| EnsembleError::of_core(path, "lattice", e))?;
        // A foam's disorder is its seeds': its nodes are not jittered again.
        let jitter = if kind == LatticeKind::Voronoi { 0.0 } else { self.perturbation };
        let p = perturb(&grid, jitter, &key).map_err(|e| EnsembleError::bad(path, "perturbation", e))?;
        if self.unchecked_dt && self.dt_s.is_none() {
            return Err(EnsembleError::bad(path, "unchecked_dt", "applies to a dt_s in seconds; give dt_s"));
        }
        let time_step = match (self.dt_fraction, self.dt_s) {
            (Some(_), Some(_)) => return Err(EnsembleError::bad(path, "dt_s", "give either dt_fraction or dt_s, not both")),
            (Some(f), None) => {
                if !(f.is_finite() && f > 0.0) {
                    return Err(EnsembleError::bad(path, "dt_fraction", format!("{f} must be a positive finite number")));
                }
                if f > 1.0 {
                    return Err(EnsembleError::bad(path, "dt_fraction", format!("{f} is above the stability limit (at most 1)")));
                }
                TimeStep::FractionOfCritical(f)
            }
            (None, Some(s)) => {
                if !(s.is_finite() && s > 0.0) {
                    return Err(EnsembleError::bad(path, "dt_s", format!("{s} must be a positive finite number")));
                }
                if self.unchecked_dt {
                    TimeStep::Unchecked(s)
                } else {
                    TimeStep::Seconds(s)
                }
            }
            (None, None) => TimeStep::FractionOfCritical(default_dt_fraction(kind)),
        };
        let alpha = match &self.alpha {
            AlphaKey::Number(a) if a.is_finite() && *a > 0.0 => Alpha::Fixed(*a),
            AlphaKey::Number(a) => return Err(EnsembleError::bad(path, "alpha", format!("{a} must be a positive finite number"))),
            AlphaKey::Name(s) if s == "physical" => Alpha::Physical,
            AlphaKey::Name(s) => return Err(EnsembleError::bad(path, "alpha", format!("\"{s}\" is neither a number nor \"physical\""))),
        };
        let mass_rule = match self.mass_rule.as_str() {
            "cell" => MassRule::Cell,
            "paper" => MassRule::Paper,
            other => return Err(EnsembleError::bad(path, "mass_rule", format!("\"{other}\" is not one of cell, paper"))),
        };
        let st = &self.stop;
        if st.arrest_window_s.is_some() && st.arrested_after.is_some() {
            return Err(EnsembleError::bad(path, "stop.arrested_after", "give arrest_window_s or arrested_after, not both"));
        }
        for (k, v) in [("stop.arrest_window_s", st.arrest_window_s), ("stop.max_time_s", st.max_time_s)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(EnsembleError::bad(path, k, format!("{v} must be a positive finite number")));
                }
            }
        }
        if !(0.0 <= st.window_from && st.window_from < st.window_to && st.window_to <= st.stop_at && st.stop_at <= 1.0) {
            return Err(EnsembleError::bad(path, "stop", "window_from < window_to <= stop_at must lie within [0, 1]"));
        }
        let element = self.element_spec(path, segments)?;
        let scene = Scene {
            grid: p.grid,
            wall_segments: segments,
            element,
            material: Material { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m },
            thickness_m: m.thickness_m,
            mass_rule,
            alpha,
            time_step,
            damping_rate_per_s: self.damping_rate(path)?,
            stop: *st,
            ledger_bound: self.ledger_bound,
            energy_from: self.energy_from,
            normalise_by: self.normalise_by,
            keep_final_state: false,
            keep_history: false,
            log_breaks: self.log_breaks,
            break_instant: self.break_instant.unwrap_or(DEFAULT_BREAK_INSTANT),
        };
        Ok(BuiltScene { scene, mean_displacement: p.mean_displacement, rejected_draws: p.rejected_draws })
    }
}

/// Bytes one particle of a run needs, with its share of bonds, the static solve's sparse factor
/// and the journal's copy of the result: a generous figure, for refusing what cannot fit.
pub const BYTES_PER_PARTICLE: f64 = 4096.0;

/// Refuse a grid whose arrays would not fit in the memory this machine has available.
fn check_memory(path: &str, kind: LatticeKind, nx: usize, w_m: f64, h_m: f64, segments: u32) -> Result<(), EnsembleError> {
    let particles = match kind {
        LatticeKind::Square | LatticeKind::Triangular => nx as f64 * (h_m * (nx.max(2) - 1) as f64 / w_m + 2.0),
        // Two vertices per cell and row, plus the wall-segment nodes.
        LatticeKind::Honeycomb | LatticeKind::Voronoi | LatticeKind::File => {
            let l = w_m / (nx as f64 * 3f64.sqrt());
            2.0 * nx as f64 * (h_m / (1.5 * l) + 1.0) * (1.0 + 1.5 * (segments.max(1) - 1) as f64)
        }
    };
    let need = particles * BYTES_PER_PARTICLE;
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines().find(|l| l.starts_with("MemAvailable:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok()).map(|kb| kb * 1024.0)
    });
    match available {
        Some(avail) if need > avail => Err(EnsembleError::bad(
            path,
            "nx",
            format!("{nx} across makes about {particles:.2e} particles, needing about {:.1} GB; this machine has {:.1} GB available", need / 1e9, avail / 1e9),
        )),
        _ => Ok(()),
    }
}

/// One line for a TOML error in `text`: the key path when toml names one (an unknown field),
/// else the key on the line the error points at (a value of the wrong type or range), with the
/// table it sits in.
pub fn toml_error(path: &str, text: &str, e: toml::de::Error) -> EnsembleError {
    let msg = e.message().replace('\n', " ");
    let at = e.span().map(|s| s.start);
    let mut at = at;
    let key = if let Some(rest) = msg.strip_prefix("unknown field `") {
        let field = rest.split('`').next().unwrap_or("?").to_string();
        // toml's span covers the table the key is in (for an array-of-tables entry it may
        // begin before the entry's header): the key's own line is the first at or after the
        // span's start that sets it.
        if let Some(line_at) = at.and_then(|a| line_setting(text, a, &field)) {
            at = Some(line_at);
        }
        match at.and_then(|a| table_at(text, a)) {
            Some(t) => format!("{t}.{field}"),
            None => field,
        }
    } else if let Some(k) = at.and_then(|a| key_at(text, a)) {
        k
    } else {
        "(file)".to_string()
    };
    let line = at.map(|a| format!(" (line {})", text[..a.min(text.len())].matches('\n').count() + 1)).unwrap_or_default();
    EnsembleError::bad(path, &key, format!("{}{line}", msg.trim()))
}

/// The byte where the first line at or after byte `from` of `text` that sets `key` (`key =
/// …`, outside a comment) begins.
fn line_setting(text: &str, from: usize, key: &str) -> Option<usize> {
    let from = from.min(text.len());
    let start = text[..from].rfind('\n').map(|k| k + 1).unwrap_or(0);
    let mut offset = start;
    for l in text[start..].split_inclusive('\n') {
        let code = l.split('#').next().unwrap_or_default();
        if code.split_once('=').is_some_and(|(k, _)| k.trim().trim_matches('"') == key) {
            return Some(offset);
        }
        offset += l.len();
    }
    None
}

/// The table in force at byte `at` of `text`: `name` under `[name]`, and `name[k]` under the
/// k-th `[[name]]` (counted from 0), as the error messages and the study keys name them.
fn table_at(text: &str, at: usize) -> Option<String> {
    let before = &text[..at.min(text.len())];
    let header = |l: &str| {
        let t = l.split('#').next().unwrap_or_default().trim();
        (t.starts_with('[') && t.ends_with(']')).then(|| (t.starts_with("[["), t.trim_matches(|c| c == '[' || c == ']').trim().to_string()))
    };
    let (array, name) = before.lines().rev().find_map(header)?;
    if !array {
        return Some(name);
    }
    let k = before.lines().filter_map(header).filter(|(a, n)| *a && *n == name).count() - 1;
    Some(format!("{name}[{k}]"))
}

/// The dotted key of the `key = value` line containing byte `at` of `text`.
fn key_at(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map(|k| k + 1).unwrap_or(0);
    let line = text[start..].lines().next()?;
    let (k, _) = line.split_once('=')?;
    let k = k.trim().trim_matches('"');
    if k.is_empty() || k.starts_with('[') {
        return None;
    }
    Some(match table_at(text, start) {
        Some(t) => format!("{t}.{k}"),
        None => k.to_string(),
    })
}

fn is_paper(e: &brittle_core::lattice::Element) -> bool {
    *e == brittle_core::lattice::Element::Paper
}

impl SceneKeys {
    /// The element and its shear factor, checked: `kappa` only with frame walls, in (0, 1];
    /// a frame wall is one element.
    fn element_spec(&self, path: &str, segments: u32) -> Result<brittle_core::lattice::ElementSpec, EnsembleError> {
        use brittle_core::lattice::{Element, ElementSpec, FRAME_SHEAR_FACTOR};
        if let Some(k) = self.kappa {
            if self.element != Element::Frame {
                return Err(EnsembleError::bad(path, "kappa", "is the frame element's shear factor: give element = \"frame\" or leave kappa out"));
            }
            if !(k > 0.0 && k <= 1.0) {
                return Err(EnsembleError::bad(path, "kappa", format!("{k}: the shear factor must lie in (0, 1]")));
            }
        }
        if self.element == Element::Frame && segments != 1 {
            return Err(EnsembleError::bad(path, "wall_segments", format!("{segments}: a frame wall is one element (exact for a wall loaded at its ends); give wall_segments = 1 or leave it out")));
        }
        Ok(ElementSpec { element: self.element, kappa: self.kappa.unwrap_or(FRAME_SHEAR_FACTOR) })
    }
}
