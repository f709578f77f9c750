//! Outputs of the Kalthoff–Winkler study: one row per plate, the angle summary per lattice and
//! level, the angle plot against the experiment's 70°, and the crack pictures' marks.

use brittle_core::kalthoff::{KalthoffResult, EXPERIMENT_ANGLE_DEG};
use brittle_ensemble::kalthoff_file::AngleRow;
use plotters::prelude::*;
use polars::prelude::*;

/// One plate of the study as the table shows it.
pub struct PlateRow<'a> {
    /// Run id.
    pub id: String,
    /// Perturbation level.
    pub level: f64,
    /// Realisation index.
    pub realisation: u32,
    /// The realisation's seed.
    pub seed: u64,
    /// Realised mean |Δ| in spacings.
    pub level_realised: f64,
    /// The result.
    pub result: &'a KalthoffResult,
}

/// One row per plate, in the order given (the caller sorts).
pub fn runs_frame(rows: &[PlateRow]) -> PolarsResult<DataFrame> {
    let f = |g: &dyn Fn(&KalthoffResult) -> f64| rows.iter().map(|r| g(r.result)).collect::<Vec<f64>>();
    let o = |g: &dyn Fn(&KalthoffResult) -> Option<f64>| rows.iter().map(|r| g(r.result)).collect::<Vec<Option<f64>>>();
    let u = |g: &dyn Fn(&KalthoffResult) -> u32| rows.iter().map(|r| g(r.result)).collect::<Vec<u32>>();
    DataFrame::new_infer_height(vec![
        Column::new("id".into(), rows.iter().map(|r| r.id.clone()).collect::<Vec<_>>()),
        Column::new("lattice".into(), rows.iter().map(|r| r.result.lattice.name()).collect::<Vec<_>>()),
        Column::new("level".into(), rows.iter().map(|r| r.level).collect::<Vec<f64>>()),
        Column::new("realisation".into(), rows.iter().map(|r| r.realisation).collect::<Vec<u32>>()),
        Column::new("seed".into(), rows.iter().map(|r| r.seed).collect::<Vec<u64>>()),
        Column::new("level_realised".into(), rows.iter().map(|r| r.level_realised).collect::<Vec<f64>>()),
        Column::new("status".into(), rows.iter().map(|r| r.result.status.name()).collect::<Vec<_>>()),
        Column::new("angle_upper_deg".into(), o(&|r| r.upper.angle_deg)),
        Column::new("angle_lower_deg".into(), o(&|r| r.lower.angle_deg)),
        Column::new("outer_angle_upper_deg".into(), o(&|r| r.upper.outer_angle_deg)),
        Column::new("outer_angle_lower_deg".into(), o(&|r| r.lower.outer_angle_deg)),
        Column::new("initiation_upper_us".into(), o(&|r| r.upper.initiation_s.map(|t| t * 1e6))),
        Column::new("initiation_lower_us".into(), o(&|r| r.lower.initiation_s.map(|t| t * 1e6))),
        Column::new("length_upper_mm".into(), f(&|r| r.upper.length_m * 1e3)),
        Column::new("length_lower_mm".into(), f(&|r| r.lower.length_m * 1e3)),
        Column::new("bonds_upper".into(), u(&|r| r.upper.bonds)),
        Column::new("bonds_lower".into(), u(&|r| r.lower.bonds)),
        Column::new("fit_rms_upper_mm".into(), o(&|r| r.upper.fit_rms_m.map(|x| x * 1e3))),
        Column::new("fit_rms_lower_mm".into(), o(&|r| r.lower.fit_rms_m.map(|x| x * 1e3))),
        Column::new("broken_bonds".into(), u(&|r| r.broken_bonds)),
        Column::new("off_crack_broken".into(), u(&|r| r.off_crack_broken)),
        Column::new("particles".into(), rows.iter().map(|r| r.result.particles as u64).collect::<Vec<u64>>()),
        Column::new("spacing_m".into(), f(&|r| r.spacing_m)),
        Column::new("psi0".into(), f(&|r| r.psi0)),
        Column::new("dt_s".into(), f(&|r| r.dt_s)),
        Column::new("dt_crit_s".into(), f(&|r| r.dt_crit_s)),
        Column::new("steps".into(), rows.iter().map(|r| r.result.steps).collect::<Vec<u64>>()),
        Column::new("max_ledger_closure".into(), f(&|r| r.max_ledger_closure)),
        Column::new("wall_s".into(), f(&|r| r.wall_s)),
    ])
}

