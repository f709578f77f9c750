//! Adaptive ensembles: a study's `[adaptive]` table runs each cell (level × crack length) in
//! batches of realisations until the answer asked for is as precise as asked, or a cap.
//!
//! Every decision is a pure function of complete batches: cell realisations 0 … n−1 in index
//! order, never of which runs happened to finish first. So the runs done, and every table, are
//! the same on any number of threads, across shards and after any interruption: a study simply
//! asks, with whatever its journal holds, which runs the decisions need next, until none. A
//! cell's realisation k keeps the key it has in a fixed study, so an adaptive study's first N
//! runs of a cell are a fixed study's N runs.
//!
//! The rule stops on **precision**, never on significance: a cell closes when the 95 %
//! half-width of its estimate — which depends on the spread, not on where the estimate lies —
//! is at most `half_width`. Stopping on the sample spread still favours stopping when the spread
//! came out small, so the reported intervals' coverage under the rule is measured by simulation
//! (the tests below: ten thousand synthetic studies per case).

use crate::journal::RunRecord;
use crate::study::{Plan, PlannedRun};
use crate::EnsembleError;
use std::collections::{HashMap, HashSet};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// What an adaptive study makes precise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// The 95 % half-width of each cell's mean v/c2 (Student t).
    Mean,
    /// The 95 % half-width of each level's difference in mean v/c2 from the reference level at
    /// the same crack length (Welch), realisation k at both.
    Difference,
    /// Half the width of the Wilson 95 % interval of each cell's propagated fraction.
    Propagated,
}

/// The `[adaptive]` table as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveKeys {
    /// `"mean"`, `"difference"` or `"propagated"`.
    pub target: String,
    /// The 95 % half-width to reach (v/c2, or a fraction for `"propagated"`).
    pub half_width: f64,
    /// Realisations added to an open cell at each decision (at least 2).
    pub batch: u32,
    /// Realisations every cell runs before its first decision.
    pub min_realisations: u32,
    /// The cap.
    pub max_realisations: u32,
    /// `"difference"`: the level every other is compared with (one of `levels`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_level: Option<f64>,
}

/// The checked rule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adaptive {
    /// What is made precise.
    pub target: Target,
    /// The half-width to reach.
    pub half_width: f64,
    /// Realisations per added batch.
    pub batch: u32,
    /// Realisations before the first decision.
    pub min_realisations: u32,
    /// The cap.
    pub max_realisations: u32,
    /// The reference level of `"difference"`.
    pub reference_level: Option<f64>,
}

impl AdaptiveKeys {
    /// Check against the study's `levels`; errors name `adaptive.KEY` in `path`.
    pub fn check(&self, path: &str, levels: &[f64]) -> Result<Adaptive, EnsembleError> {
        let bad = |k: &str, why: String| EnsembleError::bad(path, &format!("adaptive.{k}"), why);
        let target = match self.target.as_str() {
            "mean" => Target::Mean,
            "difference" => Target::Difference,
            "propagated" => Target::Propagated,
            t => return Err(bad("target", format!("\"{t}\" is not one of \"mean\", \"difference\", \"propagated\""))),
        };
        if !(self.half_width.is_finite() && self.half_width > 0.0) {
            return Err(bad("half_width", format!("{} must be a number > 0", self.half_width)));
        }
        if self.batch < 2 {
            return Err(bad("batch", format!("{} must be at least 2 (a batch of one is a decision after every run)", self.batch)));
        }
        if self.min_realisations < 2 {
            return Err(bad("min_realisations", format!("{} must be at least 2 (one run has no spread)", self.min_realisations)));
        }
        if self.min_realisations > self.max_realisations {
            return Err(bad("min_realisations", format!("{} is more than max_realisations = {}", self.min_realisations, self.max_realisations)));
        }
        match (target, self.reference_level) {
            (Target::Difference, None) => return Err(bad("reference_level", "is needed by target = \"difference\": the level the others are compared with".into())),
            (Target::Difference, Some(r)) if !levels.contains(&r) => return Err(bad("reference_level", format!("{r} is not one of the study's levels {levels:?}"))),
            (Target::Mean | Target::Propagated, Some(_)) => return Err(bad("reference_level", format!("is used only by target = \"difference\", not \"{}\"", self.target))),
            _ => {}
        }
        Ok(Adaptive { target, half_width: self.half_width, batch: self.batch, min_realisations: self.min_realisations, max_realisations: self.max_realisations, reference_level: self.reference_level })
    }
}

