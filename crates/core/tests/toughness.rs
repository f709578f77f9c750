//! The K-field test of `brittle_core::toughness` against what it must give, each number
//! independent of the code it checks:
//! - the solved disc's displacement half-way out, at r = R/2, is the Williams field of the
//!   lattice's own moduli (the ring imposes it at R; inside, the lattice answers with it up to
//!   its discreteness near the tip);
//! - the energy a one-spacing advance releases at fixed ring displacement is K²/E* per unit
//!   area (Irwin, plane stress), to the discretisation of a one-spacing step;
//! - the toughness scales with density as the literature's exponents say: d = 2 for the
//!   bending-dominated honeycomb of frame walls (t/L = 0.05 to 0.1: 1.947; the walls' stretching
//!   and shear shift the local slope by about t/L), d = 1 for the stretching triangular lattice
//!   (t/l = 0.01 to 0.02: 0.954; its walls' bending at the tip adds a fibre stress of relative
//!   size about 2.4·t/l, which lowers the local slope to 0.82 at t/l = 0.05–0.1).

use brittle_core::lattice::{Element, ElementSpec};
use brittle_core::specimen::model::LatticeDef;
use brittle_core::toughness::{disc, k_field, reference_k, regular_moduli, solved, williams_mode_i, Disc, Moduli, Threshold};
use brittle_core::{Alpha, Lattice, LatticeKind, MassRule, Material};

const STEEL: Material = Material::NILSSON_STEEL;
const B: f64 = 1e-4;
const L: f64 = 1e-3;

fn lattice_def(kind: LatticeKind, w: f64, element: Element) -> LatticeDef {
    LatticeDef { kind, nx: None, spacing_m: Some(L), voronoi: None, file: None, wall_width_over_l: Some(w), element, kappa: None, wall_segments: Some(1), angle_deg: 0.0 }
}

fn disc_of(kind: LatticeKind, w: f64, element: Element, r: f64) -> (Lattice, Disc, Moduli) {
    let ld = lattice_def(kind, w, element);
    let half = (r + 3.0) * L;
    let g = brittle_core::specimen::build::generate_over(&ld, [-half, -half, half, half]).unwrap();
    let d = disc(&g, r * L).unwrap();
    let spec = ElementSpec { element, kappa: 1.0 };
    let lat = Lattice::from_grid_with(&d.grid, 1, B, STEEL.rho_kg_m3, MassRule::Cell, Alpha::Fixed(1e-3), spec).unwrap();
    let m = regular_moduli(kind, L, w * L, spec, &STEEL, B).unwrap();
    (lat, d, m)
}

#[test]
fn the_solved_disc_follows_the_williams_field_half_way_out() {
    let r = 40.0;
    let (lat, d, m) = disc_of(LatticeKind::Triangular, 3f64.sqrt() / 2.0, Element::Paper, r);
    let (s, ring) = solved(&lat, &d, &STEEL, B, m).unwrap();
    assert!(ring > 100, "{ring} ring nodes");
    let k = reference_k(m, L);
    let (mut err, mut norm, mut n) = (0.0, 0.0, 0);
    for p in 0..s.particles() {
        let (dx, dy) = (lat.x[p] - d.tip_m[0], lat.y[p] - d.tip_m[1]);
        if (dx.hypot(dy) - 0.5 * r * L).abs() < 0.5 * L {
            let [wx, wy] = williams_mode_i(m, k, dx, dy);
            err += (s.ux[p] - wx).powi(2) + (s.uy[p] - wy).powi(2);
            norm += wx * wx + wy * wy;
            n += 1;
        }
    }
    let rel = (err / norm).sqrt();
    // Measured 0.16 % rms: the discrete tip's own terms, which fall off away from it; 0.5 %
    // asked.
    assert!(n > 100 && rel < 0.005, "{n} nodes at R/2: the solve is {rel:.4} off the Williams field (rms)");
}

