//! Specimen files against the built-in experiments they describe, the physics of their supports,
//! loads and probes, and their refusals.

mod common;
use brittle_core::kalthoff::{run_kalthoff, KalthoffScene};
use brittle_core::pool::Serial;
use brittle_core::specimen::run::{Measured, SpecimenRun};
use brittle_core::specimen::{run_specimen, Built};
use brittle_core::stability::NoMemo;
use brittle_ensemble::kalthoff_file::KalthoffKeys;
use brittle_ensemble::specimen_file;
use common::*;

// The built-in scenes run as specimens themselves (strip, Kalthoff–Winkler, hammer), so a
// "file against built-in" test compares what the file builds — nodes, walls, regions, loads,
// pre-cracks — with what the generator builds, through one experiment: it checks construction,
// and is named for it. The measurements themselves are pinned to independent numbers
// elsewhere (the reaction E·B·W·u/H, the ledger's closure, Lekhnitskii's concentration, the
// strip's G against γf, the committed tables rerun in tests/committed.rs).
fn shipped(name: &str) -> String {
    std::fs::read_to_string(shipped_path(name)).unwrap()
}

fn shipped_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/scenes").join(name)
}

/// The shipped Kalthoff–Winkler specimen file as a TOML table.
fn kw_table() -> toml::Table {
    shipped("kalthoff-winkler-specimen.toml").parse().unwrap()
}

fn load(t: &toml::Table) -> Built {
    specimen_file::load(&toml::to_string(t).unwrap(), "kw-specimen.toml").unwrap()
}

/// The shipped built-in scene file with its lattice, grid and time set.
fn kw_builtin(lattice: &str, nx: usize, time_s: f64) -> KalthoffScene {
    let file = shipped("kalthoff-winkler.toml");
    let rest: Vec<&str> = file.lines().filter(|l| !(l.starts_with("nx") || l.starts_with("max_time_s") || l.starts_with("lattice"))).collect();
    let text = format!("lattice = \"{lattice}\"\nnx = {nx}\nmax_time_s = {time_s:e}\n{}", rest.join("\n"));
    KalthoffKeys::parse(&text, "kw.toml").unwrap().build("kw.toml", None).unwrap().scene
}

/// Equal arrays, or the first index where they differ.
fn same<T: PartialEq + std::fmt::Debug>(what: &str, a: &[T], b: &[T]) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
        panic!("{what}[{i}]: {:?} against {:?}", a[i], b[i]);
    }
}

/// Run both and compare every measured field bit for bit (wall time aside): the shipped file,
/// written by hand, against the scene file's plate, which runs as the specimen its parameters
/// describe.
fn assert_same_run(b: &Built, k: &KalthoffScene) {
    use brittle_core::pipeline::Experiment;
    let exp = SpecimenRun::new(b, false).unwrap();
    let plate = brittle_core::Lattice::from_grid(&k.grid, k.wall_segments, k.thickness_m, k.material.rho_kg_m3, k.mass_rule, k.alpha).unwrap();
    let (x, y) = (exp.lattice(), &plate);
    same("x", &x.x, &y.x);
    same("y", &x.y, &y.y);
    same("bi", &x.bi, &y.bi);
    same("bj", &x.bj, &y.bj);
    same("bh", &x.bh, &y.bh);
    same("mass", &x.mass_kg, &y.mass_kg);
    let s = run_specimen(b, false, &Serial, &NoMemo).unwrap();
    let r = run_kalthoff(k).unwrap();
    assert_eq!(s.status, r.status);
    assert_eq!((s.psi0.to_bits(), s.dt_s.to_bits(), s.dt_crit_s.to_bits(), s.steps), (r.psi0.to_bits(), r.dt_s.to_bits(), r.dt_crit_s.to_bits(), r.steps));
    assert_eq!((s.broken_bonds, s.off_crack_broken), (r.broken_bonds, r.off_crack_broken));
    assert_eq!(s.ledger, r.ledger);
    assert_eq!(s.max_ledger_closure.to_bits(), r.max_ledger_closure.to_bits());
    assert_eq!(&s.crack("upper").unwrap().path, &r.upper);
    assert_eq!(&s.crack("lower").unwrap().path, &r.lower);
    assert!(r.upper.bonds > 0 && r.broken_bonds > 0, "the comparison needs a run that cracks: {} broken", r.broken_bonds);
}

/// The shipped specimen file on another grid: the notch lines on that grid's rows (the
/// generators round the rows, so the centre line moves with the grid) and the struck nodes
/// between them, as the built-in plate `k` has them.
fn on_grid_of(k: &KalthoffScene, lattice: &str, nx: usize, time_s: f64) -> Built {
    let mut t = kw_table();
    t["lattice"]["kind"] = toml::Value::String(lattice.into());
    t["lattice"]["nx"] = toml::Value::Integer(nx as i64);
    t["stop"]["time_s"] = toml::Value::Float(time_s);
    for (n, y) in k.notches.line_y_m.iter().enumerate() {
        for end in ["from_m", "to_m"] {
            t["precracks"][n][end][1] = toml::Value::Float(*y);
        }
    }
    let (lo, hi) = (k.notches.line_y_m[1], k.notches.line_y_m[0]);
    t["regions"][0]["box_m"] = toml::Value::try_from([[-1e-3, lo + 1e-6], [1e-4, hi - 1e-6]]).unwrap();
    let b = load(&t);
    assert_eq!(b.region("struck").unwrap().nodes, k.notches.struck, "the struck edge");
    b
}

#[test]
fn the_shipped_kalthoff_winkler_file_builds_the_generators_plate_and_runs_it_to_the_same_bits() {
    // Both shipped files as they are: 201 particles across, 90 µs (about 20 s each).
    let b = load(&kw_table());
    let k = kw_builtin("square", 201, 90e-6);
    assert_eq!([b.precracks[0].from_m[1], b.precracks[1].from_m[1]], k.notches.line_y_m, "the snapped notch lines");
    assert_eq!(b.region("struck").unwrap().nodes, k.notches.struck, "the struck edge");
    assert_same_run(&b, &k);
}

#[test]
fn a_kalthoff_winkler_file_builds_the_generators_small_square_plate() {
    let k = kw_builtin("square", 41, 60e-6);
    assert_same_run(&on_grid_of(&k, "square", 41, 60e-6), &k);
}

#[test]
fn a_kalthoff_winkler_file_builds_the_generators_honeycomb_plate() {
    let k = kw_builtin("honeycomb", 24, 60e-6);
    assert_same_run(&on_grid_of(&k, "honeycomb", 24, 60e-6), &k);
}

/// A plate on a bottom support pulled statically at its top by u0: the square lattice carries
/// uniaxial stress with no lateral coupling (ν = 0), each column of beams a bar of E·l0·B
/// (the edge columns l0/2 wide), so the top's reaction is E·B·W·u0/H. A beam's axial strain is
/// linear in a stretch along its axis, so what is left is the static solve's residual (1e-10 of
/// the largest bond force; 9e-13 measured at nx = 21).
#[test]
fn a_statically_pulled_square_plate_reacts_with_e_b_w_u_over_h() {
    for nx in [11, 21, 41] {
        let text = PULLED_PLATE.replace("nx = 21", &format!("nx = {nx}"));
        let b = specimen_file::load(&text, "pulled.toml").unwrap();
        let r = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
        let Measured::Reaction { series, .. } = &r.measurements[0] else { panic!("a reaction") };
        let (x0, x1) = b.lattice.x.iter().fold((f64::MAX, f64::MIN), |(a, c), &x| (a.min(x), c.max(x)));
        let (y0, y1) = b.lattice.y.iter().fold((f64::MAX, f64::MIN), |(a, c), &y| (a.min(y), c.max(y)));
        let expected = b.material.e_pa * 0.01 * (x1 - x0) * 3e-6 / (y1 - y0);
        let f0 = series.force_n[0];
        assert!((f0 / expected - 1.0).abs() < 1e-9, "nx = {nx}: reaction {f0} N against E·B·W·u/H = {expected} N");
        assert!((series.u_m[0] - 3e-6).abs() < 1e-18, "the top is at u0");
        // The static state is an equilibrium: it stays put, so the reaction holds through the run.
        let last = *series.force_n.last().unwrap();
        assert!((last / f0 - 1.0).abs() < 1e-9, "nx = {nx}: {last} N after {} steps against {f0} N", r.steps);
        assert_eq!(r.broken_bonds, 0);
    }
}

