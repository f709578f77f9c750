//! The lattice's own constants from periodic cells against the closed forms: exact for every
//! number of beams per wall (the discrete wall's compliance is known in closed form), so the
//! tolerances are round-off of a sparse solve of ~10⁴ unknowns whose stiffnesses span (t/l)⁻²
//! = 100 (1e-9 relative), and the several cell sizes show a regular cell's constants do not
//! depend on its size.

use brittle_core::properties::closed_form::{honeycomb_relative_density, regular_honeycomb, WallTheory};
use brittle_core::properties::homogenize::effective_density;
use brittle_core::properties::{gradient_stiffness, honeycomb_cell, square_cell, Constants, Rotations, WaveSpeeds};
use brittle_core::{MassRule, Material};

const STEEL: Material = Material::NILSSON_STEEL;
const B: f64 = 1e-4;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn regular_honeycomb_matches_the_discrete_wall_closed_form_at_1_2_4_8_beams() {
    let l = 1e-3;
    for (cx, rows) in [(1, 2), (3, 4), (6, 8)] {
        let cell = honeycomb_cell(cx, rows, l, 0.1).unwrap();
        for n in [1, 2, 4, 8] {
            let a = gradient_stiffness(&cell, n, &STEEL, B, Rotations::Free).unwrap();
            let c = Constants::from_stiffness(&a).unwrap();
            let want = regular_honeycomb(STEEL.e_pa, STEEL.nu, 0.1, WallTheory::Beams(n));
            for (got, w, what) in [(c.e1_pa, want.e_pa, "E1"), (c.e2_pa, want.e_pa, "E2"), (c.g12_pa, want.g_pa, "G12"), (c.nu12, want.nu, "nu12"), (c.nu21, want.nu, "nu21")] {
                assert!(rel(got, w) < 1e-9, "{cx}x{rows} cells, {n} beams: {what} = {got:e}, closed form {w:e}");
            }
        }
    }
}

#[test]
fn one_beam_per_wall_is_eighteen_times_the_bending_honeycomb() {
    // The numbers: t = L/10, one beam per wall ≈ 18× the Euler–Bernoulli closed form,
    // ν12 ≈ 0.3 instead of ≈ 1.
    let one = regular_honeycomb(STEEL.e_pa, STEEL.nu, 0.1, WallTheory::Beams(1));
    let eb = regular_honeycomb(STEEL.e_pa, STEEL.nu, 0.1, WallTheory::EulerBernoulli);
    let ratio = one.e_pa / eb.e_pa;
    assert!((ratio - 18.40).abs() < 0.01, "ratio {ratio}");
    assert!((one.nu - 0.2857).abs() < 1e-4, "nu {}", one.nu);
    assert!((eb.nu - 0.9612).abs() < 1e-4, "nu {}", eb.nu);
    // Eight beams: within 1/64 of the bending compliance of the Timoshenko wall.
    let eight = regular_honeycomb(STEEL.e_pa, STEEL.nu, 0.1, WallTheory::Beams(8));
    let tim = regular_honeycomb(STEEL.e_pa, STEEL.nu, 0.1, WallTheory::Timoshenko);
    assert!(rel(eight.e_pa, tim.e_pa) < 0.017 && eight.e_pa > tim.e_pa);
}

#[test]
fn thin_walls_approach_gibson_and_ashby() {
    // E·(l/t)³ → 4/√3·E_s and ν → 1 as t/l → 0, with the stretch correction O((t/l)²).
    for t in [0.1, 0.03, 0.01] {
        let cell = honeycomb_cell(2, 2, 1e-3, t).unwrap();
        let c = Constants::from_stiffness(&gradient_stiffness(&cell, 64, &STEEL, B, Rotations::Free).unwrap()).unwrap();
        let ga = regular_honeycomb(STEEL.e_pa, STEEL.nu, t, WallTheory::BendingOnly);
        // Shear (2.6 t²) and stretch (3 t²) corrections plus the 64 beams' 1/64².
        let bound = 6.0 * t * t + 1.0 / 4096.0;
        assert!(rel(c.e1_pa, ga.e_pa) < bound, "t/l = {t}: E = {:e}, Gibson-Ashby {:e}", c.e1_pa, ga.e_pa);
        assert!((c.nu12 - 1.0).abs() < bound, "t/l = {t}: nu = {}", c.nu12);
    }
}

