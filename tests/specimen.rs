//! Specimen files against the built-in experiments they describe, and their refusals.

mod common;
use brittle_core::kalthoff::{Kalthoff, KalthoffScene};
use brittle_core::specimen::run::SpecimenRun;
use brittle_ensemble::kalthoff_file::KalthoffKeys;
use brittle_ensemble::specimen_file;

fn shipped(name: &str) -> String {
    std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/scenes").join(name)).unwrap()
}

/// The shipped specimen file with its grid and time set (a smaller plate for a test's budget).
fn kw_specimen(nx: usize, time_s: f64) -> brittle_core::specimen::Built {
    let mut t: toml::Table = shipped("kalthoff-winkler-specimen.toml").parse().unwrap();
    t["lattice"]["nx"] = toml::Value::Integer(nx as i64);
    t["stop"]["time_s"] = toml::Value::Float(time_s);
    specimen_file::load(&toml::to_string(&t).unwrap(), "kw-specimen.toml").unwrap()
}

fn kw_builtin(nx: usize, time_s: f64) -> KalthoffScene {
    let text = format!("nx = {nx}\nmax_time_s = {time_s:e}\n{}", shipped("kalthoff-winkler.toml").lines().filter(|l| !l.starts_with("nx") && !l.starts_with("max_time_s")).collect::<Vec<_>>().join("\n"));
    KalthoffKeys::parse(&text, "kw.toml").unwrap().build("kw.toml", None).unwrap().scene
}

#[test]
fn debug_lattices() {
    let b = kw_specimen(201, 90e-6);
    let k = kw_builtin(201, 90e-6);
    let kl = Kalthoff::new(&k).unwrap();
    let sl = SpecimenRun::new(&b, false);
    use brittle_core::pipeline::Experiment;
    let (a, c) = (kl.lattice(), sl.lattice());
    same("x", &a.x, &c.x);
    same("y", &a.y, &c.y);
    same("bi", &a.bi, &c.bi);
    same("bj", &a.bj, &c.bj);
    same("bh", &a.bh, &c.bh);
    same("mass", &a.mass_kg, &c.mass_kg);
    same("alpha", &a.alpha_m2, &c.alpha_m2);
    assert_eq!(kl.setup(), sl.setup());
}

/// Equal arrays, or the first index where they differ.
fn same<T: PartialEq + std::fmt::Debug>(what: &str, a: &[T], b: &[T]) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
        panic!("{what}[{i}]: {:?} against {:?}", a[i], b[i]);
    }
}