/// The angle summary: one row per lattice and level.
pub fn summary_frame(rows: &[AngleRow]) -> PolarsResult<DataFrame> {
    let o = |g: &dyn Fn(&AngleRow) -> Option<f64>| rows.iter().map(g).collect::<Vec<Option<f64>>>();
    DataFrame::new_infer_height(vec![
        Column::new("lattice".into(), rows.iter().map(|r| r.lattice.name()).collect::<Vec<_>>()),
        Column::new("level".into(), rows.iter().map(|r| r.level).collect::<Vec<f64>>()),
        Column::new("runs".into(), rows.iter().map(|r| r.runs).collect::<Vec<u32>>()),
        Column::new("propagated".into(), rows.iter().map(|r| r.propagated).collect::<Vec<u32>>()),
        Column::new("cracks_with_angle".into(), rows.iter().map(|r| r.cracks).collect::<Vec<u32>>()),
        Column::new("angle_mean_deg".into(), o(&|r| r.angle_mean_deg)),
        Column::new("angle_sd_deg".into(), o(&|r| r.angle_sd_deg)),
        Column::new("angle_ci95_lo_deg".into(), o(&|r| r.angle_ci95_deg.map(|c| c.0))),
        Column::new("angle_ci95_hi_deg".into(), o(&|r| r.angle_ci95_deg.map(|c| c.1))),
        Column::new("experiment_deg".into(), vec![EXPERIMENT_ANGLE_DEG; rows.len()]),
        Column::new("minus_experiment_deg".into(), o(&|r| r.minus_experiment_deg)),
        Column::new("outer_cracks".into(), rows.iter().map(|r| r.outer_cracks).collect::<Vec<u32>>()),
        Column::new("outer_angle_mean_deg".into(), o(&|r| r.outer_angle_mean_deg)),
        Column::new("outer_angle_sd_deg".into(), o(&|r| r.outer_angle_sd_deg)),
        Column::new("initiation_us".into(), o(&|r| r.initiation_us)),
        Column::new("length_mm".into(), o(&|r| r.length_mm)),
        Column::new("off_crack_broken_mean".into(), rows.iter().map(|r| r.off_crack).collect::<Vec<f64>>()),
    ])
}

