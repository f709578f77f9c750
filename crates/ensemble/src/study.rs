//! Study files and their plans: which runs a study consists of, each keyed so that its result
//! depends on nothing but the study file.

use crate::perturb::RealisationKey;
use crate::scene_file::{toml_error, SceneKeys};
use crate::sweep::Sweep;
use crate::EnsembleError;
use brittle_core::LatticeKind;
use serde::{Deserialize, Serialize};

/// Plans larger than this are refused before anything is built (say so, and how long it would take).
pub const MAX_PLANNED_RUNS: u64 = 1_000_000;

/// Reduced settings for `--quick`: same code path, smaller everything.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickKeys {
    /// Grid size across.
    pub nx: Option<usize>,
    /// Realisations per level.
    pub realisations: Option<u32>,
    /// Crack lengths.
    pub cracks: Option<Vec<f64>>,
    /// Perturbation levels.
    pub levels: Option<Vec<f64>>,
}

/// A study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Name (defaults to the file stem).
    #[serde(default)]
    pub name: String,
    /// What the study reproduces.
    #[serde(default)]
    pub description: String,
    /// The study seed: every random draw derives from it.
    pub seed: u64,
    /// Perturbation levels r̃Δ/l0 (0 is the regular grid, run once).
    pub levels: Vec<f64>,
    /// Realisations per perturbed level (0: not given, as in an adaptive study).
    #[serde(default)]
    pub realisations: u32,
    /// Crack lengths: a0/l0 for square grids, cells for honeycombs.
    pub cracks: Vec<f64>,
    /// The scene every run starts from.
    #[serde(default)]
    pub scene: SceneKeys,
    /// Overrides for `--quick`.
    #[serde(default)]
    pub quick: QuickKeys,
    /// Sweep axes: scene keys given as lists (see [`crate::sweep`]).
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub sweep: toml::Table,
    /// Run realisations until each answer is as precise as asked ([`crate::adaptive`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<crate::adaptive::AdaptiveKeys>,
}

/// One planned run.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedRun {
    /// Stable identity within the study, e.g. `L0.04-R3-C12` (`S2-L0.04-R3-C12` in a sweep).
    pub id: String,
    /// Sweep point (0 without a sweep).
    pub sweep: usize,
    /// Perturbation level.
    pub level: f64,
    /// Realisation index.
    pub realisation: u32,
    /// Crack length (a0/l0 or cells).
    pub crack: f64,
    /// Realisation key (crack length excluded: common random numbers).
    pub key: RealisationKey,
    /// Relative expected cost, for longest-first scheduling.
    pub cost: f64,
}

/// The plan of a study.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The study as it will run (quick overrides applied).
    pub study: Study,
    /// Runs, longest expected first.
    pub runs: Vec<PlannedRun>,
    /// Fingerprint of everything that determines the results.
    pub settings_hash: String,
    /// The sweep axes.
    pub sweep: Sweep,
    /// The adaptive rule, when the study has one: `runs` is then its first round.
    pub adaptive: Option<crate::adaptive::Adaptive>,
    /// The lattice kind.
    pub kind: LatticeKind,
    /// The study file's path, for messages.
    pub path: String,
}

impl Study {
    /// Read a study from TOML text; `path` names the file in errors.
    pub fn parse(text: &str, path: &str) -> Result<Study, EnsembleError> {
        let mut s: Study = toml::from_str(text).map_err(|e| toml_error(path, text, e))?;
        // Keys the study sets for every run may not hide in its [scene] template.
        if let Some(scene) = text.parse::<toml::Table>().ok().and_then(|t| t.get("scene").and_then(|v| v.as_table().cloned())) {
            for (k, by) in [("perturbation", "levels"), ("a0_over_l0", "cracks"), ("crack_cells", "cracks"), ("seed", "seed and the realisation index")] {
                if scene.contains_key(k) {
                    return Err(EnsembleError::bad(path, &format!("scene.{k}"), format!("is set for every run by the study's {by}, not in [scene]")));
                }
            }
        }
        if s.name.is_empty() {
            s.name = std::path::Path::new(path).file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_default();
        }
        Ok(s)
    }

