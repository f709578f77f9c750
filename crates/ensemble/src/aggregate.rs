//! Statistics over realisations: per (level, crack length) every run counted by status, the
//! propagated and branched fractions (Wilson 95 % interval), the mean and standard deviation of
//! v/c2 over propagated runs with its 95 % Student-t confidence interval, and tests against the
//! regular grid (level 0) and between levels: Welch on the velocities, Fisher's exact test on
//! the propagated counts, both Holm-adjusted over each table's family.
//!
//! Only propagated runs have a velocity; arrested, timed-out, unstable and failed runs are
//! counted in their own columns and never averaged in: whether a crack runs at all is compared
//! by Fisher's test instead. The regular grid is one deterministic
//! run per crack length (its variance is zero), where Welch's test becomes its limit, the
//! one-sample t-test of the perturbed mean against the regular value. A perturbed level with a
//! single velocity has no variance estimate and gets no p-value.

use crate::journal::RunRecord;
use crate::stats::{fisher_exact, holm, wilson95};
use brittle_core::Status;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// One row of the summary table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// Sweep point (0 without a sweep).
    pub sweep_index: u32,
    /// The sweep point's values, one per axis.
    pub sweep: Vec<String>,
    /// Perturbation level.
    pub level: f64,
    /// Crack length (a0/l0 or cells).
    pub crack: f64,
    /// γf/γ0 of this crack length.
    pub gamma_f_over_gamma_0: f64,
    /// Runs planned and finished.
    pub runs: usize,
    /// Runs with a velocity.
    pub n: usize,
    /// Propagated runs (with or without a velocity).
    pub propagated: usize,
    /// Arrested runs.
    pub arrested: usize,
    /// Timed-out runs.
    pub timeout: usize,
    /// Unstable runs.
    pub unstable: usize,
    /// Runs that failed to set up.
    pub failed: usize,
    /// Propagated / runs.
    pub propagated_fraction: Option<f64>,
    /// Wilson 95 % interval of the propagated fraction, lower end.
    pub propagated_ci95_lo: Option<f64>,
    /// Upper end.
    pub propagated_ci95_hi: Option<f64>,
    /// Runs whose crack branched / runs.
    pub branched_fraction: Option<f64>,
    /// Mean v/c2.
    pub mean_v_over_c2: Option<f64>,
    /// Sample standard deviation of v/c2 (empty for a single velocity).
    pub sd_v_over_c2: Option<f64>,
    /// Lower end of the 95 % confidence interval of the mean.
    pub ci95_lo: Option<f64>,
    /// Upper end.
    pub ci95_hi: Option<f64>,
    /// Welch p-value of the difference from level 0 at this crack length.
    pub welch_p_vs_regular: Option<f64>,
    /// Holm-adjusted over the table's Welch tests.
    pub welch_p_vs_regular_holm: Option<f64>,
    /// Fisher exact p-value of the propagated fraction against level 0's.
    pub fisher_p_vs_regular: Option<f64>,
    /// Holm-adjusted over the table's Fisher tests.
    pub fisher_p_vs_regular_holm: Option<f64>,
}

