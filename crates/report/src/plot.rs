//! The study plots. `velocity-vs-energy.svg`: γf/γ0 against v/c2, one series per perturbation
//! level with ±1 sd bars and n/N (runs with a velocity / runs) at every point, and Freund's
//! undamped-continuum curve γf/γ0 = A_I(v) for reference. `propagation.svg`: the propagated
//! fraction with its Wilson 95 % interval against the crack length, one series per level.
//!
//! The legend sits in a panel beside the chart, never on the data. plotters rounds every
//! coordinate to a whole pixel, which makes a steep smooth curve visibly stepped, so Freund's
//! curve is written as an SVG polyline with sub-pixel coordinates from the chart's own mapping.

use brittle_core::material::{freund_a_i, Material};
use brittle_ensemble::aggregate::SummaryRow;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

pub(crate) const COLORS: [RGBColor; 6] = [RGBColor(0, 0, 0), RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14)];
/// Canvas of every study plot, px.
pub(crate) const SIZE: (u32, u32) = (980, 600);
/// Width of the legend panel at the right, px.
pub(crate) const LEGEND_W: u32 = 250;

/// One legend entry: its text, colour, and whether it is a line (else a filled dot).
pub(crate) struct LegendEntry {
    pub text: String,
    pub color: RGBColor,
    pub line: bool,
}

/// Draw `entries` as a column in `area` (the panel beside a chart).
pub(crate) fn legend_panel<DB: DrawingBackend>(area: &DrawingArea<DB, plotters::coord::Shift>, title: &str, entries: &[LegendEntry]) -> Result<(), String> {
    let font = ("sans-serif", 14).into_font();
    let mut y = 60;
    area.draw(&Text::new(title.to_string(), (8, y - 24), ("sans-serif", 14).into_font().style(FontStyle::Bold))).map_err(|e| e.to_string())?;
    for e in entries {
        if e.line {
            area.draw(&PathElement::new(vec![(8, y), (30, y)], ShapeStyle::from(&e.color).stroke_width(2))).map_err(|e| e.to_string())?;
        } else {
            area.draw(&Circle::new((19, y), 4, ShapeStyle::from(&e.color).filled())).map_err(|e| e.to_string())?;
        }
        area.draw(&Text::new(e.text.clone(), (38, y - 7), font.clone())).map_err(|e| e.to_string())?;
        y += 22;
    }
    Ok(())
}

/// The levels present, ascending.
fn levels_of(rows: &[SummaryRow]) -> Vec<f64> {
    let mut levels: Vec<f64> = rows.iter().map(|r| r.level).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    levels
}

/// An SVG polyline through `pts` (data coordinates) in the chart's pixel frame, unrounded.
pub(crate) fn polyline(chart: &ChartContext<'_, SVGBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>, pts: &[(f64, f64)], stroke: &str) -> String {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (x0, x1) = (xr.start as f64, xr.end as f64);
    let (y0, y1) = (yr.start as f64, yr.end as f64);
    let (xs, ys) = (chart.x_range(), chart.y_range());
    let mut out = String::from("<polyline fill=\"none\" stroke=\"");
    out.push_str(stroke);
    out.push_str("\" stroke-width=\"1.2\" points=\"");
    for &(x, y) in pts {
        let px = x0 + (x - xs.start) / (xs.end - xs.start) * (x1 - x0);
        let py = y1 - (y - ys.start) / (ys.end - ys.start) * (y1 - y0);
        out.push_str(&format!("{px:.2},{py:.2} "));
    }
    out.push_str("\"/>\n");
    out
}

/// Freund's A_I(v) against v/c2 up to the Rayleigh speed (0.9162·c2 at ν = 0.3), 2000 points,
/// the finite ones.
pub(crate) fn freund_curve(material: &Material) -> Vec<(f64, f64)> {
    let c2 = material.c2_m_s();
    (0..2000).map(|k| k as f64 / 2000.0 * 0.9162).map(|x| (x, freund_a_i(x * c2, material))).filter(|p| p.1.is_finite()).collect()
}

/// The caption's font size for `title` over a plot `width_px` wide: 18 px, smaller when a long
/// title (a study's description with its sweep point) would run past the plot's edges (a
/// sans-serif glyph is about 0.55 of its size wide; never below 10 px).
pub(crate) fn caption_px(title: &str, width_px: u32) -> u32 {
    let fits = (width_px as f64 - 24.0) / (0.55 * title.chars().count().max(1) as f64);
    (fits.floor() as u32).clamp(10, 18)
}

/// Insert `extra` SVG elements just before the closing tag.
pub(crate) fn insert_before_end(svg: &mut String, extra: &str) {
    if let Some(k) = svg.rfind("</svg>") {
        svg.insert_str(k, extra);
    }
}

