//! Outputs of the accuracy-versus-cost study: its table and the log–log plot of error
//! against wall seconds, one series per sweep.

use brittle_ensemble::accuracy::AccuracyRow;
use plotters::prelude::*;
use polars::prelude::*;

/// The accuracy rows as a frame.
pub fn accuracy_frame(rows: &[AccuracyRow]) -> PolarsResult<DataFrame> {
    let s = |f: &dyn Fn(&AccuracyRow) -> String| rows.iter().map(f).collect::<Vec<String>>();
    let o = |f: &dyn Fn(&AccuracyRow) -> Option<f64>| rows.iter().map(f).collect::<Vec<Option<f64>>>();
    let v = |f: &dyn Fn(&AccuracyRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    DataFrame::new_infer_height(vec![
        Column::new("sweep".into(), s(&|r| r.sweep.clone())),
        Column::new("case".into(), s(&|r| r.case.clone())),
        Column::new("parameter".into(), v(&|r| r.parameter)),
        Column::new("v_over_c2".into(), o(&|r| r.v_over_c2)),
        Column::new("error".into(), o(&|r| r.error)),
        Column::new("reference".into(), o(&|r| r.reference)),
        Column::new("observed_order".into(), o(&|r| r.observed_order)),
        Column::new("wall_s".into(), v(&|r| r.wall_s)),
        Column::new("steps".into(), rows.iter().map(|r| r.steps).collect::<Vec<u64>>()),
        Column::new("dt_s".into(), v(&|r| r.dt_s)),
        Column::new("t_end_s".into(), v(&|r| r.t_end_s)),
        Column::new("bonds".into(), rows.iter().map(|r| r.bonds as u64).collect::<Vec<u64>>()),
        Column::new("status".into(), rows.iter().map(|r| r.status.map(|x| x.name().to_string())).collect::<Vec<Option<String>>>()),
        Column::new("note".into(), s(&|r| r.note.clone())),
    ])
}

const COLORS: [RGBColor; 6] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14), RGBColor(0, 0, 0)];

/// SVG text of error against wall seconds (log–log), one series per (sweep, case).
pub fn accuracy_vs_cost_svg(rows: &[AccuracyRow]) -> Result<String, String> {
    let pts: Vec<&AccuracyRow> = rows.iter().filter(|r| r.error.map(|e| e > 0.0).unwrap_or(false) && r.wall_s > 0.0).collect();
    let (mut e0, mut e1, mut w0, mut w1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in &pts {
        let e = r.error.unwrap();
        e0 = e0.min(e);
        e1 = e1.max(e);
        w0 = w0.min(r.wall_s);
        w1 = w1.max(r.wall_s);
    }
    if pts.is_empty() {
        (e0, e1, w0, w1) = (1e-4, 1.0, 0.1, 10.0);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption("What accuracy costs", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((w0 / 2.0..w1 * 2.0).log_scale(), (e0 / 2.0..e1 * 2.0).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("wall seconds (one core; ensemble rows: sum over realisations)")
            .y_desc("error of v/c2 (ensemble: 95 % CI half-width)")
            .draw()
            .map_err(|e| e.to_string())?;
        let mut series: Vec<(String, String)> = pts.iter().map(|r| (r.sweep.clone(), r.case.clone())).collect();
        series.dedup();
        series.sort();
        series.dedup();
        for (k, (sweep, case)) in series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let mut p: Vec<(f64, f64)> = pts.iter().filter(|r| &r.sweep == sweep && &r.case == case).map(|r| (r.wall_s, r.error.unwrap())).collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(LineSeries::new(p.clone(), ShapeStyle::from(&color).stroke_width(1))).map_err(|e| e.to_string())?;
            chart
                .draw_series(p.iter().map(|&q| Circle::new(q, 4, ShapeStyle::from(&color).filled())))
                .map_err(|e| e.to_string())?
                .label(format!("{sweep}: {case}"))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, ShapeStyle::from(&color).filled()));
        }
        crate::plot::draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
