//! The crack cluster, its front, branches and the arrest watch: synthetic break sequences with
//! known answers, the wall-to-cell adjacency of real grids, and full strip runs (the regression
//! of issue 8 and a slow crack).

mod common;
use brittle_core::cluster::{ArrestWatch, Break, CrackCluster, Join, NO_CELL};
use brittle_core::*;
use common::*;

fn brk(t_us: f64, along: f64, across: f64, cells: [u32; 2]) -> Break {
    Break { t_s: t_us * 1e-6, along_m: along, across_m: across, cells }
}

#[test]
fn cluster_follows_a_straight_crack_cell_by_cell() {
    // Cells 0..10 in a row; bond k separates cells k−1 and k; the pre-crack borders cell 0.
    let mut c = CrackCluster::new(Join::Cells, 10, &[0], &[], 0.0);
    for k in 1..10u32 {
        assert!(c.record(brk(k as f64, k as f64, 0.0, [k - 1, k])), "bond {k} advances the front");
    }
    assert_eq!(c.members, 9);
    assert_eq!(c.off_crack(), 0);
    assert_eq!(c.front_m, 9.0);
    assert_eq!(c.front_series_m, (1..10).map(|k| k as f64).collect::<Vec<_>>());
    assert_eq!(c.paths_at(5.0, 0.5, 2.0), 1);
    assert_eq!(c.max_paths(0.0, 1.0, 0.5, 2.0), 1);
}

#[test]
fn cluster_keeps_two_branches_that_leave_any_band() {
    // A stem of 3 cells, then two branches climbing ±1 per step: by along = 9 they are 12 apart
    // across, far outside a ±3-row band, and still part of the crack. Cells: stem 0..3, upper
    // branch 100.., lower branch 200...
    let mut c = CrackCluster::new(Join::Cells, 300, &[0], &[], 0.0);
    for k in 1..3u32 {
        c.record(brk(k as f64, k as f64, 0.0, [k - 1, k]));
    }
    let (mut up, mut down) = (2u32, 2u32);
    for s in 0..7u32 {
        let (nu, nd) = (100 + s, 200 + s);
        let a = 3.0 + s as f64;
        c.record(brk(3.0 + s as f64, a, (s + 1) as f64, [up, nu]));
        c.record(brk(3.0 + s as f64, a, -((s + 1) as f64), [down, nd]));
        up = nu;
        down = nd;
    }
    assert_eq!(c.members, 2 + 14);
    assert_eq!(c.front_m, 9.0);
    assert_eq!(c.across_extent_m(), 7.0);
    assert_eq!(c.paths_at(9.0, 0.5, 2.0), 2, "two paths cross the line at the front");
    assert_eq!(c.paths_at(3.0, 0.5, 2.0), 1, "one path where the branches are still together");
    assert_eq!(c.max_paths(0.0, 1.0, 0.5, 2.0), 2);
}

#[test]
fn far_unconnected_break_is_off_crack_until_the_crack_reaches_it() {
    let mut c = CrackCluster::new(Join::Cells, 20, &[0], &[], 0.0);
    c.record(brk(1.0, 1.0, 0.0, [0, 1]));
    // A wave snaps a bond between cells 15 and 16 at the far edge: not the crack.
    assert!(!c.record(brk(2.0, 15.5, 0.0, [15, 16])));
    assert_eq!((c.members, c.off_crack(), c.front_m), (1, 1, 1.0));
    // An edge bond of a clamp corner (one cell only), never reached.
    c.record(brk(2.5, 19.0, 9.0, [19, NO_CELL]));
    assert_eq!(c.off_crack(), 2);
    for k in 2..=15u32 {
        c.record(brk(2.0 + k as f64, k as f64, 0.0, [k - 1, k]));
    }
    // Reaching cell 15 pulls the waiting break in, and the front jumps to it.
    assert_eq!(c.front_m, 15.5);
    assert_eq!((c.members, c.off_crack()), (16, 1));
}

#[test]
fn distance_rule_joins_within_its_radius_only() {
    let seeds = [(0.0, 0.0)];
    let mut c = CrackCluster::new(Join::Distance(1.5), 0, &[], &seeds, 0.0);
    c.record(brk(1.0, 1.0, 0.0, [NO_CELL; 2]));
    c.record(brk(2.0, 4.0, 0.0, [NO_CELL; 2])); // 3 from the crack: waits
    assert_eq!((c.members, c.front_m), (1, 1.0));
    c.record(brk(3.0, 2.5, 0.0, [NO_CELL; 2])); // bridges both
    assert_eq!((c.members, c.front_m), (3, 4.0));
}

