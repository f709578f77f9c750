//! The straight-band tip (the first version's crack measurement, kept beside the cluster's
//! front of [`crate::cluster`] for comparison), and the least-squares velocity fit both use.
//!
//! The band tip is the largest x among reference midpoints of broken bonds within a band around the
//! crack line and connected to it: a break more than `max_jump_m` ahead of the tip (a bond
//! snapped by a wave at the far edge, crushing under a load) is damage ahead of the crack, and
//! joins the crack only when the tip reaches it. The cluster does the counting of off-crack and
//! branch damage; the band tip only gives its position, to set beside the cluster's front.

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
    /// A break farther than this ahead of the tip is damage, not (yet) the crack, m.
    pub max_jump_m: f64,
    /// Reference x of in-band breaks ahead of the tip that the crack has not reached.
    pub ahead: Vec<f64>,
}

impl TipTracker {
    /// A tracker whose tip starts at `tip0_x_m`.
    pub fn new(crack_y_m: f64, band_m: f64, tip0_x_m: f64) -> Self {
        TipTracker { crack_y_m, band_m, tip_x_m: tip0_x_m, max_jump_m: f64::INFINITY, ..Default::default() }
    }

    /// Record a bond whose reference midpoint is (xm, ym), broken at `t_s`.
    pub fn record(&mut self, t_s: f64, xm: f64, ym: f64) {
        if (ym - self.crack_y_m).abs() > self.band_m || xm <= self.tip_x_m {
            return;
        }
        if xm > self.tip_x_m + self.max_jump_m {
            // Damage ahead of the crack: it joins the crack if the tip reaches it.
            self.ahead.push(xm);
            return;
        }
        self.tip_x_m = xm;
        // Absorb breaks ahead that the tip now reaches, nearest first.
        self.ahead.sort_by(f64::total_cmp);
        let mut k = 0;
        while k < self.ahead.len() {
            let x = self.ahead[k];
            if x <= self.tip_x_m {
                k += 1;
            } else if x <= self.tip_x_m + self.max_jump_m {
                self.tip_x_m = x;
                k += 1;
            } else {
                break;
            }
        }
        self.ahead.drain(..k);
        self.t_s.push(t_s);
        self.x_m.push(self.tip_x_m);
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

/// Crack bonds behind the notch tip by more than this many spacings are left out of the angle
/// fit (damage along the notch flanks is not the crack's path).
pub const FIT_BEHIND_TIP_SPACINGS: f64 = 1.0;
/// Fewest crack bonds for an angle.
pub const MIN_FIT_BONDS: usize = 5;
/// One crack's path from its notch tip.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrackPath {
    /// First break joined to this crack, s.
    pub initiation_s: Option<f64>,
    /// Bonds in the crack cluster.
    pub bonds: u32,
    /// Farthest crack bond from the notch tip, m.
    pub length_m: f64,
    /// Angle of the least-squares line through the tip and the crack bonds, from the notch
    /// direction, degrees, positive away from the centre line (the experiment: about +70).
    pub angle_deg: Option<f64>,
    /// Root-mean-square distance of the fitted bonds from that line, m.
    pub fit_rms_m: Option<f64>,
    /// Bonds in the fit.
    pub fit_bonds: u32,
    /// The same fit over the crack bonds on the outer side only (across > half a spacing,
    /// away from the struck part), degrees: the kinked branch alone where the struck part
    /// also shears out along the notch line and joins the cluster (the honeycomb).
    pub outer_angle_deg: Option<f64>,
    /// Bonds in the outer fit.
    pub outer_fit_bonds: u32,
}

/// The path of the crack `c` whose front started at `tip` (along its frame), on a lattice of
/// spacing `spacing_m`: its length, initiation and the angle fits through the tip.
pub fn crack_path(c: &crate::cluster::CrackCluster, tip: f64, spacing_m: f64) -> CrackPath {
    let behind = FIT_BEHIND_TIP_SPACINGS * spacing_m;
    let pts: Vec<(f64, f64)> = c.crack_breaks().map(|b| (b.along_m - tip, b.across_m)).filter(|&(a, _)| a >= -behind).collect();
    let fit = (pts.len() >= MIN_FIT_BONDS).then(|| line_through_origin(&pts));
    let outer: Vec<(f64, f64)> = pts.iter().copied().filter(|&(_, c)| c > 0.5 * spacing_m).collect();
    let outer_fit = (outer.len() >= MIN_FIT_BONDS).then(|| line_through_origin(&outer));
    CrackPath {
        initiation_s: c.crack_breaks().map(|b| b.t_s).next(),
        bonds: c.members,
        length_m: c.crack_breaks().map(|b| (b.along_m - tip).hypot(b.across_m)).fold(0.0, f64::max),
        angle_deg: fit.map(|f| f.0),
        fit_rms_m: fit.map(|f| f.1),
        fit_bonds: if fit.is_some() { pts.len() as u32 } else { 0 },
        outer_angle_deg: outer_fit.map(|f| f.0),
        outer_fit_bonds: if outer_fit.is_some() { outer.len() as u32 } else { 0 },
    }
}

/// The total-least-squares line through the origin of `pts`: its angle from +x in degrees,
/// pointing where the points lie on average, and the rms perpendicular distance, m.
pub fn line_through_origin(pts: &[(f64, f64)]) -> (f64, f64) {
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in pts {
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    // The principal axis of the second moments about the origin.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (c, s) = (theta.cos(), theta.sin());
    let mean_proj: f64 = pts.iter().map(|&(x, y)| x * c + y * s).sum();
    let theta = if mean_proj < 0.0 { theta + std::f64::consts::PI } else { theta };
    let theta = (theta + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    let rms = (pts.iter().map(|&(x, y)| (y * c - x * s).powi(2)).sum::<f64>() / pts.len() as f64).sqrt();
    (theta.to_degrees(), rms)
}

