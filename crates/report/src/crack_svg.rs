//! A picture of a crack: the lattice at the end of a run, displacements magnified so the
//! opening shows, broken bonds in red.

use brittle_core::result::FinalState;
use std::fmt::Write;

/// SVG text of `state`, `width_px` wide, with `title` on top.
pub fn crack_svg(state: &FinalState, title: &str, width_px: f64) -> String {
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
    let h_px = (y1 - y0) * s + 30.0;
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
    out.push_str("</svg>\n");
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