/// One realisation's outcome as the rule sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obs {
    /// v/c2, when the run has a velocity.
    pub v: Option<f64>,
    /// Whether it propagated.
    pub propagated: bool,
}

/// Why a cell stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// It holds the values its pilot said the target needs.
    Target,
    /// It ran `max_realisations` first.
    MaxRealisations,
    /// None of its runs had a velocity (nothing to average; its propagated fraction says so).
    NoVelocities,
    /// The regular grid (level 0): one deterministic run.
    Regular,
    /// The reference level: as many as the comparisons with it needed.
    Reference,
}

impl StopReason {
    /// The name in tables.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Target => "target",
            StopReason::MaxRealisations => "max_realisations",
            StopReason::NoVelocities => "no velocities",
            StopReason::Regular => "regular grid",
            StopReason::Reference => "reference",
        }
    }
}

/// A cell's (or a comparison's) decision from the outcomes so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// Realisations the decision needs (open) or used (closed).
    pub realisations: u32,
    /// Why it closed; `None` while open (its first `realisations` runs are not all done).
    pub stopped: Option<StopReason>,
    /// The reported 95 % half-width (Stein's, or Wilson's for `"propagated"`), once closed.
    pub half_width: Option<f64>,
    /// The reported estimate (its centre), once closed.
    pub estimate: Option<f64>,
    /// The realisations it is expected to end with: its own once closed; while open, what
    /// its pilot asks for at the fraction of runs with a value so far, within the cap.
    pub expected: u32,
}

/// The other side of a `"difference"` comparison.
#[derive(Clone, Copy, Debug)]
pub enum Reference<'a> {
    /// No comparison (`"mean"`, `"propagated"`).
    None,
    /// The reference level's outcomes, realisation k beside k.
    Sampled(&'a [Obs]),
    /// The regular grid's one deterministic run as the reference (its variance is zero): its
    /// v/c2, when it has one.
    Exact(Option<f64>),
}

/// Student-t 95 % quantile on `df` degrees of freedom.
fn t975(df: f64) -> f64 {
    StudentsT::new(0.0, 1.0, df).map(|t| t.inverse_cdf(0.975)).unwrap_or(f64::INFINITY)
}

/// Half the Wilson 95 % interval's width for `x` of `n`.
pub fn wilson_half_width(x: usize, n: usize) -> Option<f64> {
    crate::stats::wilson95(x, n).map(|(lo, hi)| 0.5 * (hi - lo))
}

/// What the rule estimates from realisation k: v/c2 (`"mean"`), the paired difference
/// v_L,k − v_R,k (`"difference"`; the regular grid's one run stands for every k), or whether
/// it propagated (1 or 0, `"propagated"`); `None` where there is no value.
fn value(a: &Adaptive, o: &Obs, r: Option<&Obs>, exact: Option<f64>) -> Option<f64> {
    match a.target {
        Target::Mean => o.v,
        Target::Propagated => Some(if o.propagated { 1.0 } else { 0.0 }),
        Target::Difference => Some(o.v? - r.and_then(|r| r.v).or(exact)?),
    }
}

