//! A picture of a crack: the lattice at the end of a run, displacements magnified so the
//! opening shows, broken bonds in red, a scale bar in reference lengths, and marks for what
//! loads the specimen (a notch, supports, a hammer).

use brittle_core::result::FinalState;
use std::fmt::Write;

/// Something to point out on the picture, in reference coordinates (m).
#[derive(Clone, Debug, PartialEq)]
pub enum Mark {
    /// A triangle under (or over) a point, with a label: supports, loading points.
    Point { x_m: f64, y_m: f64, label: String, below: bool },
    /// A line, with a label: a notch.
    Segment { from_m: (f64, f64), to_m: (f64, f64), label: String },
}

/// A round scale-bar length near a fifth of `width_m`: 1, 2 or 5 × 10^k m.
fn scale_bar_m(width_m: f64) -> f64 {
    let target = width_m / 5.0;
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|k| k * p).find(|&v| v <= target).unwrap_or(p)
}

/// SVG text of `state`, `width_px` wide, with `title` on top and `marks` drawn over it.
pub fn crack_svg(state: &FinalState, title: &str, width_px: f64, marks: &[Mark]) -> String {
    let n = state.x_m.len();
    let umax = (0..n).map(|p| state.ux_m[p].hypot(state.uy_m[p])).fold(0.0, f64::max);
    // Magnify so the largest displacement reads as about one spacing (never shrink).
    let mag = if umax > 0.0 { (state.spacing_m / umax).max(1.0) } else { 1.0 };
    let px = |p: u32| state.x_m[p as usize] + mag * state.ux_m[p as usize];
    let py = |p: u32| state.y_m[p as usize] + mag * state.uy_m[p as usize];
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in 0..n as u32 {
        x0 = x0.min(px(p));
        x1 = x1.max(px(p));
        y0 = y0.min(py(p));
        y1 = y1.max(py(p));
    }
    let pad = 2.0 * state.spacing_m;
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let s = width_px / (x1 - x0);
    let h_px = (y1 - y0) * s + 30.0 + 40.0;
    let mut out = String::new();
    let _ = writeln!(out, r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width_px:.0}" height="{h_px:.0}" viewBox="0 0 {width_px:.0} {h_px:.0}">"#);
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        out,
        r#"<text x="8" y="20" font-family="sans-serif" font-size="14">{} (displacements ×{mag:.0})</text>"#,
        xml_escape(title)
    );
    let stroke = (0.12 * state.spacing_m * s).clamp(0.3, 2.0);
    let line = |out: &mut String, a: u32, b: u32| {
        let _ = write!(out, "M{:.1} {:.1}L{:.1} {:.1}", (px(a) - x0) * s, 30.0 + (y1 - py(a)) * s, (px(b) - x0) * s, 30.0 + (y1 - py(b)) * s);
    };
    let _ = write!(out, r##"<path fill="none" stroke="#888" stroke-width="{stroke:.2}" d=""##);
    for &[a, b] in &state.intact {
        line(&mut out, a, b);
    }
    let _ = writeln!(out, r#""/>"#);
    let _ = write!(out, r##"<path fill="none" stroke="#d00" stroke-width="{:.2}" d=""##, 2.0 * stroke);
    for &[a, b] in &state.broken {
        line(&mut out, a, b);
    }
    let _ = writeln!(out, r#""/>"#);
    let (sx, sy) = (|x: f64| (x - x0) * s, |y: f64| 30.0 + (y1 - y) * s);
    for m in marks {
        match m {
            Mark::Point { x_m, y_m, label, below } => {
                let (x, y) = (sx(*x_m), sy(*y_m));
                let d = if *below { 12.0 } else { -12.0 };
                let _ = writeln!(out, r##"<path d="M{x:.1} {y:.1}L{:.1} {:.1}L{:.1} {:.1}Z" fill="#1f77b4" fill-opacity="0.8"/>"##, x - 7.0, y + d, x + 7.0, y + d);
                let ty = if *below { y + d + 14.0 } else { y + d - 4.0 };
                // Keep the label inside the picture at its edges.
                let tx = x.clamp(60.0, width_px - 60.0);
                let _ = writeln!(out, r##"<text x="{tx:.1}" y="{ty:.1}" text-anchor="middle" font-family="sans-serif" font-size="12" fill="#1f77b4">{}</text>"##, xml_escape(label));
            }
            Mark::Segment { from_m, to_m, label } => {
                let (a, b, c, d) = (sx(from_m.0), sy(from_m.1), sx(to_m.0), sy(to_m.1));
                let _ = writeln!(out, r##"<path d="M{a:.1} {b:.1}L{c:.1} {d:.1}" stroke="#2ca02c" stroke-width="3" fill="none"/>"##);
                let _ = writeln!(out, r##"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="12" fill="#2ca02c">{}</text>"##, c + 8.0, 0.5 * (b + d), xml_escape(label));
            }
        }
    }
    // Scale bar in reference lengths (displacements are magnified, lengths are not).
    let bar = scale_bar_m(x1 - x0);
    let (bx, by) = (12.0, h_px - 16.0);
    let label = if bar >= 0.01 { format!("{:.0} mm", bar * 1e3) } else { format!("{:.1} mm", bar * 1e3) };
    let _ = writeln!(out, r##"<path d="M{bx:.1} {by:.1}h{:.1}" stroke="black" stroke-width="3"/>"##, bar * s);
    let _ = writeln!(out, r##"<text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="12">{label}</text>"##, bx + bar * s + 8.0, by + 4.0);
    out.push_str("</svg>\n");
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