/// A ramp does work on the lattice, and the ledger counts it: the energy the top's grip put in
/// (its reaction's work and the moved particles' kinetic energy) equals the strain and kinetic
/// energy the plate holds. The scheme conserves its discrete energy, so the closure is rounding
/// over a few hundred steps (1.4e-11 measured).
#[test]
fn a_ramped_load_closes_the_energy_ledger() {
    let text = PULLED_PLATE.replace("value_m = 3e-6", "rate_m_per_s = 0.05\nhold_after_s = 2e-6").replace("time_s = 1e-7", "time_s = 4e-6").replace("preload = true", "preload = false");
    let b = specimen_file::load(&text, "ramp.toml").unwrap();
    let r = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
    let Measured::Reaction { series, .. } = &r.measurements[0] else { panic!("a reaction") };
    assert!((series.u_m.last().unwrap() - 1e-7).abs() < 1e-15, "held at rate × hold = 1e-7 m, got {}", series.u_m.last().unwrap());
    assert!(r.ledger.external_j > 0.0, "the grip did work: {:?}", r.ledger);
    assert!(r.max_ledger_closure < 1e-9, "closure {}", r.max_ledger_closure);
    assert!(r.ledger.strain_j > 0.2 * r.ledger.external_j, "the plate holds the work as strain: {:?}", r.ledger);
}

/// Bad specimen files: one line naming the file and the key, exit status 2, nothing written.
#[test]
fn bad_specimen_files_are_refused_with_one_line_naming_the_key() {
    let d = tmp("specimen", "refusals");
    let base = PULLED_PLATE;
    let cases: &[(&str, &str, &str)] = &[
        ("unknown key", "[numerics]\n", "[numerics]\nsmoothing = 2\n"),
        ("empty region", "name = \"top\"\nedge = \"top\"", "name = \"top\"\nbox_m = [[0.5, 0.5], [0.6, 0.6]]"),
        ("load and support on one dof", "dofs = [\"ux\", \"phi\"]", "dofs = [\"ux\", \"uy\", \"phi\"]"),
        ("negative length", "thickness_m = 0.01", "thickness_m = -0.01"),
        ("hole outside", "[[regions]]\nname = \"bottom\"", "[[domain.holes]]\ncentre_m = [1.0, 1.0]\nradius_m = 0.002\n[[regions]]\nname = \"bottom\""),
        ("table not increasing", "value_m = 3e-6", "t_s = [0.0, 2e-6, 1e-6]\nu_m = [0.0, 1e-7, 2e-7]"),
        ("measurement from a missing pre-crack", "name = \"pull\"\nkind = \"reaction\"", "name = \"crack\"\nkind = \"crack\"\nprecrack = \"nowhere\"\n[[measurements]]\nname = \"pull\"\nkind = \"reaction\""),
        ("pre-crack tip outside", "[[regions]]\nname = \"bottom\"", "[[precracks]]\nname = \"a\"\nfrom_m = [0.0, 0.015]\nto_m = [0.05, 0.015]\n[[regions]]\nname = \"bottom\""),
        ("a piece nothing holds", "[[regions]]\nname = \"bottom\"", "[[precracks]]\nname = \"low\"\nfrom_m = [-0.001, 0.0105]\nto_m = [0.02, 0.0105]\n[[precracks]]\nname = \"high\"\nfrom_m = [-0.001, 0.0205]\nto_m = [0.02, 0.0205]\n[[regions]]\nname = \"bottom\""),
        ("infinite lattice angle", "nx = 21", "nx = 21\nangle_deg = inf"),
        ("striker contact empty", "[[supports]]\nregion = \"bottom\"", "[[regions]]\nname = \"none\"\ncircle = { centre_m = [0.5, 0.5], radius_m = 0.001 }\n[[strikers]]\nregion = \"none\"\naxis = \"y\"\nspeed_m_per_s = 1.0\n[[supports]]\nregion = \"bottom\""),
        ("non-finite rate", "value_m = 3e-6", "rate_m_per_s = nan"),
        ("negative striker mass", "[[supports]]\nregion = \"bottom\"", "[[strikers]]\nregion = \"top\"\naxis = \"y\"\nspeed_m_per_s = 1.0\nmass_kg = -3.0\n[[supports]]\nregion = \"bottom\""),

        ("critical opening of a missing pre-crack", "value_m = 3e-6", "critical_opening = { precrack = \"nowhere\", factor = 1.0 }"),
        ("two displacement functions", "value_m = 3e-6", "value_m = 3e-6\nrate_m_per_s = 1.0"),
        ("preload calibration without a pre-load", "psi0_from = \"value\"\npsi0_j_m3 = 1e12\n[[measurements]]\nname = \"pull\"\nkind = \"reaction\"\nregion = \"top\"\ndof = \"uy\"\n[stop]\ntime_s = 1e-7\n[numerics]\npreload = true", "psi0_from = \"preload\"\n[[measurements]]\nname = \"pull\"\nkind = \"reaction\"\nregion = \"top\"\ndof = \"uy\"\n[stop]\ntime_s = 1e-7\n[numerics]\npreload = false"),
        ("window out of order", "dof = \"uy\"\n[stop]", "dof = \"uy\"\n[[measurements]]\nname = \"c\"\nkind = \"crack\"\nfrom_m = [0.01, 0.015]\ndirection = [1.0, 0.0]\nwindow = [0.7, 0.3]\n[stop]"),
        ("ligament fraction past the end", "time_s = 1e-7", "time_s = 1e-7\ncrack_reaches = { crack = \"c\", ligament_fraction = 1.5 }\n[[measurements]]\nname = \"c\"\nkind = \"crack\"\nfrom_m = [0.01, 0.015]\ndirection = [1.0, 0.0]"),
        ("static-load calibration without its table", "psi0_from = \"value\"\npsi0_j_m3 = 1e12", "psi0_from = \"static-load\""),
        ("static load near no beam", "psi0_from = \"value\"\npsi0_j_m3 = 1e12", "psi0_from = \"static-load\"\nstatic_load = { region = \"top\", dof = \"uy\", force_n = 1.0, near_m = [1.0, 1.0], within_m = 1e-3 }"),
        ("load zone of no region", "psi0_from = \"value\"", "load_zones = [{ region = \"tup\", radius_m = 1e-3 }]\npsi0_from = \"value\""),
        ("far field without a pre-load", "name = \"pull\"\nkind = \"reaction\"\nregion = \"top\"\ndof = \"uy\"\n[stop]\ntime_s = 1e-7\n[numerics]\npreload = true", "name = \"c\"\nkind = \"crack\"\nfrom_m = [0.01, 0.015]\ndirection = [1.0, 0.0]\nfar_field = [0.2, 0.4]\n[[measurements]]\nname = \"pull\"\nkind = \"reaction\"\nregion = \"top\"\ndof = \"uy\"\n[stop]\ntime_s = 1e-7\n[numerics]\npreload = false"),
        ("negative join distance", "dof = \"uy\"\n[stop]", "dof = \"uy\"\n[[measurements]]\nname = \"c\"\nkind = \"crack\"\nfrom_m = [0.01, 0.015]\ndirection = [1.0, 0.0]\njoin_distance_m = -1e-3\n[stop]"),
        ("a Voronoi table on a square grid", "nx = 21", "nx = 21\n[lattice.voronoi]\nregularity = 0.5\nseed = 1"),
        ("a foam without its table", "kind = \"square\"", "kind = \"voronoi\""),
        ("regularity above 1", "kind = \"square\"\nnx = 21", "kind = \"voronoi\"\nnx = 4\n[lattice.voronoi]\nregularity = 1.5\nseed = 1"),
        ("a regularity beside jittered seeds", "kind = \"square\"\nnx = 21", "kind = \"voronoi\"\nnx = 4\n[lattice.voronoi]\nseeds = \"jittered\"\nregularity = 0.5\njitter = 0.2\nseed = 1"),
        ("a misspelt Voronoi key", "kind = \"square\"\nnx = 21", "kind = \"voronoi\"\nnx = 4\n[lattice.voronoi]\nregularty = 0.5\nseed = 1"),
        ("a stretch start without a pre-load", "[numerics]\npreload = true", "[numerics]\npreload = false\npreload_start = \"stretch\""),
        ("a far-field band given twice", "dof = \"uy\"\n[stop]", "dof = \"uy\"\n[[measurements]]\nname = \"c\"\nkind = \"crack\"\nfrom_m = [0.01, 0.015]\ndirection = [1.0, 0.0]\nfar_field = [0.2, 0.4]\nfar_field_m = [0.01, 0.02]\n[stop]"),
        ("a far-field band in metres out of order", "dof = \"uy\"\n[stop]", "dof = \"uy\"\n[[measurements]]\nname = \"c\"\nkind = \"crack\"\nfrom_m = [0.01, 0.015]\ndirection = [1.0, 0.0]\nfar_field_m = [0.02, 0.01]\n[stop]"),
    ];
    let mut seen = Vec::new();
    for (what, from, to) in cases {
        assert!(base.contains(from), "{what}: the base file holds {from:?}");
        let f = write(&d, "bad.toml", &base.replacen(from, to, 1));
        let out = d.join("out");
        let o = brittle().arg("run").arg(&f).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: one line: {err}");
        assert!(err.contains("bad.toml"), "{what}: names the file: {err}");
        assert!(!out.exists(), "{what}: nothing written");
        seen.push(format!("{what}: {}", err.trim()));
    }
    let keys = ["numerics.smoothing", "regions.top", "loads[0]", "material.thickness_m", "domain.holes[0]", "loads[0].t_s", "measurements.crack.precrack", "precracks.a.to_m", "domain", "lattice.angle_deg", "regions.none", "loads[0].rate_m_per_s", "strikers[0].mass_kg", "loads[0].critical_opening.precrack", "loads[0]", "fracture.psi0_from", "measurements.c.window", "stop.crack_reaches.ligament_fraction", "fracture.static_load", "fracture.static_load.within_m", "fracture.load_zones[0].region", "measurements.c.far_field", "measurements.c.join_distance_m", "lattice.voronoi", "lattice.voronoi", "lattice.voronoi.regularity", "lattice.voronoi", "regularty", "numerics.preload_start", "measurements.c.far_field_m", "measurements.c.far_field_m"];
    assert_eq!(seen.len(), keys.len());
    for (line, key) in seen.iter().zip(keys) {
        assert!(line.contains(key), "expected the key {key}: {line}");
    }
}

