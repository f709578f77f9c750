//! `[disorder]` on specimen files: the wall-thickness scatter has the asked mean and spread and
//! carries the mass with it, missing walls never break the specimen into pieces, Weibull
//! strength factors have the modulus asked, and each kind draws from its own stream.

use brittle_ensemble::specimen_file;

/// A 30-cell honeycomb plate held at the bottom (every disorder kind applies to its walls).
const PLATE: &str = r#"
scene = "specimen"
name = "disordered"
[lattice]
kind = "honeycomb"
nx = 30
[material]
thickness_m = 0.001
[domain]
rectangle_m = [[0.0, 0.0], [0.1, 0.1]]
[[regions]]
name = "bottom"
edge = "bottom"
[[supports]]
region = "bottom"
dofs = ["ux", "uy", "phi"]
[stop]
time_s = 1e-6
"#;

fn with(disorder: &str) -> brittle_core::specimen::Built {
    specimen_file::load(&format!("{PLATE}[disorder]\n{disorder}\n"), "plate.toml").unwrap()
}

fn mean_cv(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / m)
}

#[test]
fn wall_thickness_scatter_has_its_mean_and_spread_and_carries_the_mass() {
    let plain = specimen_file::load(PLATE, "plate.toml").unwrap();
    let b = with("seed = 4\nthickness_cv = 0.3");
    let w0 = plain.grid.walls[0].width_m;
    let f: Vec<f64> = b.grid.walls.iter().map(|w| w.width_m / w0).collect();
    let (mean, cv) = mean_cv(&f);
    // 3279 walls: the mean's standard error is 0.3/√3279 = 0.0052 and the sample CV's about
    // 0.3·√((κ − 1)/(4n)) = 0.005 (log-normal kurtosis κ ≈ 4.6): four of each.
    assert!((mean - 1.0).abs() < 0.021, "mean factor {mean} over {} walls", f.len());
    assert!((cv - 0.3).abs() < 0.02, "CV {cv}");
    // Each wall's mass is ρ·B·w·l, half to each end: the plate weighs Σ ρ·B·wₖ·lₖ (to the
    // rounding of ~10⁴ additions, n·ε ≈ 1e-12).
    let (rho, t) = (b.material.rho_kg_m3, 0.001);
    let g = &b.grid;
    let expect: f64 = g.walls.iter().map(|w| rho * t * w.width_m * (g.x[w.j as usize] - g.x[w.i as usize]).hypot(g.y[w.j as usize] - g.y[w.i as usize])).sum();
    let total: f64 = b.lattice.mass_kg.iter().sum();
    assert!((total / expect - 1.0).abs() < 1e-12, "mass {total} against {expect}");
}

#[test]
fn missing_walls_leave_one_piece_and_too_many_are_refused() {
    let plain = specimen_file::load(PLATE, "plate.toml").unwrap();
    let (e, v) = (plain.grid.walls.len(), plain.grid.len());
    let b = with("seed = 1\nmissing_walls = 0.2");
    assert_eq!(b.grid.walls.len(), e - (0.2 * e as f64).round() as usize);
    // The load found the specimen one piece (check_one_body) and every node kept a wall.
    let mut deg = vec![0; b.grid.len()];
    for w in &b.grid.walls {
        deg[w.i as usize] += 1;
        deg[w.j as usize] += 1;
    }
    assert!(deg.iter().all(|&d| d > 0));
    // A honeycomb has E − V + 1 ≈ E/3 walls beyond a spanning tree: 0.4 of them cannot go.
    let spare = e - v + 1;
    assert!(spare < (0.4 * e as f64) as usize);
    let err = specimen_file::load(&format!("{PLATE}[disorder]\nseed = 1\nmissing_walls = 0.4\n"), "plate.toml").unwrap_err().to_string();
    assert!(err.contains("disorder.missing_walls") && err.contains(&format!("only {spare} can go")), "{err}");
}

#[test]
fn weibull_factors_have_their_modulus_and_mean_one() {
    // Weibull of modulus m: CV = √(Γ(1 + 2/m)/Γ(1 + 1/m)² − 1), 0.2291 at m = 5.
    let b = with("seed = 2\nweibull_modulus = 5.0");
    let (mean, cv) = mean_cv(&b.psi0_factor);
    let n = b.psi0_factor.len() as f64;
    assert!((mean - 1.0).abs() < 4.0 * 0.2291 / n.sqrt(), "mean {mean} over {n} beams");
    // The sample CV's standard error is about 0.003 over 3279 beams: three of them.
    assert!((cv - 0.2291).abs() < 0.01, "CV {cv}");
    // With the length scaling the factor goes as (l/l̄)^(−1/m): on a regular honeycomb every
    // beam is L long, so the scaling changes nothing.
    let scaled = with("seed = 2\nweibull_modulus = 5.0\nweibull_length_scaling = true");
    let worst = b.psi0_factor.iter().zip(&scaled.psi0_factor).map(|(a, c)| (a / c - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn each_kind_of_scatter_draws_from_its_own_stream() {
    let a = with("seed = 9\nthickness_cv = 0.2");
    let b = with("seed = 9\nthickness_cv = 0.2\nweibull_modulus = 3.0\nmissing_walls = 0.1");
    let plain = specimen_file::load(PLATE, "plate.toml").unwrap();
    // The walls b keeps have a's widths: missing walls and strength do not shift the draws.
    let key = |g: &brittle_core::Grid| g.walls.iter().map(|w| ((w.i, w.j), w.width_m.to_bits())).collect::<std::collections::HashMap<_, _>>();
    let (ka, kb) = (key(&a.grid), key(&b.grid));
    assert!(kb.iter().all(|(k, w)| ka[k] == *w));
    assert_eq!(a.psi0_factor, vec![1.0; a.lattice.bonds()]);
    assert_ne!(plain.grid.walls[0].width_m, a.grid.walls[0].width_m);
}

#[test]
fn bad_disorder_is_refused_naming_the_key() {
    for (text, key) in [("seed = 1\nthickness_cv = -0.1", "disorder.thickness_cv"), ("seed = 1\nmissing_walls = 1.2", "disorder.missing_walls"), ("seed = 1\nweibull_modulus = 0.0", "disorder.weibull_modulus"), ("seed = 1\nweibull_length_scaling = true", "disorder.weibull_length_scaling"), ("thickness_cv = 0.1", "seed")] {
        let err = specimen_file::load(&format!("{PLATE}[disorder]\n{text}\n"), "plate.toml").unwrap_err().to_string();
        assert!(err.contains("plate.toml") && err.contains(key), "{text}: {err}");
    }
}