#[test]
fn arrest_window_grows_with_a_slow_cracks_pace() {
    // Base 100 µs. A slow crack advances every 300 µs: the window becomes 3 × 300 = 900 µs,
    // so a wait of 500 µs for its next wall is not an arrest.
    let mut w = ArrestWatch::new(100e-6, 3.0);
    for k in 1..=5 {
        w.advanced(k as f64 * 300e-6);
    }
    assert!((w.window_s() - 900e-6).abs() < 1e-15);
    assert!(!w.arrested(1500e-6 + 500e-6));
    assert!(w.arrested(1500e-6 + 901e-6));
    // A fast crack (one wall per µs) that stops is arrested one base window after its last
    // advance.
    let mut f = ArrestWatch::new(100e-6, 3.0);
    for k in 1..=50 {
        f.advanced(k as f64 * 1e-6);
    }
    assert!(!f.arrested(50e-6 + 99e-6));
    assert!(f.arrested(50e-6 + 101e-6));
}

#[test]
fn every_interior_wall_borders_two_cells_and_an_edge_wall_one() {
    // Square grid nx × (rows+1): interior walls border 2 cells, the 2·(nx−1) + 2·rows edge walls
    // one. Honeycomb: every wall of the mesh belongs to one or two hexagons.
    let g = square_grid(12, 0.305, 0.23, 2, true).unwrap();
    let wc = g.wall_cells();
    let rows = g.len() / 12 - 1;
    let one = wc.iter().filter(|c| c[1] == NO_CELL && c[0] != NO_CELL).count();
    let two = wc.iter().filter(|c| c[1] != NO_CELL).count();
    assert_eq!(one, 2 * 11 + 2 * rows);
    assert_eq!(one + two, g.walls.len());
    let h = honeycomb_grid(10, 0.305, 0.23, 3, 0.1).unwrap();
    let hc = h.wall_cells();
    assert!(hc.iter().all(|c| c[0] != NO_CELL));
    // 6 walls per cell, shared walls counted twice.
    let sides: usize = hc.iter().map(|c| 1 + (c[1] != NO_CELL) as usize).sum();
    assert_eq!(sides, 6 * h.cells());
}

#[test]
fn issue_8_regular_honeycomb_3_cells_branches_and_is_not_arrested() {
    // Cause: the first measurement took the tip as the farthest break inside a ±3-row band. On
    // the regular honeycomb the crack branches symmetrically after 2–3 cells and runs to the
    // far edge outside that band, so the tip froze and the run was called arrested. The
    // cluster's front follows both branches to the stop line.
    let sc = small_strip(LatticeKind::Honeycomb, 46, 3, 0.1, 3e5);
    let r = run_strip(&sc).unwrap();
    let lat = strip::build_lattice(&sc, &sc.grid).unwrap();
    let x_end = lat.x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let x_stop = lat.tip0_x_m + 0.75 * (x_end - lat.tip0_x_m);
    let front = r.tip_x_m.last().copied().unwrap();
    assert_eq!(r.status, Status::Propagated, "{:?}", r.diagnostic);
    assert!(front >= x_stop, "front {front} m short of the stop line {x_stop} m");
    assert!(r.branched && r.branches >= 2, "branches {} (max {})", r.branches, r.max_branches);
    // The branches leave the old band (±3 rows of 1.5 L) and the band tip does not cross the
    // velocity window: the old measurement would still say arrested.
    assert!(r.crack_y_extent_m > 3.0 * lat.row_pitch_m, "extent {} m", r.crack_y_extent_m);
    assert!(r.band_v_over_c2.is_none());
    // Recorded: 0.6084 (results/regular-honeycomb, 3 cells). 2 % is below the 3 % that Δt =
    // 0.1 Δt_crit leaves on this branched crack (accuracy-cost), so a change of the dynamics or
    // of the front's measurement shows, while a change of the last bits does not.
    let v = r.v_over_c2.unwrap();
    assert!((v / 0.608362284408643 - 1.0).abs() < 0.02, "v/c2 {v}, recorded 0.6084");
    assert_eq!(r.off_crack_broken, 0);
}

#[test]
fn distance_rule_between_1_8_and_3_wall_lengths_gives_the_cells_fronts() {
    // Consecutive cut walls of a straight honeycomb crack are √3·L ≈ 1.73 L apart: a join
    // distance of 1.5 L loses the crack at its first wall; from 1.8 L to 3 L the fronts agree
    // with the cell rule.
    let base = small_strip(LatticeKind::Honeycomb, 46, 5, 0.1, 3e5);
    let l = base.grid.spacing_m;
    let cells = run_strip(&base).unwrap();
    for d in [1.8, 2.4, 3.0] {
        let mut sc = base.clone();
        sc.stop.join_distance_m = Some(d * l);
        let r = run_strip(&sc).unwrap();
        assert_eq!(r.tip_x_m, cells.tip_x_m, "join distance {d} L");
        assert_eq!(r.status, cells.status);
    }
    let mut sc = base.clone();
    sc.stop.join_distance_m = Some(1.5 * l);
    let r = run_strip(&sc).unwrap();
    assert!(r.tip_x_m.len() <= 1 && r.status == Status::Arrested, "{:?} {:?}", r.status, r.tip_x_m);
}

