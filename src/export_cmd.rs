//! `brittle export SPECIMEN --out DIR`: a generated specimen's lattice written out as a network
//! (`nodes.csv`, `beams.csv`) with the specimen file that reads it back (`specimen.toml`: the
//! same file with its `[lattice]` table naming the network), the starting point for a lattice
//! of one's own — edit the CSVs, keep the regions, loads and measurements.

use crate::Failure;
use std::fmt::Write as _;
use std::path::Path;

/// Export the specimen file `file` into `out`.
pub fn export(file: &Path, out: &Path) -> Result<u8, Failure> {
    let p = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    if !text.lines().any(|l| l.split('#').next().unwrap_or_default().replace(' ', "") == "scene=\"specimen\"") {
        return Err(Failure::input(format!("{p}: scene: export writes a specimen file's lattice (scene = \"specimen\"); every strip scene has a specimen twin in studies/scenes (strip-*-specimen.toml)")));
    }
    let b = brittle_ensemble::specimen_file::load(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
    if b.def.lattice.kind == brittle_core::LatticeKind::File {
        return Err(Failure::input(format!("{p}: lattice.kind: the lattice is a network already (its files are {})", network_files(&b.def.lattice))));
    }
    let g = &b.grid;
    let mut nodes = String::from("id,x_m,y_m\n");
    for k in 0..g.len() {
        // Rust's shortest representation that reads back as the same f64: the network is the
        // grid to the bit.
        writeln!(nodes, "{k},{:?},{:?}", g.x[k], g.y[k]).expect("a String takes every write");
    }
    let mut beams = String::from("i,j,thickness_m\n");
    for w in &g.walls {
        writeln!(beams, "{},{},{:?}", w.i, w.j, w.width_m).expect("a String takes every write");
    }
    std::fs::create_dir_all(out).map_err(|e| Failure::input(format!("{}: {e}", out.display())))?;
    let strip_psi0 = match (b.def.fracture.break_rule, b.def.fracture.psi0_from()) {
        (brittle_core::system::BreakRule::Stress, _) => f64::NAN,
        (_, brittle_core::specimen::model::Psi0From::Strip) => brittle_core::specimen::run::SpecimenRun::new(&b, false).and_then(|r| r.fracture_psi0()).map_err(|e| Failure::input(format!("{p}: {e}")))?,
        _ => f64::NAN,
    };
    let specimen = on_network(&b.def, g, strip_psi0, &p)?;
    for (name, body) in [("nodes.csv", &nodes), ("beams.csv", &beams), ("specimen.toml", &specimen)] {
        brittle_report::write_atomic(&out.join(name), body.as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    }
    println!("{p}: {} nodes and {} beams of its {} lattice → {}/nodes.csv, beams.csv; {}/specimen.toml reads them back", g.len(), g.walls.len(), g.kind.name(), out.display(), out.display());
    Ok(0)
}

fn network_files(l: &brittle_core::specimen::model::LatticeDef) -> String {
    let f = l.file.as_ref();
    [f.and_then(|f| f.nodes.as_deref()), f.and_then(|f| f.beams.as_deref()), f.and_then(|f| f.network.as_deref())].into_iter().flatten().collect::<Vec<_>>().join(", ")
}

/// The specimen `def` on the network: its `[lattice]` naming the files (the walls' element,
/// beams per wall and shear factor kept; the generator's keys dropped, since the files now say
/// where every node and beam is), Ψ0 of a calibration strip written as the value `psi0` (a
/// network has no regular strip of its own), and its domain the network's bounding box (the generated
/// lattice already fills the file's outline, carved, with its holes; its rows may stand a
/// fraction of a cell past a rectangle's sides, which a network's outline would cut away).
fn on_network(def: &brittle_core::specimen::SpecimenDef, g: &brittle_core::Grid, psi0: f64, from: &str) -> Result<String, Failure> {
    use brittle_core::specimen::model::{LatticeDef, NetworkFileDef};
    let l = &def.lattice;
    let mut d = def.clone();
    d.lattice = LatticeDef {
        kind: brittle_core::LatticeKind::File,
        nx: None,
        spacing_m: None,
        voronoi: None,
        file: Some(NetworkFileDef { nodes: Some("nodes.csv".into()), beams: Some("beams.csv".into()), network: None, loaded: None }),
        wall_width_over_l: None,
        element: l.element,
        kappa: l.kappa,
        wall_segments: l.wall_segments.filter(|&n| n > 1),
        angle_deg: 0.0,
    };
    // A network has no regular strip to calibrate on: the strip's Ψ0 is written as a value.
    if d.fracture.break_rule != brittle_core::system::BreakRule::Stress && d.fracture.psi0_from() == brittle_core::specimen::model::Psi0From::Strip {
        d.fracture.psi0_j_m3 = Some(psi0);
        d.fracture.psi0_from = Some(brittle_core::specimen::model::Psi0From::Value);
    }
    let [x0, y0, x1, y1] = brittle_core::specimen::build::grid_bounds(g);
    d.domain.rectangle_m = Some([[x0, y0], [x1, y1]]);
    d.domain.polygon_m = None;
    let body = toml::to_string(&d).map_err(|e| Failure { code: 1, message: format!("writing the specimen file: {e}") })?;
    Ok(format!("# {from} with its lattice written as a network by `brittle export`: nodes.csv and beams.csv.\n{body}"))
}
