//! Statistics over realisations: per (level, crack length) the count, mean and standard
//! deviation of v/c2 over propagated runs, the 95 % Student-t confidence interval, and Welch's
//! t-test of each level against the regular grid (level 0).
//!
//! Only propagated runs have a velocity; arrested, timed-out, unstable and failed runs are
//! counted in their own columns and never averaged in. The regular grid is one deterministic
//! run per crack length (its variance is zero), where Welch's test becomes its limit, the
//! one-sample t-test of the perturbed mean against the regular value.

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

/// Two-sided Welch t-test p-value of mean(a) ≠ mean(b). With one side of zero variance it is
/// the one-sample test of the other side against that value; `None` when undefined.
pub fn welch_p(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.is_empty() || b.is_empty() || a.len() + b.len() < 3 {
        return None;
    }
    let (ma, sa) = mean_sd(a);
    let (mb, sb) = mean_sd(b);
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    let se2 = va + vb;
    if !(se2 > 0.0) {
        return if ma == mb { Some(1.0) } else { Some(0.0) };
    }
    let mut df_den = 0.0;
    if va > 0.0 {
        if a.len() < 2 {
            return None;
        }
        df_den += va * va / (a.len() - 1) as f64;
    }
    if vb > 0.0 {
        if b.len() < 2 {
            return None;
        }
        df_den += vb * vb / (b.len() - 1) as f64;
    }
    let df = se2 * se2 / df_den;
    let t = (ma - mb) / se2.sqrt();
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    Some(2.0 * (1.0 - dist.cdf(t.abs())))
}

/// Summarise records (any order) into rows sorted by (level, crack).
pub fn summarise(records: &[RunRecord]) -> Vec<SummaryRow> {
    let mut groups: Vec<(f64, f64)> = records.iter().map(|r| (r.level, r.crack)).collect();
    groups.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    groups.dedup();
    let velocities = |level: f64, crack: f64| -> Vec<f64> {
        let mut v: Vec<(u32, f64)> = records
            .iter()
            .filter(|r| r.level == level && r.crack == crack)
            .filter_map(|r| r.result.as_ref().and_then(|x| x.v_over_c2).map(|v| (r.realisation, v)))
            .collect();
        v.sort_by_key(|p| p.0);
        v.into_iter().map(|p| p.1).collect()
    };
    groups
        .iter()
        .map(|&(level, crack)| {
            let rs: Vec<&RunRecord> = records.iter().filter(|r| r.level == level && r.crack == crack).collect();
            let v = velocities(level, crack);
            let count = |s: &str| rs.iter().filter(|r| r.status == s).count();
            let (mean, sd) = if v.is_empty() { (None, None) } else { let (m, s) = mean_sd(&v); (Some(m), Some(s)) };
            let ci = ci95(&v);
            let p = if level == 0.0 { None } else { welch_p(&v, &velocities(0.0, crack)) };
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
