//! Outputs of the hammer study: crack length against time, the hammer's velocity and reaction
//! against time, and the crack-growth plot with reference slopes.

use brittle_core::hammer::HammerResult;
use plotters::prelude::*;
use polars::prelude::*;

/// Tip events: time and crack length.
pub fn crack_frame(r: &HammerResult) -> PolarsResult<DataFrame> {
    DataFrame::new_infer_height(vec![
        Column::new("t_s".into(), r.tip_t_s.clone()),
        Column::new("crack_length_m".into(), r.tip_len_m.clone()),
    ])
}

/// Sampled series: time, hammer velocity, reaction, crack length.
pub fn hammer_frame(r: &HammerResult) -> PolarsResult<DataFrame> {
    DataFrame::new_infer_height(vec![
        Column::new("t_s".into(), r.t_s.clone()),
        Column::new("hammer_velocity_m_s".into(), r.hammer_v_m_s.clone()),
        Column::new("reaction_force_n".into(), r.reaction_n.clone()),
        Column::new("crack_length_m".into(), r.crack_len_m.clone()),
    ])
}

/// The break log's bursts: start, duration, breaks, extent, energy, mean speed (and over c2),
/// the wait to the next.
pub fn bursts_frame(r: &HammerResult) -> PolarsResult<DataFrame> {
    let b = &r.bursts;
    DataFrame::new_infer_height(vec![
        Column::new("start_s".into(), b.iter().map(|b| b.start_s).collect::<Vec<_>>()),
        Column::new("duration_s".into(), b.iter().map(|b| b.duration_s).collect::<Vec<_>>()),
        Column::new("breaks".into(), b.iter().map(|b| b.breaks).collect::<Vec<_>>()),
        Column::new("extent_m".into(), b.iter().map(|b| b.extent_m).collect::<Vec<_>>()),
        Column::new("energy_j".into(), b.iter().map(|b| b.energy_j).collect::<Vec<_>>()),
        Column::new("mean_velocity_m_s".into(), b.iter().map(|b| b.mean_velocity_m_s).collect::<Vec<_>>()),
        Column::new("mean_velocity_over_c2".into(), b.iter().map(|b| b.mean_velocity_m_s.map(|v| v / r.c2_m_s)).collect::<Vec<_>>()),
        Column::new("wait_s".into(), b.iter().map(|b| b.wait_s).collect::<Vec<_>>()),
    ])
}

/// SVG of crack growth (mm) against time (µs), with lines of slope 0.3·c2 and 0.5·c2 from the
/// initiation point.
pub fn crack_growth_svg(r: &HammerResult, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let t_end = r.t_s.last().copied().unwrap_or(1e-4) * 1e6;
        let a0 = r.a0_m * 1e3;
        let lmax = r.tip_len_m.iter().cloned().fold(r.a0_m, f64::max) * 1e3;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, 0.0..(lmax - a0).max(1.0) * 1.1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("time after impact, µs")
            .y_desc("crack growth from the notch tip, mm")
            .draw()
            .map_err(|e| e.to_string())?;
        let pts: Vec<(f64, f64)> = std::iter::once((r.initiation_s.unwrap_or(0.0) * 1e6, 0.0))
            .chain(r.tip_t_s.iter().zip(&r.tip_len_m).map(|(t, l)| (t * 1e6, l * 1e3 - a0)))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), ShapeStyle::from(&RED).stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label("simulated crack growth")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        if let Some(t0) = r.initiation_s {
            for (frac, color) in [(0.3, BLUE), (0.5, BLACK)] {
                let v_mm_us = frac * r.c2_m_s * 1e-3; // m/s → mm/µs
                // From the initiation point to where the line leaves the plot.
                let top = (lmax - a0) * 1.1;
                let t1 = (t0 * 1e6 + top / v_mm_us).min(t_end);
                let end = (t1, (t1 - t0 * 1e6) * v_mm_us);
                chart
                    .draw_series(LineSeries::new(vec![(t0 * 1e6, 0.0), end], ShapeStyle::from(&color).stroke_width(1)))
                    .map_err(|e| e.to_string())?
                    .label(format!("slope {frac}·c2"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            }
        }
        crate::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The paper's burst speed of the hammer crack, in units of c2 (paper section 3.2).
pub const PAPER_BURST_OVER_C2: f64 = 0.5;
/// The paper's average speed, in units of c2.
pub const PAPER_AVERAGE_OVER_C2: f64 = 0.3;
/// The paper's first departure from the initial speed after initiation, µs.
pub const PAPER_FIRST_DEPARTURE_US: f64 = 3.0;

/// One sweep point of a hammer conventions study.
#[derive(Clone, Debug, PartialEq)]
pub struct ConventionRow {
    /// The point's values, one per axis.
    pub sweep: Vec<String>,
    /// How the run ended.
    pub status: brittle_core::Status,
    /// Initiation after impact, µs.
    pub initiation_us: Option<f64>,
    /// Mean speed within bursts / c2.
    pub burst_over_c2: Option<f64>,
    /// Average speed / c2.
    pub average_over_c2: Option<f64>,
    /// First departure from the initial speed after initiation, µs.
    pub first_departure_us: Option<f64>,
    /// Bursts found.
    pub bursts: u32,
    /// Broken bonds, and those off the crack.
    pub broken: u32,
    /// Broken bonds not connected to the crack.
    pub off_crack: u32,
    /// Wall seconds.
    pub wall_s: f64,
}

/// The conventions table: one row per sweep point, each figure beside the paper's.
pub fn conventions_frame(rows: &[ConventionRow], axes: &[String]) -> PolarsResult<DataFrame> {
    let o = |f: &dyn Fn(&ConventionRow) -> Option<f64>| rows.iter().map(f).collect::<Vec<Option<f64>>>();
    let n = rows.len();
    let mut cols = crate::tables::sweep_columns(axes, &rows.iter().map(|r| &r.sweep).collect::<Vec<_>>());
    cols.extend([
        Column::new("status".into(), rows.iter().map(|r| r.status.name()).collect::<Vec<_>>()),
        Column::new("initiation_us".into(), o(&|r| r.initiation_us)),
        Column::new("burst_over_c2".into(), o(&|r| r.burst_over_c2)),
        Column::new("paper_burst_over_c2".into(), vec![PAPER_BURST_OVER_C2; n]),
        Column::new("average_over_c2".into(), o(&|r| r.average_over_c2)),
        Column::new("paper_average_over_c2".into(), vec![PAPER_AVERAGE_OVER_C2; n]),
        Column::new("first_departure_us".into(), o(&|r| r.first_departure_us)),
        Column::new("paper_first_departure_us".into(), vec![PAPER_FIRST_DEPARTURE_US; n]),
        Column::new("bursts".into(), rows.iter().map(|r| r.bursts).collect::<Vec<u32>>()),
        Column::new("broken_bonds".into(), rows.iter().map(|r| r.broken).collect::<Vec<u32>>()),
        Column::new("off_crack_broken".into(), rows.iter().map(|r| r.off_crack).collect::<Vec<u32>>()),
        Column::new("wall_s".into(), rows.iter().map(|r| r.wall_s).collect::<Vec<f64>>()),
    ]);
    DataFrame::new_infer_height(cols)
}
