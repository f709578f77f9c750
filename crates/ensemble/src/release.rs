//! G(v) over a study: per sweep point, level and crack length, the runs' G over the velocity
//! window ([`brittle_core::release`]) against their window velocities, beside the set-up's
//! γf/γ0 for the same cell — the two energies the velocity-versus-energy plot can be drawn
//! with, one measured along the crack and one fixed by the loading.

use crate::journal::RunRecord;

/// One cell's G(v).
#[derive(Clone, Debug, PartialEq)]
pub struct ReleaseRow {
    /// Sweep point (0 without a sweep).
    pub sweep_index: u32,
    /// Perturbation level r̃Δ/l0.
    pub level: f64,
    /// Pre-crack length (a0/l0 or cells).
    pub crack: f64,
    /// Runs with both a window velocity and G over the window.
    pub n: usize,
    /// Their mean v/c2 (the study's normalisation).
    pub mean_v_over_c2: Option<f64>,
    /// Their mean G/γ0.
    pub mean_g_over_gamma_0: Option<f64>,
    /// The sd of G/γ0 (none below two runs).
    pub sd_g_over_gamma_0: Option<f64>,
    /// Its Student-t 95 % half-width.
    pub ci95_g_over_gamma_0: Option<f64>,
    /// The mean G/γf (the lattice's own γf): how much of the set-up's energy the ledger found.
    pub mean_g_over_gamma_f: Option<f64>,
    /// The set-up's γf/γ0, mean over the cell's runs.
    pub gamma_f_over_gamma_0: Option<f64>,
}

/// One row per sweep point, level and crack (in that order) with a logged run, in run order.
pub fn release_rows(records: &[RunRecord]) -> Vec<ReleaseRow> {
    let logged = |r: &&RunRecord| r.result.as_ref().is_some_and(|x| x.breaks.is_some());
    let mut keys: Vec<(u32, f64, f64)> = records.iter().filter(logged).map(|r| (r.sweep_index, r.level, r.crack)).collect();
    keys.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.total_cmp(&b.2)));
    keys.dedup();
    keys.into_iter()
        .map(|(sweep_index, level, crack)| {
            let mut mine: Vec<&RunRecord> = records.iter().filter(logged).filter(|r| r.sweep_index == sweep_index && r.level == level && r.crack == crack).collect();
            // Sums in run order, whatever order the journal holds the runs in.
            mine.sort_by(|a, b| a.id.cmp(&b.id));
            let both: Vec<(f64, f64, f64)> = mine
                .iter()
                .filter_map(|r| {
                    let x = r.result.as_ref()?;
                    let g = x.g_window_j_m2?;
                    Some((x.v_over_c2?, g / x.gamma_0_j_m2, g / x.gamma_f_lattice_j_m2))
                })
                .collect();
            let col = |k: usize| both.iter().map(|t| [t.0, t.1, t.2][k]).collect::<Vec<f64>>();
            let (mv, _, _) = crate::bursts::mean_sd_half(&col(0));
            let (mg, sdg, half) = crate::bursts::mean_sd_half(&col(1));
            let (mf, _, _) = crate::bursts::mean_sd_half(&col(2));
            let gf: Vec<f64> = mine.iter().filter_map(|r| r.result.as_ref().map(|x| x.gamma_f_over_gamma_0)).collect();
            ReleaseRow {
                sweep_index,
                level,
                crack,
                n: both.len(),
                mean_v_over_c2: mv,
                mean_g_over_gamma_0: mg,
                sd_g_over_gamma_0: sdg,
                ci95_g_over_gamma_0: half,
                mean_g_over_gamma_f: mf,
                gamma_f_over_gamma_0: crate::bursts::mean_sd_half(&gf).0,
            }
        })
        .collect()
}