/// `preload_start = "stretch"` stretches about the generated grid's middle row: a turned
/// lattice has no row along x, so it is refused naming the key. On this plate, pulled from a
/// held bottom rather than apart, the stretch is not the answer, and the solve still reaches
/// the affine start's: the reaction the same to the solves' tolerance (1e-10 of the largest
/// bond force; measured the same bits), hence 1e-10.
#[test]
fn a_stretch_start_needs_a_row_along_x_and_reaches_the_affine_starts_answer() {
    let stretch = PULLED_PLATE.replace("preload = true", "preload = true\npreload_start = \"stretch\"");
    let turned = stretch.replace("nx = 21", "nx = 21\nangle_deg = 30");
    let e = specimen_file::load(&turned, "turned.toml").err().expect("a turned lattice has no middle row");
    assert!(e.to_string().contains("numerics.preload_start"), "{e}");
    let (a, b) = (specimen_file::load(PULLED_PLATE, "affine.toml").unwrap(), specimen_file::load(&stretch, "stretch.toml").unwrap());
    let (ra, rb) = (run_specimen(&a, false, &Serial, &NoMemo).unwrap(), run_specimen(&b, false, &Serial, &NoMemo).unwrap());
    let (fa, fb) = (uniform_force(&ra), uniform_force(&rb));
    assert!((fa / fb - 1.0).abs() < 1e-10, "the reaction {fa} against {fb}");
}

/// The shipped plate with a hole at R/l0 = `r`, pulled statically by a small u0 (linear).
fn plate_with_hole(r: usize) -> (f64, f64, f64, Built) {
    let l0 = 8e-3 / r as f64;
    // An odd number of spacings tall, so the grid fills the rectangle.
    let rows = { let n = (0.193 / l0).round() as usize; if n % 2 == 1 { n } else { n + 1 } };
    let h = rows as f64 * l0;
    let mut t: toml::Table = shipped("plate-with-hole.toml").parse().unwrap();
    t["lattice"]["spacing_m"] = toml::Value::Float(l0);
    t["domain"]["rectangle_m"][1][1] = toml::Value::Float(h);
    t["domain"]["holes"][0]["centre_m"][1] = toml::Value::Float(0.5 * h);
    t["regions"][2]["near_hole"]["within_m"] = toml::Value::Float(0.5 * l0);
    t["loads"][0]["u_m"] = toml::Value::try_from([1e-5, 1e-5]).unwrap();
    t["stop"]["time_s"] = toml::Value::Float(1e-8);
    let b = specimen_file::load(&toml::to_string(&t).unwrap(), "plate-with-hole.toml").unwrap();
    let r = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
    let strain = |n: &str| r.measurements.iter().find_map(|m| match m { Measured::BeamStrain { name, strain } if name == n => Some(strain.clone()), _ => None }).unwrap();
    let force = r.measurements.iter().find_map(|m| match m { Measured::Reaction { series, .. } => Some(series.force_n[0]), _ => None }).unwrap();
    (strain("edge-strain").max / strain("far-strain").mean, strain("far-strain").mean, force, b)
}

/// The stress concentration at a hole in the square grid, which is orthotropic (E1 = E2 = E,
/// ν12 = 0, G12 = E/5.2 from `brittle properties`): Lekhnitskii's K_t = 1 + √(2 + E/G12) = 3.68
/// for the continuum it stands for. The lattice's staircase hole approaches it from below as the
/// hole grows against the spacing (measured 1.92, 2.40, 2.66 at R/l0 = 4, 8, 16; 3.11 at 32).
/// The far band carries the whole pull: E·B·W·ε_far is the top's reaction to within the two
/// half-width edge columns' share (1/n of the columns).
#[test]
fn the_hole_concentrates_strain_towards_lekhnitskii_as_it_grows_against_the_spacing() {
    let lekhnitskii = 1.0 + (2.0f64 + 5.2).sqrt();
    let mut last = 1.0;
    for r in [4, 8, 16] {
        let (kt, far, force, b) = plate_with_hole(r);
        assert!(kt > last && kt < lekhnitskii, "R/l0 = {r}: K_t = {kt:.3} (previous {last:.3}, continuum {lekhnitskii:.3})");
        last = kt;
        let columns = (0.192 / b.lattice.spacing_m).round() + 1.0;
        let carried = b.material.e_pa * 0.01 * 0.192 * far;
        assert!((carried / force - 1.0).abs() < 1.0 / columns, "R/l0 = {r}: the far band carries {carried:.4e} N of {force:.4e} N");
    }
    assert!(last > 2.5, "R/l0 = 16: K_t = {last:.3}");
}