#[test]
fn square_grid_has_the_bulk_e_no_poisson_effect_and_half_the_shear_modulus() {
    for (nx, ny) in [(2, 2), (5, 3)] {
        let cell = square_cell(nx, ny, 1.5e-3).unwrap();
        let free = gradient_stiffness(&cell, 1, &STEEL, B, Rotations::Free).unwrap();
        let c = Constants::from_stiffness(&free).unwrap();
        assert!(rel(c.e1_pa, STEEL.e_pa) < 1e-12 && rel(c.e2_pa, STEEL.e_pa) < 1e-12, "{c:?}");
        assert!(c.nu12.abs() < 1e-12 && c.nu21.abs() < 1e-12);
        assert!(rel(c.g12_pa, STEEL.g_pa() / 2.0) < 1e-12, "G12 {:e}", c.g12_pa);
        let rho = effective_density(&cell, &STEEL, MassRule::Cell);
        let w = WaveSpeeds::from_stiffness(&free, rho);
        assert!(rel(w.c1_x_m_s, (STEEL.e_pa / STEEL.rho_kg_m3).sqrt()) < 1e-12);
        assert!(rel(w.c2_x_m_s, STEEL.c2_m_s() / 2f64.sqrt()) < 1e-12, "c2 {}", w.c2_x_m_s);
        // Rotations held: the shear wave sees the beam's whole G, the bulk c2.
        let held = WaveSpeeds::from_stiffness(&gradient_stiffness(&cell, 1, &STEEL, B, Rotations::Held).unwrap(), rho);
        assert!(rel(held.c2_x_m_s, STEEL.c2_m_s()) < 1e-12 && rel(held.c2_y_m_s, STEEL.c2_m_s()) < 1e-12);
        // The paper's mass rule doubles the mass: every speed 1/√2 slower.
        let paper = WaveSpeeds::from_stiffness(&free, effective_density(&cell, &STEEL, MassRule::Paper));
        assert!(rel(paper.c1_x_m_s * 2f64.sqrt(), w.c1_x_m_s) < 1e-12);
    }
}

#[test]
fn honeycomb_density_and_isotropic_wave_speeds() {
    let cell = honeycomb_cell(4, 4, 2e-3, 0.1).unwrap();
    assert!(rel(cell.wall_area_fraction(), honeycomb_relative_density(0.1)) < 1e-12);
    let a = gradient_stiffness(&cell, 4, &STEEL, B, Rotations::Free).unwrap();
    let w = WaveSpeeds::from_stiffness(&a, effective_density(&cell, &STEEL, MassRule::Cell));
    let iso = regular_honeycomb(STEEL.e_pa, STEEL.nu, 0.1, WallTheory::Beams(4));
    let rho = STEEL.rho_kg_m3 * honeycomb_relative_density(0.1);
    // Isotropic: c1 = √((K + G)/ρ*), c2 = √(G/ρ*), the same along both axes.
    let (c1, c2) = (((iso.k_pa + iso.g_pa) / rho).sqrt(), (iso.g_pa / rho).sqrt());
    for (got, want) in [(w.c1_x_m_s, c1), (w.c1_y_m_s, c1), (w.c2_x_m_s, c2), (w.c2_y_m_s, c2)] {
        assert!(rel(got, want) < 1e-9, "{got} against {want}");
    }
}

#[test]
fn the_rayleigh_speed_is_the_poisson_solids_closed_form_and_the_incompressible_limits_root() {
    use brittle_core::material::rayleigh_over_c2_plane_stress as r;
    // Plane stress at ν = 1/3 is the plane-strain Poisson solid (λ = μ): ξ² = 2 − 2/√3 exactly.
    let poisson = (2.0 - 2.0 / 3f64.sqrt()).sqrt();
    assert!((r(1.0 / 3.0) - poisson).abs() < 1e-14, "{}", r(1.0 / 3.0));
    // At ν = 1 (c2/c1 = 0) y = ξ² solves (2 − y)⁴ = 16(1 − y): the quartic's root in (0, 1) by
    // Newton from 0.9, independent of the bisection.
    let mut y: f64 = 0.9;
    for _ in 0..50 {
        let f = (2.0 - y).powi(4) - 16.0 * (1.0 - y);
        let df = -4.0 * (2.0 - y).powi(3) + 16.0;
        y -= f / df;
    }
    assert!((r(1.0) - y.sqrt()).abs() < 1e-14, "{} against {}", r(1.0), y.sqrt());
    // c_R/c2 rises with ν, and ν outside (−1, 1] is refused as NaN.
    assert!(r(0.0) < r(0.3) && r(0.3) < r(0.96));
    assert!(r(1.2).is_nan() && r(-1.0).is_nan());
}
