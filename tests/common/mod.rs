//! Helpers the end-to-end tests share: the program, a fresh temporary folder per test, files,
//! and tables compared without the one column allowed to differ (`wall_s`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The `brittle` program under test.
pub fn brittle() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brittle"))
}

/// An empty folder for one test, named after the test file, the process and `name`.
pub fn tmp(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write `text` to `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A CSV's lines with the wall-clock column removed (the only column allowed to differ).
pub fn csv_without_wall(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_s");
    let keep = |l: &str| -> String { l.split(',').enumerate().filter(|(k, _)| Some(*k) != wall).map(|(_, v)| v).collect::<Vec<_>>().join(",") };
    std::iter::once(keep(&header.join(","))).chain(lines.map(keep)).collect()
}
/// A square plate (21 particles across, 20 × 30 mm, 10 mm thick) clamped at the bottom and
/// pulled up by 3 µm at its top, statically pre-loaded, its top's reaction measured.
pub const PULLED_PLATE: &str = r#"
scene = "specimen"
name = "pulled"
[lattice]
kind = "square"
nx = 21
[material]
thickness_m = 0.01
[domain]
rectangle_m = [[0.0, 0.0], [0.02, 0.03]]
[[regions]]
name = "bottom"
edge = "bottom"
[[regions]]
name = "top"
edge = "top"
[[supports]]
region = "bottom"
dofs = ["ux", "uy", "phi"]
[[supports]]
region = "top"
dofs = ["ux", "phi"]
[[loads]]
region = "top"
dof = "uy"
value_m = 3e-6
[fracture]
psi0_from = "value"
psi0_j_m3 = 1e12
[[measurements]]
name = "pull"
kind = "reaction"
region = "top"
dof = "uy"
[stop]
time_s = 1e-7
[numerics]
preload = true
"#;

pub mod server;

/// A specimen file's run on a serial pool and on two rayon threads, each record as JSON without
/// its wall clock: the two must be equal bit for bit.
pub fn specimen_on_one_and_two_threads(text: &str, name: &str, keep_final_state: bool) -> (serde_json::Value, serde_json::Value) {
    let b = brittle_ensemble::specimen_file::load(text, name).unwrap();
    let memo = brittle_core::stability::NoMemo;
    let one = brittle_core::specimen::run_specimen(&b, keep_final_state, &brittle_core::pool::Serial, &memo).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let two = pool.install(|| brittle_core::specimen::run_specimen(&b, keep_final_state, &brittle_ensemble::pool::RayonPool, &memo).unwrap());
    let json = |r: &brittle_core::specimen::SpecimenResult| {
        let mut j = serde_json::to_value(r).unwrap();
        j.as_object_mut().unwrap().remove("wall_s");
        j
    };
    (json(&one), json(&two))
}
