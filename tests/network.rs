//! Networks read from files (`kind = "file"`): a generated lattice written out and read back
//! runs as the generated one, a file's own moduli act as the elastic series they make, and every
//! fault of a network file is refused with one line naming the file and its line.

mod common;
use brittle_core::pool::Serial;
use brittle_core::specimen::run::Measured;
use brittle_core::specimen::{run_specimen, Built};
use brittle_core::stability::NoMemo;
use brittle_ensemble::specimen_file;
use common::*;
use std::fmt::Write as _;
use std::path::Path;

/// The grid of `b` (its cut walls whole: the file specimen cuts its own pre-crack) as
/// `nodes.csv` and `beams.csv` in `d`, ids counting from `first_id`; `e_pa(i, j)` an optional
/// modulus per wall. Positions are written in Rust's shortest round-trip form: read back, they
/// are the same bits.
fn write_network(b: &Built, d: &Path, first_id: i64, e_pa: &dyn Fn(usize, usize) -> Option<f64>) {
    let g = &b.grid;
    let mut nodes = String::from("id,x_m,y_m\n# a comment line is skipped\n");
    for p in 0..g.len() {
        writeln!(nodes, "{},{},{}", first_id + p as i64, g.x[p], g.y[p]).unwrap();
    }
    let mut beams = String::from("i,j,thickness_m,E_pa\n");
    for w in &g.walls {
        let e = e_pa(w.i as usize, w.j as usize).map(|e| e.to_string()).unwrap_or_default();
        writeln!(beams, "{},{},{},{e}", first_id + w.i as i64, first_id + w.j as i64, w.width_m).unwrap();
    }
    write(d, "nodes.csv", &nodes);
    write(d, "beams.csv", &beams);
}

/// The specimen `text` on the network in its folder: the `[lattice]` table replaced.
fn on_file(text: &str, lattice: &str) -> String {
    let start = text.find("[lattice]").unwrap();
    let end = start + text[start..].find("\n[material]").unwrap();
    format!("{}[lattice]\nkind = \"file\"\n[lattice.file]\nnodes = \"nodes.csv\"\nbeams = \"beams.csv\"\n{}", &text[..start], &text[end..]).replace("[lattice]\nkind = \"square\"\nnx = 21", lattice)
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/scenes").join(name)).unwrap()
}

/// The shipped honeycomb strip (46 cells, five cut, the static pre-load at the critical
/// opening, Ψ0 from the pre-load) and the same strip written as a network and read back: the
/// same particles and beams in another numbering (bands of 1.5 L, x within a band), the same
/// cells traced as the planar network's faces. The opening is set from the generated strip's
/// a (a network has no cell pitch: its critical opening counts the pre-crack's segment), so the
/// two runs differ only in the order sums are taken: the same status and steps, and the crack
/// speed to rounding.
#[test]
fn a_honeycomb_strip_read_from_a_file_runs_as_the_generated_one() {
    let d = tmp("network", "strip");
    // A network has no generated middle row to stretch about: both start from the affine fit.
    let text = shipped("strip-honeycomb-specimen.toml").replace("preload_start = \"stretch\"", "preload_start = \"affine\"");
    let generated = specimen_file::load(&text, "strip.toml").unwrap();
    let a0 = brittle_core::lattice::pre_crack_length_m(generated.lattice.kind, generated.precracks[0].walls.len(), generated.lattice.spacing_m);
    let vc = brittle_core::strip::nilsson_opening_m(generated.lattice.height_m, a0, &generated.material);
    let fixed = text.replace("critical_opening = { precrack = \"crack\", factor = 1.0 }", &format!("value_m = {vc}")).replace("critical_opening = { precrack = \"crack\", factor = -1.0 }", &format!("value_m = {}", -vc));
    let generated = specimen_file::load(&fixed, "strip.toml").unwrap();
    write_network(&generated, &d, 1, &|_, _| None);
    // The generator rounds 2h to whole rows, past the file's rectangle: the network's own
    // bounding box is its domain.
    let file_text = on_file(&fixed, "").replace("rectangle_m = [[0.0, 0.0], [0.305, 0.23]]", "");
    let f = write(&d, "strip-file.toml", &file_text);
    let read = specimen_file::load(&file_text, &f.display().to_string()).unwrap();
    assert_eq!(read.lattice.particles(), generated.lattice.particles());
    assert_eq!(read.lattice.bonds(), generated.lattice.bonds());
    assert_eq!(read.precracks[0].walls.len(), 5, "the pre-crack cuts the same five walls");
    assert_eq!(read.grid.cells(), generated.grid.cells(), "the planar network's faces are the honeycomb's cells");
    let total = |b: &Built| b.lattice.total_mass_kg();
    assert!((total(&read) / total(&generated) - 1.0).abs() < 1e-12, "the same mass");
    let (a, b) = (run_specimen(&generated, false, &Serial, &NoMemo).unwrap(), run_specimen(&read, false, &Serial, &NoMemo).unwrap());
    assert_eq!(a.status, b.status, "status");
    assert_eq!(a.broken_bonds, b.broken_bonds, "broken beams");
    let speed = |r: &brittle_core::specimen::SpecimenResult| match &r.measurements[0] {
        Measured::Crack { crack, .. } => crack.mean_velocity_m_s.unwrap(),
        _ => panic!("a crack"),
    };
    let (va, vb) = (speed(&a), speed(&b));
    // Measured: 5.6e-15 apart, the same steps.
    assert!(va > 0.0 && (vb / va - 1.0).abs() < 1e-12, "crack speed {vb} m/s read from the file against {va} m/s generated");
    assert_eq!(a.steps, b.steps, "steps");
}

