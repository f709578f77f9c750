//! The frame element (`element = "frame"`) against what it must be, each number independent of
//! the code it checks:
//! - its linear stiffness at rest is the textbook two-node Timoshenko member's 6×6 matrix
//!   (axial EA/L; bending 12EI/((1+Φ)L³), 6EI/((1+Φ)L²), (4+Φ)EI/((1+Φ)L), (2−Φ)EI/((1+Φ)L)),
//!   written out here entry by entry: round-off of a 6×6 product (1e-12 of the largest entry);
//! - periodic cells of the regular honeycomb, triangular and square grids of frame walls against
//!   their closed forms (`closed_form`): round-off of the cell's sparse solve (1e-9), at
//!   t/L = 0.01, 0.1, 0.3 and κ = 1, 5/6;
//! - the paper's wall of n beams converges to the frame wall with κ = 1: its compliance is
//!   exactly linear in 1/n², so 4, 8, 16 beams extrapolated to n → ∞ land on the frame's to the
//!   solve's round-off amplified by the extrapolation (1e-9; 1e-11 seen at t/L = 0.01, where the
//!   stiffnesses span (t/L)⁻² = 10⁴);
//! - the stress rule's fibre stress against the member's end moments from that matrix (a
//!   small-strain state: the nonlinear terms are O(strain) = 1e-7 of it, so 1e-6; 7e-8 seen),
//!   and its energy filter
//!   below the energy of every state that reaches the strength;
//! - a free frame honeycomb moving rigidly keeps its linear and angular momentum (the scheme
//!   conserves both exactly for an energy invariant under rigid motion: round-off, 1e-12).

use brittle_core::bond::{bond_hessian, BondFrame, Section};
use brittle_core::lattice::{Element, ElementSpec};
use brittle_core::properties::closed_form::{regular_honeycomb, regular_triangular, square_grid, WallTheory};
use brittle_core::properties::{gradient_stiffness_with, honeycomb_cell, square_cell, triangular_cell, Constants, Rotations};
use brittle_core::system::System;
use brittle_core::{honeycomb_grid, Alpha, Lattice, MassRule, Material};
use rand::{RngExt, SeedableRng};

const STEEL: Material = Material::NILSSON_STEEL;
const B: f64 = 1e-4;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn frame(kappa: f64) -> ElementSpec {
    ElementSpec { element: Element::Frame, kappa }
}

fn frame_section(l: f64, t: f64, kappa: f64) -> Section {
    let mut s = Section::rectangular(STEEL.e_pa, STEEL.g_pa(), t, B);
    s.ga_n = frame(kappa).shear_over_axial(STEEL.e_pa, STEEL.g_pa(), l, t) * s.ea_n;
    s
}

#[test]
fn the_frame_members_stiffness_at_rest_is_the_timoshenko_matrix() {
    let g = STEEL.g_pa();
    for (l, t, kappa) in [(1e-3, 1e-4, 1.0), (2e-3, 6e-4, 5.0 / 6.0), (1e-3, 1e-5, 1.0)] {
        // Along x, so the local and global frames agree.
        let f = BondFrame::between(0.0, 0.0, l, 0.0);
        let k = bond_hessian(&f, &frame_section(l, t, kappa), &[0.0; 3], &[0.0; 3]);
        let (ea, ei, ga) = (STEEL.e_pa * t * B, STEEL.e_pa * B * t * t * t / 12.0, g * t * B);
        let phi = 12.0 * ei / (kappa * ga * l * l);
        let kb = ei / ((1.0 + phi) * l * l * l);
        // Dofs (u1, v1, θ1, u2, v2, θ2).
        let mut want = [[0.0; 6]; 6];
        let ax = ea / l;
        want[0][0] = ax;
        want[0][3] = -ax;
        want[3][0] = -ax;
        want[3][3] = ax;
        let bend = [
            [12.0, 6.0 * l, -12.0, 6.0 * l],
            [6.0 * l, (4.0 + phi) * l * l, -6.0 * l, (2.0 - phi) * l * l],
            [-12.0, -6.0 * l, 12.0, -6.0 * l],
            [6.0 * l, (2.0 - phi) * l * l, -6.0 * l, (4.0 + phi) * l * l],
        ];
        let at = [1, 2, 4, 5];
        for r in 0..4 {
            for c in 0..4 {
                want[at[r]][at[c]] = kb * bend[r][c];
            }
        }
        let scale = want.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for r in 0..6 {
            for c in 0..6 {
                assert!((k[r][c] - want[r][c]).abs() < 1e-12 * scale, "L {l}, t {t}, κ {kappa}: K[{r}][{c}] = {:e}, Timoshenko {:e}", k[r][c], want[r][c]);
            }
        }
    }
}

