//! G(v) of a study as tables and a plot: `energy-release.csv` (per sweep point, level and crack
//! length: G over the velocity window against v, beside γf/γ0, [`brittle_ensemble::release`]),
//! `g-running.csv` (every run's running G(v) along its front) and `energy-release.svg`: G/γ0
//! against v/c2 per level, the set-up's γf/γ0 at the same velocities as open circles, and
//! Freund's A_I(v) for reference, as the velocity-versus-energy plot draws it.

use crate::plot::{freund_curve, insert_before_end, legend_panel, polyline, LegendEntry, COLORS, LEGEND_W, SIZE};
use brittle_core::material::Material;
use brittle_ensemble::journal::RunRecord;
use brittle_ensemble::release::ReleaseRow;
use plotters::prelude::*;
use polars::prelude::*;

/// One row per cell of [`brittle_ensemble::release::release_rows`].
pub fn release_frame(rows: &[ReleaseRow]) -> PolarsResult<DataFrame> {
    let f = |name: &str, g: &dyn Fn(&ReleaseRow) -> Option<f64>| Column::new(name.into(), rows.iter().map(g).collect::<Vec<_>>());
    DataFrame::new_infer_height(vec![
        Column::new("sweep_index".into(), rows.iter().map(|r| r.sweep_index).collect::<Vec<_>>()),
        Column::new("level".into(), rows.iter().map(|r| r.level).collect::<Vec<_>>()),
        Column::new("crack".into(), rows.iter().map(|r| r.crack).collect::<Vec<_>>()),
        Column::new("n".into(), rows.iter().map(|r| r.n as u32).collect::<Vec<_>>()),
        f("mean_v_over_c2", &|r| r.mean_v_over_c2),
        f("mean_g_over_gamma_0", &|r| r.mean_g_over_gamma_0),
        f("sd_g_over_gamma_0", &|r| r.sd_g_over_gamma_0),
        f("ci95_g_over_gamma_0", &|r| r.ci95_g_over_gamma_0),
        f("mean_g_over_gamma_f_lattice", &|r| r.mean_g_over_gamma_f),
        f("gamma_f_over_gamma_0", &|r| r.gamma_f_over_gamma_0),
    ])
}

/// One row per point of every logged run's running G(v), keyed as `breaks.csv` is.
pub fn g_running_frame(records: &[RunRecord]) -> PolarsResult<DataFrame> {
    let mut runs: Vec<(&RunRecord, &brittle_core::RunResult)> = records.iter().filter_map(|r| r.result.as_ref().filter(|x| x.g_running.is_some()).map(|x| (r, x))).collect();
    runs.sort_by(|a, b| a.0.id.cmp(&b.0.id));
    let rows: Vec<(&RunRecord, &brittle_core::RunResult, &brittle_core::release::ReleasePoint)> = runs.iter().flat_map(|&(r, x)| x.g_running.iter().flatten().map(move |p| (r, x, p))).collect();
    DataFrame::new_infer_height(vec![
        Column::new("id".into(), rows.iter().map(|(r, _, _)| r.id.clone()).collect::<Vec<_>>()),
        Column::new("level".into(), rows.iter().map(|(r, _, _)| r.level).collect::<Vec<_>>()),
        Column::new("realisation".into(), rows.iter().map(|(r, _, _)| r.realisation).collect::<Vec<_>>()),
        Column::new("crack".into(), rows.iter().map(|(r, _, _)| r.crack).collect::<Vec<_>>()),
        Column::new("front_m".into(), rows.iter().map(|(_, _, p)| p.front_m).collect::<Vec<_>>()),
        Column::new("in_window".into(), rows.iter().map(|(_, x, p)| p.front_m >= x.window_from_m && p.front_m <= x.window_to_m).collect::<Vec<_>>()),
        Column::new("v_over_c2".into(), rows.iter().map(|(_, x, p)| p.v_m_s / x.c2_m_s).collect::<Vec<_>>()),
        Column::new("g_j_m2".into(), rows.iter().map(|(_, _, p)| p.g_j_m2).collect::<Vec<_>>()),
        Column::new("g_over_gamma_0".into(), rows.iter().map(|(_, x, p)| p.g_j_m2 / x.gamma_0_j_m2).collect::<Vec<_>>()),
    ])
}