fn static_force(b: &Built) -> f64 {
    let r = run_specimen(b, false, &Serial, &NoMemo).unwrap();
    let Measured::Reaction { series, .. } = &r.measurements[0] else { panic!("a reaction") };
    series.force_n[0]
}

/// A square plate's grid written as a network, its upper rows' beams given three times the bulk
/// modulus in the file's `E_pa` column: pulled statically, the grid (ν = 0) is its rows of
/// vertical beams in series, F = E·B·W·u / (l0·(n_low + n_high/3)); with no `E_pa` it is the
/// generated plate's E·B·W·u/H. Both to rounding (the static solve's residual, 1e-9).
#[test]
fn a_networks_own_moduli_pull_as_rows_in_series() {
    for nx in [11, 21] {
        let d = tmp("network", &format!("moduli-{nx}"));
        let text = PULLED_PLATE.replace("nx = 21", &format!("nx = {nx}"));
        let generated = specimen_file::load(&text, "plate.toml").unwrap();
        let f_generated = static_force(&generated);
        let g = &generated.grid;
        let (y0, y1) = g.y.iter().fold((f64::MAX, f64::MIN), |(a, c), &y| (a.min(y), c.max(y)));
        let mid = 0.5 * (y0 + y1);
        let e = generated.material.e_pa;
        // The grid rounds its rows past the rectangle: the network's bounding box is its domain.
        let f = write(&d, "plate.toml", &on_file(&text, "").replace("rectangle_m = [[0.0, 0.0], [0.02, 0.03]]", ""));
        write_network(&generated, &d, 100, &|_, _| None);
        let plain = specimen_file::load(&std::fs::read_to_string(&f).unwrap(), &f.display().to_string()).unwrap();
        assert!((static_force(&plain) / f_generated - 1.0).abs() < 1e-9, "nx = {nx}: the network pulls as the generated plate");
        write_network(&generated, &d, 100, &|i, j| (g.y[i] >= mid - 1e-12 && g.y[j] >= mid - 1e-12).then_some(3.0 * e));
        let stiff = specimen_file::load(&std::fs::read_to_string(&f).unwrap(), &f.display().to_string()).unwrap();
        let l0 = g.spacing_m;
        let rows = ((y1 - y0) / l0).round();
        // Rows of vertical beams with both ends in the upper half.
        let mut levels: Vec<f64> = g.y.iter().copied().filter(|&y| y >= mid - 1e-12).collect();
        levels.sort_by(f64::total_cmp);
        levels.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let high = (levels.len() - 1) as f64;
        let (width, b_m, u) = (g.x.iter().cloned().fold(f64::MIN, f64::max) - g.x.iter().cloned().fold(f64::MAX, f64::min), 0.01, 3e-6);
        let expected = e * b_m * width * u / (l0 * ((rows - high) + high / 3.0));
        let got = static_force(&stiff);
        assert!((got / expected - 1.0).abs() < 1e-9, "nx = {nx}: {got} N against the series' {expected} N");
    }
}