fn constants(cell: &brittle_core::properties::PeriodicCell, n: u32, element: ElementSpec) -> Constants {
    Constants::from_stiffness(&gradient_stiffness_with(cell, n, element, &STEEL, B, Rotations::Free).unwrap()).unwrap()
}

#[test]
fn a_frame_honeycomb_has_the_timoshenko_walls_closed_form() {
    let l = 1e-3;
    for t in [0.01, 0.1, 0.3] {
        for kappa in [1.0, 5.0 / 6.0] {
            for (cx, rows) in [(1, 2), (3, 4)] {
                let c = constants(&honeycomb_cell(cx, rows, l, t).unwrap(), 1, frame(kappa));
                let want = regular_honeycomb(STEEL.e_pa, STEEL.nu, t, WallTheory::Frame(kappa));
                for (got, w, what) in [(c.e1_pa, want.e_pa, "E1"), (c.e2_pa, want.e_pa, "E2"), (c.g12_pa, want.g_pa, "G12"), (c.nu12, want.nu, "nu12")] {
                    assert!(rel(got, w) < 1e-9, "t/L {t}, κ {kappa}, {cx}x{rows}: {what} = {got:e}, closed form {w:e}");
                }
            }
        }
    }
}

#[test]
fn the_papers_wall_of_n_beams_extrapolates_to_the_frame_wall() {
    // 1/E1(n) = a + b/n² exactly (closed_form's discrete wall), so two sizes fix the line and
    // the third checks it.
    let l = 1e-3;
    for t in [0.01, 0.1, 0.3] {
        let cell = honeycomb_cell(1, 2, l, t).unwrap();
        let compliance = |n: u32| 1.0 / constants(&cell, n, ElementSpec::default()).e1_pa;
        let (c4, c8, c16) = (compliance(4), compliance(8), compliance(16));
        let (x8, x16) = (1.0 / 64.0, 1.0 / 256.0);
        let slope = (c8 - c16) / (x8 - x16);
        let limit = c16 - slope * x16;
        let from_4 = c4 - slope / 16.0;
        assert!(rel(from_4, limit) < 1e-9, "t/L {t}: 4 beams off the 1/n² line by {:e}", rel(from_4, limit));
        let frame_c = 1.0 / constants(&cell, 1, frame(1.0)).e1_pa;
        assert!(rel(limit, frame_c) < 1e-9, "t/L {t}: n → ∞ compliance {limit:e}, frame {frame_c:e}");
    }
}

