//! Specimen files (`scene = "specimen"`): the TOML is read straight into
//! [`brittle_core::specimen::SpecimenDef`] (every table refuses unknown keys) and built by the
//! core, whose errors already name the key; this layer only adds the file's path and line.

use crate::scene_file::toml_error;
use crate::EnsembleError;
use brittle_core::specimen::{build, Built, SpecimenDef};
use brittle_core::CoreError;

/// Parse a specimen file's text; `path` names it in errors.
pub fn parse(text: &str, path: &str) -> Result<SpecimenDef, EnsembleError> {
    let mut def: SpecimenDef = toml::from_str(text).map_err(|e| toml_error(path, text, e))?;
    // The beams per wall as run, the lattice's default when the file is silent: the manifest
    // and the settings' fingerprint name the number, not its absence.
    def.lattice.wall_segments = Some(def.lattice.segments());
    // A file lattice's network, read beside the specimen file and checked line by line.
    crate::network_file::read_into(&mut def.lattice, path)?;
    crate::seeds_file::read_into(&mut def.lattice, path)?;
    Ok(def)
}

/// A core refusal as the file's error.
pub fn core_error(path: &str, e: CoreError) -> EnsembleError {
    match e {
        CoreError::Bad { key, reason } => EnsembleError::bad(path, &key, reason),
        other => EnsembleError::bad(path, "specimen", other.to_string()),
    }
}

/// Parse and build.
pub fn load(text: &str, path: &str) -> Result<Built, EnsembleError> {
    let def = parse(text, path)?;
    build(&def).map_err(|e| core_error(path, e))
}

/// A specimen study (`kind = "specimen"`): one specimen file × `[sweep]` axes over any of its
/// keys (`"loads[0].rate_m_per_s"`, `"domain.holes[0].radius_m"`) × perturbation levels ×
/// realisations, with the same realisations (common random numbers) at every sweep point.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenStudy {
    /// Must be "specimen".
    pub kind: String,
    /// What the study shows.
    #[serde(default)]
    pub description: String,
    /// The specimen file, relative to the study file.
    pub specimen: String,
    /// The study seed.
    pub seed: u64,
    /// Levels: node jitter r̃Δ/l0 (0: the regular grid, run once), or the values of the
    /// specimen key `level_of` names.
    #[serde(default = "regular_only")]
    pub levels: Vec<f64>,
    /// The disorder parameter `levels` sets, a specimen key such as
    /// `"disorder.thickness_cv"`, `"disorder.weibull_modulus"` or
    /// `"lattice.voronoi.regularity"`; absent (or `"perturbation"`): node jitter r̃Δ/l0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level_of: Option<String>,
    /// Realisations per perturbed level.
    #[serde(default = "one")]
    pub realisations: u32,
    /// Sweep axes: specimen keys with lists of values.
    #[serde(default)]
    pub sweep: toml::Table,
    /// Overrides for `--quick`: fewer levels and realisations, and specimen keys to set.
    #[serde(default)]
    pub quick: SpecimenQuick,
}

/// `level_of`'s name for node jitter, today's levels.
pub const JITTER: &str = "perturbation";

fn regular_only() -> Vec<f64> {
    vec![0.0]
}
fn one() -> u32 {
    1
}

/// `[quick]` of a specimen study.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenQuick {
    /// Levels.
    pub levels: Option<Vec<f64>>,
    /// Realisations.
    pub realisations: Option<u32>,
    /// Sweep axes instead of the study's.
    pub sweep: Option<toml::Table>,
    /// Specimen keys set in the quick variant (a coarser grid, a shorter time).
    #[serde(default)]
    pub set: toml::Table,
}

/// One planned specimen run.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecimenRunKey {
    /// `P0-L0.08-R2`.
    pub id: String,
    /// Sweep point.
    pub sweep_index: usize,
    /// Its values, as shown.
    pub sweep: Vec<String>,
    /// Its realisation.
    pub key: crate::perturb::RealisationKey,
}

/// A planned run built: the specimen, its realised perturbation.
pub struct BuiltRun {
    /// The specimen.
    pub built: Built,
    /// Realised mean |Δ| in spacings.
    pub level_realised: f64,
}

impl SpecimenStudy {
    /// Parse a study file.
    pub fn parse(text: &str, path: &str) -> Result<SpecimenStudy, EnsembleError> {
        let s: SpecimenStudy = toml::from_str(text).map_err(|e| toml_error(path, text, e))?;
        if s.kind != "specimen" {
            return Err(EnsembleError::bad(path, "kind", format!("{:?}: a specimen study says kind = \"specimen\"", s.kind)));
        }
        if s.levels.is_empty() || s.levels.iter().any(|l| !(l.is_finite() && *l >= 0.0)) {
            return Err(EnsembleError::bad(path, "levels", "needs at least one finite level >= 0"));
        }
        if s.realisations == 0 {
            return Err(EnsembleError::bad(path, "realisations", "must be at least 1"));
        }
        if let Some(k) = &s.level_of {
            if k.is_empty() || k.contains('[') {
                return Err(EnsembleError::bad(path, "level_of", format!("{k:?}: name a specimen key such as \"disorder.thickness_cv\" (or \"perturbation\")")));
            }
        }
        Ok(s)
    }