/// Every fault of a network file: one line naming the network's file and its line (or JSON
/// entry) and the reason, exit status 2, nothing written.
#[test]
fn bad_network_files_are_refused_with_one_line_naming_the_file_and_line() {
    let d = tmp("network", "refusals");
    let good_nodes = "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,0.01,0.01\n4,0.0,0.01\n";
    let good_beams = "i,j,thickness_m\n1,2,0.001\n2,3,0.001\n3,4,0.001\n4,1,0.001\n";
    let spec = PULLED_PLATE.replace("[lattice]\nkind = \"square\"\nnx = 21", "[lattice]\nkind = \"file\"\n[lattice.file]\nnodes = \"nodes.csv\"\nbeams = \"beams.csv\"").replace("rectangle_m = [[0.0, 0.0], [0.02, 0.03]]", "");
    type Case<'a> = (&'a str, &'a str, &'a str, &'a str, &'a str);
    let cases: &[Case] = &[
        // (what, nodes, beams, the specimen's edit "from" → "to", what the message names)
        ("a repeated beam", good_nodes, "i,j,thickness_m\n1,2,0.001\n2,3,0.001\n3,4,0.001\n4,1,0.001\n2,1,0.001\n", "", "beams.csv: line 6: beam 2–1 repeats line 2"),
        ("a dangling id", good_nodes, "i,j,thickness_m\n1,2,0.001\n2,3,0.001\n3,4,0.001\n4,9,0.001\n", "", "beams.csv: line 5: node 9 is not in"),
        ("a zero-length beam", "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,0.01,0.01\n4,0.01,0.01\n", good_beams, "", "beams.csv: line 4: nodes 3 and 4 are at the same point"),
        ("a disconnected piece", "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,0.01,0.01\n4,0.0,0.01\n5,0.1,0.1\n6,0.11,0.1\n", "i,j,thickness_m\n1,2,0.001\n2,3,0.001\n3,4,0.001\n4,1,0.001\n5,6,0.001\n", "", "nodes.csv: line 6: node 5 is in a piece of 2 node(s)"),
        ("a node on no beam", "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,0.01,0.01\n4,0.0,0.01\n7,0.005,0.005\n", good_beams, "", "nodes.csv: line 6: node 7 is on no beam"),
        ("a repeated node id", "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,0.01,0.01\n2,0.0,0.01\n", good_beams, "", "nodes.csv: line 5: node id 2 repeats line 3"),
        ("a beam to itself", good_nodes, "i,j,thickness_m\n1,2,0.001\n2,3,0.001\n3,4,0.001\n4,4,0.001\n", "", "beams.csv: line 5: beam joins node 4 to itself"),
        ("a word for a number", "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,one,0.01\n4,0.0,0.01\n", good_beams, "", "nodes.csv: line 4: x_m \"one\" is not a number"),
        ("a non-finite position", "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,inf,0.01\n4,0.0,0.01\n", good_beams, "", "nodes.csv: line 4: node 3 is at (inf"),
        ("a negative thickness", good_nodes, "i,j,thickness_m\n1,2,0.001\n2,3,-0.001\n3,4,0.001\n4,1,0.001\n", "", "beams.csv: line 3: thickness_m -0.001"),
        ("a zero modulus", good_nodes, "i,j,thickness_m,E_pa\n1,2,0.001,\n2,3,0.001,0\n3,4,0.001,\n4,1,0.001,\n", "", "beams.csv: line 3: E_pa 0"),
        ("an unknown column", good_nodes, "i,j,width_m\n1,2,0.001\n", "", "beams.csv: line 1: unknown column \"width_m\""),
        ("a missing column", "id,x_m\n1,0.0\n", good_beams, "", "nodes.csv: line 1: no column \"y_m\""),
        ("a short row", good_nodes, "i,j,thickness_m\n1,2,0.001\n2,3\n", "", "beams.csv: line 3:"),
        ("a missing file", good_nodes, good_beams, "beams = \"beams.csv\"|beams = \"nowhere.csv\"", "nowhere.csv:"),
        ("a loaded table written by hand", good_nodes, good_beams, "beams = \"beams.csv\"|beams = \"beams.csv\"\n[lattice.file.loaded]\nx_m = [0.0, 1.0]\ny_m = [0.0, 0.0]\ni = [0]\nj = [1]\nthickness_m = [0.1]", "lattice.file.loaded: is filled from the network's files"),
        ("an nx beside a file", good_nodes, good_beams, "kind = \"file\"|kind = \"file\"\nnx = 4", "lattice: a network read from a file has its own spacing"),
        ("a file table on a square grid", good_nodes, good_beams, "kind = \"file\"|kind = \"square\"\nnx = 4", "lattice.file: applies to kind = \"file\" only"),
        ("both CSV and JSON", good_nodes, good_beams, "beams = \"beams.csv\"|beams = \"beams.csv\"\nnetwork = \"net.json\"", "lattice.file: give nodes and beams"),
        ("a turned file network", good_nodes, good_beams, "kind = \"file\"|kind = \"file\"\nangle_deg = 30.0", "lattice.angle_deg: a network read from a file lies as its coordinates say"),
        ("a JSON syntax error", good_nodes, good_beams, "nodes = \"nodes.csv\"\nbeams = \"beams.csv\"|network = \"net.json\"", "net.json: line 3:"),
    ];
    for (what, nodes, beams, edit, names) in cases {
        write(&d, "nodes.csv", nodes);
        write(&d, "beams.csv", beams);
        write(&d, "net.json", "{\"nodes\": [{\"id\": 1, \"x_m\": 0.0, \"y_m\": 0.0}],\n \"beams\": [\n  {\"i\": 1 \"j\": 2, \"thickness_m\": 0.001}]}\n");
        let text = match edit.split_once('|') {
            Some((from, to)) => {
                assert!(spec.contains(from), "{what}: the specimen holds {from:?}");
                spec.replacen(from, to, 1)
            }
            None => spec.clone(),
        };
        let f = write(&d, "bad.toml", &text);
        let out = d.join("out");
        let o = brittle().arg("run").arg(&f).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: one line: {err}");
        assert!(err.contains(names), "{what}: expected {names:?} in: {err}");
        assert!(!out.exists(), "{what}: nothing written");
    }
}

