//! The study plot: γf/γ0 against v/c2, one series per perturbation level with ±1 sd bars, and
//! Freund's undamped-continuum curve γf/γ0 = A_I(v) for reference.

use brittle_core::material::{freund_a_i, Material};
use brittle_ensemble::aggregate::SummaryRow;
use plotters::prelude::*;

const COLORS: [RGBColor; 6] = [RGBColor(0, 0, 0), RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14)];

/// SVG text of the velocity-versus-energy plot.
pub fn velocity_vs_energy_svg(rows: &[SummaryRow], material: &Material, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let ymax = rows.iter().map(|r| r.gamma_f_over_gamma_0).filter(|v| v.is_finite()).fold(1.0, f64::max) * 1.15;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0f64, 0.0..ymax)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("steady-state crack velocity v/c2 (c2 = shear wave speed of the bulk)")
            .y_desc("fracture surface energy γf/γ0")
            .draw()
            .map_err(|e| e.to_string())?;
        let c2 = material.c2_m_s();
        let freund: Vec<(f64, f64)> = (0..400)
            .map(|k| k as f64 / 400.0 * 0.9162)
            .map(|x| (x, freund_a_i(x * c2, material)))
            .filter(|p| p.1.is_finite() && p.1 <= ymax)
            .collect();
        chart
            .draw_series(LineSeries::new(freund, ShapeStyle::from(&BLACK).stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label("Freund A_I(v), undamped continuum")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        let mut levels: Vec<f64> = rows.iter().map(|r| r.level).collect();
        levels.dedup();
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        for (k, &level) in levels.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let pts: Vec<(f64, f64, f64)> = rows
                .iter()
                .filter(|r| r.level == level)
                .filter_map(|r| r.mean_v_over_c2.map(|m| (m, r.gamma_f_over_gamma_0, r.sd_v_over_c2.unwrap_or(0.0))))
                .collect();
            chart
                .draw_series(pts.iter().map(|&(m, g, sd)| {
                    PathElement::new(vec![(m - sd, g), (m + sd, g)], ShapeStyle::from(&color).stroke_width(1))
                }))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(pts.iter().map(|&(m, g, _)| (m, g)), ShapeStyle::from(&color).stroke_width(1)))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(pts.iter().map(|&(m, g, _)| Circle::new((m, g), 4, ShapeStyle::from(&color).filled())))
                .map_err(|e| e.to_string())?
                .label(if pts.is_empty() { format!("r̃Δ/l0 = {level} (no run propagated)") } else { format!("r̃Δ/l0 = {level}") })
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, ShapeStyle::from(&color).filled()));
        }
        crate::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The legend every plot of this crate draws: framed, on a translucent white box.
pub(crate) fn draw_legend<'a, X, Y>(
    chart: &mut plotters::chart::ChartContext<'a, plotters::backend::SVGBackend<'a>, plotters::coord::cartesian::Cartesian2d<X, Y>>,
    position: plotters::chart::SeriesLabelPosition,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
{
    use plotters::style::{Color, BLACK, WHITE};
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}
