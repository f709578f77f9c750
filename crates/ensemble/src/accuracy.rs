//! The accuracy-versus-cost study: what a time step, a grid, a wall discretization and an
//! ensemble size buy, each row with its measured wall seconds.
//!
//! Four sweeps, every run independent and deterministic, run on the rayon pool:
//! 1. Δt as a fraction of Δt_crit, on strip and honeycomb cases; the error of v/c2 is taken
//!    against the Δt → 0 value by Richardson extrapolation from the two finest steps assuming
//!    first order (stated as such), and the observed order from the three finest.
//! 2. Grid: the square strip at the same physical a0 on several grids.
//! 3. Honeycomb walls split into 1, 2, 4 beams.
//! 4. Ensemble size: the 95 % CI half-width of mean v/c2 of a perturbed honeycomb against N.

use brittle_core::Status;
use crate::aggregate::ci95;
use crate::perturb::RealisationKey;
use crate::scene_file::{toml_error, SceneKeys};
use crate::EnsembleError;
use brittle_core::LatticeKind;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One case of the time-step sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DtCase {
    /// Label in tables and plots.
    pub name: String,
    /// The scene (any scene keys).
    pub scene: SceneKeys,
}

/// The accuracy study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccuracyStudy {
    /// Must be "accuracy".
    pub kind: String,
    /// What the study shows.
    #[serde(default)]
    pub description: String,
    /// Seed for the ensemble sweep.
    pub seed: u64,
    /// Δt fractions of Δt_crit, coarse to fine.
    pub dt_fractions: Vec<f64>,
    /// Cases of the time-step sweep.
    pub dt_cases: Vec<DtCase>,
    /// The break instants every time-step case runs under (each a case of its own, named
    /// with it); none: the scene's own.
    #[serde(default)]
    pub break_instants: Vec<brittle_core::system::BreakInstant>,
    /// Square grids (particles across) of the grid sweep (none: no grid sweep).
    #[serde(default)]
    pub grid_nx: Vec<usize>,
    /// Pre-crack of the grid sweep in spacings of the first (coarsest) grid.
    #[serde(default = "two")]
    pub grid_a0_coarse_spacings: usize,
    /// Beams per wall of the wall sweep (none: no wall sweep).
    #[serde(default)]
    pub wall_segments: Vec<u32>,
    /// Honeycomb pre-crack (cells) of the wall sweep.
    #[serde(default = "five")]
    pub honeycomb_cells: usize,
    /// Honeycomb pre-crack (cells) of the ensemble sweep: a length where most grids propagate,
    /// since only propagated runs have a velocity.
    #[serde(default = "twelve")]
    pub ensemble_cells: usize,
    /// Ensemble sizes (none: no ensemble sweep).
    #[serde(default)]
    pub ensemble_sizes: Vec<u32>,
    /// Perturbation level of the ensemble sweep.
    #[serde(default)]
    pub ensemble_level: f64,
}

fn two() -> usize {
    2
}
fn five() -> usize {
    5
}
fn twelve() -> usize {
    12
}

/// The order a break instant's Δt error is designed to have: the Richardson extrapolation of
/// its cases assumes it (the observed order is reported beside it).
fn design_order(i: Option<brittle_core::system::BreakInstant>) -> f64 {
    match i {
        Some(brittle_core::system::BreakInstant::Resolved) => 2.0,
        _ => 1.0,
    }
}

/// A time-step case's name under break instant `i` (the file's name when it lists none).
fn case_name(c: &DtCase, i: Option<brittle_core::system::BreakInstant>) -> String {
    match i {
        None => c.name.clone(),
        Some(brittle_core::system::BreakInstant::Step) => format!("{} [step]", c.name),
        Some(brittle_core::system::BreakInstant::Resolved) => format!("{} [resolved]", c.name),
    }
}

/// One row of `accuracy.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AccuracyRow {
    /// dt | grid | walls | ensemble.
    pub sweep: String,
    /// Case label.
    pub case: String,
    /// The swept parameter's value (Δt/Δt_crit, nx, segments, N).
    pub parameter: f64,
    /// v/c2 (the mean for the ensemble sweep); empty when the crack did not propagate.
    pub v_over_c2: Option<f64>,
    /// |v/c2 − reference| (dt: Richardson value; grid and walls: finest; ensemble: CI half-width).
    pub error: Option<f64>,
    /// The reference the error is taken against.
    pub reference: Option<f64>,
    /// Wall seconds of this row (the sum over the ensemble).
    pub wall_s: f64,
    /// Steps (summed over the ensemble).
    pub steps: u64,
    /// How the row's run ended (empty for rows that summarise several runs or extrapolate).
    pub status: Option<Status>,
    /// What the row is: the failure, the extrapolation, how many of an ensemble propagated.
    pub note: String,
    /// Δt used, s (first run of the row).
    pub dt_s: f64,
    /// Simulated time, s.
    pub t_end_s: f64,
    /// Bonds.
    pub bonds: usize,
    /// Observed order of convergence (dt sweep; on every row of the case).
    pub observed_order: Option<f64>,
}