/// SVG of the mean angle ± sd against the level, one series per lattice (filled), the outer
/// branch's mean beside it (open), the experiment's 70° as a line.
pub fn angles_svg(rows: &[AngleRow], title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let lmax = rows.iter().map(|r| r.level).fold(0.0, f64::max).max(0.01);
        let lo = rows.iter().filter_map(|r| Some(r.angle_mean_deg? - r.angle_sd_deg.unwrap_or(0.0))).chain(rows.iter().filter_map(|r| r.outer_angle_mean_deg)).fold(EXPERIMENT_ANGLE_DEG, f64::min);
        let hi = rows.iter().filter_map(|r| Some(r.angle_mean_deg? + r.angle_sd_deg.unwrap_or(0.0))).chain(rows.iter().filter_map(|r| r.outer_angle_mean_deg)).fold(EXPERIMENT_ANGLE_DEG, f64::max);
        let pad = 0.1 * (hi - lo).max(10.0);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.06 * lmax..1.06 * lmax, (lo - pad)..(hi + pad))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc("perturbation r̃Δ/l0")
            .y_desc("crack angle from the notch, degrees (mean ± sd)")
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(vec![(-0.06 * lmax, EXPERIMENT_ANGLE_DEG), (1.06 * lmax, EXPERIMENT_ANGLE_DEG)], ShapeStyle::from(&BLACK).stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(format!("experiment, {EXPERIMENT_ANGLE_DEG}°"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        let mut kinds: Vec<_> = rows.iter().map(|r| r.lattice).collect();
        kinds.dedup();
        for (k, kind) in kinds.into_iter().enumerate() {
            let color = [RED, BLUE][k % 2];
            let dx = (k as f64 - 0.5) * 0.01 * lmax;
            let pts: Vec<(f64, f64, f64)> = rows.iter().filter(|r| r.lattice == kind).filter_map(|r| Some((r.level + dx, r.angle_mean_deg?, r.angle_sd_deg.unwrap_or(0.0)))).collect();
            chart
                .draw_series(pts.iter().map(|&(l, m, s)| PathElement::new(vec![(l, m - s), (l, m + s)], ShapeStyle::from(&color).stroke_width(1))))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(pts.iter().map(|&(l, m, _)| (l, m)), ShapeStyle::from(&color.mix(0.6)).stroke_width(1)))
                .map_err(|e| e.to_string())?
                .label(format!("{} grid", kind.name()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, ShapeStyle::from(&color).filled()));
            chart.draw_series(pts.iter().map(|&(l, m, _)| Circle::new((l, m), 4, ShapeStyle::from(&color).filled()))).map_err(|e| e.to_string())?;
            // The outer branch alone (crack bonds on the side away from the struck part).
            let outer: Vec<(f64, f64)> = rows.iter().filter(|r| r.lattice == kind).filter_map(|r| Some((r.level + dx, r.outer_angle_mean_deg?))).collect();
            chart
                .draw_series(outer.iter().map(|&p| Circle::new(p, 5, ShapeStyle::from(&color).stroke_width(1))))
                .map_err(|e| e.to_string())?
                .label(format!("{} grid, outer branch only", kind.name()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, ShapeStyle::from(&color).stroke_width(1)));
        }
        crate::plot::draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Marks of a plate's picture: the two notches and the struck edge.
pub fn marks(r: &KalthoffResult) -> Vec<crate::crack_svg::Mark> {
    use crate::crack_svg::Mark;
    let mut m: Vec<Mark> = r
        .notch_m
        .iter()
        .map(|&(y, tip)| Mark::Segment { from_m: (0.0, y), to_m: (tip, y), label: format!("notch, {:.0} mm", tip * 1e3) })
        .collect();
    if let Some(st) = &r.final_state {
        let ys: Vec<f64> = r.struck_particles.iter().map(|&p| st.y_m[p as usize]).collect();
        let mid = ys.iter().sum::<f64>() / ys.len().max(1) as f64;
        m.push(Mark::Point { x_m: 0.0, y_m: mid, label: "struck".into(), below: false });
    }
    m
}

/// Intact bonds within this many spacings of a broken one are drawn; the rest of the plate
/// shows as its outline (a 200-spacing plate drawn whole is a 4 MB picture of grey mesh).
pub const PICTURE_NEIGHBOURHOOD_SPACINGS: f64 = 4.0;

/// The final state with only the intact bonds near a broken one or on the plate's outline.
pub fn thinned(st: &brittle_core::result::FinalState) -> brittle_core::result::FinalState {
    let d = st.spacing_m;
    let r = PICTURE_NEIGHBOURHOOD_SPACINGS * d;
    let cell = |x: f64, y: f64| ((x / r).floor() as i64, (y / r).floor() as i64);
    let mut near = std::collections::HashSet::new();
    for &[a, b] in &st.broken {
        for p in [a as usize, b as usize] {
            near.insert(cell(st.x_m[p], st.y_m[p]));
        }
    }
    let (x0, x1) = st.x_m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let (y0, y1) = st.y_m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let edge = |p: usize| st.x_m[p] < x0 + 0.6 * d || st.x_m[p] > x1 - 0.6 * d || st.y_m[p] < y0 + 0.6 * d || st.y_m[p] > y1 - 0.6 * d;
    let close = |p: usize| {
        let (cx, cy) = cell(st.x_m[p], st.y_m[p]);
        (-1..=1).any(|i| (-1..=1).any(|j| near.contains(&(cx + i, cy + j))))
    };
    let intact = st.intact.iter().copied().filter(|&[a, b]| (edge(a as usize) && edge(b as usize)) || close(a as usize)).collect();
    brittle_core::result::FinalState { intact, ..st.clone() }
}