/// Mean and sample standard deviation (0 for one value: use [`sd`] where that must be empty).
pub fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = if x.len() > 1 { x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

/// Sample standard deviation; `None` below two values.
pub fn sd(x: &[f64]) -> Option<f64> {
    (x.len() >= 2).then(|| mean_sd(x).1)
}

/// 95 % Student-t confidence interval of the mean.
pub fn ci95(x: &[f64]) -> Option<(f64, f64)> {
    if x.len() < 2 {
        return None;
    }
    let (m, sd) = mean_sd(x);
    let t = StudentsT::new(0.0, 1.0, (x.len() - 1) as f64).ok()?.inverse_cdf(0.975);
    let half = t * sd / (x.len() as f64).sqrt();
    Some((m - half, m + half))
}

/// Two-sided Welch t-test p-value of mean(a) ≠ mean(b); `None` unless both samples have at
/// least two values (a single value has no variance estimate).
pub fn welch_p(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (ma, sa) = mean_sd(a);
    let (mb, sb) = mean_sd(b);
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    let se2 = va + vb;
    if !(se2 > 0.0) {
        return Some(if ma == mb { 1.0 } else { 0.0 });
    }
    let df = se2 * se2 / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    two_sided_t((ma - mb) / se2.sqrt(), df)
}

/// Welch's test against an exactly known value (the deterministic regular grid): its limit as
/// that side's variance vanishes, the one-sample t-test of mean(a) = value.
pub fn welch_p_vs_exact(a: &[f64], value: f64) -> Option<f64> {
    if a.len() < 2 {
        return None;
    }
    let (m, sd) = mean_sd(a);
    let se = sd / (a.len() as f64).sqrt();
    if !(se > 0.0) {
        return Some(if m == value { 1.0 } else { 0.0 });
    }
    two_sided_t((m - value) / se, (a.len() - 1) as f64)
}

fn two_sided_t(t: f64, df: f64) -> Option<f64> {
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    Some(2.0 * (1.0 - dist.cdf(t.abs())))
}

/// The velocities v/c2 of one (level, crack length) in realisation order, so every statistic
/// is independent of the order runs finished in.
pub fn velocities(records: &[RunRecord], level: f64, crack: f64) -> Vec<f64> {
    let mut v: Vec<(u32, f64)> = records
        .iter()
        .filter(|r| r.level == level && r.crack == crack)
        .filter_map(|r| r.result.as_ref().and_then(|x| x.v_over_c2).map(|v| (r.realisation, v)))
        .collect();
    v.sort_by_key(|p| p.0);
    v.into_iter().map(|p| p.1).collect()
}

/// Counts of one (level, crack length): (runs, propagated, branched) and per status.
fn counts(records: &[RunRecord], level: f64, crack: f64) -> (usize, usize, usize, impl Fn(Status) -> usize + '_) {
    let rs: Vec<&RunRecord> = records.iter().filter(|r| r.level == level && r.crack == crack).collect();
    let branched = rs.iter().filter(|r| r.result.as_ref().is_some_and(|x| x.branched)).count();
    let propagated = rs.iter().filter(|r| r.status == Status::Propagated).count();
    let n = rs.len();
    (n, propagated, branched, move |s: Status| rs.iter().filter(|r| r.status == s).count())
}

/// Fisher's exact test of two (propagated, runs) counts.
fn fisher_counts(a: (usize, usize), b: (usize, usize)) -> Option<f64> {
    let (pa, na, pb, nb) = (a.0 as u64, a.1 as u64, b.0 as u64, b.1 as u64);
    fisher_exact(pa, na - pa, pb, nb - pb)
}

/// The records of each sweep point, in sweep order.
fn by_sweep(records: &[RunRecord]) -> Vec<(u32, Vec<String>, Vec<RunRecord>)> {
    let mut idx: Vec<u32> = records.iter().map(|r| r.sweep_index).collect();
    idx.sort();
    idx.dedup();
    idx.into_iter()
        .map(|k| {
            let part: Vec<RunRecord> = records.iter().filter(|r| r.sweep_index == k).cloned().collect();
            (k, part[0].sweep.clone(), part)
        })
        .collect()
}

/// Summarise records (any order) into rows sorted by (sweep point, level, crack); Holm's
/// adjustment runs over the whole table.
pub fn summarise(records: &[RunRecord]) -> Vec<SummaryRow> {
    let mut rows = per_sweep(records, summarise_one, |r, k, shown| {
        r.sweep_index = k;
        r.sweep = shown.to_vec();
    });
    holm_column(&mut rows, |r| r.welch_p_vs_regular, |r, p| r.welch_p_vs_regular_holm = p);
    holm_column(&mut rows, |r| r.fisher_p_vs_regular, |r, p| r.fisher_p_vs_regular_holm = p);
    rows
}

/// `one` applied to each sweep point's records, in sweep order, each row tagged with its point.
fn per_sweep<T>(records: &[RunRecord], one: impl Fn(&[RunRecord]) -> Vec<T>, tag: impl Fn(&mut T, u32, &[String])) -> Vec<T> {
    let mut out = Vec::new();
    for (k, shown, part) in by_sweep(records) {
        let mut rows = one(&part);
        rows.iter_mut().for_each(|r| tag(r, k, &shown));
        out.extend(rows);
    }
    out
}

/// Holm-adjust the p-values `p` of every row (the table is the family) into `adjusted`.
fn holm_column<T>(rows: &mut [T], p: impl Fn(&T) -> Option<f64>, adjusted: impl Fn(&mut T, Option<f64>)) {
    let h = holm(&rows.iter().map(p).collect::<Vec<_>>());
    rows.iter_mut().zip(h).for_each(|(r, v)| adjusted(r, v));
}

/// The rows of one sweep point (Holm columns left empty).
fn summarise_one(records: &[RunRecord]) -> Vec<SummaryRow> {
    let mut groups: Vec<(f64, f64)> = records.iter().map(|r| (r.level, r.crack)).collect();
    groups.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    groups.dedup();
    let velocities = |level: f64, crack: f64| velocities(records, level, crack);
    let rows: Vec<SummaryRow> = groups
        .iter()
        .map(|&(level, crack)| {
            let (runs, propagated, branched, count) = counts(records, level, crack);
            let v = velocities(level, crack);
            let mean = (!v.is_empty()).then(|| mean_sd(&v).0);
            let ci = ci95(&v);
            // The regular grid is one deterministic run: an exact value, not a sample.
            let regular = velocities(0.0, crack);
            let p = match regular.as_slice() {
                _ if level == 0.0 => None,
                [exact] => welch_p_vs_exact(&v, *exact),
                sample => welch_p(&v, sample),
            };
            let (reg_runs, reg_prop, _, _) = counts(records, 0.0, crack);
            let fisher = if level == 0.0 || reg_runs == 0 { None } else { fisher_counts((propagated, runs), (reg_prop, reg_runs)) };
            let wilson = wilson95(propagated, runs);
            let frac = |k: usize| (runs > 0).then(|| k as f64 / runs as f64);
            SummaryRow {
                sweep_index: 0,
                sweep: Vec::new(),
                level,
                crack,
                gamma_f_over_gamma_0: records
                    .iter()
                    .filter(|r| r.level == level && r.crack == crack)
                    .find_map(|r| r.result.as_ref().map(|x| x.gamma_f_over_gamma_0))
                    .unwrap_or(f64::NAN),
                runs,
                n: v.len(),
                propagated,
                arrested: count(Status::Arrested),
                timeout: count(Status::Timeout),
                unstable: count(Status::Unstable),
                failed: count(Status::Failed),
                propagated_fraction: frac(propagated),
                propagated_ci95_lo: wilson.map(|w| w.0),
                propagated_ci95_hi: wilson.map(|w| w.1),
                branched_fraction: frac(branched),
                mean_v_over_c2: mean,
                sd_v_over_c2: sd(&v),
                ci95_lo: ci.map(|c| c.0),
                ci95_hi: ci.map(|c| c.1),
                welch_p_vs_regular: p,
                welch_p_vs_regular_holm: None,
                fisher_p_vs_regular: fisher,
                fisher_p_vs_regular_holm: None,
            }
        })
        .collect();
    rows
}

/// One level-against-level comparison at one crack length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LevelTest {
    /// Sweep point (0 without a sweep).
    pub sweep_index: u32,
    /// The sweep point's values, one per axis.
    pub sweep: Vec<String>,
    /// Crack length.
    pub crack: f64,
    /// The lower level.
    pub level_a: f64,
    /// The higher level.
    pub level_b: f64,
    /// Runs at level a.
    pub runs_a: usize,
    /// Runs at level b.
    pub runs_b: usize,
    /// Propagated runs at level a.
    pub propagated_a: usize,
    /// Propagated runs at level b.
    pub propagated_b: usize,
    /// Velocities at level a.
    pub n_a: usize,
    /// Velocities at level b.
    pub n_b: usize,
    /// Mean v/c2 at a.
    pub mean_a: Option<f64>,
    /// Mean v/c2 at b.
    pub mean_b: Option<f64>,
    /// Welch p-value of mean_a ≠ mean_b.
    pub welch_p: Option<f64>,
    /// Holm-adjusted over the table's Welch tests.
    pub welch_p_holm: Option<f64>,
    /// Fisher exact p-value of propagated_a/runs_a ≠ propagated_b/runs_b.
    pub fisher_p: Option<f64>,
    /// Holm-adjusted over the table's Fisher tests.
    pub fisher_p_holm: Option<f64>,
}