/// A specimen study: the pulled plate at two displacements, regular and perturbed.
fn pulled_study(d: &std::path::Path) -> std::path::PathBuf {
    write(d, "pulled.toml", PULLED_PLATE);
    write(
        d,
        "study.toml",
        r#"
kind = "specimen"
specimen = "pulled.toml"
seed = 11
levels = [0.0, 0.1]
realisations = 2
[sweep]
"loads[0].value_m" = [1e-6, 2e-6]
"#,
    )
}

/// The same tables on one thread and two; a sweep over an array-of-tables key reaches the
/// load (the regular plate's reaction doubles with u0: the plate is linear); a perturbed
/// realisation differs from the regular grid and is the same at both sweep points' seeds.
#[test]
fn a_specimen_study_sweeps_a_load_and_gives_the_same_tables_on_any_thread_count() {
    let d = tmp("specimen", "study");
    let s = pulled_study(&d);
    let (a, b) = (d.join("t1"), d.join("t2"));
    for (out, t) in [(&a, "1"), (&b, "2")] {
        let o = brittle().arg("study").arg(&s).arg("--out").arg(out).args(["--threads", t]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (ra, rb) = (csv_without_wall(&a.join("runs.csv")), csv_without_wall(&b.join("runs.csv")));
    assert_eq!(ra, rb);
    assert_eq!(std::fs::read(a.join("summary.csv")).unwrap(), std::fs::read(b.join("summary.csv")).unwrap());
    let header: Vec<&str> = ra[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    let rows: Vec<Vec<&str>> = ra[1..].iter().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2 * (1 + 2), "2 sweep points × (the regular grid + 2 realisations)");
    let force = |r: &Vec<&str>| r[col("pull.peak_force_n")].parse::<f64>().unwrap();
    let regular: Vec<&Vec<&str>> = rows.iter().filter(|r| r[col("level")] == "0.0").collect();
    assert_eq!(regular.len(), 2);
    assert!((force(regular[1]) / force(regular[0]) - 2.0).abs() < 1e-9, "{} against {}", force(regular[1]), force(regular[0]));
    let perturbed: Vec<&Vec<&str>> = rows.iter().filter(|r| r[col("level")] == "0.1" && r[col("realisation")] == "0").collect();
    assert_eq!(perturbed[0][col("seed")], perturbed[1][col("seed")], "common random numbers across the sweep");
    assert!((force(perturbed[0]) / force(regular[0]) - 1.0).abs() > 1e-6, "the perturbed grid is another lattice");
    // Regression (a 95 % interval once reported as its upper end): the summary's ci95 is the
    // Student-t half-width, t(0.975, 1) = 12.706 for two realisations, times sd/√2.
    let summary = csv_without_wall(&a.join("summary.csv"));
    let sh: Vec<&str> = summary[0].split(',').collect();
    let at = |name: &str| sh.iter().position(|h| *h == name).unwrap();
    let cell: Vec<&str> = summary.iter().skip(1).map(|l| l.as_str()).find(|l| l.split(',').nth(at("level")) == Some("0.1")).unwrap().split(',').collect();
    let (sd, half) = (cell[at("pull.peak_force_n.sd")].parse::<f64>().unwrap(), cell[at("pull.peak_force_n.ci95")].parse::<f64>().unwrap());
    assert!((half / (12.706 * sd / 2f64.sqrt()) - 1.0).abs() < 1e-4, "half-width {half} for sd {sd}");
}

#[test]
fn a_specimen_study_refuses_a_sweep_key_the_specimen_does_not_have() {
    let d = tmp("specimen", "bad-sweep");
    let s = pulled_study(&d);
    let text = std::fs::read_to_string(&s).unwrap().replace("loads[0].value_m", "loads[3].value_m");
    let s = write(&d, "study.toml", &text);
    let o = brittle().arg("study").arg(&s).arg("--out").arg(d.join("out")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("sweep.loads[3].value_m") && err.contains("study.toml"), "{err}");
}

/// A specimen study resumes from its journal: stopped after half its runs (the journal cut
/// there, its last line cut mid-write), the same command runs the rest and writes the tables of
/// an undisturbed run; an edited specimen file starts a new journal rather than mixing runs.
#[test]
fn a_specimen_study_resumes_from_its_journal_and_never_mixes_settings() {
    let d = tmp("specimen", "resume");
    let s = pulled_study(&d);
    let (whole, cut) = (d.join("whole"), d.join("cut"));
    for out in [&whole, &cut] {
        let o = brittle().arg("study").arg(&s).arg("--out").arg(out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let journal = std::fs::read_to_string(cut.join("journal.jsonl")).unwrap();
    let lines: Vec<&str> = journal.lines().collect();
    assert_eq!(lines.len(), 6);
    // Three whole lines and half of the fourth, as a kill mid-write leaves it.
    let kept = format!("{}\n{}", lines[..3].join("\n"), &lines[3][..lines[3].len() / 2]);
    std::fs::write(cut.join("journal.jsonl"), kept).unwrap();
    std::fs::remove_file(cut.join("runs.csv")).unwrap();
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&cut).output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{err}");
    assert!(err.contains("cut off"), "the repair is said: {err}");
    assert!(out.contains("6 runs (3 from the journal)"), "{out}");
    assert_eq!(csv_without_wall(&whole.join("runs.csv")), csv_without_wall(&cut.join("runs.csv")));
    assert_eq!(std::fs::read(whole.join("summary.csv")).unwrap(), std::fs::read(cut.join("summary.csv")).unwrap());
    // The regular grid's picture, whose run came from the journal, redone to the same picture.
    for k in 0..2 {
        let pic = format!("crack-P{k}.svg");
        assert_eq!(std::fs::read(whole.join(&pic)).unwrap(), std::fs::read(cut.join(&pic)).unwrap(), "{pic}");
    }
    // Another specimen (a thicker plate): none of the old runs is taken.
    let spec = std::fs::read_to_string(d.join("pulled.toml")).unwrap().replace("thickness_m = 0.01", "thickness_m = 0.02");
    write(&d, "pulled.toml", &spec);
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&cut).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains("6 runs (0 from the journal)"), "{out}");
}

/// The README's annotated specimen is the shipped compact-tension file, value for value.
#[test]
fn the_readme_example_is_the_shipped_compact_tension_file() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let section = &readme[readme.find("## Your own specimen").expect("the section")..];
    let start = section.find("```toml\n").expect("a TOML block") + "```toml\n".len();
    let block = &section[start..start + section[start..].find("```").unwrap()];
    let example: toml::Table = block.parse().unwrap();
    let shipped: toml::Table = shipped("compact-tension.toml").parse().unwrap();
    assert_eq!(example, shipped);
    specimen_file::load(block, "README.md").unwrap();
}

/// The built-in strip of `lattice` with `nx` across and a pre-crack of `cracks` spacings or
/// cells, perturbed by `key` when given.
fn strip_builtin(lattice: &str, nx: usize, cracks: usize, key: Option<brittle_ensemble::perturb::RealisationKey>) -> brittle_core::Scene {
    let crack = if lattice == "square" { format!("a0_over_l0 = {cracks}.0") } else { format!("crack_cells = {cracks}") };
    let level = key.map_or(0.0, |k| k.level);
    // The shipped strip specimen files name the relaxation window (the strip-specimen study's
    // tables were made with it); the built-in strip, certified by default, is asked for it too.
    let text = format!("lattice = \"{lattice}\"\nnx = {nx}\n{crack}\nperturbation = {level}\n[stop]\narrested_after = \"relaxation\"\n");
    brittle_ensemble::scene_file::SceneKeys::parse(&text, "strip.toml").unwrap().build("strip.toml", key).unwrap().scene
}

