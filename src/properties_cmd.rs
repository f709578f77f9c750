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
    // Each distinct lattice with the sweep points that share it ("" without a sweep).
    let mut lattices: Vec<(Request, Vec<String>)> = Vec::new();
    match file_kind::classify(&text, &p)? {
        Some(file_kind::FileKind::Study) => {
            let study = Study::parse(&text, &p).map_err(bad)?;
            let sweep = study.sweep_axes(&p).map_err(bad)?;
            // The first crack's scene: the lattice does not depend on the crack.
            let crack = study.cracks.first().copied().unwrap_or(2.0);
            for sp in 0..sweep.len() {
                let keys = study.scene_at(&sweep, sp, 0.0, crack, &p).map_err(bad)?;
                let req = Request::from_scene(&keys, &p, study.levels.clone(), a.realisations.unwrap_or(study.realisations), study.seed, a.cells.clone()).map_err(bad)?;
                let label = if sweep.is_empty() { String::new() } else { sweep.label(sp) };
                match lattices.iter_mut().find(|(r, _)| r.same_lattice(&req)) {
                    Some((_, labels)) => labels.push(label),
                    None => lattices.push((req, vec![label])),
                }
            }
        }
        Some(file_kind::FileKind::Scene) | None => {
            let kind = brittle_ensemble::kalthoff_file::scene_kind(&text, &p).map_err(bad)?;
            if kind == brittle_ensemble::kalthoff_file::SceneKind::Specimen {
                // A specimen's lattice: periodic cells of its kind, spacing and walls (a foam's
                // drawn with its own [lattice.voronoi] keys, one seed a realisation).
                let built = brittle_ensemble::specimen_file::load(&text, &p).map_err(bad)?;
                let req = Request::from_specimen(&built, &p, a.realisations, a.cells.clone()).map_err(bad)?;
                lattices.push((req, vec![String::new()]));
            } else if kind != brittle_ensemble::kalthoff_file::SceneKind::Strip {
                return Err(Failure::input(format!("{p}: scene: properties reads a strip scene's, a specimen's or a study's lattice; this file's lattice is built by its experiment")));
            } else {
                let keys = SceneKeys::parse(&text, &p).map_err(bad)?;
                let req = Request::from_scene(&keys, &p, Vec::new(), a.realisations.unwrap_or(if keys.perturbation > 0.0 { 20 } else { 1 }), keys.seed, a.cells.clone()).map_err(bad)?;
                lattices.push((req, vec![String::new()]));
            }
        }
        Some(_) => {
            return Err(Failure::input(format!("{p}: kind: properties reads a strip scene's or study's lattice; this file has no lattice keys of its own")));
        }
    }
    let mut blocks = Vec::new();
    for (req, labels) in &lattices {
        blocks.push((req, labels, measure(req, &p).map_err(bad)?, closed_forms(req)));
    }
    if a.json {
        let all: Vec<serde_json::Value> = blocks.iter().map(|(req, labels, rows, forms)| {
            let m = &req.material;
            serde_json::json!({
                "sweep_points": labels,
                "lattice": req.kind.name(),
                "spacing_m": req.spacing_m,
                "wall_width_over_l": req.wall_width_over_l,
                "wall_segments": req.wall_segments,
                "element": req.element.element.name(),
                "kappa": req.element.kappa,
                "beam_width_over_l": req.beam_width_over_l,
                "thickness_m": req.thickness_m,
                "bulk": { "e_pa": m.e_pa, "nu": m.nu, "g_pa": m.g_pa(), "rho_kg_m3": m.rho_kg_m3, "c2_m_s": m.c2_m_s(), "cd_m_s": m.cd_m_s() },
                "closed_forms": forms,
                "rows": rows,
            })
        }).collect();
        // A scene (or a study without a sweep) has one lattice: its object alone.
        let j = if all.len() == 1 { let mut o = all[0].clone(); o["file"] = serde_json::json!(p); o } else { serde_json::json!({ "file": p, "lattices": all }) };
        println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
        return Ok(0);
    }
    for (req, labels, rows, forms) in &blocks {
        print_block(&p, req, labels, rows, forms);
    }
    Ok(0)
}

