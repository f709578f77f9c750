//! The lattice-toughness figure: K_IC/(σ_f·√l) against the relative density ρ (log–log), one
//! series per lattice with its fitted line D·ρ^d, and the literature's exponents drawn through
//! each series' middle point for comparison.

use plotters::prelude::*;

/// One lattice's measured points (ρ, K_IC/(σ_f√l)) and its fit (D, d).
pub struct ToughnessSeries {
    /// Its name in the legend.
    pub name: String,
    /// (ρ, K_IC/(σ_f√l)).
    pub points: Vec<(f64, f64)>,
    /// The fitted prefactor D and exponent d.
    pub fit: (f64, f64),
    /// The literature's exponent for this topology, when there is one.
    pub literature_d: Option<f64>,
}

const COLORS: [RGBColor; 4] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

/// SVG text of the figure.
pub fn toughness_svg(series: &[ToughnessSeries], title: &str) -> Result<String, String> {
    let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.points.iter().copied()).filter(|p| p.0 > 0.0 && p.1 > 0.0).collect();
    let (x0, x1) = all.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = all.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (x0, x1, y0, y1) = if all.is_empty() { (0.01, 1.0, 1e-4, 1.0) } else { (x0 / 1.5, x1 * 1.5, y0 / 2.0, y1 * 2.0) };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", crate::plot::caption_px(title, 820)))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| e.to_string())?;
        let sig = |v: &f64| {
            let d = (1 - v.abs().log10().floor() as i32).max(0) as usize;
            format!("{v:.d$}")
        };
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&sig)
            .y_label_formatter(&sig)
            .x_desc("relative density ρ")
            .y_desc("K_IC / (σ_f·√l)")
            .draw()
            .map_err(|e| e.to_string())?;
        for (k, s) in series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let (d_pre, d) = s.fit;
            let (lo, hi) = s.points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
            let line: Vec<(f64, f64)> = (0..=40).map(|i| lo * (hi / lo).powf(i as f64 / 40.0)).map(|r| (r, d_pre * r.powf(d))).collect();
            chart.draw_series(LineSeries::new(line, ShapeStyle::from(&color).stroke_width(1))).map_err(|e| e.to_string())?;
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 4, ShapeStyle::from(&color).filled())))
                .map_err(|e| e.to_string())?
                .label(format!("{}: D = {d_pre:.3}, d = {d:.3}", s.name))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, ShapeStyle::from(&color).filled()));
            if let Some(dl) = s.literature_d {
                // The literature's exponent through the series' middle point (dashed).
                let mid = s.points[s.points.len() / 2];
                let c = mid.1 / mid.0.powf(dl);
                let pts: Vec<(f64, f64)> = (0..=20).map(|i| lo * (hi / lo).powf(i as f64 / 20.0)).map(|r| (r, c * r.powf(dl))).collect();
                chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, ShapeStyle::from(&color.mix(0.6)).stroke_width(1)))
                    .map_err(|e| e.to_string())?
                    .label(format!("  literature d = {dl} (Fleck & Qiu 2007)"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ShapeStyle::from(&color.mix(0.6))));
            }
        }
        crate::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The least-squares line of ln y against ln x: (D, d) of y = D·x^d.
pub fn power_fit(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|p| (p.0.ln(), p.1.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    let d = sxy / sxx;
    ((my - d * mx).exp(), d)
}

#[cfg(test)]
mod tests {
    use super::power_fit;

    #[test]
    fn the_power_fit_recovers_a_power_law() {
        let pts: Vec<(f64, f64)> = [0.01, 0.03, 0.1, 0.3].iter().map(|&r: &f64| (r, 0.8 * r.powf(2.0))).collect();
        let (d_pre, d) = power_fit(&pts);
        assert!((d - 2.0).abs() < 1e-12 && (d_pre - 0.8).abs() < 1e-12, "D = {d_pre}, d = {d}");
    }
}

/// One K-field test, as the table holds it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ToughnessRow {
    /// The lattice's name (its file's stem).
    pub lattice: String,
    /// Its kind.
    pub kind: String,
    /// Its element.
    pub element: String,
    /// Wall width over the spacing.
    pub t_over_l: f64,
    /// Relative density.
    pub relative_density: f64,
    /// E*, Pa.
    pub e_star_pa: f64,
    /// ν*.
    pub nu_star: f64,
    /// Disc radius over the spacing.
    pub radius_over_l: f64,
    /// K_IC, Pa·√m.
    pub k_ic_pa_sqrt_m: f64,
    /// K_IC²/E*, J/m².
    pub gamma_c_j_m2: f64,
    /// K_IC/(σ_f√l) (stress rule).
    pub k_ic_over_sigma_f_sqrt_l: Option<f64>,
    /// The first wall's midpoint from the tip, in spacings.
    pub first_break_x: f64,
    /// See `first_break_x`.
    pub first_break_y: f64,
}

/// Write `rows` as `DIR/toughness.{parquet,csv}`.
pub fn write_toughness(dir: &std::path::Path, rows: &[ToughnessRow]) -> Result<(), crate::ReportError> {
    use polars::prelude::*;
    let s = |f: &dyn Fn(&ToughnessRow) -> String| rows.iter().map(f).collect::<Vec<String>>();
    let v = |f: &dyn Fn(&ToughnessRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let mut df = DataFrame::new_infer_height(vec![
        Column::new("lattice".into(), s(&|r| r.lattice.clone())),
        Column::new("kind".into(), s(&|r| r.kind.clone())),
        Column::new("element".into(), s(&|r| r.element.clone())),
        Column::new("t_over_l".into(), v(&|r| r.t_over_l)),
        Column::new("relative_density".into(), v(&|r| r.relative_density)),
        Column::new("e_star_pa".into(), v(&|r| r.e_star_pa)),
        Column::new("nu_star".into(), v(&|r| r.nu_star)),
        Column::new("radius_over_l".into(), v(&|r| r.radius_over_l)),
        Column::new("k_ic_pa_sqrt_m".into(), v(&|r| r.k_ic_pa_sqrt_m)),
        Column::new("gamma_c_j_m2".into(), v(&|r| r.gamma_c_j_m2)),
        Column::new("k_ic_over_sigma_f_sqrt_l".into(), rows.iter().map(|r| r.k_ic_over_sigma_f_sqrt_l).collect::<Vec<Option<f64>>>()),
        Column::new("first_break_x_over_l".into(), v(&|r| r.first_break_x)),
        Column::new("first_break_y_over_l".into(), v(&|r| r.first_break_y)),
    ])
    .map_err(|e| crate::ReportError::write(&dir.join("toughness.csv"), e.to_string()))?;
    crate::tables::write_frame(dir, "toughness", &mut df)
}
