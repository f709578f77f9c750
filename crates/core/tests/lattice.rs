//! Lattice geometry: masses, relative density, spacing rules, the pre-crack and topology checks,
//! and the static response of the uncracked strip.

mod common;
use brittle_core::statics::solve_static;
use brittle_core::*;
use common::*;

#[test]
fn mass_square_grid_carries_the_specimen_exactly() {
    for nx in [5, 12, 40] {
        let g = square_grid(nx, 0.305, 0.23, 2, true).unwrap();
        let l = Lattice::from_grid(&g, 1, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
        let exact = 7900.0 * B * g.width_m * g.height_m;
        let rel = (l.total_mass_kg() - exact).abs() / exact;
        // Sum of ~4·nx·ny positive terms: round-off ~ n·ε.
        assert!(rel < 1e-12 * (l.particles() as f64), "nx={nx}: mass off by {rel:.2e}");
        // The paper's eq. (6) counts each cell twice in the interior.
        let p = Lattice::from_grid(&g, 1, B, 7900.0, MassRule::Paper, Alpha::Fixed(1e-3)).unwrap();
        let ratio = p.total_mass_kg() / l.total_mass_kg();
        // With half-width edge bonds the double count is exact everywhere: a factor 2.
        assert!((ratio - 2.0).abs() < 1e-12, "paper/cell mass ratio {ratio}");
    }
}

#[test]
fn mass_honeycomb_is_walls_of_nominal_length() {
    // The lattice sums each beam's length from its end positions and gives half its mass to each
    // end; the check counts walls from the grid's topology alone — 6 per cell, less the
    // (cells − 1) vertical walls shared in each row and the 2·cells − 1 shared between adjacent
    // (half-shifted) rows — and gives each the nominal L. Round-off of ~10⁴ summed lengths:
    // 1e-12. (The bulk relative density (2/√3)·t/L is checked on a periodic cell, where it is
    // exact: crates/core/tests/properties.rs.)
    for (cells, segs) in [(6, 1), (12, 2), (46, 1), (46, 8)] {
        let g = honeycomb_grid(cells, 0.305, 0.23, 3, 0.1).unwrap();
        let rows = g.cells() / cells;
        assert_eq!(rows * cells, g.cells());
        let walls = 6 * g.cells() - rows * (cells - 1) - (rows - 1) * (2 * cells - 1);
        assert_eq!(g.walls.len(), walls, "{cells} cells × {rows} rows");
        let l = Lattice::from_grid(&g, segs, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
        let want = walls as f64 * g.spacing_m * 0.1 * g.spacing_m * B * 7900.0;
        let rel = (l.total_mass_kg() - want).abs() / want;
        assert!(rel < 1e-12, "{cells} cells, {segs} beams per wall: mass {} against {want} ({rel:.1e})", l.total_mass_kg());
    }
}

#[test]
fn square_grid_spacing_rows_and_crack() {
    let g = square_grid(200, 0.305, 0.23, 3, true).unwrap();
    assert_eq!(g.len(), 200 * 152);
    assert!((g.spacing_m - 0.305 / 199.0).abs() < 1e-15);
    assert!((g.height_m - 151.0 * g.spacing_m).abs() < 1e-12);
    assert_eq!(g.walls.iter().filter(|w| w.cut).count(), 3);
    // The cut bonds are the vertical ones at x = 0, l0, 2 l0, and the tip is the next one.
    for w in g.walls.iter().filter(|w| w.cut) {
        let x = g.x[w.i as usize];
        assert!(x < 2.5 * g.spacing_m);
        assert!((g.y[w.i as usize] - g.crack_y_m) * (g.y[w.j as usize] - g.crack_y_m) < 0.0);
    }
    assert!((g.tip0_x_m - 3.0 * g.spacing_m).abs() < 1e-12);
    assert!(square_grid(10, 0.305, 0.23, 10, true).is_err(), "a crack through the whole strip must be refused");
}

#[test]
fn honeycomb_grid_rows_and_crack() {
    let g = honeycomb_grid(46, 0.305, 0.23, 5, 0.1).unwrap();
    let l = g.spacing_m;
    assert!((l - 0.305 / (46.0 * 3f64.sqrt())).abs() < 1e-15);
    // 39 rows: (1.5·39 + 0.5)·L = 59 L.
    assert!((g.height_m - 59.0 * l).abs() < 1e-12, "height {} L", g.height_m / l);
    let cut: Vec<_> = g.walls.iter().filter(|w| w.cut).collect();
    assert_eq!(cut.len(), 5);
    // The middle row (19, odd) is shifted by half a cell: its vertical walls stand at
    // x = (2k + 1)·(√3/2)·L, the first five cut, the sixth the first intact one (the tip), and
    // a0 = 5·√3·L ends half a cell before it.
    let half = 0.5 * 3f64.sqrt() * l;
    let mut xs: Vec<f64> = cut.iter().map(|w| g.x[w.i as usize]).collect();
    xs.sort_by(f64::total_cmp);
    for (k, (w, x)) in cut.iter().zip(&xs).enumerate() {
        assert!((g.x[w.i as usize] - g.x[w.j as usize]).abs() < 1e-12, "cut walls are vertical");
        assert!((x - (2 * k + 1) as f64 * half).abs() < 1e-12 * g.width_m, "cut wall {k} at {x}");
    }
    assert!((g.tip0_x_m - 11.0 * half).abs() < 1e-12 * g.width_m, "tip at {} L", g.tip0_x_m / l);
    assert!((g.a0_m - 5.0 * 3f64.sqrt() * l).abs() < 1e-15 && (g.tip0_x_m - g.a0_m - half).abs() < 1e-12 * g.width_m);
}

#[test]
fn topology_check_refuses_inverted_cells_and_short_bonds() {
    let g = square_grid(6, 0.305, 0.2, 1, true).unwrap();
    let mut x = g.x.clone();
    let y = g.y.clone();
    // Push node 7 (row 1, column 1) diagonally into the cell above and to its right: no wall gets
    // shorter than 0.8 l0, but that cell's corner at node 7 turns reflex: the cell inverts.
    let mut yi = y.clone();
    x[7] += 0.8 * g.spacing_m;
    yi[7] += 0.8 * g.spacing_m;
    match g.with_positions(x, yi) {
        Err(CoreError::Topology(m)) => assert!(m.contains("inverted"), "refused for another reason: {m}"),
        other => panic!("an inverted cell was accepted: {other:?}"),
    }
    let mut x2 = g.x.clone();
    x2[7] += 0.8 * g.spacing_m; // wall 7–8 is now 0.2 l0, below the 0.25 l0 limit
    match g.with_positions(x2, y.clone()) {
        Err(CoreError::Topology(m)) => assert!(m.contains("below the 0.25 limit"), "refused for another reason: {m}"),
        other => panic!("a short wall was accepted: {other:?}"),
    }
    let mut x3 = g.x.clone();
    x3[7] += 0.1 * g.spacing_m;
    assert!(g.with_positions(x3, y).is_ok());
}

#[test]
fn uniform_stretch_of_uncracked_strip_gives_analytic_psi() {
    // With nearest-neighbour beams C12 = 0 and C22 = E: a uniform vertical strain ε = v0/h gives
    // Ψ = E ε²/2 in every vertical bond and nothing in the horizontal ones, up to the geometric
    // nonlinearity, O(ε) relative.
    for nx in [8, 20] {
        let g = square_grid(nx, 0.305, 0.23, 0, true).unwrap();
        let lat = Lattice::from_grid(&g, 1, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
        let mut s = system(&lat);
        let h = 0.5 * lat.height_m;
        let v0 = 1e-4;
        for p in 0..lat.particles() {
            s.uy[p] = v0 * (lat.y[p] - lat.crack_y_m) / h;
            if lat.top_edge[p] || lat.bottom_edge[p] {
                s.prescribe(p);
            }
        }
        // Perturb the start so the solver has work to do.
        for p in 0..lat.particles() {
            if !s.is_prescribed(p) {
                s.ux[p] += 1e-6 * ((p * 7919) % 13) as f64 / 13.0;
            }
        }
        solve_static(&mut s, 1e-10, 30).unwrap();
        // Equilibrium checked here, not by the solver's own exit test: every free particle's
        // forces summed beam by beam from the returned state (the beam forces themselves are
        // checked against finite differences of the energy in bond_physics.rs), against the
        // largest beam force. The solver stops below 1e-10; a wrong tangent, a dof left out of
        // the solve or a state not written back shows as a residual of order 1.
        let mut f = vec![[0.0f64; 3]; lat.particles()];
        let mut fmax: f64 = 0.0;
        for k in s.intact() {
            let (i, j) = s.ends(k);
            let fk = brittle_core::bond::bond_forces(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
            fmax = fmax.max(fk[0].hypot(fk[1]));
            for c in 0..3 {
                f[i][c] += fk[c];
                f[j][c] += fk[3 + c];
            }
        }
        let arm = lat.spacing_m;
        let worst_force = (0..lat.particles()).filter(|&p| !s.is_prescribed(p)).map(|p| f[p][0].abs().max(f[p][1].abs()).max(f[p][2].abs() / arm)).fold(0.0, f64::max);
        assert!(worst_force <= 1e-10 * fmax, "nx = {nx}: residual force {worst_force:.3e} N against the largest beam force {fmax:.3e} N");
        let eps = v0 / h;
        let want = 0.5 * 196e9 * eps * eps;
        let mut worst: f64 = 0.0;
        for k in s.intact() {
            let st = brittle_core::bond::bond_strains(&s.frame(k), &s.dof(s.ends(k).0), &s.dof(s.ends(k).1));
            let psi = brittle_core::bond::bond_psi(196e9, 196e9 / 2.6, lat.bh[k], &st);
            let vertical = s.frame(k).sin_b.abs() > 0.5;
            let err = if vertical { (psi - want).abs() / want } else { psi / want };
            worst = worst.max(err);
        }
        assert!(worst < 5.0 * eps, "nx={nx}: Ψ off the analytic value by {worst:.2e} (ε = {eps:.1e})");
    }
}