#[test]
fn a_one_spacing_advance_releases_k_squared_over_e_star() {
    let r = 40.0;
    let (lat, d, m) = disc_of(LatticeKind::Triangular, 3f64.sqrt() / 2.0, Element::Paper, r);
    let energy = |d: &Disc| {
        let lat = Lattice::from_grid_with(&d.grid, 1, B, STEEL.rho_kg_m3, MassRule::Cell, Alpha::Fixed(1e-3), ElementSpec::default()).unwrap();
        let (s, _) = solved(&lat, d, &STEEL, B, m).unwrap();
        s.strain_energy()
    };
    let u0 = energy(&d);
    // The two diagonals that cross the crack line within one spacing ahead of the tip.
    let mut ahead = Disc { grid: d.grid.clone(), tip_m: d.tip_m, radius_m: d.radius_m };
    let g = &mut ahead.grid;
    let mut cut = 0;
    for w in g.walls.iter_mut().filter(|w| w.crosses_crack_line && !w.cut) {
        let xm = 0.5 * (lat.x[w.i as usize] + lat.x[w.j as usize]);
        if xm > d.tip_m[0] && xm < d.tip_m[0] + L {
            w.cut = true;
            cut += 1;
        }
    }
    assert_eq!(cut, 2);
    let u1 = energy(&ahead);
    let g_release = (u0 - u1) / (L * B);
    let k = reference_k(m, L);
    let irwin = k * k / m.e_pa;
    // The secant over one spacing, the tip's two diagonals cut at once, of a field whose K the
    // ring fixes: measured 2.3 % below K²/E*; 4 % asked.
    assert!(((g_release - irwin) / irwin).abs() < 0.04, "G = {g_release:e} J/m², K²/E* = {irwin:e}");
}

fn k_over_sigma(kind: LatticeKind, w: f64) -> (f64, f64) {
    let (lat, d, m) = disc_of(kind, w, Element::Frame, 40.0);
    let sf = 400e6;
    let k = k_field(&lat, &d, &STEEL, B, m, Threshold::Strength(sf)).unwrap();
    assert!(k.first_break[0].abs() < 2.0 && k.first_break[1].abs() < 2.0, "{kind:?} t/l {w}: first break at {:?} l, not at the tip", k.first_break);
    (m.relative_density, k.k_ic_pa_sqrt_m / (sf * L.sqrt()))
}

#[test]
fn toughness_scales_as_rho_squared_for_frame_honeycombs_and_rho_for_triangular_lattices() {
    for (kind, w0, w1, d_want) in [(LatticeKind::Honeycomb, 0.05, 0.1, 2.0), (LatticeKind::Triangular, 0.01, 0.02, 1.0)] {
        let ((r0, k0), (r1, k1)) = (k_over_sigma(kind, w0), k_over_sigma(kind, w1));
        let d = (k1 / k0).ln() / (r1 / r0).ln();
        assert!((d - d_want).abs() < 0.15, "{kind:?}: d = {d:.3} between t/l = {w0} and {w1}");
    }
}

#[test]
fn a_regular_triangular_crack_grows_straight_under_a_flat_resistance() {
    // The ring's field follows the front, so a regular lattice's growth is periodic: every
    // break on the crack line, half a spacing apart, the K of each the same after the first
    // two (the tip's two diagonals) to 1e-4, the plateau 1.2 % above initiation (1.5 % asked).
    let (lat, d, m) = disc_of(LatticeKind::Triangular, 0.1, Element::Frame, 40.0);
    let g = brittle_core::toughness::grow(&lat, &d, &STEEL, B, m, Threshold::Strength(400e6), 12).unwrap();
    assert_eq!(g.len(), 12);
    for (i, st) in g.iter().enumerate() {
        assert!(st.at[1].abs() < 1e-9 && (st.at[0] - (0.25 + 0.5 * i as f64)).abs() < 1e-9, "break {i} at {:?}", st.at);
    }
    let plateau = g[2].k_pa_sqrt_m;
    assert!(g[2..].iter().all(|st| (st.k_pa_sqrt_m / plateau - 1.0).abs() < 1e-4), "{g:?}");
    let rise = g[11].k_r_pa_sqrt_m / g[0].k_pa_sqrt_m - 1.0;
    assert!(rise > 0.0 && rise < 0.015, "plateau {rise:.4} above initiation");
}

#[test]
fn the_griffith_energy_is_the_walls_a_straight_crack_breaks() {
    // Triangular lattice, crack between two rows: two diagonals cross the line every spacing,
    // each l long and A = t·B, at σ_f in pure tension holding l·A·σ_f²/(2E): Γ_G =
    // 2·l·A·σ_f²/(2E)/(l·B) = t·σ_f²/E per unit area, to the count of walls in the window (two a
    // spacing exactly over its 40 spacings).
    let (_, d, _) = disc_of(LatticeKind::Triangular, 0.1, Element::Frame, 40.0);
    let sf = 400e6;
    let g = brittle_core::toughness::griffith_energy_j_m2(&d, &STEEL, B, Threshold::Strength(sf));
    let want = 0.1 * L * sf * sf / STEEL.e_pa;
    assert!((g / want - 1.0).abs() < 1e-9, "Γ_G = {g}, by hand {want}");
}