#[test]
fn slow_crack_with_physical_rotational_inertia_propagates() {
    // Physical α (L²/12), 10 cells, 3e5 1/s: the next wall breaks only after ~255 µs and then
    // one every 135–200 µs, longer than two transits of the height (146 µs). The arrest window
    // (three relaxation times of the damped lattice, then three times the crack's longest gap)
    // lets it run: one straight crack at v/c2 ≈ 0.014.
    let mut sc = small_strip(LatticeKind::Honeycomb, 46, 10, 0.1, 3e5);
    sc.alpha = Alpha::Physical;
    let r = run_strip(&sc).unwrap();
    assert_eq!(r.status, Status::Propagated, "{:?}", r.diagnostic);
    let v = r.v_over_c2.unwrap();
    // Recorded: 0.013886 (results/honeycomb-conventions, physical α, 3e5 1/s, 10 cells).
    assert!((v / 0.013885660223415907 - 1.0).abs() < 0.02, "v/c2 {v}, recorded 0.01389");
    assert!(!r.branched);
    let gaps: Vec<f64> = r.tip_t_s.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(gaps.iter().cloned().fold(0.0, f64::max) > 2.0 * 0.23 / r.c2_m_s, "some wait exceeds the old window");
}

#[test]
fn velocity_fit_recovers_a_line_inside_its_window_only() {
    use brittle_core::crack::fit_velocity;
    // x = 0.01 + 300·t at t = k µs, plus points outside [0.011, 0.0125] that must not count.
    let t: Vec<f64> = (0..10).map(|k| k as f64 * 1e-6).collect();
    let mut x: Vec<f64> = t.iter().map(|t| 0.01 + 300.0 * t).collect();
    x[0] = 0.5; // far outside the window: ignored
    let f = fit_velocity(&t, &x, 0.011, 0.0125).unwrap();
    assert_eq!(f.points, 5, "x = 0.0103 … 0.0127: the events at 0.0112 … 0.0124");
    assert!((f.v_m_s - 300.0).abs() < 1e-9 && (f.r2 - 1.0).abs() < 1e-12, "{f:?}");
    // Two events in the window are not a fit.
    assert!(fit_velocity(&t, &x, 0.0111, 0.0117).is_none());
    // Scatter lowers R² as the residuals say: alternate ±e on a line of slope v over n = 6 points.
    let xs: Vec<f64> = (0..6).map(|k| 1.0 + 2.0 * k as f64 + if k % 2 == 0 { 0.1 } else { -0.1 }).collect();
    let ts: Vec<f64> = (0..6).map(|k| k as f64).collect();
    let g = fit_velocity(&ts, &xs, f64::NEG_INFINITY, f64::INFINITY).unwrap();
    // From the construction: Σ(t − t̄)² = 17.5, Σ(t − t̄)e = −0.3 for e = ±0.1 alternating, so
    // v = 2 − 0.3/17.5 = 347/175; Σ(x − x̄)² = 4·17.5 − 4·0.3 + 6·0.01 = 68.86 and
    // R² = (17.5 v)²/(17.5 · 68.86) = 34.7²/1205.05.
    assert!((g.v_m_s - 347.0 / 175.0).abs() < 1e-12, "v {}", g.v_m_s);
    assert!((g.r2 - 34.7 * 34.7 / 1205.05).abs() < 1e-12, "R² {}", g.r2);
}

#[test]
fn crack_history_finds_bursts_and_pauses() {
    use brittle_core::hammer::crack_history;
    // Spacing 1 mm, c2 = 3000 m/s: a pause is a gap longer than 1 mm / 300 m/s = 3.33 µs. Two
    // bursts of 5 advances at 1500 m/s (0.5·c2: one spacing per 0.667 µs) separated by a 20 µs
    // pause; initiation at 100 µs.
    let (d, c2) = (1e-3, 3000.0);
    let mut t = Vec::new();
    let mut x = Vec::new();
    for b in 0..2 {
        for k in 0..5 {
            t.push(100e-6 + b as f64 * (4.0 * d / 1500.0 + 20e-6) + k as f64 * d / 1500.0);
            x.push(0.05 + (5 * b + k) as f64 * d);
        }
    }
    let h = crack_history(&t, &x, d, c2);
    assert_eq!(h.bursts, 2);
    assert!((h.burst_speed_m_s.unwrap() - 1500.0).abs() < 1e-6, "{h:?}");
    assert!((h.initiation_s.unwrap() - 100e-6).abs() < 1e-18);
    // Nine spacings over two bursts of 4 gaps (8 mm / 1500 m/s) and the 20 µs pause:
    // 9 mm / (16/3 + 20) µs = 27000/76 m/s.
    assert!((h.average_speed_m_s.unwrap() - 27000.0 / 76.0).abs() < 1e-9, "{h:?}");
    assert!((h.first_departure_after_initiation_s.unwrap() - 4.0 * d / 1500.0).abs() < 1e-15);
}