/// The shipped strip specimen file of `lattice` on `nx` with a pre-crack of `cracks` spacings
/// (square) or cells (honeycomb): its tip half a spacing past the last cut wall (square), or
/// (n − ¼) cell pitches from the edge (the middle row's walls sit at whole or half pitches,
/// with the parity of the rows), perturbed by `key` as a specimen study does.
fn strip_specimen(lattice: &str, nx: usize, cracks: usize, key: Option<brittle_ensemble::perturb::RealisationKey>) -> Built {
    let mut t: toml::Table = shipped("strip-square-specimen.toml").parse().unwrap();
    let w = 0.305;
    let tip = if lattice == "square" { (cracks as f64 - 0.5) * w / (nx - 1) as f64 } else { (cracks as f64 - 0.25) * w / nx as f64 };
    t["lattice"]["kind"] = toml::Value::String(lattice.into());
    t["lattice"]["nx"] = toml::Value::Integer(nx as i64);
    t["precracks"][0]["to_m"][0] = toml::Value::Float(tip);
    let b = load(&t);
    assert_eq!(b.precracks[0].walls.len(), cracks, "the pre-crack's cut walls");
    match key {
        None => b,
        Some(k) => brittle_core::specimen::with_grid(&b, brittle_ensemble::perturb::perturb(&b.grid, k.level, &k).unwrap().grid).unwrap(),
    }
}

/// The strip as a specimen file against the built-in strip, bit for bit: the shipped strip
/// files start their static pre-load from the built-in strip's uniform stretch
/// (`preload_start = "stretch"`), so Newton takes the same steps from the same state, and
/// everything after — Ψ0, the arrest window, every break, the window's velocity and branches,
/// each ledger term — is the same bits. (With the affine start they differed by a few ulps:
/// Ψ0 by up to 6.7e-16, the ledger by up to 2.2e-15 J.)
fn assert_same_strip(b: &Built, sc: &brittle_core::Scene) {
    let s = run_specimen(b, false, &Serial, &NoMemo).unwrap();
    let r = brittle_core::strip::run_strip(sc).unwrap();
    assert_eq!(s.status, r.status);
    assert_eq!((s.dt_s.to_bits(), s.dt_crit_s.to_bits(), s.steps, s.broken_bonds, s.off_crack_broken), (r.dt_s.to_bits(), r.dt_crit_s.to_bits(), r.steps, r.broken_bonds, r.off_crack_broken));
    assert_eq!(s.psi0.to_bits(), r.psi0.to_bits(), "Ψ0 {} against {}", s.psi0, r.psi0);
    let arrest = s.arrest_window_s.unwrap();
    assert_eq!(arrest.to_bits(), r.arrest_window_s.to_bits(), "the arrest window {arrest} against {}", r.arrest_window_s);
    let c = s.crack("crack").unwrap();
    let w = c.window.as_ref().unwrap();
    assert_eq!((w.from_m.to_bits(), w.to_m.to_bits()), (r.window_from_m.to_bits(), r.window_to_m.to_bits()), "the window");
    assert_eq!(w.velocity_m_s.map(f64::to_bits), r.v_m_s.map(f64::to_bits), "the window's velocity");
    assert_eq!((w.branches, w.max_branches, c.path.bonds), (r.branches, r.max_branches, r.crack_bonds));
    let (a, e) = (s.ledger, r.ledger);
    for (name, x, y) in [("initial", a.initial_j, e.initial_j), ("strain", a.strain_j, e.strain_j), ("kinetic", a.kinetic_j, e.kinetic_j), ("damped", a.damped_j, e.damped_j), ("broken", a.broken_j, e.broken_j)] {
        assert_eq!(x.to_bits(), y.to_bits(), "ledger {name}: {x} against {y}");
    }
    assert!(r.broken_bonds > 3, "the comparison needs a run that cracks: {} broken", r.broken_bonds);
    // The straight-band tip (`band_rows = 3`, the strip's): the same advances, the same fit.
    if r.status == brittle_core::Status::Propagated {
        assert_eq!(w.band_velocity_m_s.map(f64::to_bits), r.band_v_m_s.map(f64::to_bits), "the band tip's velocity");
    }
    // The lattice's own c2: the same periodic cell of the same lattice, material and mass rule.
    assert_eq!(s.c2_lattice_m_s.to_bits(), r.c2_lattice_m_s.to_bits(), "c2 of the lattice {} against {}", s.c2_lattice_m_s, r.c2_lattice_m_s);
}

#[test]
fn the_shipped_strip_file_builds_the_generators_strip() {
    // The shipped square file as it is (200 across, 2 spacings: 2.5 s each) and the honeycomb
    // the strip-honeycomb scene runs (46 cells, a pre-crack of 5).
    assert_same_strip(&strip_specimen("square", 200, 2, None), &strip_builtin("square", 200, 2, None));
    let honeycomb = specimen_file::load(&shipped("strip-honeycomb-specimen.toml"), "strip-honeycomb-specimen.toml").unwrap();
    assert_same_strip(&honeycomb, &strip_builtin("honeycomb", 46, 5, None));
}

#[test]
fn strip_files_build_the_generators_strip_on_perturbed_grids_and_other_crack_lengths() {
    use brittle_ensemble::perturb::RealisationKey;
    let key = |kind, level, index| Some(RealisationKey { study_seed: 7, kind, level, index });
    let (sq, hc) = (brittle_core::LatticeKind::Square, brittle_core::LatticeKind::Honeycomb);
    assert_same_strip(&strip_specimen("square", 80, 9, key(sq, 0.04, 1)), &strip_builtin("square", 80, 9, key(sq, 0.04, 1)));
    for index in 0..2 {
        assert_same_strip(&strip_specimen("honeycomb", 30, 8, key(hc, 0.16, index)), &strip_builtin("honeycomb", 30, 8, key(hc, 0.16, index)));
    }
}

/// The conventions the shipped strip studies sweep besides the lattice and the crack length —
/// walls of several beams (`honeycomb-walls`), the physical rotational inertia and a tenth of
/// the paper's damping (`honeycomb-conventions`), another Δt (`accuracy-cost`) — on the strip
/// files, bit for bit against the built-in strip, as a move of those studies onto the files
/// needs.
#[test]
fn strip_files_build_the_generators_strip_under_the_studies_other_conventions() {
    let builtin = |text: &str| brittle_ensemble::scene_file::SceneKeys::parse(text, "strip.toml").unwrap().build("strip.toml", None).unwrap().scene;
    let w = 0.305;
    let mut t: toml::Table = shipped("strip-honeycomb-specimen.toml").parse().unwrap();
    t["lattice"]["nx"] = toml::Value::Integer(20);
    t["lattice"].as_table_mut().unwrap().insert("wall_segments".into(), toml::Value::Integer(2));
    t["numerics"]["alpha"] = toml::Value::String("physical".into());
    t["numerics"]["damping_rate_per_s"] = toml::Value::Float(3e4);
    t["precracks"][0]["to_m"][0] = toml::Value::Float((6.0 - 0.25) * w / 20.0);
    let b = load(&t);
    assert_eq!(b.precracks[0].walls.len(), 6, "the pre-crack's cut walls");
    assert_same_strip(&b, &builtin("lattice = \"honeycomb\"\nnx = 20\ncrack_cells = 6\nwall_segments = 2\nalpha = \"physical\"\ndamping_rate_per_s = 3e4\n"));
    let mut t: toml::Table = shipped("strip-square-specimen.toml").parse().unwrap();
    t["lattice"]["nx"] = toml::Value::Integer(60);
    t["numerics"]["dt_fraction"] = toml::Value::Float(0.25);
    t["precracks"][0]["to_m"][0] = toml::Value::Float((4.0 - 0.5) * w / 59.0);
    let b = load(&t);
    assert_eq!(b.precracks[0].walls.len(), 4, "the pre-crack's cut walls");
    assert_same_strip(&b, &builtin("lattice = \"square\"\nnx = 60\na0_over_l0 = 4.0\ndt_fraction = 0.25\n"));
}

