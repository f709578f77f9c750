//! The break logs of a strip study as tables: every break keyed by its run (its journal id,
//! and the level, realisation and crack `runs.csv` has), every burst, and
//! the burst statistics per sweep point and level ([`brittle_ensemble::bursts`]).

use brittle_ensemble::bursts::BurstStats;
use brittle_ensemble::journal::RunRecord;
use polars::prelude::*;

/// The runs that kept a break log, with it, in run order (by id), whatever order the journal
/// holds them in.
fn logged(records: &[RunRecord]) -> Vec<(&RunRecord, &brittle_core::result::RunResult)> {
    let mut out: Vec<(&RunRecord, &brittle_core::result::RunResult)> = records.iter().filter_map(|r| r.result.as_ref().filter(|x| x.breaks.is_some()).map(|x| (r, x))).collect();
    out.sort_by(|a, b| a.0.id.cmp(&b.0.id));
    out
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

/// `burst-sizes.svg`: the distribution of burst sizes per level, log-binned (bins [2^k, 2^(k+1))
/// breaks, the count over the bin's width and the level's bursts: a probability per break
/// count), on log axes, with each level's fitted power law s^−α/ζ(α) dashed.
pub fn burst_sizes_svg(records: &[RunRecord], stats: &[BurstStats], level_name: &str, title: &str) -> Result<String, String> {
    use crate::plot::{legend_panel, LegendEntry, COLORS};
    use plotters::prelude::*;
    let mut levels: Vec<f64> = stats.iter().map(|s| s.level).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let sizes = |level: f64| -> Vec<u32> { logged(records).into_iter().filter(|(r, _)| r.level == level).flat_map(|(_, x)| x.bursts.iter().flatten().map(|b| b.breaks)).collect() };
    let series: Vec<(f64, Vec<(f64, f64)>)> = levels
        .iter()
        .map(|&l| {
            let s = sizes(l);
            let n = s.len().max(1) as f64;
            let top = s.iter().copied().max().unwrap_or(1);
            let bins = (0..).take_while(|k| 1u32 << k <= top).map(|k| {
                let (lo, hi) = (1u32 << k, 1u32 << (k + 1));
                let count = s.iter().filter(|&&v| v >= lo && v < hi).count() as f64;
                ((lo as f64 * hi as f64).sqrt(), count / (n * (hi - lo) as f64))
            });
            (l, bins.filter(|p| p.1 > 0.0).collect())
        })
        .collect();
    let pts = series.iter().flat_map(|s| s.1.iter());
    let (xmax, ymin) = pts.fold((2.0f64, 1.0f64), |(x, y), p| (x.max(p.0), y.min(p.1)));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (980, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(980 - 250);
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((0.8f64..2.0 * xmax).log_scale(), (0.5 * ymin..1.5f64).log_scale())
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().light_line_style(WHITE).x_desc("burst size, breaks (log bins)").y_desc("probability per break count").y_label_formatter(&|y| format!("{y:.0e}")).draw().map_err(|e| e.to_string())?;
        let mut legend = Vec::new();
        for (k, (level, pts)) in series.iter().enumerate() {
            let color = COLORS[(k + 1) % COLORS.len()];
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, ShapeStyle::from(&color).filled()))).map_err(|e| e.to_string())?;
            chart.draw_series(LineSeries::new(pts.iter().copied(), ShapeStyle::from(&color.mix(0.5)).stroke_width(1))).map_err(|e| e.to_string())?;
            let fit = stats.iter().find(|s| s.level == *level).and_then(|s| s.size_alpha);
            if let Some(a) = fit {
                let z = brittle_ensemble::bursts::hurwitz_zeta(a, 1.0);
                let line: Vec<(f64, f64)> = (0..=40).map(|i| 10f64.powf(i as f64 / 40.0 * (2.0 * xmax).log10())).map(|s| (s, s.powf(-a) / z)).filter(|p| p.1 >= 0.5 * ymin).collect();
                chart.draw_series(DashedLineSeries::new(line, 6, 4, ShapeStyle::from(&color).stroke_width(1))).map_err(|e| e.to_string())?;
            }
            let n: usize = sizes(*level).len();
            legend.push(LegendEntry { text: format!("{level_name} = {level}: {n} bursts{}", fit.map(|a| format!(", α = {a:.2}")).unwrap_or_default()), color, line: false });
        }
        legend.push(LegendEntry { text: "dashed: fitted s^−α/ζ(α)".into(), color: RGBColor(90, 90, 90), line: true });
        legend_panel(&right, "level", &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
