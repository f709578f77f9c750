//! Tables and plots of a specimen study: one row per run with a column per sweep axis and one
//! per measured quantity (`NAME.QUANTITY`, from each measurement's name in the specimen file),
//! a summary per sweep point and level (mean, sd and Student-t 95 % interval of each), and the
//! means against the first sweep axis.

use brittle_core::specimen::run::Measured;
use brittle_core::specimen::SpecimenResult;
use brittle_ensemble::aggregate::{ci95, mean_sd};
use brittle_ensemble::specimen_file::SpecimenRecord;
use plotters::prelude::*;
use polars::prelude::*;

/// The measured quantities of a run, in file order: (`NAME.QUANTITY`, value).
pub fn quantities(r: &SpecimenResult) -> Vec<(String, Option<f64>)> {
    let mut out = Vec::new();
    for m in &r.measurements {
        let n = m.name();
        match m {
            Measured::Crack { crack, .. } => {
                out.push((format!("{n}.bonds"), Some(crack.path.bonds as f64)));
                out.push((format!("{n}.initiation_s"), crack.path.initiation_s));
                out.push((format!("{n}.front_past_tip_m"), Some(crack.front_past_tip_m)));
                out.push((format!("{n}.length_m"), Some(crack.path.length_m)));
                out.push((format!("{n}.angle_deg"), crack.path.angle_deg));
                out.push((format!("{n}.mean_velocity_m_s"), crack.mean_velocity_m_s));
                if let Some(w) = &crack.window {
                    out.push((format!("{n}.window_velocity_m_s"), w.velocity_m_s));
                    out.push((format!("{n}.window_v_over_c2"), w.velocity_m_s.map(|v| v / r.c2_m_s)));
                    out.push((format!("{n}.window_v_over_c2_lattice"), w.velocity_m_s.map(|v| v / r.c2_lattice_m_s)));
                    out.push((format!("{n}.branches"), Some(w.branches as f64)));
                    if let Some(bv) = w.band_velocity_m_s {
                        // The straight-band tip's speed over the window (`band_rows`), as the strip compares.
                        out.push((format!("{n}.window_band_v_over_c2"), Some(bv / r.c2_m_s)));
                    }
                }
                if let Some(f) = &crack.far_field {
                    // The uncut specimen at its pre-load (`far_field`): Ψ0/Ψ_far and the lattice's own γf.
                    out.push((format!("{n}.psi0_over_psi_far"), Some(r.psi0 / f.psi_far_j_m3)));
                    out.push((format!("{n}.gamma_f_lattice_j_m2"), Some(f.gamma_f_j_m2)));
                    if let Some(delta) = f.delta() {
                        // A crack-speed run (`delta_opening`): the load as held, its Γ and the
                        // line's Γ_G, the speed against the lattice's own c_R, and whether the
                        // specimen broke first at the tip (1) or elsewhere (0).
                        out.push((format!("{n}.delta"), Some(delta)));
                        out.push((format!("{n}.window_v_over_c_r_lattice"), w_speed(crack).map(|v| v / r.c_r_lattice_m_s).filter(|x| x.is_finite())));
                        // The same speeds of the runs whose first breaks were all at the tip: a
                        // crack that ran from it, not a front joined by damage breaking
                        // elsewhere first (whose "speed" can exceed any wave's).
                        let from_tip = crack.first_break.is_some_and(|b| b.at_tip);
                        let tip = |c: f64| w_speed(crack).map(|v| v / c).filter(|x| from_tip && x.is_finite());
                        out.push((format!("{n}.v_over_c_r_from_tip"), tip(r.c_r_lattice_m_s)));
                        out.push((format!("{n}.v_over_c2_lattice_from_tip"), tip(r.c2_lattice_m_s)));
                        out.push((format!("{n}.g_static_j_m2"), Some(f.g_static_j_m2())));
                        out.push((format!("{n}.griffith_j_m2"), f.griffith_j_m2));
                        out.push((format!("{n}.first_break_at_tip"), crack.first_break.map(|b| if b.at_tip { 1.0 } else { 0.0 })));
                        out.push((format!("{n}.first_break_along_m"), crack.first_break.map(|b| b.along_m)));
                        out.push((format!("{n}.first_break_across_m"), crack.first_break.map(|b| b.across_m)));
                        out.push((format!("{n}.delta_initiation"), crack.static_tip.map(|t| t.delta_initiation)));
                        // The path's roughness (with the break log): Δh at one cell pitch.
                        out.push((format!("{n}.roughness_dh_one_pitch_m"), crack.roughness.as_ref().map(|r| r.dh_one_pitch_m)));
                    }
                }
            }
            Measured::Reaction { series, .. } => {
                out.push((format!("{n}.peak_force_n"), Some(series.peak_force_n)));
                out.push((format!("{n}.peak_t_s"), Some(series.peak_t_s)));
            }
            Measured::Striker { series, .. } => {
                out.push((format!("{n}.impulse_n_s"), Some(series.impulse_n_s)));
                out.push((format!("{n}.final_velocity_m_s"), Some(series.final_velocity_m_s)));
            }
            Measured::BeamStrain { strain, .. } => {
                out.push((format!("{n}.max"), Some(strain.max)));
                out.push((format!("{n}.mean"), Some(strain.mean)));
            }
        }
    }
    out
}