/// The JSON form reads to the same network as the CSV pair, and a network whose beams cross
/// (two fibres over each other) has no cells, so a crack measurement on it is refused by name.
#[test]
fn a_json_network_is_the_csv_network_and_crossing_fibres_have_no_cells() {
    let d = tmp("network", "json");
    let json = r#"{"nodes": [{"id": 1, "x_m": 0.0, "y_m": 0.0}, {"id": 2, "x_m": 0.01, "y_m": 0.0}, {"id": 3, "x_m": 0.01, "y_m": 0.01}, {"id": 4, "x_m": 0.0, "y_m": 0.01}],
 "beams": [{"i": 1, "j": 2, "thickness_m": 0.001}, {"i": 2, "j": 3, "thickness_m": 0.001}, {"i": 3, "j": 4, "thickness_m": 0.001, "E_pa": 4e11}, {"i": 4, "j": 1, "thickness_m": 0.001}]}"#;
    write(&d, "net.json", json);
    write(&d, "nodes.csv", "id,x_m,y_m\n1,0.0,0.0\n2,0.01,0.0\n3,0.01,0.01\n4,0.0,0.01\n");
    write(&d, "beams.csv", "i,j,thickness_m,E_pa\n1,2,0.001,\n2,3,0.001,\n3,4,0.001,4e11\n4,1,0.001,\n");
    let spec = |file: &str| PULLED_PLATE.replace("[lattice]\nkind = \"square\"\nnx = 21", &format!("[lattice]\nkind = \"file\"\n[lattice.file]\n{file}")).replace("rectangle_m = [[0.0, 0.0], [0.02, 0.03]]", "");
    let p = d.join("s.toml").display().to_string();
    let a = specimen_file::parse(&spec("network = \"net.json\""), &p).unwrap();
    let b = specimen_file::parse(&spec("nodes = \"nodes.csv\"\nbeams = \"beams.csv\""), &p).unwrap();
    // (Debug: an empty E_pa is NaN, which no == holds.)
    assert_eq!(format!("{:?}", a.lattice.file.as_ref().unwrap().loaded), format!("{:?}", b.lattice.file.as_ref().unwrap().loaded));
    let square = specimen_file::load(&spec("network = \"net.json\""), &p).unwrap();
    assert_eq!(square.grid.cells(), 1, "a square of four beams is one cell");
    assert!((square.grid.cell_area(0) - 1e-4).abs() < 1e-18);
    // Two diagonals added: they cross at the centre.
    write(&d, "beams.csv", "i,j,thickness_m\n1,2,0.001\n2,3,0.001\n3,4,0.001\n4,1,0.001\n1,3,0.001\n2,4,0.001\n");
    let crossed = specimen_file::load(&spec("nodes = \"nodes.csv\"\nbeams = \"beams.csv\""), &p).unwrap();
    assert_eq!(crossed.grid.cells(), 0, "crossing beams make no planar cells");
    let with_crack = spec("nodes = \"nodes.csv\"\nbeams = \"beams.csv\"").replace("[stop]", "[[measurements]]\nname = \"c\"\nkind = \"crack\"\nfrom_m = [0.0, 0.005]\ndirection = [1.0, 0.0]\n[stop]");
    let f = write(&d, "crack.toml", &with_crack);
    let o = brittle().arg("run").arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("measurements.c") && err.contains("cross"), "{err}");
}