    /// The quick variant.
    pub fn quick(&self) -> Study {
        let mut s = self.clone();
        if let Some(nx) = self.quick.nx {
            s.scene.nx = Some(nx);
        }
        if let Some(r) = self.quick.realisations {
            s.realisations = r;
        }
        if let Some(c) = &self.quick.cracks {
            s.cracks = c.clone();
        }
        if let Some(l) = &self.quick.levels {
            s.levels = l.clone();
        }
        s.name = format!("{}-quick", self.name);
        s
    }

    /// Check the study and list its runs. Every scene is built once here, so a bad value or a
    /// level that cannot keep the topology is refused before anything runs.
    pub fn plan(&self, path: &str) -> Result<Plan, EnsembleError> {
        if self.levels.is_empty() {
            return Err(EnsembleError::bad(path, "levels", "needs at least one level"));
        }
        if self.cracks.is_empty() {
            return Err(EnsembleError::bad(path, "cracks", "needs at least one crack length"));
        }
        let adaptive = match &self.adaptive {
            Some(_) if self.realisations != 0 => {
                return Err(EnsembleError::bad(path, "realisations", "is decided by [adaptive] in an adaptive study: leave it out"));
            }
            Some(a) => Some(a.check(path, &self.levels)?),
            None if self.realisations == 0 => return Err(EnsembleError::bad(path, "realisations", "must be at least 1")),
            None => None,
        };
        let first = adaptive.map_or(self.realisations, |a| a.min_realisations);
        for &l in &self.levels {
            if !(l.is_finite() && l >= 0.0) {
                return Err(EnsembleError::bad(path, "levels", format!("{l} must be a finite number >= 0")));
            }
        }
        let kind = self.scene.kind(path)?;
        for (key, list) in [("levels", &self.levels), ("cracks", &self.cracks)] {
            if let Some((k, v)) = list.iter().enumerate().find(|(k, v)| list[..*k].contains(v)) {
                return Err(EnsembleError::bad(path, key, format!("{v} appears twice (entry {}): each value is one group of runs", k + 1)));
            }
        }
        for &c in &self.cracks {
            if !(c.is_finite() && c >= 1.0 && c.fract() == 0.0) {
                return Err(EnsembleError::bad(path, "cracks", format!("{c} must be a whole number of spacings or cells, at least 1")));
            }
        }
        let sweep = self.sweep_axes(path)?;
        let most = adaptive.map_or(self.realisations, |a| a.max_realisations);
        let per_point: u64 = self.levels.iter().map(|&l| if l == 0.0 { 1 } else { most as u64 }).sum::<u64>() * self.cracks.len() as u64;
        let count = per_point.saturating_mul(sweep.len() as u64);
        if count > MAX_PLANNED_RUNS {
            let one = crate::estimate::run_seconds(&self.scene_at(&sweep, 0, 0.0, self.cracks[0], path)?, path)?;
            return Err(EnsembleError::bad(
                path,
                "realisations",
                format!("the plan has {count} runs, more than {MAX_PLANNED_RUNS}: about {:.1e} core-hours at an estimated {one:.2e} s a run", count as f64 * one / 3600.0),
            ));
        }
        let mut runs = Vec::new();
        for sp in 0..sweep.len() {
            for &level in &self.levels {
                let n_real = if level == 0.0 { 1 } else { first };
                let mut first_costs = Vec::with_capacity(self.cracks.len());
                for r in 0..n_real {
                    for (c, &crack) in self.cracks.iter().enumerate() {
                        // A foam is tessellated when it is built: the plan builds the first
                        // realisation of each point, level and crack (every key checked) and
                        // gives the others its cost (it orders the runs, nothing else); each
                        // foam is built when its run starts, and a foam that cannot be cut is
                        // that run's failure.
                        if kind == LatticeKind::Voronoi && r > 0 {
                            let key = RealisationKey { study_seed: self.seed, kind, level, index: r };
                            runs.push(PlannedRun { id: run_id(sweep.is_empty(), sp, level, r, crack), sweep: sp, level, realisation: r, crack, key, cost: first_costs[c] });
                            continue;
                        }
                        let run = self.planned_run(&sweep, kind, sp, level, r, crack, path)?;
                        if r == 0 {
                            first_costs.push(run.cost);
                        }
                        runs.push(run);
                    }
                }
            }
        }
        runs.sort_by(|a, b| b.cost.total_cmp(&a.cost).then_with(|| a.id.cmp(&b.id)));
        // Everything that decides a run's result, defaults resolved: a journal written with
        // other settings (or another default time step) is not resumed from.
        let dt_default = crate::scene_file::default_dt_fraction(kind);
        // The kernel's operation order is named on its own too: any change to it moves bits.
        let version = (crate::schedule::CODE_VERSION, brittle_core::kernel::KERNEL_VERSION);
        let fingerprint = match (sweep.is_empty(), &adaptive) {
            (true, None) => serde_json::to_string(&(self.seed, &self.scene, &self.levels, &self.cracks, self.realisations, dt_default, version)).unwrap_or_default(),
            (false, None) => serde_json::to_string(&(self.seed, &self.scene, &self.levels, &self.cracks, self.realisations, dt_default, version, &self.sweep)).unwrap_or_default(),
            (_, Some(a)) => serde_json::to_string(&(self.seed, &self.scene, &self.levels, &self.cracks, a, dt_default, version, &self.sweep)).unwrap_or_default(),
        };
        Ok(Plan { study: self.clone(), runs, settings_hash: format!("{:016x}", fnv1a(fingerprint.as_bytes())), sweep, adaptive, kind, path: path.to_string() })
    }

