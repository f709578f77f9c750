//! What the strip measures while it runs and when it stops: the crack cluster and its front,
//! the straight-band tip beside it for comparison, and the arrest watch; at the end, the
//! status, the velocity fits and the branch counts.
//!
//! Kept apart from the time loop so the stop rules and the status logic are one small piece of
//! code that can be tested on synthetic break sequences.

use crate::cluster::{ArrestWatch, CrackCluster, CrackFrame, Join};
use crate::crack::{fit_velocity, TipTracker, VelocityFit};
use crate::dynamics::Control;
use crate::lattice::{Lattice, LatticeKind};
use crate::result::Status;
use crate::release::{ReleaseSampler, SAMPLE_CELLS};
use crate::scene::Scene;

/// The arrest window's base is at least this many transits of the height 2h at c2.
pub const ARREST_TRANSITS: f64 = 2.0;
/// ... and at least this many slowest relaxation times of the damped lattice: a creeping crack
/// breaks its next bond while the lattice relaxes; after a few relaxation times nothing moves.
pub const ARREST_RELAXATIONS: f64 = 3.0;
/// The window is at least this many times the longest gap between front advances so far.
pub const ARREST_PACE_FACTOR: f64 = 3.0;
/// Crack bonds further apart across the line than this many row pitches are separate paths.
pub const BRANCH_GAP_ROWS: f64 = 2.0;

/// The pitch of cells along the crack line: l0 on the square grid, √3·L on the honeycomb, m.
pub fn cell_pitch_m(lat: &Lattice) -> f64 {
    match lat.kind {
        LatticeKind::Square | LatticeKind::Triangular => lat.spacing_m,
        LatticeKind::Honeycomb | LatticeKind::Voronoi => 3f64.sqrt() * lat.spacing_m,
        // A network's beams: its median length.
        LatticeKind::File => lat.spacing_m,
    }
}

/// The strip's arrest window: the longer of [`ARREST_TRANSITS`] transits of the height at c2
/// and [`ARREST_RELAXATIONS`] times the slowest relaxation time (when it is finite), s.
pub fn relaxed_arrest_window_s(height_m: f64, c2_m_s: f64, relaxation_s: f64) -> f64 {
    let transit = ARREST_TRANSITS * height_m / c2_m_s;
    let relax = if relaxation_s.is_finite() { ARREST_RELAXATIONS * relaxation_s } else { 0.0 };
    transit.max(relax)
}

/// The strip's measurement in progress.
pub struct StripMeasure {
    /// The crack runs along x from the crack line.
    pub frame: CrackFrame,
    /// The crack cluster.
    pub cluster: CrackCluster,
    /// The straight-band tip (±`band_rows` rows), for comparison.
    pub band: TipTracker,
    /// Decides arrest.
    pub watch: ArrestWatch,
    /// Start of the velocity window, m.
    pub x_lo: f64,
    /// End of the velocity window, m.
    pub x_hi: f64,
    x_stop: f64,
    arrested: bool,
    /// The ledger along the front (the running G(v) and G over the window), with the log.
    pub release: Option<ReleaseSampler>,
}

/// What the strip measured, at the end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StripOutcome {
    /// How the run ended.
    pub status: Status,
    /// The front's velocity fit over the window.
    pub fit: Option<VelocityFit>,
    /// The band tip's fit over the same window, when it crossed it.
    pub band_fit: Option<VelocityFit>,
    /// Paths crossing the end of the window.
    pub branches: u32,
    /// Most paths across any line the front passed.
    pub max_branches: u32,
}

impl StripMeasure {
    /// Set up from the scene's stop rules; `relaxation_s` is the slowest relaxation time.
    pub fn new(scene: &Scene, lat: &Lattice, c2_m_s: f64, relaxation_s: f64) -> Self {
        let st = scene.stop;
        let x_end = lat.x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let lig = x_end - lat.tip0_x_m;
        let join = match st.join_distance_m {
            Some(d) => Join::Distance(d),
            None => Join::Cells,
        };
        let frame = CrackFrame::along_x(lat.crack_y_m);
        let cluster = frame.cluster(join, lat.cells, &lat.precrack_cells, &lat.precrack_midpoints, lat.tip0_x_m);
        let mut band = TipTracker::new(lat.crack_y_m, st.band_rows * lat.row_pitch_m, lat.tip0_x_m);
        band.max_jump_m = st.band_rows * lat.row_pitch_m;
        let (x_lo, x_hi) = (lat.tip0_x_m + st.window_from * lig, lat.tip0_x_m + st.window_to * lig);
        let release = scene.log_breaks.then(|| ReleaseSampler::new(lat.tip0_x_m, SAMPLE_CELLS * cell_pitch_m(lat), Some((x_lo, x_hi))));
        let base = st.arrest_window_s.unwrap_or(relaxed_arrest_window_s(lat.height_m, c2_m_s, relaxation_s));
        StripMeasure {
            frame,
            cluster,
            band,
            watch: ArrestWatch::new(base, ARREST_PACE_FACTOR),
            x_lo,
            x_hi,
            x_stop: lat.tip0_x_m + st.stop_at * lig,
            arrested: false,
            release,
        }
    }

    /// Record bond `b` of `lat` broken at `t_s`.
    pub fn record(&mut self, lat: &Lattice, t_s: f64, b: usize) {
        let (xm, ym) = lat.bond_midpoint(b);
        if self.cluster.record(self.frame.break_of(lat, t_s, b)) {
            self.watch.advanced(t_s);
        }
        self.band.record(t_s, xm, ym);
    }

    /// After a step at `t_s` whose ledger is `l`: sample the energy released along the front.
    pub fn watch_energy(&mut self, t_s: f64, l: &crate::ledger::Ledger) {
        let front = self.cluster.front_m;
        if let Some(r) = self.release.as_mut() {
            r.observe(t_s, front, crate::release::released_j(l));
        }
    }

    /// After a step at `t_s`: stop once the front passed the stop line or the crack arrested.
    pub fn control(&mut self, t_s: f64) -> Control {
        if self.cluster.front_m >= self.x_stop {
            return Control::Stop;
        }
        if self.watch.arrested(t_s) {
            self.arrested = true;
            return Control::Stop;
        }
        Control::Continue
    }

    /// The status and fits on `lat`. `unstable`: the time loop stopped on a bad state.
    pub fn finish(&self, lat: &Lattice, unstable: bool) -> StripOutcome {
        let c = &self.cluster;
        let status = if unstable {
            Status::Unstable
        } else if c.front_m >= self.x_hi {
            Status::Propagated
        } else if self.arrested {
            Status::Arrested
        } else {
            Status::Timeout
        };
        let fit = fit_velocity(&c.t_s, &c.front_series_m, self.x_lo, self.x_hi);
        let band_fit = (self.band.tip_x_m >= self.x_hi).then(|| fit_velocity(&self.band.t_s, &self.band.x_m, self.x_lo, self.x_hi)).flatten();
        let pitch = cell_pitch_m(lat);
        let gap = BRANCH_GAP_ROWS * lat.row_pitch_m;
        StripOutcome {
            status,
            fit,
            band_fit,
            branches: if c.front_m >= self.x_hi { c.paths_at(self.x_hi, 0.5 * pitch, gap) } else { 0 },
            max_branches: c.max_paths(lat.tip0_x_m, pitch, 0.5 * pitch, gap),
        }
    }
}
