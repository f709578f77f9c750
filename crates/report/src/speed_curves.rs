//! The crack-speed curves of several lattices on one plot and in one table: each `speed-curves-*`
//! study's summary read back (its sweep over `delta_opening.delta`, its levels), the speed of
//! the runs that broke first at the tip over the lattice's own Rayleigh speed (v/c2 of the
//! lattice where it has no isotropic c_R: the square grid), mean ± 1 sd with n of N runs.
//!
//! Why read the summaries back: every study is written by the one specimen-study path; the
//! combination is a view of its tables, so it can be redrawn from shipped results alone.

use plotters::prelude::*;
use polars::prelude::*;
use std::path::Path;

/// One point of a curve.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SpeedPoint {
    /// Δ = √(G/Γ_G).
    pub delta: f64,
    /// Mean speed over the normaliser, of the runs that broke first at the tip.
    pub mean: Option<f64>,
    /// Its sd.
    pub sd: Option<f64>,
    /// Runs with a speed from the tip.
    pub n: u64,
    /// Runs at the point.
    pub runs: u64,
    /// The static crack's initiation Δ (mean).
    pub delta_initiation: Option<f64>,
    /// Fraction of runs whose first breaks were all at the tip.
    pub at_tip: Option<f64>,
}

/// One study's level: a curve.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SpeedSeries {
    /// The study's name (its folder's) and the level.
    pub study: String,
    /// The level (r̃Δ/l0, or the study's `level_of` value).
    pub level: f64,
    /// The study's other sweep axes at this curve, `key = value` (none for a sweep over Δ alone).
    pub other: String,
    /// What the speed is over: `c_R` or `c2`.
    pub over: &'static str,
    /// Its points by Δ.
    pub points: Vec<SpeedPoint>,
}

/// The curves of the study written in `dir` (its `summary.parquet`): one per level.
pub fn read_series(dir: &Path) -> Result<Vec<SpeedSeries>, String> {
    let path = dir.join("summary.parquet");
    let file = std::fs::File::open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let df = ParquetReader::new(file).finish().map_err(|e| format!("{}: {e}", path.display()))?;
    let name = |s: &str| df.get_column_names().into_iter().find(|c| c.as_str().ends_with(s)).map(|c| c.to_string());
    let delta_col = name("delta_opening.delta").filter(|c| c.starts_with("sweep.")).ok_or_else(|| format!("{}: not a crack-speed study (no sweep over delta_opening.delta)", path.display()))?;
    let (over, q) = match name(".v_over_c_r_from_tip.mean") {
        Some(c) if df.column(&c).ok().and_then(|s| s.f64().ok().map(|v| (0..v.len()).any(|i| v.get(i).is_some()))).unwrap_or(false) => ("c_R", c.trim_end_matches(".mean").to_string()),
        _ => ("c2", name(".v_over_c2_lattice_from_tip.mean").ok_or_else(|| format!("{}: no speed from the tip", path.display()))?.trim_end_matches(".mean").to_string()),
    };
    let f = |c: &str| -> Result<Vec<Option<f64>>, String> {
        let s = df.column(c).map_err(|e| format!("{}: {e}", path.display()))?.cast(&DataType::Float64).map_err(|e| e.to_string())?;
        let v = s.f64().map_err(|e| e.to_string())?;
        Ok((0..v.len()).map(|i| v.get(i)).collect())
    };
    let prefix = q.rsplit_once('.').map_or("", |(p, _)| p).to_string();
    let dc = df.column(&delta_col).map_err(|e| e.to_string())?.str().map_err(|e| e.to_string())?.clone();
    let deltas: Vec<f64> = (0..dc.len()).map(|i| dc.get(i).and_then(|s| s.parse().ok()).unwrap_or(f64::NAN)).collect();
    let (levels, runs) = (f("level")?, f("runs")?);
    let (mean, sd, n) = (f(&format!("{q}.mean"))?, f(&format!("{q}.sd"))?, f(&format!("{q}.n"))?);
    let init = f(&format!("{prefix}.delta_initiation.mean"))?;
    let tip = f(&format!("{prefix}.first_break_at_tip.mean"))?;
    let study = dir.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    // Other sweep axes (a damping rate, say): each of their values is a curve of its own.
    let others: Vec<(String, StringChunked)> = df
        .get_column_names()
        .into_iter()
        .filter(|c| c.starts_with("sweep.") && c.as_str() != delta_col)
        .filter_map(|c| Some((c.trim_start_matches("sweep.").to_string(), df.column(c).ok()?.str().ok()?.clone())))
        .collect();
    let mut out: Vec<SpeedSeries> = Vec::new();
    for i in 0..df.height() {
        let level = levels[i].unwrap_or(f64::NAN);
        let other = others.iter().map(|(k, v)| format!("{k} = {}", v.get(i).unwrap_or_default())).collect::<Vec<_>>().join(", ");
        let p = SpeedPoint { delta: deltas[i], mean: mean[i], sd: sd[i], n: n[i].unwrap_or(0.0) as u64, runs: runs[i].unwrap_or(0.0) as u64, delta_initiation: init[i], at_tip: tip[i] };
        match out.iter_mut().find(|s| s.level == level && s.other == other) {
            Some(s) => s.points.push(p),
            None => out.push(SpeedSeries { study: study.clone(), level, other, over, points: vec![p] }),
        }
    }
    out.iter_mut().for_each(|s| s.points.sort_by(|a, b| a.delta.total_cmp(&b.delta)));
    Ok(out)
}