/// With the break log on, a strip specimen's crack measures what the built-in strip does, bit
/// for bit: the same running G(v) points (fronts, speeds and G: every break and every ledger
/// term is the same bits), G over the window, and the roughness.
#[test]
fn a_logged_strip_specimen_measures_the_strips_g_and_roughness() {
    use brittle_ensemble::perturb::RealisationKey;
    let key = Some(RealisationKey { study_seed: 7, kind: brittle_core::LatticeKind::Square, level: 0.04, index: 1 });
    let mut b = strip_specimen("square", 80, 9, key);
    b.def.numerics.log_breaks = true;
    let sc = brittle_core::Scene { log_breaks: true, ..strip_builtin("square", 80, 9, key) };
    let (s, r) = (run_specimen(&b, false, &Serial, &NoMemo).unwrap(), brittle_core::strip::run_strip(&sc).unwrap());
    let c = s.crack("crack").unwrap();
    let (gs, gr) = (c.g_running.as_ref().unwrap(), r.g_running.as_ref().unwrap());
    assert!(gr.len() >= 20, "{} running points", gr.len());
    assert_eq!(gs.len(), gr.len());
    for (a, e) in gs.iter().zip(gr) {
        assert_eq!((a.front_m.to_bits(), a.v_m_s.to_bits()), (e.front_m.to_bits(), e.v_m_s.to_bits()));
        assert_eq!(a.g_j_m2.to_bits(), e.g_j_m2.to_bits(), "{a:?} against {e:?}");
    }
    let (ws, wr) = (c.g_window_j_m2.unwrap(), r.g_window_j_m2.unwrap());
    assert_eq!(ws.to_bits(), wr.to_bits(), "G over the window {ws} against {wr}");
    assert_eq!(c.roughness, r.roughness);
}

/// The shipped hammer specimen file against the built-in hammer: the same construction (its
/// static force written as the 17 digits of K_c·B·h^{3/2}/(L·f) the built-in computes, the same
/// double), so the same bits of Ψ0, Δt, the steps, every break and the status; the ledger's
/// terms to their rounding.
#[test]
fn the_shipped_hammer_file_builds_the_generators_beam() {
    let b = specimen_file::load(&shipped("hammer-specimen.toml"), "hammer-specimen.toml").unwrap();
    let sc = brittle_core::hammer::HammerScene::default();
    let r = brittle_core::hammer::run_hammer(&sc).unwrap();
    let s = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
    assert_eq!(b.region("contact").unwrap().nodes, r.contact_particles, "the tup");
    assert_eq!([b.region("left").unwrap().nodes[0], b.region("right").unwrap().nodes[0]], [r.support_particles[0], r.support_particles[1]], "the rollers");
    assert_eq!(s.status, r.status);
    assert_eq!(s.psi0.to_bits(), r.psi0.to_bits(), "Ψ0 {} against {}", s.psi0, r.psi0);
    assert_eq!((s.dt_s.to_bits(), s.dt_crit_s.to_bits(), s.steps, s.broken_bonds, s.off_crack_broken), (r.dt_s.to_bits(), r.dt_crit_s.to_bits(), r.steps, r.broken_bonds, r.off_crack_broken));
    let c = s.crack("crack").unwrap();
    assert_eq!((c.path.bonds, c.path.initiation_s.map(f64::to_bits)), (r.crack_bonds, r.initiation_s.map(f64::to_bits)));
    let (a, e) = (s.ledger, r.ledger);
    for (name, x, y) in [("initial", a.initial_j, e.initial_j), ("strain", a.strain_j, e.strain_j), ("kinetic", a.kinetic_j, e.kinetic_j), ("damped", a.damped_j, e.damped_j), ("broken", a.broken_j, e.broken_j), ("external", a.external_j, e.external_j)] {
        assert!((x - y).abs() <= 1e-12 * e.external_j.abs(), "ledger {name}: {x} against {y}");
    }
    assert!(r.crack_bonds > 10, "the comparison needs a run that cracks: {} crack bonds", r.crack_bonds);
}

/// A specimen study in three shards and merged gives the one-machine tables and pictures;
/// merging refuses shards once the specimen file has changed under them, naming why.
#[test]
fn a_specimen_study_in_shards_merges_to_the_one_machine_tables() {
    let d = tmp("specimen", "shards");
    let s = pulled_study(&d);
    let (whole, parts) = (d.join("whole"), d.join("parts"));
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&whole).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 1..=3 {
        let o = brittle().arg("study").arg(&s).arg("--out").arg(&parts).args(["--shard", &format!("{k}/3")]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let lines = std::fs::read_to_string(parts.join(format!("journal-shard-{k}-of-3.jsonl"))).unwrap().lines().count();
        assert_eq!(lines, 2, "six runs, two a shard");
    }
    assert!(!parts.join("runs.csv").exists(), "a shard writes no table");
    let o = brittle().arg("merge").arg(&parts).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(csv_without_wall(&whole.join("runs.csv")), csv_without_wall(&parts.join("runs.csv")));
    assert_eq!(std::fs::read(whole.join("summary.csv")).unwrap(), std::fs::read(parts.join("summary.csv")).unwrap());
    for pic in ["crack-P0.svg", "crack-P1.svg"] {
        assert_eq!(std::fs::read(whole.join(pic)).unwrap(), std::fs::read(parts.join(pic)).unwrap(), "{pic}");
    }
    let specimen = d.join("pulled.toml");
    std::fs::write(&specimen, std::fs::read_to_string(&specimen).unwrap().replace("thickness_m = 0.01", "thickness_m = 0.02")).unwrap();
    let o = brittle().arg("merge").arg(&parts).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("has changed since they ran") && err.trim().lines().count() == 1, "{err}");
}

/// `replay` of a specimen study's run gives its journal line bit for bit, with its picture and
/// the frames asked for (VTK, the last on the last step); an unknown run is refused by name.
#[test]
fn a_specimen_study_run_replays_bit_for_bit_with_frames() {
    let d = tmp("specimen", "replay");
    let s = pulled_study(&d);
    let out = d.join("out");
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = brittle().arg("replay").arg(&out).arg("P1-L0.1-R1").args(["--frames", "4"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("identical to the journal entry, bit for bit"), "{stdout}");
    let run = out.join("runs/P1-L0.1-R1");
    let frames = std::fs::read_dir(run.join("frames")).unwrap().count();
    assert_eq!(frames, 4, "four frames");
    assert!(run.join("run.pvd").is_file() && run.join("crack.svg").is_file() && run.join("run.json").is_file());
    // The ledger against time for the energy picture: its terms and the initial energy line.
    let energy = std::fs::read_to_string(run.join("energy.svg")).unwrap();
    assert!(energy.contains("external work") && energy.contains("initial energy"), "the energy picture");
    let o = brittle().arg("replay").arg(&out).arg("P7-L0-R0").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("P7-L0-R0: no such run"), "{err}");
}

