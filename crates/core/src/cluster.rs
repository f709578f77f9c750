//! The crack as a connected cluster of broken bonds, its front and its branches.
//!
//! A broken bond joins the crack when it borders a lattice cell (a face of the grid: a square of
//! the square grid, a hexagon of the honeycomb) that the pre-crack or a bond already in the crack
//! borders, whatever its distance from the crack line; for a scene without cells, when its
//! midpoint lies within a join distance of the midpoint of a pre-crack wall or a crack bond.
//! A broken bond that is not connected waits; it joins (with everything connected through it)
//! as soon as the crack reaches one of its cells. What never joins is off-crack damage: clamp
//! corners, supports, a bond snapped by a wave at the far edge.
//!
//! The cluster works in the crack's own frame: `along` is the coordinate in the direction the
//! crack runs (x on the strip, y on the hammer), `across` the signed distance from the crack
//! line. The front is the largest `along` reached by the cluster, recorded as a series of
//! advance events. Branching is measured, not hidden: crack bonds near a line across the
//! ligament are grouped by `across`; groups further apart than a gap are separate paths.

/// No cell on this side of a bond (a grid edge).
pub const NO_CELL: u32 = u32::MAX;

/// How a broken bond is found to be connected to the crack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Join {
    /// Through a shared lattice cell (the default for every grid with cells).
    Cells,
    /// Midpoints within this distance, m (for scenes without cells).
    Distance(f64),
}

/// One broken bond as the cluster sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Break {
    /// Time of the break, s.
    pub t_s: f64,
    /// Reference midpoint along the crack direction, m.
    pub along_m: f64,
    /// Reference midpoint across the crack line (signed), m.
    pub across_m: f64,
    /// The cells the bond borders ([`NO_CELL`] at a grid edge).
    pub cells: [u32; 2],
}

/// The crack cluster of one run.
#[derive(Clone, Debug)]
pub struct CrackCluster {
    join: Join,
    cell_in_crack: Vec<bool>,
    waiting: Vec<Vec<u32>>,
    seeds: Vec<(f64, f64)>,
    /// Every broken bond in break order.
    pub breaks: Vec<Break>,
    /// Per break: part of the crack.
    pub in_crack: Vec<bool>,
    /// Breaks that are part of the crack.
    pub members: u32,
    /// The front: largest `along` reached by the pre-crack tip or the cluster, m.
    pub front_m: f64,
    /// Times of front advances, s.
    pub t_s: Vec<f64>,
    /// Front after each advance, m.
    pub front_series_m: Vec<f64>,
}

impl CrackCluster {
    /// A cluster grown from the pre-crack: `seed_cells` are the cells the cut walls border
    /// (used with [`Join::Cells`]), `seed_points` their midpoints (along, across) (used with
    /// [`Join::Distance`]); `cells` is the number of cells of the grid; the front starts at
    /// `front0_m`, the first intact wall.
    pub fn new(join: Join, cells: usize, seed_cells: &[u32], seed_points: &[(f64, f64)], front0_m: f64) -> Self {
        let mut cell_in_crack = vec![false; cells];
        for &c in seed_cells {
            if c != NO_CELL {
                cell_in_crack[c as usize] = true;
            }
        }
        CrackCluster {
            join,
            cell_in_crack,
            waiting: vec![Vec::new(); cells],
            seeds: seed_points.to_vec(),
            breaks: Vec::new(),
            in_crack: Vec::new(),
            members: 0,
            front_m: front0_m,
            t_s: Vec::new(),
            front_series_m: Vec::new(),
        }
    }

    /// Record a broken bond; returns true when the front advanced.
    pub fn record(&mut self, b: Break) -> bool {
        let idx = self.breaks.len() as u32;
        self.breaks.push(b);
        self.in_crack.push(false);
        let before = self.front_m;
        if self.touches_crack(&b) {
            self.absorb(idx);
        } else if self.join == Join::Cells {
            for &c in &b.cells {
                if c != NO_CELL {
                    self.waiting[c as usize].push(idx);
                }
            }
        }
        if self.front_m > before {
            self.t_s.push(b.t_s);
            self.front_series_m.push(self.front_m);
            true
        } else {
            false
        }
    }

