//! The foam strip (`lattice = "voronoi"` in a strip scene, the `voronoi-foam` study): its
//! levels are the foam's irregularity 1 − δ, the regular level is the honeycomb run once, every
//! realisation of an irregular level is another foam, and the tables do not depend on threads.

mod common;
use common::*;

/// Column `name` of every row of a CSV file.
fn column(path: &std::path::Path, name: &str) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    lines.map(|l| l.split(',').nth(k).unwrap().to_string()).collect()
}

/// The shipped study's quick variant (10 cells, levels 0 and 0.4, two foams, a pre-crack of one
/// cell): level 0 runs once, level 0.4 twice on two foams (their own seeds, their own Ψ0/Ψ_far,
/// the same pre-crack length n·√3·L); the same tables, to the byte but the wall clock, on one
/// thread and on two.
#[test]
fn a_foam_strip_study_draws_a_foam_per_realisation_and_runs_its_regular_level_once() {
    let d = tmp("foam-strip", "quick");
    let study = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/voronoi-foam.toml");
    let mut tables = Vec::new();
    for threads in ["1", "2"] {
        let out = d.join(format!("t{threads}"));
        let o = brittle().arg("study").arg(&study).arg("--quick").arg("--threads").arg(threads).arg("--out").arg(&out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        tables.push((csv_without_wall(&out.join("runs.csv")), csv_without_wall(&out.join("summary.csv"))));
        let runs = out.join("runs.csv");
        let levels = column(&runs, "level");
        assert_eq!(levels.iter().filter(|l| *l == "0.0").count(), 1, "the regular level runs once: {levels:?}");
        assert_eq!(levels.iter().filter(|l| *l == "0.4").count(), 2, "two foams at 0.4: {levels:?}");
        assert!(column(&runs, "lattice").iter().all(|l| l == "voronoi"));
        let foams: Vec<usize> = (0..levels.len()).filter(|&k| levels[k] == "0.4").collect();
        let (seed, far) = (column(&runs, "seed"), column(&runs, "psi0_over_psi_far"));
        assert_ne!(seed[foams[0]], seed[foams[1]], "each realisation its own seeds");
        assert_ne!(far[foams[0]], far[foams[1]], "each realisation its own foam: Ψ0/Ψ_far {} and {}", far[foams[0]], far[foams[1]]);
        let a0 = column(&runs, "a0_m");
        assert!(a0.iter().all(|a| *a == a0[0]), "one pre-crack length: {a0:?}");
    }
    assert_eq!(tables[0], tables[1], "the same tables on one thread and on two");
}

/// A foam strip's bad keys: one line naming the file and the key, exit status 2.
#[test]
fn a_foam_strips_bad_keys_are_refused_by_name() {
    let d = tmp("foam-strip", "refusals");
    let base = "scene = \"strip\"\nlattice = \"voronoi\"\nnx = 10\ncrack_cells = 1\n";
    for (what, text, key) in [
        ("an irregularity above 1", format!("{base}perturbation = 1.5\n"), "perturbation"),
        ("a Poisson rule", format!("{base}[voronoi]\nseeds = \"poisson\"\n"), "voronoi.seeds"),
        ("a density too high", format!("{base}[voronoi]\nrelative_density = 0.7\n"), "voronoi.relative_density"),
        ("a merge under the floor", format!("{base}[voronoi]\nmerge_below = 0.1\n"), "voronoi.merge_below"),
        ("a foam table on a honeycomb", "scene = \"strip\"\nlattice = \"honeycomb\"\n[voronoi]\nrelative_density = 0.1\n".to_string(), "voronoi"),
        ("a misspelt foam key", format!("{base}[voronoi]\nrelative_densty = 0.1\n"), "relative_densty"),
    ] {
        let f = write(&d, "bad.toml", &text);
        let o = brittle().arg("run").arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: {err}");
        assert!(err.contains("bad.toml") && err.contains(key), "{what}: expected {key}: {err}");
    }
}