/// A crack's speed over its velocity window, m/s.
fn w_speed(c: &brittle_core::specimen::run::CrackMeasure) -> Option<f64> {
    c.window.as_ref().and_then(|w| w.velocity_m_s)
}

/// A stop reason's name as files write it (its serde name, kebab-case).
fn stop_name(r: brittle_core::specimen::run::StopReason) -> String {
    serde_json::to_value(r).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()
}

fn sorted<'a>(rows: &[&'a SpecimenRecord]) -> Vec<&'a SpecimenRecord> {
    let mut rs: Vec<&SpecimenRecord> = rows.to_vec();
    rs.sort_by(|a, b| a.sweep_index.cmp(&b.sweep_index).then(a.level.total_cmp(&b.level)).then(a.realisation.cmp(&b.realisation)));
    rs
}

/// One row per run, sorted by (sweep point, level, realisation).
pub fn runs_frame(rows: &[&SpecimenRecord], axes: &[String]) -> PolarsResult<DataFrame> {
    let rs = sorted(rows);
    let mut cols = vec![Column::new("id".into(), rs.iter().map(|r| r.id.clone()).collect::<Vec<_>>())];
    cols.extend(crate::tables::sweep_columns(axes, &rs.iter().map(|r| &r.sweep).collect::<Vec<_>>()));
    let f = |name: &str, g: &dyn Fn(&SpecimenRecord) -> f64| Column::new(name.into(), rs.iter().map(|r| g(r)).collect::<Vec<f64>>());
    let u = |name: &str, g: &dyn Fn(&SpecimenRecord) -> u64| Column::new(name.into(), rs.iter().map(|r| g(r)).collect::<Vec<u64>>());
    cols.push(f("level", &|r| r.level));
    cols.push(f("level_realised", &|r| r.level_realised));
    cols.push(u("realisation", &|r| r.realisation as u64));
    cols.push(u("seed", &|r| r.seed));
    cols.push(Column::new("status".into(), rs.iter().map(|r| r.result.status.name().to_string()).collect::<Vec<_>>()));
    cols.push(Column::new("stopped_by".into(), rs.iter().map(|r| stop_name(r.result.stopped_by)).collect::<Vec<_>>()));
    cols.push(u("particles", &|r| r.result.particles as u64));
    cols.push(u("bonds", &|r| r.result.bonds as u64));
    cols.push(f("psi0_j_m3", &|r| r.result.psi0));
    cols.push(f("dt_s", &|r| r.result.dt_s));
    cols.push(u("steps", &|r| r.result.steps));
    cols.push(u("broken_bonds", &|r| r.result.broken_bonds as u64));
    cols.push(u("off_crack_broken", &|r| r.result.off_crack_broken as u64));
    cols.push(f("max_ledger_closure", &|r| r.result.max_ledger_closure));
    cols.push(f("wall_s", &|r| r.result.wall_s));
    // Every run's quantities once; a column per quantity of the first run.
    let qs: Vec<Vec<(String, Option<f64>)>> = rs.iter().map(|r| quantities(&r.result)).collect();
    if let Some(first) = qs.first() {
        for (k, (name, _)) in first.iter().enumerate() {
            cols.push(Column::new(name.as_str().into(), qs.iter().map(|q| q.get(k).and_then(|x| x.1)).collect::<Vec<Option<f64>>>()));
        }
    }
    DataFrame::new_infer_height(cols)
}