#[test]
fn square_and_triangular_grids_of_either_element_have_their_closed_forms() {
    let l0 = 1e-3;
    for element in [ElementSpec::default(), frame(1.0), frame(5.0 / 6.0)] {
        for w in [0.05, 0.2, 1.0] {
            let g_s = element.shear_over_axial(STEEL.e_pa, STEEL.g_pa(), l0, w * l0) * STEEL.e_pa;
            let mut sq = square_cell(3, 3, l0).unwrap();
            sq.walls.iter_mut().for_each(|x| x.width_m = w * l0);
            let c = constants(&sq, 1, element);
            let want = square_grid(STEEL.e_pa, g_s, w);
            assert!(rel(c.e1_pa, want.e_pa) < 1e-9 && rel(c.e2_pa, want.e_pa) < 1e-9, "square {element:?} w {w}: E1 {:e}, closed {:e}", c.e1_pa, want.e_pa);
            assert!(c.nu12.abs() < 1e-9, "square {element:?} w {w}: nu12 {}", c.nu12);
            assert!(rel(c.g12_pa, want.g_pa) < 1e-9, "square {element:?} w {w}: G12 {:e}, closed {:e}", c.g12_pa, want.g_pa);
            let mut tri = triangular_cell(3, 4, l0).unwrap();
            tri.walls.iter_mut().for_each(|x| x.width_m = w * l0);
            let c = constants(&tri, 1, element);
            let want = regular_triangular(STEEL.e_pa, g_s, w);
            for (got, x, what) in [(c.e1_pa, want.e_pa, "E1"), (c.e2_pa, want.e_pa, "E2"), (c.g12_pa, want.g_pa, "G12"), (c.nu12, want.nu, "nu12")] {
                assert!(rel(got, x) < 1e-9, "triangular {element:?} w {w}: {what} = {got:e}, closed form {x:e}");
            }
        }
    }
    // What changes from the paper's element: the frame member adds the bending compliance
    // L²/(12EI) in series with the shear, so only the shear-carrying constants fall (the square
    // grid's G12 by 1/(1 + κG/(E(t/L)²)): at t = L/20 to 0.0096 of the paper's).
    let g_paper = ElementSpec::default().shear_over_axial(STEEL.e_pa, STEEL.g_pa(), l0, 0.05 * l0) * STEEL.e_pa;
    let g_frame = frame(1.0).shear_over_axial(STEEL.e_pa, STEEL.g_pa(), l0, 0.05 * l0) * STEEL.e_pa;
    let want = 1.0 / (1.0 + STEEL.g_pa() / (STEEL.e_pa * 0.05 * 0.05));
    assert!(rel(g_frame / g_paper, want) < 1e-12, "ratio {}", g_frame / g_paper);
}

fn frame_system(kappa: f64, alpha: Alpha) -> (Lattice, System) {
    let g = honeycomb_grid(4, 4.0 * 3f64.sqrt() * 1e-3, 5e-3, 0, 0.1).unwrap();
    let lat = Lattice::from_grid_with(&g, 1, B, STEEL.rho_kg_m3, MassRule::Cell, alpha, frame(kappa)).unwrap();
    let s = System::new(&lat, &STEEL, B);
    (lat, s)
}

#[test]
fn the_stress_rules_fibre_stress_is_the_members_end_moments() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(40);
    let (lat, mut s) = frame_system(5.0 / 6.0, Alpha::Fixed(1e-3));
    let k = 0;
    let (i, j) = s.ends(k);
    let f = s.frame(k);
    let (l, t) = (f.l_m, lat.bh[s.bid[k] as usize]);
    let (ea, ei, ga) = (STEEL.e_pa * t * B, STEEL.e_pa * B * t * t * t / 12.0, STEEL.g_pa() * t * B);
    let phi = 12.0 * ei / (5.0 / 6.0 * ga * l * l);
    let kb = ei / ((1.0 + phi) * l * l * l);
    for _ in 0..20 {
        // Local dofs: stretch δ, transverse v2 − v1, end rotations θ1, θ2; strains of 1e-7.
        let (du, dv, th1, th2) = (rng.random_range(-1e-7..1e-7) * l, rng.random_range(-1e-7..1e-7) * l, rng.random_range(-1e-7..1e-7), rng.random_range(-1e-7..1e-7));
        let (c, sn) = (f.cos_b, f.sin_b);
        s.ux.iter_mut().for_each(|x| *x = 0.0);
        s.uy.iter_mut().for_each(|x| *x = 0.0);
        s.phi.iter_mut().for_each(|x| *x = 0.0);
        s.ux[j] = du * c - dv * sn;
        s.uy[j] = du * sn + dv * c;
        s.phi[i] = th1;
        s.phi[j] = th2;
        s.sync_half_angles();
        // End moments of the textbook member (v1 = 0): rows θ1 and θ2 of its matrix.
        // End moments of the textbook member (v1 = 0): its rows θ1 and θ2.
        let m1 = kb * ((4.0 + phi) * l * l * th1 - 6.0 * l * dv + (2.0 - phi) * l * l * th2);
        let m2 = kb * ((2.0 - phi) * l * l * th1 - 6.0 * l * dv + (4.0 + phi) * l * l * th2);
        let want = ea * du / l / (t * B) + 6.0 * m1.abs().max(m2.abs()) / (B * t * t);
        let got = s.fibre_stress_pa(k);
        let scale = (ea * du / l).abs() / (t * B) + 6.0 * (m1.abs() + m2.abs()) / (B * t * t);
        assert!((got - want).abs() < 1e-6 * scale, "σ = {got:e}, member {want:e}");
    }
}

