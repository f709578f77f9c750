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
    // One piece: every node joined to every other through the walls that stay (a union-find
    // over them, not the weaker "every node kept a wall", which two loose pieces pass).
    let pieces = brittle_core::lattice::Pieces::of_uncut_walls(&b.grid);
    assert!((0..b.grid.len()).all(|p| pieces.in_largest(p)), "missing walls split the specimen");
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
    // With the length scaling the factor goes as (l/l̄)^(−1/m). On the regular honeycomb every
    // beam is L long and the scaling changes nothing; on the same grid with its nodes moved
    // (a smooth, deterministic jitter of up to 0.1 L) each beam's factor is the unscaled one
    // times (l/l̄)^(−1/5) of its own length, to round-off (a wrong exponent or a wrong mean
    // length fails by far more than 1e-12).
    let scaled = with("seed = 2\nweibull_modulus = 5.0\nweibull_length_scaling = true");
    let worst = b.psi0_factor.iter().zip(&scaled.psi0_factor).map(|(a, c)| (a / c - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst}");
    let g = &b.grid;
    let l0 = g.spacing_m;
    let x: Vec<f64> = (0..g.len()).map(|p| g.x[p] + 0.1 * l0 * (7.0 * g.y[p] / l0).sin()).collect();
    let y: Vec<f64> = (0..g.len()).map(|p| g.y[p] + 0.1 * l0 * (5.0 * g.x[p] / l0).cos()).collect();
    let moved = g.with_positions(x, y).unwrap();
    let (plain, sized) = (brittle_core::specimen::with_grid(&b, moved.clone()).unwrap(), brittle_core::specimen::with_grid(&scaled, moved).unwrap());
    let lat = &plain.lattice;
    let len: Vec<f64> = (0..lat.bonds()).map(|k| (lat.x[lat.bj[k] as usize] - lat.x[lat.bi[k] as usize]).hypot(lat.y[lat.bj[k] as usize] - lat.y[lat.bi[k] as usize])).collect();
    let mean = len.iter().sum::<f64>() / len.len() as f64;
    assert!(len.iter().any(|l| (l / mean - 1.0).abs() > 0.05), "the moved beams are not of different lengths");
    let worst = (0..lat.bonds()).map(|k| (sized.psi0_factor[k] / plain.psi0_factor[k] / (len[k] / mean).powf(-0.2) - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "length scaling off (l/l̄)^(−1/m) by {worst:e}");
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

#[test]
fn the_correlated_field_has_unit_variance_and_the_gaussian_covariance() {
    use brittle_core::specimen::disorder::GaussianField;
    // On grid points ℓ/4 apart over 40ℓ × 40ℓ, four fields: the correlation at lag ℓ along x is
    // exp(−1/2) = 0.607 and at 2ℓ exp(−2) = 0.135. Each field has ~(40·40)/(2π) ≈ 250
    // independent patches, so over four the estimate's standard error is about
    // (1 − ρ²)/√1000 ≤ 0.03: 0.06 is two of them.
    let ell = 1e-3;
    let (mut var, mut c1, mut c2, mut n) = (0.0, 0.0, 0.0, 0.0);
    for seed in 0..4u64 {
        let f = GaussianField::of_seed([0.0, 0.0, 40.0 * ell, 40.0 * ell], ell, seed).unwrap();
        let at = |a: usize, b: usize| f.at(a as f64 * 0.25 * ell, b as f64 * 0.25 * ell);
        for b in 0..160 {
            for a in 0..152 {
                let g = at(a, b);
                var += g * g;
                c1 += g * at(a + 4, b);
                c2 += g * at(a + 8, b);
                n += 1.0;
            }
        }
    }
    let (var, r1, r2) = (var / n, c1 / n, c2 / n);
    assert!((var - 1.0).abs() < 0.1, "variance {var}");
    assert!((r1 / var - (-0.5f64).exp()).abs() < 0.06, "ρ(ℓ) = {}", r1 / var);
    assert!((r2 / var - (-2.0f64).exp()).abs() < 0.06, "ρ(2ℓ) = {}", r2 / var);
}

#[test]
fn a_field_onto_thickness_makes_neighbouring_walls_alike() {
    // ℓ = 4 L: walls sharing a node are about L apart, so their log widths correlate as
    // exp(−1/32) ≈ 0.97 (less the grid's bilinear smoothing); without a field, not at all.
    let l = 0.1 / (30.0 * 3f64.sqrt());
    let pairs = |b: &brittle_core::specimen::Built| {
        let g = &b.grid;
        let mut at: Vec<Vec<f64>> = vec![Vec::new(); g.len()];
        for w in &g.walls {
            at[w.i as usize].push(w.width_m.ln());
            at[w.j as usize].push(w.width_m.ln());
        }
        let (xs, ys): (Vec<f64>, Vec<f64>) = at.iter().filter(|v| v.len() >= 2).map(|v| (v[0], v[1])).unzip();
        let (mx, my) = (xs.iter().sum::<f64>() / xs.len() as f64, ys.iter().sum::<f64>() / ys.len() as f64);
        let cov: f64 = xs.iter().zip(&ys).map(|(a, b)| (a - mx) * (b - my)).sum();
        let vx: f64 = xs.iter().map(|a| (a - mx).powi(2)).sum();
        let vy: f64 = ys.iter().map(|b| (b - my).powi(2)).sum();
        cov / (vx * vy).sqrt()
    };
    let field = with(&format!("seed = 3\n[disorder.field]\ncorrelation_length_m = {}\ncv = 0.3\nonto = \"thickness\"", 4.0 * l));
    let white = with("seed = 3\nthickness_cv = 0.3");
    let (rf, rw) = (pairs(&field), pairs(&white));
    assert!(rf > 0.9, "correlated: {rf}");
    // ~2000 pairs of independent draws: |ρ| below four standard errors, 4/√2000 = 0.09.
    assert!(rw.abs() < 0.09, "white: {rw}");
}

#[test]
fn a_field_longer_than_the_specimen_is_refused() {
    for (text, key) in [("correlation_length_m = 0.5\ncv = 0.2\nonto = \"strength\"", "larger than the specimen"), ("correlation_length_m = -1.0\ncv = 0.2\nonto = \"strength\"", "disorder.field.correlation_length_m"), ("correlation_length_m = 0.01\ncv = 3.0\nonto = \"thickness\"", "disorder.field.cv")] {
        let err = specimen_file::load(&format!("{PLATE}[disorder]\nseed = 1\n[disorder.field]\n{text}\n"), "plate.toml").unwrap_err().to_string();
        assert!(err.contains("plate.toml") && err.contains(key), "{text}: {err}");
    }
}

#[test]
fn a_study_draws_another_foam_for_every_realisation_and_the_same_again() {
    // Level 0 of a foam is random: each of its realisations is the foam of a seed drawn from
    // the study's seed (the file's own seed is `brittle run`'s), the same on every plan.
    let dir = std::env::temp_dir().join(format!("brittle-disorder-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let foam = PLATE.replace("kind = \"honeycomb\"\nnx = 30", "kind = \"voronoi\"\nnx = 8\nwall_segments = 1\n[lattice.voronoi]\nregularity = 0.5\nseed = 1");
    std::fs::write(dir.join("foam.toml"), &foam).unwrap();
    let study = "kind = \"specimen\"\nspecimen = \"foam.toml\"\nseed = 7\nlevels = [0.0]\nrealisations = 3\n";
    std::fs::write(dir.join("study.toml"), study).unwrap();
    let path = dir.join("study.toml").display().to_string();
    let st = specimen_file::SpecimenStudy::parse(study, &path).unwrap();
    let (def, sp) = st.base(&path, false).unwrap();
    let plan = st.plan_of(&def, &sp, &path).unwrap();
    assert_eq!(plan.len(), 3, "three realisations of level 0");
    let xs = |r: &specimen_file::SpecimenRunKey| st.build_run(&def, &sp, &path, r).unwrap().built.grid.x;
    let (a, b, c) = (xs(&plan[0]), xs(&plan[1]), xs(&plan[2]));
    assert!(a != b && b != c && a != c, "three different foams");
    assert_eq!(a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), xs(&plan[0]).iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "the same foam again");
    let own = specimen_file::load(&foam, "foam.toml").unwrap().grid.x;
    assert!(own != a && own != b && own != c, "not the file's own seed");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_foam_runs_to_the_same_bits_on_one_and_two_threads() {
    // A disordered foam plate pulled apart until beams break: the whole result (status, steps,
    // breaks, ledger, every measurement) is the same on one thread and on a pool of two, as the
    // regular lattices' are; only the clock differs. ~11 000 beams: three of the kernel's tiles
    // of 4096, so the pool splits the step.
    let text = r#"
scene = "specimen"
name = "foam-threads"
[lattice]
kind = "voronoi"
nx = 40
wall_segments = 3
[lattice.voronoi]
regularity = 0.4
seed = 5
skin = true
[material]
thickness_m = 0.001
[domain]
rectangle_m = [[0.0, 0.0], [0.05, 0.04]]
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
rate_m_per_s = 20.0
[fracture]
psi0_j_m3 = 2e5
psi0_from = "value"
[disorder]
seed = 3
thickness_cv = 0.3
weibull_modulus = 4.0
[[measurements]]
name = "pull"
kind = "reaction"
region = "top"
dof = "uy"
[stop]
time_s = 4e-5
"#;
    let b = specimen_file::load(text, "foam-threads.toml").unwrap();
    let bits = |r: brittle_core::specimen::SpecimenResult| {
        let mut v = serde_json::to_value(&r).unwrap();
        v.as_object_mut().unwrap().remove("wall_s");
        v.as_object_mut().unwrap().remove("phase_s");
        v.to_string()
    };
    let one = brittle_core::specimen::run_specimen(&b, false, &brittle_core::pool::Serial, &brittle_core::stability::NoMemo).unwrap();
    assert!(one.broken_bonds > 10, "{} broken", one.broken_bonds);
    assert!(b.lattice.bonds() > 2 * 4096, "{} beams", b.lattice.bonds());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let two = pool.install(|| brittle_core::specimen::run_specimen(&b, false, &brittle_ensemble::pool::RayonPool, &brittle_core::stability::NoMemo)).unwrap();
    assert_eq!(bits(one), bits(two));
}