/// The decision for one cell (or one comparison) from `obs`, its outcomes in realisation order
/// as far as they are complete from 0 (and the reference's, for `"difference"`).
///
/// `"mean"` and `"difference"` follow Stein's two-stage rule in batches. The pilot is the
/// first `min_realisations` (extended by batches until it holds two values); its sd s0 on
/// df0 = values − 1 sets the values the cell needs, n* = ⌈(t_{df0}·s0/h)²⌉; batches are added
/// until the cell holds n* values or the cap. The reported interval is the mean of all its
/// values ± t_{df0}·s0/√n. For normal values it covers exactly 95 % whatever n the pilot chose
/// (the mean of the values is independent of s0), which stopping on the running sd does not
/// (measured: 0.939 at the target's scale): after the pilot, decisions count values, never
/// look at them. `"propagated"` sizes the cell from the pilot the same way — n* from the
/// Wilson interval's point nearest ½ — and reports the Wilson interval of all its runs.
pub fn decide(a: &Adaptive, obs: &[Obs], reference: Reference<'_>) -> Decision {
    let max = a.max_realisations as usize;
    let (refs, exact) = match reference {
        Reference::Sampled(r) => (Some(r), None),
        Reference::Exact(v) => (None, Some(v)),
        Reference::None => (None, None),
    };
    let available = refs.map_or(obs.len(), |r| obs.len().min(r.len()));
    let values: Vec<Option<f64>> = (0..available).map(|k| value(a, &obs[k], refs.map(|r| &r[k]), exact.flatten())).collect();
    let open = |n: usize, expected: usize| Decision { realisations: n as u32, stopped: None, half_width: None, estimate: None, expected: expected.clamp(n, max) as u32 };
    let step = |n: usize| (n + a.batch as usize).min(max);
    // The pilot.
    let mut n = (a.min_realisations as usize).min(max);
    let pilot: Vec<f64> = loop {
        if available < n {
            return open(n, n);
        }
        let v: Vec<f64> = values[..n].iter().flatten().copied().collect();
        if v.is_empty() && a.target != Target::Propagated {
            return Decision { realisations: n as u32, stopped: Some(StopReason::NoVelocities), half_width: None, estimate: None, expected: n as u32 };
        }
        if v.len() >= 2 {
            break v;
        }
        if n >= max {
            return Decision { realisations: n as u32, stopped: Some(StopReason::MaxRealisations), half_width: None, estimate: v.first().copied(), expected: n as u32 };
        }
        n = step(n);
    };
    let need = needed(a, &pilot);
    let t0 = t975((pilot.len() - 1) as f64);
    let s0 = crate::aggregate::mean_sd(&pilot).1;
    let mut seen = (0usize, 0usize);
    loop {
        if available < n {
            // The values so far per realisation so far, to size what the pilot asks for.
            let per = seen.1 as f64 / seen.0.max(1) as f64;
            return open(n, if per > 0.0 { (need as f64 / per).ceil() as usize } else { max });
        }
        let v: Vec<f64> = values[..n].iter().flatten().copied().collect();
        seen = (n, v.len());
        let centre = crate::aggregate::mean_sd(&v).0;
        let half = match a.target {
            Target::Propagated => wilson_half_width(v.iter().filter(|&&x| x > 0.5).count(), v.len()),
            _ => Some(t0 * s0 / (v.len() as f64).sqrt()),
        };
        let estimate = Some(match a.target {
            Target::Propagated => crate::stats::wilson95(v.iter().filter(|&&x| x > 0.5).count(), v.len()).map_or(centre, |(lo, hi)| 0.5 * (lo + hi)),
            _ => centre,
        });
        if v.len() >= need {
            return Decision { realisations: n as u32, stopped: Some(StopReason::Target), half_width: half, estimate, expected: n as u32 };
        }
        if n >= max {
            return Decision { realisations: n as u32, stopped: Some(StopReason::MaxRealisations), half_width: half, estimate, expected: n as u32 };
        }
        n = step(n);
    }
}

/// The values a cell needs, from its pilot.
fn needed(a: &Adaptive, pilot: &[f64]) -> usize {
    let h = a.half_width;
    match a.target {
        Target::Propagated => {
            let k = pilot.iter().filter(|&&x| x > 0.5).count();
            let (lo, hi) = crate::stats::wilson95(k, pilot.len()).unwrap_or((0.0, 1.0));
            let p = 0.5f64.clamp(lo, hi);
            ((Z95 * Z95 * p * (1.0 - p) / (h * h)).ceil() as usize).max(pilot.len())
        }
        _ => {
            let t0 = t975((pilot.len() - 1) as f64);
            let s0 = crate::aggregate::mean_sd(pilot).1;
            ((t0 * s0 / h).powi(2).ceil() as usize).max(2)
        }
    }
}

/// The normal 97.5 % quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// The outcomes of a cell complete from realisation 0: `by_index[k]` is realisation k's, when
/// done; the prefix up to the first missing one.
pub fn complete_prefix(by_index: &[Option<Obs>]) -> Vec<Obs> {
    by_index.iter().map_while(|o| *o).collect()
}

/// One cell of an adaptive study and its decision.
#[derive(Clone, Debug, PartialEq)]
pub struct CellState {
    /// Sweep point.
    pub sweep_index: u32,
    /// Level.
    pub level: f64,
    /// Crack length.
    pub crack: f64,
    /// The cell's decision (for `"difference"`: its comparison's with the reference level; the
    /// reference's own cell runs what its comparisons need).
    pub decision: Decision,
}

impl CellState {
    /// Whether the cell still needs runs.
    pub fn open(&self) -> bool {
        self.decision.stopped.is_none()
    }
}

/// A record as the rule sees it.
fn obs_of(r: &RunRecord) -> Obs {
    let v = r.result.as_ref().and_then(|x| x.v_over_c2);
    Obs { v, propagated: r.status == brittle_core::Status::Propagated }
}

