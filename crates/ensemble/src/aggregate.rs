//! Statistics over realisations: per (level, crack length) the count, mean and standard
//! deviation of v/c2 over propagated runs, the 95 % Student-t confidence interval, and Welch's
//! t-test of each level against the regular grid (level 0).
//!
//! Only propagated runs have a velocity; arrested, timed-out, unstable and failed runs are
//! counted in their own columns and never averaged in. The regular grid is one deterministic
//! run per crack length (its variance is zero), where Welch's test becomes its limit, the
//! one-sample t-test of the perturbed mean against the regular value. A perturbed level with a
//! single velocity has no variance estimate and gets no p-value.

use crate::journal::RunRecord;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// One row of the summary table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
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
    /// Arrested runs.
    pub arrested: usize,
    /// Timed-out runs.
    pub timeout: usize,
    /// Unstable or failed runs.
    pub unstable: usize,
    /// Mean v/c2.
    pub mean_v_over_c2: Option<f64>,
    /// Sample standard deviation of v/c2.
    pub sd_v_over_c2: Option<f64>,
    /// Lower end of the 95 % confidence interval of the mean.
    pub ci95_lo: Option<f64>,
    /// Upper end.
    pub ci95_hi: Option<f64>,
    /// Welch p-value of the difference from level 0 at this crack length.
    pub welch_p_vs_regular: Option<f64>,
}

/// Mean and sample standard deviation.
pub fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = if x.len() > 1 { x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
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

/// Summarise records (any order) into rows sorted by (level, crack).
pub fn summarise(records: &[RunRecord]) -> Vec<SummaryRow> {
    let mut groups: Vec<(f64, f64)> = records.iter().map(|r| (r.level, r.crack)).collect();
    groups.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    groups.dedup();
    let velocities = |level: f64, crack: f64| velocities(records, level, crack);
    groups
        .iter()
        .map(|&(level, crack)| {
            let rs: Vec<&RunRecord> = records.iter().filter(|r| r.level == level && r.crack == crack).collect();
            let v = velocities(level, crack);
            let count = |s: &str| rs.iter().filter(|r| r.status == s).count();
            let (mean, sd) = if v.is_empty() { (None, None) } else { let (m, s) = mean_sd(&v); (Some(m), Some(s)) };
            let ci = ci95(&v);
            // The regular grid is one deterministic run: an exact value, not a sample.
            let regular = velocities(0.0, crack);
            let p = match regular.as_slice() {
                _ if level == 0.0 => None,
                [exact] => welch_p_vs_exact(&v, *exact),
                sample => welch_p(&v, sample),
            };
            SummaryRow {
                level,
                crack,
                gamma_f_over_gamma_0: rs.iter().find_map(|r| r.result.as_ref().map(|x| x.gamma_f_over_gamma_0)).unwrap_or(f64::NAN),
                runs: rs.len(),
                n: v.len(),
                arrested: count("arrested"),
                timeout: count("timeout"),
                unstable: count("unstable") + count("failed"),
                mean_v_over_c2: mean,
                sd_v_over_c2: sd,
                ci95_lo: ci.map(|c| c.0),
                ci95_hi: ci.map(|c| c.1),
                welch_p_vs_regular: p,
            }
        })
        .collect()
}

/// One level-against-level comparison at one crack length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LevelTest {
    /// Crack length.
    pub crack: f64,
    /// The lower level.
    pub level_a: f64,
    /// The higher level.
    pub level_b: f64,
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
}

/// Welch tests of every pair of levels at every crack length, sorted by (crack, a, b); against
/// the regular grid (level 0, one exact value) the one-sample limit.
pub fn level_tests(records: &[RunRecord]) -> Vec<LevelTest> {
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
                out.push(LevelTest { crack: c, level_a: a, level_b: b, n_a: va.len(), n_b: vb.len(), mean_a: mean(&va), mean_b: mean(&vb), welch_p: p });
            }
        }
    }
    out
}