/// One sweep point and level of a study.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SpecimenCell {
    /// Sweep point.
    pub sweep_index: usize,
    /// Its values, as shown.
    pub sweep: Vec<String>,
    /// Level.
    pub level: f64,
    /// Runs.
    pub runs: usize,
    /// Runs whose cracks propagated.
    pub propagated: usize,
    /// Per quantity: (name, runs with a value, mean, sd, 95 % half-width).
    pub quantities: Vec<(String, usize, Option<f64>, Option<f64>, Option<f64>)>,
}

/// The summary per sweep point and level.
pub fn summarise(rows: &[&SpecimenRecord]) -> Vec<SpecimenCell> {
    let rs = sorted(rows);
    let mut out: Vec<SpecimenCell> = Vec::new();
    let mut start = 0;
    while start < rs.len() {
        let (k, l) = (rs[start].sweep_index, rs[start].level);
        let end = start + rs[start..].iter().take_while(|r| r.sweep_index == k && r.level == l).count();
        let group = &rs[start..end];
        let qs: Vec<Vec<(String, Option<f64>)>> = group.iter().map(|r| quantities(&r.result)).collect();
        let names = &qs[0];
        let quantities = (0..names.len())
            .map(|q| {
                let v: Vec<f64> = qs.iter().filter_map(|x| x.get(q).and_then(|x| x.1)).collect();
                let (m, s) = if v.is_empty() { (None, None) } else { let (m, s) = mean_sd(&v); (Some(m), Some(s)) };
                (names[q].0.clone(), v.len(), m, s, ci95(&v).map(|(lo, hi)| 0.5 * (hi - lo)))
            })
            .collect();
        out.push(SpecimenCell {
            sweep_index: k,
            sweep: group[0].sweep.clone(),
            level: l,
            runs: group.len(),
            propagated: group.iter().filter(|r| r.result.status == brittle_core::Status::Propagated).count(),
            quantities,
        });
        start = end;
    }
    out
}

/// The summary as a table: per quantity its n, mean, sd and 95 % half-width.
pub fn summary_frame(cells: &[SpecimenCell], axes: &[String]) -> PolarsResult<DataFrame> {
    let mut cols = crate::tables::sweep_columns(axes, &cells.iter().map(|c| &c.sweep).collect::<Vec<_>>());
    cols.push(Column::new("level".into(), cells.iter().map(|c| c.level).collect::<Vec<f64>>()));
    cols.push(Column::new("runs".into(), cells.iter().map(|c| c.runs as u64).collect::<Vec<u64>>()));
    cols.push(Column::new("propagated".into(), cells.iter().map(|c| c.propagated as u64).collect::<Vec<u64>>()));
    if let Some(first) = cells.first() {
        for (q, (name, ..)) in first.quantities.iter().enumerate() {
            let get = |c: &SpecimenCell| c.quantities.get(q).cloned();
            cols.push(Column::new(format!("{name}.n").into(), cells.iter().map(|c| get(c).map(|x| x.1 as u64).unwrap_or(0)).collect::<Vec<u64>>()));
            cols.push(Column::new(format!("{name}.mean").into(), cells.iter().map(|c| get(c).and_then(|x| x.2)).collect::<Vec<Option<f64>>>()));
            cols.push(Column::new(format!("{name}.sd").into(), cells.iter().map(|c| get(c).and_then(|x| x.3)).collect::<Vec<Option<f64>>>()));
            cols.push(Column::new(format!("{name}.ci95").into(), cells.iter().map(|c| get(c).and_then(|x| x.4)).collect::<Vec<Option<f64>>>()));
        }
    }
    DataFrame::new_infer_height(cols)
}