fn print_block(p: &str, req: &Request, labels: &[String], rows: &[Row], forms: &[brittle_ensemble::properties::ClosedForm]) {
    let m = &req.material;
    let per_wall = match req.element.element {
        brittle_core::lattice::Element::Frame => format!("one frame element per wall (κ = {})", req.element.kappa),
        brittle_core::lattice::Element::Paper => format!("{} beam{} per wall", req.wall_segments, if req.wall_segments == 1 { "" } else { "s" }),
    };
    let walls = match (req.kind, req.beam_width_over_l) {
        (brittle_core::LatticeKind::Square, None) if req.element.element == brittle_core::lattice::Element::Paper => String::new(),
        (brittle_core::LatticeKind::Square, w) => format!(", beams {} l0 wide, {per_wall}", w.unwrap_or(1.0)),
        (brittle_core::LatticeKind::Triangular, None) => format!(", beams (√3/2)·l0 wide, {per_wall}"),
        (brittle_core::LatticeKind::Triangular, Some(w)) => format!(", beams {w} l0 wide, {per_wall}"),
        (brittle_core::LatticeKind::Honeycomb | brittle_core::LatticeKind::Voronoi | brittle_core::LatticeKind::File, _) => format!(", walls {} L wide, {per_wall}", req.wall_width_over_l),
    };
    let foam = if req.voronoi.is_some() { format!("periodic foams of seeds {}…{} (one a realisation)", req.seed, req.seed + req.realisations as u64 - 1) } else { "periodic cells".to_string() };
    println!("{p}: {} lattice, spacing {:.4} mm{walls}; {foam}, constants per unit thickness", req.kind.name(), req.spacing_m * 1e3);
    if labels.iter().any(|l| !l.is_empty()) {
        println!("sweep points: {}", labels.join(" | "));
    }
    println!("bulk: E = {:.1} GPa, ν = {}, G = {:.1} GPa, c_d = {:.0} m/s, c2 = {:.0} m/s", m.e_pa / 1e9, m.nu, m.g_pa() / 1e9, m.cd_m_s(), m.c2_m_s());
    println!("{:>6} {:>5} {:>3} {:>9} {:>9} {:>7} {:>7} {:>9} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}", "level", "cells", "N", "E1 GPa", "E2 GPa", "ν12", "ν21", "G12 GPa", "ρ*/ρ", "c1x", "c2x", "c1y", "c2y", "c2x|φ0", "c2y|φ0");
    for r in rows {
        print_row(r);
    }
    if !forms.is_empty() {
        println!("closed forms of the regular lattice:");
    }
    for f in forms {
        println!("  {:<32} E = {:.4} GPa, ν = {:.4}, G = {:.4} GPa", f.name, f.e_pa / 1e9, f.nu, f.g_pa / 1e9);
    }
    println!("speeds in m/s, long waves with rotations free; c2·|φ0 with rotations held (a rotational inertia too large to follow the wave); bulk c2 = {:.0} m/s\n", m.c2_m_s());
}

fn print_row(r: &Row) {
    let (m, s) = (&r.mean, &r.sd);
    // A value that rounds to zero prints as 0, not "-0.000" (the square grid's ν12 is 0 to
    // round-off, either sign).
    let fixed = |v: f64, prec: usize| {
        let t = format!("{v:.prec$}");
        if t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { t.trim_start_matches('-').to_string() } else { t }
    };
    let pm = |v: f64, d: f64, scale: f64, prec: usize| if r.realisations > 1 { format!("{}±{}", fixed(v * scale, prec), fixed(d * scale, prec)) } else { fixed(v * scale, prec) };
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