    /// One run: realisation `r` of `level` at `crack`, sweep point `sp`. Building its scene
    /// checks every key (and draws the perturbation, which is cheap).
    #[allow(clippy::too_many_arguments)]
    pub fn planned_run(&self, sweep: &Sweep, kind: LatticeKind, sp: usize, level: f64, r: u32, crack: f64, path: &str) -> Result<PlannedRun, EnsembleError> {
        let key = RealisationKey { study_seed: self.seed, kind, level, index: r };
        let keys = self.scene_at(sweep, sp, level, crack, path)?;
        let built = keys.build(path, Some(key)).map_err(|e| match e {
            EnsembleError::Bad { path, key: k, reason } => {
                let k = if k == "a0_over_l0" || k == "crack_cells" {
                    "cracks".to_string()
                } else if k == "perturbation" {
                    "levels".to_string()
                } else if sweep.names().contains(&k) {
                    format!("sweep.{k}")
                } else {
                    format!("scene.{k}")
                };
                EnsembleError::Bad { path, key: k, reason }
            }
            other => other,
        })?;
        let bonds = built.scene.grid.walls.len() as f64 * keys.segments(built.scene.grid.kind) as f64;
        Ok(PlannedRun { id: run_id(sweep.is_empty(), sp, level, r, crack), sweep: sp, level, realisation: r, crack, key, cost: bonds * (1.0 + crack) })
    }

    /// The study's sweep axes, checked.
    pub fn sweep_axes(&self, path: &str) -> Result<Sweep, EnsembleError> {
        Sweep::from_table(&self.sweep, path)
    }

    /// The scene keys of one run at sweep point `sp`.
    pub fn scene_at(&self, sweep: &Sweep, sp: usize, level: f64, crack: f64, path: &str) -> Result<SceneKeys, EnsembleError> {
        let base = self.scene_for(level, crack);
        sweep.apply(&base, sp, path)
    }

    /// The scene keys of one run without a sweep.
    pub fn scene_for(&self, level: f64, crack: f64) -> SceneKeys {
        let mut k = self.scene.clone();
        k.perturbation = level;
        match k.lattice.as_str() {
            "honeycomb" | "voronoi" => {
                k.crack_cells = Some(crack as usize);
                k.a0_over_l0 = None;
            }
            _ => k.a0_over_l0 = Some(crack),
        }
        k
    }

    /// Lattice kind of the study.
    pub fn kind(&self) -> LatticeKind {
        match self.scene.lattice.as_str() {
            "honeycomb" => LatticeKind::Honeycomb,
            "voronoi" => LatticeKind::Voronoi,
            _ => LatticeKind::Square,
        }
    }
}

/// A run's identity: `L0.04-R3-C12`, `S2-L0.04-R3-C12` in a sweep.
pub fn run_id(no_sweep: bool, sp: usize, level: f64, r: u32, crack: f64) -> String {
    let prefix = if no_sweep { String::new() } else { format!("S{sp}-") };
    format!("{prefix}L{level}-R{r}-C{crack}")
}

impl Plan {
    /// The identity of realisation `r` of `level` at `crack`, sweep point `sp`.
    pub fn run_id(&self, sp: usize, level: f64, r: u32, crack: f64) -> String {
        run_id(self.sweep.is_empty(), sp, level, r, crack)
    }
}

/// FNV-1a, 64 bit: a stable fingerprint (not for security).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}
