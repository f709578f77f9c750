//! Crack measurement: the tip history from broken bonds, and the steady-state velocity.
//!
//! The tip is the largest x among reference midpoints of broken bonds within a band around the
//! crack line; bonds broken outside the band are off-crack damage, bonds broken inside the band
//! that do not cross the crack line are branching, and both are counted, never hidden.

/// Tracks the crack tip as bonds break.
#[derive(Clone, Debug, Default)]
pub struct TipTracker {
    /// y of the crack line, m.
    pub crack_y_m: f64,
    /// Half-width of the band, m.
    pub band_m: f64,
    /// Current tip x, m.
    pub tip_x_m: f64,
    /// Times of tip advances, s.
    pub t_s: Vec<f64>,
    /// Tip x after each advance, m.
    pub x_m: Vec<f64>,
    /// Broken bonds in the band that cross the crack line.
    pub on_line: u32,
    /// Broken bonds in the band that do not cross the crack line (branching, side cracks).
    pub off_line: u32,
    /// Broken bonds outside the band.
    pub off_crack: u32,
    /// Time of the last break, s.
    pub last_break_s: f64,
    /// A break farther than this ahead of the tip is damage, not the crack (∞: no limit), m.
    pub max_jump_m: f64,
}

impl TipTracker {
    /// A tracker whose tip starts at `tip0_x_m`.
    pub fn new(crack_y_m: f64, band_m: f64, tip0_x_m: f64) -> Self {
        TipTracker { crack_y_m, band_m, tip_x_m: tip0_x_m, max_jump_m: f64::INFINITY, ..Default::default() }
    }

    /// Record a bond between reference points (xi, yi) and (xj, yj) broken at `t_s`.
    pub fn record(&mut self, t_s: f64, xi: f64, yi: f64, xj: f64, yj: f64) {
        self.last_break_s = t_s;
        let xm = 0.5 * (xi + xj);
        let ym = 0.5 * (yi + yj);
        if (ym - self.crack_y_m).abs() > self.band_m || xm > self.tip_x_m + self.max_jump_m {
            self.off_crack += 1;
            return;
        }
        if (yi - self.crack_y_m) * (yj - self.crack_y_m) < 0.0 {
            self.on_line += 1;
        } else {
            self.off_line += 1;
        }
        if xm > self.tip_x_m {
            self.tip_x_m = xm;
            self.t_s.push(t_s);
            self.x_m.push(xm);
        }
    }
}

/// Least-squares line through tip events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityFit {
    /// Slope, m/s.
    pub v_m_s: f64,
    /// Coefficient of determination R².
    pub r2: f64,
    /// Events used.
    pub points: usize,
}

/// Least-squares slope of x against t over the events whose x lies in [x_lo, x_hi].
/// Needs at least three events.
pub fn fit_velocity(t: &[f64], x: &[f64], x_lo: f64, x_hi: f64) -> Option<VelocityFit> {
    let pts: Vec<(f64, f64)> = t.iter().zip(x).filter(|(_, &x)| x >= x_lo && x <= x_hi).map(|(&t, &x)| (t, x)).collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let mx = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let stx: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - mx)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.1 - mx).powi(2)).sum();
    if !(stt > 0.0) {
        return None;
    }
    let v = stx / stt;
    let r2 = if sxx > 0.0 { stx * stx / (stt * sxx) } else { 1.0 };
    Some(VelocityFit { v_m_s: v, r2, points: pts.len() })
}