/// SVG text of G/γ0 (filled, ±1 sd) and γf/γ0 (open) against v/c2 per level, with Freund's
/// A_I(v); `rows` are one sweep point's.
pub fn energy_release_svg(rows: &[ReleaseRow], material: &Material, level_name: &str, title: &str) -> Result<String, String> {
    let mut levels: Vec<f64> = rows.iter().map(|r| r.level).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    // A log axis: on a honeycomb the ledger's G is a few hundredths of the bulk formula's γf.
    let values = || rows.iter().flat_map(|r| [r.mean_g_over_gamma_0.map(|g| g - r.sd_g_over_gamma_0.unwrap_or(0.0)), r.mean_g_over_gamma_0.map(|g| g + r.sd_g_over_gamma_0.unwrap_or(0.0)), r.gamma_f_over_gamma_0]).flatten().filter(|v| *v > 0.0);
    let top = values().fold(1.0, f64::max);
    let bottom = values().fold(1.0, f64::min);
    let (ylo, yhi) = ((0.7 * bottom).log10().floor(), (1.5 * top).log10());
    let lg = |v: f64| v.max(10f64.powf(ylo)).log10();
    let mut svg = String::new();
    let extra;
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_W);
        let mut chart = ChartBuilder::on(&left).caption(title, ("sans-serif", 18)).margin(12).x_label_area_size(45).y_label_area_size(60).build_cartesian_2d(0.0..1.0f64, ylo..yhi).map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("crack velocity over the window v/c2")
            .y_desc("energy per unit crack surface / γ0 (log)")
            .y_label_formatter(&|y| format!("{:.3}", 10f64.powf(*y)).trim_end_matches('0').trim_end_matches('.').to_string())
            .draw()
            .map_err(|e| e.to_string())?;
        let freund: Vec<(f64, f64)> = freund_curve(material).into_iter().filter(|p| p.1.log10() <= yhi).map(|(x, a)| (x, a.log10())).collect();
        extra = polyline(&chart, &freund, "black");
        let mut legend = vec![LegendEntry { text: "Freund A_I(v), undamped".into(), color: BLACK, line: true }];
        for (k, &level) in levels.iter().enumerate() {
            let color = COLORS[(k + 1) % COLORS.len()];
            let pts: Vec<(f64, f64, f64, Option<f64>)> = rows.iter().filter(|r| r.level == level).filter_map(|r| Some((r.mean_v_over_c2?, r.mean_g_over_gamma_0?, r.sd_g_over_gamma_0.unwrap_or(0.0), r.gamma_f_over_gamma_0))).collect();
            chart.draw_series(pts.iter().map(|&(v, g, sd, _)| PathElement::new(vec![(v, lg(g - sd)), (v, lg(g + sd))], ShapeStyle::from(&color).stroke_width(1)))).map_err(|e| e.to_string())?;
            chart.draw_series(pts.iter().filter_map(|&(v, g, _, f)| f.map(|f| PathElement::new(vec![(v, lg(g)), (v, lg(f))], ShapeStyle::from(&color.mix(0.25)).stroke_width(1))))).map_err(|e| e.to_string())?;
            chart.draw_series(pts.iter().map(|&(v, g, _, _)| Circle::new((v, lg(g)), 4, ShapeStyle::from(&color).filled()))).map_err(|e| e.to_string())?;
            chart.draw_series(pts.iter().filter_map(|&(v, _, _, f)| f.map(|f| Circle::new((v, lg(f)), 4, ShapeStyle::from(&color).stroke_width(1))))).map_err(|e| e.to_string())?;
            let n: usize = rows.iter().filter(|r| r.level == level).map(|r| r.n).sum();
            legend.push(LegendEntry { text: format!("{level_name} = {level}: {n} runs"), color, line: false });
        }
        legend.push(LegendEntry { text: "filled: G/γ0 (ledger), ±1 sd".into(), color: RGBColor(90, 90, 90), line: false });
        legend.push(LegendEntry { text: "open: γf/γ0 (set-up), same v".into(), color: RGBColor(90, 90, 90), line: false });
        legend_panel(&right, "one point per crack length", &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    insert_before_end(&mut svg, &extra);
    Ok(svg)
}
