//! The per-run and summary tables, as polars frames written to Parquet and CSV.

use crate::atomic::with_temp;
use crate::ReportError;
use brittle_ensemble::aggregate::{LevelTest, SummaryRow};
use brittle_ensemble::journal::RunRecord;
use polars::prelude::*;
use std::io::Write;
use std::path::Path;

fn f64s(name: &str, v: Vec<f64>) -> Column {
    Column::new(name.into(), v)
}

fn opt(name: &str, v: Vec<Option<f64>>) -> Column {
    Column::new(name.into(), v)
}

/// One string column per sweep axis, `sweep.KEY`, from each row's sweep values (prefixed so an
/// axis never collides with a measured column of the same name, such as the damping rate).
pub fn sweep_columns(axes: &[String], values: &[&Vec<String>]) -> Vec<Column> {
    axes.iter()
        .enumerate()
        .map(|(a, name)| Column::new(format!("sweep.{name}").into(), values.iter().map(|v| v.get(a).cloned().unwrap_or_default()).collect::<Vec<String>>()))
        .collect()
}

/// Put `front` columns first, then `rest`.
fn with_front(front: Vec<Column>, rest: Vec<Column>) -> PolarsResult<DataFrame> {
    DataFrame::new_infer_height(front.into_iter().chain(rest).collect())
}

fn energy_name(e: brittle_core::scene::EnergyFrom) -> &'static str {
    match e {
        brittle_core::scene::EnergyFrom::Bulk => "bulk",
        brittle_core::scene::EnergyFrom::Lattice => "lattice",
    }
}

fn speed_name(e: brittle_core::scene::SpeedScale) -> &'static str {
    match e {
        brittle_core::scene::SpeedScale::Bulk => "bulk",
        brittle_core::scene::SpeedScale::Lattice => "lattice",
    }
}