/// One colour a curve: six lattices' levels and the damped curves make 17, more than
/// [`crate::plot`]'s six-colour palette tells apart.
const CURVE_COLOURS: [RGBColor; 18] = [RGBColor(0, 0, 255), RGBColor(255, 0, 0), RGBColor(0, 255, 0), RGBColor(255, 0, 255), RGBColor(0, 0, 0), RGBColor(0, 255, 255), RGBColor(255, 140, 0), RGBColor(128, 0, 128), RGBColor(139, 69, 19), RGBColor(0, 128, 128), RGBColor(128, 128, 0), RGBColor(110, 110, 110), RGBColor(0, 0, 128), RGBColor(255, 105, 180), RGBColor(0, 190, 120), RGBColor(200, 0, 0), RGBColor(70, 130, 180), RGBColor(218, 165, 32)];

/// The y axis runs to this multiple of the highest point: the legend sits above the curves.
const LEGEND_ROOM: f64 = 1.8;

/// Every curve on one plot: v over the lattice's own speed against Δ, mean ± 1 sd where n ≥ 1,
/// each point labelled n/N when not every run broke first at the tip; a vertical tick at each
/// regular curve's initiation Δ.
pub fn speed_curves_svg(series: &[SpeedSeries], title: &str) -> Result<String, String> {
    let pts: Vec<(f64, f64, f64)> = series.iter().flat_map(|s| s.points.iter().filter_map(|p| Some((p.delta, p.mean?, p.sd.unwrap_or(0.0))))).collect();
    if pts.is_empty() {
        return Err("no speeds from the tip to plot".into());
    }
    let (x0, x1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let y1 = pts.iter().map(|p| p.1 + p.2).fold(0.0, f64::max).min(2.0);
    let colours = CURVE_COLOURS;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((x0 - 0.05 * (x1 - x0) - 0.05)..(x1 + 0.05 * (x1 - x0) + 0.05), 0.0..(LEGEND_ROOM * y1))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_labels(12)
            .x_label_formatter(&|x| format!("{x:.1}"))
            .x_desc("Δ = √(G/Γ_G)")
            .y_desc("v / c_R of the lattice (square grid: v / c2), mean ± 1 sd, runs from the tip")
            .draw()
            .map_err(|e| e.to_string())?;
        for (k, s) in series.iter().enumerate() {
            let colour = colours[k % colours.len()];
            let style = ShapeStyle::from(&colour).stroke_width(if s.level == 0.0 || s.level == 1.0 { 2 } else { 1 });
            let drawn: Vec<(f64, f64, f64)> = s.points.iter().filter_map(|p| Some((p.delta, p.mean?, p.sd.unwrap_or(0.0)))).collect();
            chart.draw_series(drawn.iter().map(|&(x, m, h)| PathElement::new(vec![(x, (m - h).max(0.0)), (x, m + h)], style))).map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(drawn.iter().map(|&(x, m, _)| (x, m)), style))
                .map_err(|e| e.to_string())?
                .label(format!("{} level {}{} (v/{})", s.study.trim_start_matches("speed-curves-"), s.level, if s.other.is_empty() { String::new() } else { format!(", {}", s.other.trim_start_matches("numerics.")) }, s.over))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, ShapeStyle::from(&colour).filled()));
            chart.draw_series(drawn.iter().map(|&(x, m, _)| Circle::new((x, m), 3, ShapeStyle::from(&colour).filled()))).map_err(|e| e.to_string())?;
            // n/N where not every run at the point ran from the tip.
            let partial: Vec<(f64, f64, String)> = s.points.iter().filter(|p| p.mean.is_some() && p.n < p.runs).map(|p| (p.delta, p.mean.unwrap_or(0.0), format!("{}/{}", p.n, p.runs))).collect();
            chart.draw_series(partial.into_iter().map(|(x, m, t)| Text::new(t, (x, m), ("sans-serif", 11).into_font().color(&colour)))).map_err(|e| e.to_string())?;
        }
        crate::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Every curve's points as one table.
pub fn speed_curves_frame(series: &[SpeedSeries]) -> PolarsResult<DataFrame> {
    let rows: Vec<(&SpeedSeries, &SpeedPoint)> = series.iter().flat_map(|s| s.points.iter().map(move |p| (s, p))).collect();
    DataFrame::new_infer_height(vec![
        Column::new("study".into(), rows.iter().map(|(s, _)| s.study.clone()).collect::<Vec<_>>()),
        Column::new("level".into(), rows.iter().map(|(s, _)| s.level).collect::<Vec<f64>>()),
        Column::new("other_axes".into(), rows.iter().map(|(s, _)| s.other.clone()).collect::<Vec<_>>()),
        Column::new("delta".into(), rows.iter().map(|(_, p)| p.delta).collect::<Vec<f64>>()),
        Column::new("over".into(), rows.iter().map(|(s, _)| s.over.to_string()).collect::<Vec<_>>()),
        Column::new("v_over_mean".into(), rows.iter().map(|(_, p)| p.mean).collect::<Vec<Option<f64>>>()),
        Column::new("v_over_sd".into(), rows.iter().map(|(_, p)| p.sd).collect::<Vec<Option<f64>>>()),
        Column::new("n_from_tip".into(), rows.iter().map(|(_, p)| p.n).collect::<Vec<u64>>()),
        Column::new("runs".into(), rows.iter().map(|(_, p)| p.runs).collect::<Vec<u64>>()),
        Column::new("first_break_at_tip".into(), rows.iter().map(|(_, p)| p.at_tip).collect::<Vec<Option<f64>>>()),
        Column::new("delta_initiation".into(), rows.iter().map(|(_, p)| p.delta_initiation).collect::<Vec<Option<f64>>>()),
    ])
}
