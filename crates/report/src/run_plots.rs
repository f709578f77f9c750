//! Pictures of one run: `front.svg`, the crack front against time (the cluster's front and the
//! straight-band tip, every break, the fitted slope over the velocity window), and
//! `energy.svg`, the energy ledger's accounts against time.

use crate::plot::{legend_panel, LegendEntry, COLORS};
use brittle_core::history::History;
use brittle_core::RunResult;
use plotters::prelude::*;

const SIZE: (u32, u32) = (980, 600);
const LEGEND_W: u32 = 250;

/// Step series (t, x) → points of a staircase that holds each value until the next event.
fn staircase(t: &[f64], x: &[f64], x0: f64, t_end: f64) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, x0)];
    let mut last = x0;
    for (&a, &b) in t.iter().zip(x) {
        out.push((a, last));
        out.push((a, b));
        last = b;
    }
    out.push((t_end, last));
    out
}

/// The line v·t + b through the front events inside the window (least squares), µs and mm.
fn fitted_line(r: &RunResult) -> Option<[(f64, f64); 2]> {
    let v = r.v_m_s?;
    let pts: Vec<(f64, f64)> = r.tip_t_s.iter().zip(&r.tip_x_m).filter(|(_, &x)| x >= r.window_from_m && x <= r.window_to_m).map(|(&t, &x)| (t, x)).collect();
    if pts.is_empty() {
        return None;
    }
    let n = pts.len() as f64;
    let (mt, mx) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let b = mx - v * mt;
    let (t0, t1) = ((r.window_from_m - b) / v, (r.window_to_m - b) / v);
    Some([(t0 * 1e6, r.window_from_m * 1e3), (t1 * 1e6, r.window_to_m * 1e3)])
}

/// SVG text of the front plot.
pub fn front_svg(r: &RunResult, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_W);
        let t_end = r.t_end_s * 1e6;
        let h = r.history.as_ref();
        let xmax = h.map(|h| h.break_x_m.iter().cloned().fold(0.0, f64::max)).unwrap_or(0.0).max(r.window_to_m) * 1e3 * 1.05;
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end.max(1e-3), 0.0..xmax)
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().light_line_style(WHITE).x_desc("time after release, µs").y_desc("x of the crack front, mm").draw().map_err(|e| e.to_string())?;
        let mut legend = Vec::new();
        // Velocity window.
        for x in [r.window_from_m, r.window_to_m] {
            chart
                .draw_series(LineSeries::new(vec![(0.0, x * 1e3), (t_end, x * 1e3)], ShapeStyle::from(&RGBColor(170, 170, 170)).stroke_width(1)))
                .map_err(|e| e.to_string())?;
        }
        legend.push(LegendEntry { text: "velocity window".into(), color: RGBColor(170, 170, 170), line: true });
        if let Some(h) = h {
            let (crack, off): (Vec<usize>, Vec<usize>) = (0..h.break_t_s.len()).partition(|&k| h.break_in_crack[k]);
            for (set, color, text) in [(&crack, RGBColor(250, 160, 160), "break in the crack"), (&off, RGBColor(120, 120, 120), "break off the crack")] {
                chart
                    .draw_series(set.iter().map(|&k| Circle::new((h.break_t_s[k] * 1e6, h.break_x_m[k] * 1e3), 2, ShapeStyle::from(&color).filled())))
                    .map_err(|e| e.to_string())?;
                legend.push(LegendEntry { text: format!("{text} ({})", set.len()), color, line: false });
            }
        }
        // Both series start where the first of them first moved (the pre-crack tip lies just behind).
        let first = |v: &[f64]| v.first().copied().unwrap_or(f64::INFINITY);
        let band0 = first(&r.tip_x_m).min(first(&r.band_x_m)).min(r.window_from_m);
        for (t, x, color, text) in [(&r.band_t_s, &r.band_x_m, COLORS[1], "straight-band tip"), (&r.tip_t_s, &r.tip_x_m, COLORS[2], "cluster front")] {
            let pts: Vec<(f64, f64)> = staircase(t, x, band0, r.t_end_s).into_iter().map(|(a, b)| (a * 1e6, b * 1e3)).collect();
            chart.draw_series(LineSeries::new(pts, ShapeStyle::from(&color).stroke_width(2))).map_err(|e| e.to_string())?;
            legend.push(LegendEntry { text: text.into(), color, line: true });
        }
        if let Some(line) = fitted_line(r) {
            chart.draw_series(LineSeries::new(line.to_vec(), ShapeStyle::from(&BLACK).stroke_width(1))).map_err(|e| e.to_string())?;
            legend.push(LegendEntry { text: format!("fit: v/c2 = {:.4}", r.v_over_c2.unwrap_or(f64::NAN)), color: BLACK, line: true });
        }
        if let Some(bv) = r.band_v_over_c2 {
            legend.push(LegendEntry { text: format!("band tip: v/c2 = {bv:.4}"), color: COLORS[1], line: false });
        }
        legend_panel(&right, &format!("{}: {}", r.status, if r.branched { "branched" } else { "one path" }), &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// SVG text of the energy plot: the ledger's accounts against time.
pub fn energy_svg(h: &History, r: &RunResult, title: &str) -> Result<String, String> {
    ledger_svg(h, r.ledger.initial_j, r.max_ledger_closure, title)
}

/// The ledger against time of any run: its terms, the initial energy as a line, and the worst
/// closure in the legend's title.
pub fn ledger_svg(h: &History, initial_j: f64, max_closure: f64, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_W);
        let t_end = h.t_s.last().copied().unwrap_or(0.0) * 1e6;
        let series: [(&str, &[f64]); 5] = [("strain", &h.strain_j), ("kinetic", &h.kinetic_j), ("damped", &h.damped_j), ("broken bonds", &h.broken_j), ("external work", &h.external_j)];
        let all = series.iter().flat_map(|s| s.1.iter()).cloned();
        let (lo, hi) = all.fold((0.0f64, initial_j), |(a, b), v| (a.min(v), b.max(v)));
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t_end.max(1e-3), (lo * 1e3)..(hi * 1e3 * 1.05).max(1e-9))
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().light_line_style(WHITE).x_desc("time after release, µs").y_desc("energy, mJ").draw().map_err(|e| e.to_string())?;
        let mut legend = Vec::new();
        for (k, (name, v)) in series.iter().enumerate() {
            let color = COLORS[(k + 1) % COLORS.len()];
            let pts: Vec<(f64, f64)> = h.t_s.iter().zip(v.iter()).map(|(&t, &e)| (t * 1e6, e * 1e3)).collect();
            chart.draw_series(LineSeries::new(pts, ShapeStyle::from(&color).stroke_width(2))).map_err(|e| e.to_string())?;
            legend.push(LegendEntry { text: name.to_string(), color, line: true });
        }
        chart
            .draw_series(LineSeries::new(vec![(0.0, initial_j * 1e3), (t_end, initial_j * 1e3)], ShapeStyle::from(&BLACK).stroke_width(1)))
            .map_err(|e| e.to_string())?;
        legend.push(LegendEntry { text: "initial energy".into(), color: BLACK, line: true });
        legend_panel(&right, &format!("ledger closure {max_closure:.1e}"), &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// One crack's front as a specimen run measured it (`front_history`): what a crack plot needs.
pub struct CrackFront<'a> {
    /// Times of the front's advances, s.
    pub t_s: &'a [f64],
    /// The front after each, along the crack from its frame's origin, m.
    pub along_m: &'a [f64],
    /// Where the front started, along, m.
    pub start_m: f64,
    /// The run's end, s.
    pub t_end_s: f64,
    /// The velocity window, along, m.
    pub window_m: Option<(f64, f64)>,
    /// The front's least-squares speed inside the window, m/s.
    pub window_velocity_m_s: Option<f64>,
}

