//! `brittle properties FILE`: the lattice of a strip scene or study measured by static tests of
//! periodic cells, printed as a table (or `--json`), against the bulk and the closed forms.

use crate::{file_kind, read, Failure};
use brittle_ensemble::properties::{closed_forms, measure, Request, Row};
use brittle_ensemble::scene_file::SceneKeys;
use brittle_ensemble::study::Study;
use std::path::Path;

/// What the command line asked for.
pub struct PropertiesArgs<'a> {
    pub file: &'a Path,
    pub json: bool,
    pub cells: Vec<usize>,
    pub realisations: Option<u32>,
}

pub fn properties(a: &PropertiesArgs) -> Result<u8, Failure> {
    let p = a.file.display().to_string();
    let text = read(a.file)?;
    let bad = |e: brittle_ensemble::EnsembleError| Failure::input(e.to_string());
    let req = match file_kind::classify(&text, &p)? {
        Some(file_kind::FileKind::Study) => {
            let study = Study::parse(&text, &p).map_err(bad)?;
            // The template scene with the study's first crack: the lattice does not depend on it.
            let keys = study.scene_for(0.0, study.cracks.first().copied().unwrap_or(2.0));
            Request::from_scene(&keys, &p, study.levels.clone(), a.realisations.unwrap_or(study.realisations), study.seed, a.cells.clone()).map_err(bad)?
        }
        Some(file_kind::FileKind::Scene) | None => {
            if brittle_ensemble::kalthoff_file::scene_kind(&text, &p).map_err(bad)? != brittle_ensemble::kalthoff_file::SceneKind::Strip {
                return Err(Failure::input(format!("{p}: scene: properties reads a strip scene's or study's lattice (lattice, nx, wall_* and [material] keys); this file's lattice is built by its experiment")));
            }
            let keys = SceneKeys::parse(&text, &p).map_err(bad)?;
            Request::from_scene(&keys, &p, Vec::new(), a.realisations.unwrap_or(if keys.perturbation > 0.0 { 20 } else { 1 }), keys.seed, a.cells.clone()).map_err(bad)?
        }
        Some(_) => {
            return Err(Failure::input(format!("{p}: kind: properties reads a strip scene's or study's lattice; this file has no lattice keys of its own")));
        }
    };
    let rows = measure(&req, &p).map_err(bad)?;
    let forms = closed_forms(&req);
    let m = &req.material;
    if a.json {
        let j = serde_json::json!({
            "file": p,
            "lattice": req.kind.name(),
            "spacing_m": req.spacing_m,
            "wall_width_over_l": req.wall_width_over_l,
            "wall_segments": req.wall_segments,
            "thickness_m": req.thickness_m,
            "bulk": { "e_pa": m.e_pa, "nu": m.nu, "g_pa": m.g_pa(), "rho_kg_m3": m.rho_kg_m3, "c2_m_s": m.c2_m_s(), "cd_m_s": m.cd_m_s() },
            "closed_forms": forms,
            "rows": rows,
        });
        println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
        return Ok(0);
    }
    let walls = match req.kind {
        brittle_core::LatticeKind::Square => String::new(),
        brittle_core::LatticeKind::Honeycomb => format!(", walls {} L wide, {} beam{} per wall", req.wall_width_over_l, req.wall_segments, if req.wall_segments == 1 { "" } else { "s" }),
    };
    println!("{p}: {} lattice, spacing {:.4} mm{walls}; periodic cells, constants per unit thickness", req.kind.name(), req.spacing_m * 1e3);
    println!("bulk: E = {:.1} GPa, ν = {}, G = {:.1} GPa, c_d = {:.0} m/s, c2 = {:.0} m/s", m.e_pa / 1e9, m.nu, m.g_pa() / 1e9, m.cd_m_s(), m.c2_m_s());
    println!("{:>6} {:>5} {:>3} {:>9} {:>9} {:>7} {:>7} {:>9} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}", "level", "cells", "N", "E1 GPa", "E2 GPa", "ν12", "ν21", "G12 GPa", "ρ*/ρ", "c1x", "c2x", "c1y", "c2y", "c2x|φ0", "c2y|φ0");
    for r in &rows {
        print_row(r);
    }
    println!("closed forms of the regular lattice:");
    for f in &forms {
        println!("  {:<32} E = {:.4} GPa, ν = {:.4}, G = {:.4} GPa", f.name, f.e_pa / 1e9, f.nu, f.g_pa / 1e9);
    }
    println!("speeds in m/s, long waves with rotations free; c2·|φ0 with rotations held (a rotational inertia too large to follow the wave); bulk c2 = {:.0} m/s", m.c2_m_s());
    Ok(0)
}

fn print_row(r: &Row) {
    let (m, s) = (&r.mean, &r.sd);
    let pm = |v: f64, d: f64, scale: f64, prec: usize| if r.realisations > 1 { format!("{:.*}±{:.*}", prec, v * scale, prec, d * scale) } else { format!("{:.*}", prec, v * scale) };
    println!(
        "{:>6} {:>5} {:>3} {:>9} {:>9} {:>7} {:>7} {:>9} {:>7.4} {:>7.0} {:>7.0} {:>7.0} {:>7.0} {:>7.0} {:>7.0}",
        r.level,
        r.cells_across,
        r.realisations,
        pm(m.e1_pa, s.e1_pa, 1e-9, 3),
        pm(m.e2_pa, s.e2_pa, 1e-9, 3),
        pm(m.nu12, s.nu12, 1.0, 3),
        pm(m.nu21, s.nu21, 1.0, 3),
        pm(m.g12_pa, s.g12_pa, 1e-9, 3),
        m.relative_density,
        m.c1_x_m_s,
        m.c2_x_m_s,
        m.c1_y_m_s,
        m.c2_y_m_s,
        m.c2_x_held_m_s,
        m.c2_y_held_m_s
    );
}