impl AccuracyStudy {
    /// Parse the TOML text of `path`.
    pub fn parse(text: &str, path: &str) -> Result<AccuracyStudy, EnsembleError> {
        let s: AccuracyStudy = toml::from_str(text).map_err(|e| toml_error(path, text, e))?;
        if s.kind != "accuracy" {
            return Err(EnsembleError::bad(path, "kind", "must be \"accuracy\""));
        }
        if s.dt_fractions.len() < 3 || s.dt_fractions.iter().any(|f| !(f.is_finite() && *f > 0.0 && *f <= 1.0)) {
            return Err(EnsembleError::bad(path, "dt_fractions", "needs at least three fractions in (0, 1]"));
        }
        for c in &s.dt_cases {
            c.scene.build(path, None).map_err(|e| rekey(e, "dt_cases"))?;
        }
        Ok(s)
    }

    /// The quick variant: coarse grids, few steps.
    pub fn quick(&self) -> AccuracyStudy {
        let mut q = self.clone();
        for c in &mut q.dt_cases {
            if c.scene.lattice == "square" {
                c.scene.nx = Some(41);
            } else {
                c.scene.nx = Some(16);
            }
        }
        q.dt_fractions = vec![0.5, 0.25, 0.125];
        q.grid_nx = vec![21, 41];
        q.grid_a0_coarse_spacings = 1;
        q.wall_segments = vec![1, 2];
        q.ensemble_sizes = vec![3, 6];
        q
    }

    /// A rough wall time of the study on `threads` cores, s: each run's estimate
    /// ([`crate::estimate::run_seconds`]) summed (the paper's Δt rows are extrapolated, not run).
    pub fn estimated_seconds(&self, path: &str, threads: usize) -> Result<f64, EnsembleError> {
        let jobs = self.jobs(path)?;
        let total = jobs.iter().map(|j| crate::estimate::run_seconds(&j.3, path)).sum::<Result<f64, EnsembleError>>()?;
        Ok(total / threads.max(1) as f64)
    }

    /// Every independent run of the study, as (sweep, case, parameter, scene keys, key).
    #[allow(clippy::type_complexity)]
    fn jobs(&self, path: &str) -> Result<Vec<(String, String, f64, SceneKeys, Option<RealisationKey>)>, EnsembleError> {
        let mut jobs: Vec<(String, String, f64, SceneKeys, Option<RealisationKey>)> = Vec::new();
        for (c, i) in self.dt_case_instants() {
            for &f in &self.dt_fractions {
                let mut k = c.scene.clone();
                k.dt_fraction = Some(f);
                k.dt_s = None;
                if let Some(i) = i {
                    k.break_instant = Some(i);
                }
                jobs.push(("dt".into(), case_name(c, i), f, k, None));
            }
        }
        let coarse = *self.grid_nx.first().unwrap_or(&51);
        for &nx in &self.grid_nx {
            let ratio = (nx - 1) as f64 / (coarse - 1) as f64;
            if ratio.fract() != 0.0 {
                return Err(EnsembleError::bad(path, "grid_nx", format!("{nx} − 1 spacings are not a multiple of {} − 1: the same physical a0 needs whole spacings", coarse)));
            }
            let k = SceneKeys { nx: Some(nx), a0_over_l0: Some(self.grid_a0_coarse_spacings as f64 * ratio), ..Default::default() };
            jobs.push(("grid".into(), format!("square a0 = {} l0({coarse})", self.grid_a0_coarse_spacings), nx as f64, k, None));
        }
        for &seg in &self.wall_segments {
            let k = SceneKeys { lattice: "honeycomb".into(), crack_cells: Some(self.honeycomb_cells), wall_segments: Some(seg), ..Default::default() };
            jobs.push(("walls".into(), format!("honeycomb {} cells", self.honeycomb_cells), seg as f64, k, None));
        }
        let n_max = self.ensemble_sizes.iter().copied().max().unwrap_or(0);
        for index in 0..n_max {
            let k = SceneKeys { lattice: "honeycomb".into(), crack_cells: Some(self.ensemble_cells), perturbation: self.ensemble_level, ..Default::default() };
            let key = RealisationKey { study_seed: self.seed, kind: LatticeKind::Honeycomb, level: self.ensemble_level, index };
            jobs.push(("ensemble".into(), format!("honeycomb {} cells at {}", self.ensemble_cells, self.ensemble_level), index as f64, k, Some(key)));
        }
        Ok(jobs)
    }