/// A square plate whose lattice is turned by 45° (`lattice.angle_deg`), pulled along y with its
/// sides free: the reaction is the turned lattice's own Young's modulus, E(45°), times B·W·u/H.
/// The square grid is orthotropic with E1 = E2 = E, ν12 = 0 and G12 = E/5.2 (its periodic cell,
/// `brittle properties`), so 1/E(45°) = ½/E + ¼/G12 and E(45°) = E/1.8 — 44 % softer than along
/// its rows, which a plate at 0° (E·B·W·u/H to 1e-9, the test above) cannot show. A turned
/// lattice's grips and sides are jagged, each within a spacing of its edge, so the plate's
/// effective height and width are uncertain by about a spacing: the error falls as the spacing
/// does (measured +8.8 %, +3.0 %, +0.97 % at 21, 41 and 81 across: the jagged grips pin a
/// slightly shorter plate).
#[test]
fn a_plate_of_a_turned_square_lattice_is_as_stiff_as_the_turned_lattice() {
    let mut errors = Vec::new();
    for nx in [21, 41, 81] {
        let text = PULLED_PLATE
            .replace("nx = 21", &format!("nx = {nx}\nangle_deg = 45.0"))
            .replace("dofs = [\"ux\", \"uy\", \"phi\"]", "dofs = [\"uy\"]")
            .replace("[[supports]]\nregion = \"top\"\ndofs = [\"ux\", \"phi\"]\n", "")
            .replace("[[loads]]", "[[regions]]\nname = \"anchor\"\ncircle = { centre_m = [0.01, 0.0], radius_m = 0.0012 }\n[[supports]]\nregion = \"anchor\"\ndofs = [\"ux\"]\n[[loads]]");
        let b = specimen_file::load(&text, "turned.toml").unwrap();
        let r = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
        let Measured::Reaction { series, .. } = &r.measurements[0] else { panic!("a reaction") };
        let e45 = b.material.e_pa / 1.8;
        let expected = e45 * 0.01 * 0.02 * 3e-6 / 0.03;
        errors.push(series.force_n[0] / expected - 1.0);
    }
    assert!(errors.windows(2).all(|w| w[1].abs() < 0.5 * w[0].abs()), "the error does not fall with the spacing: {errors:?}");
    assert!(errors[2].abs() < 0.015, "{errors:?}");
}

/// `[[materials]]`: the upper half of the pulled square plate three times as stiff. The square
/// grid's columns carry the pull alone (its ν is 0), as springs in series: the lower part's
/// beams, the interface row's (one end in each part: the bulk's) and the upper part's, so the
/// reaction is E·B·W·u/(H_lower + H_upper/3), to the static solve's precision as the uniform
/// plate's E·B·W·u/H is (1e-9); the same plate with the override at the bulk's modulus gives the
/// uniform plate's bits. A region the override names must exist.
#[test]
fn a_plate_of_two_materials_reacts_as_its_parts_in_series() {
    let stiff = PULLED_PLATE.replacen("[[supports]]", "[[regions]]\nname = \"upper\"\nbox_m = [[-1.0, 0.0155], [1.0, 1.0]]\n[[materials]]\nregion = \"upper\"\nE_pa = 588e9\n[[supports]]", 1);
    let b = specimen_file::load(&stiff, "two.toml").unwrap();
    let r = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
    let Measured::Reaction { series, .. } = &r.measurements[0] else { panic!("a reaction") };
    let (x0, x1) = b.lattice.x.iter().fold((f64::MAX, f64::MIN), |(a, c), &x| (a.min(x), c.max(x)));
    let (y0, y1) = b.lattice.y.iter().fold((f64::MAX, f64::MIN), |(a, c), &y| (a.min(y), c.max(y)));
    // The upper part starts at the first row above 15.5 mm: 16 mm on this 1 mm grid.
    let interface = b.lattice.y.iter().copied().filter(|&y| y > 0.0155).fold(f64::MAX, f64::min);
    assert!((interface - 0.016).abs() < 1e-12, "{interface}");
    let e = b.material.e_pa;
    let expected = e * 0.01 * (x1 - x0) * 3e-6 / ((interface - y0) + (y1 - interface) / 3.0);
    let f = series.force_n[0];
    assert!((f / expected - 1.0).abs() < 1e-9, "reaction {f} N against E·B·W·u/(H1 + H2/3) = {expected} N");
    let uniform = run_specimen(&specimen_file::load(PULLED_PLATE, "one.toml").unwrap(), false, &Serial, &NoMemo).unwrap();
    let same = run_specimen(&specimen_file::load(&stiff.replace("E_pa = 588e9", "E_pa = 196e9"), "same.toml").unwrap(), false, &Serial, &NoMemo).unwrap();
    let force = |r: &brittle_core::specimen::SpecimenResult| match &r.measurements[0] {
        Measured::Reaction { series, .. } => series.force_n.iter().map(|f| f.to_bits()).collect::<Vec<_>>(),
        _ => panic!("a reaction"),
    };
    assert_eq!(force(&same), force(&uniform), "the bulk's own modulus as an override changes no bit");
    assert!(f > 1.3 * uniform_force(&uniform), "the stiff half stiffens the plate");
    let err = specimen_file::load(&stiff.replace("region = \"upper\"\nE_pa", "region = \"nowhere\"\nE_pa"), "bad.toml").unwrap_err().to_string();
    assert!(err.contains("materials[0].region"), "{err}");
}

fn uniform_force(r: &brittle_core::specimen::SpecimenResult) -> f64 {
    match &r.measurements[0] {
        Measured::Reaction { series, .. } => series.force_n[0],
        _ => panic!("a reaction"),
    }
}

/// On a honeycomb of four beams a wall, `[[materials]]` takes every beam of each wall whose
/// two ends are in the region (the wall's inner particles go with it) and no other.
#[test]
fn a_material_region_takes_whole_honeycomb_walls() {
    let text = PULLED_PLATE
        .replace("kind = \"square\"\nnx = 21", "kind = \"honeycomb\"\nnx = 8\nwall_segments = 4")
        .replacen("[[supports]]", "[[regions]]\nname = \"upper\"\nbox_m = [[-1.0, 0.015], [1.0, 1.0]]\n[[materials]]\nregion = \"upper\"\nE_pa = 588e9\n[[supports]]", 1);
    let b = specimen_file::load(&text, "walls.toml").unwrap();
    let upper = &b.regions.iter().find(|r| r.name == "upper").unwrap().nodes;
    let walls_in = b.grid.walls.iter().filter(|w| upper.contains(&w.i) && upper.contains(&w.j)).count();
    assert!(walls_in > 10, "{walls_in}");
    let s = brittle_core::system::System::new(&b.lattice, &b.material, 0.01);
    let scales = b.stiffness_scales(&s);
    assert_eq!(scales.len(), 4 * walls_in);
    assert!(scales.iter().all(|&(_, f)| (f - 3.0).abs() < 1e-15));
}

/// A crack's `far_field` on the strip as a specimen file: the uncut specimen at its static
/// pre-load gives the built-in strip's Ψ_far and its lattice's own γf. The band is set to the
/// built-in's (the middle third of the width, from the pre-crack tip's ligament fractions), so
/// the same bonds count in the same order. The uncut states are the same bits (the shipped file
/// starts its pre-load from the strip's stretch), so Ψ_far is; γf divides by the band's length,
/// whose edges the file gives as ligament fractions, rounded another way than the built-in's
/// thirds of the width: one ulp measured (1.5e-16), hence 1e-15.
#[test]
fn a_strip_specimens_far_field_is_the_builtin_strips() {
    use brittle_ensemble::perturb::RealisationKey;
    let key = Some(RealisationKey { study_seed: 7, kind: brittle_core::LatticeKind::Square, level: 0.04, index: 1 });
    let sc = strip_builtin("square", 80, 9, key);
    let r = brittle_core::strip::run_strip(&sc).unwrap();
    let lig = (r.window_to_m - r.window_from_m) / 0.4;
    let tip = r.window_from_m - 0.3 * lig;
    let b0 = strip_specimen("square", 80, 9, key);
    let x0 = b0.lattice.x.iter().cloned().fold(f64::INFINITY, f64::min);
    // The band is a fraction of the lattice's nominal width, as the built-in's is.
    let width = b0.lattice.width_m;
    let band = [(x0 + width / 3.0 - tip) / lig, (x0 + 2.0 * width / 3.0 - tip) / lig];
    let mut b = b0.clone();
    b.def.measurements.iter_mut().find(|m| m.name == "crack").unwrap().far_field = Some(band);
    let s = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
    let f = s.crack("crack").unwrap().far_field.unwrap();
    assert_eq!(f.psi_far_j_m3.to_bits(), r.psi_far.to_bits(), "Ψ_far {} against {}", f.psi_far_j_m3, r.psi_far);
    assert!((f.gamma_f_j_m2 / r.gamma_f_lattice_j_m2 - 1.0).abs() < 1e-15, "γf {} against {}", f.gamma_f_j_m2, r.gamma_f_lattice_j_m2);
    assert_eq!(s.steps, r.steps, "measuring the far field changes nothing in the run");
}