/// SVG text of the velocity-versus-energy plot; `title` is the study's description.
pub fn velocity_vs_energy_svg(rows: &[SummaryRow], material: &Material, level_name: &str, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    let extra;
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_W);
        let ymax = rows.iter().map(|r| r.gamma_f_over_gamma_0).filter(|v| v.is_finite()).fold(1.0, f64::max) * 1.15;
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", caption_px(title, SIZE.0 - LEGEND_W)))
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
        let freund: Vec<(f64, f64)> = freund_curve(material).into_iter().filter(|p| p.1 <= ymax).collect();
        extra = polyline(&chart, &freund, "black");
        let mut legend = vec![LegendEntry { text: "Freund A_I(v), undamped".into(), color: BLACK, line: true }];
        let label_font = ("sans-serif", 11).into_font();
        for (k, &level) in levels_of(rows).iter().enumerate() {
            let color = COLORS[(k + 1) % COLORS.len()];
            let mine: Vec<&SummaryRow> = rows.iter().filter(|r| r.level == level).collect();
            let pts: Vec<(f64, f64, f64, String)> = mine
                .iter()
                .filter_map(|r| r.mean_v_over_c2.map(|m| (m, r.gamma_f_over_gamma_0, r.sd_v_over_c2.unwrap_or(0.0), format!("{}/{}", r.n, r.runs))))
                .collect();
            chart
                .draw_series(pts.iter().map(|(m, g, sd, _)| PathElement::new(vec![(m - sd, *g), (m + sd, *g)], ShapeStyle::from(&color).stroke_width(1))))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(pts.iter().map(|(m, g, _, _)| (*m, *g)), ShapeStyle::from(&color.mix(0.6)).stroke_width(1)))
                .map_err(|e| e.to_string())?;
            chart.draw_series(pts.iter().map(|(m, g, _, _)| Circle::new((*m, *g), 4, ShapeStyle::from(&color).filled()))).map_err(|e| e.to_string())?;
            chart
                .draw_series(pts.iter().map(|(m, g, _, nn)| EmptyElement::at((*m, *g)) + Text::new(nn.clone(), (6, -14), label_font.clone().color(&color))))
                .map_err(|e| e.to_string())?;
            let total: usize = mine.iter().map(|r| r.runs).sum();
            let with_v: usize = mine.iter().map(|r| r.n).sum();
            legend.push(LegendEntry { text: format!("{level_name} = {level}: {with_v}/{total} with v"), color, line: false });
        }
        legend_panel(&right, "n/N: runs with a velocity / runs", &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    insert_before_end(&mut svg, &extra);
    Ok(svg)
}

/// SVG text of the propagation plot: propagated fraction ± Wilson 95 % interval against the
/// crack length, one series per level (shifted slightly along x so the bars do not overlap).
pub fn propagation_svg(rows: &[SummaryRow], crack_label: &str, level_name: &str, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_W);
        let cmin = rows.iter().map(|r| r.crack).fold(f64::INFINITY, f64::min);
        let cmax = rows.iter().map(|r| r.crack).fold(f64::NEG_INFINITY, f64::max);
        let pad = ((cmax - cmin) * 0.05).max(0.5);
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", caption_px(title, SIZE.0 - LEGEND_W)))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((cmin - pad)..(cmax + pad), -0.02..1.05f64)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc(crack_label)
            .y_desc("propagated fraction (Wilson 95 % interval)")
            .draw()
            .map_err(|e| e.to_string())?;
        let levels = levels_of(rows);
        let step = 0.4 * pad / levels.len().max(1) as f64;
        let mut legend = Vec::new();
        for (k, &level) in levels.iter().enumerate() {
            let color = COLORS[(k + 1) % COLORS.len()];
            let dx = (k as f64 - 0.5 * (levels.len() as f64 - 1.0)) * step;
            let pts: Vec<(f64, f64, f64, f64)> = rows
                .iter()
                .filter(|r| r.level == level)
                .filter_map(|r| Some((r.crack + dx, r.propagated_fraction?, r.propagated_ci95_lo?, r.propagated_ci95_hi?)))
                .collect();
            chart
                .draw_series(pts.iter().map(|&(c, _, lo, hi)| PathElement::new(vec![(c, lo), (c, hi)], ShapeStyle::from(&color).stroke_width(1))))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(pts.iter().map(|&(c, f, _, _)| (c, f)), ShapeStyle::from(&color.mix(0.6)).stroke_width(1)))
                .map_err(|e| e.to_string())?;
            chart.draw_series(pts.iter().map(|&(c, f, _, _)| Circle::new((c, f), 4, ShapeStyle::from(&color).filled()))).map_err(|e| e.to_string())?;
            let runs: usize = rows.iter().filter(|r| r.level == level).map(|r| r.runs).sum();
            let prop: usize = rows.iter().filter(|r| r.level == level).map(|r| r.propagated).sum();
            legend.push(LegendEntry { text: format!("{level_name} = {level}: {prop}/{runs} propagated"), color, line: false });
        }
        legend_panel(&right, "level: propagated / runs", &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The legend every single-panel plot of this crate draws: framed, on a translucent white box.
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

#[cfg(test)]
mod caption_tests {
    use super::caption_px;

    #[test]
    fn a_long_title_gets_a_font_that_fits_its_plot() {
        // honeycomb-walls' longest sweep-point title: 111 characters over the 730 px plot.
        let title = "Honeycomb walls that bend: 1, 2, 4, 8 beams per wall: alpha = physical, energy_from = lattice, wall_segments = 8";
        let px = caption_px(title, 730);
        assert!(0.55 * px as f64 * title.chars().count() as f64 <= 730.0 - 24.0, "{px} px");
        assert_eq!(px, 11);
        // A short title keeps the 18 px it always had.
        assert_eq!(caption_px("Perturbed honeycomb", 730), 18);
    }
}
