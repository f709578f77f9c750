//! The break logs of a strip study as tables: every break keyed by its run (its journal id,
//! and the level, realisation and crack `runs.csv` has), every burst, and
//! the burst statistics per sweep point and level ([`brittle_ensemble::bursts`]).

use brittle_ensemble::bursts::BurstStats;
use brittle_ensemble::journal::RunRecord;
use polars::prelude::*;

/// The runs that kept a break log, with it.
fn logged(records: &[RunRecord]) -> Vec<(&RunRecord, &brittle_core::result::RunResult)> {
    records.iter().filter_map(|r| r.result.as_ref().filter(|x| x.breaks.is_some()).map(|x| (r, x))).collect()
}

/// One row per break: run, level, crack, then the break.
pub fn breaks_frame(records: &[RunRecord]) -> PolarsResult<DataFrame> {
    let rows: Vec<(&RunRecord, &brittle_core::breaks::BreakEvent)> = logged(records).into_iter().flat_map(|(r, x)| x.breaks.iter().flatten().map(move |b| (r, b))).collect();
    DataFrame::new_infer_height(vec![
        Column::new("id".into(), rows.iter().map(|(r, _)| r.id.clone()).collect::<Vec<_>>()),
        Column::new("level".into(), rows.iter().map(|(r, _)| r.level).collect::<Vec<_>>()),
        Column::new("realisation".into(), rows.iter().map(|(r, _)| r.realisation).collect::<Vec<_>>()),
        Column::new("crack".into(), rows.iter().map(|(r, _)| r.crack).collect::<Vec<_>>()),
        Column::new("t_s".into(), rows.iter().map(|(_, b)| b.t_s).collect::<Vec<_>>()),
        Column::new("bond".into(), rows.iter().map(|(_, b)| b.bond).collect::<Vec<_>>()),
        Column::new("x_m".into(), rows.iter().map(|(_, b)| b.x_m).collect::<Vec<_>>()),
        Column::new("y_m".into(), rows.iter().map(|(_, b)| b.y_m).collect::<Vec<_>>()),
        Column::new("psi_over_psi0".into(), rows.iter().map(|(_, b)| b.psi_over_psi0).collect::<Vec<_>>()),
        Column::new("energy_j".into(), rows.iter().map(|(_, b)| b.energy_j).collect::<Vec<_>>()),
    ])
}

/// One row per burst: run, level, crack, then the burst.
pub fn bursts_frame(records: &[RunRecord]) -> PolarsResult<DataFrame> {
    let rows: Vec<(&RunRecord, &brittle_core::breaks::Burst)> = logged(records).into_iter().flat_map(|(r, x)| x.bursts.iter().flatten().map(move |b| (r, b))).collect();
    DataFrame::new_infer_height(vec![
        Column::new("id".into(), rows.iter().map(|(r, _)| r.id.clone()).collect::<Vec<_>>()),
        Column::new("level".into(), rows.iter().map(|(r, _)| r.level).collect::<Vec<_>>()),
        Column::new("realisation".into(), rows.iter().map(|(r, _)| r.realisation).collect::<Vec<_>>()),
        Column::new("crack".into(), rows.iter().map(|(r, _)| r.crack).collect::<Vec<_>>()),
        Column::new("start_s".into(), rows.iter().map(|(_, b)| b.start_s).collect::<Vec<_>>()),
        Column::new("duration_s".into(), rows.iter().map(|(_, b)| b.duration_s).collect::<Vec<_>>()),
        Column::new("breaks".into(), rows.iter().map(|(_, b)| b.breaks).collect::<Vec<_>>()),
        Column::new("extent_m".into(), rows.iter().map(|(_, b)| b.extent_m).collect::<Vec<_>>()),
        Column::new("energy_j".into(), rows.iter().map(|(_, b)| b.energy_j).collect::<Vec<_>>()),
        Column::new("mean_velocity_m_s".into(), rows.iter().map(|(_, b)| b.mean_velocity_m_s).collect::<Vec<_>>()),
        Column::new("wait_s".into(), rows.iter().map(|(_, b)| b.wait_s).collect::<Vec<_>>()),
    ])
}

/// One row per sweep point and level.
pub fn burst_stats_frame(stats: &[BurstStats], axes: &[String]) -> PolarsResult<DataFrame> {
    let mut cols = crate::tables::sweep_columns(axes, &stats.iter().map(|s| &s.sweep).collect::<Vec<_>>());
    let f = |name: &str, g: &dyn Fn(&BurstStats) -> Option<f64>| Column::new(name.into(), stats.iter().map(g).collect::<Vec<_>>());
    let u = |name: &str, g: &dyn Fn(&BurstStats) -> u32| Column::new(name.into(), stats.iter().map(g).collect::<Vec<_>>());
    cols.push(Column::new("level".into(), stats.iter().map(|s| s.level).collect::<Vec<_>>()));
    cols.push(u("runs", &|s| s.runs));
    cols.push(u("bursts", &|s| s.bursts));
    cols.push(u("size_max", &|s| s.size_max));
    cols.push(Column::new("size_fit_min".into(), vec![brittle_ensemble::bursts::SIZE_MIN; stats.len()]));
    cols.push(f("size_alpha", &|s| s.size_alpha));
    cols.push(f("size_alpha_ci95_lo", &|s| s.size_alpha_lo));
    cols.push(f("size_alpha_ci95_hi", &|s| s.size_alpha_hi));
    cols.push(u("waits", &|s| s.waits));
    cols.push(f("mean_wait_s", &|s| s.mean_wait_s));
    cols.push(f("mean_wait_ci95_lo_s", &|s| s.mean_wait_lo_s));
    cols.push(f("mean_wait_ci95_hi_s", &|s| s.mean_wait_hi_s));
    cols.push(u("hurst_runs", &|s| s.hurst_runs));
    cols.push(f("hurst_mean", &|s| s.hurst_mean));
    cols.push(f("hurst_sd", &|s| s.hurst_sd));
    cols.push(f("hurst_ci95", &|s| s.hurst_ci95));
    cols.push(u("g_runs", &|s| s.g_runs));
    cols.push(f("g_over_gamma_f_mean", &|s| s.g_over_gamma_f_mean));
    cols.push(f("g_over_gamma_f_sd", &|s| s.g_over_gamma_f_sd));
    cols.push(f("g_over_gamma_f_ci95", &|s| s.g_over_gamma_f_ci95));
    DataFrame::new_infer_height(cols)
}