    /// Every time-step case with the break instant it runs under.
    fn dt_case_instants(&self) -> Vec<(&DtCase, Option<brittle_core::system::BreakInstant>)> {
        let instants: Vec<Option<brittle_core::system::BreakInstant>> = if self.break_instants.is_empty() { vec![None] } else { self.break_instants.iter().copied().map(Some).collect() };
        self.dt_cases.iter().flat_map(|c| instants.iter().map(move |&i| (c, i))).collect()
    }

    /// Run every sweep on the current rayon pool, calling `done` after each run.
    pub fn run(&self, path: &str, done: &(dyn Fn() + Sync)) -> Result<Vec<AccuracyRow>, EnsembleError> {
        let jobs = self.jobs(path)?;
        // Longest first: fine time steps and large grids.
        let cost = |j: &(String, String, f64, SceneKeys, Option<RealisationKey>)| match j.0.as_str() {
            "dt" => 1.0 / j.2 * if j.3.lattice == "square" { 10.0 } else { 1.0 },
            "grid" => j.2 * j.2 * j.2 / 1e6,
            _ => 1.0,
        };
        let mut order: Vec<usize> = (0..jobs.len()).collect();
        order.sort_by(|&a, &b| cost(&jobs[b]).total_cmp(&cost(&jobs[a])).then(a.cmp(&b)));
        let results: Vec<(usize, Result<brittle_core::RunResult, String>)> = order
            .par_iter()
            .with_max_len(1)
            .map(|&i| {
                let j = &jobs[i];
                let r = j.3.build(path, j.4).map_err(|e| e.to_string()).and_then(|b| brittle_core::run_strip(&b.scene).map_err(|e| e.to_string()));
                done();
                (i, r)
            })
            .collect();
        let mut by_job: Vec<Option<Result<brittle_core::RunResult, String>>> = vec![None; jobs.len()];
        for (i, r) in results {
            by_job[i] = Some(r);
        }
        let row = |i: usize, j: &(String, String, f64, SceneKeys, Option<RealisationKey>)| -> AccuracyRow {
            let r = by_job[i].as_ref().unwrap();
            match r {
                Ok(r) => AccuracyRow {
                    sweep: j.0.clone(),
                    case: j.1.clone(),
                    parameter: j.2,
                    v_over_c2: r.v_over_c2,
                    error: None,
                    reference: None,
                    wall_s: r.wall_s,
                    steps: r.steps,
                    status: Some(r.status),
                    note: String::new(),
                    dt_s: r.dt_s,
                    t_end_s: r.t_end_s,
                    bonds: r.bonds,
                    observed_order: None,
                },
                Err(e) => AccuracyRow {
                    sweep: j.0.clone(),
                    case: j.1.clone(),
                    parameter: j.2,
                    v_over_c2: None,
                    error: None,
                    reference: None,
                    wall_s: 0.0,
                    steps: 0,
                    status: Some(Status::Failed),
                    note: e.to_string(),
                    dt_s: 0.0,
                    t_end_s: 0.0,
                    bonds: 0,
                    observed_order: None,
                },
            }
        };
        let mut rows = Vec::new();
        // dt: Richardson from the two finest at the break instant's design order (first for the
        // step's instant, second for the resolved one), observed order from the three finest.
        for (c, instant) in self.dt_case_instants() {
            let name = case_name(c, instant);
            let p = design_order(instant.or(c.scene.break_instant));
            let mut rs: Vec<AccuracyRow> = jobs.iter().enumerate().filter(|(_, j)| j.0 == "dt" && j.1 == name).map(|(i, j)| row(i, j)).collect();
            rs.sort_by(|a, b| b.parameter.total_cmp(&a.parameter));
            let n = rs.len();
            let (f1, f2) = (rs[n - 2].parameter, rs[n - 1].parameter);
            let vals: Vec<Option<f64>> = rs.iter().map(|r| r.v_over_c2).collect();
            if let (Some(a), Some(b)) = (vals[n - 2], vals[n - 1]) {
                // v(f) = v0 + C·f^p through the two finest: v0 = b + (b − a)·f2^p/(f1^p − f2^p).
                let reference = b + (b - a) * f2.powf(p) / (f1.powf(p) - f2.powf(p));
                let order = match vals[n - 3] {
                    Some(c0) if (a - b).abs() > 0.0 && (c0 - a).abs() > 0.0 => Some(((c0 - a).abs() / (a - b).abs()).ln() / (rs[n - 3].parameter / f1).ln()),
                    _ => None,
                };
                for r in &mut rs {
                    r.reference = Some(reference);
                    r.error = r.v_over_c2.map(|v| (v - reference).abs());
                    r.observed_order = order;
                }
            }
            // The paper's Δt = 0.01 ns: its cost from the measured cost per step of the finest
            // run (its static pre-load and Δt_crit estimate included, a slight over-estimate
            // that vanishes at millions of steps), next to the error it would remove at the
            // default step.
            let fine = &rs[n - 1];
            if fine.steps > 0 && fine.dt_s > 0.0 {
                let per_step = fine.wall_s / fine.steps as f64;
                let paper_dt = 1e-11;
                let steps = (fine.t_end_s / paper_dt).ceil();
                let default_f = crate::scene_file::default_dt_fraction(c.scene.kind(path).unwrap_or(LatticeKind::Square));
                let at_default = rs.iter().find(|r| (r.parameter - default_f).abs() < 1e-12).and_then(|r| r.error);
                rows.push(AccuracyRow {
                    sweep: "dt-paper".into(),
                    case: name.clone(),
                    parameter: paper_dt * fine.parameter / fine.dt_s,
                    v_over_c2: None,
                    error: None,
                    reference: fine.reference,
                    wall_s: per_step * steps,
                    steps: steps as u64,
                    status: None,
                    note: match at_default {
                        Some(e) => format!("extrapolated; removes an error of {e:.2e} in v/c2 left at the default {default_f}"),
                        None => "extrapolated".into(),
                    },
                    dt_s: paper_dt,
                    t_end_s: fine.t_end_s,
                    bonds: fine.bonds,
                    observed_order: None,
                });
            }
            rows.extend(rs);
        }
        // grid and walls: against the finest.
        for sweep in ["grid", "walls"] {
            let mut rs: Vec<AccuracyRow> = jobs.iter().enumerate().filter(|(_, j)| j.0 == sweep).map(|(i, j)| row(i, j)).collect();
            rs.sort_by(|a, b| a.parameter.total_cmp(&b.parameter));
            if let Some(reference) = rs.last().and_then(|r| r.v_over_c2) {
                for r in &mut rs {
                    r.reference = Some(reference);
                    r.error = r.v_over_c2.map(|v| (v - reference).abs());
                }
            }
            rows.extend(rs);
        }
        // ensemble: CI half-width of the first N realisations.
        let ens: Vec<AccuracyRow> = jobs.iter().enumerate().filter(|(_, j)| j.0 == "ensemble").map(|(i, j)| row(i, j)).collect();
        let mut sizes = self.ensemble_sizes.clone();
        sizes.sort();
        for &n in &sizes {
            let part = &ens[..(n as usize).min(ens.len())];
            let v: Vec<f64> = part.iter().filter_map(|r| r.v_over_c2).collect();
            let ci = ci95(&v);
            rows.push(AccuracyRow {
                sweep: "ensemble".into(),
                case: part.first().map(|r| r.case.clone()).unwrap_or_default(),
                parameter: n as f64,
                v_over_c2: if v.is_empty() { None } else { Some(v.iter().sum::<f64>() / v.len() as f64) },
                error: ci.map(|(lo, hi)| 0.5 * (hi - lo)),
                reference: None,
                wall_s: part.iter().map(|r| r.wall_s).sum(),
                steps: part.iter().map(|r| r.steps).sum(),
                status: None,
                note: format!("{} of {} propagated", v.len(), part.len()),
                dt_s: part.first().map(|r| r.dt_s).unwrap_or(0.0),
                t_end_s: part.iter().map(|r| r.t_end_s).sum(),
                bonds: part.first().map(|r| r.bonds).unwrap_or(0),
                observed_order: None,
            });
        }
        Ok(rows)
    }
}

fn rekey(e: EnsembleError, prefix: &str) -> EnsembleError {
    match e {
        EnsembleError::Bad { path, key, reason } => EnsembleError::Bad { path, key: format!("{prefix}.scene.{key}"), reason },
        other => other,
    }
}
