//! `brittle toughness SPECIMEN`: the lattice's own fracture toughness by the boundary-layer
//! (K-field) test of `brittle_core::toughness`, on a disc of the file's lattice (kind, spacing,
//! wall width, element, material, break rule and threshold), at one radius or over 20, 40, 80
//! spacings (`--convergence`).

use crate::Failure;
use brittle_core::specimen::model::Psi0From;
use brittle_core::system::BreakRule;
use brittle_core::toughness::{disc, energy_release_j_m2, k_field, regular_moduli, KField, Moduli, Threshold};
use brittle_core::{Lattice, LatticeKind};
use std::path::Path;

/// The disc radius unless `--radius-cells` says, in spacings.
pub const DEFAULT_RADIUS_CELLS: f64 = 40.0;
/// The radii of `--convergence`, in spacings.
pub const CONVERGENCE_RADII: [f64; 3] = [20.0, 40.0, 80.0];

/// The command's arguments.
pub struct ToughnessArgs<'a> {
    pub file: &'a Path,
    pub json: bool,
    pub radius_cells: Option<f64>,
    pub convergence: bool,
}

/// One row: a radius and what the test gave there.
#[derive(serde::Serialize)]
struct Row {
    radius_over_l: f64,
    k_ic_pa_sqrt_m: f64,
    gamma_c_j_m2: f64,
    k_ic_over_sigma_f_sqrt_l: Option<f64>,
    first_break: [f64; 2],
    runner_up_ratio: f64,
    particles: usize,
    ring_nodes: usize,
}

pub fn toughness(a: &ToughnessArgs) -> Result<u8, Failure> {
    let p = a.file.display().to_string();
    let text = std::fs::read_to_string(a.file).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let def = brittle_ensemble::specimen_file::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
    let (material, alpha) = brittle_core::specimen::build::checked_values(&def).map_err(|e| Failure::input(brittle_ensemble::specimen_file::core_error(&p, e).to_string()))?;
    let d = &def;
    let bad = |key: &str, why: String| Failure::input(format!("{p}: {key}: {why}"));
    let threshold = match (d.fracture.break_rule, d.fracture.strength_pa, d.fracture.psi0_from(), d.fracture.psi0_j_m3) {
        (BreakRule::Stress, Some(s), _, _) => Threshold::Strength(s),
        (BreakRule::Energy | BreakRule::EnergyInTension, _, Psi0From::Value, Some(v)) => Threshold::Psi0(v),
        _ => return Err(bad("fracture", "the test needs the walls' threshold as a material constant: break_rule = \"stress\" with strength_pa, or psi0_from = \"value\" with psi0_j_m3".into())),
    };
    let l = d.lattice.spacing_m.ok_or_else(|| bad("lattice.spacing_m", "the K-field test builds its own disc: give the lattice's spacing_m (its nx counts cells across a domain the test does not use)".into()))?;
    let width = match d.lattice.kind {
        LatticeKind::Triangular => d.lattice.wall_width_over_l.unwrap_or(brittle_core::lattice::triangular::ROW_PITCH_OVER_L0) * l,
        _ => d.lattice.width_over_l() * l,
    };
    let element = d.lattice.element_spec();
    let moduli = regular_moduli(d.lattice.kind, l, width, element, &material, d.material.thickness_m).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let radii: Vec<f64> = if a.convergence { CONVERGENCE_RADII.to_vec() } else { vec![a.radius_cells.unwrap_or(DEFAULT_RADIUS_CELLS)] };
    if let Some(&r) = radii.iter().find(|&&r| !(r.is_finite() && r >= brittle_core::toughness::MIN_RADIUS_SPACINGS)) {
        return Err(Failure::input(format!("--radius-cells: {r}: the disc must be at least {} spacings across its radius", brittle_core::toughness::MIN_RADIUS_SPACINGS)));
    }
    let mut rows = Vec::new();
    for &r in &radii {
        let k = one(d, (&material, alpha), l, r, moduli, threshold).map_err(|e| Failure::input(format!("{p}: {e}")))?;
        let sigma_f = match threshold {
            Threshold::Strength(s) => Some(s),
            Threshold::Psi0(_) => None,
        };
        rows.push(Row {
            radius_over_l: r,
            k_ic_pa_sqrt_m: k.k_ic_pa_sqrt_m,
            gamma_c_j_m2: energy_release_j_m2(moduli, k.k_ic_pa_sqrt_m),
            k_ic_over_sigma_f_sqrt_l: sigma_f.map(|s| k.k_ic_pa_sqrt_m / (s * l.sqrt())),
            first_break: k.first_break,
            runner_up_ratio: k.runner_up_ratio,
            particles: k.particles,
            ring_nodes: k.ring_nodes,
        });
    }
    if a.json {
        let j = serde_json::json!({
            "file": p,
            "lattice": d.lattice.kind.name(),
            "element": element.element.name(),
            "spacing_m": l,
            "wall_width_m": width,
            "relative_density": moduli.relative_density,
            "e_star_pa": moduli.e_pa,
            "nu_star": moduli.nu,
            "rows": rows,
        });
        println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
        return Ok(0);
    }
    println!(
        "{p}: {} lattice, {} walls {:.4} of the spacing wide, spacing {:.4e} m, relative density {:.4}; E* = {:.4e} Pa, ν* = {:.4} (periodic cell); the K-field on the outer {} spacings, rotations free",
        d.lattice.kind.name(),
        element.element.name(),
        width / l,
        l,
        moduli.relative_density,
        moduli.e_pa,
        moduli.nu,
        brittle_core::toughness::RING_SPACINGS
    );
    println!("{:>6} {:>12} {:>12} {:>12} {:>16} {:>9} {:>9}", "R/l", "K_IC Pa√m", "Γc J/m²", "K/(σf√l)", "first break (l)", "next/first", "particles");
    for r in &rows {
        println!(
            "{:>6} {:>12.5e} {:>12.5e} {:>12} {:>16} {:>9.4} {:>9}",
            r.radius_over_l,
            r.k_ic_pa_sqrt_m,
            r.gamma_c_j_m2,
            r.k_ic_over_sigma_f_sqrt_l.map_or("—".to_string(), |v| format!("{v:.5}")),
            format!("({:.2}, {:.2})", r.first_break[0], r.first_break[1]),
            r.runner_up_ratio,
            r.particles
        );
    }
    Ok(0)
}

/// The test at radius `r` spacings.
fn one(d: &brittle_core::specimen::SpecimenDef, (material, alpha): (&brittle_core::Material, brittle_core::Alpha), l: f64, r: f64, moduli: Moduli, threshold: Threshold) -> Result<KField, brittle_core::CoreError> {
    let mut ld = d.lattice.clone();
    ld.nx = None;
    ld.spacing_m = Some(l);
    ld.angle_deg = 0.0;
    let half = (r + 3.0) * l;
    let grid = brittle_core::specimen::build::generate_over(&ld, [-half, -half, half, half])?;
    let dk = disc(&grid, r * l)?;
    let lat = Lattice::from_grid_with(&dk.grid, ld.segments(), d.material.thickness_m, material.rho_kg_m3, d.numerics.mass_rule, alpha, ld.element_spec())?;
    k_field(&lat, &dk, material, d.material.thickness_m, moduli, threshold)
}