/// The decision of the comparison of `level` with the reference level `rl` (`"difference"`)
/// from their outcomes so far: realisation k beside k, or against the regular grid's one run
/// (its value exact) on whichever side is level 0. The regular grid against a sampled
/// reference decides on the reference's runs, and the difference's sign flips.
fn comparison(a: &Adaptive, level: f64, rl: f64, obs: &[Obs], refs: &[Obs]) -> Decision {
    let waiting = |n: u32| Decision { realisations: n, stopped: None, half_width: None, estimate: None, expected: a.min_realisations };
    if level == 0.0 {
        match obs.first() {
            None => waiting(1),
            Some(o) => {
                let d = decide(a, refs, Reference::Exact(o.v));
                Decision { estimate: d.estimate.map(|e| -e), ..d }
            }
        }
    } else if rl == 0.0 {
        match refs.first() {
            None => waiting(a.min_realisations),
            Some(o) => decide(a, obs, Reference::Exact(o.v)),
        }
    } else {
        decide(a, obs, Reference::Sampled(refs))
    }
}

/// Every cell's decision from the records so far.
pub fn cells(plan: &Plan, records: &[RunRecord]) -> Vec<CellState> {
    let Some(a) = plan.adaptive else { return Vec::new() };
    let s = &plan.study;
    let mut by_cell: HashMap<(u32, u64, u64), Vec<Option<Obs>>> = HashMap::new();
    for r in records {
        let v = by_cell.entry((r.sweep_index, r.level.to_bits(), r.crack.to_bits())).or_default();
        let k = r.realisation as usize;
        if v.len() <= k {
            v.resize(k + 1, None);
        }
        v[k] = Some(obs_of(r));
    }
    let prefix = |sp: usize, level: f64, crack: f64| by_cell.get(&(sp as u32, level.to_bits(), crack.to_bits())).map(|v| complete_prefix(v)).unwrap_or_default();
    let regular = Decision { realisations: 1, stopped: Some(StopReason::Regular), half_width: None, estimate: None, expected: 1 };
    let mut out = Vec::new();
    for sp in 0..plan.sweep.len() {
        for &crack in &s.cracks {
            let (mut reference_needs, mut reference_expected) = (0u32, 0u32);
            let mut reference_open = false;
            for &level in &s.levels {
                let obs = prefix(sp, level, crack);
                let decision = match (a.target, a.reference_level) {
                    (Target::Difference, Some(rl)) if level == rl => continue,
                    (Target::Difference, Some(rl)) => {
                        let d = comparison(&a, level, rl, &obs, &prefix(sp, rl, crack));
                        if rl != 0.0 {
                            reference_needs = reference_needs.max(d.realisations);
                            reference_expected = reference_expected.max(d.expected);
                            reference_open |= d.stopped.is_none();
                        }
                        if level == 0.0 {
                            out.push(CellState { sweep_index: sp as u32, level, crack, decision: Decision { realisations: 1, expected: 1, ..d } });
                            continue;
                        }
                        d
                    }
                    _ if level == 0.0 => regular,
                    _ => decide(&a, &obs, Reference::None),
                };
                out.push(CellState { sweep_index: sp as u32, level, crack, decision });
            }
            if let (Target::Difference, Some(rl)) = (a.target, a.reference_level) {
                let decision = if rl == 0.0 {
                    regular
                } else {
                    let n = reference_needs.max(a.min_realisations);
                    Decision { realisations: n, stopped: (!reference_open).then_some(StopReason::Reference), half_width: None, estimate: None, expected: reference_expected.max(n) }
                };
                out.push(CellState { sweep_index: sp as u32, level: rl, crack, decision });
            }
        }
    }
    out.sort_by(|x, y| x.sweep_index.cmp(&y.sweep_index).then(x.level.total_cmp(&y.level)).then(x.crack.total_cmp(&y.crack)));
    out
}

/// Realisations per cell (level 0 once): the worst case, every perturbed cell at the cap; and
/// the expected, from the decisions on `records` (the pilot: see [`Decision::expected`]).
pub fn planned_totals(plan: &Plan, records: &[RunRecord]) -> (u64, u64) {
    let Some(a) = plan.adaptive else { return (plan.runs.len() as u64, plan.runs.len() as u64) };
    let s = &plan.study;
    let per_point: u64 = s.levels.iter().map(|&l| if l == 0.0 { 1 } else { a.max_realisations as u64 }).sum::<u64>() * s.cracks.len() as u64;
    let worst = per_point * plan.sweep.len() as u64;
    let expected = cells(plan, records).iter().map(|c| c.decision.expected as u64).sum();
    (worst, expected)
}