    fn touches_crack(&self, b: &Break) -> bool {
        match self.join {
            Join::Cells => b.cells.iter().any(|&c| c != NO_CELL && self.cell_in_crack[c as usize]),
            Join::Distance(d) => {
                let near = |a: f64, c: f64| (a - b.along_m).hypot(c - b.across_m) <= d;
                self.seeds.iter().any(|&(a, c)| near(a, c))
                    || self.breaks.iter().zip(&self.in_crack).any(|(o, &m)| m && near(o.along_m, o.across_m))
            }
        }
    }

    /// Join break `first` and everything connected to the crack through it.
    fn absorb(&mut self, first: u32) {
        let mut stack = vec![first];
        while let Some(k) = stack.pop() {
            let ku = k as usize;
            if self.in_crack[ku] {
                continue;
            }
            self.in_crack[ku] = true;
            self.members += 1;
            let b = self.breaks[ku];
            self.front_m = self.front_m.max(b.along_m);
            match self.join {
                Join::Cells => {
                    for &c in &b.cells {
                        if c != NO_CELL && !self.cell_in_crack[c as usize] {
                            self.cell_in_crack[c as usize] = true;
                            stack.append(&mut self.waiting[c as usize]);
                        }
                    }
                }
                Join::Distance(d) => {
                    for (o, other) in self.breaks.iter().enumerate() {
                        if !self.in_crack[o] && (other.along_m - b.along_m).hypot(other.across_m - b.across_m) <= d {
                            stack.push(o as u32);
                        }
                    }
                }
            }
        }
    }

    /// Broken bonds not connected to the crack.
    pub fn off_crack(&self) -> u32 {
        self.breaks.len() as u32 - self.members
    }

    /// Largest |across| of the crack bonds, m (0 before any joined).
    pub fn across_extent_m(&self) -> f64 {
        self.crack_breaks().map(|b| b.across_m.abs()).fold(0.0, f64::max)
    }

    /// Crack bonds that do not cross the crack line (their midpoint lies off it by more than
    /// `tol_m`): branches, side cracks, a crack path that left the line.
    pub fn off_line(&self, tol_m: f64) -> u32 {
        self.crack_breaks().filter(|b| b.across_m.abs() > tol_m).count() as u32
    }

    /// The breaks that are part of the crack, in break order.
    pub fn crack_breaks(&self) -> impl Iterator<Item = &Break> {
        self.breaks.iter().zip(&self.in_crack).filter(|(_, &m)| m).map(|(b, _)| b)
    }

    /// Separate crack paths crossing the line `along = line_m`: the crack bonds within
    /// `half_window_m` of the line, grouped by `across`, a new group wherever two neighbours are
    /// more than `gap_m` apart.
    pub fn paths_at(&self, line_m: f64, half_window_m: f64, gap_m: f64) -> u32 {
        let mut across: Vec<f64> = self.crack_breaks().filter(|b| (b.along_m - line_m).abs() <= half_window_m).map(|b| b.across_m).collect();
        if across.is_empty() {
            return 0;
        }
        across.sort_by(f64::total_cmp);
        1 + across.windows(2).filter(|w| w[1] - w[0] > gap_m).count() as u32
    }

    /// The most separate paths over lines from `from_m` to the front, one every `step_m`.
    pub fn max_paths(&self, from_m: f64, step_m: f64, half_window_m: f64, gap_m: f64) -> u32 {
        let mut best = 0;
        let mut line = from_m;
        while line <= self.front_m {
            best = best.max(self.paths_at(line, half_window_m, gap_m));
            line += step_m;
        }
        best
    }
}