#[test]
fn the_stress_rules_energy_filter_is_below_every_state_at_strength() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(41);
    let (_lat, mut s) = frame_system(1.0, Alpha::Fixed(1e-3));
    let sf = 100e6;
    for k in 0..s.slots() {
        s.set_strength(k, sf);
    }
    let mut reached = 0;
    for _ in 0..400 {
        for p in 0..s.particles() {
            s.ux[p] = rng.random_range(-2e-6..2e-6);
            s.uy[p] = rng.random_range(-2e-6..2e-6);
            s.phi[p] = rng.random_range(-2e-3..2e-3);
        }
        s.sync_half_angles();
        for k in s.intact().collect::<Vec<_>>() {
            let (i, j) = s.ends(k);
            if s.fibre_stress_pa(k) >= sf {
                reached += 1;
                let e = brittle_core::bond::bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
                assert!(e >= s.bphi_crit[k], "slot {k}: σ at strength with Φ = {e:e} below the filter {:e}", s.bphi_crit[k]);
            }
        }
    }
    assert!(reached > 100, "only {reached} states reached the strength: the check saw too few");
}

fn momenta(lat: &Lattice, s: &System) -> ([f64; 2], f64) {
    let (mut p, mut lz) = ([0.0; 2], 0.0);
    for q in 0..s.particles() {
        let (x, y) = (lat.x[q] + s.ux[q], lat.y[q] + s.uy[q]);
        p[0] += s.mass[q] * s.vx[q];
        p[1] += s.mass[q] * s.vy[q];
        lz += s.mass[q] * (x * s.vy[q] - y * s.vx[q]) + s.inertia[q] * s.vphi[q];
    }
    (p, lz)
}

#[test]
fn a_free_frame_honeycomb_moving_rigidly_keeps_its_momenta() {
    for alpha in [Alpha::Fixed(1e-3), Alpha::Physical] {
        let (lat, mut s) = frame_system(1.0, alpha);
        let n = s.particles();
        let (cx, cy) = (lat.x.iter().sum::<f64>() / n as f64, lat.y.iter().sum::<f64>() / n as f64);
        let omega = 200.0;
        for q in 0..n {
            s.vx[q] = 3.0 - omega * (lat.y[q] - cy);
            s.vy[q] = -2.0 + omega * (lat.x[q] - cx);
            s.vphi[q] = omega;
        }
        let dt = 0.1 * brittle_core::stability::stability_limit(&s, 200).dt_crit_s;
        let (p0, l0) = momenta(&lat, &s);
        let mut broken = Vec::new();
        for _ in 0..3000 {
            brittle_core::integrator::forces::<false>(&mut s, dt, &mut broken);
            brittle_core::integrator::integrate::<false>(&mut s, dt, 0.0);
        }
        let (p1, l1) = momenta(&lat, &s);
        let pscale = p0[0].hypot(p0[1]);
        assert!((p1[0] - p0[0]).hypot(p1[1] - p0[1]) < 1e-12 * pscale, "{alpha:?}: linear momentum {p0:?} → {p1:?}");
        assert!((l1 - l0).abs() < 1e-12 * l0.abs(), "{alpha:?}: angular momentum {l0:e} → {l1:e} ({:e})", (l1 - l0) / l0);
        // It did turn: 3000 steps of the rotation.
        assert!(s.phi.iter().all(|&p| p > 0.0));
    }
}