/// SVG text of a specimen crack's front against time: its staircase from the start, the
/// velocity window, and the window's least-squares line (through the advances inside it).
pub fn crack_front_svg(f: &CrackFront, heading: &str, title: &str) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (left, right) = root.split_horizontally(SIZE.0 - LEGEND_W);
        let t_end = f.t_end_s * 1e6;
        let top = f.along_m.iter().cloned().fold(f.start_m, f64::max).max(f.window_m.map_or(f.start_m, |w| w.1));
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end.max(1e-3), 0.0..(top * 1e3 * 1.05).max(1e-6))
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().light_line_style(WHITE).x_desc("time, µs").y_desc("crack front along the crack, mm").draw().map_err(|e| e.to_string())?;
        let mut legend = Vec::new();
        if let Some((lo, hi)) = f.window_m {
            for x in [lo, hi] {
                chart.draw_series(LineSeries::new(vec![(0.0, x * 1e3), (t_end, x * 1e3)], ShapeStyle::from(&RGBColor(170, 170, 170)).stroke_width(1))).map_err(|e| e.to_string())?;
            }
            legend.push(LegendEntry { text: "velocity window".into(), color: RGBColor(170, 170, 170), line: true });
        }
        let pts: Vec<(f64, f64)> = staircase(f.t_s, f.along_m, f.start_m, f.t_end_s).into_iter().map(|(a, b)| (a * 1e6, b * 1e3)).collect();
        chart.draw_series(LineSeries::new(pts, ShapeStyle::from(&COLORS[2]).stroke_width(2))).map_err(|e| e.to_string())?;
        legend.push(LegendEntry { text: format!("cluster front ({} advances)", f.t_s.len()), color: COLORS[2], line: true });
        if let (Some((lo, hi)), Some(v)) = (f.window_m, f.window_velocity_m_s) {
            let inside: Vec<(f64, f64)> = f.t_s.iter().zip(f.along_m).filter(|(_, &x)| x >= lo && x <= hi).map(|(&t, &x)| (t, x)).collect();
            if !inside.is_empty() {
                let n = inside.len() as f64;
                let (mt, mx) = (inside.iter().map(|p| p.0).sum::<f64>() / n, inside.iter().map(|p| p.1).sum::<f64>() / n);
                let b = mx - v * mt;
                let line = vec![((lo - b) / v * 1e6, lo * 1e3), ((hi - b) / v * 1e6, hi * 1e3)];
                chart.draw_series(LineSeries::new(line, ShapeStyle::from(&BLACK).stroke_width(1))).map_err(|e| e.to_string())?;
                legend.push(LegendEntry { text: format!("fit: {v:.0} m/s"), color: BLACK, line: true });
            }
        }
        legend_panel(&right, heading, &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