/// One row per run, sorted by (sweep point, level, crack, realisation) so the table does not
/// depend on the order runs finished in; one column per sweep axis.
pub fn runs_frame(records: &[RunRecord], axes: &[String]) -> PolarsResult<DataFrame> {
    let mut rs: Vec<&RunRecord> = records.iter().collect();
    rs.sort_by(|a, b| {
        a.sweep_index.cmp(&b.sweep_index).then(a.level.total_cmp(&b.level)).then(a.crack.total_cmp(&b.crack)).then(a.realisation.cmp(&b.realisation))
    });
    let sweep = sweep_columns(axes, &rs.iter().map(|r| &r.sweep).collect::<Vec<_>>());
    let g = |f: &dyn Fn(&brittle_core::RunResult) -> f64| rs.iter().map(|r| r.result.as_ref().map(f)).collect::<Vec<Option<f64>>>();
    let go = |f: &dyn Fn(&brittle_core::RunResult) -> Option<f64>| rs.iter().map(|r| r.result.as_ref().and_then(f)).collect::<Vec<Option<f64>>>();
    let cols = vec![
        Column::new("study".into(), rs.iter().map(|r| r.study.clone()).collect::<Vec<_>>()),
        Column::new("lattice".into(), rs.iter().map(|r| r.lattice.clone()).collect::<Vec<_>>()),
        f64s("level", rs.iter().map(|r| r.level).collect()),
        f64s("level_realised", rs.iter().map(|r| r.level_realised).collect()),
        Column::new("realisation".into(), rs.iter().map(|r| r.realisation).collect::<Vec<_>>()),
        Column::new("seed".into(), rs.iter().map(|r| r.seed).collect::<Vec<_>>()),
        f64s("crack", rs.iter().map(|r| r.crack).collect()),
        opt("a0_m", g(&|x| x.a0_m)),
        opt("a0_over_l0", g(&|x| x.a0_over_l0)),
        opt("v_c_m", g(&|x| x.v_c_m)),
        opt("psi0_j_m3", g(&|x| x.psi0)),
        opt("psi0_over_psi_far", g(&|x| x.psi0_over_psi_far)),
        opt("gamma_f_j_m2", g(&|x| x.gamma_f_j_m2)),
        opt("gamma_f_over_gamma_0", g(&|x| x.gamma_f_over_gamma_0)),
        opt("gamma_f_bulk_j_m2", g(&|x| x.gamma_f_bulk_j_m2)),
        opt("gamma_f_lattice_j_m2", g(&|x| x.gamma_f_lattice_j_m2)),
        Column::new("energy_from".into(), rs.iter().map(|r| r.result.as_ref().map(|x| energy_name(x.energy_from))).collect::<Vec<Option<&str>>>()),
        opt("v_m_s", go(&|x| x.v_m_s)),
        opt("v_over_c2", go(&|x| x.v_over_c2)),
        opt("v_over_c2_bulk", go(&|x| x.v_over_c2_bulk)),
        opt("v_over_c2_lattice", go(&|x| x.v_over_c2_lattice)),
        opt("c2_lattice_m_s", g(&|x| x.c2_lattice_m_s)),
        Column::new("normalise_by".into(), rs.iter().map(|r| r.result.as_ref().map(|x| speed_name(x.normalise_by))).collect::<Vec<Option<&str>>>()),
        opt("fit_r2", go(&|x| x.fit_r2)),
        opt("band_v_over_c2", go(&|x| x.band_v_over_c2)),
        Column::new("branched".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.branched)).collect::<Vec<Option<bool>>>()),
        Column::new("branches".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.branches)).collect::<Vec<Option<u32>>>()),
        Column::new("max_branches".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.max_branches)).collect::<Vec<Option<u32>>>()),
        opt("crack_y_extent_m", g(&|x| x.crack_y_extent_m)),
        Column::new("crack_bonds".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.crack_bonds)).collect::<Vec<Option<u32>>>()),
        Column::new("status".into(), rs.iter().map(|r| r.status.name()).collect::<Vec<_>>()),
        Column::new("steps".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.steps)).collect::<Vec<Option<u64>>>()),
        opt("dt_s", g(&|x| x.dt_s)),
        opt("dt_crit_s", g(&|x| x.dt_crit_s)),
        opt("damping_rate_per_s", g(&|x| x.damping_rate_per_s)),
        opt("ledger_closure", g(&|x| x.ledger_closure)),
        Column::new("broken_bonds".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.broken_bonds)).collect::<Vec<Option<u32>>>()),
        Column::new("branch_broken".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.branch_broken)).collect::<Vec<Option<u32>>>()),
        Column::new("off_crack_broken".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.off_crack_broken)).collect::<Vec<Option<u32>>>()),
        opt("run_distance_m", g(&|x| x.run_distance_m)),
        opt("mean_speed_m_s", g(&|x| x.mean_speed_m_s)),
        opt("arrest_window_s", g(&|x| x.arrest_window_s)),
        // Whether the certified arrest's forecast ended the run (false: the front ran out, or
        // the relaxation window was waited out).
        Column::new("arrest_certified".into(), rs.iter().map(|r| r.result.as_ref().map(|x| x.arrest_certified)).collect::<Vec<Option<bool>>>()),
        opt("wall_s", g(&|x| x.wall_s)),
        Column::new("code_version".into(), rs.iter().map(|r| r.code_version.clone()).collect::<Vec<_>>()),
        Column::new("error".into(), rs.iter().map(|r| r.error.clone()).collect::<Vec<Option<String>>>()),
    ];
    let mut cols = cols;
    // The break log's per-run figures, only in a study that keeps the log.
    if rs.iter().any(|r| r.result.as_ref().is_some_and(|x| x.breaks.is_some())) {
        let at = cols.len() - 2;
        let logged = vec![
            opt("g_window_j_m2", go(&|x| x.g_window_j_m2)),
            opt("g_over_gamma_0", go(&|x| Some(x.g_window_j_m2? / x.gamma_0_j_m2))),
            opt("g_over_gamma_f_lattice", go(&|x| Some(x.g_window_j_m2? / x.gamma_f_lattice_j_m2))),
            opt("hurst", go(&|x| x.roughness.as_ref()?.hurst)),
            opt("dh_one_pitch_m", go(&|x| x.roughness.as_ref().map(|h| h.dh_one_pitch_m))),
        ];
        cols.splice(at..at, logged);
    }
    let (head, tail) = cols.split_at(2);
    with_front(head.iter().cloned().chain(sweep).collect(), tail.to_vec())
}

/// The summary with an adaptive study's decisions per cell appended: realisations used, the
/// estimate the rule made precise (the mean, the difference from the reference level, or the
/// propagated fraction), its reported 95 % half-width and why the cell stopped.
pub fn adaptive_summary_frame(rows: &[SummaryRow], axes: &[String], cells: &[brittle_ensemble::adaptive::CellState]) -> PolarsResult<DataFrame> {
    let mut df = summary_frame(rows, axes)?;
    let find = |r: &SummaryRow| cells.iter().find(|c| c.sweep_index == r.sweep_index && c.level == r.level && c.crack == r.crack).map(|c| c.decision);
    let d: Vec<Option<brittle_ensemble::adaptive::Decision>> = rows.iter().map(find).collect();
    df.with_column(Column::new("adaptive_realisations".into(), d.iter().map(|d| d.map(|d| d.realisations)).collect::<Vec<Option<u32>>>()))?;
    df.with_column(opt("adaptive_estimate", d.iter().map(|d| d.and_then(|d| d.estimate)).collect()))?;
    df.with_column(opt("adaptive_half_width", d.iter().map(|d| d.and_then(|d| d.half_width)).collect()))?;
    df.with_column(Column::new("adaptive_stopped".into(), d.iter().map(|d| d.and_then(|d| d.stopped).map(|s| s.name())).collect::<Vec<Option<&str>>>()))?;
    Ok(df)
}