#[test]
fn frame_walls_lump_their_mass_and_rotary_inertia_at_the_nodes() {
    // Every kind under frame walls: the mass is the walls' own, half to each end; α = "physical"
    // gives node p Σ (m_w/2)(L_w² + t_w²)/12 over its walls.
    let (lat, s) = frame_system(1.0, Alpha::Physical);
    let g = honeycomb_grid(4, 4.0 * 3f64.sqrt() * 1e-3, 5e-3, 0, 0.1).unwrap();
    let mut m = vec![0.0; g.len()];
    let mut j = vec![0.0; g.len()];
    for w in &g.walls {
        let l = (g.x[w.j as usize] - g.x[w.i as usize]).hypot(g.y[w.j as usize] - g.y[w.i as usize]);
        let half = 0.5 * STEEL.rho_kg_m3 * w.width_m * B * l;
        for p in [w.i as usize, w.j as usize] {
            m[p] += half;
            j[p] += half * (l * l + w.width_m * w.width_m) / 12.0;
        }
    }
    for p in 0..g.len() {
        assert!(rel(s.mass[p], m[p]) < 1e-14, "node {p}: mass {:e}, walls {:e}", s.mass[p], m[p]);
        assert!(rel(s.inertia[p], j[p]) < 1e-12, "node {p}: J {:e}, walls {:e}", s.inertia[p], j[p]);
    }
    assert_eq!(lat.particles(), g.len(), "one element per wall: no inner nodes");
}

/// The right-running half of a long-wavelength pulse on a free honeycomb strip: the centroid of
/// u_x² right of the start, its speed between two times, m/s.
fn pulse_speed(segments: u32, element: ElementSpec) -> f64 {
    let l = 1e-3;
    let cells = 200;
    let g = honeycomb_grid(cells, cells as f64 * 3f64.sqrt() * l, 6.0 * l, 0, 0.1).unwrap();
    let lat = Lattice::from_grid_with(&g, segments, B, STEEL.rho_kg_m3, MassRule::Cell, Alpha::Physical, element).unwrap();
    let mut s = System::new(&lat, &STEEL, B);
    let (x0, w, amp) = (0.25 * cells as f64 * 3f64.sqrt() * l, 20.0 * l, 1e-7);
    for p in 0..s.particles() {
        s.ux[p] = amp * (-((lat.x[p] - x0) / w).powi(2)).exp();
    }
    let dt = 0.5 * brittle_core::stability::stability_limit(&s, 200).dt_crit_s;
    let centroid = |s: &System| {
        let (mut a, mut b) = (0.0, 0.0);
        for p in 0..s.particles() {
            if lat.x[p] > x0 + w {
                let u2 = s.ux[p] * s.ux[p] * s.mass[p];
                a += lat.x[p] * u2;
                b += u2;
            }
        }
        a / b
    };
    let mut broken = Vec::new();
    let mut step = |s: &mut System, t: f64| {
        for _ in 0..(t / dt).round() as usize {
            brittle_core::integrator::forces::<false>(s, dt, &mut broken);
            brittle_core::integrator::integrate::<false>(s, dt, 0.0);
        }
    };
    let (t1, t2) = (60e-6, 120e-6);
    step(&mut s, t1);
    let c1 = centroid(&s);
    step(&mut s, t2 - t1);
    (centroid(&s) - c1) / (t2 - t1)
}

#[test]
fn a_long_pulse_runs_on_frame_walls_as_on_eight_beams_a_wall() {
    // A Gaussian pulse 20 L wide on a free strip 200 cells long and 4 rows high, its right half
    // followed from 60 to 120 µs (41 to 82 mm run). Eight beams a wall are 1/64 too stiff in
    // bending (0.8 % in a bending-carried speed) and spread their mass along the wall: 2 %
    // between them. Both run at the strip's long-wave (bar) speed √(E1/ρ*) of the periodic
    // cell's E1 = 0.4286 GPa and ρ* = 0.1155 ρ, 685 m/s, within the 5 % that a strip four rows
    // high differs from the periodic cell by its free edges' open cells (measured: +2.4 %).
    let frame_c = pulse_speed(1, frame(1.0));
    let eight = pulse_speed(8, ElementSpec::default());
    let bar = (regular_honeycomb(STEEL.e_pa, STEEL.nu, 0.1, WallTheory::Frame(1.0)).e_pa / (STEEL.rho_kg_m3 * brittle_core::properties::closed_form::honeycomb_relative_density(0.1))).sqrt();
    assert!(rel(frame_c, eight) < 0.02, "frame {frame_c} m/s, eight beams {eight} m/s");
    assert!(rel(frame_c, bar) < 0.05 && rel(eight, bar) < 0.05, "frame {frame_c} m/s, eight beams {eight} m/s, bar speed {bar} m/s");
}