    /// The specimen key the levels set, when it is not node jitter.
    pub fn level_key(&self) -> Option<&str> {
        self.level_of.as_deref().filter(|k| *k != JITTER)
    }

    /// What a level is, for tables, captions and progress: `r̃Δ/l0` or the key's name.
    pub fn level_name(&self) -> String {
        self.level_key().map(str::to_string).unwrap_or_else(|| "r̃Δ/l0".to_string())
    }

    /// Whether realisation `index` of `level` draws its pictures: every run of the regular
    /// grid (level 0) under node jitter, the first level's first realisation under `level_of`.
    pub fn pictured(&self, level: f64, index: u32) -> bool {
        match self.level_key() {
            None => level == 0.0,
            Some(_) => self.levels.first() == Some(&level) && index == 0,
        }
    }

    /// `def` at `level`: the level's key set to it (node jitter is applied when the run is
    /// built, from the realisation's stream).
    pub fn at_level(&self, def: &SpecimenDef, level: f64, path: &str) -> Result<SpecimenDef, EnsembleError> {
        let Some(key) = self.level_key() else { return Ok(def.clone()) };
        let axis = crate::sweep::Sweep { axes: vec![(key.to_string(), vec![toml::Value::Float(level)])] };
        axis.apply(def, 0, path).map_err(|e| match e {
            EnsembleError::Bad { path, reason, .. } if reason.contains("is not a key") => EnsembleError::Bad { path, key: "level_of".into(), reason: format!("{key:?} is not a key of the specimen file") },
            EnsembleError::Bad { path, reason, .. } => EnsembleError::Bad { path, key: format!("levels ({key} = {level})"), reason },
            other => other,
        })
    }

    /// The quick variant.
    pub fn quick(&self) -> SpecimenStudy {
        let q = &self.quick;
        SpecimenStudy {
            levels: q.levels.clone().unwrap_or_else(|| self.levels.clone()),
            realisations: q.realisations.unwrap_or(self.realisations),
            sweep: q.sweep.clone().unwrap_or_else(|| self.sweep.clone()),
            ..self.clone()
        }
    }

    /// The specimen file's path, relative to the study file `path`.
    pub fn specimen_path(&self, path: &str) -> std::path::PathBuf {
        std::path::Path::new(path).parent().unwrap_or(std::path::Path::new(".")).join(&self.specimen)
    }

    /// The specimen as the study runs it (`quick`: with `[quick.set]` applied).
    pub fn base(&self, path: &str, quick: bool) -> Result<(SpecimenDef, String), EnsembleError> {
        let sp = self.specimen_path(path);
        let sp_s = sp.display().to_string();
        let text = std::fs::read_to_string(&sp).map_err(|e| EnsembleError::bad(path, "specimen", format!("{sp_s}: {e}")))?;
        let mut def = parse(&text, &sp_s)?;
        if quick && !self.quick.set.is_empty() {
            let sweep = crate::sweep::Sweep { axes: crate::sweep::flatten_table(&self.quick.set).into_iter().map(|(k, v)| (k, vec![v])).collect() };
            def = sweep.apply(&def, 0, path).map_err(|e| retag(e, "quick.set"))?;
        }
        Ok((def, sp_s))
    }

    /// The fingerprint of everything that decides the runs' results: the study, the specimen as
    /// run (so editing the specimen file starts a new journal), `--quick`, the code version and
    /// the kernel's operation order.
    pub fn settings_hash(&self, def: &SpecimenDef, quick: bool) -> String {
        let version = (crate::schedule::CODE_VERSION, brittle_core::kernel::KERNEL_VERSION);
        let text = serde_json::to_string(&(self, def, quick, version)).unwrap_or_default();
        format!("{:016x}", crate::study::fnv1a(text.as_bytes()))
    }

    /// The sweep axes.
    pub fn axes(&self, path: &str) -> Result<crate::sweep::Sweep, EnsembleError> {
        crate::sweep::Sweep::from_table(&self.sweep, path)
    }

    /// Every run: sweep points × levels × realisations (level 0 once), each point's specimen
    /// built once here so a bad value is refused before anything runs.
    pub fn plan(&self, path: &str, quick: bool) -> Result<Vec<SpecimenRunKey>, EnsembleError> {
        let (def, sp) = self.base(path, quick)?;
        self.plan_of(&def, &sp, path)
    }