/// Welch and Fisher tests of every pair of levels at every crack length within each sweep
/// point, sorted by (sweep point, crack, a, b); against the regular grid (level 0, one exact
/// value) Welch's one-sample limit. Holm's adjustment runs over the whole table.
pub fn level_tests(records: &[RunRecord]) -> Vec<LevelTest> {
    let mut out = per_sweep(records, level_tests_one, |t, k, shown| {
        t.sweep_index = k;
        t.sweep = shown.to_vec();
    });
    holm_column(&mut out, |t| t.welch_p, |t, p| t.welch_p_holm = p);
    holm_column(&mut out, |t| t.fisher_p, |t, p| t.fisher_p_holm = p);
    out
}

fn level_tests_one(records: &[RunRecord]) -> Vec<LevelTest> {
    let mut levels: Vec<f64> = records.iter().map(|r| r.level).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let mut cracks: Vec<f64> = records.iter().map(|r| r.crack).collect();
    cracks.sort_by(f64::total_cmp);
    cracks.dedup();
    let v = |level: f64, crack: f64| velocities(records, level, crack);
    let mut out = Vec::new();
    for &c in &cracks {
        for (i, &a) in levels.iter().enumerate() {
            for &b in &levels[i + 1..] {
                let (va, vb) = (v(a, c), v(b, c));
                let mean = |x: &[f64]| (!x.is_empty()).then(|| mean_sd(x).0);
                let p = if a == 0.0 && va.len() == 1 { welch_p_vs_exact(&vb, va[0]) } else { welch_p(&va, &vb) };
                let (ra, pa, _, _) = counts(records, a, c);
                let (rb, pb, _, _) = counts(records, b, c);
                out.push(LevelTest {
                    sweep_index: 0,
                    sweep: Vec::new(),
                    crack: c,
                    level_a: a,
                    level_b: b,
                    runs_a: ra,
                    runs_b: rb,
                    propagated_a: pa,
                    propagated_b: pb,
                    n_a: va.len(),
                    n_b: vb.len(),
                    mean_a: mean(&va),
                    mean_b: mean(&vb),
                    welch_p: p,
                    welch_p_holm: None,
                    fisher_p: fisher_counts((pa, ra), (pb, rb)),
                    fisher_p_holm: None,
                });
            }
        }
    }
    out
}