/// The summary rows as a frame, one column per sweep axis first.
pub fn summary_frame(rows: &[SummaryRow], axes: &[String]) -> PolarsResult<DataFrame> {
    let u = |f: &dyn Fn(&SummaryRow) -> usize| rows.iter().map(|r| f(r) as u32).collect::<Vec<u32>>();
    let o = |f: &dyn Fn(&SummaryRow) -> Option<f64>| rows.iter().map(f).collect::<Vec<Option<f64>>>();
    with_front(sweep_columns(axes, &rows.iter().map(|r| &r.sweep).collect::<Vec<_>>()), vec![
        f64s("level", rows.iter().map(|r| r.level).collect()),
        f64s("crack", rows.iter().map(|r| r.crack).collect()),
        f64s("gamma_f_over_gamma_0", rows.iter().map(|r| r.gamma_f_over_gamma_0).collect()),
        Column::new("runs".into(), u(&|r| r.runs)),
        Column::new("n".into(), u(&|r| r.n)),
        Column::new("propagated".into(), u(&|r| r.propagated)),
        Column::new("arrested".into(), u(&|r| r.arrested)),
        Column::new("timeout".into(), u(&|r| r.timeout)),
        Column::new("unstable".into(), u(&|r| r.unstable)),
        Column::new("failed".into(), u(&|r| r.failed)),
        opt("propagated_fraction", o(&|r| r.propagated_fraction)),
        opt("propagated_ci95_lo", o(&|r| r.propagated_ci95_lo)),
        opt("propagated_ci95_hi", o(&|r| r.propagated_ci95_hi)),
        opt("branched_fraction", o(&|r| r.branched_fraction)),
        opt("mean_v_over_c2", o(&|r| r.mean_v_over_c2)),
        opt("sd_v_over_c2", o(&|r| r.sd_v_over_c2)),
        opt("ci95_lo", o(&|r| r.ci95_lo)),
        opt("ci95_hi", o(&|r| r.ci95_hi)),
        opt("welch_p_vs_regular", o(&|r| r.welch_p_vs_regular)),
        opt("welch_p_vs_regular_holm", o(&|r| r.welch_p_vs_regular_holm)),
        opt("fisher_p_vs_regular", o(&|r| r.fisher_p_vs_regular)),
        opt("fisher_p_vs_regular_holm", o(&|r| r.fisher_p_vs_regular_holm)),
    ])
}

/// The level-against-level tests as a frame, one column per sweep axis first.
pub fn level_tests_frame(rows: &[LevelTest], axes: &[String]) -> PolarsResult<DataFrame> {
    let o = |f: &dyn Fn(&LevelTest) -> Option<f64>| rows.iter().map(f).collect::<Vec<Option<f64>>>();
    with_front(sweep_columns(axes, &rows.iter().map(|r| &r.sweep).collect::<Vec<_>>()), vec![
        f64s("crack", rows.iter().map(|r| r.crack).collect()),
        f64s("level_a", rows.iter().map(|r| r.level_a).collect()),
        f64s("level_b", rows.iter().map(|r| r.level_b).collect()),
        Column::new("runs_a".into(), rows.iter().map(|r| r.runs_a as u32).collect::<Vec<u32>>()),
        Column::new("runs_b".into(), rows.iter().map(|r| r.runs_b as u32).collect::<Vec<u32>>()),
        Column::new("propagated_a".into(), rows.iter().map(|r| r.propagated_a as u32).collect::<Vec<u32>>()),
        Column::new("propagated_b".into(), rows.iter().map(|r| r.propagated_b as u32).collect::<Vec<u32>>()),
        Column::new("n_a".into(), rows.iter().map(|r| r.n_a as u32).collect::<Vec<u32>>()),
        Column::new("n_b".into(), rows.iter().map(|r| r.n_b as u32).collect::<Vec<u32>>()),
        opt("mean_a", o(&|r| r.mean_a)),
        opt("mean_b", o(&|r| r.mean_b)),
        opt("welch_p", o(&|r| r.welch_p)),
        opt("welch_p_holm", o(&|r| r.welch_p_holm)),
        opt("fisher_p", o(&|r| r.fisher_p)),
        opt("fisher_p_holm", o(&|r| r.fisher_p_holm)),
    ])
}

/// Write `df` as `stem.parquet` and `stem.csv` in `dir`, atomically.
pub fn write_frame(dir: &Path, stem: &str, df: &mut DataFrame) -> Result<(), ReportError> {
    // Encoded in memory, then written: a file system error (a full disk) then reaches the
    // caller as itself, not as the encoder's complaint about a stream cut short.
    let pq = dir.join(format!("{stem}.parquet"));
    let mut bytes = Vec::new();
    ParquetWriter::new(&mut bytes).finish(df).map_err(|e| ReportError::write(&pq, e.to_string()))?;
    with_temp(&pq, |f| f.write_all(&bytes).map_err(|e| e.to_string()))?;
    let csv = dir.join(format!("{stem}.csv"));
    let mut bytes = Vec::new();
    CsvWriter::new(&mut bytes).finish(df).map_err(|e| ReportError::write(&csv, e.to_string()))?;
    with_temp(&csv, |f| f.write_all(&bytes).map_err(|e| e.to_string()))
}

/// Read a Parquet file back (for tests and tools).
pub fn read_parquet(path: &Path) -> PolarsResult<DataFrame> {
    let f = std::fs::File::open(path)?;
    ParquetReader::new(f).finish()
}