/// `critical_opening.energy_from = "lattice"` on the honeycomb strip as a specimen file against
/// the built-in strip's `energy_from = "lattice"`: the same rule (from the bulk opening,
/// v ← v·√(target/held) on the uncut strip's far field until it holds the bulk formula's γf to
/// 1e-4) over the same band (the built-in's middle third of the width), so the same opening —
/// raised about fivefold on the one-beam honeycomb. The pre-loads start alike (bit for bit at
/// the same opening); what differs is the band's length, from ligament fractions here and thirds
/// of the width there, one ulp in each γf that sets the next opening: measured 2.2e-16 in the
/// opening, 6.7e-16 in the lattice's γf at it, 2.2e-16 in Ψ0, hence 2e-15; the status and the
/// steps the same.
#[test]
fn a_strip_specimen_sets_its_opening_from_the_lattice_as_the_builtin_strip_does() {
    let sc = brittle_core::Scene { energy_from: brittle_core::scene::EnergyFrom::Lattice, ..strip_builtin("honeycomb", 30, 6, None) };
    let r = brittle_core::strip::run_strip(&sc).unwrap();
    let mut t: toml::Table = shipped("strip-honeycomb-specimen.toml").parse().unwrap();
    t["lattice"]["nx"] = toml::Value::Integer(30);
    let w = 0.305;
    t["precracks"][0]["to_m"][0] = toml::Value::Float((6.0 - 0.25) * w / 30.0);
    for load in t["loads"].as_array_mut().unwrap() {
        if let Some(c) = load.get_mut("critical_opening").and_then(|c| c.as_table_mut()) {
            c.insert("energy_from".into(), toml::Value::String("lattice".into()));
        }
    }
    let b0 = load(&t);
    let lig = (r.window_to_m - r.window_from_m) / 0.4;
    let tip = r.window_from_m - 0.3 * lig;
    let x0 = b0.lattice.x.iter().cloned().fold(f64::INFINITY, f64::min);
    let band = [(x0 + b0.lattice.width_m / 3.0 - tip) / lig, (x0 + 2.0 * b0.lattice.width_m / 3.0 - tip) / lig];
    let mut b = b0.clone();
    b.def.measurements.iter_mut().find(|m| m.name == "crack").unwrap().far_field = Some(band);
    let s = run_specimen(&b, false, &Serial, &NoMemo).unwrap();
    let v = s.critical_opening_m.unwrap();
    assert!(v > 2.0 * brittle_core::strip::nilsson_opening_m(b.lattice.height_m, brittle_core::lattice::pre_crack_length_m(b.lattice.kind, 6, b.lattice.spacing_m), &b.material), "the opening was raised");
    assert!((v / r.v_c_m - 1.0).abs() < 2e-15, "opening {v} against {}", r.v_c_m);
    let f = s.crack("crack").unwrap().far_field.unwrap();
    assert!((f.gamma_f_j_m2 / r.gamma_f_lattice_j_m2 - 1.0).abs() < 2e-15, "γf {} against {}", f.gamma_f_j_m2, r.gamma_f_lattice_j_m2);
    assert!((s.psi0 / r.psi0 - 1.0).abs() < 2e-15, "Ψ0 {} against {}", s.psi0, r.psi0);
    assert_eq!((s.status, s.steps), (r.status, r.steps));
}

/// A crack joined by distance (`join_distance_m`, the strip's `stop.join_distance_m`): a break
/// joins when its midpoint lies within the distance of the cut walls' midpoints or of a joined
/// break. On perturbed honeycombs, where joining by shared cells and by distance differ, the
/// specimen's crack is the built-in strip's: the same status, steps, breaks and window.
/// Regression (found making this test): at 1.5 spacings the first realisation's crack never
/// grows (no break joins), which the strip calls arrested once its window passes and a
/// specimen called "no initiation" after running to its time limit (90 296 steps against
/// 9 812); the strip specimen files now ask for the strip's rule (`arrest_before_growth`).
#[test]
fn a_crack_joined_by_distance_is_the_strips() {
    use brittle_ensemble::perturb::RealisationKey;
    let hc = brittle_core::LatticeKind::Honeycomb;
    for (index, cells) in [(0, 1.5), (1, 1.0)] {
        let key = Some(RealisationKey { study_seed: 7, kind: hc, level: 0.16, index });
        let mut b = strip_specimen("honeycomb", 30, 8, key);
        let l = b.grid.spacing_m;
        b.def.measurements.iter_mut().find(|m| m.name == "crack").unwrap().join_distance_m = Some(cells * l);
        let mut sc = strip_builtin("honeycomb", 30, 8, key);
        sc.stop.join_distance_m = Some(cells * l);
        assert_same_strip(&b, &sc);
    }
}

/// `brittle run` of the shipped strip specimen file with `--out` draws the crack's front against
/// time (`front.svg`), as the built-in strip's run does: the same advances (the specimen's
/// front history and the strip's recorded front, the same count), the window and its fit.
#[test]
fn a_strip_specimen_run_draws_the_front_the_strip_records() {
    let d = tmp("specimen", "front");
    let out = d.join("out");
    let o = brittle().arg("run").arg(shipped_path("strip-honeycomb-specimen.toml")).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let crack = r["measurements"].as_array().unwrap().iter().find(|m| m["name"] == "crack").unwrap();
    let advances = crack["front"]["t_s"].as_array().unwrap().len();
    assert_eq!(Some(advances as u64), crack["advances"].as_u64());
    let o = brittle().arg("run").arg(shipped_path("strip-honeycomb.toml")).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let strip: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(advances, strip["tip_t_s"].as_array().unwrap().len(), "the front's advances");
    assert!(advances > 10, "{advances} advances");
    let svg = std::fs::read_to_string(out.join("front.svg")).unwrap();
    assert!(svg.contains(&format!("cluster front ({advances} advances)")) && svg.contains("velocity window") && svg.contains("fit: "), "front.svg");
}

/// The shipped results agree: `strip-specimen` (the regular square strip as a specimen file,
/// its pre-crack swept over a0/l0 = 1 … 10) gives `regular-square`'s window velocity and
/// straight-band tip velocity, Ψ0 and steps at every crack length, to the last digit written.
#[test]
fn the_committed_strip_specimen_tables_are_regular_squares() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let rows = |p: &str| -> Vec<std::collections::HashMap<String, String>> {
        let text = std::fs::read_to_string(root.join(p)).unwrap();
        let mut lines = text.lines();
        let head: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
        lines.map(|l| head.iter().cloned().zip(l.split(',').map(str::to_string)).collect()).collect()
    };
    let mut strip = rows("regular-square/runs.csv");
    strip.sort_by(|a, b| a["crack"].parse::<f64>().unwrap().total_cmp(&b["crack"].parse().unwrap()));
    let specimen = rows("strip-specimen/runs.csv");
    assert_eq!(strip.len(), specimen.len());
    for (a, b) in strip.iter().zip(&specimen) {
        assert_eq!((&a["v_over_c2"], &a["band_v_over_c2"]), (&b["crack.window_v_over_c2"], &b["crack.window_band_v_over_c2"]), "a0/l0 = {}", a["crack"]);
        // The specimen's pre-load starts from the strip's stretch: the same Ψ0, digit for digit.
        assert_eq!((&a["psi0_j_m3"], &a["steps"]), (&b["psi0_j_m3"], &b["steps"]), "a0/l0 = {}", a["crack"]);
    }
}