/// `brittle export` of the shipped frame plate reads back as the same specimen. The network's
/// nodes are the grid's to the bit, but a network is renumbered in bands, so the sums run in
/// another order: the same status, steps, Ψ0 and broken walls at the same places, their times
/// and the ledger to rounding (1e-12 relative seen; 1e-9 asked). The shipped
/// `examples/network/` is what the command writes today; a strip scene file is refused.
#[test]
fn an_exported_specimen_runs_as_the_generated_one_and_the_shipped_example_is_current() {
    let d = common::tmp("network", "export");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plate = root.join("studies/scenes/frame-honeycomb-pull.toml");
    let out = common::brittle().current_dir(root).arg("export").arg("studies/scenes/frame-honeycomb-pull.toml").arg("--out").arg(&d).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let run = |p: &Path| {
        let o = common::brittle().arg("run").arg(p).arg("--json").output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for k in ["wall_s", "lattice"] {
            j.as_object_mut().unwrap().remove(k);
        }
        j
    };
    let (g, r) = (run(&plate), run(&d.join("specimen.toml")));
    assert!(g["broken_bonds"].as_u64().unwrap() > 0);
    for k in ["status", "steps", "psi0", "broken_bonds", "off_crack_broken", "particles", "bonds"] {
        assert_eq!(g[k], r[k], "{k}");
    }
    let close = |a: &serde_json::Value, b: &serde_json::Value, what: &str| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300), "{what}: {a:e} against {b:e}");
    };
    for (a, b) in g["breaks"].as_array().unwrap().iter().zip(r["breaks"].as_array().unwrap()) {
        for k in ["t_s", "x_m", "y_m", "energy_j"] {
            close(&a[k], &b[k], k);
        }
    }
    for k in ["strain_j", "kinetic_j", "external_j", "broken_j"] {
        close(&g["ledger"][k], &r["ledger"][k], k);
    }
    close(&g["dt_crit_s"], &r["dt_crit_s"], "dt_crit_s");
    for f in ["nodes.csv", "beams.csv", "specimen.toml"] {
        assert_eq!(std::fs::read_to_string(d.join(f)).unwrap(), std::fs::read_to_string(root.join("examples/network").join(f)).unwrap(), "examples/network/{f} is not what `brittle export` writes");
    }
    let o = common::brittle().arg("export").arg(root.join("studies/scenes/strip-honeycomb.toml")).arg("--out").arg(d.join("strip")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("scene:") && err.contains("strip-honeycomb-specimen.toml") || err.contains("specimen twin"), "{err}");
    assert!(!d.join("strip").exists(), "a refused export wrote its folder");
}

/// Issue 44 (item 6), cause first: a network's Ψ0 from the calibration strip (the default) was
/// refused only when the run calibrated, so `check` passed what `run` refused. Both now give
/// the same one line, exit 2.
#[test]
fn check_refuses_a_network_with_no_psi0_it_can_calibrate_as_run_does() {
    let d = common::tmp("network", "check-psi0");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/network");
    for f in ["nodes.csv", "beams.csv"] {
        std::fs::copy(root.join(f), d.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(root.join("specimen.toml")).unwrap().replace("break_rule = \"stress\"", "break_rule = \"energy\"").replace("strength_pa = 400000000.0\n", "");
    let p = write(&d, "strip-psi0.toml", &text);
    let mut lines = Vec::new();
    for cmd in ["check", "run"] {
        let o = common::brittle().arg(cmd).arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        assert!(err.contains("fracture.psi0_from") && err.contains("psi0_from = \"value\" with psi0_j_m3"), "{cmd}: {err}");
        lines.push(err);
    }
    assert_eq!(lines[0], lines[1]);
}