/// Where a crack starts and which way it runs: `along` is the unit vector of the direction it
/// is expected to run from `origin_m`, `across` the unit normal that counts as positive. The
/// strip's crack runs along x from its crack line, the hammer's along y from the notch line;
/// axis-aligned frames give the coordinates exactly (a product with 0 or 1 rounds nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrackFrame {
    /// A point of the crack line, m.
    pub origin_m: (f64, f64),
    /// Unit vector of the running direction.
    pub along: (f64, f64),
    /// Unit normal counted positive.
    pub across: (f64, f64),
}

impl CrackFrame {
    /// A crack running in +x along the line y = `y_m`, positive across towards +y.
    pub fn along_x(y_m: f64) -> Self {
        CrackFrame { origin_m: (0.0, y_m), along: (1.0, 0.0), across: (0.0, 1.0) }
    }

    /// A crack running in +y along the line x = `x_m`, positive across towards +x.
    pub fn along_y(x_m: f64) -> Self {
        CrackFrame { origin_m: (x_m, 0.0), along: (0.0, 1.0), across: (1.0, 0.0) }
    }

    /// (along, across) of the point (x, y), m.
    pub fn coords(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let (dx, dy) = (x - self.origin_m.0, y - self.origin_m.1);
        (dx * self.along.0 + dy * self.along.1, dx * self.across.0 + dy * self.across.1)
    }

    /// Lattice bond `b`, broken at `t_s`, as a cluster sees it.
    pub fn break_of(&self, lat: &crate::lattice::Lattice, t_s: f64, b: usize) -> Break {
        let (along_m, across_m) = self.coords(lat.bond_midpoint(b));
        Break { t_s, along_m, across_m, cells: lat.bond_cells[b] }
    }

    /// A cluster grown from the cut walls bordering `seed_cells` with midpoints
    /// `seed_midpoints` (x, y), its front starting at `front0_m` (along).
    pub fn cluster(&self, join: Join, cells: usize, seed_cells: &[u32], seed_midpoints: &[(f64, f64)], front0_m: f64) -> CrackCluster {
        let seeds: Vec<(f64, f64)> = seed_midpoints.iter().map(|&p| self.coords(p)).collect();
        CrackCluster::new(join, cells, seed_cells, &seeds, front0_m)
    }
}

/// Decides when a crack has stopped: no front advance for a window that grows with the
/// crack's own pace, `max(base, pace_factor × the longest gap between advances so far)`, so a
/// slow crack whose next wall breaks after a long wait is never cut short by a fixed window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrestWatch {
    /// The shortest window, s.
    pub base_s: f64,
    /// The window is at least this many times the longest gap seen.
    pub pace_factor: f64,
    /// Time of the last front advance, s.
    pub last_advance_s: f64,
    /// Longest gap between consecutive front advances, s.
    pub longest_gap_s: f64,
}

impl ArrestWatch {
    /// A watch started at t = 0.
    pub fn new(base_s: f64, pace_factor: f64) -> Self {
        ArrestWatch { base_s, pace_factor, last_advance_s: 0.0, longest_gap_s: 0.0 }
    }

    /// The front advanced at `t_s`.
    pub fn advanced(&mut self, t_s: f64) {
        self.longest_gap_s = self.longest_gap_s.max(t_s - self.last_advance_s);
        self.last_advance_s = t_s;
    }

    /// The window in force now, s.
    pub fn window_s(&self) -> f64 {
        self.base_s.max(self.pace_factor * self.longest_gap_s)
    }

    /// True when the front has not advanced for longer than `base_s` or the pace window.
    pub fn still_for(&self, t_s: f64, base_s: f64) -> bool {
        t_s - self.last_advance_s > base_s.max(self.pace_factor * self.longest_gap_s)
    }

    /// True when the front has not advanced for longer than the window.
    pub fn arrested(&self, t_s: f64) -> bool {
        t_s - self.last_advance_s > self.window_s()
    }
}
