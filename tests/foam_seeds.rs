//! A foam of the user's own seeds (`seeds = "file"`) and levels of any disorder key
//! (`level_of`): the hexagonal seed lattice read from a file gives the unjittered seeds' foam
//! network to the bit, its cell size comes from the seeds' density, a bad seed file is refused
//! naming its line; a study's levels set the key they name, each level its own scatter.

use brittle_ensemble::specimen_file;

/// A plate of `lattice` (its tables included) held at the bottom.
fn plate(lattice: &str) -> String {
    format!(
        r#"
scene = "specimen"
name = "seeded"
[lattice]
{lattice}
[material]
thickness_m = 0.001
[domain]
rectangle_m = [[0.01, 0.02], [{x1}, {y1}]]
[[regions]]
name = "bottom"
edge = "bottom"
[[supports]]
region = "bottom"
dofs = ["ux", "uy", "phi"]
[stop]
time_s = 1e-6
"#,
        x1 = 0.01 + W,
        y1 = 0.02 + H
    )
}

/// Honeycomb wall length of the tests' foams, m.
const L: f64 = 1e-3;
/// Cells across and rows: a box of whole honeycomb cells.
const COLS: usize = 12;
const ROWS: usize = 10;
const W: f64 = COLS as f64 * 1.732_050_807_568_877_2 * L;
const H: f64 = ROWS as f64 * 1.5 * L;

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-seeds-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The hexagonal seed lattice of the hard-core rule (rows of COLS, odd rows shifted half a
/// pitch), in the plate's coordinates, as a CSV text.
fn hexagonal_seeds_csv() -> String {
    let (px, py) = (W / COLS as f64, H / ROWS as f64);
    let mut s = String::from("x_m,y_m\n# the hexagonal seed lattice\n");
    for r in 0..ROWS {
        for c in 0..COLS {
            let shift = if r % 2 == 1 { 0.5 } else { 0.0 };
            // Rust prints the shortest text that reads back to the same f64.
            s += &format!("{},{}\n", 0.01 + (c as f64 + 0.25 + shift) * px, 0.02 + (r as f64 + 0.5) * py);
        }
    }
    s
}

#[test]
fn the_hexagonal_seeds_from_a_file_give_the_regular_foams_network_and_its_cell_size() {
    let dir = temp_dir("hex");
    std::fs::write(dir.join("seeds.csv"), hexagonal_seeds_csv()).unwrap();
    let file = plate("kind = \"voronoi\"\nwall_segments = 1\n[lattice.voronoi]\nseeds = \"file\"\nseeds_file = \"seeds.csv\"\nseed = 0");
    let path = dir.join("seeded.toml").display().to_string();
    let mine = specimen_file::load(&file, &path).unwrap();
    // Jittered by α = 0: the seeds stay on the hexagonal lattice (hard-core seeds at δ = 1 do
    // not quite: a seed of an edge row may move out towards the edge, away from every other).
    let drawn = specimen_file::load(&plate(&format!("kind = \"voronoi\"\nnx = {COLS}\nwall_segments = 1\n[lattice.voronoi]\nseeds = \"jittered\"\njitter = 0.0\nseed = 9")), "drawn.toml").unwrap();
    let (a, b) = (&mine.grid, &drawn.grid);
    assert_eq!(a.len(), b.len());
    assert_eq!(a.walls.len(), b.walls.len());
    // The same nodes and walls, numbered alike up to the band a node on a band's edge falls in
    // (the bands are 1.5 L, and L from the seeds' density differs from nx's in its last bit):
    // compared by position, to 1e-17 m (the seeds shifted into the box and back).
    let key = |g: &brittle_core::lattice::Grid, p: u32| ((g.x[p as usize] * 1e9).round() as i64, (g.y[p as usize] * 1e9).round() as i64);
    let nodes = |g: &brittle_core::lattice::Grid| {
        let mut v: Vec<(i64, i64, usize)> = (0..g.len() as u32).map(|p| (key(g, p).0, key(g, p).1, p as usize)).collect();
        v.sort();
        v
    };
    let (na, nb) = (nodes(a), nodes(b));
    let worst = na.iter().zip(&nb).map(|(p, q)| (a.x[p.2] - b.x[q.2]).abs().max((a.y[p.2] - b.y[q.2]).abs())).fold(0.0, f64::max);
    assert!(worst < 1e-17, "nodes {worst:e} m apart");
    let walls = |g: &brittle_core::lattice::Grid| {
        let mut v: Vec<_> = g.walls.iter().map(|w| if key(g, w.i) < key(g, w.j) { (key(g, w.i), key(g, w.j)) } else { (key(g, w.j), key(g, w.i)) }).collect();
        v.sort();
        v
    };
    assert_eq!(walls(a), walls(b), "the same walls");
    // The cell size from the seeds' density: L = √(2·W·H / (3√3·n)).
    assert!((a.spacing_m / L - 1.0).abs() < 1e-14, "wall length {} against {L}", a.spacing_m);
    assert_eq!(mine.lattice.bi.len(), drawn.lattice.bi.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_seed_file_is_refused_naming_its_line() {
    let dir = temp_dir("bad");
    let path = dir.join("seeded.toml").display().to_string();
    let lattice = "kind = \"voronoi\"\n[lattice.voronoi]\nseeds = \"file\"\nseeds_file = \"s.csv\"\nseed = 0";
    let cases: [(&str, &str, &[&str]); 5] = [
        ("x_m,y_m\n0.011,0.021\n0.012,0.022\n", lattice, &["s.csv", "seeds", "2 seed(s)", "at least 3"]),
        ("x_m,y_m\n0.011,0.021\n0.012,0.022\n0.011,0.021\n", lattice, &["s.csv", "line 4", "repeats line 2"]),
        ("x_m,y_m\n0.011,0.021\n0.012,abc\n0.013,0.023\n", lattice, &["s.csv", "line 3", "y_m \"abc\" is not a number"]),
        ("x_m,y_m\n0.011,0.021\n0.012,0.022\n0.5,0.023\n", lattice, &["lattice.voronoi.seeds_file", "(0.5, 0.023)", "outside the domain"]),
        ("x_m,y_m\n0.011,0.021\n0.012,0.022\n0.013,0.023\n", "kind = \"voronoi\"\nnx = 8\n[lattice.voronoi]\nseeds = \"file\"\nseeds_file = \"s.csv\"\nseed = 0", &["lattice", "neither nx nor spacing_m"]),
    ];
    for (csv, lat, want) in cases {
        std::fs::write(dir.join("s.csv"), csv).unwrap();
        let err = specimen_file::load(&plate(lat), &path).err().expect("refused").to_string();
        assert!(want.iter().all(|w| err.contains(w)), "{err:?} should say {want:?}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let no_file = plate("kind = \"voronoi\"\n[lattice.voronoi]\nseeds = \"file\"\nseed = 0");
    let err = specimen_file::load(&no_file, &path).err().expect("refused").to_string();
    assert!(err.contains("lattice.voronoi.seeds_file") && err.contains("needs the file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 30-cell honeycomb plate with thickness scatter as a study's levels.
const CV_STUDY: &str = "kind = \"specimen\"\nspecimen = \"plate.toml\"\nseed = 3\nlevel_of = \"disorder.thickness_cv\"\nlevels = [0.1, 0.4]\nrealisations = 2\n";

fn cv_study(dir: &std::path::Path, study: &str) -> (specimen_file::SpecimenStudy, String) {
    let honeycomb = plate("kind = \"honeycomb\"\nnx = 30");
    std::fs::write(dir.join("plate.toml"), format!("{honeycomb}[disorder]\nseed = 1\nthickness_cv = 0.2\n")).unwrap();
    std::fs::write(dir.join("study.toml"), study).unwrap();
    let path = dir.join("study.toml").display().to_string();
    (specimen_file::SpecimenStudy::parse(study, &path).unwrap(), path)
}

#[test]
fn levels_of_a_disorder_key_set_it_run_by_run() {
    let dir = temp_dir("levels");
    let (st, path) = cv_study(&dir, CV_STUDY);
    let (def, sp) = st.base(&path, false).unwrap();
    let plan = st.plan_of(&def, &sp, &path).unwrap();
    assert_eq!(plan.iter().map(|r| r.id.as_str()).collect::<Vec<_>>(), ["P0-L0.1-R0", "P0-L0.1-R1", "P0-L0.4-R0", "P0-L0.4-R1"]);
    for r in &plan {
        let b = st.build_run(&def, &sp, &path, r).unwrap();
        let w: Vec<f64> = b.built.grid.walls.iter().map(|w| w.width_m).collect();
        let n = w.len() as f64;
        let m = w.iter().sum::<f64>() / n;
        let cv = (w.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / m;
        // The sample CV's standard error is about c·√((κ − 1)/(4n)), κ the log-normal's
        // kurtosis at CV c (5.97 at 0.4, 3.18 at 0.1): four of it.
        let c = r.key.level;
        let s2 = (1.0 + c * c).ln();
        let kurtosis = (4.0 * s2).exp() + 2.0 * (3.0 * s2).exp() + 3.0 * (2.0 * s2).exp() - 3.0;
        let se = c * ((kurtosis - 1.0) / (4.0 * n)).sqrt();
        assert!((cv - c).abs() < 4.0 * se, "{}: CV {cv} at level {c} over {n} walls (4 se = {})", r.id, 4.0 * se);
        assert_eq!(b.level_realised, r.key.level);
        // No node jitter: the nodes are the regular honeycomb's.
        assert_eq!(b.built.grid.x, st.build_run(&def, &sp, &path, &plan[0]).unwrap().built.grid.x);
    }
    assert_eq!(st.level_name(), "disorder.thickness_cv");
    assert!(st.pictured(0.1, 0) && !st.pictured(0.1, 1) && !st.pictured(0.4, 0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn levels_of_a_key_that_is_not_one_or_of_a_bad_value_are_refused() {
    let dir = temp_dir("badlevels");
    for (study, want) in [
        (CV_STUDY.replace("disorder.thickness_cv", "disorder.thicknes_cv"), vec!["levels (disorder.thicknes_cv = 0.1)", "thicknes_cv"]),
        (CV_STUDY.replace("[0.1, 0.4]", "[0.1, 7.0]"), vec!["levels (disorder.thickness_cv = 7)", "disorder.thickness_cv"]),
        (CV_STUDY.replace("disorder.thickness_cv", "loads[0].rate_m_per_s"), vec!["level_of", "name a specimen key"]),
        (format!("{CV_STUDY}[sweep]\n\"disorder.thickness_cv\" = [0.1, 0.2]\n"), vec!["level_of", "also a sweep axis"]),
    ] {
        let path = dir.join("study.toml").display().to_string();
        let err = match specimen_file::SpecimenStudy::parse(&study, &path) {
            Err(e) => e.to_string(),
            Ok(_) => {
                let (st, path) = cv_study(&dir, &study);
                let (def, sp) = st.base(&path, false).unwrap();
                st.plan_of(&def, &sp, &path).err().expect("refused").to_string()
            }
        };
        assert!(want.iter().all(|w| err.contains(w)), "{err:?} should say {want:?}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