/// The runs the decisions need next that `records` do not hold, longest expected first; none
/// once every cell is closed.
pub fn next_runs(plan: &Plan, records: &[RunRecord]) -> Result<Vec<PlannedRun>, EnsembleError> {
    let done: HashSet<&str> = records.iter().map(|r| r.id.as_str()).collect();
    let mut runs = Vec::new();
    for c in cells(plan, records) {
        for r in 0..c.decision.realisations {
            let id = plan.run_id(c.sweep_index as usize, c.level, r, c.crack);
            if !done.contains(id.as_str()) {
                runs.push(plan.study.planned_run(&plan.sweep, plan.kind, c.sweep_index as usize, c.level, r, c.crack, &plan.path)?);
            }
        }
    }
    runs.sort_by(|a, b| b.cost.total_cmp(&a.cost).then_with(|| a.id.cmp(&b.id)));
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A standard normal draw (Box–Muller).
    fn normal(r: &mut Xoshiro256PlusPlus) -> f64 {
        let (u, w) = (1.0 - r.random::<f64>(), r.random::<f64>());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * w).cos()
    }

    /// A gamma draw of whole `shape` and unit scale: a sum of exponentials.
    fn gamma(r: &mut Xoshiro256PlusPlus, shape: u32) -> f64 {
        (0..shape).map(|_| -(1.0 - r.random::<f64>()).ln()).sum()
    }

    /// The shipped study's rule: pilots of 20 (the fixed study's realisations), batches of 10,
    /// at most 200.
    fn rule(target: Target, half_width: f64) -> Adaptive {
        Adaptive { target, half_width, batch: 10, min_realisations: 20, max_realisations: 200, reference_level: None }
    }

    /// Draw a whole synthetic cell of `max` outcomes, then let the rule decide on it as a study
    /// would (it only ever reads the prefix it asked for).
    fn cell(rng: &mut Xoshiro256PlusPlus, max: usize, p_velocity: f64, draw: &dyn Fn(&mut Xoshiro256PlusPlus) -> f64) -> Vec<Obs> {
        (0..max)
            .map(|_| {
                let with_v = rng.random::<f64>() < p_velocity;
                let v = draw(rng);
                Obs { v: with_v.then_some(v), propagated: with_v }
            })
            .collect()
    }

    /// Coverage of the reported 95 % interval of the mean under the stopping rule, over
    /// `studies` synthetic cells drawn from `draw` (true mean `mu`), and the mean runs used.
    fn coverage(a: &Adaptive, seed: u64, p_velocity: f64, mu: f64, draw: &dyn Fn(&mut Xoshiro256PlusPlus) -> f64) -> (f64, f64, usize) {
        let studies = STUDIES;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (mut covered, mut with_interval, mut runs) = (0usize, 0usize, 0usize);
        for _ in 0..studies {
            let obs = cell(&mut rng, 200, p_velocity, draw);
            let d = decide(a, &obs, Reference::None);
            assert!(d.stopped.is_some());
            runs += d.realisations as usize;
            if let (Some(m), Some(h)) = (d.estimate, d.half_width) {
                with_interval += 1;
                covered += usize::from((m - mu).abs() <= h);
            }
        }
        (covered as f64 / with_interval as f64, runs as f64 / studies as f64, with_interval)
    }

    const STUDIES: usize = 10_000;

    /// Coverage of the reported 95 % intervals of `"mean"` under the rule, 10,000 synthetic
    /// cells a case (Monte Carlo sd of a coverage 0.0022): normal velocities of small, middling
    /// and large spread against the target (stopping at the pilot, after a few batches, at the
    /// cap), some runs without a velocity, a skewed law and a second pilot size. The skewed
    /// law is a shifted gamma of shape 10 (skewness 0.63), past the shipped honeycomb cells'
    /// pooled skewness (−0.46 … 0.27); at skewness 1 the coverage is 0.936–0.941, at 1.4 0.925–0.933
    /// (measured): Stein's interval is exact for normal values and a t interval all the same.
    #[test]
    fn the_reported_mean_intervals_cover_95_per_cent_under_the_rule() {
        let mut table = Vec::new();
        for (case, seed, sd, p_velocity, min) in [("normal, sd 0.005", 1, 0.005, 1.0, 20), ("normal, sd 0.02", 2, 0.02, 1.0, 20), ("normal, sd 0.03, 60 % with v", 3, 0.03, 0.6, 20), ("normal, sd 0.084", 4, 0.084, 1.0, 20), ("normal, sd 0.02, pilot 10", 5, 0.02, 1.0, 10)] {
            let a = Adaptive { min_realisations: min, ..rule(Target::Mean, 0.01) };
            let (c, runs, k) = coverage(&a, seed, p_velocity, 0.3, &move |r: &mut Xoshiro256PlusPlus| 0.3 + sd * normal(r));
            table.push((case, c, runs, k));
        }
        for (case, seed, sd) in [("gamma shape 10, sd 0.015", 6, 0.015), ("gamma shape 10, sd 0.03", 7, 0.03)] {
            let scale = sd / 10f64.sqrt();
            let (c, runs, k) = coverage(&rule(Target::Mean, 0.01), seed, 1.0, 0.1 + 10.0 * scale, &move |r: &mut Xoshiro256PlusPlus| 0.1 + scale * gamma(r, 10));
            table.push((case, c, runs, k));
        }
        for (case, c, runs, k) in &table {
            println!("{case}: coverage {c:.4} over {k} intervals, {runs:.1} realisations a cell on average");
        }
        for (case, c, _, _) in &table {
            assert!((0.94..=0.96).contains(c), "{case}: coverage {c}");
        }
        // Cells that never propagate stop after their pilot, with no interval.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
        let none = cell(&mut rng, 200, 0.0, &|_| 0.3);
        assert_eq!(decide(&rule(Target::Mean, 0.01), &none, Reference::None), Decision { realisations: 20, stopped: Some(StopReason::NoVelocities), half_width: None, estimate: None, expected: 20 });
    }

    /// `"difference"`: level L against a sampled reference, realisation k beside k, normal
    /// velocities of different spreads and propagation; and against the regular grid's exact
    /// value. `"propagated"`: each synthetic cell draws its own true fraction p uniformly (the
    /// usual way to rate a binomial interval: the Wilson interval's coverage oscillates with p
    /// and n, measured 0.937–0.970 at fixed p ∈ {0.02 … 0.95}), so its average is asserted.
    #[test]
    fn the_reported_difference_and_propagated_intervals_cover_95_per_cent() {
        let a = Adaptive { reference_level: Some(0.04), ..rule(Target::Difference, 0.01) };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let (mut hit, mut k) = (0, 0);
        for _ in 0..STUDIES {
            let l = cell(&mut rng, 200, 0.8, &|r| 0.25 + 0.03 * normal(r));
            let refs = cell(&mut rng, 200, 0.95, &|r| 0.30 + 0.015 * normal(r));
            let d = decide(&a, &l, Reference::Sampled(&refs));
            if let (Some(m), Some(h)) = (d.estimate, d.half_width) {
                k += 1;
                hit += usize::from((m + 0.05).abs() <= h);
            }
        }
        let sampled = hit as f64 / k as f64;
        let exact = {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(10);
            let (mut hit, mut k) = (0, 0);
            for _ in 0..STUDIES {
                let l = cell(&mut rng, 200, 1.0, &|r| 0.3 + 0.02 * normal(r));
                let d = decide(&a, &l, Reference::Exact(Some(0.28)));
                if let (Some(m), Some(h)) = (d.estimate, d.half_width) {
                    k += 1;
                    hit += usize::from((m - 0.02).abs() <= h);
                }
            }
            hit as f64 / k as f64
        };
        let p = Adaptive { half_width: 0.1, ..rule(Target::Propagated, 0.1) };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut hit = 0;
        for _ in 0..STUDIES {
            let truth = rng.random::<f64>();
            let obs: Vec<Obs> = (0..200).map(|_| if rng.random::<f64>() < truth { Obs { v: Some(0.3), propagated: true } } else { Obs { v: None, propagated: false } }).collect();
            let d = decide(&p, &obs, Reference::None);
            let n = d.realisations as usize;
            let (lo, hi) = crate::stats::wilson95(obs[..n].iter().filter(|o| o.propagated).count(), n).unwrap();
            hit += usize::from(lo <= truth && truth <= hi);
        }
        let propagated = hit as f64 / STUDIES as f64;
        println!("difference, sampled reference: {sampled:.4}; against the regular grid: {exact:.4}; propagated, p uniform: {propagated:.4}");
        for (what, c) in [("difference, sampled", sampled), ("difference, exact", exact), ("propagated", propagated)] {
            assert!((0.94..=0.96).contains(&c), "{what}: coverage {c}");
        }
    }
}