    /// [`Self::plan`] of the specimen `def` (read from `sp`) the study runs.
    pub fn plan_of(&self, def: &SpecimenDef, sp: &str, path: &str) -> Result<Vec<SpecimenRunKey>, EnsembleError> {
        let sweep = self.axes(path)?;
        if let Some(k) = self.level_key().filter(|k| sweep.names().iter().any(|n| n == k)) {
            return Err(EnsembleError::bad(path, "level_of", format!("{k:?} is also a sweep axis: a key is either the levels or swept")));
        }
        let mut out = Vec::new();
        for k in 0..sweep.len() {
            let d = sweep.apply(def, k, path)?;
            // Under `level_of` every level's specimen is built below instead of the point's own.
            if self.level_key().is_none() {
                build(&d).map_err(|e| core_error(sp, e)).map_err(|e| if sweep.is_empty() { e } else { EnsembleError::bad(path, &format!("sweep ({})", sweep.label(k)), e.to_string()) })?;
            }
            for &level in &self.levels {
                let dl = self.at_level(&d, level, path)?;
                if self.level_key().is_some() {
                    let at = format!("levels ({} = {level})", self.level_name());
                    let at = if sweep.is_empty() { at } else { format!("sweep ({}), {at}", sweep.label(k)) };
                    build(&dl).map_err(|e| EnsembleError::bad(path, &at, e.to_string()))?;
                }
                // A foam or a disordered specimen is random at level 0 too: every level has its
                // realisations.
                let n = if level == 0.0 && !is_random(&dl) { 1 } else { self.realisations };
                for index in 0..n {
                    let key = crate::perturb::RealisationKey { study_seed: self.seed, kind: d.lattice.kind, level, index };
                    out.push(SpecimenRunKey { id: format!("P{k}-L{level}-R{index}"), sweep_index: k, sweep: sweep.shown(k), key });
                }
            }
        }
        Ok(out)
    }

    /// Build run `r` of the specimen `def` (read once, from `sp`, for the whole study): the
    /// sweep point applied, the grid perturbed by its realisation's stream.
    pub fn build_run(&self, def: &SpecimenDef, sp: &str, path: &str, r: &SpecimenRunKey) -> Result<BuiltRun, EnsembleError> {
        let mut d = self.at_level(&self.axes(path)?.apply(def, r.sweep_index, path)?, r.key.level, path)?;
        if is_random(&d) {
            let s = microstructure_seed(&r.key);
            if let Some(v) = d.lattice.voronoi.as_mut() {
                v.seed = s;
            }
            if let Some(dis) = d.disorder.as_mut() {
                dis.seed = s;
            }
        }
        let regular = build(&d).map_err(|e| core_error(sp, e))?;
        if self.level_key().is_some() {
            return Ok(BuiltRun { built: regular, level_realised: r.key.level });
        }
        if r.key.level == 0.0 {
            return Ok(BuiltRun { built: regular, level_realised: 0.0 });
        }
        let drawn = crate::perturb::perturb(&regular.grid, r.key.level, &r.key).map_err(|e| EnsembleError::bad(path, "levels", e))?;
        let built = brittle_core::specimen::with_grid(&regular, drawn.grid).map_err(|e| core_error(sp, e))?;
        Ok(BuiltRun { built, level_realised: drawn.mean_displacement })
    }
}

/// Whether the specimen draws its own microstructure (a Voronoi foam, a `[disorder]` table).
pub fn is_random(d: &SpecimenDef) -> bool {
    d.lattice.voronoi.as_ref().is_some_and(|v| v.seeds.as_deref() != Some("file")) || d.disorder.is_some()
}

/// Tag of the microstructure's stream, apart from the perturbation's of the same key.
const MICROSTRUCTURE_STREAM: u64 = 0x6d69_6372_6f73_7472;

/// In a study, realisation `key`'s foam and disorder are drawn from this seed (of the study's
/// seed, the lattice, the level and the index), not the specimen file's own (which `brittle
/// run` uses): every realisation is another foam, reproducibly.
pub fn microstructure_seed(key: &crate::perturb::RealisationKey) -> u64 {
    crate::perturb::RealisationKey { study_seed: key.study_seed ^ MICROSTRUCTURE_STREAM, ..*key }.seed()
}

fn retag(e: EnsembleError, what: &str) -> EnsembleError {
    match e {
        EnsembleError::Bad { path, key, reason } => EnsembleError::Bad { path, key: key.replacen("sweep", what, 1), reason },
        other => other,
    }
}

/// One finished specimen run as the journal keeps it (the final state is not kept: a picture's
/// run is redone, bit for bit, when its record comes from the journal).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpecimenRecord {
    /// Fingerprint of the study settings ([`SpecimenStudy::settings_hash`]).
    pub settings_hash: String,
    /// Run identity (`P0-L0.1-R2`).
    pub id: String,
    /// Sweep point.
    pub sweep_index: usize,
    /// Its values, as shown.
    pub sweep: Vec<String>,
    /// Nominal level.
    pub level: f64,
    /// Realised mean |Δ| in spacings.
    pub level_realised: f64,
    /// Realisation index.
    pub realisation: u32,
    /// The realisation's stream seed.
    pub seed: u64,
    /// Code version.
    pub code_version: String,
    /// The result.
    pub result: brittle_core::specimen::SpecimenResult,
}

impl crate::journal::Record for SpecimenRecord {
    fn settings_hash(&self) -> &str {
        &self.settings_hash
    }
    fn id(&self) -> &str {
        &self.id
    }
}