/// SVG of quantity `q`'s mean (± its 95 % interval) against the first sweep axis (its values
/// read as numbers, on a log axis when they span more than a decade), one series per level.
pub fn quantity_vs_axis_svg(cells: &[SpecimenCell], axis: &str, q: &str, level_name: &str, title: &str) -> Result<String, String> {
    let pts: Vec<(f64, f64, f64, f64)> = cells
        .iter()
        .filter_map(|c| {
            let x: f64 = c.sweep.first()?.parse().ok()?;
            let (_, _, m, _, h) = c.quantities.iter().find(|x| x.0 == q)?.clone();
            Some((c.level, x, m?, h.unwrap_or(0.0)))
        })
        .collect();
    if pts.is_empty() {
        return Err(format!("{q}: no values to plot against {axis}"));
    }
    let (x0, x1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (y0, y1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.2 - p.3), b.max(p.2 + p.3)));
    let pad = 0.08 * (y1 - y0).abs().max(1e-12 + 0.05 * y1.abs());
    let log = x0 > 0.0 && x1 / x0 > 10.0;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut levels: Vec<f64> = pts.iter().map(|p| p.0).collect();
        levels.sort_by(f64::total_cmp);
        levels.dedup();
        let series = |chart: &mut dyn FnMut(Vec<(f64, f64, f64)>, RGBColor, String) -> Result<(), String>| -> Result<(), String> {
            for (k, l) in levels.iter().enumerate() {
                let s: Vec<(f64, f64, f64)> = pts.iter().filter(|p| p.0 == *l).map(|p| (p.1, p.2, p.3)).collect();
                chart(s, [BLUE, RED, GREEN, MAGENTA, BLACK][k % 5], format!("{level_name} = {l}"))?;
            }
            Ok(())
        };
        macro_rules! draw {
            ($xr:expr) => {{
                let mut chart = ChartBuilder::on(&root)
                    .caption(title, ("sans-serif", 18))
                    .margin(12)
                    .x_label_area_size(45)
                    .y_label_area_size(80)
                    .build_cartesian_2d($xr, (y0 - pad)..(y1 + pad))
                    .map_err(|e| e.to_string())?;
                // At most a handful of x labels, in three significant digits: a log axis over one
                // decade would otherwise print every 1…9 × 10^k in full and run them together.
                chart.configure_mesh().light_line_style(WHITE).x_labels(6).x_label_formatter(&|x| format!("{:.3}", x).trim_end_matches('0').trim_end_matches('.').to_string()).x_desc(axis).y_desc(format!("{q} (mean ± 95 %)")).draw().map_err(|e| e.to_string())?;
                series(&mut |s, color, label| {
                    chart.draw_series(s.iter().map(|&(x, m, h)| PathElement::new(vec![(x, m - h), (x, m + h)], ShapeStyle::from(&color).stroke_width(1)))).map_err(|e| e.to_string())?;
                    chart
                        .draw_series(LineSeries::new(s.iter().map(|&(x, m, _)| (x, m)), ShapeStyle::from(&color.mix(0.6)).stroke_width(1)))
                        .map_err(|e| e.to_string())?
                        .label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, ShapeStyle::from(&color).filled()));
                    chart.draw_series(s.iter().map(|&(x, m, _)| Circle::new((x, m), 4, ShapeStyle::from(&color).filled()))).map_err(|e| e.to_string())?;
                    Ok(())
                })?;
                crate::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
            }};
        }
        if log {
            draw!((x0 / 1.3..x1 * 1.3).log_scale());
        } else {
            let xp = 0.08 * (x1 - x0).max(1e-12);
            draw!((x0 - xp)..(x1 + xp));
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Per sweep point and level other than the reference (`reference`, the study's first listed
/// level — the regular lattice, or the regular foam under `level_of` — else the smallest):
/// quantity `q` against the reference level at the same sweep point — its n and mean on each side, Welch's two-sided p (the one-sample t-test when
/// the first level is one deterministic run), Holm-adjusted over the table — and the
/// propagated fraction by Fisher's exact test. The crack-speed studies' level tests.
pub fn level_tests_frame(rows: &[&SpecimenRecord], axes: &[String], q: &str, reference: Option<f64>) -> PolarsResult<DataFrame> {
    use brittle_ensemble::aggregate::{welch_p, welch_p_vs_exact};
    let rs = sorted(rows);
    let value = |r: &SpecimenRecord| quantities(&r.result).into_iter().find(|x| x.0 == q).and_then(|x| x.1);
    let propagated = |r: &&SpecimenRecord| r.result.status == brittle_core::Status::Propagated;
    let mut points: Vec<usize> = rs.iter().map(|r| r.sweep_index).collect();
    points.dedup();
    struct Row { sweep: Vec<String>, level: f64, n0: usize, m0: Option<f64>, n: usize, m: Option<f64>, p: Option<f64>, prop: String, fisher: Option<f64> }
    let mut out: Vec<Row> = Vec::new();
    for k in points {
        let at: Vec<&&SpecimenRecord> = rs.iter().filter(|r| r.sweep_index == k).collect();
        let mut levels: Vec<f64> = at.iter().map(|r| r.level).collect();
        levels.dedup();
        let Some(&first) = reference.filter(|r| levels.contains(r)).as_ref().or(levels.first()) else { continue };
        let rest: Vec<f64> = levels.iter().copied().filter(|&l| l != first).collect();
        let base: Vec<&&SpecimenRecord> = at.iter().copied().filter(|r| r.level == first).collect();
        let b: Vec<f64> = base.iter().filter_map(|r| value(r)).collect();
        let bp = base.iter().filter(|r| propagated(r)).count() as u64;
        for &l in &rest {
            let these: Vec<&&SpecimenRecord> = at.iter().copied().filter(|r| r.level == l).collect();
            let a: Vec<f64> = these.iter().filter_map(|r| value(r)).collect();
            let p = match b.len() {
                0 => None,
                1 => welch_p_vs_exact(&a, b[0]),
                _ => welch_p(&a, &b),
            };
            let ap = these.iter().filter(|r| propagated(r)).count() as u64;
            let fisher = brittle_ensemble::stats::fisher_exact(ap, these.len() as u64 - ap, bp, base.len() as u64 - bp);
            let mean = |v: &[f64]| (!v.is_empty()).then(|| mean_sd(v).0);
            out.push(Row { sweep: these[0].sweep.clone(), level: l, n0: b.len(), m0: mean(&b), n: a.len(), m: mean(&a), p, prop: format!("{ap}/{} vs {bp}/{}", these.len(), base.len()), fisher });
        }
    }
    let holm = brittle_ensemble::stats::holm(&out.iter().map(|r| r.p).collect::<Vec<_>>());
    let mut cols = crate::tables::sweep_columns(axes, &out.iter().map(|r| &r.sweep).collect::<Vec<_>>());
    cols.push(Column::new("level".into(), out.iter().map(|r| r.level).collect::<Vec<f64>>()));
    cols.push(Column::new("quantity".into(), out.iter().map(|_| q.to_string()).collect::<Vec<_>>()));
    cols.push(Column::new("reference_n".into(), out.iter().map(|r| r.n0 as u64).collect::<Vec<u64>>()));
    cols.push(Column::new("reference_mean".into(), out.iter().map(|r| r.m0).collect::<Vec<Option<f64>>>()));
    cols.push(Column::new("n".into(), out.iter().map(|r| r.n as u64).collect::<Vec<u64>>()));
    cols.push(Column::new("mean".into(), out.iter().map(|r| r.m).collect::<Vec<Option<f64>>>()));
    cols.push(Column::new("difference".into(), out.iter().map(|r| r.m.zip(r.m0).map(|(a, b)| a - b)).collect::<Vec<Option<f64>>>()));
    cols.push(Column::new("welch_p".into(), out.iter().map(|r| r.p).collect::<Vec<Option<f64>>>()));
    cols.push(Column::new("welch_p_holm".into(), holm));
    cols.push(Column::new("propagated".into(), out.iter().map(|r| r.prop.clone()).collect::<Vec<_>>()));
    cols.push(Column::new("fisher_p".into(), out.iter().map(|r| r.fisher).collect::<Vec<Option<f64>>>()));
    DataFrame::new_infer_height(cols)
}
